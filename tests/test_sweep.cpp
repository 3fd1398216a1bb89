// `granflow sweep` end to end on a short, softened channel: a table with a row per run whose
// numbers obey the conservation of grains (growth = achieved inflow - outflow), a narrow exit
// called dense, --keep, and a sweep stopped part-way (SIGTERM, and SIGKILL of the sweep itself)
// that, started again with the same command, reuses the finished point, continues the stopped
// one from its checkpoint and ends with the same table as a sweep never stopped.
#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "tests/shell_command.hpp"

namespace fs = std::filesystem;
using granflow::testing::shell_command;

namespace {

std::string& reference_dir() {
  static std::string dir;
  return dir;
}

std::string scratch(const std::string& name) {
  return granflow::testing::scratch_path("sweep", name);
}

// The paper's channel shortened to 100 mm and softened 100x (physics.md 7; 1000x trips the
// guard's overlap limit of 5% R), rate-driven
// (fixed_n = 0) so the count tells the state; 0.6 s runs with the count sampled every 2 ms.
// D = 40 mm passes the inflow; D = 4 mm (2 grain diameters) clogs or nearly: dense at any speed.
// The wide exit runs first (1-2 s of wall time), so the narrow one (about 8 s) is the one a stop
// catches.
// `granflow COMMAND` on that scene, runs of `duration_s`; the caller adds its own options.
std::string on_test_scene(const std::string& command, const std::string& duration_s = "0.6") {
  return std::string(GRANFLOW_BINARY) + " " + command + " " + GRANFLOW_SOURCE_DIR +
         "/data/scenes/huang2006.ini --set contact.stiffness_scale=100 --set channel.height_m=0.1"
         " --set inflow.fixed_n=0 --set inflow.speed_m_s=2 --set run.duration_s=" +
         duration_s +
         " --set observers.count_interval_s=0.002 --set observers.energy_interval_s=0"
         " --set observers.contacts_interval_s=0 --set output.frame_interval_s=0.02 --jobs 1 ";
}

// The test scene's states differ between realisations, and a change of the engine at the
// rounding level (another build, a new kernel) is another realisation: a test may not rest on
// seed 1's. Measured over seeds 1-12 (sitting 23), the 40 mm exit's |growth| + 3 errors is
// 55-212 /s after 0.4 s, 29-117 /s after 0.6 s, 29-78 after 0.8 s, 9-35 after 1.6 s and 5-15
// after 3.2 s, and its growth never clears 3 errors; so at the default tolerance (2% of the
// inflow, 60 /s) a 0.6 s run is dilute in 6 seeds of 12. Tests that need that end dilute at
// 0.6 s classify with 5% (150 /s); tests of an undecided point that a longer run decides with
// 1% (30 /s): undecided after 0.4 s in every seed, dilute by 3.2 s in every seed.
const std::string kDiluteAt06s = "--growth-tolerance 0.05 ";
const std::string kUndecidedAt04s = "--growth-tolerance 0.01 ";

std::string sweep_args(const std::string& dir, const std::string& extra = "") {
  return on_test_scene("sweep") + "--vary channel.exit_width_m=0.04,0.004 -o " + dir + " " + extra;
}

struct Table {
  std::vector<std::string> header;
  std::vector<std::map<std::string, std::string>> rows;
};

std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> f;
  std::string cur;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"')
        cur += '"', ++i;
      else if (c == '"')
        quoted = false;
      else
        cur += c;
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      f.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  f.push_back(cur);
  return f;
}

Table read_table(const std::string& path) {
  Table t;
  std::ifstream in(path);
  std::string line;
  if (!std::getline(in, line)) return t;
  t.header = split_csv_line(line);
  while (std::getline(in, line)) {
    const auto f = split_csv_line(line);
    std::map<std::string, std::string> row;
    for (std::size_t i = 0; i < f.size() && i < t.header.size(); ++i) row[t.header[i]] = f[i];
    t.rows.push_back(row);
  }
  return t;
}

double num(const std::map<std::string, std::string>& row, const std::string& key) {
  return std::stod(row.at(key));
}

bool wait_for(const std::function<bool()>& ready, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (ready()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

std::size_t files_ending(const std::string& dir, const std::string& suffix) {
  std::size_t n = 0;
  if (!fs::exists(dir)) return 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string s = e.path().string();
    n += s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
  }
  return n;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream b;
  b << in.rdbuf();
  return b.str();
}

// Runs whose log ends with the run's own "status: interrupted" line (they stopped cleanly).
std::size_t interrupted_runs(const std::string& dir) {
  std::size_t n = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() != ".log") continue;
    n += read_text(e.path().string()).find("status: interrupted") != std::string::npos;
  }
  return n;
}

// Every column but the wall and CPU times, which differ between any two runs.
void expect_same_rows(const Table& a, const Table& b, const std::string& also_skip = "") {
  ASSERT_EQ(a.rows.size(), b.rows.size());
  for (std::size_t i = 0; i < a.rows.size(); ++i)
    for (const auto& [k, v] : a.rows[i]) {
      if (k == "wall_time_s" || k == "cpu_time_s" || k == also_skip) continue;
      EXPECT_EQ(v, b.rows[i].at(k)) << "row " << i << ", " << k;
    }
}

