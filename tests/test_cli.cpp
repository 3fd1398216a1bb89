// The granflow command on bad input: a clear message naming the key, a non-zero exit, and no
// file written (an existing file is left untouched).
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace {

struct Result {
  int code;
  std::string output;
};

Result run(const std::string& args) {
  const std::string cmd = std::string(GRANFLOW_BINARY) + " " + args + " 2>&1";
  Result r{-1, ""};
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) r.output += buf;
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

std::string tmp(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("granflow_cli_" + name)).string();
}

}  // namespace

TEST(Cli, HelpListsEveryKey) {
  const Result r = run("run --help");
  EXPECT_EQ(r.code, 0);
  for (const char* key : {"exit_width_m", "kappa_n", "fixed_n", "min_steps_per_contact", "source:"})
    EXPECT_NE(r.output.find(key), std::string::npos) << key;
}

TEST(Cli, BadInputExitsNonZeroAndWritesNothing) {
  const std::string out = tmp("bad.h5");
  std::filesystem::remove(out);
  const struct {
    const char* args;
    const char* expect;
  } cases[] = {
      {"--set contact.stiffnes_scale=2", "contact.stiffnes_scale"},
      {"--set contact.mu=-1", "contact.mu"},
      {"--set channel.exit_width_m=0.07", "channel.exit_width_m"},
      {"--set run.dt_s=1e-5", "run.dt_s"},
      {"--set particles.radius_m=zero", "particles.radius_m"},
  };
  for (const auto& c : cases) {
    const Result r = run(std::string("run ") + c.args + " -q -o " + out);
    EXPECT_EQ(r.code, 2) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.expect), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("allowed"), std::string::npos) << r.output;
    EXPECT_FALSE(std::filesystem::exists(out)) << c.args;
  }
  // Unknown key in a file: the message names the file and the key.
  const std::string ini = tmp("bad.ini");
  std::ofstream(ini) << "[channel]\nwidth_m = 0.06\nexit_wdth_m = 0.01\n";
  const Result r = run("run " + ini + " -q -o " + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("channel.exit_wdth_m"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(ini), std::string::npos) << r.output;
  // An existing result is not clobbered by a bad run.
  std::ofstream(out) << "previous result";
  EXPECT_EQ(run("run --set contact.mu=-1 -q -o " + out).code, 2);
  std::ifstream in(out);
  std::string content;
  std::getline(in, content);
  EXPECT_EQ(content, "previous result");
  std::filesystem::remove(out);
  std::filesystem::remove(ini);
}

TEST(Cli, UnknownCommand) {
  const Result r = run("frobnicate");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("unknown command"), std::string::npos);
}
