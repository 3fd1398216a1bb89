// HDF5's error stack, turned into one line of text.
//
// HDF5 prints its whole error stack to stderr on every failed call unless told not to (2873
// lines for a disk that filled during a run). granflow checks every call and reports one line
// itself, so the stack is off unless a user asks for it (`--verbose`).
#pragma once

#include <cstdint>
#include <string>

namespace granflow::io {

// On: HDF5 prints its stack as it does by default; off: silent. A setting of the calling thread
// in a thread-safe HDF5 (Debian's): a thread that calls HDF5 sets it to hdf5_diagnostics().
void set_hdf5_diagnostics(bool on);
// The setting last made by set_hdf5_diagnostics, on any thread (HDF5's default, on, before).
bool hdf5_diagnostics();

// The reason of the most recent HDF5 failure on this thread: the system's own words when the
// failure came from the operating system ("No space left on device"), else the innermost
// message of the stack; empty when the stack is empty.
std::string hdf5_error_reason();

// One HDF5 call's result with its reason, read at once: the next HDF5 call (a close, say)
// clears the error stack.
struct Hdf5Outcome {
  std::int64_t status = 0;  // an herr_t or hid_t; negative: failed
  std::string reason;
};
Hdf5Outcome hdf5_outcome(std::int64_t status);

// Throws io::OutputError "HDF5 <what> failed: <reason>" when `o` failed.
void throw_if_failed(const Hdf5Outcome& o, const char* what);

}  // namespace granflow::io
