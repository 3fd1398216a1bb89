# The study: sweeps of scenes, the state of each run, and the tables they make. Above dem/ and
# coarsegrain/ (it reads the runs they write), below apps/.
add_library(granflow_study
  classifier.cpp
  sweep_plan.cpp
  sweep_record.cpp
  sweep_table.cpp
  run_analysis.cpp
  keep_observables.cpp
  bisection.cpp
)
target_include_directories(granflow_study PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(granflow_study PUBLIC granflow_scene granflow_coarsegrain granflow_io)
