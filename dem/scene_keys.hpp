// The table of every scene key: section.key, unit, default with its source, allowed range, help
// and the Scene member its value goes to (with the stiffness softening it takes). The INI
// parser, the range checks, the read-out into Scene, `granflow run --help` and the
// resolved-scene record in the output all read this one table.
#pragma once

#include <cstdint>
#include <cstdlib>
#include <functional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "dem/scene.hpp"

namespace granflow {

enum class KeyKind { Real, Integer, Boolean, Choice, Text };

struct KeySpec {
  std::string name;  // "section.key"
  KeyKind kind = KeyKind::Real;
  std::string unit;           // SI unit, "1" for dimensionless, "" for non-numeric
  std::string default_value;  // as text
  std::string source;         // where the default comes from
  double min = 0.0, max = 0.0;
  bool min_inclusive = true, max_inclusive = true;
  std::vector<std::string> choices;  // Choice only
  std::string help;
  // The checked value (text) into its Scene member.
  std::function<void(Scene&, const std::string&)> assign;
  // For a stiffness-like key: its member and the exponent e of the softening f that resolve
  // applies after the read-out (value f^e; e = -1 as value / f). physics.md 7.
  double Scene::*real_member = nullptr;
  double softening_exponent = 0;

  std::string range_text() const;

  // Binds the key to a Scene member (parsed as the member's type) or to a function.
  template <class T>
  KeySpec to(T Scene::*member) && {
    assign = [member](Scene& s, const std::string& v) { s.*member = parse_as<T>(v); };
    if constexpr (std::is_same_v<T, double>) real_member = member;
    return std::move(*this);
  }
  KeySpec to(std::function<void(Scene&, const std::string&)> f) && {
    assign = std::move(f);
    return std::move(*this);
  }
  KeySpec soften(double exponent) && {
    softening_exponent = exponent;
    return std::move(*this);
  }

  template <class T>
  static T parse_as(const std::string& v) {
    if constexpr (std::is_same_v<T, double>) return std::strtod(v.c_str(), nullptr);
    if constexpr (std::is_same_v<T, std::int64_t>)
      return static_cast<std::int64_t>(std::strtod(v.c_str(), nullptr));
    if constexpr (std::is_same_v<T, int>)
      return static_cast<int>(static_cast<std::int64_t>(std::strtod(v.c_str(), nullptr)));
    if constexpr (std::is_same_v<T, std::uint64_t>) return std::strtoull(v.c_str(), nullptr, 10);
    if constexpr (std::is_same_v<T, bool>) return v == "true";
    if constexpr (std::is_same_v<T, std::string>) return v;
  }
};

const std::vector<KeySpec>& scene_keys();
const KeySpec* find_key(const std::string& name);

}  // namespace granflow
