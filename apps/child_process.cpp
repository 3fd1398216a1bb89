#include "apps/child_process.hpp"

#include <fcntl.h>
#include <sys/prctl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <stdexcept>

namespace granflow::app {

pid_t spawn_self(const std::vector<std::string>& args, const std::string& log_path) {
  // Everything the child needs is made before the fork: after it only async-signal-safe calls.
  std::vector<std::string> all{"granflow"};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0)
    throw std::runtime_error(std::string("cannot start a run: fork: ") + std::strerror(errno));
  if (pid > 0) return pid;
  setpgid(0, 0);
  prctl(PR_SET_PDEATHSIG, SIGTERM);
  if (getppid() != parent) _exit(143);  // the parent died before the line above took effect
  const int fd = open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd >= 0) {
    dup2(fd, STDOUT_FILENO);
    dup2(fd, STDERR_FILENO);
  }
  setenv("OMP_NUM_THREADS", "1", 1);
  execv("/proc/self/exe", argv.data());
  const char msg[] = "granflow sweep: cannot start /proc/self/exe\n";
  (void)!write(STDERR_FILENO, msg, sizeof msg - 1);
  _exit(127);
}

std::string last_line(const std::string& path, const std::string& prefix, std::uintmax_t from) {
  std::ifstream f(path);
  if (from > 0) f.seekg(static_cast<std::streamoff>(from));
  std::string line, found;
  while (std::getline(f, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (prefix.empty() ? !line.empty() : line.rfind(prefix, 0) == 0)
      found = line.substr(prefix.size());
  }
  return found;
}

}  // namespace granflow::app