// The uninterrupted sweep (--keep all), made once for all the tests that compare with it: ctest
// runs each test in a process of its own, so it is kept on disk under a name of this binary's
// (its size and time) and made under a lock by whichever test asks first.
const Table& reference() {
  static const Table t = [] {
    struct stat b {};
    stat(GRANFLOW_BINARY, &b);
    const std::string dir =
        (fs::temp_directory_path() /
         ("granflow_sweep_reference_" + std::to_string(b.st_size) + "_" +
          std::to_string(b.st_mtim.tv_sec) + "_" + std::to_string(b.st_mtim.tv_nsec)))
            .string();
    const int lock = open((dir + ".lock").c_str(), O_CREAT | O_RDWR, 0644);
    flock(lock, LOCK_EX);
    if (!fs::exists(dir + "/done")) {
      fs::remove_all(dir);
      const auto r = shell_command(sweep_args(dir, "--keep all -q"));
      EXPECT_EQ(r.code, 0) << r.output;
      if (r.code == 0) std::ofstream(dir + "/done") << "made\n";
    }
    flock(lock, LOCK_UN);
    close(lock);
    reference_dir() = dir;
    return read_table(dir + "/sweep.csv");
  }();
  return t;
}

// Stops a sweep with `signal` once its first point is finished and its second is running (and
// past its first checkpoint: run.checkpoint_interval_s is 0.2 s of wall time), then starts it
// again.
void stop_and_continue(int signal) {
  const std::string dir = scratch("stopped" + std::to_string(signal));
  fs::remove_all(dir);
  const std::string extra = "--keep all --set run.checkpoint_interval_s=0.2";
  const pid_t pid = granflow::testing::spawn_command(sweep_args(dir, extra), dir + ".log");
  ASSERT_TRUE(wait_for(
      [&] {
        return files_ending(dir + "/runs", ".row") == 1 &&
               files_ending(dir + "/runs", ".checkpoint") == 1;
      },
      300));
  kill(pid, signal);
  int status = 0;
  waitpid(pid, &status, 0);
  std::ifstream log(dir + ".log");
  std::stringstream text;
  text << log.rdbuf();
  if (signal == SIGTERM) {
    ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 128 + SIGTERM) << text.str();
    EXPECT_NE(text.str().find("the same command continues"), std::string::npos) << text.str();
  }
  // The stopped point has written its checkpoint (SIGKILL: the run gets SIGTERM when its parent
  // dies) and no final trajectory; the table holds the finished point.
  ASSERT_TRUE(wait_for([&] { return interrupted_runs(dir + "/runs") == 1; }, 60))
      << "the stopped run did not write its checkpoint and stop";
  EXPECT_EQ(files_ending(dir + "/runs", ".h5.partial"), 1u);
  EXPECT_EQ(read_table(dir + "/sweep.csv").rows.size(), 1u);
  const auto again_start = std::chrono::steady_clock::now();
  const auto again = shell_command(sweep_args(dir, extra));
  const double again_wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - again_start).count();
  ASSERT_EQ(again.code, 0) << again.output;
  EXPECT_NE(
      again.output.find("1 finished before (reused), 1 to run (1 continue from their checkpoints)"),
      std::string::npos)
      << again.output;
  const Table t = read_table(dir + "/sweep.csv");
  expect_same_rows(reference(), t);
  // The continued point's wall time counts its first leg, as its checkpoint recorded it (at
  // least the 0.2 s checkpoint interval; its log says how much), and the second (at most the
  // second command's time).
  int continued = 0;
  for (const auto& row : t.rows) {
    std::ifstream point_log(dir + "/runs/" + fs::path(row.at("trajectory")).stem().string() +
                            ".log");
    std::stringstream pl;
    pl << point_log.rdbuf();
    const std::string marker = " s after ";
    const auto at = pl.str().find(marker);
    if (at == std::string::npos) continue;  // the point that finished in the first command
    ++continued;
    const double before_s = std::atof(pl.str().c_str() + at + marker.size());
    EXPECT_GE(before_s, 0.2) << pl.str();
    EXPECT_GE(num(row, "wall_time_s"), before_s) << pl.str();
    EXPECT_LE(num(row, "wall_time_s"), before_s + again_wall_s) << pl.str();
    // Its CPU time as well: the first leg's (the checkpoint's, in its log), then this leg's,
    // which the second command measured of its child; one thread, so at most its wall time.
    const std::string cpu_marker = " s of wall time and ";
    const auto cpu_at = pl.str().find(cpu_marker);
    ASSERT_NE(cpu_at, std::string::npos) << pl.str();
    const double cpu_before_s = std::atof(pl.str().c_str() + cpu_at + cpu_marker.size());
    EXPECT_GT(cpu_before_s, 0) << pl.str();
    EXPECT_GE(num(row, "cpu_time_s"), cpu_before_s) << pl.str();
    EXPECT_LE(num(row, "cpu_time_s"), num(row, "wall_time_s") + 0.05) << pl.str();
  }
  EXPECT_EQ(continued, 1);
}

}  // namespace

