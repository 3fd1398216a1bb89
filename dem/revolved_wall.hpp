// A wall that is a straight segment of a meridian plane, (rho0, y0)-(rho1, y1), revolved about a
// vertical axis (along y, the direction gravity acts against): a cylinder (rho constant), a flat
// annulus (y constant; a plate with a circular hole is the annulus from the hole's radius out, a
// lid or a closed bottom the disc from rho = 0), a cone (both change: a funnel). What the
// paper's experiment is made of (Huang et al. 2006, Sec. 2: a tube, a plate with an orifice).
//
// The surface point nearest to a grain lies in the grain's own meridian half-plane (for a surface
// point at angle dphi from it the squared distance rho^2 + s^2 - 2 rho s cos(dphi) + dy^2 is least
// at dphi = 0, the segment having s >= 0), so it is the nearest point of the 2D segment to the
// grain's (rho, y), clamped at the segment's ends: the rim of a hole is an end, an exact circle,
// and it acts as a contact as a flat patch's edges do. Both faces of the surface are walls; the
// grain's side decides the normal. 3D only.
#pragma once

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "dem/vec.hpp"

namespace granflow {

struct RevolvedWall {
  double axis_x_m, axis_z_m;  // where the axis meets the plane y = 0
  double rho0_m, y0_m, rho1_m, y1_m;
  std::string label;

  RevolvedWall(double axis_x, double axis_z, double rho0, double y0, double rho1, double y1,
               std::string name)
      : axis_x_m(axis_x),
        axis_z_m(axis_z),
        rho0_m(rho0),
        y0_m(y0),
        rho1_m(rho1),
        y1_m(y1),
        label(std::move(name)) {
    if (!(rho0 >= 0 && rho1 >= 0) || !std::isfinite(rho0 + rho1 + y0 + y1 + axis_x + axis_z))
      throw std::invalid_argument("wall '" + label +
                                  "': radii must be finite and >= 0, ends finite");
    const double len2 = (rho1 - rho0) * (rho1 - rho0) + (y1 - y0) * (y1 - y0);
    if (!(len2 > 0.0)) throw std::invalid_argument("wall '" + label + "': zero-length segment");
    inv_len2_ = 1.0 / len2;
  }

  // A cylinder of radius r from y0 to y1; an annulus (or disc, r_in = 0) at height y.
  static RevolvedWall cylinder(double ax, double az, double r, double y0, double y1,
                               std::string name) {
    return {ax, az, r, y0, r, y1, std::move(name)};
  }
  static RevolvedWall annulus(double ax, double az, double r_in, double r_out, double y,
                              std::string name) {
    return {ax, az, r_in, y, r_out, y, std::move(name)};
  }

  Vec<3> closest_point(const Vec<3>& p) const {
    const double dx = p.x() - axis_x_m, dz = p.z() - axis_z_m;
    const double rho = std::sqrt(dx * dx + dz * dz);
    const double t = along(rho, p.y());
    const double c_rho = rho0_m + t * (rho1_m - rho0_m), c_y = y0_m + t * (y1_m - y0_m);
    // On the axis every meridian is as near; any one will do.
    const double inv_rho = rho > 0 ? 1.0 / rho : 0.0;  // one division for both components
    const double ex = rho > 0 ? dx * inv_rho : 1.0, ez = dz * inv_rho;
    return Vec<3>(axis_x_m + c_rho * ex, c_y, axis_z_m + c_rho * ez);
  }

  // The distance in the grain's meridian plane, between (rho, y) and the segment's nearest point:
  // one root and no division (the neighbour search's test of every grain against every wall).
  // The neighbour search tests such walls in passes over the particles (NeighbourList).
  static constexpr bool kDistanceTakesARoot = true;
  double squared_distance(const Vec<3>& p) const {
    const double dx = p.x() - axis_x_m, dz = p.z() - axis_z_m;
    const double rho = std::sqrt(dx * dx + dz * dz);
    const double t = along(rho, p.y());
    const double d_rho = rho - (rho0_m + t * (rho1_m - rho0_m)),
                 d_y = p.y() - (y0_m + t * (y1_m - y0_m));
    return d_rho * d_rho + d_y * d_y;
  }
  double distance(const Vec<3>& p) const { return std::sqrt(squared_distance(p)); }

 private:
  // Where along the segment (0 to 1) the point of the meridian plane at (rho, y) is nearest.
  double along(double rho, double y) const {
    return std::clamp(((rho - rho0_m) * (rho1_m - rho0_m) + (y - y0_m) * (y1_m - y0_m)) * inv_len2_,
                      0.0, 1.0);
  }
  double inv_len2_ = 0;
};

}  // namespace granflow
