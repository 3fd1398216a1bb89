add_executable(granflow
  main.cpp
  app_util.cpp
  stop_signals.cpp
  cmd_run.cpp
  cmd_bench.cpp
  cpu_clock.cpp
  cmd_fit.cpp
  fit_legend.cpp
  cmd_fit_pile.cpp
  cmd_fit_pile_exits.cpp
  pile_samples.cpp
  cmd_cg.cpp
  cmd_convergence.cpp
  cmd_check_stability.cpp
  cmd_sweep.cpp
  cmd_critical.cpp
  cmd_study.cpp
  cmd_export.cpp
  lammps_export.cpp
  sweep_runner.cpp
  child_process.cpp
  sweep_options.cpp
)
target_link_libraries(granflow PRIVATE granflow_dem granflow_theory granflow_coarsegrain granflow_study)
target_include_directories(granflow PRIVATE ${PROJECT_SOURCE_DIR})
# `granflow cg --maps` runs the map script found beside the executable.
configure_file(${PROJECT_SOURCE_DIR}/scripts/plot_maps.py ${CMAKE_CURRENT_BINARY_DIR}/plot_maps.py COPYONLY)
configure_file(${PROJECT_SOURCE_DIR}/scripts/plot_fit.py ${CMAKE_CURRENT_BINARY_DIR}/plot_fit.py COPYONLY)
configure_file(${PROJECT_SOURCE_DIR}/scripts/plot_pile.py ${CMAKE_CURRENT_BINARY_DIR}/plot_pile.py COPYONLY)
configure_file(${PROJECT_SOURCE_DIR}/scripts/plot_study.py ${CMAKE_CURRENT_BINARY_DIR}/plot_study.py COPYONLY)
# `granflow bench`'s default dense case is the poured pile, found beside the executable.
configure_file(${PROJECT_SOURCE_DIR}/data/bench/dense_poured_3000.csv
               ${CMAKE_CURRENT_BINARY_DIR}/dense_poured_3000.csv COPYONLY)
