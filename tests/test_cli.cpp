// The granflow command on bad input: a clear message naming the key, a non-zero exit, and no
// file written (an existing file is left untouched).
#include <unistd.h>

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "apps/cpu_clock.hpp"
#include "tests/shell_command.hpp"

namespace {

using Result = granflow::testing::CommandResult;

// The number after "KEY": in a command's JSON output (NaN, and a failure, when it is missing).
double json_number(const std::string& output, const std::string& key) {
  const auto k = output.find("\"" + key + "\": ");
  EXPECT_NE(k, std::string::npos) << key << " in " << output;
  return k == std::string::npos ? NAN : std::stod(output.substr(k + key.size() + 4));
}

Result run(const std::string& args) {
  return granflow::testing::shell_command(std::string(GRANFLOW_BINARY) + " " + args);
}

std::string tmp(const std::string& name) {
  // The process id keeps tests that ctest runs side by side (each test its own process) off
  // each other's files: the Verlet and Gear determinism tests both write det1.h5 and det2.h5.
  return (std::filesystem::temp_directory_path() /
          ("granflow_cli_" + std::to_string(getpid()) + "_" + name))
      .string();
}

// A PNG's width and height in pixels, from its IHDR chunk; {0, 0} when the file is not a PNG.
std::pair<unsigned, unsigned> png_size(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  unsigned char h[24] = {};
  in.read(reinterpret_cast<char*>(h), 24);
  if (in.gcount() != 24 || h[0] != 0x89 || h[1] != 'P' || h[2] != 'N' || h[3] != 'G') return {0, 0};
  auto be = [&](int k) {
    return (unsigned{h[k]} << 24) | (unsigned{h[k + 1]} << 16) | (unsigned{h[k + 2]} << 8) |
           h[k + 3];
  };
  return {be(16), be(20)};
}

// A convergence CSV: the header, and per row the numbers after the knob name.
std::vector<std::vector<double>> read_ladder(const std::string& csv, std::string& header) {
  std::ifstream in(csv);
  std::string line;
  std::getline(in, header);
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    std::vector<double> v;
    std::stringstream ss(line.substr(line.find(',') + 1));
    std::string cell;
    while (std::getline(ss, cell, ',')) v.push_back(std::stod(cell));
    rows.push_back(v);
  }
  return rows;
}

}  // namespace

TEST(Cli, HelpListsEveryKey) {
  const Result r = run("run --help");
  EXPECT_EQ(r.code, 0);
  for (const char* key : {"exit_width_m", "kappa_n", "fixed_n", "min_steps_per_contact", "source:"})
    EXPECT_NE(r.output.find(key), std::string::npos) << key;
}

// The accumulation path is checked with the options, before the trajectory is opened: a file
// that does not exist is not even looked at.
TEST(Cli, BadAccumulationPathIsRefusedBeforeAnyFileIsRead) {
  const std::string out = tmp("path.h5");
  std::filesystem::remove(out);
  const Result r = run("cg /nonexistent/run.h5 --path fastest -o " + out);
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("accumulation path 'fastest'; allowed: auto|direct|fft"),
            std::string::npos)
      << r.output;
  EXPECT_EQ(r.output.find("nonexistent"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(out));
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

// A study's seeds given on the command line are checked as the file's would be.
TEST(Cli, AStudyWithNoSeedsIsRefused) {
  const std::string dir = tmp("study_no_seeds");
  std::filesystem::remove_all(dir);
  const Result r = run("study " + std::string(GRANFLOW_SOURCE_DIR) +
                       "/data/studies/huang2006.ini --seeds 0 -o " + dir);
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("seeds 0: allowed 1 or more"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir));
}

TEST(Cli, UnknownCommand) {
  const Result r = run("frobnicate");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("unknown command"), std::string::npos);
}

// The vectors' switch takes 0 or 1; anything else is refused by name before any command runs,
// and the bench names the path it took.
TEST(Cli, TheAvx512SwitchIsCheckedAndNamed) {
  const Result bad = granflow::testing::shell_command("GRANFLOW_AVX512=yes " +
                                                      std::string(GRANFLOW_BINARY) + " --version");
  EXPECT_EQ(bad.code, 2) << bad.output;
  EXPECT_NE(bad.output.find("GRANFLOW_AVX512='yes': allowed 0"), std::string::npos) << bad.output;
  const Result narrow = granflow::testing::shell_command(
      "GRANFLOW_AVX512=0 " + std::string(GRANFLOW_BINARY) + " bench --case dense --steps 1");
  ASSERT_EQ(narrow.code, 0) << narrow.output;
  EXPECT_NE(narrow.output.find("pair forces in "), std::string::npos) << narrow.output;
  EXPECT_EQ(narrow.output.find("pair forces in AVX-512"), std::string::npos) << narrow.output;
}

// The default dense packing is the poured pile the build copies beside the executable: its
// 3000 grains reach the LAMMPS export from any working directory.
TEST(Cli, BenchDefaultPackingIsThePouredPile) {
  const std::string data = tmp("poured.data");
  const Result r = run("bench --export-lammps " + data);
  ASSERT_EQ(r.code, 0) << r.output;
  std::ifstream in(data);
  std::stringstream all;
  all << in.rdbuf();
  EXPECT_NE(all.str().find("3000 atoms"), std::string::npos) << all.str().substr(0, 200);
  std::filesystem::remove(data);
}

// The bound takes the fastest CPUs, one per thread: 3.6, 2.4 and 1.8 GHz give (3.6 + 2.4) / 3.6
// for 2 threads, (3.6 + 2.4 + 1.8) / 3.6 for 3 or more, 1 for one thread.
TEST(Cli, SpeedUpBoundOfUnequalCpus) {
  using granflow::app::CpuClock;
  const std::vector<CpuClock> clocks = {{0, 1.8}, {1, 3.6}, {2, 2.4}};
  EXPECT_DOUBLE_EQ(granflow::app::speed_up_bound(clocks, 1), 1.0);
  EXPECT_DOUBLE_EQ(granflow::app::speed_up_bound(clocks, 2), 6.0 / 3.6);
  EXPECT_DOUBLE_EQ(granflow::app::speed_up_bound(clocks, 3), 7.8 / 3.6);
  EXPECT_DOUBLE_EQ(granflow::app::speed_up_bound(clocks, 8), 7.8 / 3.6);
  EXPECT_EQ(granflow::app::speed_up_bound({}, 2), 0.0);
}

