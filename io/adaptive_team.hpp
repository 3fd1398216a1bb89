// How many threads a run uses, chosen while it runs (issue 17): on a shared machine the second
// core is often busy, and a 2-thread team then runs 2-8x slower than one thread (barriers wait
// on the preempted thread). The run tries its full team and a team of one, each for a short
// probe, keeps the faster, and probes again after a hold or as soon as the kept team slows to
// under `slowdown` of the rate it was chosen at. Results do not depend on the team size
// (ForceBlocks sums in block order), so switching changes no trajectory.
//
// Cost bound: a probe of the worse team lasts probe_s in every probe_s + hold_s; with the
// defaults (0.25 s, 10 s) a team 5x slower than the better one costs under 2% of throughput.
#pragma once

#include <sched.h>

#include <algorithm>
#include <thread>

namespace granflow {

// The cores this process may run on (its affinity mask), not the machine's count.
inline int affinity_cores() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) == 0) return std::max(1, CPU_COUNT(&set));
  return std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

class AdaptiveTeam {
 public:
  struct Policy {
    double probe_s = 0.25;  // wall seconds each team is timed for
    double hold_s = 10;     // wall seconds the faster team is kept before probing again
    double slowdown = 0.7;  // the kept team below this fraction of its chosen rate: probe now
  };
  // `max_threads` 1: always one thread (nothing to choose).
  explicit AdaptiveTeam(int max_threads) : AdaptiveTeam(max_threads, Policy{}) {}
  AdaptiveTeam(int max_threads, Policy p) : max_(std::max(1, max_threads)), p_(p) {}

  int threads() const { return current_; }
  int switches() const { return switches_; }

  // `work` particle-steps were done in `seconds` of wall time with threads().
  void record(double work, double seconds) {
    if (max_ == 1) return;
    work_ += work;
    time_ += seconds;
    if (time_ < p_.probe_s) return;
    const double rate = work_ / time_, window_s = time_;
    work_ = time_ = 0;
    switch (phase_) {
      case Phase::probe_full:
        full_rate_ = rate;
        set(1, Phase::probe_one);
        break;
      case Phase::probe_one:
        one_rate_ = rate;
        choose();
        break;
      case Phase::hold: {
        (current_ == 1 ? one_rate_ : full_rate_) = std::max(rate, 0.0);
        held_ += window_s;
        if (rate < p_.slowdown * chosen_rate_ || held_ >= p_.hold_s) {
          // Time the other team again; the kept one's rate is the one just measured.
          set(current_ == 1 ? max_ : 1, Phase::probe_other);
        }
        break;
      }
      case Phase::probe_other:
        (current_ == 1 ? one_rate_ : full_rate_) = rate;
        choose();
        break;
    }
  }

 private:
  enum class Phase { probe_full, probe_one, hold, probe_other };
  void set(int threads, Phase phase) {
    if (threads != current_) ++switches_;
    current_ = threads;
    phase_ = phase;
  }
  void choose() {
    const bool one = one_rate_ >= full_rate_;
    chosen_rate_ = one ? one_rate_ : full_rate_;
    held_ = 0;
    set(one ? 1 : max_, Phase::hold);
  }

  int max_;
  Policy p_;
  int current_ = max_;
  Phase phase_ = Phase::probe_full;
  double work_ = 0, time_ = 0, held_ = 0;
  double full_rate_ = 0, one_rate_ = 0, chosen_rate_ = 0;
  int switches_ = 0;
};

}  // namespace granflow
