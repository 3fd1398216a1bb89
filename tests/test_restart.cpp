// Checkpoint and restart: a run stopped part-way (SIGTERM, or SIGKILL after a periodic
// checkpoint) and continued with `granflow run --restart` writes the same trajectory, bit for
// bit (h5diff of every dataset but the scene record, which names the output file), as the run
// that was never stopped; on 1 and 2 threads and with both integrators. The wall and CPU times it
// reports count both legs.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include "tests/shell_command.hpp"

namespace fs = std::filesystem;
using granflow::testing::shell_command;

namespace {

std::string scratch(const std::string& name) {
  return granflow::testing::scratch_path("restart", name);
}

// More than 1024 grains (so two threads share the work) within 0.12 s: the inflow of
// tests/test_channel_run.cpp's determinism test.
std::string scene(int threads, const std::string& integrator, const std::string& extra) {
  return std::string(GRANFLOW_SOURCE_DIR) +
         "/data/scenes/huang2006.ini --set contact.stiffness_scale=100"
         " --set run.duration_s=0.12 --set inflow.rate_per_s=20000 --set inflow.band_height_m=0.08"
         " --set inflow.fixed_n=0 --set output.frame_interval_s=0.01 --set run.threads=" +
         std::to_string(threads) + " --set run.integrator=" + integrator + " " + extra + " -q";
}

pid_t spawn(const std::string& args, const std::string& log) {
  return granflow::testing::spawn_command(std::string(GRANFLOW_BINARY) + " " + args, log);
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream b;
  b << in.rdbuf();
  return b.str();
}

// Waits until `path` exists (a checkpoint written), at most `seconds`.
bool wait_for_file(const std::string& path, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (fs::exists(path)) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

// The number that follows the first `marker` in `text`; NaN when there is none.
double number_after(const std::string& text, const std::string& marker) {
  const auto at = text.find(marker);
  return at == std::string::npos ? std::nan("") : std::atof(text.c_str() + at + marker.size());
}

// The uninterrupted run, then the stopped and continued one; their trajectories compared.
void check_restart(int threads, const std::string& integrator, int signal,
                   const std::string& extra = "") {
  const std::string tag =
      std::to_string(threads) + integrator + std::to_string(signal) + std::to_string(extra.size());
  const std::string a = scratch("a" + tag + ".h5"), b = scratch("b" + tag + ".h5");
  const auto whole = shell_command(std::string(GRANFLOW_BINARY) + " run " +
                                   scene(threads, integrator, extra) + " -o " + a);
  ASSERT_EQ(whole.code, 0) << whole.output;
  // The run checkpoints every 0.3 s of wall time and is stopped 150 ms after its first
  // checkpoint, part-way (the whole run is 4.5e8 particle-steps, seconds on any core).
  // SIGTERM: it writes a checkpoint as it stops; SIGKILL: nothing more is written, and the
  // restart continues from the periodic checkpoint, repeating what came after it.
  const std::string args =
      "run " + scene(threads, integrator, extra) + " --set run.checkpoint_interval_s=0.3 -o " + b;
  const pid_t pid = spawn(args, b + ".log");
  const std::string checkpoint = b + ".checkpoint";
  ASSERT_TRUE(wait_for_file(checkpoint, 120)) << read_text(b + ".log");
  std::this_thread::sleep_for(std::chrono::milliseconds(150));
  kill(pid, signal);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_FALSE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
      << "the run finished before it could be stopped: lengthen run.duration_s";
  if (signal == SIGTERM) {
    ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 128 + SIGTERM) << read_text(b + ".log");
    EXPECT_NE(read_text(b + ".log").find("--restart " + checkpoint), std::string::npos)
        << read_text(b + ".log");
  }
  ASSERT_FALSE(fs::exists(b)) << "the stopped run wrote its final name";
  const auto resume_start = std::chrono::steady_clock::now();
  const auto resumed = shell_command(std::string(GRANFLOW_BINARY) + " run --restart " + checkpoint);
  const double resume_wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - resume_start).count();
  ASSERT_EQ(resumed.code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("continuing"), std::string::npos) << resumed.output;
  // The wall time reported counts both legs: the first's, from the checkpoint (at least its
  // 0.3 s checkpoint interval), and this one's (at most the command's whole time; the summary
  // prints one decimal, so 0.05 s of rounding).
  const double before_s = number_after(resumed.output, " s after ");
  const double total_s = number_after(resumed.output, "), wall ");
  EXPECT_GE(before_s, 0.3) << resumed.output;
  EXPECT_GE(total_s, before_s - 0.05) << resumed.output;
  EXPECT_LE(total_s, before_s + resume_wall_s + 0.05) << resumed.output;
  // So does the CPU time: the first leg's from the checkpoint, this one's at most the command's
  // whole time on each thread (a waiting thread of the team may spin).
  const double cpu_before_s = number_after(resumed.output, " s of wall time and ");
  const double cpu_total_s = number_after(resumed.output, "(CPU ");
  EXPECT_GT(cpu_before_s, 0) << resumed.output;
  EXPECT_LE(cpu_before_s, threads * before_s + 0.01) << resumed.output;
  EXPECT_GE(cpu_total_s, cpu_before_s - 0.05) << resumed.output;
  EXPECT_LE(cpu_total_s, cpu_before_s + threads * resume_wall_s + 0.05) << resumed.output;
  EXPECT_FALSE(fs::exists(checkpoint)) << "a finished run leaves no checkpoint";
  const auto diff = shell_command("h5diff --exclude-path /parameters " + a + " " + b);
  EXPECT_EQ(diff.code, 0) << threads << " threads, " << integrator << ", signal " << signal << ":\n"
                          << diff.output.substr(0, 2000);
}

}  // namespace

