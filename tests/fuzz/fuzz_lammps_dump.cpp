// Fuzz target: the LAMMPS dump reader, every frame. A damaged dump must be a TrajectoryError
// naming the line; never a crash, an unbounded allocation or a silent non-finite value.
#include <cmath>
#include <cstdlib>

#include "coarsegrain/lammps_dump_reader.hpp"
#include "tests/fuzz/fuzz_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = granflow::fuzz::input_as_file(data, size, ".dump");
  granflow::cg::ReaderOptions o;
  o.dump_dt_s = 1e-6;
  o.density_kg_m3 = 2500;
  try {
    granflow::cg::LammpsDumpReader r(path, o);
    (void)r.frame_times();
    r.rewind();
    granflow::cg::Frame f;
    while (r.next(f)) {
      for (double x : f.x)
        if (!std::isfinite(x)) std::abort();  // a non-finite value got through
      for (double m : f.mass)
        if (!(m > 0)) std::abort();
    }
  } catch (const granflow::cg::TrajectoryError&) {
  }
  std::remove(path.c_str());
  return 0;
}
