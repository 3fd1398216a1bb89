// A scene's channel as the record that travels with its files (io/channel_geometry.hpp): kept
// apart from dem/channel.hpp (the walls) so that what reads runs back needs no engine header.
#pragma once

#include <cmath>

#include "dem/scene.hpp"
#include "dem/scene_resolve.hpp"  // arrival_speed_m_s
#include "io/channel_geometry.hpp"

namespace granflow {

// The edges of an exit of width `exit_m` centred in a plate of width `width_m` (x from 0).
struct ExitEdges {
  double lo_x_m, hi_x_m;
};
inline ExitEdges centred_exit(double width_m, double exit_m) {
  return {0.5 * (width_m - exit_m), 0.5 * (width_m + exit_m)};
}

// The trajectory's /parameters, an exported LAMMPS run's dump sidecar, the exit region of the
// pile measurements: the one place the exit edges come from the scene (build_channel places
// the walls at the same edges).
inline io::ChannelGeometry channel_geometry(const Scene& s) {
  io::ChannelGeometry g;
  g.dimension = s.dimension;
  g.width_m = s.width_m;
  g.height_m = s.height_m;
  g.shape = s.channel_shape;
  g.depth_m = s.dimension == 2 ? 0.0 : s.channel_shape == "tube" ? s.width_m : s.depth_m;
  g.exit_plane_y_m = 0;
  const ExitEdges e = centred_exit(s.width_m, s.exit_width_m);
  g.exit_lo_x_m = e.lo_x_m;
  g.exit_hi_x_m = e.hi_x_m;
  return g;
}

}  // namespace granflow