// bench prints each CPU's clock and the speed-up bound they allow: the bound is the sum of
// the fastest clocks (one per thread) over the fastest, recomputed here from the printed
// clocks (2 decimals each, so within 0.011), and the clocks are plausible for a CPU.
TEST(Cli, BenchPrintsCpuClocksAndTheirSpeedUpBound) {
  const Result r = run("bench --case dense --steps 10");
  ASSERT_EQ(r.code, 0) << r.output;
#if defined(__linux__) && defined(__x86_64__)
  const auto line_at = r.output.find("CPU clocks");
  ASSERT_NE(line_at, std::string::npos) << r.output;
  const std::string line = r.output.substr(line_at, r.output.find('\n', line_at) - line_at);
  std::vector<double> ghz;
  for (std::size_t at = line.find(" cpu"); at != std::string::npos;
       at = line.find(" cpu", at + 1)) {
    const std::size_t value = line.find(' ', at + 1);
    ghz.push_back(std::stod(line.substr(value + 1)));
    EXPECT_GT(ghz.back(), 0.2) << line;
    EXPECT_LT(ghz.back(), 10.0) << line;
  }
  ASSERT_FALSE(ghz.empty()) << line;
  int threads = 0;
  double bound = 0;
  ASSERT_EQ(std::sscanf(line.substr(line.find("; ")).c_str(),
                        "; %d threads cannot beat a speed-up of %lf", &threads, &bound),
            2)
      << line;
  std::sort(ghz.rbegin(), ghz.rend());
  double sum = 0;
  for (std::size_t k = 0; k < ghz.size() && k < static_cast<std::size_t>(threads); ++k)
    sum += ghz[k];
  EXPECT_NEAR(bound, sum / ghz.front(), 0.011) << line;
#endif
}

// bench's tube case fills the experiment's closed tube (W = 7 mm, h = 30 mm, beads of
// R = 0.275 mm) on a face-centred cubic lattice of touching beads: its packing fraction lies
// between a random close packing's 0.64 less the wall's loss and the lattice's 0.74, and its
// touching beads are in contact from the start (a lattice with gaps rang at 0.07-0.4 contacts
// per bead), at most the lattice's 12. 200 settling steps, not the bench's 5000: the contact
// count is 4.9-5.4 from 0 to 2000 steps and 4.2 at 5000, and under the sanitizers 5000 steps of
// 8398 beads took five minutes.
TEST(Cli, BenchsTubeCaseIsAFullLoadedTube) {
  // One thread for both of its timings: the case's packing is what is checked, and two threads
  // beside the other tests of ctest -j2 spin at every barrier (5-40x slower).
  const std::string bench = "OMP_NUM_THREADS=1 " + std::string(GRANFLOW_BINARY) + " bench";
  const Result r =
      granflow::testing::shell_command(bench + " --case tube --steps 10 --settle-steps 200");
  ASSERT_EQ(r.code, 0) << r.output;
  const auto at = r.output.find("tube packing (3D)");
  ASSERT_NE(at, std::string::npos) << r.output;
  std::size_t n = 0;
  ASSERT_EQ(std::sscanf(r.output.c_str() + at, "tube packing (3D) N = %zu", &n), 1) << r.output;
  const double bead = 4.0 / 3.0 * M_PI * std::pow(0.275e-3, 3),
               tube = M_PI * 3.5e-3 * 3.5e-3 * 0.03;
  EXPECT_GT(n * bead / tube, 0.55) << n;
  EXPECT_LT(n * bead / tube, 0.74) << n;
  const auto c = r.output.find("contacts per grain", at);
  ASSERT_NE(c, std::string::npos) << r.output;
  const double contacts = std::stod(r.output.substr(r.output.rfind(':', c) + 1));
  EXPECT_GT(contacts, 3.0) << r.output;
  EXPECT_LE(contacts, 12.0) << r.output;
  const Result bad = granflow::testing::shell_command(bench + " --case tube --settle-steps -1");
  EXPECT_EQ(bad.code, 2) << bad.output;
  EXPECT_NE(bad.output.find("--settle-steps -1 out of range; allowed: 0 to 1000000"),
            std::string::npos)
      << bad.output;
  const Result no_steps = granflow::testing::shell_command(bench + " --case tube --steps 0");
  EXPECT_EQ(no_steps.code, 2) << no_steps.output;
  EXPECT_NE(no_steps.output.find("--steps 0 out of range"), std::string::npos) << no_steps.output;
}

// bench's scaling case times contact-rich lattices beside the gapped one: touching neighbours,
// squeezed by 1e-5 of a diameter, in closed boxes; 10^4 grains hold more than 4 contacts each
// (a gapped lattice holds none), at most the lattice's 6 (2D) and 12 (3D) neighbours and walls.
TEST(Cli, BenchsScalingCaseTimesContactRichLattices) {
  const std::string bench = "OMP_NUM_THREADS=1 " + std::string(GRANFLOW_BINARY) + " bench";
  const Result r =
      granflow::testing::shell_command(bench + " --case scaling --max-n 10000 --steps 10");
  ASSERT_EQ(r.code, 0) << r.output;
  for (const auto& [name, most] : {std::pair{"hex lattice, 2D", 6.0}, {"fcc lattice, 3D", 12.0}}) {
    const auto at = r.output.find(name);
    ASSERT_NE(at, std::string::npos) << r.output;
    std::size_t n = 0;
    ASSERT_EQ(std::sscanf(r.output.c_str() + at + std::strlen(name), " N = %zu", &n), 1)
        << r.output;
    EXPECT_GT(n, 9000u) << name;
    EXPECT_LE(n, 10000u) << name;
    const auto c = r.output.find("contacts per grain", at);
    ASSERT_NE(c, std::string::npos) << r.output;
    const double contacts = std::stod(r.output.substr(r.output.rfind(':', c) + 1));
    EXPECT_GT(contacts, 4.0) << name << "\n" << r.output;
    EXPECT_LE(contacts, most + 1) << name << "\n" << r.output;
  }
}

