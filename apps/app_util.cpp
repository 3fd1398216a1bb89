#include "apps/app_util.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>

#include "apps/mpi_runs.hpp"

namespace granflow::app {

std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  char b[32];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

std::string path_beside_executable(const std::string& name) {
  char self[4096];
  const ssize_t len = readlink("/proc/self/exe", self, sizeof self - 1);
  std::string dir = ".";
  if (len > 0) {
    self[len] = 0;
    dir = std::string(self);
    dir = dir.substr(0, dir.find_last_of('/'));
  }
  return dir + "/" + name;
}

namespace {
// Debian's python3 (with python3-matplotlib) before whatever PATH names first: a pyenv or
// virtualenv python3 on PATH often lacks matplotlib.
std::string python3() {
  return access("/usr/bin/python3", X_OK) == 0 ? "/usr/bin/python3" : "python3";
}
}  // namespace

int run_script_beside_executable(const std::string& script, const std::string& args) {
  return std::system((python3() + " '" + path_beside_executable(script) + "' " + args).c_str());
}

std::string plotting_unavailable(const std::vector<std::string>& scripts) {
  std::string why;
  for (const auto& s : scripts) {
    const std::string path = path_beside_executable(s);
    if (access(path.c_str(), R_OK) != 0) why += (why.empty() ? "" : "; ") + path + " is missing";
  }
  const std::string probe = python3() + " -c 'import matplotlib' >/dev/null 2>&1";
  if (std::system(probe.c_str()) != 0)
    why += (why.empty() ? "" : "; ") + python3() + " cannot import matplotlib";
  return why;
}

int exit_after_output_failure() {
  abort_other_ranks(5);
  std::cout.flush();
  std::cerr.flush();
  std::fflush(nullptr);
  std::_Exit(5);
}

}  // namespace granflow::app
