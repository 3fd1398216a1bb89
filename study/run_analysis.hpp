// What a sweep keeps of one finished run: its observables read back from the trajectory and
// classified (study/classifier.hpp), with the pile above the exit measured on its frames.
#pragma once

#include <string>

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

// Reads `trajectory` (a granflow H5MD file the scene wrote) and classifies it. The exit region
// comes from the scene (centred exit of channel.exit_width_m in a channel.width_m channel, the
// plate at y = 0: dem/channel.hpp). Throws cg::TrajectoryError for a file it cannot read.
RunAnalysis analyse_run(const std::string& trajectory, const Scene& scene,
                        const ClassifierRule& rule);

}  // namespace granflow::study
