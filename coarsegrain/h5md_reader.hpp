// granflow's H5MD trajectories (dem/h5md_writer.hpp), frame by frame; empty slots (id = -1) are
// dropped.
#pragma once

#include <hdf5.h>

#include <memory>

#include "coarsegrain/frame.hpp"

namespace granflow::cg {

// One of the run's observables (NAME/step, /time and /value), as written.
struct TimeSeries {
  std::vector<long long> step;
  std::vector<double> time_s, value;
};

// The observables of a granflow run file (a whole trajectory, or one `sweep --keep observables`
// left without its frames), read without the frames.
class ObservablesReader {
 public:
  explicit ObservablesReader(const std::string& path);
  ~ObservablesReader();
  ObservablesReader(const ObservablesReader&) = delete;
  ObservablesReader& operator=(const ObservablesReader&) = delete;
  // series/NAME (sampled at the interval the run asked of it) if there is one, else
  // observables/NAME (at the frames); a missing observable, unequal lengths or a time that is
  // not finite or goes backwards is a TrajectoryError naming it.
  TimeSeries observable(const std::string& name) const;
  // The times grains left through the exit (outflow_events/id/time; in files of module
  // version 1, observables/outflow_events/time).
  std::vector<double> outflow_times() const;
  bool has_frames() const;  // particles/all/position is there

 private:
  std::string path_;
  hid_t file_ = -1;
};

class H5mdReader : public TrajectoryReader {
 public:
  explicit H5mdReader(const std::string& path);
  ~H5mdReader() override;
  bool next(Frame& f) override;
  std::vector<double> frame_times() override { return times_; }
  void rewind() override { frame_ = 0; }
  std::string warning() const override { return warning_; }
  std::optional<io::ChannelGeometry> channel() const override { return channel_; }

 private:
  void read_layout();  // the frames' times, steps, shape, box and contact index
  // The frames' elements (id, position, velocity, radius, mass) and the contacts' datasets,
  // each opened and its shape checked once, and a buffer per element for one frame's row.
  struct FrameElements;
  enum Element { kId, kPosition, kVelocity, kRadius, kMass, kElements };
  void read_row(Element e, std::size_t frame);  // into its buffer in elements_
  std::unique_ptr<FrameElements> elements_;
  std::string path_;
  std::string warning_;
  hid_t file_ = -1;
  std::vector<double> times_;
  std::vector<long long> steps_;
  std::size_t frame_ = 0, capacity_ = 0;
  int dim_ = 2;
  std::vector<double> lo_, hi_;
  bool contacts_ = false;
  std::optional<io::ChannelGeometry> channel_;
  std::vector<long long> c_offset_, c_count_;
};

}  // namespace granflow::cg
