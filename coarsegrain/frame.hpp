// One trajectory frame as the coarse-graining module sees it, whatever wrote it.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "io/channel_geometry.hpp"

namespace granflow::cg {

class TrajectoryError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Frame {
  std::int64_t step = 0;
  double time_s = 0;
  int dim = 2;
  std::vector<double> x, v;          // size() * dim, m and m/s
  std::vector<double> radius, mass;  // m, kg
  std::vector<std::int64_t> id;
  std::vector<double> box_lo, box_hi;  // m
  // Contacts, when the trajectory carries them: force on grain contact_id[k] (N) and branch
  // vector (m) from the other centre (or the wall contact point) to its centre; pairs once.
  bool has_contacts = false;
  std::vector<double> contact_force, contact_branch;  // n_contacts * dim
  std::vector<double> contact_centre;                 // n_contacts * dim: centre of the grain
  std::vector<char> contact_wall;                     // 1: a wall contact (branch ends at it)
  std::size_t size() const { return radius.size(); }
  std::size_t contacts() const { return contact_force.size() / static_cast<std::size_t>(dim); }
};

class TrajectoryReader {
 public:
  virtual ~TrajectoryReader() = default;
  // Reads the next frame into f; false at the end of the trajectory.
  virtual bool next(Frame& f) = 0;
  // Times of all frames (a cheap scan), for choosing time windows and blocks.
  virtual std::vector<double> frame_times() = 0;
  virtual void rewind() = 0;
  // How the dimension was decided, for the user ("2D: z = 0 and vz = 0 in every frame");
  // empty when the file states it.
  virtual std::string dimension_note() const { return {}; }
  // Non-empty when the data can be used but deserve a look (a dimension in doubt, a damaged
  // last frame left out).
  virtual std::string warning() const { return {}; }
  // The channel the trajectory was run in, when the file records it (granflow's trajectories);
  // nullopt for a LAMMPS dump, where the user gives the geometry or none is drawn.
  virtual std::optional<io::ChannelGeometry> channel() const { return std::nullopt; }
};

// Frames held in memory (tests, and programs that coarse-grain their own simulation on line).
class MemoryTrajectory : public TrajectoryReader {
 public:
  explicit MemoryTrajectory(std::vector<Frame> frames) : frames_(std::move(frames)) {}
  bool next(Frame& f) override {
    if (k_ >= frames_.size()) return false;
    f = frames_[k_++];
    return true;
  }
  std::vector<double> frame_times() override {
    std::vector<double> t;
    for (const auto& f : frames_) t.push_back(f.time_s);
    return t;
  }
  void rewind() override { k_ = 0; }

 private:
  std::vector<Frame> frames_;
  std::size_t k_ = 0;
};

struct ReaderOptions {
  double dump_dt_s = 0;      // LAMMPS: time = TIMESTEP * dt (required for dumps)
  double density_kg_m3 = 0;  // LAMMPS without a mass (or radius) column: sphere mass from it
  int dimension = 0;         // 0: from the data (LAMMPS: z constant and vz zero: 2D); 2 or 3
  // LAMMPS contact forces (`compute property/local patom1 patom2` + `compute pair/local fx fy
  // [fz]` written by `dump local` at the same steps as the atom dump): the file and the ENTRIES
  // column names of id1, id2, fx, fy[, fz], comma-separated. fx.. is the force on id1 from id2;
  // the branch vector is taken from the atom positions.
  std::string contacts_path;
  std::string contact_columns;
};

// Opens a granflow H5MD trajectory or a LAMMPS/LIGGGHTS text dump, plain or gzip-compressed
// (`dump custom` or `custom/gz` with id, x|xu|xs|xsu, y.., [z..], vx, vy, [vz] and radius and/or
// mass, any column order), chosen by content.
std::unique_ptr<TrajectoryReader> open_trajectory(const std::string& path, const ReaderOptions& o);

}  // namespace granflow::cg
