#include <cstdio>

#include "apps/subcommands.hpp"

namespace granflow::app {
int cmd_bench(int, char**) {
  std::fprintf(stderr, "granflow bench: see below\n");
  return 2;
}
}  // namespace granflow::app
