#include <fstream>

#include "coarsegrain/h5md_reader.hpp"
#include "coarsegrain/lammps_dump_reader.hpp"
#include "coarsegrain/text_lines.hpp"

namespace granflow::cg {

std::unique_ptr<TrajectoryReader> open_trajectory(const std::string& path, const ReaderOptions& o) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw TrajectoryError("cannot open '" + path + "'");
  char sig[8] = {};
  in.read(sig, 8);
  const bool hdf5 = in.gcount() == 8 && std::string(sig, 8) == "\x89HDF\r\n\x1a\n";
  if (hdf5) return std::make_unique<H5mdReader>(path);
  // A text dump, plain or gzip-compressed (TextLines reads both).
  std::string first;
  TextLines(path).getline(first, 4096);  // a binary file may have no line end for gigabytes
  if (first.rfind("ITEM: TIMESTEP", 0) == 0) return std::make_unique<LammpsDumpReader>(path, o);
  throw TrajectoryError("'" + path +
                        "' is neither an HDF5 (H5MD) file nor a LAMMPS text dump, plain or gzip "
                        "(first line: '" +
                        first.substr(0, 40) + "')");
}

}  // namespace granflow::cg
