#include "dem/continuation.hpp"

#include <cstdio>
#include <filesystem>
#include <system_error>

#include "dem/checkpoint.hpp"
#include "io/output_file.hpp"

namespace granflow {

namespace {

// Keys a run may change when it continues another: its length, and what only watches it.
bool may_differ(const std::string& key) {
  return key == "run.duration_s" || key == "output.file" || key == "run.progress_interval_s" ||
         key == "run.checkpoint_interval_s";
}

std::string value_or_none(const Scene& s, const std::string& key) {
  const auto it = s.values.find(key);
  return it == s.values.end() ? "(not set)" : it->second;
}

}  // namespace

std::string end_checkpoint_path(const std::string& output_file) {
  return output_file + ".end-checkpoint";
}

void prepare_continuation(const std::string& from_output, const Scene& to) {
  const std::string end = end_checkpoint_path(from_output);
  if (!std::filesystem::exists(end))
    throw CheckpointError("'" + from_output + "' cannot be continued: it has no end checkpoint '" +
                          end + "' (a run keeps one with granflow run --end-checkpoint)");
  Checkpoint ck = read_checkpoint(end);
  const Scene from = scene_from_text(ck.scene_text, ck.overrides, ck.scene_origin);
  for (const auto& [key, value] : from.values)
    if (!may_differ(key) && value_or_none(to, key) != value)
      throw CheckpointError("'" + from_output + "' cannot be continued as '" + to.output_file +
                            "': " + key + " is " + value + " there and " + value_or_none(to, key) +
                            " here (only run.duration_s may change)");
  for (const auto& [key, value] : to.values)
    if (!may_differ(key) && !from.values.count(key))
      throw CheckpointError("'" + from_output + "' cannot be continued as '" + to.output_file +
                            "': " + key + " is not set there");
  // Half a step: the shorter run ended on its last step, a hair off its nominal duration.
  if (!(to.duration_s > ck.sim_time_s + 0.5 * to.dt_s))
    throw CheckpointError("'" + from_output + "' ended at t = " + std::to_string(ck.sim_time_s) +
                          " s: a run continuing it needs run.duration_s above that, not " +
                          std::to_string(to.duration_s));
  const std::string partial = io::partial_path(to.output_file);
  const std::string checkpoint = checkpoint_path(to.output_file);
  // A checkpoint left from an earlier attempt would take up whatever the copy leaves.
  std::remove(checkpoint.c_str());
  std::error_code ec;
  std::filesystem::copy_file(from_output, partial,
                             std::filesystem::copy_options::overwrite_existing, ec);
  if (ec) {
    std::remove(partial.c_str());
    throw io::OutputError("copying '" + from_output + "' to '" + partial + "': " + ec.message());
  }
  try {
    write_checkpoint(checkpoint, to, partial, ck.sim_time_s, 0, 0, ck.state);
  } catch (...) {
    std::remove(partial.c_str());
    throw;
  }
}

}  // namespace granflow
