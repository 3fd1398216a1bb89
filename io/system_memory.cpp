#include "io/system_memory.hpp"

#include <cstdio>
#include <fstream>
#include <sstream>

namespace granflow::io {

std::uint64_t available_memory_bytes() {
  std::ifstream in("/proc/meminfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("MemAvailable:", 0) != 0) continue;
    std::istringstream fields(line.substr(13));
    std::uint64_t kib = 0;
    if (fields >> kib) return kib * 1024;
  }
  return 0;
}

void require_memory(double bytes, const std::string& what) {
  const std::uint64_t have = available_memory_bytes();
  if (have == 0 || bytes <= static_cast<double>(have)) return;
  char text[160];
  std::snprintf(text, sizeof text, " needs about %.3g GiB; the machine has %.3g GiB available",
                bytes / (1024.0 * 1024.0 * 1024.0),
                static_cast<double>(have) / (1024.0 * 1024.0 * 1024.0));
  throw MemoryRequestError(what + text);
}

}  // namespace granflow::io
