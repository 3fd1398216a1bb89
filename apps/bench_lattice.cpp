#include "apps/bench_lattice.hpp"

#include <cmath>

#include "apps/bench_sim.hpp"
#include "dem/channel.hpp"

namespace granflow::app {

// Neighbours closer than 2R by this fraction: at exactly 2R a contact has no overlap and no
// force, and a 2D lattice kept only the contacts gravity made (1.2-2.6 per grain after 100
// steps); the box holds the lattice in, so the contacts stay loaded.
constexpr double kSqueeze = 1e-5;

LatticeSim2 touching_hex_lattice(const Scene& scene, std::size_t n, int settle_steps) {
  const double r = scene.radius_m, dx = 2 * r * (1 - kSqueeze),
               dy = std::sqrt(3.0) * r * (1 - kSqueeze);
  // Rows of `per_row` grains, as many rows as that, so the box is about square; the box holds
  // the lattice with the last row's half-shift and nothing more, so the walls touch it too.
  const auto per_row = static_cast<std::size_t>(std::ceil(std::sqrt(n * dy / dx)));
  const std::size_t rows = (n + per_row - 1) / per_row;
  const double w = per_row * dx + r * (1 - kSqueeze), h = (rows - 1) * dy + 3 * r;
  LatticeSim2 sim = bench_sim<2>(scene, build_channel<2>(w, h, 0.0, 0.0).walls, "the 2D lattice");
  const GrainSpec grain = grain_spec(scene);
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t row = k / per_row, col = k % per_row;
    const double x = r + col * dx + (row % 2 ? r : 0.0), y = r + row * dy;
    sim.add_particle(Vec<2>(x, y), Vec<2>::Zero(), r, grain.mass(r), grain.inertia(r),
                     static_cast<std::int64_t>(k));
  }
  sim.prime();
  for (int k = 0; k < settle_steps; ++k) sim.step();
  return sim;
}

LatticeSim3 touching_fcc_lattice(const Scene& scene, std::size_t n, int settle_steps) {
  const double r = scene.radius_m, a = 2 * std::sqrt(2.0) * r * (1 - kSqueeze);  // the cubic cell
  const int cells = static_cast<int>(std::ceil(std::cbrt(n / 4.0)));
  const double side = cells * a + 2 * r;
  LatticeSim3 sim =
      bench_sim<3>(scene, build_channel<3>(side, side, 0.0, side).walls, "the 3D lattice");
  const GrainSpec grain = grain_spec(scene);
  const double basis[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  std::int64_t id = 0;
  for (int j = 0; j < cells && static_cast<std::size_t>(id) < n; ++j)
    for (const auto& b : basis)
      for (int i = 0; i < cells; ++i)
        for (int k = 0; k < cells; ++k) {
          if (static_cast<std::size_t>(id) >= n) break;
          sim.add_particle(Vec<3>(r + (i + b[0]) * a, r + (j + b[1]) * a, r + (k + b[2]) * a),
                           Vec<3>::Zero(), r, grain.mass(r), grain.inertia(r), id++);
        }
  sim.prime();
  for (int k = 0; k < settle_steps; ++k) sim.step();
  return sim;
}

}  // namespace granflow::app
