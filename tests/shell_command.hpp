// Commands for tests: run one and collect what it printed (stdout and stderr together) and its
// exit code (-1 when it did not exit normally), or start one in the background to signal it;
// scratch files of the test process's own (ctest runs tests side by side).
#pragma once

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

namespace granflow::testing {

struct CommandResult {
  int code;
  std::string output;
};

inline CommandResult shell_command(const std::string& cmd) {
  CommandResult r{-1, ""};
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return r;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) r.output += buf;
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// Starts `/bin/sh -c "exec COMMAND"` with its output in `log`; returns its process id.
inline pid_t spawn_command(const std::string& command, const std::string& log) {
  const pid_t pid = fork();
  if (pid == 0) {
    const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 1);
    dup2(fd, 2);
    const std::string cmd = "exec " + command;
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

namespace detail {
// The scratch directory of this process, removed at exit when every test passed (ctest runs one
// test per process, and a whole suite left 140 directories, 270 MB, in TMP); a failing test's
// files stay for its reader.
inline std::filesystem::path& scratch_directory() {
  static std::filesystem::path d;
  return d;
}
inline void remove_scratch_if_passed() {
  if (::testing::UnitTest::GetInstance()->Passed()) {
    std::error_code ignored;
    std::filesystem::remove_all(scratch_directory(), ignored);
  }
}
}  // namespace detail

// A path in a directory of this process's own: TMP/granflow_<suite>_<pid>/<name>.
inline std::string scratch_path(const std::string& suite, const std::string& name) {
  const std::filesystem::path d = std::filesystem::temp_directory_path() /
                                  ("granflow_" + suite + "_" + std::to_string(getpid()));
  if (detail::scratch_directory().empty()) {
    detail::scratch_directory() = d;
    std::atexit(detail::remove_scratch_if_passed);
  }
  std::filesystem::create_directories(d);
  return (d / name).string();
}

}  // namespace granflow::testing
