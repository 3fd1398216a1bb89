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
};

// Appends the frames at t >= from_s of `path`: a samples CSV when `samples_csv`, else a
// trajectory (granflow H5MD or LAMMPS dump) sampled over `region`.
void add_pile_samples(const std::string& path, bool samples_csv, const cg::ExitRegion& region,
                      const cg::ReaderOptions& reader, double from_s, PileSampleSet& out);

// The options that place the exit region (all but the exit width, which each command asks for
// in its own way), with the region's defaults; fit pile and fit pile-exits share them.
boost::program_options::options_description exit_region_options(cg::ExitRegion& region);

}  // namespace granflow::app