TEST(Restart, SigtermThenRestartIsBitIdenticalOnOneThread) {
  check_restart(1, "velocity_verlet", SIGTERM);
}
TEST(Restart, SigtermThenRestartIsBitIdenticalOnTwoThreads) {
  check_restart(2, "velocity_verlet", SIGTERM);
}
TEST(Restart, SigkillAfterAPeriodicCheckpointThenRestartIsBitIdentical) {
  check_restart(1, "velocity_verlet", SIGKILL);
}
TEST(Restart, GearIntegratorRestartsBitIdentically) {
  check_restart(1, "gear5", SIGTERM);
}
// Contact history (the Cundall-Strack spring of every touching pair) carries over.
TEST(Restart, HistoryOfTheTangentialSpringCarriesOver) {
  check_restart(1, "velocity_verlet", SIGTERM, "--set contact.tangential_law=cundall_strack");
}

// A checkpoint is refused clearly when it is not one, or when its trajectory is gone.
TEST(Restart, BadCheckpointsAreRefused) {
  const std::string not_one = scratch("not.checkpoint");
  std::ofstream(not_one) << "hello";
  auto r = shell_command(std::string(GRANFLOW_BINARY) + " run --restart " + not_one);
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("cannot restart"), std::string::npos) << r.output;
  r = shell_command(std::string(GRANFLOW_BINARY) + " run --restart " + not_one +
                    " --set run.seed=2");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("give no scene, --set or -o"), std::string::npos) << r.output;
}

namespace {

// The paper's scene in a 100 mm channel (tests/test_sweep.cpp's test scene): grains leave
// through the 22 mm exit from about 0.15 s on, so the second half of a 0.5 s run has outflow.
std::string short_channel(const std::string& duration_s, const std::string& extra = "") {
  return std::string(GRANFLOW_SOURCE_DIR) +
         "/data/scenes/huang2006.ini --set contact.stiffness_scale=100 --set channel.height_m=0.1"
         " --set inflow.fixed_n=0 --set inflow.speed_m_s=2 --set channel.exit_width_m=0.022"
         " --set observers.count_interval_s=0.002 --set output.frame_interval_s=0.02"
         " --set run.threads=1 --set run.duration_s=" +
         duration_s + " " + extra + " -q";
}

}  // namespace

