#include "dem/scene.hpp"

#include <algorithm>
#include <boost/program_options.hpp>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "dem/scene_keys.hpp"
#include "dem/scene_resolve.hpp"

namespace po = boost::program_options;

namespace granflow {

namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

[[noreturn]] void bad_value(const KeySpec& k, const std::string& value, const std::string& origin,
                            const std::string& why) {
  throw SceneError(origin + ": key '" + k.name + "' = '" + value + "' " + why +
                   "; allowed: " + k.range_text() + (k.unit.empty() ? "" : " " + k.unit));
}

void check_value(const KeySpec& k, const std::string& value, const std::string& origin) {
  switch (k.kind) {
    case KeyKind::Real:
    case KeyKind::Integer: {
      errno = 0;
      char* end = nullptr;
      const double x = std::strtod(value.c_str(), &end);
      if (value.empty() || end != value.c_str() + value.size() || errno == ERANGE)
        bad_value(k, value, origin, "is not a number");
      if (!std::isfinite(x)) bad_value(k, value, origin, "is not finite");
      if (k.kind == KeyKind::Integer && x != std::floor(x))
        bad_value(k, value, origin, "is not an integer");
      const bool lo_ok = k.min_inclusive ? x >= k.min : x > k.min;
      const bool hi_ok = k.max_inclusive ? x <= k.max : x < k.max;
      if (!lo_ok || !hi_ok) bad_value(k, value, origin, "is out of range");
      break;
    }
    case KeyKind::Boolean:
      if (value != "true" && value != "false") bad_value(k, value, origin, "is not a boolean");
      break;
    case KeyKind::Choice: {
      bool ok = false;
      for (const auto& c : k.choices) ok = ok || c == value;
      if (!ok) bad_value(k, value, origin, "is not one of the choices");
      break;
    }
    case KeyKind::Text:
      if (value.empty()) bad_value(k, value, origin, "is empty");
      break;
  }
}

std::string known_sections() {
  std::string out;
  std::string last;
  for (const auto& k : scene_keys()) {
    const std::string sec = k.name.substr(0, k.name.find('.'));
    if (sec != last) out += (out.empty() ? "" : ", ") + sec;
    last = sec;
  }
  return out;
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] != b[j - 1])});
      diag = up;
    }
  }
  return row[b.size()];
}

// "did you mean ...?" plus the keys allowed in the key's section.
std::string unknown_key_hint(const std::string& key) {
  const KeySpec* best = nullptr;
  std::size_t best_d = 4;
  for (const auto& k : scene_keys()) {
    const std::size_t d = edit_distance(key, k.name);
    if (d < best_d) {
      best_d = d;
      best = &k;
    }
  }
  std::string hint = best ? "; did you mean '" + best->name + "'?" : "";
  const std::string sec = key.substr(0, key.find('.'));
  std::string in_section;
  for (const auto& k : scene_keys())
    if (k.name.compare(0, sec.size() + 1, sec + ".") == 0)
      in_section += (in_section.empty() ? "" : ", ") + k.name.substr(sec.size() + 1);
  if (!in_section.empty()) {
    hint += " allowed keys in [" + sec + "]: " + in_section;
  } else {
    hint += " allowed sections: " + known_sections();
  }
  return hint;
}

[[noreturn]] void cross_error(const std::string& key, double value, const std::string& why) {
  std::ostringstream o;
  o << "key '" << key << "' = " << value << " " << why;
  throw SceneError(o.str());
}

// Whether an INI text has a line of the form key = value (comments start with #).
bool sets_any_key(const std::string& text) {
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    const std::string t = trim(line.substr(0, line.find('#')));
    if (!t.empty() && t.front() != '[' && t.find('=') != std::string::npos) return true;
  }
  return false;
}

}  // namespace

