add_library(granflow_dem
  scene_keys.cpp
  scene.cpp
  h5md_writer.cpp
  run_driver.cpp
  progress.cpp
)
target_include_directories(granflow_dem PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(granflow_dem SYSTEM PUBLIC ${HDF5_INCLUDE_DIRS})
target_link_libraries(granflow_dem PUBLIC granflow_io GSL::gsl Eigen3::Eigen OpenMP::OpenMP_CXX Boost::program_options
                      ${HDF5_C_LIBRARIES})
target_compile_definitions(granflow_dem PUBLIC GRANFLOW_VERSION="${PROJECT_VERSION}")
