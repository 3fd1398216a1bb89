add_executable(granflow
  main.cpp
  app_util.cpp
  stop_signals.cpp
  cmd_run.cpp
  cmd_bench.cpp
  bench_busy_core.cpp
  bench_tube.cpp
  bench_lattice.cpp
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
  run_pool.cpp
  mpi_runs.cpp
  sweep_options.cpp
)
target_link_libraries(granflow PRIVATE granflow_dem granflow_theory granflow_coarsegrain granflow_study)
target_include_directories(granflow PRIVATE ${PROJECT_SOURCE_DIR})
if(MPI_C_FOUND)
  # The C API only: mpi.h would otherwise pull in the deprecated C++ bindings (libmpi_cxx).
  target_compile_definitions(granflow PRIVATE GRANFLOW_HAVE_MPI OMPI_SKIP_MPICXX MPICH_SKIP_MPICXX)
  target_link_libraries(granflow PRIVATE MPI::MPI_C)
  message(STATUS "MPI found: mpirun granflow sweep spreads its runs over the ranks")
else()
  message(STATUS "MPI not found (or GRANFLOW_MPI=OFF): sweeps run on one machine")
endif()
# `granflow cg --maps` runs the map script found beside the executable.
configure_file(${PROJECT_SOURCE_DIR}/scripts/plot_maps.py ${CMAKE_CURRENT_BINARY_DIR}/plot_maps.py COPYONLY)
configure_file(${PROJECT_SOURCE_DIR}/scripts/plot_fit.py ${CMAKE_CURRENT_BINARY_DIR}/plot_fit.py COPYONLY)
configure_file(${PROJECT_SOURCE_DIR}/scripts/plot_pile.py ${CMAKE_CURRENT_BINARY_DIR}/plot_pile.py COPYONLY)
configure_file(${PROJECT_SOURCE_DIR}/scripts/plot_study.py ${CMAKE_CURRENT_BINARY_DIR}/plot_study.py COPYONLY)
# The tube's mirrored axial plane, which plot_maps.py and plot_study.py import.
configure_file(${PROJECT_SOURCE_DIR}/scripts/axial_plane.py ${CMAKE_CURRENT_BINARY_DIR}/axial_plane.py COPYONLY)
# `granflow bench`'s default dense case is the poured pile, found beside the executable.
configure_file(${PROJECT_SOURCE_DIR}/data/bench/dense_poured_3000.csv
               ${CMAKE_CURRENT_BINARY_DIR}/dense_poured_3000.csv COPYONLY)
# `granflow bench --case parts` times the 3D search and walls on this pile too.
configure_file(${PROJECT_SOURCE_DIR}/data/bench/tube_poured_5000.csv
               ${CMAKE_CURRENT_BINARY_DIR}/tube_poured_5000.csv COPYONLY)
# `granflow bench --case tube` fills the experiment's tube of this scene, found beside the
# executable.
configure_file(${PROJECT_SOURCE_DIR}/data/scenes/experiment3d.ini
               ${CMAKE_CURRENT_BINARY_DIR}/experiment3d.ini COPYONLY)