TEST(Sweep, TheTableHasARowPerRunThatConservesGrains) {
  const Table& t = reference();
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.header.front(), "channel.exit_width_m");
  for (const auto& row : t.rows) {
    // Grains are conserved: what stays is what came in minus what left, within the errors
    // (4 combined standard errors; the count's errors and the block rates' are independent
    // estimates of the same balance).
    const double balance = num(row, "inflow_achieved_per_s") - num(row, "outflow_per_s");
    const double error =
        std::hypot(num(row, "growth_stderr_per_s"),
                   std::hypot(num(row, "inflow_stderr_per_s"), num(row, "outflow_stderr_per_s")));
    EXPECT_NEAR(num(row, "growth_per_s"), balance, 4 * error + 1) << row.at("reason");
    EXPECT_EQ(num(row, "window_from_s"), 0.3);
    EXPECT_EQ(num(row, "window_to_s"), 0.6);
    EXPECT_GT(num(row, "steps"), 0);
    // The run's cost in CPU seconds, measured of the child (one thread: at most its wall time).
    EXPECT_GT(num(row, "cpu_time_s"), 0);
    EXPECT_LE(num(row, "cpu_time_s"), num(row, "wall_time_s") + 0.05);
    EXPECT_EQ(row.at("run_status"), "complete");
    EXPECT_TRUE(fs::exists(reference_dir() + "/runs/" + row.at("trajectory")));
  }
  const auto& narrow = t.rows[1];
  EXPECT_EQ(narrow.at("channel.exit_width_m"), "0.004");
  EXPECT_EQ(narrow.at("state"), "dense") << narrow.at("reason");
  EXPECT_GT(num(narrow, "growth_per_s"), 2000);  // most of the 3000 /s stays
  // The wide exit passes the inflow: not dense. Whether 0.6 s suffice to call it dilute depends
  // on the build: the ASan build (other rounding, so another chaotic trajectory) finds the first
  // pile still draining at -38 +- 11 /s (undecided) where the Release build finds it steady. The
  // dilute call itself is tested on stored runs (tests/test_study.cpp).
  EXPECT_NE(t.rows[0].at("state"), "dense") << t.rows[0].at("reason");
  EXPECT_GT(num(t.rows[0], "outflow_per_s"), 2000) << t.rows[0].at("reason");
  // h5py reads the same table, with units and the rule.
  const auto py = shell_command(
      "/usr/bin/python3 -c \"import h5py; f = h5py.File('" + reference_dir() +
      "/sweep.h5'); g = f['sweep']; print(g['state'].asstr()[1], g['outflow_per_s'].attrs['unit'], "
      "len(g['seed']), 'dense:' in g.attrs['classifier_rule'])\"");
  ASSERT_EQ(py.code, 0) << py.output;
  EXPECT_EQ(py.output, "dense 1/s 2 True\n");
}

TEST(Sweep, KeepChoosesWhatEachRunLeaves) {
  const std::string dir = scratch("keep");
  const auto none = shell_command(sweep_args(dir + "_none", "--keep none -q"));
  ASSERT_EQ(none.code, 0) << none.output;
  EXPECT_EQ(files_ending(dir + "_none/runs", ".h5"), 0u);
  const Table t = read_table(dir + "_none/sweep.csv");
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.rows[0].at("trajectory"), "");
  expect_same_rows(reference(), t, "trajectory");  // the table does not depend on what is kept
  const auto obs = shell_command(sweep_args(dir + "_obs", "--keep observables -q"));
  ASSERT_EQ(obs.code, 0) << obs.output;
  const Table o = read_table(dir + "_obs/sweep.csv");
  ASSERT_EQ(o.rows.size(), 2u);
  const std::string file = dir + "_obs/runs/" + o.rows[0].at("trajectory");
  const auto ls = shell_command("h5ls " + file);
  EXPECT_EQ(ls.output.find("particles"), std::string::npos) << ls.output;
  EXPECT_NE(ls.output.find("observables"), std::string::npos) << ls.output;
  // The observables left are those of the full file.
  const std::string full = reference_dir() + "/runs/" + reference().rows[0].at("trajectory");
  const auto diff = shell_command("h5diff " + file + " " + full + " /observables");
  EXPECT_EQ(diff.code, 0) << diff.output.substr(0, 1000);
}

TEST(Sweep, AStoppedSweepContinuesWhereItStopped) {
  stop_and_continue(SIGTERM);
}

TEST(Sweep, AKilledSweepContinuesFromItsRunsCheckpoints) {
  stop_and_continue(SIGKILL);
}

TEST(Sweep, BadInputIsRefusedBeforeAnythingRuns) {
  const std::string dir = scratch("bad");
  for (const std::string extra :
       {"--vary channel.exit_width_m=0.01 --set channel.exit_width_m=0.02",  // varied and set
        "--vary channel.exit_width_m=-1,0.01",  // a value out of the key's range
        "--vary nosuch.key=1,2", "--keep some", "--jobs -1", "--set output.file=x.h5"}) {
    const auto r = shell_command(std::string(GRANFLOW_BINARY) + " sweep " + GRANFLOW_SOURCE_DIR +
                                 "/data/scenes/huang2006.ini --vary inflow.speed_m_s=0,2 -o " +
                                 dir + " " + extra);
    EXPECT_EQ(r.code, 2) << extra << "\n" << r.output;
    EXPECT_FALSE(fs::exists(dir + "/runs")) << extra;
  }
  const auto v =
      shell_command(std::string(GRANFLOW_BINARY) + " sweep " + GRANFLOW_SOURCE_DIR +
                    "/data/scenes/huang2006.ini --vary channel.exit_width_m=-1,0.01 -o " + dir);
  EXPECT_NE(v.output.find("channel.exit_width_m"), std::string::npos) << v.output;
}

