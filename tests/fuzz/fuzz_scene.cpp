// Fuzz target: the scene parser (INI text plus --set overrides). A bad scene must be a
// SceneError naming the key; anything else escaping, or a crash, is a bug.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "dem/scene.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  // The last line, when it has the form key=value, doubles as a --set override.
  std::vector<std::string> sets;
  const auto nl = text.find_last_of('\n');
  const std::string last = nl == std::string::npos ? text : text.substr(nl + 1);
  if (last.find('=') != std::string::npos) sets.push_back(last);
  try {
    const granflow::Scene s = granflow::scene_from_text(text, sets, "fuzz.ini");
    (void)granflow::resolved_ini(s);
  } catch (const granflow::SceneError&) {
  }
  return 0;
}
