// What a sweep keeps of one finished run: its observables read back from the trajectory and
// classified (study/classifier.hpp), with the pile above the exit measured on its frames.
#pragma once

#include <string>

#include "coarsegrain/exit_sampler.hpp"
#include "dem/scene.hpp"
#include "study/classifier.hpp"

namespace granflow::study {

struct RunAnalysis {
  Classification state;
  double pile_height_m = -1;  // dense pile top (cg::dense_pile_top), mean over the window's
                              // frames; -1: no frame in the window
  std::size_t pile_frames = 0;
  long long steps = 0;
};

// The region over the scene's exit (cg::exit_region of its channel) with bands two grain
// diameters tall: 4 mm in the paper's 2D channel (ExitRegion's default band), 1.1 mm over the
// experiment's beads. Whether the scene's exit can be sampled at all: in 2D and over a tube's
// orifice (a 3D slot's exit is not a strip of the plane).
cg::ExitRegion scene_exit_region(const Scene& scene);
bool exit_is_sampled(const Scene& scene);

// Reads `trajectory` (a granflow H5MD file the scene wrote) and classifies it. The exit region
// comes from the scene (centred exit of channel.exit_width_m in a channel.width_m channel, the
// plate at y = 0: dem/channel.hpp). A file whose frames were dropped since it was first analysed
// (`sweep --keep observables`) is classified with `stored_pile_height_m`, the pile measured then
// (-1: none). Throws cg::TrajectoryError for a file it cannot read.
RunAnalysis analyse_run(const std::string& trajectory, const Scene& scene,
                        const ClassifierRule& rule, double stored_pile_height_m = -1);

}  // namespace granflow::study
