// The CPU time this process has used, user + system over all its threads: what a run costs
// whatever else the machine runs, where its wall time grows with the load beside it.
#pragma once

#include <ctime>

namespace granflow::io {

inline double process_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

}  // namespace granflow::io
