// Output files that never replace an input and never pass off a failed write as a result.
//
// Every writer in granflow writes to `<path>.partial` and renames it to `<path>` only when the
// file is complete and flushed to disk (the rename is atomic on POSIX file systems), so a re-run
// keeps the previous good result until it has a new one, and a run that fails leaves its partial
// output under a name nobody mistakes for a result.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace granflow::io {

// A write failed while the job ran (disk full, I/O error, the file vanished): exit code 5.
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The output path cannot be used at all (a directory, a missing directory, an input file, a
// read-only file, a file system that refuses it): bad input, exit code 2; nothing is written.
class OutputPathError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Where a writer puts the file while it is being written.
std::string partial_path(const std::string& path);

// Throws OutputPathError unless `path` can be written as an output: its directory exists and
// takes a new file (tried by creating and removing `<path>.partial`), `path` is not a directory
// and not write-protected, and neither `path` nor its partial is any of `inputs` (the same file
// by device and inode, so another spelling or a hard link is caught too). `what` names the
// option in the message, e.g. "-o".
void check_output_path(const std::string& path, const std::vector<std::string>& inputs,
                       const std::string& what);

// Flushes `partial` to stable storage and renames it to `path`, then flushes the directory so
// the rename survives a power loss. Throws OutputError with the reason.
void commit_partial(const std::string& partial, const std::string& path);

// Writes `text` to `<path>.partial` and commits it (commit_partial): the file is whole or the old
// one stays. Throws OutputError with the reason.
void write_text_file(const std::string& path, const std::string& text);

// Whether the file at `path` can grow by `bytes`: empty when it can, else the reason with the
// numbers (the free space of its file system for an unprivileged user, and the process's
// file-size limit, RLIMIT_FSIZE, against the file's size).
std::string room_shortfall(const std::string& path, std::uint64_t bytes);

// The text of errno `err` ("No space left on device").
std::string errno_text(int err);

}  // namespace granflow::io
