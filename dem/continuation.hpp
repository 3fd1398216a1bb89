// A finished run continued to a longer duration (`granflow run --continue`, and the sweep's
// --extend-undecided): the longer run starts from the shorter one's end instead of from t = 0.
//
// A run asked to (RunOptions::keep_end_checkpoint) leaves its final state in
// OUTPUT.end-checkpoint beside its trajectory. prepare_continuation copies that trajectory to the
// longer run's partial and writes the longer run's checkpoint from the end state, so the longer
// run is a restart (runner.hpp): it goes on as the longer run made from scratch would, bit for
// bit, because the state after step k does not depend on the run's duration
// (Continuation.AContinuedRunIsTheLongerRunBitForBit in tests/test_restart.cpp).
#pragma once

#include <string>

#include "dem/scene.hpp"

namespace granflow {

// OUTPUT.end-checkpoint, beside the trajectory.
std::string end_checkpoint_path(const std::string& output_file);

// Makes `to` (its output_file the longer run's trajectory) continue the finished run whose
// trajectory is `from_output`: copies it to io::partial_path(to.output_file), then writes
// checkpoint_path(to.output_file), which `granflow run --restart` continues. The new
// checkpoint counts no earlier wall or CPU time: a continued run's cost is its own leg's.
// Throws CheckpointError when there is no end checkpoint, when the scenes differ in anything
// but run.duration_s and what only watches the run (output.file, run.progress_interval_s,
// run.checkpoint_interval_s; the message names the first key that differs), or when `to` is not
// longer than the run it continues; io::OutputError when a file cannot be written (nothing is
// then left that a restart would take up).
void prepare_continuation(const std::string& from_output, const Scene& to);

}  // namespace granflow
