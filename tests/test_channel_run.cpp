// Channel-scene runs through run_scene(): mass balance at every sample, the output file against
// the run's own counts, determinism across thread counts, and the guard stopping a bad run with a
// valid file. Stiffness softened by 100 (physics.md 7) to fit CI's time.
#include <unistd.h>

#include <gtest/gtest.h>

#include <hdf5.h>
#include <algorithm>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "dem/run_driver.hpp"
#include "dem/scene.hpp"
#include "dem/scene_resolve.hpp"

using namespace granflow;

namespace {

std::vector<double> read_doubles(hid_t f, const std::string& path) {
  hid_t d = H5Dopen2(f, path.c_str(), H5P_DEFAULT);
  EXPECT_GE(d, 0) << path;
  if (d < 0) return {};
  hid_t sp = H5Dget_space(d);
  const auto n = H5Sget_simple_extent_npoints(sp);
  std::vector<double> out(static_cast<std::size_t>(n));
  H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data());
  H5Sclose(sp);
  H5Dclose(d);
  return out;
}
std::vector<long long> read_ints(hid_t f, const std::string& path) {
  hid_t d = H5Dopen2(f, path.c_str(), H5P_DEFAULT);
  EXPECT_GE(d, 0) << path;
  if (d < 0) return {};
  hid_t sp = H5Dget_space(d);
  const auto n = H5Sget_simple_extent_npoints(sp);
  std::vector<long long> out(static_cast<std::size_t>(n));
  H5Dread(d, H5T_NATIVE_LLONG, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data());
  H5Sclose(sp);
  H5Dclose(d);
  return out;
}

std::string temp_path(const std::string& name) {
  // The process id keeps tests that ctest runs side by side (each test its own process) off
  // each other's files: the Verlet and Gear determinism tests both write det1.h5 and det2.h5.
  return (std::filesystem::temp_directory_path() /
          ("granflow_test_" + std::to_string(getpid()) + "_" + name))
      .string();
}

RunSummary quick_run(const std::string& file, std::vector<std::string> extra) {
  // The defaults of these tests, each unless `extra` sets it (a key may be set once).
  std::vector<std::string> sets = std::move(extra);
  const auto given = [&](const std::string& key) {
    return std::any_of(sets.begin(), sets.end(),
                       [&](const std::string& s) { return s.rfind(key + "=", 0) == 0; });
  };
  for (const std::string d :
       {"contact.stiffness_scale=100", "output.frame_interval_s=0.02", "run.progress_interval_s=0"})
    if (!given(d.substr(0, d.find('=')))) sets.push_back(d);
  sets.push_back("output.file=" + file);
  RunOptions ro;
  ro.progress = false;
  return run_scene(scene_from_text("", sets), ro);
}

}  // namespace

TEST(ChannelRun, MassBalanceAndOutflowLog) {
  const std::string file = temp_path("balance.h5");
  // 0.45 s: the first grains reach the exit at about 0.25 s; fixed N at 800 switches on.
  const RunSummary r = quick_run(file, {"run.duration_s=0.45"});
  ASSERT_EQ(r.status, "complete");
  EXPECT_EQ(r.inserted, static_cast<long long>(r.particles) + r.removed);
  EXPECT_GT(r.removed, 50);
  hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  // Counts every 0.01 s, frames every 0.02 s: the counts are a series of their own.
  EXPECT_LE(H5Lexists(f, "observables/particle_count", H5P_DEFAULT), 0);
  const auto n = read_doubles(f, "series/particle_count/value");
  const auto ins = read_doubles(f, "series/inserted_count/value");
  const auto rem = read_doubles(f, "series/removed_count/value");
  ASSERT_EQ(n.size(), ins.size());
  ASSERT_GT(n.size(), 40u);
  for (std::size_t k = 0; k < n.size(); ++k) EXPECT_EQ(ins[k], n[k] + rem[k]) << "sample " << k;
  // One outflow event per removed grain, each below the exit, moving down.
  const auto ev_t = read_doubles(f, "outflow_events/id/time");
  const auto ev_v = read_doubles(f, "outflow_events/velocity/value");
  EXPECT_EQ(static_cast<long long>(ev_t.size()), r.removed);
  for (std::size_t k = 0; k < ev_t.size(); ++k) EXPECT_LT(ev_v[2 * k + 1], 0.0);
  // Frames: the number of occupied slots equals the count at the same time.
  const auto ids = read_ints(f, "particles/all/id/value");
  const auto ft = read_doubles(f, "particles/all/position/time");
  const std::size_t cap = ids.size() / ft.size();
  const auto last = ids.begin() + static_cast<long>((ft.size() - 1) * cap);
  EXPECT_EQ(static_cast<std::size_t>(std::count_if(last, last + static_cast<long>(cap),
                                                   [](long long i) { return i >= 0; })),
            r.particles);
  H5Fclose(f);
  // The fixed-N mode held N at 800 once reached.
  EXPECT_EQ(r.particles, 800u);
  EXPECT_NEAR(r.achieved_inflow_per_s, 3000, 30);
  std::filesystem::remove(file);
}

