// Runs of this same program as child processes, for sweeps: one thread each, their output in a
// log file, in a process group of their own (a Ctrl-C at the terminal reaches only the parent,
// which then stops each child exactly once, so each writes its checkpoint), and stopped with
// SIGTERM when the parent dies (Linux PR_SET_PDEATHSIG), so a killed sweep leaves checkpoints.
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <string>
#include <vector>

namespace granflow::app {

// Starts `granflow ARGS...` (this executable, /proc/self/exe) with stdout and stderr appended to
// `log_path` and OMP_NUM_THREADS=1. Throws std::runtime_error when it cannot fork.
pid_t spawn_self(const std::vector<std::string>& args, const std::string& log_path);

// The last line of `path` that starts with `prefix` (without it), or its last non-empty line
// when prefix is empty; "" when there is none. Lines before byte `from` are not read (a log
// appended to: what an earlier process wrote).
std::string last_line(const std::string& path, const std::string& prefix = "",
                      std::uintmax_t from = 0);

}  // namespace granflow::app
