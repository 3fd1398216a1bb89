// Trajectories and requests that once crashed `granflow cg` or were accepted silently: each is
// now an error (exit 2) naming the file, the line or dataset and the value, and none ends in a
// signal. The LAMMPS cases are the column dump of tests/data with one thing changed.
#include <hdf5.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "tests/shell_command.hpp"

namespace fs = std::filesystem;
using granflow::testing::shell_command;

namespace {

std::string scratch(const std::string& name) {
  return granflow::testing::scratch_path("badtraj", name);
}

std::vector<std::string> column_dump_lines() {
  std::ifstream in(std::string(GRANFLOW_SOURCE_DIR) + "/tests/data/lammps_column/atoms.dump");
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) lines.push_back(line);
  return lines;
}

// The first frame of the column dump (its header is lines 1-9, 1-based), changed by `edit`.
std::string write_dump(const std::string& name,
                       const std::function<void(std::vector<std::string>&)>& edit) {
  std::vector<std::string> lines = column_dump_lines();
  const std::size_t atoms = std::stoul(lines[3]);
  lines.resize(9 + atoms);
  edit(lines);
  const std::string path = scratch(name);
  std::ofstream out(path);
  for (const auto& l : lines) out << l << "\n";
  return path;
}

granflow::testing::CommandResult cg(const std::string& args) {
  return shell_command(std::string(GRANFLOW_BINARY) + " cg " + args);
}

}  // namespace

TEST(BadTrajectories, DamagedLammpsDumpsNameTheLineAndValue) {
  // Line 10 is the first atom: id type x y z vx vy radius mass.
  const struct {
    std::string name;
    std::function<void(std::vector<std::string>&)> edit;
    std::string expect;
  } cases[] = {
      {"count31", [](auto& l) { l[3] = "2147483648"; }, ":4: atom count 2147483648"},
      {"count17", [](auto& l) { l[3] = "100000000000000000"; }, "atom count"},
      {"inf", [](auto& l) { l[9] = "1 1 inf 0.001 0 0 0 0.001 1.6e-05"; }, ":10: column 3 ('x')"},
      {"huge", [](auto& l) { l[9] = "1 1 0.001 0.001 0 1e400 0 0.001 1.6e-05"; }, "not a finite"},
      {"nan", [](auto& l) { l[9] = "1 1 nan 0.001 0 0 0 0.001 1.6e-05"; }, "not a finite"},
      {"radius", [](auto& l) { l[9] = "1 1 0.001 0.001 0 0 0 -0.001 1.6e-05"; }, "not positive"},
      {"mass", [](auto& l) { l[9] = "1 1 0.001 0.001 0 0 0 0.001 0"; }, "mass 0"},
      {"dup", [](auto& l) { l[10] = "1 1 0.003 0.001 0 0 0 0.001 1.6e-05"; }, "appears twice"},
      {"box", [](auto& l) { l[5] = "0 1e30"; }, "allowed up to 1e5 per axis"},
  };
  for (const auto& c : cases) {
    const std::string dump = write_dump(c.name + ".dump", c.edit);
    const auto r = cg(dump + " --dt 4e-7 -o " + scratch(c.name + ".h5"));
    EXPECT_EQ(r.code, 2) << c.name << "\n" << r.output;
    EXPECT_NE(r.output.find(c.expect), std::string::npos) << c.name << "\n" << r.output;
    EXPECT_FALSE(fs::exists(scratch(c.name + ".h5")));
  }
}

TEST(BadTrajectories, TimestepsGoingBackwardsAreRefused) {
  const std::string path = scratch("backwards.dump");
  std::vector<std::string> lines = column_dump_lines();
  const std::size_t atoms = std::stoul(lines[3]);
  lines.resize(9 + atoms);
  std::vector<std::string> second = lines;
  second[1] = "1000";  // before the first frame's 1500000
  std::ofstream out(path);
  for (const auto& l : lines) out << l << "\n";
  for (const auto& l : second) out << l << "\n";
  out.close();
  const auto r = cg(path + " --dt 4e-7 -o " + scratch("backwards.h5"));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("timestep 1000 does not follow the previous frame's 1500000"),
            std::string::npos)
      << r.output;
}

// A grid larger than the machine's memory is refused before anything is allocated.
TEST(BadTrajectories, GridsBeyondTheMachinesMemoryAreRefused) {
  const auto r = cg(std::string(GRANFLOW_SOURCE_DIR) +
                    "/tests/data/lammps_column/atoms.dump --dt 4e-7 --points 100000,100000 -o " +
                    scratch("big.h5"));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("GiB available"), std::string::npos) << r.output;
}

namespace {

// A short run of the paper's scene (softened 100x, one thread) written to `traj`.
granflow::testing::CommandResult paper_scene_run(const std::string& duration_s,
                                                 const std::string& traj) {
  return shell_command(std::string(GRANFLOW_BINARY) + " run " + GRANFLOW_SOURCE_DIR +
                       "/data/scenes/huang2006.ini --set contact.stiffness_scale=100"
                       " --set run.duration_s=" +
                       duration_s + " --set run.threads=1 -q -o " + traj);
}

}  // namespace