TEST(Critical, BisectsBetweenADenseAndADiluteRunAndReusesItsRuns) {
  const std::string dir = scratch("critical");
  const std::string cmd = on_test_scene("critical") + kDiluteAt06s +
                          "--bracket 0.004,0.04 --tolerance 0.01 -q --json -o " + dir;
  const auto first = shell_command(cmd);
  ASSERT_EQ(first.code, 0) << first.output;
  const Table runs = read_table(dir + "/sweep.csv");
  // The two ends and up to two halvings (36 mm -> 18 -> 9 mm, within the 10 mm tolerance); an
  // undecided midpoint adds at most one halving on each side of it.
  ASSERT_GE(runs.rows.size(), 3u) << first.output;
  ASSERT_LE(runs.rows.size(), 6u) << first.output;
  EXPECT_EQ(runs.rows[0].at("channel.exit_width_m"), "0.004");
  EXPECT_EQ(runs.rows[0].at("state"), "dense");
  EXPECT_EQ(runs.rows[1].at("channel.exit_width_m"), "0.04");
  EXPECT_EQ(runs.rows[2].at("channel.exit_width_m"), "0.022");  // the first midpoint
  // The bracket kept is a dense run below a dilute one, and the answer lies inside it.
  double dense_max = 0, dilute_min = 1;
  for (const auto& r : runs.rows) {
    const double d = num(r, "channel.exit_width_m");
    if (r.at("state") == "dense") dense_max = std::max(dense_max, d);
    if (r.at("state") == "dilute") dilute_min = std::min(dilute_min, d);
  }
  const Table result = read_table(dir + "/critical.csv");
  ASSERT_EQ(result.rows.size(), 1u);
  const double dc = num(result.rows[0], "critical_exit_width_m");
  EXPECT_GE(dc, dense_max);
  EXPECT_LE(dc, dilute_min);
  bool any_undecided = false;
  for (const auto& r : runs.rows) any_undecided |= r.at("state") == "undecided";
  if (!any_undecided) {
    EXPECT_LE(dilute_min - dense_max, 0.01);
  }
  // One seed: the error is the bracket's, half-width / sqrt(3).
  EXPECT_NEAR(num(result.rows[0], "error"), 0.5 * (dilute_min - dense_max) / std::sqrt(3.0), 1e-9);
  EXPECT_NE(first.output.find("\"critical\": "), std::string::npos) << first.output;
  // The same command again runs nothing and gives the same answer: every point of the search,
  // each the one the last asked for next, is found finished as it is asked for.
  const auto again = shell_command(cmd);
  ASSERT_EQ(again.code, 0) << again.output;
  EXPECT_NE(
      again.output.find(std::to_string(runs.rows.size()) + " finished before (reused), 0 to run"),
      std::string::npos)
      << again.output;
  EXPECT_EQ(read_table(dir + "/critical.csv").rows[0].at("critical_exit_width_m"),
            result.rows[0].at("critical_exit_width_m"));
  // The dilute end run again (its record and file removed): the midpoints after it are found
  // finished once it is, and the table still lists every run (it once kept only those up to
  // the last run that ran).
  const std::string stem = dir + "/runs/" + fs::path(runs.rows[1].at("trajectory")).stem().string();
  fs::remove(stem + ".row");
  fs::remove(stem + ".h5");
  const auto third = shell_command(cmd);
  ASSERT_EQ(third.code, 0) << third.output;
  EXPECT_NE(third.output.find("1 to run"), std::string::npos) << third.output;
  expect_same_rows(runs, read_table(dir + "/sweep.csv"));
}

// A run the stability guard stops has no flow state: the search says which run was stopped and
// why, never that its point came out undecided. A limit of 1e-4 R stops every run at its first
// firm contact.
TEST(Critical, ARunStoppedByTheGuardIsNamedAsSuch) {
  const std::string dir = scratch("critical_guard");
  const auto r = shell_command(on_test_scene("critical") +
                               "--set guard.max_overlap_fraction=1e-4 --bracket 0.004,0.04 "
                               "--tolerance 0.01 -q -o " +
                               dir);
  EXPECT_EQ(r.code, 1) << r.output;  // no d_c: the search failed
  const Table runs = read_table(dir + "/sweep.csv");
  ASSERT_GE(runs.rows.size(), 1u) << r.output;
  EXPECT_EQ(runs.rows[0].at("run_status"), "stopped by the stability guard");
  const Table result = read_table(dir + "/critical.csv");
  ASSERT_EQ(result.rows.size(), 1u);
  const std::string note = result.rows[0].at("note");
  EXPECT_NE(note.find("end 0.004 was stopped by the stability guard (overlap"), std::string::npos)
      << note;
  EXPECT_EQ(note.find("came out undecided"), std::string::npos) << note;
  EXPECT_EQ(note.find("move it"), std::string::npos) << note;
  // Asked again with longer runs allowed, the stopped runs are reused, not extended: they
  // would stop where they did (sitting 22's study ran a guard-stopped point again for 4 s).
  const auto again = shell_command(on_test_scene("critical") +
                                   "--set guard.max_overlap_fraction=1e-4 --bracket 0.004,0.04 "
                                   "--tolerance 0.01 --extend-undecided 1.2 -q -o " +
                                   dir);
  EXPECT_EQ(again.code, 1) << again.output;
  EXPECT_EQ(again.output.find("extended to"), std::string::npos) << again.output;
  for (const auto& row : read_table(dir + "/sweep.csv").rows)
    EXPECT_EQ(num(row, "duration_s"), 0.6) << row.at("channel.exit_width_m");
}

