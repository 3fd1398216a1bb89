// Faults a real user meets: a disk that fills, output paths that cannot be written or that name
// an input, signals and kills at any moment. Each case checks what the user sees (exit code,
// message) and what is on disk afterwards (the previous result kept, every file that is left
// opens and every dataset in it decodes).
#include <fcntl.h>
#include <hdf5.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "dem/rng.hpp"
#include "tests/shell_command.hpp"

namespace fs = std::filesystem;

namespace {

using Result = granflow::testing::CommandResult;
using granflow::testing::shell_command;

Result run_granflow(const std::string& args) {
  return shell_command(std::string(GRANFLOW_BINARY) + " " + args);
}

std::string scratch(const std::string& name) {
  return granflow::testing::scratch_path("faults", name);
}

// The paper's scene, softened by 100 (README's short run) and shortened.
std::string short_scene(double duration_s) {
  std::ostringstream o;
  o << GRANFLOW_SOURCE_DIR << "/data/scenes/huang2006.ini --set contact.stiffness_scale=100"
    << " --set run.duration_s=" << duration_s << " --set run.threads=1 -q";
  return o.str();
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream b;
  b << in.rdbuf();
  return b.str();
}

// Opens an HDF5 file and reads every dataset in it whole: the file is intact when all reads
// succeed. Returns the number of frames (particles/all/position/value), or -1 with `why` set.
long long frames_if_intact(const std::string& path, std::string& why) {
  H5E_auto2_t func;
  void* data;
  H5Eget_auto2(H5E_DEFAULT, &func, &data);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  long long frames = -1;
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) {
    why = "does not open";
  } else {
    struct Visit {
      std::string failed;
    } v;
    auto read_all = [](hid_t loc, const char* name, const H5O_info_t* info, void* op) -> herr_t {
      if (info->type != H5O_TYPE_DATASET) return 0;
      auto* visit = static_cast<Visit*>(op);
      const hid_t d = H5Dopen2(loc, name, H5P_DEFAULT);
      const hid_t type = d < 0 ? -1 : H5Dget_type(d);
      const hid_t space = d < 0 ? -1 : H5Dget_space(d);
      const hssize_t n = space < 0 ? -1 : H5Sget_simple_extent_npoints(space);
      bool ok = d >= 0 && type >= 0 && n >= 0;
      if (ok && n > 0) {
        std::vector<char> buf(static_cast<std::size_t>(n) * H5Tget_size(type));
        ok = H5Dread(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) >= 0;
      }
      if (space >= 0) H5Sclose(space);
      if (type >= 0) H5Tclose(type);
      if (d >= 0) H5Dclose(d);
      if (!ok) visit->failed = name;
      return ok ? 0 : 1;
    };
    if (H5Ovisit(f, H5_INDEX_NAME, H5_ITER_NATIVE, read_all, &v) != 0) {
      why = "dataset '" + v.failed + "' does not decode";
    } else {
      const hid_t d = H5Dopen2(f, "particles/all/position/value", H5P_DEFAULT);
      const hid_t t = H5Dopen2(f, "particles/all/position/time", H5P_DEFAULT);
      hsize_t dims[3] = {0, 0, 0}, tdims[1] = {0};
      const hid_t ds = H5Dget_space(d), ts = H5Dget_space(t);
      H5Sget_simple_extent_dims(ds, dims, nullptr);
      H5Sget_simple_extent_dims(ts, tdims, nullptr);
      H5Sclose(ds);
      H5Sclose(ts);
      H5Dclose(d);
      H5Dclose(t);
      if (dims[0] == tdims[0])
        frames = static_cast<long long>(dims[0]);
      else
        why = "position has " + std::to_string(dims[0]) + " frames, its time " +
              std::to_string(tdims[0]);
    }
    H5Fclose(f);
  }
  H5Eset_auto2(H5E_DEFAULT, func, data);
  return frames;
}

std::string status_attribute(const std::string& path) {
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return "<no file>";
  const hid_t a = H5Aopen_by_name(f, "h5md", "granflow_status", H5P_DEFAULT, H5P_DEFAULT);
  const hid_t type = H5Aget_type(a);
  std::string s(H5Tget_size(type), '\0');
  H5Aread(a, type, s.data());
  H5Tclose(type);
  H5Aclose(a);
  H5Fclose(f);
  return s.c_str();
}

pid_t spawn(const std::string& args, const std::string& log) {
  return granflow::testing::spawn_command(std::string(GRANFLOW_BINARY) + " " + args, log);
}

