#include "coarsegrain/axial_plane.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace granflow::cg {

AxialPlaneFields axial_plane(const CgResult& res, double axis_x_m, double axis_z_m, double radius_m,
                             double dr_m) {
  const Grid& g = res.grid;
  if (g.dim != 3) throw std::invalid_argument("the axial plane averages a 3D coarse-graining");
  if (!(radius_m > 0) || !(dr_m > 0))
    throw std::invalid_argument("axial plane: radius and annulus width must be > 0 m");
  if (dr_m < g.h(0) * (1 - 1e-9) || dr_m < g.h(2) * (1 - 1e-9))
    throw std::invalid_argument("axial plane: annuli " + std::to_string(dr_m) +
                                " m wide are narrower than the grid's spacing in x or z");
  const auto& m = res.mean;
  AxialPlaneFields a;
  a.dr_m = dr_m;
  a.n_r = static_cast<int>(std::ceil(radius_m / dr_m - 1e-9));
  a.n_y = g.n[1];
  // The last annulus ends at the radius: its middle is that of the part inside.
  for (int b = 0; b < a.n_r; ++b)
    a.r_m.push_back(0.5 * (b * dr_m + std::min((b + 1) * dr_m, radius_m)));
  for (int j = 0; j < a.n_y; ++j) a.y_m.push_back(g.coord(1, j));
  const std::size_t cells = static_cast<std::size_t>(a.n_r) * a.n_y;
  std::vector<double> n(cells, 0), rho(cells, 0), phi(cells, 0), jr(cells, 0), jy(cells, 0),
      jt(cells, 0), trace(cells, 0);
  a.points.assign(a.n_r, 0);
  for (int k = 0; k < g.n[2]; ++k)
    for (int i = 0; i < g.n[0]; ++i) {
      const double dx = g.coord(0, i) - axis_x_m, dz = g.coord(2, k) - axis_z_m;
      const double r = std::hypot(dx, dz);
      if (r >= radius_m) continue;
      const int b = std::min(a.n_r - 1, static_cast<int>(r / dr_m));
      ++a.points[b];
      // The radial unit vector (any direction on the axis itself) and the azimuthal one.
      const double er_x = r > 0 ? dx / r : 1.0, er_z = r > 0 ? dz / r : 0.0;
      for (int j = 0; j < g.n[1]; ++j) {
        const std::size_t q = g.index(i, j, k), c = static_cast<std::size_t>(j) * a.n_r + b;
        n[c] += m.number_density[q];
        rho[c] += m.mass_density[q];
        phi[c] += m.volume_fraction[q];
        const double* p = &m.momentum[3 * q];
        jr[c] += p[0] * er_x + p[2] * er_z;
        jy[c] += p[1];
        jt[c] += -p[0] * er_z + p[2] * er_x;
        const double* f = &m.momentum_flux[9 * q];
        trace[c] += f[0] + f[4] + f[8];
      }
    }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  a.number_density.assign(cells, nan);
  a.mass_density.assign(cells, nan);
  a.volume_fraction.assign(cells, nan);
  a.velocity.assign(3 * cells, nan);
  a.speed.assign(cells, nan);
  a.temperature.assign(cells, nan);
  for (std::size_t c = 0; c < cells; ++c) {
    const int count = a.points[c % static_cast<std::size_t>(a.n_r)];
    if (count == 0) continue;
    const double w = 1.0 / count;
    a.number_density[c] = n[c] * w;
    a.mass_density[c] = rho[c] * w;
    a.volume_fraction[c] = phi[c] * w;
    if (!(rho[c] > 0)) continue;
    const double v[3] = {jr[c] / rho[c], jy[c] / rho[c], jt[c] / rho[c]};
    const double v2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    for (int d = 0; d < 3; ++d) a.velocity[3 * c + d] = v[d];
    a.speed[c] = std::sqrt(v2);
    a.temperature[c] = (trace[c] - rho[c] * v2) / (3 * rho[c]);
  }
  return a;
}

}  // namespace granflow::cg