// A packing CSV (bench --pour's format) reaches the LAMMPS export grain for grain, with its
// velocities; a malformed line or a missing file is refused with its name and exit 2.
TEST(Cli, BenchPackingFileRoundTrip) {
  const std::string csv = tmp("packing.csv"), data = tmp("packing.data"), bad = tmp("bad.csv");
  {
    std::ofstream o(csv);
    o << "x_m,y_m,vx_m_s,vy_m_s,w_rad_s\n0.01,0.001,0.5,-0.25,3\n0.03,0.001,0,0,0\n"
         "0.02,0.004,0,-1,0\n";
    std::ofstream b(bad);
    b << "x_m,y_m,vx_m_s,vy_m_s,w_rad_s\n0.01,0.001,0.5\n";
  }
  const Result r = run("bench --packing " + csv + " --export-lammps " + data);
  ASSERT_EQ(r.code, 0) << r.output;
  std::ifstream in(data);
  std::stringstream all;
  all << in.rdbuf();
  const std::string text = all.str();
  EXPECT_NE(text.find("3 atoms"), std::string::npos) << text;
  // Atom 1 at (0.01, 0.001) with v = (0.5, -0.25) and w = 3 (ids follow the file's order).
  EXPECT_NE(text.find("1 1 0.002 "), std::string::npos) << text;
  EXPECT_NE(text.find("0.5 -0.25 0 0 0 3"), std::string::npos) << text;

  const Result rb = run("bench --packing " + bad + " --case dense");
  EXPECT_EQ(rb.code, 2);
  EXPECT_NE(rb.output.find("line 2"), std::string::npos) << rb.output;
  const Result rm = run("bench --packing " + tmp("missing.csv") + " --case dense");
  EXPECT_EQ(rm.code, 2);
  EXPECT_NE(rm.output.find("missing.csv"), std::string::npos) << rm.output;
  std::filesystem::remove(csv);
  std::filesystem::remove(data);
  std::filesystem::remove(bad);
}

TEST(Cli, FitBeverlooFromTable) {
  // Exact 2D Beverloo data, C = 1.1, k = 1.5, d = 2 mm, n = 2.6e5 /m^2.
  const std::string csv = tmp("beverloo.csv");
  {
    std::ofstream o(csv);
    o.precision(17);
    o << "D_m,Q\n";
    for (double d = 0.006; d < 0.0301; d += 0.004)
      o << d << "," << 1.1 * 2.6e5 * std::sqrt(9.8) * std::pow(d - 0.003, 1.5) << "\n";
  }
  Result r = run("fit beverloo " + csv + " --number-density 2.6e5 --json");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("\"C\": {\"value\": 1.1"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("\"k\": {\"value\": 1.5"), std::string::npos) << r.output;
  r = run("fit beverloo " + csv);  // no density given
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("--number-density"), std::string::npos) << r.output;
  {
    std::ofstream o(csv);
    o << "D_m,Q\n0.01,100\n0.02,x\n";
  }
  r = run("fit beverloo " + csv + " --number-density 2.6e5");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("line 3, column 'Q'"), std::string::npos) << r.output;
  {
    std::ofstream o(csv);
    o << "D_m,Q\n0.01,100\n0.02,300\n";
  }
  r = run("fit beverloo " + csv + " --number-density 2.6e5");
  EXPECT_EQ(r.code, 4);
  EXPECT_NE(r.output.find("too few points"), std::string::npos) << r.output;
  std::filesystem::remove(csv);
}

TEST(Cli, FitHouUserForm) {
  // A table made from Q_c = 900 lambda^1.2 / (1 + lambda/4): the user's form with start values
  // gives the parameters back; a malformed --start is a usage error (2), a malformed form a
  // refusal (4) that names the position.
  const std::string table = tmp("hou.csv");
  {
    std::ofstream out(table);
    out << "D_m,d_m,W_m,Qc\n";
    for (double w : {0.04, 0.06, 0.1})
      for (double e : {0.15, 0.25, 0.35, 0.45, 0.55}) {
        const double d = e * w, l = (d / 2e-3) * (d / (w - d));
        out << d << ",0.002," << w << "," << std::setprecision(15)
            << 900 * std::pow(l, 1.2) / (1 + l / 4) << "\n";
      }
  }
  const Result r =
      run("fit hou " + table + " --form 'a*lambda^b/(1+lambda/l0)' --start a=500,b=1,l0=2 --json");
  ASSERT_EQ(r.code, 0) << r.output;
  auto value = [&](const std::string& name) {
    const auto k = r.output.find("\"" + name + "\": {\"value\": ");
    EXPECT_NE(k, std::string::npos) << name << " in " << r.output;
    return k == std::string::npos ? NAN : std::stod(r.output.substr(k + name.size() + 13));
  };
  EXPECT_NEAR(value("a"), 900, 1e-4);
  EXPECT_NEAR(value("b"), 1.2, 1e-8);
  EXPECT_NEAR(value("l0"), 4, 1e-7);
  EXPECT_EQ(run("fit hou " + table + " --form power --start a").code, 2);
  const Result bad = run("fit hou " + table + " --form 'a*lambda^'");
  EXPECT_EQ(bad.code, 4) << bad.output;
  EXPECT_NE(bad.output.find("position"), std::string::npos) << bad.output;
  std::filesystem::remove(table);
}

