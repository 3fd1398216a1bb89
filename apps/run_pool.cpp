#include "apps/run_pool.hpp"

#include <sys/resource.h>
#include <sys/wait.h>

#include <csignal>

#include "apps/child_process.hpp"

namespace granflow::app {

void LocalPool::start(long ticket, const std::vector<std::string>& args, const std::string& log) {
  tickets_[spawn_self(args, log)] = ticket;
}

std::optional<FinishedRun> LocalPool::poll() {
  while (!tickets_.empty()) {
    int status = 0;
    rusage usage{};
    const pid_t pid = wait4(-1, &status, WNOHANG, &usage);
    if (pid <= 0) return std::nullopt;
    const auto it = tickets_.find(pid);
    if (it == tickets_.end()) continue;  // not a run of this pool
    auto seconds = [](const timeval& t) {
      return static_cast<double>(t.tv_sec) + 1e-6 * t.tv_usec;
    };
    const FinishedRun f{it->second,
                        WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status), "",
                        seconds(usage.ru_utime) + seconds(usage.ru_stime)};
    tickets_.erase(it);
    return f;
  }
  return std::nullopt;
}

void LocalPool::stop_all() {
  for (const auto& [pid, ticket] : tickets_) kill(pid, SIGTERM);
}

std::string LocalPool::describe() const {
  return "up to " + std::to_string(slots_) + " at a time, one thread each";
}

}  // namespace granflow::app
