// The state just above a channel's exit, frame by frame, for calibrating the pile-height model
// (theory/pile_calibration.hpp). 2D, or 3D over a tube's orifice.
//
// Regions (x measured across the channel, y up, the plate at plate_y):
//   band:   |x - x_centre| < D/2, plate_y <= y < plate_y + band_height  (the exit's mouth)
//   column: |x - x_centre| < D/2, plate_y <= y < plate_y + column_height (what sits above it)
// From the band: number density n = N_band / (D band_height), the downward mean speed
// u = <-v_y>, the per-component spread sigma = sqrt((var v_x + var v_y) / 2), and the direct
// downward flux q = sum max(0, -v_y) / band_height (grains/s through the exit line, the number
// flux the effusion formula models). From the column: the pile height as an accumulated count,
// h = N_column pi <R^2> / (phi_dense D), the height the column's grains would fill at the dense
// packing phi_dense.
// Over a tube's orifice (3D) the regions are cylinders of the orifice's diameter about the tube's
// axis: n is per volume, N_band / (pi D^2/4 band_height), sigma averages the three components'
// variances, and h = N_column 4/3 pi <R^3> / (phi_dense pi D^2/4) at the spheres' packing.
#pragma once

#include <limits>
#include <optional>

#include "coarsegrain/frame.hpp"
#include "io/channel_geometry.hpp"

namespace granflow::cg {

struct ExitRegion {
  // From the trajectory's channel record (io/channel_geometry.hpp), else given: no default, so
  // no second copy of a channel's geometry lives here.
  double x_centre_m = std::numeric_limits<double>::quiet_NaN();
  double exit_width_m = 0.0;
  double plate_y_m = 0.0;
  double band_height_m = 4e-3;    // own choice: two grain diameters of the paper
  double column_height_m = 0.05;  // own choice: well above the piles the paper shows
  // Random close packing of monodisperse discs (Berryman, PRA 27, 1053 (1983): 0.82).
  double dense_area_fraction = 0.82;
  // A tube (3D, io::ChannelGeometry::shape): the regions are cylinders of the orifice's radius
  // about the axis (x_centre_m, z_centre_m) instead of strips; their packing is measured as a
  // volume fraction against random close packing of monodisperse spheres (Scott & Kilgour,
  // J. Phys. D 2, 863 (1969): 0.637).
  bool tube = false;
  double z_centre_m = std::numeric_limits<double>::quiet_NaN();
  double dense_volume_fraction = 0.637;
  std::size_t min_band_grains = 3;  // fewer: no spread to measure, the frame is skipped
};

// The region over a channel's exit: centre, width and plate from the channel record (and for a
// tube its axis); the band and column keep their defaults.
ExitRegion exit_region(const io::ChannelGeometry& channel);

// The exit band for grains up to this radius: two diameters (4 mm for the paper's grains, 1.1 mm
// over the experiment's beads), for a sweep's runs and for fit pile alike.
inline double exit_band_for_radius(double max_radius_m) {
  return 4 * max_radius_m;
}

struct ExitSample {
  double time_s = 0;
  std::size_t band_grains = 0, column_grains = 0;
  double pile_height_m = 0;
  // n_per_m2: grains per m^2 (2D) or per m^3 (a tube; the name is the 2D one, kept for the
  // samples CSV's column).
  double n_per_m2 = 0, u_m_s = 0, sigma_m_s = 0;
  double direct_flux_per_s = 0;
};

// The top of the dense pile over the exit: in bins band_height_m tall and the exit's width wide,
// a bin is dense when its area fraction (sum of pi R^2 of the grains centred in it over its
// area) is at least half of dense_area_fraction; scanning up from the first dense bin that
// begins within one exit width of the plate (below it the grains leaving through the exit are
// sparse even under a full column), the lower edge of the first bin that is not; 0 with no such
// bin, `up_to_m` above the plate at most. Unlike pile_height_m of ExitSample, grains falling
// through the column do not add to it: it is 0 over an exit that no pile covers. 2D, or 3D over a
// tube's orifice (bins are discs of the orifice's diameter; volume fractions against
// dense_volume_fraction).
double dense_pile_top(const Frame& f, const ExitRegion& r, double up_to_m);

// nullopt when the band holds fewer than min_band_grains. Throws TrajectoryError for a 3D slot's
// frame or a region that does not make sense (the message names the value).
std::optional<ExitSample> sample_exit(const Frame& f, const ExitRegion& r);

}  // namespace granflow::cg
