// Fuzz target: the H5MD reader, every frame, on HDF5 files from the fuzzer's bytes. A damaged
// file must be a TrajectoryError naming the dataset; never a crash in granflow's code.
#include <cstdlib>

#include "coarsegrain/h5md_reader.hpp"
#include "io/hdf5_errors.hpp"
#include "tests/fuzz/fuzz_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  granflow::io::set_hdf5_diagnostics(false);
  const std::string path = granflow::fuzz::input_as_file(data, size, ".h5");
  try {
    granflow::cg::H5mdReader r(path);
    (void)r.frame_times();
    granflow::cg::Frame f;
    while (r.next(f)) {
    }
  } catch (const granflow::cg::TrajectoryError&) {
  }
  std::remove(path.c_str());
  return 0;
}
