// Who does which force blocks in a step, and what the team shares to decide a rebuild: one slot
// per thread for its largest displacement since the last build, each thread's busy time for the
// next split of the blocks, and the barrier that a team of one skips. The split never changes a
// result (ForceBlocks::plan), only who waits.
#pragma once

#include <algorithm>
#include <cstdint>
#include <utility>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "dem/force_blocks.hpp"

namespace granflow {

// Below this many particles the loops run on one thread: fork/join costs more than it saves.
inline constexpr std::size_t kParallelThreshold = 1024;

class ThreadPlan {
 public:
  // Before a parallel region of `parallel` (or one) threads: fresh slots; a new team size
  // forgets the thread speeds measured for the old one.
  void reset(bool parallel) {
#ifdef _OPENMP
    const int threads = parallel ? omp_get_max_threads() : 1;
#else
    (void)parallel;
    const int threads = 1;
#endif
    displacement_slot_.assign(static_cast<std::size_t>(threads) * kSlotStride, 0.0);
    if (threads != planned_threads_) thread_speed_.clear();
    planned_threads_ = threads;
    busy_slot_.assign(displacement_slot_.size(), 0.0);
  }
  int planned_threads() const {
    return planned_threads_;
  }
  // Splits the blocks for the planned team by the speeds measured (ForceBlocks::plan).
  void plan(ForceBlocks& blocks) const {
    blocks.plan(planned_threads_, thread_speed_);
  }
  void forget_speeds() {
    thread_speed_.clear();
  }

  // This thread's slot for its largest squared displacement since the last build: written by
  // its thread before a barrier, read by all after it.
  double& displacement_slot() {
    return displacement_slot_[thread() * kSlotStride];
  }
  double largest_displacement2() const {
    double m = 0.0;
    for (int t = 0; t < team(); ++t)
      m = std::max(m, displacement_slot_[static_cast<std::size_t>(t) * kSlotStride]);
    return m;
  }

  // Only a team has a split to balance: a single thread (small systems, whose step can be
  // shorter than two clock reads) is not timed.
  bool timed() const {
    return planned_threads_ > 1;
  }
  static double wall_clock_s() {
#ifdef _OPENMP
    return omp_get_wtime();
#else
    return 0.0;
#endif
  }
  // Each thread's time in the force and integration loops of the last advance, before it waits:
  // with the work its run held, how fast its core went, for the next split.
  void record_busy_time(double busy_s) {
    const std::size_t t = thread();
    if (team() == planned_threads_ && t < busy_slot_.size() / kSlotStride)
      busy_slot_[t * kSlotStride] = busy_s;
  }
  void update_speeds(const ForceBlocks& blocks) {
    const int threads = planned_threads_;
    if (threads < 2 || static_cast<int>(busy_slot_.size() / kSlotStride) != threads) return;
    std::vector<double> speed(static_cast<std::size_t>(threads), 0.0);
    for (int t = 0; t < threads; ++t) {
      const double busy = busy_slot_[static_cast<std::size_t>(t) * kSlotStride];
      const double work = blocks.planned_work(t);
      // Too little to time (a few steps, or an empty run): keep the last estimate.
      if (!(busy > 1e-4) || !(work > 0)) return;
      speed[static_cast<std::size_t>(t)] = work / busy;
    }
    thread_speed_ = std::move(speed);
  }

  // The runtime's barrier, skipped by a team of one: a step of a few thousand grains on one
  // thread ran 5% faster without its two crossings (18.0 against 19.0 ns per particle-step
  // on the poured pile).
  static void team_barrier() {
#ifdef _OPENMP
    if (omp_get_num_threads() > 1) {
#pragma omp barrier
    }
#endif
  }

  // This thread's run of blocks; all of them outside a parallel region.
  static std::pair<std::uint32_t, std::uint32_t> my_blocks(const ForceBlocks& blocks) {
    return blocks.range(static_cast<int>(thread()), team());
  }

 private:
  static std::size_t thread() {
#ifdef _OPENMP
    return static_cast<std::size_t>(omp_get_thread_num());
#else
    return 0;
#endif
  }
  static int team() {
#ifdef _OPENMP
    return omp_get_num_threads();
#else
    return 1;
#endif
  }

  // Slots a cache line apart.
  static constexpr std::size_t kSlotStride = 8;
  int planned_threads_ = 1;  // team size the block split was planned for
  std::vector<double> displacement_slot_;
  std::vector<double> busy_slot_;
  std::vector<double> thread_speed_;  // work per second of each thread in the last advance
};

}  // namespace granflow
