// The trajectory readers open files by name: a fuzz input is written to a file of this
// process's own first.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

namespace granflow::fuzz {

inline std::string input_as_file(const std::uint8_t* data, std::size_t size, const char* suffix) {
  const std::string path = "/tmp/granflow_fuzz_" + std::to_string(getpid()) + suffix;
  FILE* f = std::fopen(path.c_str(), "wb");
  if (f) {
    std::fwrite(data, 1, size, f);
    std::fclose(f);
  }
  return path;
}

}  // namespace granflow::fuzz
