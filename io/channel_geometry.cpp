#include "io/channel_geometry.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

#include "io/hdf5_errors.hpp"

namespace granflow::io {

namespace {

const char* const kDimension = "channel_dimension";

// The real-valued attributes, with the member each one is.
std::vector<std::pair<const char*, double ChannelGeometry::*>> real_attributes() {
  return {{"channel_width_m", &ChannelGeometry::width_m},
          {"channel_height_m", &ChannelGeometry::height_m},
          {"channel_depth_m", &ChannelGeometry::depth_m},
          {"exit_plane_y_m", &ChannelGeometry::exit_plane_y_m},
          {"exit_lo_x_m", &ChannelGeometry::exit_lo_x_m},
          {"exit_hi_x_m", &ChannelGeometry::exit_hi_x_m}};
}

void write_scalar(hid_t obj, const char* name, hid_t type, const void* value) {
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
  Hdf5Outcome o = hdf5_outcome(a);
  if (a >= 0) o = hdf5_outcome(H5Awrite(a, type, value));
  if (a >= 0) H5Aclose(a);
  H5Sclose(space);
  throw_if_failed(o, "attribute write");
}

bool read_scalar(hid_t obj, const char* name, hid_t type, void* value) {
  const hid_t a = H5Aopen(obj, name, H5P_DEFAULT);
  if (a < 0) return false;
  const bool ok = H5Aread(a, type, value) >= 0;
  H5Aclose(a);
  return ok;
}

}  // namespace

void write_channel_geometry(hid_t obj, const ChannelGeometry& g) {
  write_scalar(obj, kDimension, H5T_NATIVE_INT, &g.dimension);
  for (const auto& [name, member] : real_attributes())
    write_scalar(obj, name, H5T_NATIVE_DOUBLE, &(g.*member));
}

std::optional<ChannelGeometry> read_channel_geometry(hid_t obj, const std::string& where) {
  if (H5Aexists(obj, kDimension) <= 0) {
    for (const auto& [name, member] : real_attributes())
      if (H5Aexists(obj, name) > 0)
        throw std::runtime_error(where + ": has the channel attribute " + name + " but not " +
                                 kDimension + " (a damaged or hand-edited file)");
    return std::nullopt;
  }
  ChannelGeometry g;
  if (!read_scalar(obj, kDimension, H5T_NATIVE_INT, &g.dimension) ||
      (g.dimension != 2 && g.dimension != 3))
    throw std::runtime_error(where + ": " + kDimension + " is not 2 or 3");
  for (const auto& [name, member] : real_attributes()) {
    if (H5Aexists(obj, name) <= 0 || !read_scalar(obj, name, H5T_NATIVE_DOUBLE, &(g.*member)) ||
        !std::isfinite(g.*member))
      throw std::runtime_error(where + ": the channel attribute " + name +
                               " is missing or not a finite number");
  }
  if (!(g.width_m > 0) || !(g.exit_lo_x_m <= g.exit_hi_x_m))
    throw std::runtime_error(where +
                             ": the channel attributes do not describe a channel "
                             "(width > 0 and exit_lo_x_m <= exit_hi_x_m)");
  return g;
}

void check_agrees(const char* option, double given, const char* quantity, double stored,
                  const std::string& source) {
  if (std::abs(given - stored) <= 1e-9 * std::max(std::abs(given), std::abs(stored))) return;
  std::ostringstream o;
  o.precision(10);
  o << option << " " << given << " disagrees with " << source << ", whose " << quantity << " is "
    << stored << " (leave " << option << " out to use the file's)";
  throw std::invalid_argument(o.str());
}

}  // namespace granflow::io
