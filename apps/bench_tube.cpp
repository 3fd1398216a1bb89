#include "apps/bench_tube.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "apps/bench_sim.hpp"
#include "apps/packing_csv.hpp"
#include "dem/channel.hpp"

namespace granflow::app {

namespace {
// The scene's tube closed at the bottom (no orifice), for `user`; throws std::invalid_argument
// unless the scene is a 3D tube.
Channel<3, RevolvedWall> closed_tube(const Scene& scene, const char* user) {
  if (scene.dimension != 3 || scene.channel_shape != "tube")
    throw std::invalid_argument(std::string(user) +
                                " needs a 3D tube scene (data/scenes/experiment3d.ini)");
  return build_tube(scene.width_m, scene.height_m, 0.0);
}
}  // namespace

TubeSim tube_packing(const Scene& scene, int settle_steps) {
  const Channel<3, RevolvedWall> tube = closed_tube(scene, "the tube case");
  TubeSim sim = bench_sim<3>(scene, tube.walls, "the tube case");
  const GrainSpec grain = grain_spec(scene);
  const double r = scene.radius_m;
  // Face-centred cubic: nearest neighbours a / sqrt(2) = 2 r apart, touching, so that gravity
  // loads the contacts from the first step (with gaps between them the lattice falls and rings
  // for thousands of steps: 0.4 contacts per bead after 20000); a packing fraction of 0.74 away
  // from the wall; centres within the tube less a radius, between bottom and lid.
  const double a = 2 * std::sqrt(2.0) * r, reach = 0.5 * scene.width_m - r;
  const double basis[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  const int cells_across = static_cast<int>(std::ceil(reach / a)) + 1;
  const int cells_up = static_cast<int>(std::ceil(scene.height_m / a)) + 1;
  std::int64_t id = 0;
  for (int j = 0; j < cells_up; ++j)
    for (const auto& b : basis)
      for (int i = -cells_across; i <= cells_across; ++i)
        for (int k = -cells_across; k <= cells_across; ++k) {
          const double dx = (i + b[0]) * a, dz = (k + b[2]) * a;
          const double y = r + (j + b[1]) * a;
          if (dx * dx + dz * dz > reach * reach || y > scene.height_m - r) continue;
          sim.add_particle(Vec<3>(tube.axis_x_m + dx, y, tube.axis_z_m + dz), Vec<3>::Zero(), r,
                           grain.mass(r), grain.inertia(r), id++);
        }
  sim.prime();
  for (int k = 0; k < settle_steps; ++k) sim.step();
  return sim;
}

std::vector<TubeRow> read_tube_packing(const std::string& path) {
  return read_packing_rows<9>(path, "x,y,z,vx,vy,vz,wx,wy,wz",
                              "make one with scripts/pour_tube_packing.sh");
}

TubeSim tube_poured(const Scene& scene, const std::vector<TubeRow>& rows) {
  TubeSim sim =
      bench_sim<3>(scene, closed_tube(scene, "the poured tube case").walls, "the poured tube case");
  const GrainSpec grain = grain_spec(scene);
  const double r = scene.radius_m;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const TubeRow& c = rows[k];
    sim.add_particle(Vec<3>(c[0], c[1], c[2]), Vec<3>(c[3], c[4], c[5]), r, grain.mass(r),
                     grain.inertia(r), static_cast<std::int64_t>(k));
    sim.particles().w.back() = Vec<3>(c[6], c[7], c[8]);
  }
  sim.prime();
  return sim;
}

}  // namespace granflow::app