// Observers at the frame interval are sampled with the frames: a row per frame at the frame's
// step (readers that pair observables with frames by index, MDAnalysis among them, need it),
// and the outflow rate over each frame interval adds up to the removals (NaN at the first
// frame, which has no interval before it).
TEST(ChannelRun, ObservablesAtTheFrameIntervalPairWithTheFrames) {
  const std::string file = temp_path("paired.h5");
  const RunSummary r =
      quick_run(file, {"run.duration_s=0.37", "observers.count_interval_s=0.02",
                       "observers.outflow_interval_s=0.02", "observers.energy_interval_s=0.02"});
  ASSERT_EQ(r.status, "complete");
  hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  EXPECT_LE(H5Lexists(f, "series", H5P_DEFAULT), 0);
  const auto frame_steps = read_ints(f, "particles/all/position/step");
  ASSERT_EQ(frame_steps.size(), 20u);  // 0, 0.02, ..., 0.36 and the last step at 0.37 s
  for (const char* name :
       {"particle_count", "removed_count", "outflow_rate", "kinetic_energy", "energy_dissipated"})
    EXPECT_EQ(read_ints(f, (std::string("observables/") + name + "/step").c_str()), frame_steps)
        << name;
  const auto n = read_doubles(f, "observables/particle_count/value");
  EXPECT_EQ(n.back(), static_cast<double>(r.particles));
  const auto rate = read_doubles(f, "observables/outflow_rate/value");
  const auto t = read_doubles(f, "particles/all/position/time");
  EXPECT_TRUE(std::isnan(rate[0]));
  double removed = 0;
  for (std::size_t k = 1; k < rate.size(); ++k) removed += rate[k] * (t[k] - t[k - 1]);
  EXPECT_NEAR(removed, static_cast<double>(r.removed), 1e-6 * r.removed + 1e-9);
  // The box pairs with the frames too: one diagonal D x D row per frame.
  const auto edges = read_doubles(f, "particles/all/box/edges/value");
  ASSERT_EQ(edges.size(), 4 * frame_steps.size());
  EXPECT_DOUBLE_EQ(edges[0], 0.06);
  EXPECT_EQ(edges[1], 0.0);
  H5Fclose(f);
  std::filesystem::remove(file);
}

