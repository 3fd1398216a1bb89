// A tube's axial plane: the fields of a 3D coarse-graining averaged over the azimuth about the
// tube's vertical axis, on a grid of radius r (from the axis) and height y. The maps of the
// experiment's tube (Huang et al. 2006, Sec. 2) are these, drawn mirrored about the axis.
//
// The average is taken of the additive fields (number and mass density, volume fraction,
// momentum in cylindrical components, the trace of the momentum flux), over the grid points
// whose (x, z) fall in each annulus [r_b, r_b + dr) at each height: points are evenly spread in
// the plane, so their mean is the annulus' area average. The velocity, speed and temperature are
// then formed from the averages, as derive() forms them on the grid (fields.hpp): mass-weighted,
// with T = (tr k - rho |V|^2) / (3 rho) the fluctuations about the axisymmetric mean flow.
#pragma once

#include <cstddef>
#include <vector>

#include "coarsegrain/fields.hpp"

namespace granflow::cg {

struct AxialPlaneFields {
  int n_r = 0, n_y = 0;
  double dr_m = 0;
  std::vector<double> r_m, y_m;  // annulus mid-radii (the last one ends at the radius); heights
  std::vector<int> points;       // grid points averaged into each annulus (the same at every y)
  // Per (r, y), r fastest: index j * n_r + b. NaN where an annulus holds no grid point; velocity,
  // speed and temperature NaN where it holds no mass.
  std::vector<double> number_density, mass_density, volume_fraction;  // m-3, kg m-3, 1
  std::vector<double> velocity;     // (v_r, v_y, v_theta) per point, m/s
  std::vector<double> speed;        // |V|, m/s
  std::vector<double> temperature;  // m^2/s^2
};

// Averages a 3D result about the vertical axis through (axis_x_m, axis_z_m) out to radius_m in
// annuli dr_m wide. Throws std::invalid_argument for a 2D result, radius or dr not > 0, or an
// annulus narrower than the grid's spacing in x or z (it would hold no point at small r).
AxialPlaneFields axial_plane(const CgResult& r, double axis_x_m, double axis_z_m, double radius_m,
                             double dr_m);

}  // namespace granflow::cg
