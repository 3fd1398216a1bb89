#include "study/sweep_plan.hpp"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <set>

namespace granflow::study {

namespace {

[[noreturn]] void bad(const std::string& spec, const std::string& why) {
  throw SceneError("--vary '" + spec + "': " + why);
}

double number(const std::string& spec, const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(v))
    bad(spec, "'" + text + "' is not a finite number");
  return v;
}

std::string shown(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.12g", v);
  return b;
}

}  // namespace

Variation parse_variation(const std::string& spec) {
  const auto eq = spec.find('=');
  if (eq == std::string::npos || eq == 0 || spec.find('.') > eq)
    bad(spec, "expected section.key=FIRST:STEP:LAST or section.key=V1,V2,...");
  Variation v;
  v.key = spec.substr(0, eq);
  const std::string list = spec.substr(eq + 1);
  if (list.empty()) bad(spec, "no values");
  if (list.find(':') != std::string::npos) {
    std::vector<std::string> parts;
    std::size_t from = 0;
    for (std::size_t c; (c = list.find(':', from)) != std::string::npos; from = c + 1)
      parts.push_back(list.substr(from, c - from));
    parts.push_back(list.substr(from));
    if (parts.size() != 3) bad(spec, "a range is FIRST:STEP:LAST");
    const double first = number(spec, parts[0]), step = number(spec, parts[1]),
                 last = number(spec, parts[2]);
    if (!(step > 0)) bad(spec, "the step " + parts[1] + " must be > 0");
    if (last < first) bad(spec, "LAST " + parts[2] + " is below FIRST " + parts[0]);
    const double n = std::floor((last - first) / step + 1e-9) + 1;
    if (n > 10000) bad(spec, shown(n) + " values; allowed at most 10000");
    for (int i = 0; i < static_cast<int>(n); ++i) v.values.push_back(shown(first + i * step));
  } else {
    std::size_t from = 0;
    for (;;) {
      const auto c = list.find(',', from);
      const std::string item = list.substr(from, c == std::string::npos ? c : c - from);
      if (item.empty()) bad(spec, "an empty value in the list");
      v.values.push_back(item);
      if (c == std::string::npos) break;
      from = c + 1;
    }
    std::set<std::string> seen;
    for (const auto& x : v.values)
      if (!seen.insert(x).second) bad(spec, "the value '" + x + "' is listed twice");
  }
  return v;
}

std::vector<std::string> SweepPoint::overrides() const {
  std::vector<std::string> o;
  for (const auto& [k, v] : varied) o.push_back(k + "=" + v);
  o.push_back("run.seed=" + std::to_string(seed));
  return o;
}

std::string SweepPoint::label() const {
  std::string s;
  auto clean = [](std::string t) {
    for (char& c : t)
      if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '+' || c == '-' ||
            c == '_'))
        c = '-';
    return t;
  };
  for (const auto& [k, v] : varied) s += clean(k.substr(k.find('.') + 1)) + "-" + clean(v) + "_";
  return s + "seed-" + std::to_string(seed);
}

std::vector<SweepPoint> plan_sweep(const std::vector<Variation>& variations,
                                   std::uint64_t first_seed, int seeds) {
  if (seeds < 1 || seeds > 1000)
    throw SceneError("--seeds " + std::to_string(seeds) + ": allowed 1 to 1000");
  std::set<std::string> keys;
  for (const auto& v : variations) {
    if (!keys.insert(v.key).second) throw SceneError("--vary: '" + v.key + "' is varied twice");
    if (v.key == "run.seed") throw SceneError("--vary run.seed: use --seeds N instead");
  }
  std::vector<SweepPoint> points(1);
  for (const auto& v : variations) {
    std::vector<SweepPoint> next;
    for (const auto& p : points)
      for (const auto& value : v.values) {
        SweepPoint q = p;
        q.varied.emplace_back(v.key, value);
        next.push_back(q);
      }
    points = std::move(next);
  }
  std::vector<SweepPoint> out;
  for (const auto& p : points)
    for (int s = 0; s < seeds; ++s) {
      SweepPoint q = p;
      q.seed = first_seed + static_cast<std::uint64_t>(s);
      out.push_back(q);
    }
  if (out.size() > 100000)
    throw SceneError("the sweep has " + std::to_string(out.size()) +
                     " points; allowed at most 100000");
  return out;
}

std::uint64_t fnv1a_64(std::string_view text, std::uint64_t h) {
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;  // FNV prime
  }
  return h;
}

std::uint64_t scene_key(const Scene& s) {
  std::uint64_t h = fnv1a_64("scene_key_version=" + std::to_string(kSceneKeyVersion) + "\n");
  // Keys that change how the run is watched, not what it computes: the output's name, and the
  // wall-clock intervals of the progress line and the checkpoints (a restart continues bit for
  // bit whatever they are: tests/test_restart.cpp).
  for (const auto& [key, value] : s.values)
    if (key != "output.file" && key != "run.progress_interval_s" &&
        key != "run.checkpoint_interval_s")
      h = fnv1a_64(key + "=" + value + "\n", h);
  return h;
}

std::string hex_key(std::uint64_t key) {
  char b[17];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(key));
  return b;
}

}  // namespace granflow::study
