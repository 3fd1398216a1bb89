// The benchmarks' stored packings (data/bench/): CSV with one header line, then N numbers a row
// (SI units), as `granflow bench --pour` and scripts/pour_tube_packing.sh write them.
#pragma once

#include <array>
#include <cstddef>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace granflow::app {

// The rows of `path`; throws naming the file and the first bad line, which must hold the N
// columns `columns` lists (for the message), e.g. "x,y,vx,vy,w". `make_hint` says how to make
// one when the file is missing.
template <std::size_t N>
std::vector<std::array<double, N>> read_packing_rows(const std::string& path, const char* columns,
                                                     const char* make_hint) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open packing file '" + path + "' (" + make_hint + ")");
  std::vector<std::array<double, N>> rows;
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    std::array<double, N> row{};
    std::istringstream ls(line);
    for (std::size_t c = 0; c < N; ++c) {
      char sep = ',';
      if (c > 0) ls >> sep;
      ls >> row[c];
      if (!ls || sep != ',')
        throw std::runtime_error(path + ": line " + std::to_string(rows.size() + 2) + " is not " +
                                 columns);
    }
    rows.push_back(row);
  }
  return rows;
}

}  // namespace granflow::app
