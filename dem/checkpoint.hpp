// Checkpoint files: the complete state of a run (StateArchive) with the scene's inputs and the
// trajectory it was writing, in HDF5 (h5dump shows it), written through a partial name and an
// atomic rename so a kill during the write leaves the previous checkpoint.
#pragma once

#include <string>
#include <vector>

#include "dem/scene.hpp"
#include "dem/state_archive.hpp"

namespace granflow {

// OUTPUT.checkpoint, beside the trajectory.
std::string checkpoint_path(const std::string& output_file);

struct Checkpoint {
  std::string scene_text, scene_origin;
  std::vector<std::string> overrides;
  std::string trajectory;  // the partial trajectory the run was writing
  double sim_time_s = 0;
  // Wall seconds the run had taken when the checkpoint was written, over all its legs; < 0 in
  // checkpoints written before 2026-12-21, which did not record it.
  double wall_time_s = -1;
  // CPU seconds of the run's process over all its legs (user + system, all threads); < 0 in
  // checkpoints written before 2026-12-21 (sitting 20), which did not record it.
  double cpu_time_s = -1;
  StateArchive state{StateArchive::Mode::restore};
};

// Throws io::OutputError when the write fails (the previous checkpoint is then kept).
void write_checkpoint(const std::string& path, const Scene& s, const std::string& trajectory,
                      double sim_time_s, double wall_time_s, double cpu_time_s,
                      const StateArchive& state);
// Throws CheckpointError naming what is missing or unreadable.
Checkpoint read_checkpoint(const std::string& path);

}  // namespace granflow
