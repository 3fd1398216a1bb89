#include "coarsegrain/frame_pipeline.hpp"

#include <algorithm>
#include <utility>

#include "io/hdf5_errors.hpp"

namespace granflow::cg {

namespace {
// A frame takes about a millisecond to read and deposit (bench/README.md): probes of 0.05 s time
// tens of frames; a 15 s run's 1500 frames take about a second, so the hold is 2 s.
constexpr AdaptiveTeam::Policy kPipelinePolicy{0.05, 2.0, 0.7};
}  // namespace

FramePipeline::FramePipeline(TrajectoryReader& reader, int threads, std::size_t depth)
    : reader_(reader),
      team_(threads >= 2 ? 2 : 1, kPipelinePolicy),
      depth_(std::max<std::size_t>(1, depth)) {
  if (threads >= 2) thread_ = std::thread([this] { read_ahead(); });
}

FramePipeline::~FramePipeline() {
  if (!thread_.joinable()) return;
  {
    std::lock_guard<std::mutex> lock(m_);
    stop_ = true;
  }
  room_.notify_all();
  thread_.join();
}

bool FramePipeline::read_one(Frame& f, std::exception_ptr& error) {
  try {
    return reader_.next(f);
  } catch (...) {
    error = std::current_exception();
    return false;
  }
}

void FramePipeline::read_ahead() {
  // HDF5's error printing is a setting of each thread (a thread-safe build): this one follows
  // the caller's, so a reader's handled failures stay as quiet as on the caller's thread.
  io::set_hdf5_diagnostics(io::hdf5_diagnostics());
  for (;;) {
    Frame f;
    {
      std::unique_lock<std::mutex> lock(m_);
      room_.wait(lock, [&] { return stop_ || ended_ || (!solo_ && full_.size() < depth_); });
      if (stop_ || ended_) return;
      if (!spare_.empty()) {
        f = std::move(spare_.back());
        spare_.pop_back();
      }
    }
    std::lock_guard<std::mutex> reading(read_m_);
    {
      std::lock_guard<std::mutex> lock(m_);
      if (stop_ || ended_) return;  // the caller read to the end itself meanwhile
    }
    std::exception_ptr error;
    const bool more = read_one(f, error);
    {
      std::lock_guard<std::mutex> lock(m_);
      if (more) {
        full_.push_back(std::move(f));
      } else {
        ended_ = true;
        error_ = error;
      }
    }
    ready_.notify_one();
    if (!more) return;
  }
}

bool FramePipeline::next(Frame& f) {
  if (!thread_.joinable()) return reader_.next(f);
  // The caller's cycle since its last call (its deposit, and the wait or the read for this
  // frame) times the way the last frame came.
  const Clock::time_point now = Clock::now();
  if (last_particles_ > 0)
    team_.record(static_cast<double>(last_particles_),
                 std::chrono::duration<double>(now - last_call_).count());
  last_call_ = now;
  const bool solo = team_.threads() == 1;
  std::unique_lock<std::mutex> lock(m_);
  if (solo != solo_) {
    solo_ = solo;
    room_.notify_all();
  }
  for (;;) {
    if (!full_.empty()) {
      spare_.push_back(std::move(f));
      f = std::move(full_.front());
      full_.pop_front();
      last_particles_ = f.size() + 1;
      lock.unlock();
      room_.notify_one();
      return true;
    }
    if (ended_) {
      if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
      return false;
    }
    // Nothing ready. If the reading thread is not reading (its core taken by another process,
    // say), this thread reads the next frame itself rather than wait: frames are read under
    // read_m_ and queued before it is released, so an empty queue under it means this is the
    // next frame in order.
    lock.unlock();
    std::unique_lock<std::mutex> reading(read_m_, std::defer_lock);
    if (solo)
      reading.lock();  // the reading thread finishes and queues the frame it is reading
    else
      reading.try_lock();
    lock.lock();
    if (!reading.owns_lock()) {
      ready_.wait(lock, [&] { return !full_.empty() || ended_; });
      continue;
    }
    if (!full_.empty() || ended_) continue;
    lock.unlock();
    std::exception_ptr error;
    const bool more = read_one(f, error);
    if (more) {
      last_particles_ = f.size() + 1;
      return true;
    }
    lock.lock();
    ended_ = true;
    error_ = error;
    reading.unlock();
    room_.notify_all();  // the reading thread, waiting for room, sees the end
  }
}

}  // namespace granflow::cg
