// The frame pipeline (frames read on a second thread, ahead of the deposit): the frames come in
// the reader's order, the fields are the same bits as on one thread (an H5MD file read by HDF5
// on the second thread, and frames in memory with contacts), a reader's error reaches the caller
// as it would on one thread, the caller reads frames itself when the reading thread is held up,
// and a pipeline left part-way stops its thread.
#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "coarsegrain/fields.hpp"
#include "coarsegrain/frame_pipeline.hpp"
#include "coarsegrain/h5md_reader.hpp"
#include "io/hdf5_errors.hpp"

using namespace granflow::cg;

namespace {

// Frames of a small gas, frame k shifted by k um, with a contact per grain pair (0,1), (2,3).
std::vector<Frame> frames(std::size_t count) {
  std::vector<Frame> out;
  for (std::size_t k = 0; k < count; ++k) {
    Frame f;
    f.dim = 2;
    f.step = static_cast<std::int64_t>(k);
    f.time_s = 1e-3 * static_cast<double>(k);
    f.box_lo = {0, 0};
    f.box_hi = {0.02, 0.02};
    for (int i = 0; i < 40; ++i) {
      f.x.push_back(1e-3 + 4.5e-4 * i + 1e-6 * static_cast<double>(k));
      f.x.push_back(5e-3 + 3e-4 * (i % 7));
      f.v.push_back(0.01 * (i % 5) - 0.02);
      f.v.push_back(-0.1 + 1e-3 * static_cast<double>(k));
      f.radius.push_back(5e-4);
      f.mass.push_back(1e-6 * (1 + i % 3));
      f.id.push_back(i);
    }
    f.has_contacts = true;
    for (int c = 0; c < 20; ++c) {
      const double fx = 1e-3 * (c + 1), fy = -2e-3 * static_cast<double>(k % 3);
      f.contact_force.insert(f.contact_force.end(), {fx, fy});
      f.contact_branch.insert(f.contact_branch.end(), {4.5e-4, 1e-5 * c});
      f.contact_centre.insert(f.contact_centre.end(), {f.x[4 * c], f.x[4 * c + 1]});
      f.contact_wall.push_back(0);
    }
    out.push_back(std::move(f));
  }
  return out;
}

Grid grid() {
  Grid g;
  g.dim = 2;
  g.lo = {0, 0, 0};
  g.hi = {0.02, 0.02, 0};
  g.n = {20, 20, 1};
  return g;
}

// Bit for bit (memcmp: the NaN of a point no grain reaches equals itself too).
bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

void expect_same_fields(const CgResult& a, const CgResult& b) {
  ASSERT_EQ(a.frames, b.frames);
  for (const auto& f : kDerivedFields) {
    EXPECT_TRUE(same_bits(a.mean.*f.member, b.mean.*f.member)) << f.name;
    EXPECT_TRUE(same_bits(a.stderr_.*f.member, b.stderr_.*f.member)) << f.name;
  }
  EXPECT_FALSE(a.mean.number_density.empty());
}

// Throws at its frame `fail_at`, as a reader does at a damaged frame.
class FailingReader : public TrajectoryReader {
 public:
  FailingReader(std::vector<Frame> f, std::size_t fail_at) : inner_(std::move(f)), at_(fail_at) {}
  bool next(Frame& f) override {
    if (k_++ == at_) throw TrajectoryError("frame " + std::to_string(at_) + " is damaged");
    return inner_.next(f);
  }
  std::vector<double> frame_times() override { return inner_.frame_times(); }
  void rewind() override {
    k_ = 0;
    inner_.rewind();
  }

 private:
  MemoryTrajectory inner_;
  std::size_t at_, k_ = 0;
};

// Slow on any thread but the one that made it, as a reading thread is whose core another
// process takes; counts the frames each side read.
class SlowOffItsThreadReader : public TrajectoryReader {
 public:
  explicit SlowOffItsThreadReader(std::vector<Frame> f) : inner_(std::move(f)) {}
  bool next(Frame& f) override {
    if (std::this_thread::get_id() != owner_) {
      std::this_thread::sleep_for(std::chrono::milliseconds(3));
      ++by_other_;
    } else {
      ++by_owner_;
    }
    return inner_.next(f);
  }
  std::vector<double> frame_times() override { return inner_.frame_times(); }
  void rewind() override { inner_.rewind(); }
  int by_owner_ = 0, by_other_ = 0;

