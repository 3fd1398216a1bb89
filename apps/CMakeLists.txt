add_executable(granflow
  main.cpp
  cmd_run.cpp
  cmd_bench.cpp
)
target_link_libraries(granflow PRIVATE granflow_dem)
target_include_directories(granflow PRIVATE ${PROJECT_SOURCE_DIR})
