// SIGINT and SIGTERM as a request to stop cleanly: the first one sets a flag that the run polls
// (it then writes a last frame, marks its file and exits 128 + the signal's number, as a shell
// reports a process killed by it); a second one of either kind kills at once, for a run that
// does not react.
#pragma once

#include <atomic>

namespace granflow::app {

// Installs the handlers (idempotent) and returns the flag: 0, or the number of the signal.
const std::atomic<int>& install_stop_signals();

// The conventional exit status for a process ended by `signal`: 128 + its number (130 for
// SIGINT, 143 for SIGTERM).
inline int exit_code_for_signal(int signal) {
  return 128 + signal;
}

}  // namespace granflow::app
