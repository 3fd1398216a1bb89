// Small pieces every subcommand shares.
#pragma once

#include <boost/program_options.hpp>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

namespace granflow::app {

// Parses the command line; on a bad option prints "<who>: <why>" and returns false (exit 2).
inline bool parse_command_line(int argc, char** argv,
                               const boost::program_options::options_description& opts,
                               const boost::program_options::positional_options_description& pos,
                               boost::program_options::variables_map& vm, const char* who) {
  namespace po = boost::program_options;
  try {
    po::store(po::command_line_parser(argc, argv).options(opts).positional(pos).run(), vm);
    po::notify(vm);
  } catch (const po::error& e) {
    std::cerr << who << ": " << e.what() << "\n";
    return false;
  }
  return true;
}

// A double option with its default, shown in --help as "0.03" rather than the 17 digits of
// 0.029999999999999999 (the value itself is kept exactly).
inline boost::program_options::typed_value<double>* with_default(double* target, double value) {
  std::ostringstream shown;
  shown << value;
  return boost::program_options::value<double>(target)->default_value(value, shown.str());
}

// A number for JSON at full precision; null where JSON has no number (an infinite error: a
// parameter the data do not determine, theory/fit.hpp).
std::string json_number(double v);

// The path of a file beside this executable (apps/CMakeLists.txt copies the plotting scripts
// and the benchmark packing there), so an installed or cloned build finds them from any cwd.
std::string path_beside_executable(const std::string& name);

// Runs a Python script that sits beside this executable (apps/CMakeLists.txt copies the
// plotting scripts there) with Debian's python3; returns the exit status.
int run_script_beside_executable(const std::string& script, const std::string& args);

// What stops those scripts from running, in words ("" when nothing does): a script that is not
// beside this executable (a binary copied out of its build tree), or a python3 that cannot
// import matplotlib. A command that plots at its end asks before it runs anything long.
std::string plotting_unavailable(const std::vector<std::string>& scripts);

// Exit code 5, "output failed", without the library teardown at exit: HDF5 cannot close a file
// whose writes failed, and its exit handler would try again (and crash, or loop) on the file
// that was just reported. Standard streams are flushed first; the system closes the files.
[[noreturn]] int exit_after_output_failure();

}  // namespace granflow::app
