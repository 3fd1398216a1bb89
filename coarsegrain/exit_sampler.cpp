#include "coarsegrain/exit_sampler.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

namespace granflow::cg {

ExitRegion exit_region(const io::ChannelGeometry& channel) {
  ExitRegion r;
  r.x_centre_m = channel.exit_centre_x_m();
  r.exit_width_m = channel.exit_width_m();
  r.plate_y_m = channel.exit_plane_y_m;
  if (channel.shape == "tube") {
    r.tube = true;
    r.z_centre_m = 0.5 * channel.depth_m;  // the axis: x = z = W/2, the depth being W
  }
  return r;
}

double dense_pile_top(const Frame& f, const ExitRegion& r, double up_to_m) {
  const bool tube = f.dim == 3 && r.tube;
  if (f.dim != 2 && !tube)
    throw TrajectoryError(
        "the pile top is measured in 2D or over a tube's orifice; the "
        "trajectory is a " +
        std::to_string(f.dim) + "D slot");
  if (!(r.exit_width_m > 0) || !(r.band_height_m > 0) || !(up_to_m > 0))
    throw TrajectoryError("the pile top needs an exit width, bin height and column > 0 m");
  const auto bins = static_cast<std::size_t>(std::ceil(up_to_m / r.band_height_m));
  std::vector<double> filled(bins, 0.0);  // area (2D) or volume (tube) of the grains in each bin
  const double half = 0.5 * r.exit_width_m;
  const auto d = static_cast<std::size_t>(f.dim);
  for (std::size_t i = 0; i < f.size(); ++i) {
    const double dx = f.x[d * i] - r.x_centre_m, y = f.x[d * i + 1] - r.plate_y_m;
    const bool over =
        tube ? std::hypot(dx, f.x[d * i + 2] - r.z_centre_m) < half : std::abs(dx) < half;
    if (!over || y < 0 || y >= up_to_m) continue;
    const auto k = std::min(bins - 1, static_cast<std::size_t>(y / r.band_height_m));
    const double R = f.radius[i];
    filled[k] += tube ? 4.0 / 3.0 * std::numbers::pi * R * R * R : std::numbers::pi * R * R;
  }
  const double bin =
      tube ? std::numbers::pi * half * half * r.band_height_m : r.exit_width_m * r.band_height_m;
  const double dense = tube ? r.dense_volume_fraction : r.dense_area_fraction;
  for (std::size_t k = 0; k < bins; ++k)
    if (filled[k] / bin < 0.5 * dense) return static_cast<double>(k) * r.band_height_m;
  return up_to_m;
}

std::optional<ExitSample> sample_exit(const Frame& f, const ExitRegion& r) {
  if (f.dim != 2)
    throw TrajectoryError("exit sampling is 2D; the trajectory is " + std::to_string(f.dim) + "D");
  if (!(r.exit_width_m > 0))
    throw TrajectoryError("exit width must be > 0 m, got " + std::to_string(r.exit_width_m));
  if (!(r.band_height_m > 0) || !(r.column_height_m >= r.band_height_m))
    throw TrajectoryError("need 0 < band height <= column height (m), got " +
                          std::to_string(r.band_height_m) + " and " +
                          std::to_string(r.column_height_m));
  const double half = 0.5 * r.exit_width_m;
  ExitSample s;
  s.time_s = f.time_s;
  double r2_sum = 0, sum_u = 0, sum_vx = 0, sum_vx2 = 0, sum_vy2 = 0, down = 0;
  for (std::size_t i = 0; i < f.size(); ++i) {
    const double x = f.x[2 * i], y = f.x[2 * i + 1] - r.plate_y_m;
    if (std::abs(x - r.x_centre_m) >= half || y < 0 || y >= r.column_height_m) continue;
    ++s.column_grains;
    r2_sum += f.radius[i] * f.radius[i];
    if (y >= r.band_height_m) continue;
    ++s.band_grains;
    const double vx = f.v[2 * i], vy = f.v[2 * i + 1];
    sum_u -= vy;
    sum_vx += vx;
    sum_vx2 += vx * vx;
    sum_vy2 += vy * vy;
    down += std::max(0.0, -vy);
  }
  if (s.column_grains > 0)
    s.pile_height_m = std::numbers::pi * r2_sum / (r.dense_area_fraction * r.exit_width_m);
  if (s.band_grains < r.min_band_grains) return std::nullopt;
  const auto nb = static_cast<double>(s.band_grains);
  s.n_per_m2 = nb / (r.exit_width_m * r.band_height_m);
  s.u_m_s = sum_u / nb;
  const double mean_vx = sum_vx / nb;
  // Unbiased variances of each component about its own mean.
  const double var_x = (sum_vx2 - nb * mean_vx * mean_vx) / (nb - 1);
  const double var_y = (sum_vy2 - nb * s.u_m_s * s.u_m_s) / (nb - 1);
  s.sigma_m_s = std::sqrt(std::max(0.0, 0.5 * (var_x + var_y)));
  s.direct_flux_per_s = down / r.band_height_m;
  return s;
}

}  // namespace granflow::cg
