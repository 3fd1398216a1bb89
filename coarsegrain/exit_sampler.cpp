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
    r.z_centre_m = channel.tube_axis_z_m();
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
  auto is_dense = [&](std::size_t k) { return filled[k] / bin >= 0.5 * dense; };
  // The pile stands on the grains accelerating through the exit: within about one exit width
  // of it they are too sparse to count as dense under a full column (over the 5.25 mm orifice
  // of the L = 25 cm tube, volume fractions 0.23-0.29 in the lowest 3 mm below 0.4-0.5 above),
  // so the scan starts at the first dense bin that begins within one exit width of the plate.
  std::size_t k = 0;
  while (k < bins && !is_dense(k)) ++k;
  if (k == bins || static_cast<double>(k) * r.band_height_m > r.exit_width_m) return 0.0;
  while (k < bins && is_dense(k)) ++k;
  return k == bins ? up_to_m : static_cast<double>(k) * r.band_height_m;
}

std::optional<ExitSample> sample_exit(const Frame& f, const ExitRegion& r) {
  const bool tube = f.dim == 3 && r.tube;
  if (f.dim != 2 && !tube)
    throw TrajectoryError(
        "the exit is sampled in 2D or over a tube's orifice; the trajectory is a " +
        std::to_string(f.dim) + "D slot");
  if (!(r.exit_width_m > 0))
    throw TrajectoryError("exit width must be > 0 m, got " + std::to_string(r.exit_width_m));
  if (!(r.band_height_m > 0) || !(r.column_height_m >= r.band_height_m))
    throw TrajectoryError("need 0 < band height <= column height (m), got " +
                          std::to_string(r.band_height_m) + " and " +
                          std::to_string(r.column_height_m));
  const double half = 0.5 * r.exit_width_m;
  const auto d = static_cast<std::size_t>(f.dim);
  ExitSample s;
  s.time_s = f.time_s;
  // Per grain: its size (area in 2D, volume over a tube's orifice); per band grain: the sums of
  // each velocity component and of its square (y as the downward speed -v_y).
  double size_sum = 0, sum_u = 0, down = 0;
  double sum_v[3] = {0, 0, 0}, sum_v2[3] = {0, 0, 0};
  for (std::size_t i = 0; i < f.size(); ++i) {
    const double dx = f.x[d * i] - r.x_centre_m, y = f.x[d * i + 1] - r.plate_y_m;
    const bool over =
        tube ? std::hypot(dx, f.x[d * i + 2] - r.z_centre_m) < half : std::abs(dx) < half;
    if (!over || y < 0 || y >= r.column_height_m) continue;
    ++s.column_grains;
    const double R = f.radius[i];
    size_sum += tube ? 4.0 / 3.0 * std::numbers::pi * R * R * R : std::numbers::pi * R * R;
    if (y >= r.band_height_m) continue;
    ++s.band_grains;
    for (std::size_t a = 0; a < d; ++a) {
      const double v = f.v[d * i + a];
      sum_v[a] += v;
      sum_v2[a] += v * v;
    }
    sum_u -= f.v[d * i + 1];
    down += std::max(0.0, -f.v[d * i + 1]);
  }
  // The exit's measure: its width (2D) or the orifice's area; the pile fills it at the dense
  // packing.
  const double exit_measure = tube ? std::numbers::pi * half * half : r.exit_width_m;
  const double dense = tube ? r.dense_volume_fraction : r.dense_area_fraction;
  if (s.column_grains > 0) s.pile_height_m = size_sum / (dense * exit_measure);
  if (s.band_grains < r.min_band_grains) return std::nullopt;
  const auto nb = static_cast<double>(s.band_grains);
  s.n_per_m2 = nb / (exit_measure * r.band_height_m);
  s.u_m_s = sum_u / nb;
  // Unbiased variances of each component about its own mean, averaged over the components.
  double var_sum = 0;
  for (std::size_t a = 0; a < d; ++a) var_sum += (sum_v2[a] - sum_v[a] * sum_v[a] / nb) / (nb - 1);
  s.sigma_m_s = std::sqrt(std::max(0.0, var_sum / static_cast<double>(d)));
  s.direct_flux_per_s = down / r.band_height_m;
  return s;
}

}  // namespace granflow::cg
