// Progress reports for long runs: on a terminal one line rewritten in place (sim time, percent,
// ETA, N, outflow rate); otherwise plain lines at a slower cadence, so CI logs stay readable.
#pragma once

#include <chrono>
#include <cstdio>
#include <string>

namespace granflow {

class Progress {
 public:
  Progress(double total_sim_s, double interval_wall_s, std::FILE* out = stderr);
  // Cheap to call often: prints only when the wall-clock interval has passed.
  void update(double sim_s, std::size_t n, double outflow_per_s);
  void finish(double sim_s, std::size_t n, double outflow_per_s);

 private:
  void print(double sim_s, std::size_t n, double outflow_per_s, bool final);
  double total_, interval_;
  std::FILE* out_;
  bool tty_;
  std::chrono::steady_clock::time_point start_, last_;
  bool printed_ = false;
};

}  // namespace granflow