// Bytes flipped across a trajectory: every damaged copy is read (exit 0: the damage fell on
// bytes the fields do not use) or refused with a message naming the file (exit 2) and no HDF5
// stack, also when the frames are read on a second thread (every other copy); none crashes or
// ends in a signal.
TEST(BadTrajectories, FlippedBytesNeverCrashTheReader) {
  const std::string traj = scratch("good.h5");
  const auto run = paper_scene_run("0.1", traj);
  ASSERT_EQ(run.code, 0) << run.output;
  std::string bytes;
  {
    std::ifstream in(traj, std::ios::binary);
    std::stringstream b;
    b << in.rdbuf();
    bytes = b.str();
  }
  int refused = 0;
  const int copies = 40;
  for (int k = 0; k < copies; ++k) {
    // Offsets spread over the whole file, the superblock and object headers included.
    const std::size_t at = 48 + (bytes.size() - 64) * static_cast<std::size_t>(k) / copies;
    std::string damaged = bytes;
    damaged[at] = static_cast<char>(damaged[at] ^ 0x5a);
    const std::string path = scratch("flip" + std::to_string(k) + ".h5");
    std::ofstream(path, std::ios::binary) << damaged;
    // No leak report from a sanitizer build: libhdf5 1.10.8 itself leaks about 100 bytes on
    // some damaged files (scripts/fuzz.sh found it), which would change the exit code.
    const auto r = shell_command("ASAN_OPTIONS=detect_leaks=0 " + std::string(GRANFLOW_BINARY) +
                                 " cg " + path + (k % 2 ? " --threads 2" : " --threads 1") +
                                 " -o " + scratch("flip_fields.h5"));
    EXPECT_TRUE(r.code == 0 || r.code == 2) << "byte " << at << ": exit " << r.code << "\n"
                                            << r.output;
    if (r.code == 2) {
      ++refused;
      EXPECT_NE(r.output.find(path), std::string::npos) << r.output;
      EXPECT_EQ(r.output.find("HDF5-DIAG"), std::string::npos) << r.output;
    }
  }
  EXPECT_GT(refused, 0);  // the damage was seen at least once
}

// A chunk whose filter mask says its filters were skipped, though it holds the compressed
// bytes, is refused by name. libhdf5 1.10.8 would copy a whole unfiltered chunk out of the
// shorter buffer (a heap read past its end; the flipped-byte test above met it in the chunk
// index). A frame before the last (a damaged last frame is a killed writer's and is left out
// with a warning) is rewritten with HDF5's direct chunk write, a byte longer each time so that
// HDF5 moves it and records the new mask: once with its true mask (read as before: the rewrite
// harms nothing; zlib ignores bytes after the end of its stream), once with filters marked
// skipped.
TEST(BadTrajectories, AChunkWhoseFiltersAreMarkedSkippedIsRefused) {
  const std::string traj = scratch("masked.h5");
  const auto run = paper_scene_run("0.03", traj);
  ASSERT_EQ(run.code, 0) << run.output;
  const auto rewrite_position_chunk = [&](std::uint32_t mask, std::size_t extra_bytes) {
    const hid_t f = H5Fopen(traj.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    const hid_t d = H5Dopen2(f, "particles/all/position/value", H5P_DEFAULT);
    ASSERT_GE(d, 0);
    const hid_t space = H5Dget_space(d);
    hsize_t dims[3] = {0, 0, 0};
    ASSERT_EQ(H5Sget_simple_extent_ndims(space), 3);
    H5Sget_simple_extent_dims(space, dims, nullptr);
    H5Sclose(space);
    ASSERT_GE(dims[0], 3u);
    const hsize_t at[3] = {dims[0] - 2, 0, 0};
    hsize_t stored = 0;
    ASSERT_GE(H5Dget_chunk_storage_size(d, at, &stored), 0);
    std::vector<char> chunk(stored);
    std::uint32_t was = 0;
    ASSERT_GE(H5Dread_chunk(d, H5P_DEFAULT, at, &was, chunk.data()), 0);
    ASSERT_EQ(was, 0u);
    // Smaller than a whole chunk of 1024 slots x 2 doubles: the filters did compress it.
    ASSERT_LT(stored, 1024u * 2u * sizeof(double));
    chunk.resize(stored + extra_bytes, 0);
    ASSERT_GE(H5Dwrite_chunk(d, H5P_DEFAULT, mask, at, chunk.size(), chunk.data()), 0);
    H5Dclose(d);
    H5Fclose(f);
  };
  rewrite_position_chunk(0, 1);
  const std::string cg_command = "ASAN_OPTIONS=detect_leaks=0 " + std::string(GRANFLOW_BINARY) +
                                 " cg " + traj + " -o " + scratch("masked_fields.h5");
  const auto intact = shell_command(cg_command);
  EXPECT_EQ(intact.code, 0) << intact.output;
  EXPECT_EQ(intact.output.find("damaged"), std::string::npos) << intact.output;
  rewrite_position_chunk(0x5a, 1);
  const auto r = shell_command(cg_command);
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find(traj), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("'particles/all/position/value' chunk at ("), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("filters skipped (mask 90)"), std::string::npos) << r.output;
}

