// One finished point of a sweep, as the sweep keeps it: a small text file per point
// (DIR/runs/NAME.row, written whole or not at all), from which the sweep's table is made again
// after every point, and by which a restarted sweep knows the point is done.
#pragma once

#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace granflow::study {

struct PointRecord {
  std::string name;           // file stem under DIR/runs/
  std::string scene_key;      // hex_key(scene_key(resolved scene))
  int scene_key_version = 1;  // kSceneKeyVersion when made; records without one are 1
  std::vector<std::pair<std::string, std::string>> varied;
  unsigned long long seed = 0;
  // How the run ended: "complete", or "stopped by the stability guard" (the reason says why).
  std::string run_status = "complete";
  std::string state = "undecided";  // dilute | dense | undecided
  std::string reason;
  double duration_s = 0, window_from_s = 0, window_to_s = 0;
  double outflow_per_s = 0, outflow_stderr_per_s = 0;
  double inflow_per_s = 0, inflow_stderr_per_s = 0;
  double growth_per_s = 0, growth_stderr_per_s = 0;
  double final_count = 0;
  double pile_height_m = -1;  // -1: not measured
  double wall_time_s = 0;
  // CPU seconds of the run's process over its legs: its cost whatever else ran beside it. NaN
  // where unrecorded (records before 2026-12-21, sitting 20; a leg continued from a checkpoint
  // that did not record it).
  double cpu_time_s = std::numeric_limits<double>::quiet_NaN();
  long long steps = 0;
  std::string trajectory;  // file name under DIR/runs/, empty when not kept
  // The classifier's rule the state was given by (describe_rule): empty for a guard's stop and
  // in records made before 2026-12-21, which did not keep it.
  std::string rule;
};

// A double as text that reads back to the same double (17 significant digits).
std::string exact_text(double v);

// Writes `path` through its partial name (io/output_file.hpp); throws io::OutputError.
void write_record(const std::string& path, const PointRecord& r);
// Throws std::runtime_error naming the file and line for a record it cannot read.
PointRecord read_record(const std::string& path);

}  // namespace granflow::study