TEST(Study, AReducedStudyMakesItsTablesFiguresAndSummary) {
  const std::string dir = scratch("study");
  const auto r = shell_command(std::string(GRANFLOW_BINARY) + " study " + GRANFLOW_SOURCE_DIR +
                               "/tests/data/study_small.ini --jobs 1 -o " + dir);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(read_table(dir + "/discharge/sweep.csv").rows.size(), 2u);
  const Table crit = read_table(dir + "/critical/critical.csv");
  ASSERT_EQ(crit.rows.size(), 1u);
  // sqrt(v0^2 + 2 g L) with v0 = 2 m/s, g = 9.8 m/s^2, L = 0.1 m.
  EXPECT_NEAR(num(crit.rows[0], "arrival_m_s"), std::sqrt(4 + 2 * 9.8 * 0.1), 1e-9);
  for (const char* png : {"/fig4_outflow_against_exit.png", "/fig3_dc_against_arrival.png",
                          "/fig5_density_maps.png", "/fig6_speed_maps.png", "/fig_pile_v2.png"}) {
    std::ifstream in(dir + png, std::ios::binary);
    char magic[8] = {};
    in.read(magic, 8);
    EXPECT_EQ(std::string(magic + 1, 3), "PNG") << png;
  }
  std::ifstream in(dir + "/summary.md");
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_NE(text.str().find("## Critical exit width"), std::string::npos) << text.str();
  EXPECT_NE(text.str().find("| 2 | 2.44 |"), std::string::npos) << text.str();
  // Each step printed the command it ran.
  EXPECT_NE(r.output.find("granflow study: granflow sweep"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("granflow study: granflow critical"), std::string::npos) << r.output;
  // The study file's classifier settings reach every step.
  EXPECT_NE(r.output.find("--jobs 1 --growth-tolerance 0.05 --speed 2"), std::string::npos)
      << r.output;
  // The outflow against pile height is measured on the run at the dense end (0.004 m here).
  EXPECT_NE(r.output.find("granflow study: granflow fit pile"), std::string::npos) << r.output;
  EXPECT_GE(read_table(dir + "/fig_pile_v2.png.samples.csv").rows.size(), 10u);
  // The maps' exit (0.022 m) is the search's midpoint: its run, the same scene, is the maps' run
  // (no maps sweep), and its fields are made from it.
  EXPECT_FALSE(std::filesystem::exists(dir + "/maps/runs")) << r.output;
  EXPECT_TRUE(std::filesystem::exists(dir + "/maps/fields_v2.h5")) << r.output;
}

// A granflow copied out of its build tree has no plotting scripts beside it: the study says so
// before it runs anything (it used to stop after its runs, at the first figure), and with
// --no-figures it makes the runs, the tables and the pile's samples without them.
TEST(Study, AStudyThatCannotPlotSaysSoBeforeItRuns) {
  const std::string bin = scratch("lone_binary");
  fs::remove_all(bin);
  fs::create_directories(bin);
  fs::copy_file(GRANFLOW_BINARY, bin + "/granflow");
  const std::string study = scratch("study_no_plots.ini");
  std::ofstream(study) << "[study]\nscene = " << GRANFLOW_SOURCE_DIR
                       << "/data/scenes/huang2006.ini\nspeeds = 2\n"
                          "set = contact.stiffness_scale=100\nset = channel.height_m=0.1\n"
                          "set = inflow.fixed_n=0\nset = run.duration_s=0.6\n"
                          "set = observers.count_interval_s=0.002\n"
                          "set = observers.energy_interval_s=0\n"
                          "set = observers.contacts_interval_s=0\n"
                          "[critical]\nbracket = 0.004,0.04\ntolerance = 0.036\n"
                          "growth_tolerance = 0.05\n";  // kDiluteAt06s
  const std::string dir = scratch("study_no_plots");
  fs::remove_all(dir);
  const auto refused = shell_command(bin + "/granflow study " + study + " --jobs 1 -o " + dir);
  EXPECT_EQ(refused.code, 2) << refused.output;
  EXPECT_NE(refused.output.find("plot_study.py is missing"), std::string::npos) << refused.output;
  EXPECT_NE(refused.output.find("nothing was run"), std::string::npos) << refused.output;
  EXPECT_FALSE(fs::exists(dir + "/critical")) << refused.output;

  const auto tables =
      shell_command(bin + "/granflow study " + study + " --no-figures --jobs 1 -o " + dir);
  ASSERT_EQ(tables.code, 0) << tables.output;
  const Table runs = read_table(dir + "/critical/sweep.csv");
  ASSERT_EQ(runs.rows.size(), 2u) << tables.output;  // the bracket's ends; no midpoint
  EXPECT_EQ(runs.rows[0].at("state"), "dense") << runs.rows[0].at("reason");
  EXPECT_GE(read_table(dir + "/pile_v2_samples.csv").rows.size(), 10u) << tables.output;
  EXPECT_FALSE(fs::exists(dir + "/fig_pile_v2.png"));
  EXPECT_FALSE(fs::exists(dir + "/summary.md"));
}

TEST(Study, AStudyFileWithAnUnknownOrMissingKeyIsRefused) {
  const std::string bad = scratch("bad_study.ini");
  std::ofstream(bad) << "[study]\nscene = x.ini\nspeeds = 0\nwrong = 1\n";
  const auto r =
      shell_command(std::string(GRANFLOW_BINARY) + " study " + bad + " -o " + scratch("bad_study"));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("study.wrong"), std::string::npos) << r.output;
  std::ofstream(bad) << "[study]\nscene = x.ini\nspeeds = 0\n";
  const auto m =
      shell_command(std::string(GRANFLOW_BINARY) + " study " + bad + " -o " + scratch("bad_study"));
  EXPECT_EQ(m.code, 2) << m.output;
  EXPECT_NE(m.output.find("is required but missing"), std::string::npos) << m.output;
}

// The wide exit's 0.4 s run is undecided at a tolerance of 30 /s (kUndecidedAt04s); run again
// with twice the duration until it is decided, it is dilute by 3.2 s. The table keeps every
// row, each undecided one followed by its longer run.
TEST(Sweep, AnUndecidedRunIsExtendedUpToTheLimit) {
  const std::string dir = scratch("extend");
  const auto r = shell_command(on_test_scene("sweep", "0.4") + kUndecidedAt04s +
                               "--vary channel.exit_width_m=0.04 --extend-undecided 3.2 "
                               "--keep none -o " +
                               dir);
  ASSERT_EQ(r.code, 0) << r.output;
  const Table t = read_table(dir + "/sweep.csv");
  ASSERT_GE(t.rows.size(), 2u) << r.output;
  ASSERT_LE(t.rows.size(), 4u) << r.output;
  EXPECT_NE(r.output.find("extended to 0.8 s"), std::string::npos) << r.output;
  double duration = 0.4;
  for (std::size_t i = 0; i < t.rows.size(); ++i, duration *= 2) {
    EXPECT_EQ(num(t.rows[i], "duration_s"), duration);
    EXPECT_EQ(t.rows[i].at("state"), i + 1 < t.rows.size() ? "undecided" : "dilute")
        << t.rows[i].at("reason");
  }
}

