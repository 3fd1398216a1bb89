# Output files and HDF5 error reporting, shared by the engine and coarse-graining (below both).
add_library(granflow_io
  output_file.cpp
  hdf5_errors.cpp
)
target_include_directories(granflow_io PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(granflow_io SYSTEM PUBLIC ${HDF5_INCLUDE_DIRS})
target_link_libraries(granflow_io PUBLIC ${HDF5_C_LIBRARIES})
