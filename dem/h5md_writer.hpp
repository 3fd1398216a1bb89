// H5MD 1.1 trajectory writer (https://www.nongnu.org/h5md/h5md.html) with a varying particle
// count: each frame has `capacity` slots, empty ones carry id = -1 (the fill value of id/value),
// and the capacity grows by doubling when needed. Slots are either compact (the grains of a frame
// in its first slots, in id order: small files, but a slot holds different grains over time) or
// by id (slot = grain id: what readers that follow particles by index, MDAnalysis and OVITO
// among them, need). Chunked, shuffled and deflated; flushed after
// every frame, and laid out so that a process killed at any moment leaves a file that opens and
// holds every frame up to the last flush (see crash_safe_fapl). Every HDF5 call is checked: a
// failure throws io::OutputError with the reason.
//
// Layout (granflow module, version 2, for what H5MD does not standardise):
//   h5md/                 version, author, creator, modules/{units, granflow}
//   particles/all/box     dimension, boundary, edges/{step, time, value [frames][D][D]}
//                         (diagonal: the box's edge vectors, a row per frame, as readers that
//                         pair the box with each frame ask); attribute granflow_offset: the
//                         box's lower corner (positions are absolute, not from the corner)
//   particles/all/{position, velocity, angular_velocity, radius, mass, id}/{step, time, value}
//                         step and time hard-linked to position's
//   observables/<name>/{step, time, value}   scalar time series sampled at the frames (a row
//                         per frame, the same steps)
//   series/<name>/{step, time, value}        an observable sampled at its own interval, when
//                         that is not the frame interval
//   outflow_events/{id, velocity}/{step, time, value}   a row per removed grain
//   parameters/scene_given, parameters/scene_resolved   INI text; parameters' attributes: the
//                         channel's geometry (io/channel_geometry.hpp)
//   h5md/granflow_status attribute: "complete" or the reason the run stopped
// Version 1 (before 2026-12) had a time-independent box/edges [D], observables at their own
// intervals and observables/outflow_events/{id, time, velocity}; the readers accept both.
#pragma once

#include <hdf5.h>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "io/channel_geometry.hpp"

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

// The arrays of one frame's slots, owned, and the FrameData that points at them.
struct FrameBuffers {
  std::vector<double> position, velocity, angular_velocity, radius, mass;
  std::vector<std::int64_t> id;
  // `slots` slots of `dim` positions and `spin` spin components, filled with `fill` (id -1).
  FrameBuffers(std::size_t slots, int dim, int spin, double fill)
      : position(slots * dim, fill),
        velocity(slots * dim, fill),
        angular_velocity(slots * spin, fill),
        radius(slots, fill),
        mass(slots, fill),
        id(slots, -1) {}
  FrameData view(std::int64_t step, double time_s, int dim, int spin) const {
    FrameData f;
    f.step = step;
    f.time_s = time_s;
    f.count = radius.size();
    f.dim = dim;
    f.spin_components = spin;
    f.position = position.data();
    f.velocity = velocity.data();
    f.angular_velocity = angular_velocity.data();
    f.radius = radius.data();
    f.mass = mass.data();
    f.id = id.data();
    return f;
  }
};

enum class SlotLayout { compact, by_id };

// Where an observable's rows go: observables/ (at the frames) or series/ (its own interval).
enum class Sampling { at_frames, own_interval };

class H5mdWriter {
 public:
  H5mdWriter(const std::string& path, int dim, std::size_t initial_capacity,
             const std::vector<double>& box_lo, const std::vector<double>& box_hi,
             const std::string& scene_given, const std::string& scene_resolved,
             SlotLayout slots = SlotLayout::compact);
  ~H5mdWriter();
  H5mdWriter(const H5mdWriter&) = delete;
  H5mdWriter& operator=(const H5mdWriter&) = delete;

  void write_frame(const FrameData& f);
  void append_observable(const std::string& name, const std::string& unit, std::int64_t step,
                         double time_s, double value, Sampling sampling = Sampling::at_frames);
  void append_outflow(std::int64_t id, std::int64_t step, double time_s, const double* velocity);
  // Contacts of one frame (granflow module): rows [offset[k], offset[k] + count[k]) of
  // contacts/{id, other, force, branch} belong to frame k (step/time as for the particles).
  // other < 0: a wall, index -1 - other.
  void write_contacts(std::int64_t step, double time_s, std::size_t n, const std::int64_t* id,
                      const std::int64_t* other, const double* force, const double* branch);
  // The channel's geometry as typed attributes of /parameters (io/channel_geometry.hpp).
  void set_channel(const io::ChannelGeometry& g);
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
    std::vector<std::string> series;         // group/name of each observable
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
  // A frame's first f.count slots as given; by id, after laying the grains out by id.
  void write_slots(const FrameData& f);
  void write_frame_by_id(const FrameData& f);

  std::string path_;
  hid_t file_ = -1;
  int dim_;
  std::size_t capacity_;
  std::size_t frames_ = 0;
  hid_t step_ = -1, time_ = -1;
  hid_t pos_ = -1, vel_ = -1, ang_ = -1, rad_ = -1, mass_ = -1, id_ = -1;
  int spin_components_;
  std::map<std::string, Series> series_;  // by "observables/NAME" or "series/NAME"
  hid_t out_step_ = -1, out_time_ = -1, out_id_ = -1, out_vel_ = -1;
  hid_t edges_ = -1;
  std::vector<double> edges_row_;  // the box's D x D edge matrix, written with every frame
  SlotLayout slots_ = SlotLayout::compact;
  hid_t c_step_ = -1, c_time_ = -1, c_offset_ = -1, c_count_ = -1, c_id_ = -1, c_other_ = -1,
        c_force_ = -1, c_branch_ = -1;
  std::size_t contact_frames_ = 0, contact_rows_ = 0;
  std::size_t outflow_rows_ = 0;
  std::size_t last_contacts_ = 0;  // the most contacts of a frame so far
};

}  // namespace granflow
