// What a LAMMPS dump does not say about its run: the channel and the time step. `granflow export
// lammps` writes them beside the dump it asks LAMMPS for (DUMP.granflow, key = value lines), and
// the dump reader takes them from there, so `granflow cg` and `fit pile` read an exported run's
// dump as they read granflow's own trajectories.
#pragma once

#include <optional>
#include <string>

#include "io/channel_geometry.hpp"

namespace granflow::cg {

struct DumpSidecar {
  io::ChannelGeometry channel;
  double timestep_s = 0;  // time = TIMESTEP * timestep_s
};

std::string sidecar_path(const std::string& dump_path);  // DUMP.granflow

// The text of a sidecar (written by the exporter through io's atomic output).
std::string sidecar_text(const DumpSidecar& s);

// The sidecar beside `dump_path`, nullopt when there is none. Throws TrajectoryError naming the
// file and line of a malformed, unknown, missing or out-of-range entry.
std::optional<DumpSidecar> read_sidecar(const std::string& dump_path);

}  // namespace granflow::cg