 private:
  MemoryTrajectory inner_;
  std::thread::id owner_ = std::this_thread::get_id();
};

}  // namespace

TEST(FramePipeline, FramesComeInTheReadersOrder) {
  MemoryTrajectory r(frames(300));
  FramePipeline p(r, 2, 2);
  Frame f;
  std::int64_t expected = 0;
  while (p.next(f)) {
    EXPECT_EQ(f.step, expected);
    EXPECT_EQ(f.size(), 40u);
    ++expected;
  }
  EXPECT_EQ(expected, 300);
  EXPECT_FALSE(p.next(f));  // and stays at the end
}

// The reading thread held up: the caller reads frames itself, in order with the queued ones.
TEST(FramePipeline, TheCallerReadsWhenTheReadingThreadIsHeldUp) {
  SlowOffItsThreadReader r(frames(100));
  {
    FramePipeline p(r, 2, 4);
    Frame f;
    std::int64_t expected = 0;
    while (p.next(f)) EXPECT_EQ(f.step, expected++);
    EXPECT_EQ(expected, 100);
  }
  EXPECT_GT(r.by_owner_, 0);
  EXPECT_LE(r.by_owner_ + r.by_other_, 102);  // each frame read once (+ the ends' false)
}

TEST(FramePipeline, TwoThreadsGiveTheSameFieldsAsOne) {
  const Kernel k = Kernel::make("gaussian", 1e-3, 2);
  CgOptions one, two;
  one.threads = 1;
  two.threads = 2;
  MemoryTrajectory a(frames(57)), b(frames(57));
  const CgResult r1 = coarse_grain(a, grid(), k, one);
  const CgResult r2 = coarse_grain(b, grid(), k, two);
  ASSERT_FALSE(r1.mean.contact_stress.empty());
  expect_same_fields(r1, r2);
}

// HDF5 on the reading thread: the fields are the same, and the reader's handled failures (this
// file's last frame lies past its end) print nothing there either, as on the caller's thread.
TEST(FramePipeline, AnH5mdFileReadOnTheSecondThreadGivesTheSameFieldsQuietly) {
  granflow::io::set_hdf5_diagnostics(false);
  const std::string path =
      std::string(GRANFLOW_SOURCE_DIR) + "/tests/data/killed_while_flushing.h5";
  H5mdReader r(path);
  Frame first;
  ASSERT_TRUE(r.next(first));
  Grid g;
  g.dim = first.dim;
  for (int a = 0; a < g.dim; ++a) {
    g.lo[a] = first.box_lo[a];
    g.hi[a] = first.box_hi[a];
    g.n[a] = 12;
  }
  const Kernel k = Kernel::make("gaussian", 2e-3, g.dim);
  CgOptions one, two;
  one.threads = 1;
  two.threads = 2;
  ::testing::internal::CaptureStderr();
  const CgResult r1 = coarse_grain(r, g, k, one);
  const CgResult r2 = coarse_grain(r, g, k, two);
  const std::string printed = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(r1.frames, 24u);
  expect_same_fields(r1, r2);
  EXPECT_EQ(printed, "");
}

TEST(FramePipeline, AReadersErrorReachesTheCaller) {
  const Kernel k = Kernel::make("gaussian", 1e-3, 2);
  for (int threads : {1, 2}) {
    FailingReader r(frames(30), 17);
    CgOptions o;
    o.threads = threads;
    try {
      coarse_grain(r, grid(), k, o);
      ADD_FAILURE() << threads << " threads: no error";
    } catch (const TrajectoryError& e) {
      EXPECT_STREQ(e.what(), "frame 17 is damaged") << threads << " threads";
    }
  }
}

// The caller stops early (an error of its own, or it has what it needs): the reading thread,
// waiting for room or reading, stops and is joined; nothing hangs.
TEST(FramePipeline, APipelineLeftPartWayStopsItsThread) {
  MemoryTrajectory r(frames(200));
  {
    FramePipeline p(r, 2, 3);
    Frame f;
    ASSERT_TRUE(p.next(f));
    EXPECT_EQ(f.step, 0);
  }
  // A frame of another dimension stops coarse_grain part-way, with the pipeline running.
  std::vector<Frame> mixed = frames(40);
  mixed[25].dim = 3;
  MemoryTrajectory m(mixed);
  CgOptions o;
  o.threads = 2;
  EXPECT_THROW(coarse_grain(m, grid(), Kernel::make("gaussian", 1e-3, 2), o), TrajectoryError);
}