TEST(Cli, PredictCritical) {
  const Result slow = run("predict critical --inflow 3000 --speed 2.42 --json");
  const Result fast = run("predict critical --inflow 3000 --speed 4.68 --json");
  ASSERT_EQ(slow.code, 0) << slow.output;
  ASSERT_EQ(fast.code, 0) << fast.output;
  auto dc = [](const std::string& s) {
    const auto k = s.find("\"critical_exit_m\": ");
    return std::stod(s.substr(k + 19));
  };
  EXPECT_LT(dc(fast.output), dc(slow.output));  // faster grains, smaller d_c
  EXPECT_EQ(run("predict critical --inflow -1 --speed 2").code, 2);
  // JSON carries every digit: 2.42 comes back as the double it was (17 significant digits).
  const auto at = slow.output.find("\"arrival_speed_m_s\": ");
  ASSERT_NE(at, std::string::npos) << slow.output;
  EXPECT_EQ(std::stod(slow.output.substr(at + 21)), 2.42) << slow.output;
  const std::string digits = slow.output.substr(slow.output.find("\"critical_exit_m\": ") + 19);
  EXPECT_GE(digits.find_first_of(",}"), 17u) << slow.output;  // "0.0141..." to 17 digits
  // Without --speed: a message naming it (on stderr), not the usage on stdout.
  const Result missing = run("predict critical --json");
  EXPECT_EQ(missing.code, 2);
  EXPECT_NE(missing.output.find("--speed"), std::string::npos) << missing.output;
  EXPECT_EQ(missing.output.find("usage:"), std::string::npos) << missing.output;
}

TEST(Cli, FitPileRecoversLawsFromADump) {
  // A LAMMPS dump of 30 frames built from known exit laws: in frame k the column holds M_k big
  // grains (pile height h_k = pi M_k R^2 / (0.82 D)), the exit band N_k = round(n(h_k) A) small
  // ones with mean downward speed u(h_k) and spread sigma(h_k) set exactly (v_x, v_y = +-c
  // about the means, c chosen for the unbiased variance). Only n is quantised (<= 0.6%), so
  // the fit must return the laws within 3% and the decay heights within 10%.
  const double D = 0.04, band = 0.01, R = 1e-3, area = D * band, v = 2.42, g = 9.8;
  const double n_sat = 2e5, h_n = 5e-3, a = 0.8, h_u = 8e-3, c = 0.6, s_ = 0.25, h_s = 7e-3,
               floor_s = 0.05;
  const std::string dump = tmp("pile.dump");
  {
    std::ofstream out(dump);
    for (int frame = 0; frame < 150; ++frame) {  // each state 5 times: 10+ frames per h bin
      const int k = frame / 5;
      const int m = 10 + 10 * k;
      const double h = m * M_PI * R * R / (0.82 * D);
      const int nb =
          2 * static_cast<int>(std::lround(0.5 * n_sat * (1 - std::exp(-h / h_n)) * area));
      const double u = a * v * std::exp(-h / h_u) + std::sqrt(c * g * D);
      const double sig = s_ * v * std::exp(-h / h_s) + floor_s;
      const double dev = sig * std::sqrt((nb - 1.0) / nb);
      out << "ITEM: TIMESTEP\n"
          << frame << "\nITEM: NUMBER OF ATOMS\n"
          << m + nb << "\nITEM: BOX BOUNDS pp pp pp\n0 0.06\n0 0.3\n-0.001 0.001\n"
          << "ITEM: ATOMS id x y z vx vy vz radius mass\n";
      int id = 1;
      for (int q = 0; q < m; ++q)  // big grains above the band, inside the column
        out << id++ << " " << 0.012 + 0.036 * q / m << " " << 0.011 + 0.035 * q / m << " 0 0 -1 0 "
            << R << " 1e-5\n";
      for (int q = 0; q < nb; ++q)  // small grains in the band
        out << id++ << " " << 0.011 + 0.038 * q / nb << " " << 1e-4 + 0.0098 * q / nb << " 0 "
            << (q % 2 ? dev : -dev) << " " << -u + (q % 2 ? -dev : dev) << " 0 1e-6 1e-9\n";
    }
  }
  const Result r = run("fit pile " + dump +
                       " --dt 1e-3 --exit-width 0.04 --x-centre 0.03 --band 0.01 --speed 2.42 "
                       "--inflow 3000 --json");
  ASSERT_EQ(r.code, 0) << r.output;
  auto value = [&](const std::string& key) {
    const auto k = r.output.find("\"" + key + "\": [");
    EXPECT_NE(k, std::string::npos) << key << " in " << r.output;
    return std::stod(r.output.substr(k + key.size() + 5));
  };
  EXPECT_NEAR(value("n_sat_per_m2") / n_sat, 1, 0.03);
  EXPECT_NEAR(value("h_n_m") / h_n, 1, 0.1);
  EXPECT_NEAR(value("a") / a, 1, 0.03);
  EXPECT_NEAR(value("h_u_m") / h_u, 1, 0.1);
  EXPECT_NEAR(value("u_floor_m_s") / std::sqrt(c * g * D), 1, 0.03);
  EXPECT_NEAR(value("s") / s_, 1, 0.03);
  EXPECT_NEAR(value("h_s_m") / h_s, 1, 0.1);
  EXPECT_NEAR(value("sigma_floor_m_s") / floor_s, 1, 0.03);
  EXPECT_NE(r.output.find("\"critical_exit_sigma_m\""), std::string::npos) << r.output;
  // The model-light estimate: the measured peak carried to other exits as D^(3/2).
  auto scalar = [&](const std::string& key) { return json_number(r.output, key); };
  EXPECT_NEAR(scalar("critical_exit_from_peak_m"),
              D * std::pow(3000 / scalar("measured_peak_flux_per_s"), 2.0 / 3.0), 1e-9);
  EXPECT_GT(scalar("measured_peak_se_per_s"), 0.0);
  // The per-frame samples written out and read back give the same calibration.
  const std::string csv = tmp("pile_samples.csv");
  ASSERT_EQ(run("fit pile " + dump +
                " --dt 1e-3 --exit-width 0.04 --x-centre 0.03 --band 0.01 --speed 2.42 " +
                "--samples-csv " + csv)
                .code,
            0);
  const Result again =
      run("fit pile --samples " + csv + " --exit-width 0.04 --speed 2.42 --inflow 3000 --json");
  ASSERT_EQ(again.code, 0) << again.output;
  for (const std::string key : {"n_sat_per_m2", "a", "h_u_m", "u_floor_m_s", "sigma_floor_m_s"}) {
    const auto k = again.output.find("\"" + key + "\": [");
    ASSERT_NE(k, std::string::npos) << key << " in " << again.output;
    EXPECT_NEAR(std::stod(again.output.substr(k + key.size() + 5)) / value(key), 1, 1e-7) << key;
  }
  std::filesystem::remove(csv);
  // Missing required options and a bad speed are refused with a non-zero exit.
  EXPECT_EQ(run("fit pile " + dump + " --dt 1e-3 --speed 2").code, 2);
  EXPECT_EQ(
      run("fit pile " + dump + " --dt 1e-3 --exit-width 0.04 --x-centre 0.03 --speed -1").code, 2);
  if (!HasFailure()) std::filesystem::remove(dump);
}

