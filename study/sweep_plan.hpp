// The points of a sweep: the Cartesian product of the varied keys' values (the first --vary
// outermost), times the seeds, each point a list of scene overrides.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "dem/scene.hpp"

namespace granflow::study {

// One varied key and its values, as text (what --set takes).
struct Variation {
  std::string key;
  std::vector<std::string> values;
};

// "section.key=FIRST:STEP:LAST" (LAST included when the steps reach it within 1e-9 of a step) or
// "section.key=V1,V2,...". Throws SceneError naming the spec and what is wrong; the values
// themselves are checked when the points' scenes are made.
Variation parse_variation(const std::string& spec);

struct SweepPoint {
  std::vector<std::pair<std::string, std::string>> varied;  // key, value
  std::uint64_t seed = 0;
  // The --set overrides that make this point from the sweep's scene.
  std::vector<std::string> overrides() const;
  // "exit_width_m-0.014_speed_m_s-2_seed-1": for file names and lines.
  std::string label() const;
};

// Seeds first_seed .. first_seed + seeds - 1 for every combination. Throws SceneError when a key
// is varied twice, or when run.seed is varied.
std::vector<SweepPoint> plan_sweep(const std::vector<Variation>& variations,
                                   std::uint64_t first_seed, int seeds);

// What the scene key covers, versioned so that a sweep can tell runs keyed another way from runs
// of other scenes. 1: the keys as read; 2: the resolved scene, the automatic run.dt_s included.
inline constexpr int kSceneKeyVersion = 2;

// A stable 64-bit key of the resolved scene: FNV-1a over "scene_key_version=N\n" and then every
// key's final value ("key=value\n" in key order) but output.file, run.progress_interval_s and
// run.checkpoint_interval_s, which do not change the trajectory; the same on every machine and
// build.
std::uint64_t scene_key(const Scene& s);
// FNV-1a, 64 bits (Fowler, Noll, Vo), continuing from `h`.
std::uint64_t fnv1a_64(std::string_view text, std::uint64_t h = 14695981039346656037ull);
std::string hex_key(std::uint64_t key);  // 16 hex digits

}  // namespace granflow::study
