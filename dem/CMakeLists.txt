# The scene (keys, parsing, validation) on its own: the fuzz target of the parser and anything
# that only reads scenes link it without the engine.
add_library(granflow_scene
  scene_keys.cpp
  scene.cpp
  law_registry.cpp
  scene_resolve.cpp
)
target_include_directories(granflow_scene PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(granflow_scene PUBLIC Boost::program_options)

add_library(granflow_dem
  h5md_writer.cpp
  checkpoint.cpp
  continuation.cpp
  run_driver.cpp
  run_planar.cpp
  run_slab.cpp
  run_tube.cpp
  progress.cpp
)
target_include_directories(granflow_dem PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(granflow_dem SYSTEM PUBLIC ${HDF5_INCLUDE_DIRS})
target_link_libraries(granflow_dem PUBLIC granflow_scene granflow_io GSL::gsl Eigen3::Eigen
                      OpenMP::OpenMP_CXX ${HDF5_C_LIBRARIES})
target_compile_definitions(granflow_dem PUBLIC GRANFLOW_VERSION="${PROJECT_VERSION}")
