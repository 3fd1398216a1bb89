// Per-frame exit samples for the pile calibration, from trajectories or from the samples CSV
// that `granflow fit pile --samples-csv` writes.
#pragma once

#include <boost/program_options.hpp>
#include <string>
#include <vector>

#include "coarsegrain/exit_sampler.hpp"
#include "coarsegrain/frame.hpp"
#include "theory/pile_calibration.hpp"

namespace granflow::app {

struct PileSampleSet {
  std::vector<theory::PileSample> samples;  // what the calibration fits
  std::vector<cg::ExitSample> kept;         // the same frames with their measured flux
  std::size_t frames = 0, skipped = 0;      // frames read from `from` on; too few grains in band
  double exit_width_m = 0;                  // the exit all the set's files share
  // Sampled over a tube's circular orifice (3D; the trajectories' channel record, or the
  // caller's word for a samples CSV) rather than an exit slot's strip: the model's dimension.
  bool tube = false;
  int dimension() const { return tube ? 3 : 2; }
  double band_height_m = 0;  // the exit band the trajectories were sampled over (0: none read)
};

// The density column of a samples CSV (and of fit pile's curves CSV): n per m^2 over a slot's
// strip, per m^3 over a tube's orifice. Samples CSV written before 2026-12-21 named a tube's
// density per m^3 n_per_m2; add_pile_samples still reads them.
inline const char* density_column(int dimension) {
  return dimension == 3 ? "n_per_m3" : "n_per_m2";
}

// Which region options the user gave; the others come from each trajectory's channel record.
struct RegionGiven {
  bool exit_width = false, x_centre = false, plate_y = false;
  // Without --band the band is two grain diameters, four times the largest radius of a
  // trajectory's first frame with grains (4 mm for the paper's grains, 1.1 mm for the
  // experiment's beads; the default of study::scene_exit_region).
  bool band = false;
  std::string exit_option = "--exit-width";  // how the user gives it, for messages
};
RegionGiven region_given(const boost::program_options::variables_map& vm);

// Appends the frames at t >= from_s of `path`: a samples CSV when `samples_csv`, else a
// trajectory (granflow H5MD or LAMMPS dump) sampled over `region`. A granflow trajectory's own
// channel fills what `given` lacks, and a given option that disagrees with it is an error naming
// both values (std::invalid_argument); without a record (LAMMPS dumps, samples CSV) the exit
// width must be given, and a samples CSV is over a tube's orifice when `region.tube`. Every file
// of a set must have the same exit, and all or none must be over a tube's orifice.
void add_pile_samples(const std::string& path, bool samples_csv, const cg::ExitRegion& region,
                      const RegionGiven& given, const cg::ReaderOptions& reader, double from_s,
                      PileSampleSet& out);

// The measured downward flux against pile height, in bins of h (bins with at least min_frames
// frames): its largest bin mean, that bin's standard error and centre. Runs whose piles never
// grew past the maximum (an inflow the source cannot raise above Q_max) leave the peak in the
// highest sampled bin (at_edge): the value is then a lower bound of Q_max, not a measurement.
// The largest of the bin means is biased upwards by their noise, by about one standard error.
struct MeasuredPeak {
  bool found = false;  // some bin with min_frames frames has a flux above 0
  double flux_per_s = 0, error_per_s = 0, h_m = 0;
  bool at_edge = false;
};
MeasuredPeak measured_peak_flux(const std::vector<cg::ExitSample>& kept, double bin_m = 2.5e-3,
                                std::size_t min_frames = 10);

// The options that place the exit region (all but the exit width, which each command asks for
// in its own way), with the region's defaults; fit pile and fit pile-exits share them.
boost::program_options::options_description exit_region_options(cg::ExitRegion& region);

}  // namespace granflow::app
