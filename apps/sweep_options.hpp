// The options `granflow sweep` and `granflow critical` share: the runs (--set, --seeds, --jobs,
// --keep, --extend-undecided), the classifier's thresholds, the directory; and their checks.
#pragma once

#include <boost/program_options.hpp>
#include <string>
#include <vector>

#include "apps/sweep_runner.hpp"

namespace granflow::app {

struct SweepArguments {
  std::string keep;
  int jobs = 0, seeds = 1;
  double extend_to_s = 0;
  study::ClassifierRule rule;
};

boost::program_options::options_description sweep_options(SweepArguments& a,
                                                          const char* keep_default);

// Fills `s` from the parsed options (scene, --set, -o and the shared ones) and checks them:
// returns the message for a bad value ("" when all are good). `varied` are the keys the command
// varies itself (a --set of one of them is refused).
std::string sweep_settings(const boost::program_options::variables_map& vm, const SweepArguments& a,
                           const std::vector<std::string>& varied, SweepSettings& s);

// The first line of --help's closing text: the classifier's rule, and the exit statuses.
std::string sweep_help_tail(const study::ClassifierRule& rule);

}  // namespace granflow::app
