// The grid and the additive (raw) fields on it: what the two accumulation paths, direct
// (fields.cpp) and FFT (fft_accumulator.hpp), both fill, so neither includes the other.
#pragma once

#include <array>
#include <cstddef>
#include <vector>

namespace granflow::cg {

struct Grid {
  int dim = 2;
  std::array<double, 3> lo{}, hi{};
  std::array<int, 3> n{1, 1, 1};
  double h(int a) const { return (hi[a] - lo[a]) / n[a]; }
  // Points at cell midpoints (MercuryCG's convention).
  double coord(int a, int k) const { return lo[a] + (k + 0.5) * h(a); }
  std::size_t points() const {
    return static_cast<std::size_t>(n[0]) * n[1] * (dim == 3 ? n[2] : 1);
  }
  // Flat index; x fastest.
  std::size_t index(int i, int j, int k = 0) const {
    return (static_cast<std::size_t>(k) * n[1] + j) * n[0] + i;
  }
};

// Additive fields of one frame or a sum of frames.
struct RawFields {
  std::vector<double> number, mass, volume;  // sum phi, sum m phi, sum V_i phi
  std::vector<double> momentum;              // points * dim
  std::vector<double> flux;                  // points * dim * dim (symmetric, stored full)
  std::vector<double> contact;               // points * dim * dim: sum f (x) b psi (if contacts)
  std::vector<double> boundary;              // points * dim: wall force density sum f phi(r - c)
  void resize(std::size_t points, int dim);
  void add(const RawFields& o);
  void scale(double s);
};

}  // namespace granflow::cg
