// Runs a scene: builds the channel, chooses the contact laws once (a std::variant visited outside
// the time loop, so each combination gets its own compiled loop), and drives
// step > boundaries (removal, insertion) > guard > observers > output.
#pragma once

#include <atomic>
#include <cstdint>
#include <iosfwd>
#include <stdexcept>
#include <string>

#include "dem/inflow.hpp"
#include "dem/scene.hpp"
#include "dem/scene_resolve.hpp"

namespace granflow {

// The in-run stability guard stopped the run; the message gives the numbers.
class StabilityError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct RunOptions {
  bool write_output = true;
  std::ostream* log = nullptr;  // set-up lines and warnings; nullptr: silent
  bool progress = true;
  // Set (to the signal number, say) by whoever wants the run to stop: the run checks it at least
  // every 1024 steps, writes a last frame, marks the file "interrupted" and returns. The engine
  // installs no signal handler itself; the command does.
  const std::atomic<int>* stop_request = nullptr;
  // A checkpoint (OUTPUT.checkpoint) to continue from; the scene must be the one made again
  // from the checkpoint's own inputs (read_checkpoint, scene_from_text).
  std::string restart_from;
  // On completion, keep the final state in OUTPUT.end-checkpoint (dem/continuation.hpp), from
  // which a longer run of the same scene can continue.
  bool keep_end_checkpoint = false;
};

struct RunSummary {
  std::string status;  // "complete", "interrupted at ...", or the guard's message
  bool stopped_by_guard = false;
  bool interrupted = false;  // stopped on options.stop_request; the output stays at its partial
  std::string output_path;   // where the trajectory is (the partial name when interrupted)
  std::string checkpoint;    // the checkpoint an interrupted run wrote, to restart from
  std::int64_t steps = 0;
  double sim_time_s = 0, wall_time_s = 0, dt_s = 0;
  double cpu_time_s = 0;  // the process's CPU seconds during the run, over all legs
  std::size_t particles = 0;
  std::int64_t inserted = 0, removed = 0;
  double outflow_rate_per_s = 0;         // over the second half of the run
  double outflow_rate_stderr_per_s = 0;  // from 8 blocks of the second half (NaN if no outflow)
  double achieved_inflow_per_s = 0;      // rate-driven insertions per second of rate-driven inflow
  double queued = 0;                     // grains due but not placed at the end
  double max_overlap_over_radius = 0;    // over all guard checks
  double kinetic_energy_J = 0;
  double particle_steps_per_s = 0;
  std::size_t frames = 0;
};

// Writes the trajectory to `<output.file>.partial` and renames it to output.file when the run
// ends complete or stopped by the guard; an interrupted run leaves it at the partial name, so a
// previous result under the final name survives. Throws io::OutputError when a write fails (the
// partial then holds what was written before the failure).
RunSummary run_scene(const Scene& scene, const RunOptions& options);

}  // namespace granflow
