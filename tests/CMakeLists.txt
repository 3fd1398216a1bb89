include(GoogleTest)

function(granflow_test name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE granflow_dem GSL::gsl GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    GRANFLOW_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    GRANFLOW_BINARY="$<TARGET_FILE:granflow>")
  # One thread per test: ctest -j runs tests side by side on the cores, and a team of threads on
  # a core that another test keeps busy runs 5-40x slower. Tests of the thread team set their
  # own count (run.threads), which overrides this.
  # The long physics tests (minutes on one core) start first, so the rest run beside them.
  set(cost 1)
  if("physics" IN_LIST ARGN)
    set(cost 1000)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
                       PROPERTIES LABELS "${ARGN}" ENVIRONMENT "OMP_NUM_THREADS=1" COST ${cost})
endfunction()

granflow_test(test_contact_laws unit)
granflow_test(test_collisions unit)
granflow_test(test_integrator unit)
granflow_test(test_planar_kernel unit)
granflow_test(test_kick_drift_pass unit)
granflow_test(test_spatial_kernel unit)
granflow_test(test_neighbour_list unit)
granflow_test(test_scene unit)
add_test(NAME layering_holds
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_layering.py ${PROJECT_SOURCE_DIR})
set_tests_properties(layering_holds PROPERTIES LABELS unit)
add_test(NAME dc_error_table_script
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_dc_error_table.py
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/dc_error_table_check)
set_tests_properties(dc_error_table_script PROPERTIES LABELS unit)
granflow_test(test_time_grid unit)
granflow_test(test_progress unit)
granflow_test(test_adaptive_team unit)
granflow_test(test_channel_run scene)
target_link_libraries(test_channel_run PRIVATE ${HDF5_C_LIBRARIES})
granflow_test(test_cli unit)
add_dependencies(test_cli granflow)
add_test(NAME h5py_reads_trajectory
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_h5md.py $<TARGET_FILE:granflow>
                 ${CMAKE_CURRENT_BINARY_DIR}/h5py_check)
