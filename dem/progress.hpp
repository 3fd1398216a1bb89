// Progress reports for long runs: on a terminal one line rewritten in place (sim time, percent,
// ETA, N, outflow rate); otherwise plain lines at a slower cadence, so CI logs stay readable.
#pragma once

#include <chrono>
#include <cstdio>
#include <string>

namespace granflow {

// Seconds left at the rate of the simulated time done in this leg (from start_sim_s, over
// leg_wall_s); 0 when nothing is left, < 0 when no time has been simulated yet to give a rate.
double eta_seconds(double total_sim_s, double start_sim_s, double sim_s, double leg_wall_s);

class Progress {
 public:
  // A run continued from a checkpoint starts at start_sim_s, wall_before_s into its wall time:
  // the wall shown counts every leg, the ETA is at this leg's rate.
  Progress(double total_sim_s, double interval_wall_s, std::FILE* out = stderr,
           double start_sim_s = 0, double wall_before_s = 0);
  // Cheap to call often: prints only when the wall-clock interval has passed.
  void update(double sim_s, std::size_t n, double outflow_per_s);
  void finish(double sim_s, std::size_t n, double outflow_per_s);

 private:
  void print(double sim_s, std::size_t n, double outflow_per_s, bool final);
  double total_, interval_, start_sim_, wall_before_;
  std::FILE* out_;
  bool tty_;
  std::chrono::steady_clock::time_point start_, last_;
  bool printed_ = false;
};

}  // namespace granflow
