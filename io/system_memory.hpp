// What the machine can give: memory asked for is checked before it is allocated, so a request
// that cannot be met is a clear message rather than std::bad_alloc (or the OOM killer) later.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace granflow::io {

// The request is larger than the memory the system has available: bad input, exit code 2.
class MemoryRequestError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// MemAvailable from /proc/meminfo (memory obtainable without swapping), in bytes; 0 when it
// cannot be read.
std::uint64_t available_memory_bytes();

// Throws MemoryRequestError "<what> needs X GiB, the machine has Y GiB available" when `bytes`
// exceeds the available memory (no check when that is unknown).
void require_memory(double bytes, const std::string& what);

}  // namespace granflow::io
