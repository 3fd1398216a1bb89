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

// Additive fields of one frame or a sum of frames; what each holds is in kRawFields.
struct RawFields {
  std::vector<double> number, mass, volume, momentum, flux, contact, boundary;
  void resize(std::size_t points, int dim);  // the particle fields, zeroed; the others emptied
  void add(const RawFields& o);
  void scale(double s);
};

// Who deposits into a raw field: each particle, weighted by the kernel at its centre; or each
// contact (present only when the frames carry contacts).
enum class RawSource { particle, contact };

// The additive fields declared once: RawFields' resize, add and scale, the reduction over
// unresolved axes, the direct deposit and the FFT path's components all follow this table. The
// particle rows come first, in the order of particle_values().
struct RawFieldSpec {
  const char* name;
  int rank;  // 0 scalar, 1 vector (dim components), 2 tensor (dim x dim, stored full)
  RawSource source;
  std::vector<double> RawFields::*member;
};
inline constexpr std::array<RawFieldSpec, 7> kRawFields{{
    {"number", 0, RawSource::particle, &RawFields::number},      // sum phi
    {"mass", 0, RawSource::particle, &RawFields::mass},          // sum m phi
    {"volume", 0, RawSource::particle, &RawFields::volume},      // sum V_i phi
    {"momentum", 1, RawSource::particle, &RawFields::momentum},  // sum m v phi
    {"flux", 2, RawSource::particle, &RawFields::flux},          // sum m v (x) v phi
    {"contact", 2, RawSource::contact, &RawFields::contact},     // sum f (x) b psi
    {"boundary", 1, RawSource::contact, &RawFields::boundary},   // wall force: sum f phi(r - c)
}};
inline constexpr std::size_t kParticleRawFields = 5;  // the leading rows with source particle

static_assert(
    [] {
      for (std::size_t r = 0; r < kRawFields.size(); ++r)
        if ((kRawFields[r].source == RawSource::particle) != (r < kParticleRawFields)) return false;
      return true;
    }(),
    "the particle rows lead kRawFields");

constexpr int components(int rank, int dim) {
  return rank == 0 ? 1 : rank == 1 ? dim : dim * dim;
}
// All components of the particle rows, in table order: 3 + D + D^2.
constexpr int particle_components(int dim) {
  int n = 0;
  for (std::size_t r = 0; r < kParticleRawFields; ++r) n += components(kRawFields[r].rank, dim);
  return n;
}

// What one particle of mass m, volume V and velocity v deposits into the particle rows, in table
// order: 1, m, V, m v, m v (x) v (the kernel's weight multiplies each).
inline void particle_values(int dim, double m, double volume, const double* v, double* q) {
  q[0] = 1;
  q[1] = m;
  q[2] = volume;
  for (int a = 0; a < dim; ++a) {
    q[3 + a] = m * v[a];
    for (int b = 0; b < dim; ++b) q[3 + dim + a * dim + b] = m * v[a] * v[b];
  }
}

}  // namespace granflow::cg
