add_library(granflow_theory
  table.cpp
  fit.cpp
  beverloo.cpp
  hou_scaling.cpp
  pile_model.cpp
  pile_calibration.cpp
  pile_exits.cpp
  expression.cpp
)
target_include_directories(granflow_theory PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(granflow_theory PUBLIC GSL::gsl)
