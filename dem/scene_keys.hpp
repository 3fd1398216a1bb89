// The table of every scene key: section.key, unit, default with its source, allowed range and
// help. The INI parser, the range checks, `granflow run --help` and the resolved-scene record in
// the output all read this one table.
#pragma once

#include <string>
#include <vector>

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

  std::string range_text() const;
};

const std::vector<KeySpec>& scene_keys();
const KeySpec* find_key(const std::string& name);

}  // namespace granflow