set_tests_properties(h5py_reads_trajectory PROPERTIES LABELS scene ENVIRONMENT "OMP_NUM_THREADS=1")
# ParaView's two XDMF readers on fields.xdmf (2D, 3D, a series), where ParaView is installed
# (scripts/install-deps.sh installs Debian's paraview and python3-paraview).
find_program(GRANFLOW_PVBATCH pvbatch)
if(GRANFLOW_PVBATCH)
  add_test(NAME paraview_reads_fields
           COMMAND ${GRANFLOW_PVBATCH} ${CMAKE_CURRENT_SOURCE_DIR}/check_paraview.py
                   $<TARGET_FILE:granflow> ${PROJECT_SOURCE_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/paraview_check)
  set_tests_properties(paraview_reads_fields PROPERTIES LABELS scene
                       ENVIRONMENT "OMP_NUM_THREADS=1")
else()
  message(STATUS "pvbatch not found: the ParaView test (tests/check_paraview.py) is not built")
endif()
# MDAnalysis on a 3D trajectory with slots by id, where Debian's python3-mdanalysis is installed.
execute_process(COMMAND /usr/bin/python3 -c "import MDAnalysis" RESULT_VARIABLE GRANFLOW_NO_MDA
                OUTPUT_QUIET ERROR_QUIET)
if(GRANFLOW_NO_MDA EQUAL 0)
  add_test(NAME mdanalysis_reads_trajectory
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_mdanalysis.py
                   $<TARGET_FILE:granflow> ${PROJECT_SOURCE_DIR}/data/scenes/huang2006.ini
                   ${CMAKE_CURRENT_BINARY_DIR}/mdanalysis_check)
  set_tests_properties(mdanalysis_reads_trajectory PROPERTIES LABELS scene
                       ENVIRONMENT "OMP_NUM_THREADS=1")
else()
  message(STATUS "MDAnalysis not found: tests/check_mdanalysis.py is not run")
endif()
# The README's "Open your results in ..." blocks, run as written (they use both tools).
if(GRANFLOW_PVBATCH AND GRANFLOW_NO_MDA EQUAL 0)
  add_test(NAME readme_open_results
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_readme.py
                   $<TARGET_FILE:granflow> ${PROJECT_SOURCE_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/readme_check)
  set_tests_properties(readme_open_results PROPERTIES LABELS scene
                       ENVIRONMENT "OMP_NUM_THREADS=1")
endif()
granflow_test(test_lammps_export unit)
target_sources(test_lammps_export PRIVATE ${PROJECT_SOURCE_DIR}/apps/lammps_export.cpp)
target_link_libraries(test_lammps_export PRIVATE granflow_coarsegrain)
# The exported deck run by Debian's LAMMPS and compared with granflow's run of the same scene
# (scripts/install-deps.sh installs lammps).
find_program(GRANFLOW_LMP lmp)
if(GRANFLOW_LMP)
  add_test(NAME lammps_runs_exported_deck
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_lammps_export.py
                   $<TARGET_FILE:granflow> ${PROJECT_SOURCE_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/lammps_export_check)
  set_tests_properties(lammps_runs_exported_deck PROPERTIES LABELS scene COST 500
                       ENVIRONMENT "OMP_NUM_THREADS=1")
else()
  message(STATUS "lmp not found: the LAMMPS bridge test (tests/check_lammps_export.py) is not run")
endif()
granflow_test(test_faults scene)
target_link_libraries(test_faults PRIVATE ${HDF5_C_LIBRARIES})
add_dependencies(test_faults granflow)
granflow_test(test_restart scene)
add_dependencies(test_restart granflow)
granflow_test(test_bad_trajectories unit)
add_dependencies(test_bad_trajectories granflow)
target_link_libraries(test_bad_trajectories PRIVATE ${HDF5_C_LIBRARIES})
granflow_test(test_history unit)
granflow_test(test_engine_parts unit)
granflow_test(test_revolved_wall unit)
granflow_test(test_tube_run scene)
granflow_test(test_pour physics)
granflow_test(test_theory unit)
target_link_libraries(test_theory PRIVATE granflow_theory)
granflow_test(test_pile_engine_data unit)
target_link_libraries(test_pile_engine_data PRIVATE granflow_theory)
granflow_test(test_inflow unit)
granflow_test(test_coarsegrain unit)
target_link_libraries(test_coarsegrain PRIVATE granflow_coarsegrain)
granflow_test(test_frame_pipeline unit)
target_link_libraries(test_frame_pipeline PRIVATE granflow_coarsegrain)
granflow_test(test_chunk_codec unit)
target_link_libraries(test_chunk_codec PRIVATE granflow_coarsegrain)
granflow_test(test_axial_plane unit)
target_link_libraries(test_axial_plane PRIVATE granflow_coarsegrain)
granflow_test(test_stability unit)
granflow_test(test_contact_stress scene)
target_link_libraries(test_contact_stress PRIVATE granflow_coarsegrain)
# The speed-up bound of `granflow bench` (apps/cpu_clock.cpp) checked on synthetic clocks.
target_sources(test_cli PRIVATE ${PROJECT_SOURCE_DIR}/apps/cpu_clock.cpp)

add_subdirectory(fuzz)
granflow_test(test_study unit)
target_link_libraries(test_study PRIVATE granflow_study)
granflow_test(test_sweep scene)
target_link_libraries(test_sweep PRIVATE granflow_study)
if(MPI_C_FOUND AND MPIEXEC_EXECUTABLE)
  # mpirun -np 2 granflow sweep against the serial sweep, and a rank killed mid-sweep.
  target_compile_definitions(test_sweep PRIVATE GRANFLOW_MPIEXEC="${MPIEXEC_EXECUTABLE}")
else()
  message(STATUS "MPI not found: the MPI sweep tests (tests/test_sweep.cpp) are not built")
endif()
add_dependencies(test_sweep granflow)
