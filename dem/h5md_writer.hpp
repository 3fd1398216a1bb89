// H5MD 1.1 trajectory writer (https://www.nongnu.org/h5md/h5md.html) with a varying particle
// count: each frame has `capacity` slots, empty ones carry id = -1 (the fill value of id/value),
// and the capacity grows by doubling when needed. Chunked, shuffled and deflated; flushed after
// every frame, and laid out so that a process killed at any moment leaves a file that opens and
// holds every frame up to the last flush (see crash_safe_fapl). Every HDF5 call is checked: a
// failure throws io::OutputError with the reason.
//
// Layout (granflow module, version 1, for what H5MD does not standardise):
//   h5md/                 version, author, creator, modules/{units, granflow}
//   particles/all/box     dimension, boundary, edges
//   particles/all/{position, velocity, angular_velocity, radius, mass, id}/{step, time, value}
//                         step and time hard-linked to position's
//   observables/<name>/{step, time, value}   scalar time series
//   observables/outflow_events/{id, time, velocity}   one row per removed grain (granflow)
//   parameters/scene_given, parameters/scene_resolved   INI text
//   h5md/granflow_status attribute: "complete" or the reason the run stopped
#pragma once

#include <hdf5.h>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace granflow {

struct FrameData {
  std::int64_t step = 0;
  double time_s = 0;
  std::size_t count = 0;
  int dim = 2;
  int spin_components = 1;
  const double* position = nullptr;          // count * dim
  const double* velocity = nullptr;          // count * dim
  const double* angular_velocity = nullptr;  // count * spin_components
  const double* radius = nullptr;            // count
  const double* mass = nullptr;              // count
  const std::int64_t* id = nullptr;          // count
};

class H5mdWriter {
 public:
  H5mdWriter(const std::string& path, int dim, std::size_t initial_capacity,
             const std::vector<double>& box_lo, const std::vector<double>& box_hi,
             const std::string& scene_given, const std::string& scene_resolved);
  ~H5mdWriter();
  H5mdWriter(const H5mdWriter&) = delete;
  H5mdWriter& operator=(const H5mdWriter&) = delete;

  void write_frame(const FrameData& f);
  void append_observable(const std::string& name, const std::string& unit, std::int64_t step,
                         double time_s, double value);
  void append_outflow(std::int64_t id, double time_s, const double* velocity);
  // Contacts of one frame (granflow module): rows [offset[k], offset[k] + count[k]) of
  // contacts/{id, other, force, branch} belong to frame k (step/time as for the particles).
  // other < 0: a wall, index -1 - other.
  void write_contacts(std::int64_t step, double time_s, std::size_t n, const std::int64_t* id,
                      const std::int64_t* other, const double* force, const double* branch);
  void set_status(const std::string& status);
  void flush();
  // Closes the file; throws io::OutputError when the last writes or the close failed.
  void close();
  // Closes whatever is open and ignores errors: for a file that already failed.
  void abandon() noexcept;

  // How much of each series is written: what a checkpoint records, and what a resumed writer
  // cuts the file back to (rows written after the checkpoint are written again).
  struct Counts {
    std::uint64_t frames = 0, outflow_rows = 0, contact_frames = 0, contact_rows = 0,
                  last_contacts = 0;
    std::vector<std::string> series;         // observable names
    std::vector<std::uint64_t> series_rows;  // rows of each
  };
  Counts counts() const;
  // Reopens the trajectory a checkpointed run was writing, cut back to `c`.
  H5mdWriter(const std::string& path, int dim, const Counts& c);

  std::size_t frames() const { return frames_; }
  std::size_t capacity() const { return capacity_; }

 private:
  struct Series {
    hid_t step = -1, time = -1, value = -1;
    std::size_t n = 0;
  };
  void create(const std::string& path, const std::vector<double>& box_lo,
              const std::vector<double>& box_hi, const std::string& scene_given,
              const std::string& scene_resolved);
  static hid_t crash_safe_fapl();
  void resume(const Counts& c);
  std::uint64_t bytes_until_next_flush() const;
  void grow_capacity(std::size_t needed);

  std::string path_;
  hid_t file_ = -1;
  int dim_;
  std::size_t capacity_;
  std::size_t frames_ = 0;
  hid_t step_ = -1, time_ = -1;
  hid_t pos_ = -1, vel_ = -1, ang_ = -1, rad_ = -1, mass_ = -1, id_ = -1;
  int spin_components_;
  std::map<std::string, Series> series_;
  hid_t out_id_ = -1, out_time_ = -1, out_vel_ = -1;
  hid_t c_step_ = -1, c_time_ = -1, c_offset_ = -1, c_count_ = -1, c_id_ = -1, c_other_ = -1,
        c_force_ = -1, c_branch_ = -1;
  std::size_t contact_frames_ = 0, contact_rows_ = 0;
  std::size_t outflow_rows_ = 0;
  std::size_t last_contacts_ = 0;  // the most contacts of a frame so far
};

}  // namespace granflow
