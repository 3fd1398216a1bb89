// Frames read ahead on a thread of their own while the caller deposits the previous ones: the
// reader (HDF5 and inflate, or a dump's text) and the deposit are about equal halves of a
// coarse-graining (bench/README.md), so two cores take up to half the time off it. The frames
// come in the reader's order and the deposit is the caller's as before: the fields are the same
// bits on one thread or two.
//
// The two threads meet only at a queue of a few frames, waiting on a condition variable, never
// spinning; when the queue is empty while the reading thread is not reading, the caller reads
// the next frame itself. And the caller times its frames with the reading thread and without
// it (io/adaptive_team.hpp, the engine's choice of team): when the other core is busy and the
// reading thread waits for it while holding the reader, reading and depositing in turn is kept,
// and tried against two threads again later.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

#include "coarsegrain/frame.hpp"
#include "io/adaptive_team.hpp"

namespace granflow::cg {

class FramePipeline {
 public:
  // threads = 1: next() reads in the caller's thread; 2: a reading thread keeps up to `depth`
  // frames ready. The reader is used only by that thread until the pipeline is destroyed.
  FramePipeline(TrajectoryReader& reader, int threads, std::size_t depth = 4);
  ~FramePipeline();
  FramePipeline(const FramePipeline&) = delete;
  FramePipeline& operator=(const FramePipeline&) = delete;

  // The next frame into f (its storage is recycled for a later frame); false at the end.
  // Rethrows, in the caller's thread, what the reader threw.
  bool next(Frame& f);

 private:
  void read_ahead();
  // The reader's next frame; false at the end or when it threw (`error` then holds it).
  bool read_one(Frame& f, std::exception_ptr& error);

  using Clock = std::chrono::steady_clock;
  TrajectoryReader& reader_;
  AdaptiveTeam team_;  // 2: the reading thread reads ahead; 1: the caller reads
  Clock::time_point last_call_{};
  std::size_t last_particles_ = 0;
  std::mutex read_m_;  // held while the reader reads a frame and queues it: one at a time
  std::mutex m_;       // the queue and the flags below
  std::condition_variable ready_, room_;
  std::deque<Frame> full_;    // read, in order, not yet taken
  std::vector<Frame> spare_;  // storage handed back by next()
  std::size_t depth_;
  bool ended_ = false, stop_ = false;
  bool solo_ = false;  // the caller reads; the reading thread waits
  std::exception_ptr error_;
  std::thread thread_;
};

}  // namespace granflow::cg