int wait_for(pid_t pid, int* signal_out = nullptr) {
  int status = 0;
  waitpid(pid, &status, 0);
  if (signal_out) *signal_out = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

int line_count(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

}  // namespace

// A disk that fills during the run (a file-size limit stands in for it: the write fails with
// EFBIG where a full disk gives ENOSPC, through the same checks): exit 5, one line saying so
// with the reason, no "complete", the previous result untouched, the partial file readable.
TEST(Faults, DiskFullDuringRunExitsFiveAndKeepsThePreviousResult) {
  const std::string out = scratch("full.h5");
  std::ofstream(out) << "previous result";
  // 1 MiB: the set-up and the first frames fit, the run's later frames do not.
  const Result r =
      shell_command("bash -c \"trap '' XFSZ; ulimit -f 1024; exec " + std::string(GRANFLOW_BINARY) +
                    " run " + short_scene(1.0) + " -o " + out + "\"");
  EXPECT_EQ(r.code, 5) << r.output;
  EXPECT_NE(r.output.find("output failed"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("File too large"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("complete"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("HDF5-DIAG"), std::string::npos) << r.output;
  EXPECT_LE(line_count(r.output), 3) << r.output;
  EXPECT_EQ(read_text(out), "previous result");
  std::string why;
  EXPECT_GE(frames_if_intact(out + ".partial", why), 2) << why;
  EXPECT_EQ(status_attribute(out + ".partial"), "running");
}

// No room for even the file's first block: exit 5, nothing left behind, no HDF5 noise.
TEST(Faults, DiskFullBeforeTheStartLeavesNothing) {
  const std::string out = scratch("full0.h5");
  const Result r =
      shell_command("bash -c \"trap '' XFSZ; ulimit -f 0; exec " + std::string(GRANFLOW_BINARY) +
                    " run " + short_scene(0.3) + " -o " + out + "\"");
  EXPECT_EQ(r.code, 5) << r.output;
  EXPECT_NE(r.output.find("cannot create"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("infinite loop"), std::string::npos) << r.output;
  EXPECT_LE(line_count(r.output), 3) << r.output;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(out + ".partial"));
}

// Output paths that cannot be written are bad input (exit 2) found before the run starts.
TEST(Faults, UnwritableOutputPathsExitTwoBeforeTheRun) {
  const std::string dir = scratch("adir");
  fs::create_directories(dir);
  const std::string protected_file = scratch("protected.h5");
  std::ofstream(protected_file) << "kept";
  fs::permissions(protected_file, fs::perms::owner_read | fs::perms::group_read);
  const struct {
    std::string path, expect;
  } cases[] = {
      {"/proc/granflow_x.h5", "cannot create"},
      {dir, "is a directory"},
      {dir + "/missing/x.h5", "does not exist"},
      {protected_file, "write-protected"},
  };
  for (const auto& c : cases) {
    const Result r = run_granflow("run " + short_scene(0.3) + " -o " + c.path);
    EXPECT_EQ(r.code, 2) << c.path << "\n" << r.output;
    EXPECT_NE(r.output.find(c.expect), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(c.path), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("contact time"), std::string::npos) << "the run started\n" << r.output;
  }
  EXPECT_EQ(read_text(protected_file), "kept");
  const Result cg = run_granflow("cg " + std::string(GRANFLOW_SOURCE_DIR) +
                                 "/tests/data/lammps_column/atoms.dump --dt 4e-7 -o /proc/w.h5");
  EXPECT_EQ(cg.code, 2) << cg.output;
  EXPECT_FALSE(fs::exists("/proc/w.h5.partial"));
}

// An output path that is an input (by device and inode: another spelling or a hard link is
// the same file) is refused, and the input is untouched.
TEST(Faults, OutputNeverReplacesAnInput) {
  const std::string ini = scratch("scene.ini");
  fs::copy_file(std::string(GRANFLOW_SOURCE_DIR) + "/data/scenes/huang2006.ini", ini,
                fs::copy_options::overwrite_existing);
  const std::string scene_text = read_text(ini);
  Result r = run_granflow("run " + ini + " -q -o " + ini);
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("is the input"), std::string::npos) << r.output;
  EXPECT_EQ(read_text(ini), scene_text);

  const std::string traj = scratch("traj.h5");
  ASSERT_EQ(run_granflow("run " + short_scene(0.05) + " -o " + traj).code, 0);
  const std::string before = read_text(traj);
  const std::string link = scratch("traj_link.h5");
  fs::remove(link);
  fs::create_hard_link(traj, link);
  for (const std::string& o : {traj, link, scratch("./traj.h5")}) {
    r = run_granflow("cg " + traj + " -o " + o);
    EXPECT_EQ(r.code, 2) << o << "\n" << r.output;
    EXPECT_NE(r.output.find("is the input"), std::string::npos) << r.output;
  }
  EXPECT_EQ(read_text(traj), before);

  const std::string dump = scratch("atoms.dump");
  fs::copy_file(std::string(GRANFLOW_SOURCE_DIR) + "/tests/data/lammps_column/atoms.dump", dump,
                fs::copy_options::overwrite_existing);
  const std::string dump_text = read_text(dump);
  r = run_granflow("cg " + dump + " --dt 4e-7 -o " + dump);
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_EQ(read_text(dump), dump_text);
}

// An empty scene file, a directory as the scene and a key set twice are mistakes, not requests
// for the defaults (hours at the paper's stiffness) or for the last value.
TEST(Faults, EmptyOrDirectorySceneAndARepeatedKeyAreRefused) {
  const std::string out = scratch("never.h5");
  const std::string empty = scratch("empty.ini");
  std::ofstream(empty) << "# nothing set yet\n\n";
  const std::string dir = scratch("scene_dir");
  fs::create_directories(dir);
  const struct {
    std::string args, expect;
  } cases[] = {
      {empty, "sets no key"},
      {dir, "is a directory"},
      {GRANFLOW_SOURCE_DIR +
           std::string("/data/scenes/huang2006.ini --set run.seed=1 --set run.seed=2"),
       "given twice"},
  };
  for (const auto& c : cases) {
    const Result r = run_granflow("run " + c.args + " -q -o " + out);
    EXPECT_EQ(r.code, 2) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.expect), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(out));
  }
}

// SIGTERM and SIGINT: the run writes a last frame, marks the file interrupted, closes it under
// its partial name (the previous result stays) and exits 128 + the signal's number.
TEST(Faults, SigtermAndSigintStopCleanly) {
  for (const int sig : {SIGTERM, SIGINT}) {
    const std::string out = scratch("sig" + std::to_string(sig) + ".h5");
    std::ofstream(out) << "previous result";
    const std::string log = out + ".log";
    const pid_t pid = spawn("run " + short_scene(20) + " -o " + out, log);
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    kill(pid, sig);
    const int code = wait_for(pid);
    const std::string text = read_text(log);
    EXPECT_EQ(code, 128 + sig) << text;
    EXPECT_NE(text.find("interrupted by signal " + std::to_string(sig)), std::string::npos) << text;
    EXPECT_NE(text.find(out + ".partial"), std::string::npos) << text;
    EXPECT_EQ(read_text(out), "previous result");
    std::string why;
    EXPECT_GE(frames_if_intact(out + ".partial", why), 2) << why;
    EXPECT_EQ(status_attribute(out + ".partial").rfind("interrupted at t = ", 0), 0u)
        << status_attribute(out + ".partial");
  }
}

// SIGKILL cannot be caught: at 20 moments spread over a run's start, its writes and its
// frames, the file left behind opens and every dataset in it decodes, or (a kill during the
// flush of a frame: HDF5 writes the file's end address last) the last frame points past that
// end and granflow's reader leaves it out with a warning, reading every frame before it.
TEST(Faults, SigkillAtAnyMomentLeavesAReadableFile) {
  granflow::SplitMix64 rng(2026);
  int readable = 0;
  for (int k = 0; k < 20; ++k) {
    const std::string out = scratch("kill" + std::to_string(k) + ".h5");
    // Frames every 5 ms of simulated time: a kill often lands inside a write.
    const pid_t pid = spawn(
        "run " + short_scene(5) + " --set output.frame_interval_s=0.005 -o " + out, out + ".log");
    const auto wait_ms = static_cast<int>(rng.uniform(150, 1200));
    std::this_thread::sleep_for(std::chrono::milliseconds(wait_ms));
    kill(pid, SIGKILL);
    int signal = 0;
    wait_for(pid, &signal);
    ASSERT_EQ(signal, SIGKILL) << read_text(out + ".log");
    const std::string partial = out + ".partial";
    if (!fs::exists(partial)) continue;  // killed before the file was created
    std::string why;
    long long frames = frames_if_intact(partial, why);
    if (frames < 0) {
      const Result cg = run_granflow("cg " + partial + " -o " + scratch("kill_fields.h5"));
      EXPECT_EQ(cg.code, 0) << "kill after " << wait_ms << " ms: " << partial << " " << why << "\n"
                            << cg.output;
      EXPECT_NE(cg.output.find("the last frame"), std::string::npos) << cg.output;
      frames = cg.code == 0 ? 1 : -1;
    }
    readable += frames >= 1;
  }
  // Most kills land after the first frame (the set-up takes well under 150 ms).
  EXPECT_GE(readable, 15);
}

// A trajectory whose writer was killed while flushing its last frame (kept from a run of the
// test above): its 25th frame's chunk lies past the file's recorded end. The reader leaves
// that frame out, says so, and reads the 24 before it.
TEST(Faults, FileOfAWriterKilledWhileFlushingReadsUpToItsLastWholeFrame) {
  const Result r =
      run_granflow("cg " + std::string(GRANFLOW_SOURCE_DIR) +
                   "/tests/data/killed_while_flushing.h5 -o " + scratch("flushing_fields.h5"));
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("the last frame (24, t = 0.12"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("coarse-grained 24 frames"), std::string::npos) << r.output;
}
