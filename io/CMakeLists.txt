# What the engine and coarse-graining share with the system (below both): output files, HDF5
# error reporting, the memory the machine has.
add_library(granflow_io
  output_file.cpp
  hdf5_errors.cpp
  system_memory.cpp
  channel_geometry.cpp
  hdf5_attributes.cpp
)
target_include_directories(granflow_io PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(granflow_io SYSTEM PUBLIC ${HDF5_INCLUDE_DIRS})
target_link_libraries(granflow_io PUBLIC ${HDF5_C_LIBRARIES})
