#include "io/channel_geometry.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

#include "io/hdf5_attributes.hpp"
#include "io/hdf5_errors.hpp"

namespace granflow::io {

namespace {

const char* const kDimension = "channel_dimension";
const char* const kShape = "channel_shape";

// The real-valued attributes, with the member each one is.
std::vector<std::pair<const char*, double ChannelGeometry::*>> real_attributes() {
  return {{"channel_width_m", &ChannelGeometry::width_m},
          {"channel_height_m", &ChannelGeometry::height_m},
          {"channel_depth_m", &ChannelGeometry::depth_m},
          {"exit_plane_y_m", &ChannelGeometry::exit_plane_y_m},
          {"exit_lo_x_m", &ChannelGeometry::exit_lo_x_m},
          {"exit_hi_x_m", &ChannelGeometry::exit_hi_x_m}};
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
  write_scalar_attribute(obj, kDimension, H5T_NATIVE_INT, &g.dimension);
  write_text_attribute(obj, kShape, g.shape);
  for (const auto& [name, member] : real_attributes())
    write_scalar_attribute(obj, name, H5T_NATIVE_DOUBLE, &(g.*member));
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
  if (H5Aexists(obj, kShape) > 0) {
    const std::optional<std::string> shape = read_text_attribute(obj, kShape);
    if (!shape || (*shape != "slot" && *shape != "tube"))
      throw std::runtime_error(where + ": " + kShape + " is not 'slot' or 'tube'");
    g.shape = *shape;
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
