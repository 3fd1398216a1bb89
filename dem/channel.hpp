// The paper's channel: side walls at x = 0 and x = W, a lid at y = L, and a bottom plate at y = 0
// with a centred exit of width D (D = 0 closes it). In 3D the channel has depth along z, front and
// back walls, and the exit is a slot across the full depth. Gravity points along -y.
// The paper's experiment (3D, channel.shape = tube): a tube of inner diameter W about the
// vertical axis x = z = W/2, a lid, and a bottom plate with a centred circular orifice of
// diameter D, all walls of revolution.
#pragma once

#include <type_traits>
#include <vector>

#include "dem/revolved_wall.hpp"
#include "dem/scene.hpp"
#include "dem/scene_geometry.hpp"
#include "dem/walls.hpp"

namespace granflow {

template <int D, class WallT = Wall<D>>
struct Channel {
  std::vector<WallT> walls;
  Vec<D> lo, hi;  // the interior box: [0, W] x [0, L] (x [0, depth]; a tube's [0, W])
  double exit_lo_x = 0, exit_hi_x = 0;
  // A tube's cross-section: the disc of this radius about the vertical axis through
  // (axis_x_m, axis_z_m) (radius 0: the box itself).
  double disc_radius_m = 0;
  double axis_x_m = 0, axis_z_m = 0;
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
  const ExitEdges e = centred_exit(w, exit_m);
  c.exit_lo_x = e.lo_x_m;
  c.exit_hi_x = e.hi_x_m;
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

// The experiment's tube (channel.shape = tube): inner diameter W, height L, orifice diameter D
// (0 closes it), the axis at x = z = W/2.
inline Channel<3, RevolvedWall> build_tube(double diameter_m, double height_m, double orifice_m) {
  Channel<3, RevolvedWall> c;
  const double r = 0.5 * diameter_m, ax = r, az = r;
  const ExitEdges e = centred_exit(diameter_m, orifice_m);
  c.exit_lo_x = e.lo_x_m;
  c.exit_hi_x = e.hi_x_m;
  c.walls.push_back(RevolvedWall::cylinder(ax, az, r, 0.0, height_m, "tube"));
  c.walls.push_back(RevolvedWall::annulus(ax, az, 0.0, r, height_m, "lid"));
  c.walls.push_back(
      RevolvedWall::annulus(ax, az, 0.5 * orifice_m, r, 0.0, orifice_m > 0 ? "plate" : "bottom"));
  c.lo = Vec<3>(0, 0, 0);
  c.hi = Vec<3>(diameter_m, height_m, diameter_m);
  c.disc_radius_m = r;
  c.axis_x_m = ax;
  c.axis_z_m = az;
  return c;
}

// The scene's channel with the walls of type WallT: flat patches for the slot, walls of
// revolution for the tube.
template <int D, class WallT>
Channel<D, WallT> build_channel(const Scene& s) {
  if constexpr (std::is_same_v<WallT, RevolvedWall>) {
    return build_tube(s.width_m, s.height_m, s.exit_width_m);
  } else {
    return build_channel<D>(s.width_m, s.height_m, s.exit_width_m, s.depth_m);
  }
}

}  // namespace granflow
