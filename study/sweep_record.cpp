#include "study/sweep_record.hpp"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "io/output_file.hpp"

namespace granflow::study {

namespace {

std::string one_line(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  return s;
}

}  // namespace

std::string exact_text(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

void write_record(const std::string& path, const PointRecord& r) {
  std::ostringstream o;
  o << "# granflow sweep point; one key = value per line\n";
  o << "name = " << r.name << "\nscene_key = " << r.scene_key
    << "\nscene_key_version = " << r.scene_key_version << "\n";
  for (const auto& [k, v] : r.varied) o << "varied " << k << " = " << v << "\n";
  o << "seed = " << r.seed << "\nrun_status = " << one_line(r.run_status) << "\nstate = " << r.state
    << "\nreason = " << one_line(r.reason) << "\n";
  const std::pair<const char*, double> numbers[] = {
      {"duration_s", r.duration_s},
      {"window_from_s", r.window_from_s},
      {"window_to_s", r.window_to_s},
      {"outflow_per_s", r.outflow_per_s},
      {"outflow_stderr_per_s", r.outflow_stderr_per_s},
      {"inflow_per_s", r.inflow_per_s},
      {"inflow_stderr_per_s", r.inflow_stderr_per_s},
      {"growth_per_s", r.growth_per_s},
      {"growth_stderr_per_s", r.growth_stderr_per_s},
      {"final_count", r.final_count},
      {"pile_height_m", r.pile_height_m},
      {"wall_time_s", r.wall_time_s},
      {"cpu_time_s", r.cpu_time_s}};
  for (const auto& [k, v] : numbers) o << k << " = " << exact_text(v) << "\n";
  o << "steps = " << r.steps << "\ntrajectory = " << r.trajectory << "\n";
  if (!r.rule.empty()) o << "rule = " << one_line(r.rule) << "\n";
  io::write_text_file(path, o.str());
}

PointRecord read_record(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error("cannot read the sweep record '" + path + "'");
  std::map<std::string, std::string> kv;
  PointRecord r;
  std::string line;
  for (int n = 1; std::getline(f, line); ++n) {
    if (line.empty() || line[0] == '#') continue;
    const auto eq = line.find(" = ");
    if (eq == std::string::npos)
      throw std::runtime_error(path + ", line " + std::to_string(n) + ": expected 'key = value'");
    const std::string k = line.substr(0, eq), v = line.substr(eq + 3);
    if (k.rfind("varied ", 0) == 0)
      r.varied.emplace_back(k.substr(7), v);
    else
      kv[k] = v;
  }
  auto text = [&](const char* k) {
    const auto it = kv.find(k);
    if (it == kv.end()) throw std::runtime_error(path + ": no '" + k + "'");
    return it->second;
  };
  auto number = [&](const char* k) {
    const std::string t = text(k);
    char* end = nullptr;
    const double v = std::strtod(t.c_str(), &end);
    if (t.empty() || *end != '\0')
      throw std::runtime_error(path + ": '" + k + " = " + t + "' is not a number");
    return v;
  };
  r.name = text("name");
  r.scene_key = text("scene_key");
  r.scene_key_version =
      kv.count("scene_key_version") ? static_cast<int>(number("scene_key_version")) : 1;
  r.seed = static_cast<unsigned long long>(number("seed"));
  r.run_status = text("run_status");
  r.state = text("state");
  r.reason = text("reason");
  r.duration_s = number("duration_s");
  r.window_from_s = number("window_from_s");
  r.window_to_s = number("window_to_s");
  r.outflow_per_s = number("outflow_per_s");
  r.outflow_stderr_per_s = number("outflow_stderr_per_s");
  r.inflow_per_s = number("inflow_per_s");
  r.inflow_stderr_per_s = number("inflow_stderr_per_s");
  r.growth_per_s = number("growth_per_s");
  r.growth_stderr_per_s = number("growth_stderr_per_s");
  r.final_count = number("final_count");
  r.pile_height_m = number("pile_height_m");
  r.wall_time_s = number("wall_time_s");
  if (kv.count("cpu_time_s")) r.cpu_time_s = number("cpu_time_s");
  r.steps = static_cast<long long>(number("steps"));
  r.trajectory = kv.count("trajectory") ? kv["trajectory"] : "";
  r.rule = kv.count("rule") ? kv["rule"] : "";
  return r;
}

}  // namespace granflow::study