TEST(Cli, FitPileWarnsWhenPilesNeverPassedTheMaximum) {
  // Samples whose flux only rises with h (n builds up, u and sigma fixed): the piles never grew
  // past a maximum. The measured peak is then a lower bound and the model's maximum lies beyond
  // the sampled heights; both are said, in the text and in the JSON.
  const std::string csv = tmp("rising.csv");
  {
    std::ofstream out(csv);
    out << "time_s,pile_height_m,n_per_m2,u_m_s,sigma_m_s,direct_flux_per_s\n";
    for (int k = 0; k < 400; ++k) {
      const double h = 1e-3 + 19e-3 * (k % 40) / 39.0;
      const double n = 2e5 * (1 - std::exp(-h / 8e-3)), u = 0.6, sigma = 0.3;
      out << 0.4 + 0.002 * k << "," << h << "," << n << "," << u << "," << sigma << ","
          << n * 0.018 * u * (1 + 0.01 * ((k * 7919) % 13 - 6)) << "\n";
    }
  }
  const Result r = run("fit pile --samples " + csv + " --exit-width 0.018 --speed 2.42 --json");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("\"measured_peak_at_edge\": true"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("\"model_max_within_samples\": false"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("is a lower bound of Q_max"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("lies outside the sampled pile heights"), std::string::npos) << r.output;
  std::filesystem::remove(csv);
}

TEST(Cli, FitPileExitsInterpolatesBetweenCalibratedExits) {
  // Samples of the hump law at 14 and 18 mm with every speed scaled as sqrt(g D): the model's
  // Q_max then grows exactly as D^{3/2}, and d_c is where that power law meets Q_in.
  auto write = [](const std::string& path, double D) {
    std::ofstream out(path);
    out.precision(12);
    out << "time_s,pile_height_m,n_per_m2,u_m_s,sigma_m_s,direct_flux_per_s\n";
    for (int k = 1; k <= 60; ++k) {
      const double h = 1e-3 * k, n = 2.2e5 * (1 - std::exp(-h / 14e-3));
      const double u = 1.7 * std::sqrt(9.8 * D) * (h / 22e-3) * std::exp(1 - h / 22e-3);
      const double sigma = 0.2 * std::sqrt(D / 0.018);
      out << 0.4 + 0.002 * k << "," << h << "," << n << "," << u << "," << sigma << "," << n * D * u
          << "\n";
    }
  };
  const std::string a = tmp("exit14.csv"), b = tmp("exit18.csv");
  write(a, 0.014);
  write(b, 0.018);
  const std::string common = " --speed 3.14 --bin-width 0 --json";
  const Result r =
      run("fit pile-exits --inflow 2000 --exit 0.018:" + b + " --exit 0.014:" + a + common);
  ASSERT_EQ(r.code, 0) << r.output;
  auto scalar = [&](const std::string& key) { return json_number(r.output, key); };
  EXPECT_NEAR(scalar("alpha"), 1.5, 1e-6);
  const double q14 = scalar("q_max_per_s");  // the first exit listed is the smallest
  EXPECT_NEAR(scalar("critical_exit_m"), 0.014 * std::pow(2000 / q14, 2.0 / 3.0), 1e-9);
  // Bad input: a malformed --exit names itself; one exit is refused.
  const Result bad =
      run("fit pile-exits --inflow 2000 --exit 18mm:" + a + " --exit 0.014:" + a + common);
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.output.find("--exit '18mm:"), std::string::npos) << bad.output;
  const Result one = run("fit pile-exits --inflow 2000 --exit 0.014:" + a + common);
  EXPECT_EQ(one.code, 4);
  EXPECT_NE(one.output.find("two exits or more"), std::string::npos) << one.output;
  std::filesystem::remove(a);
  std::filesystem::remove(b);
}

// The same over a tube's circular orifices (3D, --tube): the flux through the orifice's area
// pi D^2 / 4 with the speeds as sqrt(g D) makes the model's Q_max grow exactly as D^{5/2}, the
// 3D Beverloo exponent; read without --tube, the same samples are slots of the plane and grow
// as D^{3/2}.
TEST(Cli, FitPileExitsInterpolatesBetweenATubesOrifices) {
  // density: the column's name; n_per_m3 as fit pile writes a tube's samples, n_per_m2 as it did
  // before 2026-12-21.
  auto write = [](const std::string& path, double D, const std::string& density = "n_per_m3") {
    std::ofstream out(path);
    out.precision(12);
    out << "time_s,pile_height_m," << density << ",u_m_s,sigma_m_s,direct_flux_per_s\n";
    for (int k = 1; k <= 60; ++k) {
      const double h = 1e-3 * k, n = 4e9 * (1 - std::exp(-h / 14e-3));  // beads per m^3
      const double u = 1.7 * std::sqrt(9.8 * D) * (h / 22e-3) * std::exp(1 - h / 22e-3);
      const double sigma = 0.2 * std::sqrt(D / 0.005);
      out << 0.4 + 0.002 * k << "," << h << "," << n << "," << u << "," << sigma << ","
          << n * M_PI * D * D / 4 * u << "\n";
    }
  };
  const std::string a = tmp("orifice45.csv"), b = tmp("orifice55.csv");
  write(a, 0.0045);
  write(b, 0.0055);
  const std::string common = " --speed 4.43 --bin-width 0 --json";
  const Result r = run("fit pile-exits --tube --inflow 30000 --exit 0.0055:" + b +
                       " --exit 0.0045:" + a + common);
  ASSERT_EQ(r.code, 0) << r.output;
  auto scalar = [&](const std::string& key) { return json_number(r.output, key); };
  EXPECT_NEAR(scalar("alpha"), 2.5, 1e-6);
  const double q45 = scalar("q_max_per_s");
  EXPECT_NEAR(scalar("critical_exit_m"), 0.0045 * std::pow(30000 / q45, 1 / 2.5), 1e-9);
  // A tube's samples read as slots: refused, naming the file and the option.
  const Result slots =
      run("fit pile-exits --inflow 30000 --exit 0.0055:" + b + " --exit 0.0045:" + a + common);
  EXPECT_EQ(slots.code, 2) << slots.output;
  EXPECT_NE(slots.output.find("holds n_per_m3, the samples of a tube's orifice: give --tube"),
            std::string::npos)
      << slots.output;
  // Files of the old name still read: with --tube as a tube's, without as slots (D^{3/2}).
  write(a, 0.0045, "n_per_m2");
  write(b, 0.0055, "n_per_m2");
  const Result old_tube = run("fit pile-exits --tube --inflow 30000 --exit 0.0055:" + b +
                              " --exit 0.0045:" + a + common);
  ASSERT_EQ(old_tube.code, 0) << old_tube.output;
  EXPECT_NEAR(json_number(old_tube.output, "alpha"), 2.5, 1e-6);
  EXPECT_NEAR(json_number(old_tube.output, "q_max_per_s"), q45, 1e-9 * q45);
  const Result old_slots =
      run("fit pile-exits --inflow 30000 --exit 0.0055:" + b + " --exit 0.0045:" + a + common);
  EXPECT_EQ(old_slots.code, 0) << old_slots.output;
  EXPECT_NEAR(json_number(old_slots.output, "alpha"), 1.5, 1e-6) << old_slots.output;
  std::filesystem::remove(a);
  std::filesystem::remove(b);
}

// A bad point is named by its line in the file, as the table's own errors are (the header and
// comments are lines too): here line 4, the second data row.
TEST(Cli, FitNamesABadPointByItsFileLine) {
  const std::string csv = tmp("bad_point.csv");
  std::ofstream(csv) << "D_m,Q\n# a comment\n0.01,1500\n-0.01,2000\n0.014,2800\n0.016,3500\n";
  const Result r = run("fit beverloo " + csv + " --number-density 2e5 --grain-diameter 0.002");
  EXPECT_EQ(r.code, 4) << r.output;
  EXPECT_NE(r.output.find("line 4: exit size -0.01 m is not positive"), std::string::npos)
      << r.output;
  std::ofstream(csv) << "D_m,d_m,W_m,Qc\n0.01,0.002,0.06,1500\n\n0.07,0.002,0.06,2000\n"
                        "0.014,0.002,0.06,2800\n0.016,0.002,0.06,3500\n";
  const Result h = run("fit hou " + csv);
  EXPECT_EQ(h.code, 4) << h.output;
  EXPECT_NE(h.output.find("line 4: need 0 < D < W"), std::string::npos) << h.output;
  std::filesystem::remove(csv);
}

// fit --plot: a PNG of 6 x 4.6 in at 150 dpi, and beside it what it draws: the table with the
// exits in mm, each fit sampled over the data's exits only, named by its legend (parameters
// with standard errors and chi^2/dof).
TEST(Cli, FitPlotDrawsTheDataAndFitsInPlottedUnits) {
  const std::string csv = tmp("bev.csv"), png = tmp("bev.png");
  std::ofstream(csv) << "D_m,Q,sigma_Q\n0.010,1500,40\n0.012,2100,50\n0.014,2800,60\n"
                        "0.016,3500,60\n0.018,4400,70\n";
  const Result r =
      run("fit beverloo " + csv + " --number-density 2e5 --grain-diameter 0.002 --plot " + png);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(png_size(png), (std::pair<unsigned, unsigned>{900, 690}));
  std::ifstream curves(png + ".curves.csv");
  std::string line;
  std::getline(curves, line);
  EXPECT_EQ(line, "kind,name,x,y,sigma");
  std::vector<double> data_x, fit_x;
  std::string legend;
  while (std::getline(curves, line)) {
    const auto close = line.find("\",");
    const std::string name = line.substr(line.find('"') + 1, close - line.find('"') - 1);
    const double x = std::stod(line.substr(close + 2));
    if (line.rfind("data,", 0) == 0) {
      data_x.push_back(x);
      EXPECT_EQ(name, "exit size D (mm)|outflow rate Q (grains/s)");
    } else {
      fit_x.push_back(x);
      legend = name;
    }
  }
  EXPECT_EQ(data_x, (std::vector<double>{10, 12, 14, 16, 18}));
  ASSERT_EQ(fit_x.size(), 201u);
  EXPECT_DOUBLE_EQ(fit_x.front(), 10);
  EXPECT_DOUBLE_EQ(fit_x.back(), 18);
  EXPECT_EQ(legend.rfind("beverloo: C = ", 0), 0u) << legend;
  EXPECT_NE(legend.find(" +- "), std::string::npos) << legend;
  EXPECT_NE(legend.find("(chi2/dof "), std::string::npos) << legend;
  for (const std::string& f : {csv, png, png + ".curves.csv"}) std::filesystem::remove(f);
}

// A granflow trajectory records its channel (io/channel_geometry.hpp): fit pile takes the exit
// from it, a --exit-width that disagrees is refused naming both widths, and one that agrees
// is accepted; the fields cg makes from it carry the same record.
TEST(Cli, FitPileTakesTheExitFromTheTrajectorysChannel) {
  const std::string out = tmp("channel.h5"), fields = tmp("channel_fields.h5");
  ASSERT_EQ(run("run -q -o " + out +
                " --set contact.stiffness_scale=100 --set run.duration_s=0.45 "
                "--set channel.exit_width_m=0.016 --set output.frame_interval_s=0.01")
                .code,
            0);
  const std::string png = tmp("pile.png");
  const Result own = run("fit pile " + out + " --from 0.3 --speed 2.42 --json --plot " + png);
  ASSERT_EQ(own.code, 0) << own.output;
  EXPECT_NE(own.output.find("\"exit_width_m\": 0.016"), std::string::npos) << own.output;
  // The plot (18 x 4.4 in at 120 dpi) and what it draws beside it: the frames, and the laws
  // over the frames' pile heights with their legends.
  EXPECT_EQ(png_size(png), (std::pair<unsigned, unsigned>{2160, 528}));
  std::ifstream curves(png + ".curves.csv");
  std::string line, legends;
  double h_last = -1;
  while (std::getline(curves, line)) {
    if (line.rfind("# ", 0) == 0)
      legends += line + "\n";
    else if (!line.empty() && std::isdigit(static_cast<unsigned char>(line[0])))
      h_last = std::stod(line);
  }
  for (const char* law : {"# n: ", "# u: ", "# sigma: "})
    EXPECT_NE(legends.find(law), std::string::npos) << legends;
  EXPECT_NE(legends.find(" +- "), std::string::npos) << legends;
  double h_max = 0;
  {
    std::ifstream samples(png + ".samples.csv");
    std::getline(samples, line);  // header: the pile height is the second column
    while (std::getline(samples, line))
      h_max = std::max(h_max, std::stod(line.substr(line.find(',') + 1)));
  }
  EXPECT_GT(h_max, 0.0);
  // The laws drawn over the data's range, no further (the samples CSV holds 10 digits).
  EXPECT_NEAR(h_last, h_max, 1e-9 * h_max);
  for (const std::string& f : {png, png + ".curves.csv", png + ".samples.csv"})
    std::filesystem::remove(f);
  const Result other = run("fit pile " + out + " --from 0.3 --speed 2.42 --exit-width 0.02");
  EXPECT_EQ(other.code, 2) << other.output;
  EXPECT_NE(other.output.find("--exit-width 0.02 disagrees"), std::string::npos) << other.output;
  EXPECT_NE(other.output.find("exit width (m) is 0.016"), std::string::npos) << other.output;
  EXPECT_EQ(run("fit pile " + out + " --from 0.3 --speed 2.42 --exit-width 0.016 --json").code, 0);
  ASSERT_EQ(run("cg " + out + " --from 0.3 -o " + fields).code, 0);
  const Result dump =
      granflow::testing::shell_command("h5dump -a /exit_lo_x_m -a /exit_hi_x_m " + fields);
  EXPECT_NE(dump.output.find("0.022"), std::string::npos) << dump.output;  // (60 - 16) / 2 mm
  EXPECT_NE(dump.output.find("0.038"), std::string::npos) << dump.output;
  std::filesystem::remove(out);
  std::filesystem::remove(fields);
  std::filesystem::remove(fields.substr(0, fields.size() - 3) + ".xdmf");
}

// Without --band, fit pile measures the exit over two grain diameters of the trajectory's own
// grains (4 R, study::scene_exit_region's band), not the paper's 4 mm: with R = 0.7 mm the
// frames it samples are those of --band 0.0028, not of --band 0.004. Twice the paper's inflow
// builds the pile in 0.3 s (half the cost of 0.5 s at 3000 /s, which sampled the same way).
TEST(Cli, FitPilesBandIsTwoDiametersOfTheTrajectorysGrains) {
  const std::string out = tmp("small_grains.h5");
  ASSERT_EQ(run("run -q -o " + out +
                " --set contact.stiffness_scale=100 --set run.duration_s=0.3 "
                "--set inflow.rate_per_s=6000 "
                "--set particles.radius_m=0.0007 --set channel.exit_width_m=0.008 "
                "--set output.frame_interval_s=0.005")
                .code,
            0);
  auto samples = [&](const std::string& band, const std::string& name) {
    const std::string csv = tmp(name);
    const Result r =
        run("fit pile " + out + " --from 0.1 --speed 2.42 --samples-csv " + csv + band);
    std::ifstream in(csv);
    std::stringstream text;
    text << in.rdbuf();
    std::filesystem::remove(csv);
    return std::make_pair(r, text.str());
  };
  const auto [own, own_csv] = samples("", "band_default.csv");
  const auto [small, small_csv] = samples(" --band 0.0028", "band_small.csv");
  const auto [paper, paper_csv] = samples(" --band 0.004", "band_paper.csv");
  ASSERT_GT(std::count(own_csv.begin(), own_csv.end(), '\n'), 5) << own.output;
  EXPECT_EQ(own_csv, small_csv);
  EXPECT_NE(own_csv, paper_csv);
  EXPECT_NE(own.output.find("2.8 mm tall"), std::string::npos) << own.output;
  std::filesystem::remove(out);
}

TEST(Cli, InflowShortfallIsReported) {
  const std::string out = tmp("crowded.h5");
  const Result r = run("run -q -o " + out +
                       " --set inflow.rate_per_s=200000 --set inflow.band_height_m=0.004"
                       " --set run.duration_s=0.003 --set contact.stiffness_scale=100");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("warning: inflow"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("queued"), std::string::npos) << r.output;
  std::filesystem::remove(out);
}

TEST(Cli, ConvergenceCollisionLadder) {
  const std::string csv = tmp("conv.csv");
  const Result r =
      run("convergence collision --steps-per-contact 100,10 --stiffness-scale 1,100 --csv " + csv);
  ASSERT_EQ(r.code, 0) << r.output;
  std::string header;
  const auto rows = read_ladder(csv, header);
  EXPECT_NE(header.find("error_restitution"), std::string::npos);
  // steps (100, 10), lambda = 0.5 (100, 10), Gear (100, 10), softening (1, 100)
  ASSERT_EQ(rows.size(), 8u);
  // columns after knob: value, dt, dt/tc, wall, cost, e, err_e, t_c, err_tc, err_energy
  EXPECT_LT(rows[0][6], rows[1][6]);       // 100 steps per contact beat 10
  EXPECT_LT(rows[0][9], rows[1][9]);       // and conserve energy better
  EXPECT_LT(rows[1][6], rows[3][6]);       // at 10 steps the predicted velocity beats the half step
  EXPECT_LT(rows[4][9], rows[0][9] / 10);  // at 100 steps Gear conserves energy far better
  EXPECT_NEAR(rows[6][5], rows[7][5], 1e-9);             // softening keeps the restitution
  EXPECT_NEAR(rows[7][4], std::pow(100.0, -0.4), 1e-9);  // at 100^(-2/5) of the cost
  std::filesystem::remove(csv);
}

// The collision ladder on the user's scene: lighter grains (density 2500 instead of 3840 kg/m^3)
// shorten the reference contact time as m^(2/5) (Hertz scaling, physics.md 1), and the default
// speed is the scene's own sqrt(v0^2 + 2 g L) (v0 = 4 m/s, L = 0.3 m).
TEST(Cli, ConvergenceCollisionOnTheUsersScene) {
  auto reference = [&](const std::string& args, double& speed) {
    const Result r =
        run("convergence collision " + args + " --steps-per-contact 50 --stiffness-scale 1");
    EXPECT_EQ(r.code, 0) << r.output;
    const auto at = r.output.find("collision at ");
    const auto tc = r.output.find("t_c = ");
    EXPECT_NE(at, std::string::npos) << r.output;
    EXPECT_NE(tc, std::string::npos) << r.output;
    if (at == std::string::npos || tc == std::string::npos) return 0.0;
    speed = std::stod(r.output.substr(at + 13));
    return std::stod(r.output.substr(tc + 6));
  };
  double v_paper = 0, v_light = 0, v_fast = 0;
  const double t_paper = reference("", v_paper);
  const double t_light = reference("--set particles.density_kg_m3=2500", v_light);
  EXPECT_NEAR(t_light / t_paper, std::pow(2500.0 / 3840.0, 0.4), 0.01 * t_light / t_paper);
  EXPECT_NEAR(v_paper, std::sqrt(2 * 9.8 * 0.3), 0.01);
  reference(
      std::string(GRANFLOW_SOURCE_DIR) + "/data/scenes/huang2006.ini --set inflow.speed_m_s=4",
      v_fast);
  EXPECT_NEAR(v_fast, std::sqrt(16 + 2 * 9.8 * 0.3), 0.01);
  EXPECT_EQ(run("convergence collision --set contact.normal_law=hertz").code, 2);
}

TEST(Cli, ConvergenceSceneLadder) {
  // A short channel (60 mm high, so grains reach the exit within the run): two skins. Each row
  // has every observable; the reference row has zero errors and the other's errors are the
  // differences from it. A --vary without '=' is a usage error.
  const std::string scene = std::string(GRANFLOW_SOURCE_DIR) + "/data/scenes/huang2006.ini";
  const std::string csv = tmp("ladder.csv");
  const std::string common =
      " --set contact.stiffness_scale=100 --set channel.height_m=0.06 --set inflow.rate_per_s=6000"
      " --set run.duration_s=0.15 --set observers.energy_interval_s=0"
      " --set observers.contacts_interval_s=0 --set output.frame_interval_s=0.005"
      " --set channel.exit_width_m=0.008";
  const Result r =
      // The varied key may also be given with --set (as the README's example does): the ladder's
      // values replace it.
      run("convergence scene " + scene + common + " --set run.skin_m=3e-4" +
          " --vary run.skin_m=2e-4,4e-4 --csv " + csv);
  ASSERT_EQ(r.code, 0) << r.output;
  std::string header;
  const auto rows = read_ladder(csv, header);
  EXPECT_NE(header.find("pile_height_m,error_pile_height_m"), std::string::npos) << header;
  ASSERT_EQ(rows.size(), 2u);
  // columns after knob: value, wall, steps, Q, SE, err_Q, nu, err_nu, overlap, h, err_h
  ASSERT_EQ(rows[0].size(), 11u);
  EXPECT_EQ(rows[0][5], 0.0);
  EXPECT_EQ(rows[0][10], 0.0);
  EXPECT_GT(rows[0][9], 0.005);  // grains have piled over the exit
  EXPECT_GT(rows[0][6], 0.1);    // and the area fraction above it is that of a pile
  EXPECT_NEAR(rows[1][5], std::abs(rows[1][3] - rows[0][3]), 1e-9);
  EXPECT_NEAR(rows[1][10], std::abs(rows[1][9] - rows[0][9]), 1e-12);
  EXPECT_EQ(run("convergence scene " + scene + common + " --vary run.skin_m").code, 2);
  std::filesystem::remove(csv);
}

TEST(Cli, CheckStability) {
  const std::string scene = std::string(GRANFLOW_SOURCE_DIR) + "/data/scenes/huang2006.ini";
  Result r = run("check-stability " + scene);
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("all checks passed"), std::string::npos) << r.output;
  // The contact time beside the restitution: engine and ODE within 1% (50 steps per contact).
  {
    std::istringstream lines(r.output);
    std::string line;
    int rows = 0;
    while (std::getline(lines, line)) {
      if (line.find("grain-") == std::string::npos) continue;
      std::istringstream cells(line);
      std::string contact;
      double v, dt_tc, e, e_ref, e_err, tc, tc_ref, tc_err;
      cells >> contact >> v >> dt_tc >> e >> e_ref >> e_err >> tc >> tc_ref >> tc_err;
      ASSERT_TRUE(cells) << line;
      EXPECT_NEAR(tc / tc_ref - 1, 0, 0.01) << line;
      EXPECT_NEAR(std::abs(tc / tc_ref - 1), tc_err, 0.05 * tc_err + 1e-6) << line;
      ++rows;
    }
    EXPECT_EQ(rows, 4) << r.output;
  }
  // Softened 100 times, v0 = 4 m/s, dt above its limit with the guard off: a head-on wall impact
  // at twice the arrival speed overlaps by more than the guard allows.
  r = run("check-stability " + scene +
          " --set contact.stiffness_scale=100 --set inflow.speed_m_s=4 --set run.dt_s=1e-6 --set "
          "guard.enabled=false");
  EXPECT_EQ(r.code, 3) << r.output;
  EXPECT_NE(r.output.find("FAIL"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("warning: dt is"), std::string::npos) << r.output;
  EXPECT_EQ(run("check-stability --set contact.mu=-2").code, 2);
}
