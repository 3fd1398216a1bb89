add_executable(granflow
  main.cpp
  cmd_run.cpp
  cmd_bench.cpp
  cmd_fit.cpp
  cmd_cg.cpp
  cmd_convergence.cpp
  cmd_check_stability.cpp
)
target_link_libraries(granflow PRIVATE granflow_dem granflow_theory granflow_coarsegrain)
target_include_directories(granflow PRIVATE ${PROJECT_SOURCE_DIR})