// A point that finished undecided in an earlier invocation is extended when the same command
// now allows it (the extension is a point of its own, so a third invocation reuses both).
TEST(Sweep, AnUndecidedPointFinishedBeforeIsExtendedWhenAllowed) {
  const std::string dir = scratch("extend_later");
  const std::string cmd = on_test_scene("sweep", "0.4") + kUndecidedAt04s +
                          "--vary channel.exit_width_m=0.04 --keep none -o " + dir;
  const auto first = shell_command(cmd);
  ASSERT_EQ(first.code, 0) << first.output;
  ASSERT_EQ(read_table(dir + "/sweep.csv").rows.at(0).at("state"), "undecided");
  const auto second = shell_command(cmd + " --extend-undecided 3.2");
  ASSERT_EQ(second.code, 0) << second.output;
  EXPECT_NE(second.output.find("was undecided: extended to 0.8 s"), std::string::npos)
      << second.output;
  const Table t = read_table(dir + "/sweep.csv");
  ASSERT_GE(t.rows.size(), 2u) << second.output;
  EXPECT_EQ(num(t.rows[1], "duration_s"), 0.8);
  EXPECT_EQ(t.rows.back().at("state"), "dilute") << t.rows.back().at("reason");
  const auto third = shell_command(cmd + " --extend-undecided 3.2");
  EXPECT_NE(
      third.output.find(std::to_string(t.rows.size()) + " finished before (reused), 0 to run"),
      std::string::npos)
      << third.output;
}

// A reused row keeps the state its rule gave it, and a sweep under another rule says so;
// --reanalyse classifies finished points again from their files, nothing rerun: the wide exit's
// 0.4 s run, undecided at a growth tolerance of 1% of the inflow (kUndecidedAt04s: |growth| +
// 3 errors is 55-212 /s), is dilute at 10% (300 /s) with a drift of 3% (90 /s: the growth, at
// most 46 /s, is no slow filling), and back under the first rule its row is the first one's
// again, to the word, though its frames were dropped since (--keep observables: the pile
// height comes from the row).
TEST(Sweep, ReanalyseClassifiesFinishedRunsAgainWithoutRunningThem) {
  const std::string dir = scratch("reanalyse");
  fs::remove_all(dir);
  const std::string runs = on_test_scene("sweep", "0.4") +
                           "--vary channel.exit_width_m=0.04 --keep observables -o " + dir + " ";
  const std::string cmd = runs + kUndecidedAt04s;
  const std::string loose = "--growth-tolerance 0.1 --drift 0.03";
  const auto first = shell_command(cmd);
  ASSERT_EQ(first.code, 0) << first.output;
  const auto was = read_table(dir + "/sweep.csv").rows.at(0);
  ASSERT_EQ(was.at("state"), "undecided") << was.at("reason");
  // Reused under another rule without --reanalyse, the row stands and the sweep says so.
  const auto told = shell_command(runs + loose);
  ASSERT_EQ(told.code, 0) << told.output;
  EXPECT_NE(told.output.find("1 reused row(s) were classified by another rule than this "
                             "command's, 0 by one their record did not keep"),
            std::string::npos)
      << told.output;
  const auto kept = read_table(dir + "/sweep.csv").rows.at(0);
  EXPECT_EQ(kept.at("state"), "undecided");
  // Its row names the rule that gave its state, which is not this table's.
  EXPECT_EQ(was.at("rule"), "this table's");
  EXPECT_NE(kept.at("rule").find("T = 0.01 x the scene's inflow rate"), std::string::npos)
      << kept.at("rule");

  const auto looser = shell_command(runs + loose + " --reanalyse");
  ASSERT_EQ(looser.code, 0) << looser.output;
  EXPECT_NE(looser.output.find("1 finished before (reused), 0 to run"), std::string::npos)
      << looser.output;
  EXPECT_NE(looser.output.find("analysed again: dilute, was undecided"), std::string::npos)
      << looser.output;
  EXPECT_NE(looser.output.find("analysed again: 1 of the reused points, 1 changed state"),
            std::string::npos)
      << looser.output;
  const auto now = read_table(dir + "/sweep.csv").rows.at(0);
  EXPECT_EQ(now.at("state"), "dilute") << now.at("reason");
  EXPECT_EQ(now.at("rule"), "this table's");
  EXPECT_NE(now.at("reason").find("within 300 /s"), std::string::npos) << now.at("reason");
  EXPECT_EQ(now.at("outflow_per_s"), was.at("outflow_per_s"));
  EXPECT_EQ(now.at("wall_time_s"), was.at("wall_time_s"));

  const auto back = shell_command(cmd + " --reanalyse");
  ASSERT_EQ(back.code, 0) << back.output;
  const auto again = read_table(dir + "/sweep.csv").rows.at(0);
  for (const char* k : {"state", "reason", "pile_height_m", "growth_per_s", "steps"})
    EXPECT_EQ(again.at(k), was.at(k)) << k;
  const auto same_rule = shell_command(cmd);
  EXPECT_EQ(same_rule.output.find("another rule"), std::string::npos) << same_rule.output;
}