// A value that is not finite where the fields use it (a live grain's position, velocity,
// radius or mass; a contact's force or branch) is refused by name, exit 2: a NaN branch had
// sent the contact stress's erf table lookups out of bounds (a crash, signal 11).
TEST(BadTrajectories, NonFiniteValuesAreRefusedByName) {
  const std::string traj = scratch("nan.h5");
  const auto run = shell_command(std::string(GRANFLOW_BINARY) + " run " + GRANFLOW_SOURCE_DIR +
                                 "/data/scenes/huang2006.ini --set contact.stiffness_scale=100"
                                 " --set run.duration_s=0.3 --set output.contacts=true"
                                 " --set run.threads=1 -q -o " +
                                 traj);
  ASSERT_EQ(run.code, 0) << run.output;
  // One double of `name` set to NaN, at `at` (a point of the dataset's rank).
  const auto poison = [&](const char* name, std::vector<hsize_t> at) {
    const hid_t f = H5Fopen(traj.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    const hid_t d = H5Dopen2(f, name, H5P_DEFAULT);
    ASSERT_GE(d, 0);
    const hid_t fs = H5Dget_space(d);
    std::vector<hsize_t> one(at.size(), 1);
    ASSERT_GE(H5Sselect_hyperslab(fs, H5S_SELECT_SET, at.data(), nullptr, one.data(), nullptr), 0);
    const hsize_t n = 1;
    const hid_t ms = H5Screate_simple(1, &n, nullptr);
    const double nan = std::nan("");
    ASSERT_GE(H5Dwrite(d, H5T_NATIVE_DOUBLE, ms, fs, H5P_DEFAULT, &nan), 0);
    H5Sclose(ms);
    H5Sclose(fs);
    H5Dclose(d);
    H5Fclose(f);
  };
  const std::string cg_command = "ASAN_OPTIONS=detect_leaks=0 " + std::string(GRANFLOW_BINARY) +
                                 " cg " + traj + " -o " + scratch("nan_fields.h5");
  const auto intact = shell_command(cg_command);
  ASSERT_EQ(intact.code, 0) << intact.output;

  poison("contacts/branch", {0, 0});
  const auto branch = shell_command(cg_command);
  EXPECT_EQ(branch.code, 2) << branch.output;
  EXPECT_NE(branch.output.find(traj), std::string::npos) << branch.output;
  EXPECT_NE(branch.output.find("has a branch vector that is not finite (nan"), std::string::npos)
      << branch.output;

  // A live grain of frame 1 (the first slot whose id is set).
  std::vector<long long> ids;
  {
    const hid_t f = H5Fopen(traj.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    const hid_t d = H5Dopen2(f, "particles/all/id/value", H5P_DEFAULT);
    const hid_t fs = H5Dget_space(d);
    hsize_t dims[2] = {0, 0};
    H5Sget_simple_extent_dims(fs, dims, nullptr);
    ids.resize(dims[1]);
    const hsize_t start[2] = {1, 0}, count[2] = {1, dims[1]};
    H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, nullptr, count, nullptr);
    const hid_t ms = H5Screate_simple(2, count, nullptr);
    ASSERT_GE(H5Dread(d, H5T_NATIVE_LLONG, ms, fs, H5P_DEFAULT, ids.data()), 0);
    H5Sclose(ms);
    H5Sclose(fs);
    H5Dclose(d);
    H5Fclose(f);
  }
  const auto live = std::find_if(ids.begin(), ids.end(), [](long long id) { return id >= 0; });
  ASSERT_NE(live, ids.end());
  poison("particles/all/position/value", {1, static_cast<hsize_t>(live - ids.begin()), 1});
  const auto position = shell_command(cg_command);
  EXPECT_EQ(position.code, 2) << position.output;
  EXPECT_NE(position.output.find("frame 1 (t = "), std::string::npos) << position.output;
  EXPECT_NE(position.output.find("grain id " + std::to_string(*live) +
                                 " has a position that is not finite ("),
            std::string::npos)
      << position.output;
}

// cg to a disk that fills (a file-size limit stands in for it): exit 5, no fields file and no
// partial left, no crash at exit.
TEST(BadTrajectories, CoarseGrainingToAFullDiskExitsFive) {
  const std::string out = scratch("full_fields.h5");
  const auto r = shell_command("bash -c \"trap '' XFSZ; ulimit -f 20; exec " +
                               std::string(GRANFLOW_BINARY) + " cg " + GRANFLOW_SOURCE_DIR +
                               "/tests/data/lammps_column/atoms.dump --dt 4e-7 -o " + out + "\"");
  EXPECT_EQ(r.code, 5) << r.output;
  EXPECT_NE(r.output.find("output failed"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(out + ".partial"));
}