// `granflow run --continue`: a 0.25 s run kept its end and a 0.5 s run continued from there
// writes the 0.5 s run made from scratch, bit for bit (h5diff), and reports the same outflow
// over its second half (counted from the removals up to 0.25 s, which the shorter run placed
// at its own half-way mark, 0.125 s).
TEST(Continuation, AContinuedRunIsTheLongerRunBitForBit) {
  const std::string a = scratch("cont_a.h5"), b = scratch("cont_b.h5"), c = scratch("cont_c.h5");
  const std::string bin = std::string(GRANFLOW_BINARY) + " run ";
  const auto shorter = shell_command(bin + short_channel("0.25") + " --end-checkpoint -o " + a);
  ASSERT_EQ(shorter.code, 0) << shorter.output;
  ASSERT_TRUE(fs::exists(a + ".end-checkpoint"));
  const auto whole = shell_command(bin + short_channel("0.5") + " -o " + b);
  ASSERT_EQ(whole.code, 0) << whole.output;
  EXPECT_FALSE(fs::exists(b + ".end-checkpoint")) << "kept only when asked";
  const auto continued =
      shell_command(bin + short_channel("0.5") + " --continue " + a + " -o " + c);
  ASSERT_EQ(continued.code, 0) << continued.output;
  EXPECT_NE(continued.output.find("from t = 0.25 s"), std::string::npos) << continued.output;
  EXPECT_FALSE(fs::exists(c + ".checkpoint"));
  const auto diff = shell_command("h5diff --exclude-path /parameters " + b + " " + c);
  EXPECT_EQ(diff.code, 0) << diff.output.substr(0, 2000);
  const double out_b = number_after(whole.output, "outflow rate (second half of the run): ");
  const double out_c = number_after(continued.output, "outflow rate (second half of the run): ");
  EXPECT_GT(out_b, 100) << whole.output;
  EXPECT_EQ(out_b, out_c) << whole.output << continued.output;
  // Its wall time is its own leg's, not the shorter run's too.
  EXPECT_NE(continued.output.find("continuing"), std::string::npos) << continued.output;
  EXPECT_EQ(continued.output.find(" s after "), std::string::npos) << continued.output;
}

// What cannot be continued is refused by name, exit 2, and nothing is written under the new name.
TEST(Continuation, AnotherSceneAShorterRunOrNoEndAreRefused) {
  const std::string a = scratch("ref_a.h5"), d = scratch("ref_d.h5");
  const std::string bin = std::string(GRANFLOW_BINARY) + " run ";
  ASSERT_EQ(shell_command(bin + short_channel("0.05") + " --end-checkpoint -o " + a).code, 0);
  auto r = shell_command(bin + short_channel("0.1", "--set contact.mu=0.3") + " --continue " + a +
                         " -o " + d);
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("cannot continue"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("contact.mu"), std::string::npos) << r.output;
  r = shell_command(bin + short_channel("0.05") + " --continue " + a + " -o " + d);
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("needs run.duration_s above"), std::string::npos) << r.output;
  const std::string no_end = scratch("ref_b.h5");
  ASSERT_EQ(shell_command(bin + short_channel("0.05") + " -o " + no_end).code, 0);
  r = shell_command(bin + short_channel("0.1") + " --continue " + no_end + " -o " + d);
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("no end checkpoint"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(d));
  EXPECT_FALSE(fs::exists(d + ".checkpoint"));
  // Continuing into the run it continues is refused as an output naming an input.
  r = shell_command(bin + short_channel("0.1") + " --continue " + a + " -o " + a);
  EXPECT_EQ(r.code, 2) << r.output;
}
