// The paper's channel: side walls at x = 0 and x = W, a lid at y = L, and a bottom plate at y = 0
// with a centred exit of width D (D = 0 closes it). In 3D the channel has depth along z, front and
// back walls, and the exit is a slot across the full depth. Gravity points along -y.
#pragma once

#include <vector>

#include "dem/scene.hpp"
#include "dem/walls.hpp"
#include "io/channel_geometry.hpp"

namespace granflow {

template <int D>
struct Channel {
  std::vector<Wall<D>> walls;
  Vec<D> lo, hi;  // the interior box: [0, W] x [0, L] (x [0, depth])
  double exit_lo_x = 0, exit_hi_x = 0;
};

template <int D>
Vec<D> vec_of(double x, double y, double z = 0.0) {
  Vec<D> v;
  v[0] = x;
  v[1] = y;
  if constexpr (D == 3) v[2] = z;
  return v;
}

template <int D>
Channel<D> build_channel(double width_m, double height_m, double exit_m, double depth_m) {
  Channel<D> c;
  const double w = width_m, l = height_m;
  c.exit_lo_x = 0.5 * (w - exit_m);
  c.exit_hi_x = 0.5 * (w + exit_m);
  auto add = [&](Vec<D> origin, Vec<D> e1, const char* name) {
    std::array<Vec<D>, D - 1> edges;
    edges[0] = e1;
    if constexpr (D == 3) edges[1] = vec_of<D>(0, 0, depth_m);
    c.walls.emplace_back(origin, edges, name);
  };
  add(vec_of<D>(0, 0), vec_of<D>(0, l), "left");
  add(vec_of<D>(w, 0), vec_of<D>(0, l), "right");
  add(vec_of<D>(0, l), vec_of<D>(w, 0), "lid");
  if (exit_m > 0) {
    add(vec_of<D>(0, 0), vec_of<D>(c.exit_lo_x, 0), "bottom_left");
    add(vec_of<D>(c.exit_hi_x, 0), vec_of<D>(w - c.exit_hi_x, 0), "bottom_right");
  } else {
    add(vec_of<D>(0, 0), vec_of<D>(w, 0), "bottom");
  }
  if constexpr (D == 3) {
    const std::array<Vec<D>, 2> face{vec_of<D>(w, 0), vec_of<D>(0, l)};
    c.walls.emplace_back(vec_of<D>(0, 0, 0), face, "front");
    c.walls.emplace_back(vec_of<D>(0, 0, depth_m), face, "back");
  }
  c.lo = vec_of<D>(0, 0, 0);
  c.hi = vec_of<D>(w, l, depth_m);
  return c;
}

// The channel as the record that travels with the files (the trajectory's /parameters, an
// exported LAMMPS run's dump sidecar): the one place the exit edges come from the scene.
inline io::ChannelGeometry channel_geometry(const Scene& s) {
  io::ChannelGeometry g;
  g.dimension = s.dimension;
  g.width_m = s.width_m;
  g.height_m = s.height_m;
  g.depth_m = s.dimension == 3 ? s.depth_m : 0.0;
  g.exit_plane_y_m = 0;
  g.exit_lo_x_m = 0.5 * (s.width_m - s.exit_width_m);
  g.exit_hi_x_m = 0.5 * (s.width_m + s.exit_width_m);
  return g;
}

}  // namespace granflow
