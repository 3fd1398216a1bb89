#include "coarsegrain/dump_sidecar.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>

#include "coarsegrain/frame.hpp"

namespace granflow::cg {

namespace {

// The entries, in the order written; each names the field it fills. The channel's names are
// the channel record's attribute names (io/channel_geometry.hpp).
struct Entry {
  const char* key;
  double DumpSidecar::*top;  // or
  double io::ChannelGeometry::*in_channel;
};

const Entry kEntries[] = {
    {"channel_width_m", nullptr, &io::ChannelGeometry::width_m},
    {"channel_height_m", nullptr, &io::ChannelGeometry::height_m},
    {"channel_depth_m", nullptr, &io::ChannelGeometry::depth_m},
    {"exit_plane_y_m", nullptr, &io::ChannelGeometry::exit_plane_y_m},
    {"exit_lo_x_m", nullptr, &io::ChannelGeometry::exit_lo_x_m},
    {"exit_hi_x_m", nullptr, &io::ChannelGeometry::exit_hi_x_m},
    {"timestep_s", &DumpSidecar::timestep_s, nullptr},
};

double& field(DumpSidecar& s, const Entry& e) {
  return e.top ? s.*(e.top) : s.channel.*(e.in_channel);
}

}  // namespace

std::string sidecar_path(const std::string& dump_path) {
  return dump_path + ".granflow";
}

std::string sidecar_text(const DumpSidecar& s) {
  std::string t =
      "# The channel and time step of the LAMMPS run whose dump is beside this file, written by\n"
      "# granflow export lammps; granflow cg and fit pile read it with the dump. SI units.\n";
  char b[128];
  std::snprintf(b, sizeof b, "channel_dimension = %d\n", s.channel.dimension);
  t += b;
  DumpSidecar copy = s;
  for (const auto& e : kEntries) {
    std::snprintf(b, sizeof b, "%s = %.17g\n", e.key, field(copy, e));
    t += b;
  }
  return t;
}

std::optional<DumpSidecar> read_sidecar(const std::string& dump_path) {
  const std::string path = sidecar_path(dump_path);
  std::ifstream in(path);
  if (!in) return std::nullopt;
  DumpSidecar s;
  std::map<std::string, int> seen;
  std::string line;
  int n = 0;
  auto fail = [&](const std::string& what) {
    throw TrajectoryError(path + ":" + std::to_string(n) + ": " + what);
  };
  while (std::getline(in, line)) {
    ++n;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    const auto eq = line.find('=');
    if (eq == std::string::npos) fail("expected 'key = value', found '" + line + "'");
    auto trim = [](std::string v) {
      const auto a = v.find_first_not_of(" \t"), b = v.find_last_not_of(" \t");
      return a == std::string::npos ? std::string() : v.substr(a, b - a + 1);
    };
    const std::string key = trim(line.substr(0, eq)), text = trim(line.substr(eq + 1));
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (text.empty() || *end != '\0' || !std::isfinite(v))
      fail(key + " = '" + text + "' is not a finite number");
    if (seen.count(key)) fail(key + " given twice");
    seen[key] = n;
    if (key == "channel_dimension") {
      if (v != 2 && v != 3) fail("channel_dimension = " + text + ": allowed 2 or 3");
      s.channel.dimension = static_cast<int>(v);
      continue;
    }
    const Entry* e = nullptr;
    for (const auto& k : kEntries)
      if (key == k.key) e = &k;
    if (!e) fail("unknown key '" + key + "'");
    field(s, *e) = v;
  }
  auto need = [&](const std::string& key) {
    if (!seen.count(key)) fail("no " + key + " (the file ends here)");
  };
  need("channel_dimension");
  for (const auto& e : kEntries) need(e.key);
  if (!(s.timestep_s > 0)) fail("timestep_s must be > 0 s");
  if (!(s.channel.width_m > 0 && s.channel.height_m > 0))
    fail("channel_width_m and channel_height_m must be > 0 m");
  if (!(s.channel.exit_lo_x_m <= s.channel.exit_hi_x_m))
    fail("exit_lo_x_m must not exceed exit_hi_x_m");
  return s;
}

}  // namespace granflow::cg