Scene scene_from_text(const std::string& ini_text, const std::vector<std::string>& overrides,
                      const std::string& origin) {
  std::map<std::string, std::string> given;
  // Overrides first, so --set beats the file; a key is set at most once by --set, as in a file.
  for (const auto& o : overrides) {
    const auto eq = o.find('=');
    if (eq == std::string::npos) throw SceneError("--set '" + o + "': expected section.key=value");
    const std::string key = trim(o.substr(0, eq)), value = trim(o.substr(eq + 1));
    const KeySpec* k = find_key(key);
    if (!k) throw SceneError("--set: unknown key '" + key + "'" + unknown_key_hint(key));
    check_value(*k, value, "--set");
    if (given.count(key))
      throw SceneError("--set: key '" + key + "' given twice ('" + given[key] + "' and '" + value +
                       "')");
    given[key] = value;
  }

  po::options_description desc;
  for (const auto& k : scene_keys()) desc.add_options()(k.name.c_str(), po::value<std::string>());
  po::variables_map vm;
  try {
    std::istringstream in(ini_text);
    po::store(po::parse_config_file(in, desc, false), vm);
  } catch (const po::unknown_option& e) {
    throw SceneError(origin + ": unknown key '" + e.get_option_name() + "'" +
                     unknown_key_hint(e.get_option_name()));
  } catch (const po::multiple_occurrences& e) {
    throw SceneError(origin + ": key '" + e.get_option_name() + "' given twice");
  } catch (const po::error& e) {
    throw SceneError(origin + ": " + e.what());
  }
  for (const auto& k : scene_keys()) {
    if (given.count(k.name) || !vm.count(k.name)) continue;
    const std::string value = trim(vm[k.name].as<std::string>());
    check_value(k, value, origin);
    given[k.name] = value;
  }

  Scene s;
  for (const auto& k : scene_keys())
    s.values[k.name] = given.count(k.name) ? given[k.name] : k.default_value;
  for (const auto& k : scene_keys()) k.assign(s, s.values.at(k.name));
  // Cross-key checks.
  if (s.radius_distribution == "uniform" && s.radius_min_m > s.radius_max_m)
    cross_error("particles.radius_min_m", s.radius_min_m,
                "exceeds particles.radius_max_m = " + s.values["particles.radius_max_m"]);
  const double d_grain = 2.0 * s.max_radius();
  if (s.exit_width_m >= s.width_m)
    cross_error("channel.exit_width_m", s.exit_width_m,
                "leaves no bottom plate; allowed: 0 (closed) or [" + std::to_string(d_grain) +
                    ", channel.width_m = " + s.values["channel.width_m"] + ") m");
  if (s.exit_width_m > 0 && s.exit_width_m < d_grain)
    cross_error("channel.exit_width_m", s.exit_width_m,
                "is narrower than a grain; allowed: 0 (closed) or [2 * max radius = " +
                    std::to_string(d_grain) + ", channel.width_m) m");
  if (s.width_m < 2 * d_grain)
    cross_error(
        "channel.width_m", s.width_m,
        "holds no two grains side by side; allowed: >= " + std::to_string(2 * d_grain) + " m");
  if (s.band_height_m + d_grain > s.height_m)
    cross_error("inflow.band_height_m", s.band_height_m,
                "does not fit below the lid; allowed: (0, channel.height_m - 2 r_max = " +
                    std::to_string(s.height_m - d_grain) + "] m");
  if (s.band_height_m < d_grain)
    cross_error("inflow.band_height_m", s.band_height_m,
                "is thinner than a grain; allowed: >= 2 r_max = " + std::to_string(d_grain) + " m");
  if (s.channel_shape == "tube" && s.dimension != 3)
    throw SceneError(
        "key 'channel.shape' = tube needs 'scene.dimension' = 3 (a tube has no 2D "
        "form here; the 2D analogue is the slot)");
  if (s.dimension == 3 && s.channel_shape == "slot" && s.depth_m < d_grain)
    cross_error("channel.depth_m", s.depth_m,
                "is thinner than a grain; allowed: >= " + std::to_string(d_grain) + " m");
  if (s.tangential_law == "cundall_strack" && s.mu == 0)
    throw SceneError(
        "key 'contact.tangential_law' = cundall_strack with 'contact.mu' = 0: a history spring "
        "with no friction does nothing; use tangential_law = none");
  if (s.shape == "disc" && s.dimension == 3)
    throw SceneError("key 'particles.shape' = disc needs 'scene.dimension' = 2");

  resolve(s);
  s.source_text = ini_text;
  s.source_origin = origin;
  s.overrides = overrides;
  return s;
}

Scene load_scene(const std::string& path, const std::vector<std::string>& overrides) {
  std::string text;
  if (!path.empty()) {
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec))
      throw SceneError("scene file '" + path + "' is a directory");
    std::ifstream in(path);
    if (!in) throw SceneError("cannot open scene file '" + path + "'");
    std::ostringstream b;
    b << in.rdbuf();
    if (in.bad()) throw SceneError("cannot read scene file '" + path + "'");
    text = b.str();
    // A file that sets nothing is a mistake (an unsaved edit, a wrong name), not a wish for the
    // defaults, which are hours of computing at the paper's stiffness; omit the file for those.
    if (!sets_any_key(text))
      throw SceneError("scene file '" + path +
                       "' sets no key (empty, or comments only); to run the defaults give no "
                       "scene file");
  }
  return scene_from_text(text, overrides, path.empty() ? "<defaults>" : path);
}

std::string given_ini(const Scene& s) {
  std::ostringstream g;
  g << s.source_text;
  if (!s.overrides.empty()) {
    g << "\n# --set overrides\n";
    for (const auto& o : s.overrides) g << "# " << o << "\n";
  }
  return g.str();
}

namespace {

// Walks the key table in order: `section(name, first)` before each section's first key, then
// `key(spec, name within the section)`.
template <class Section, class Key>
void each_key_by_section(Section&& section, Key&& key) {
  std::string current;
  for (const auto& k : scene_keys()) {
    const auto dot = k.name.find('.');
    const std::string sec = k.name.substr(0, dot);
    if (sec != current) {
      section(sec, current.empty());
      current = sec;
    }
    key(k, k.name.substr(dot + 1));
  }
}

}  // namespace

std::string resolved_ini(const Scene& s) {
  std::ostringstream o;
  each_key_by_section(
      [&](const std::string& sec, bool first) { o << (first ? "" : "\n") << "[" << sec << "]\n"; },
      [&](const KeySpec& k, const std::string& name) {
        o << name << " = " << s.values.at(k.name);
        if (!k.unit.empty() && k.unit != "1") o << "  # " << k.unit;
        o << "\n";
      });
  return o.str();
}

std::string describe_keys() {
  std::ostringstream o;
  each_key_by_section([&](const std::string& sec, bool) { o << "\n[" << sec << "]\n"; },
                      [&](const KeySpec& k, const std::string& name) {
                        o << "  " << std::left << std::setw(26) << name << " " << k.help << "\n"
                          << "  " << std::setw(26) << ""
                          << " unit: " << (k.unit.empty() ? "-" : k.unit)
                          << "  default: " << k.default_value << "  allowed: " << k.range_text()
                          << "\n"
                          << "  " << std::setw(26) << ""
                          << " source: " << k.source << "\n";
                      });
  return o.str();
}

}  // namespace granflow
