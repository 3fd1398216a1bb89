// The channel a run simulated, as typed attributes that travel with its files (the trajectory's
// /parameters group, and fields.h5's root): readers take the exit from the data instead of
// asking the user to type it again. The attribute names live here only.
#pragma once

#include <hdf5.h>

#include <optional>
#include <string>

namespace granflow::io {

struct ChannelGeometry {
  int dimension = 2;
  // "slot" (the paper's channel: width W, depth along z in 3D, an exit slot from exit_lo_x_m to
  // exit_hi_x_m) or "tube" (3D: inner diameter W about x = z = W/2, a circular orifice whose
  // diameter spans exit_lo_x_m .. exit_hi_x_m through the axis; depth_m = W). Files written
  // before the tube existed have no shape: slot.
  std::string shape = "slot";
  double width_m = 0, height_m = 0, depth_m = 0;  // depth: 3D only (0 in 2D)
  double exit_plane_y_m = 0;                      // the bottom plate
  double exit_lo_x_m = 0, exit_hi_x_m = 0;        // the exit's edges (equal: closed)
  double exit_width_m() const { return exit_hi_x_m - exit_lo_x_m; }
  double exit_centre_x_m() const { return 0.5 * (exit_lo_x_m + exit_hi_x_m); }
  // A tube's vertical axis and inner radius (dem/channel.hpp builds it about x = z = W/2).
  double tube_axis_x_m() const { return 0.5 * width_m; }
  double tube_axis_z_m() const { return 0.5 * depth_m; }
  double tube_radius_m() const { return 0.5 * width_m; }
};

// Writes the geometry as attributes of `obj` (a group); throws io::OutputError on failure.
void write_channel_geometry(hid_t obj, const ChannelGeometry& g);

// The geometry stored on `obj`; nullopt when `obj` has none (a LAMMPS-made file, a trajectory
// written before 2026-12). Throws std::runtime_error naming `where` when only some attributes
// are there or one is not a finite number.
std::optional<ChannelGeometry> read_channel_geometry(hid_t obj, const std::string& where);

// "the trajectory says D = 18 mm, --exit-width says 20 mm": an option that disagrees with the
// data is an error naming both values (relative difference above 1e-9).
void check_agrees(const char* option, double given, const char* quantity, double stored,
                  const std::string& source);

}  // namespace granflow::io