// output.slots = by_id: grain g sits in slot g in every frame it is in; the same run as the
// compact layout, grain by grain.
TEST(ChannelRun, SlotsByIdHoldEachGrainInTheSlotOfItsId) {
  const std::string a = temp_path("compact.h5"), b = temp_path("by_id.h5");
  const std::vector<std::string> sets = {"run.duration_s=0.33"};
  auto with_slots = sets;
  with_slots.push_back("output.slots=by_id");
  const RunSummary ra = quick_run(a, sets), rb = quick_run(b, with_slots);
  ASSERT_GT(rb.removed, 0);  // grains have left: their slots are holes
  hid_t fa = H5Fopen(a.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  hid_t fb = H5Fopen(b.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const auto ida = read_ints(fa, "particles/all/id/value"),
             idb = read_ints(fb, "particles/all/id/value");
  const auto xa = read_doubles(fa, "particles/all/position/value"),
             xb = read_doubles(fb, "particles/all/position/value");
  const std::size_t frames = read_doubles(fa, "particles/all/position/time").size();
  const std::size_t ca = ida.size() / frames, cb = idb.size() / frames;
  std::size_t grains = 0;
  for (std::size_t k = 0; k < frames; ++k) {
    for (std::size_t s = 0; s < cb; ++s) {
      const long long id = idb[k * cb + s];
      if (id >= 0) {
        EXPECT_EQ(id, static_cast<long long>(s)) << "frame " << k;
      }
    }
    for (std::size_t s = 0; s < ca; ++s) {
      const long long id = ida[k * ca + s];
      if (id < 0) continue;
      ++grains;
      ASSERT_LT(static_cast<std::size_t>(id), cb);
      ASSERT_EQ(idb[k * cb + id], id);
      for (int d = 0; d < 2; ++d)
        EXPECT_EQ(xa[(k * ca + s) * 2 + d], xb[(k * cb + id) * 2 + d]) << "grain " << id;
    }
  }
  EXPECT_GT(grains, 1000u);
  EXPECT_EQ(std::count_if(idb.end() - static_cast<long>(cb), idb.end(),
                          [](long long i) { return i >= 0; }),
            static_cast<long>(rb.particles));
  H5Fclose(fa);
  H5Fclose(fb);
  std::filesystem::remove(a);
  std::filesystem::remove(b);
}

void check_deterministic_across_thread_counts(const std::string& integrator) {
  // Enough grains (> 1024) for the parallel loops to engage.
  const std::vector<std::string> sets = {
      "run.duration_s=0.12", "inflow.rate_per_s=20000",      "inflow.band_height_m=0.08",
      "inflow.fixed_n=0",    "output.frame_interval_s=0.03", "run.integrator=" + integrator};
  auto with = [&](const std::string& file, int threads) {
    auto s = sets;
    s.push_back("run.threads=" + std::to_string(threads));
    return quick_run(file, s);
  };
  const std::string a = temp_path("det1.h5"), b = temp_path("det2.h5");
  const RunSummary ra = with(a, 1), rb = with(b, 2);
  ASSERT_GT(ra.particles, 1100u);
  // Every trajectory and observable dataset bit for bit (the scene record differs: it says
  // run.threads).
  hid_t fa = H5Fopen(a.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  hid_t fb = H5Fopen(b.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(fa, 0);
  ASSERT_GE(fb, 0);
  for (const char* path : {"particles/all/position/value", "particles/all/velocity/value",
                           "particles/all/angular_velocity/value", "particles/all/radius/value",
                           "particles/all/position/time", "series/particle_count/value",
                           "outflow_events/id/time", "outflow_events/velocity/value"}) {
    const auto va = read_doubles(fa, path), vb = read_doubles(fb, path);
    ASSERT_EQ(va.size(), vb.size()) << path;
    EXPECT_EQ(std::memcmp(va.data(), vb.data(), va.size() * sizeof(double)), 0) << path;
  }
  EXPECT_EQ(read_ints(fa, "particles/all/id/value"), read_ints(fb, "particles/all/id/value"));
  H5Fclose(fa);
  H5Fclose(fb);
  std::filesystem::remove(a);
  std::filesystem::remove(b);
}
TEST(ChannelRun, DeterministicAcrossThreadCounts) {
  check_deterministic_across_thread_counts("velocity_verlet");
}
TEST(ChannelRun, DeterministicAcrossThreadCountsGear) {
  check_deterministic_across_thread_counts("gear5");
}

TEST(ChannelRun, GuardStopsUnstableRunAndKeepsFile) {
  // dt = 40x the auto step with the set-up check off: the in-run guard must stop the run.
  const std::string file = temp_path("guard.h5");
  Scene probe = scene_from_text("", {"contact.stiffness_scale=100"});
  const double dt = check_time_step(probe).dt_s * 40;
  std::ostringstream dts;
  dts.precision(17);
  dts << dt;
  const RunSummary r = quick_run(file, {"run.duration_s=0.4", "guard.enabled=true",
                                        "guard.min_steps_per_contact=1", "run.dt_s=" + dts.str()});
  EXPECT_TRUE(r.stopped_by_guard) << r.status;
  EXPECT_NE(r.status.find("dt"), std::string::npos) << r.status;
  EXPECT_NE(r.status.find("safe dt"), std::string::npos) << r.status;
  hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  const auto x = read_doubles(f, "particles/all/position/value");
  const auto ids = read_ints(f, "particles/all/id/value");
  ASSERT_EQ(x.size(), 2 * ids.size());
  for (std::size_t k = 0; k < ids.size(); ++k)
    if (ids[k] >= 0) {
      EXPECT_TRUE(std::isfinite(x[2 * k]) && std::isfinite(x[2 * k + 1]));
    }
  H5Fclose(f);
  std::filesystem::remove(file);
}

TEST(ChannelRun, GuardStopsOnExcessiveOverlap) {
  // Stiffness softened 1e5 times: overlaps grow 1e5^(2/5) = 100 times, to tens of percent of R.
  // The set-up check passes (dt scales with the contact time); the overlap guard must stop the run.
  const std::string file = temp_path("overlap.h5");
  RunOptions ro;
  ro.progress = false;
  const RunSummary r =
      run_scene(scene_from_text("", {"contact.stiffness_scale=1e5", "output.file=" + file,
                                     "run.duration_s=0.5", "run.progress_interval_s=0"}),
                ro);
  EXPECT_TRUE(r.stopped_by_guard) << r.status;
  EXPECT_NE(r.status.find("guard.max_overlap_fraction"), std::string::npos) << r.status;
  EXPECT_GT(r.max_overlap_over_radius, 0.05);
  // The message sets the overlap against a head-on impact at the speed it names, by the
  // closed form of physics.md 1.4 (xi_max = (5 m v^2 / (4 k_n))^(2/5)), on a wall (m) and
  // between two grains (m/2): the numbers it prints are that formula's, to their 6 digits.
  auto number_after = [&](const std::string& key) {
    const auto at = r.status.find(key);
    EXPECT_NE(at, std::string::npos) << key << " in " << r.status;
    return at == std::string::npos ? 0.0 : std::stod(r.status.substr(at + key.size()));
  };
  const Scene sc = scene_from_text("", {"contact.stiffness_scale=1e5"});
  const double v = number_after("head-on impact at "), wall = number_after("presses at most ");
  const double pair = number_after(" R on a wall and ");
  const double m = grain_spec(sc).mass(sc.radius_m);
  auto closed_form = [&](double m_eff) {
    return std::pow(1.25 * m_eff * v * v / sc.k_n, 0.4) / sc.radius_m;
  };
  EXPECT_GE(v, arrival_speed_m_s(sc) * (1 - 1e-5));  // never below the expected arrival
  EXPECT_NEAR(wall / closed_form(m), 1.0, 1e-5) << r.status;
  EXPECT_NEAR(pair / closed_form(0.5 * m), 1.0, 1e-5) << r.status;
  std::filesystem::remove(file);
}

// A guard that trips gives advice computed at the speed the run had reached before the trip
// (never below the scene's expected impact speed), not at the speed of the tripping check, and
// the summary's largest overlap is at least the one of that check.
TEST(ChannelRun, GuardAdviceUsesTheSpeedBeforeTheTrip) {
  const std::string file = temp_path("advice.h5");
  // A travel limit that grains falling from the inflow band exceed at about 1.5 m/s
  // (1.5 m/s x dt 4.1e-7 s / R 1 mm = 6e-4), with checks every 20 steps.
  const RunSummary r = quick_run(file, {"run.duration_s=0.4", "guard.max_step_travel_fraction=6e-4",
                                        "guard.interval_steps=20"});
  ASSERT_TRUE(r.stopped_by_guard) << r.status;
  auto number_after = [&](const std::string& key) {
    const auto at = r.status.find(key);
    EXPECT_NE(at, std::string::npos) << key << " in " << r.status;
    return at == std::string::npos ? 0.0 : std::stod(r.status.substr(at + key.size()));
  };
  const double trip_speed = number_after("(speed ");
  const double advice_speed = number_after("reached before (");
  const double expected = std::sqrt(2 * 9.8 * 0.3);  // v0 = 0, fall of the channel's height
  EXPECT_GE(advice_speed, expected * (1 - 1e-5));
  EXPECT_LE(advice_speed, std::max(expected, trip_speed) * (1 + 1e-5));
  EXPECT_GE(r.max_overlap_over_radius, number_after("largest overlap now ") * (1 - 1e-5));
  std::filesystem::remove(file);
}

TEST(ChannelRun, PolydisperseAndThreeDimensionalScenesRun) {
  // Radii uniform in [0.8, 1.2] mm (2D), and the 3D channel (depth 6 mm, slot exit): both run
  // to completion with the guard on, every grain inside the walls, radii as asked.
  const std::string file = temp_path("poly.h5");
  RunSummary r =
      quick_run(file, {"run.duration_s=0.3", "particles.radius_distribution=uniform",
                       "particles.radius_min_m=0.0008", "particles.radius_max_m=0.0012"});
  EXPECT_EQ(r.status, "complete");
  EXPECT_EQ(r.inserted, static_cast<long long>(r.particles) + r.removed);
  hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  const auto radius = read_doubles(f, "particles/all/radius/value");
  const auto mass = read_doubles(f, "particles/all/mass/value");
  double lo = 1, hi = 0;
  for (std::size_t k = 0; k < radius.size(); ++k) {
    if (std::isnan(radius[k])) continue;
    lo = std::min(lo, radius[k]);
    hi = std::max(hi, radius[k]);
    EXPECT_NEAR(mass[k], 4.0 / 3.0 * M_PI * std::pow(radius[k], 3) * 3840, 1e-12);
  }
  H5Fclose(f);
  EXPECT_GE(lo, 0.0008);
  EXPECT_LE(hi, 0.0012);
  EXPECT_LT(lo, 0.00085);  // the distribution is sampled across its range
  EXPECT_GT(hi, 0.00115);
  std::filesystem::remove(file);

  const std::string file3 = temp_path("three_d.h5");
  r = quick_run(file3, {"run.duration_s=0.3", "scene.dimension=3", "channel.depth_m=0.006",
                        "inflow.rate_per_s=1500"});
  EXPECT_EQ(r.status, "complete") << r.status;
  EXPECT_GT(r.removed, 0);  // grains reached the slot and left through it
  EXPECT_EQ(r.inserted, static_cast<long long>(r.particles) + r.removed);
  std::filesystem::remove(file3);
}