// Runs keyed by an older scene-key version (before the automatic dt was part of the key) have
// other names and keys: they are not reused, and the sweep says so instead of re-running their
// points in silence.
TEST(Sweep, RunsOfAnOlderSceneKeyVersionAreNamedAndNotReused) {
  const std::string dir = scratch("old_keys");
  fs::remove_all(dir);
  const std::string cmd =
      on_test_scene("sweep", "0.4") + "--vary channel.exit_width_m=0.04 --keep none -o " + dir;
  const auto first = shell_command(cmd);
  ASSERT_EQ(first.code, 0) << first.output;
  ASSERT_EQ(files_ending(dir + "/runs", ".row"), 1u);
  fs::path row;
  for (const auto& e : fs::directory_iterator(dir + "/runs"))
    if (e.path().extension() == ".row") row = e.path();
  std::ifstream in(row);
  std::ofstream old(dir + "/runs/old_point.row");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("scene_key_version = ", 0) == 0) continue;  // version 1 wrote none
    old << (line.rfind("scene_key = ", 0) == 0 ? "scene_key = 00000000deadbeef" : line) << "\n";
  }
  old.close();
  const auto again = shell_command(cmd);
  ASSERT_EQ(again.code, 0) << again.output;
  EXPECT_NE(again.output.find("1 finished run(s) in " + dir + "/runs were keyed by an older"),
            std::string::npos)
      << again.output;
  EXPECT_NE(again.output.find("1 finished before (reused), 0 to run"), std::string::npos)
      << again.output;
}

// A search reads an extended point's longest run: the dilute end, undecided after 0.4 s at a
// tolerance of 30 /s (kUndecidedAt04s), is dilute after at most 3.2 s and the bisection goes on
// from it (its midpoint, 22 mm, is dense after 0.4 s in every seed: growth 282-395 /s).
TEST(Critical, AnExtendedEndDecidesTheSearch) {
  const std::string dir = scratch("critical_extend");
  const auto r = shell_command(on_test_scene("critical", "0.4") + kUndecidedAt04s +
                               "--bracket 0.004,0.04 --tolerance 0.02 --extend-undecided 3.2 "
                               "--keep none -q -o " +
                               dir);
  ASSERT_EQ(r.code, 0) << r.output;
  const Table runs = read_table(dir + "/sweep.csv");
  double extended_to = 0;  // the dilute end's decided run
  for (const auto& row : runs.rows)
    if (row.at("channel.exit_width_m") == "0.04" && num(row, "duration_s") > 0.4 &&
        row.at("state") == "dilute")
      extended_to = num(row, "duration_s");
  EXPECT_GT(extended_to, 0.4) << r.output;
  const Table result = read_table(dir + "/critical.csv");
  ASSERT_EQ(result.rows.size(), 1u);
  EXPECT_FALSE(result.rows[0].at("critical_exit_width_m").empty()) << result.rows[0].at("note");
  // The 0.8 s run continued the 0.4 s one from its end (dem/continuation.hpp), and so on; the
  // decided one is that run made from scratch: the same numbers to the last digit; no end
  // checkpoint is left.
  bool continued = false;
  for (const auto& e : fs::directory_iterator(dir + "/runs")) {
    EXPECT_EQ(e.path().string().find(".end-checkpoint"), std::string::npos) << e.path();
    if (e.path().extension() == ".log")
      continued |= read_text(e.path().string()).find("from t = 0.4 s") != std::string::npos;
  }
  EXPECT_TRUE(continued) << "no run log says it continued from t = 0.4 s";
  const std::string fresh = scratch("critical_extend_fresh");
  char duration[16];
  std::snprintf(duration, sizeof duration, "%g", extended_to);
  const auto f = shell_command(on_test_scene("sweep", duration) + kUndecidedAt04s +
                               "--vary channel.exit_width_m=0.04 --keep none -q -o " + fresh);
  ASSERT_EQ(f.code, 0) << f.output;
  const Table once = read_table(fresh + "/sweep.csv");
  ASSERT_EQ(once.rows.size(), 1u);
  int compared = 0;
  for (const auto& row : runs.rows) {
    if (row.at("channel.exit_width_m") != "0.04" || num(row, "duration_s") != extended_to) continue;
    for (const char* k : {"growth_per_s", "outflow_per_s", "final_count", "state"})
      EXPECT_EQ(row.at(k), once.rows[0].at(k)) << k;
    ++compared;
  }
  EXPECT_EQ(compared, 1);
}

// An extension that comes out undecided is extended again, from its own end: 0.4 -> 0.8 ->
// 1.6 s. A tolerance of 0.1% of the inflow (3 /s, no drift allowed) and a margin of 10 standard
// errors (--z) keep every leg undecided in any realisation: dilute would need |G| + 10 s_G <
// 3 /s, dense G > 3 /s + 10 s_G, where the 40 mm exit's |G| + 3 s_G is 55-212 /s at 0.4 s and
// 9-35 /s at 1.6 s over 12 seeds (above). At 3 errors a realisation can be dense at 0.4 s: the
// baseline build's was (G = 61.8 +- 15.1 /s; sitting 30). (Sitting 22: the second extension
// gave run.duration_s twice and the sweep died.)
TEST(Sweep, AnExtensionIsExtendedAgainFromItsOwnEnd) {
  const std::string dir = scratch("extend_twice");
  const auto r = shell_command(on_test_scene("sweep", "0.4") +
                               "--vary channel.exit_width_m=0.04 --growth-tolerance 0.001 "
                               "--drift 0 --z 10 --extend-undecided 1.6 --keep none -q -o " +
                               dir);
  ASSERT_EQ(r.code, 0) << r.output;
  const Table runs = read_table(dir + "/sweep.csv");
  ASSERT_EQ(runs.rows.size(), 3u) << r.output;
  const double durations[] = {0.4, 0.8, 1.6};
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(num(runs.rows[i], "duration_s"), durations[i]);
    EXPECT_EQ(runs.rows[i].at("state"), "undecided") << runs.rows[i].at("reason");
  }
  bool from_08 = false;
  for (const auto& e : fs::directory_iterator(dir + "/runs"))
    if (e.path().extension() == ".log")
      from_08 |= read_text(e.path().string()).find("from t = 0.8 s") != std::string::npos;
  EXPECT_TRUE(from_08) << "the 1.6 s run did not continue the 0.8 s one";
  // The end line counts the plan's points apart from their longer runs.
  EXPECT_NE(r.output.find("1 of 1 points finished, 2 longer runs of undecided ones"),
            std::string::npos)
      << r.output;
}

