add_library(granflow_coarsegrain
  text_lines.cpp
  lammps_dump_reader.cpp
  dump_sidecar.cpp
  chunk_codec.cpp
  chunked_rows.cpp
  h5md_reader.cpp
  open_trajectory.cpp
  frame_pipeline.cpp
  fields.cpp
  planar_contact.cpp
  fft_accumulator.cpp
  field_writer.cpp
  exit_sampler.cpp
  axial_plane.cpp
)
target_include_directories(granflow_coarsegrain PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(granflow_coarsegrain SYSTEM PUBLIC ${HDF5_INCLUDE_DIRS})
find_package(Threads REQUIRED)  # the frame pipeline's reading thread
target_link_libraries(granflow_coarsegrain PUBLIC granflow_io ${HDF5_C_LIBRARIES} PkgConfig::FFTW3 ZLIB::ZLIB
                      Threads::Threads)
target_compile_definitions(granflow_coarsegrain PUBLIC GRANFLOW_VERSION="${PROJECT_VERSION}")