TEST(Critical, TheInflowSearchHasItsDenseEndAtTheLargerInflow) {
  // The dual view: at a fixed exit, the critical inflow. 1000 /s through 22 mm is dilute; 5000 /s
  // is dense; one halving to 3000 /s meets the tolerance of 2000 /s. A pipeline test in 0.6 s
  // runs, so a loose rule: growth tolerance 15% of the inflow, drift 14%. Over seeds 1-12
  // (sitting 23), at 1000 /s the count still grows by -6 to 68 /s (|growth| + 3 errors up to
  // 98 /s: at 10% and the default drift 5 of 12 seeds were undecided), at 3000 /s by 112-193,
  // at 5000 /s by 1375-1829 /s (3 errors at most 146).
  const std::string dir = scratch("critical_inflow");
  const auto r =
      shell_command(on_test_scene("critical") +
                    "--search inflow.rate_per_s --bracket 1000,5000 --tolerance 2000"
                    " --vary channel.exit_width_m=0.022 --growth-tolerance 0.15 --drift 0.14"
                    " --keep none -q -o " +
                    dir);
  ASSERT_EQ(r.code, 0) << r.output;
  const Table runs = read_table(dir + "/sweep.csv");
  ASSERT_EQ(runs.rows.size(), 3u) << r.output;
  EXPECT_EQ(runs.rows[0].at("inflow.rate_per_s"), "5000");
  EXPECT_EQ(runs.rows[0].at("state"), "dense") << runs.rows[0].at("reason");
  EXPECT_EQ(runs.rows[1].at("inflow.rate_per_s"), "1000");
  EXPECT_EQ(runs.rows[1].at("state"), "dilute") << runs.rows[1].at("reason");
  EXPECT_EQ(runs.rows[2].at("inflow.rate_per_s"), "3000");
  const Table result = read_table(dir + "/critical.csv");
  ASSERT_EQ(result.rows.size(), 1u);
  EXPECT_EQ(result.rows[0].at("channel.exit_width_m"), "0.022");
  const double qc = num(result.rows[0], "critical_rate_per_s");
  // The middle of [1000, 3000] or [3000, 5000], or of [1000, 5000] if 3000 /s is undecided.
  EXPECT_TRUE(qc == 2000 || qc == 4000 || qc == 3000) << qc;
  EXPECT_NE(r.output.find("no model prediction for the inflow search"), std::string::npos)
      << r.output;
}

#ifdef GRANFLOW_MPIEXEC
namespace {

// Open MPI's mpirun as root (CI's machines) and on a machine with fewer cores than ranks.
std::string mpirun(int ranks) {
  return "env OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 " GRANFLOW_MPIEXEC
         " --oversubscribe -np " +
         std::to_string(ranks) + " ";
}

// The `granflow sweep` process that is MPI rank `rank` of the job writing into `dir`.
pid_t sweep_rank(int rank, const std::string& dir) {
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream cmd(e.path() / "cmdline"), env(e.path() / "environ");
    std::stringstream c, v;
    c << cmd.rdbuf();
    v << env.rdbuf();
    const std::string args = c.str(), vars = v.str();
    if (args.find(std::string("sweep") + '\0') == std::string::npos ||
        args.find(dir) == std::string::npos)
      continue;
    if (vars.find(std::string("OMPI_COMM_WORLD_RANK=") + std::to_string(rank) + '\0') !=
        std::string::npos)
      return static_cast<pid_t>(std::stol(name));
  }
  return 0;
}

}  // namespace

TEST(SweepOverMpi, TwoRanksWriteTheSerialTableBitForBit) {
  const std::string dir = scratch("mpi");
  fs::remove_all(dir);
  const auto r = shell_command(mpirun(2) + sweep_args(dir, "--keep all"));
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("2 at a time over 2 MPI ranks"), std::string::npos) << r.output;
  // Each rank ran one of the two points (the narrow exit's run outlasts the wide one's).
  EXPECT_NE(r.output.find("on rank 0:"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("on rank 1:"), std::string::npos) << r.output;
  expect_same_rows(reference(), read_table(dir + "/sweep.csv"));
}

// mpirun ends the whole job when a rank dies; the run the dead rank had started dies with it
// (mpirun inherits it and kills it at once, before it can write a checkpoint), so its point
// starts again, while every finished point is kept.
TEST(SweepOverMpi, AKilledRankCostsOnlyItsRunningPointAndTheSameCommandCompletes) {
  const std::string dir = scratch("mpi_killed");
  fs::remove_all(dir);
  const pid_t job =
      granflow::testing::spawn_command(mpirun(2) + sweep_args(dir, "--keep all"), dir + ".log");
  // The wide exit's point finishes first; then rank 1, running the narrow one, is killed.
  ASSERT_TRUE(wait_for([&] { return files_ending(dir + "/runs", ".row") == 1; }, 300));
  const pid_t rank1 = sweep_rank(1, dir);
  ASSERT_GT(rank1, 0) << "no process of rank 1 found";
  kill(rank1, SIGKILL);
  int status = 0;
  waitpid(job, &status, 0);
  EXPECT_FALSE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "mpirun reported success";
  EXPECT_EQ(read_table(dir + "/sweep.csv").rows.size(), 1u);
  const auto again = shell_command(mpirun(2) + sweep_args(dir, "--keep all"));
  ASSERT_EQ(again.code, 0) << again.output;
  EXPECT_NE(again.output.find("1 finished before (reused), 1 to run"), std::string::npos)
      << again.output;
  expect_same_rows(reference(), read_table(dir + "/sweep.csv"));
}
#endif
