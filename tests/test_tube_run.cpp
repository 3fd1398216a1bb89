// The experiment's tube (channel.shape = tube; Huang et al. 2006, Sec. 2) through run_scene: grains
// are conserved, no centre leaves the tube, grains leave only through the orifice, a closed tube
// keeps every grain, and the file records the tube. A tube of 4 mm (the experiment's is 7 mm)
// and 12 mm of height, its beads (0.55 mm, 3.84 g/cm^3), the paper's law softened 1000x
// (overlaps grow f^(2/5) = 16x; the guard's 5% limit holds) to fit CI's time. `granflow cg` of a
// tube's trajectory writes its axial plane, which holds every grain of the frames.
#include <unistd.h>

#include <gtest/gtest.h>

#include <hdf5.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "dem/run_driver.hpp"
#include "dem/scene.hpp"
#include "io/channel_geometry.hpp"

using namespace granflow;

namespace {

constexpr double kTubeD = 4e-3, kOrificeD = 2.5e-3, kBeadR = 0.275e-3;  // m

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("granflow_test_" + std::to_string(getpid()) + "_" + name))
      .string();
}

RunSummary tube_run(const std::string& file, double orifice_m) {
  std::vector<std::string> sets{"scene.dimension=3",
                                "channel.shape=tube",
                                "channel.width_m=" + std::to_string(kTubeD),
                                "channel.height_m=0.012",
                                "channel.exit_width_m=" + std::to_string(orifice_m),
                                "channel.removal_depth_m=0.002",
                                "particles.radius_m=0.000275",
                                "particles.radius_min_m=0.000275",
                                "particles.radius_max_m=0.000275",
                                "contact.stiffness_scale=1000",
                                "inflow.rate_per_s=30000",
                                "inflow.speed_m_s=1",
                                "inflow.band_height_m=0.003",
                                "inflow.fixed_n=0",
                                "run.duration_s=0.04",
                                "run.skin_m=0.000055",
                                "run.threads=1",
                                "run.progress_interval_s=0",
                                "output.frame_interval_s=0.002",
                                "output.file=" + file};
  RunOptions ro;
  ro.progress = false;
  return run_scene(scene_from_text("", sets), ro);
}

// Every frame's centres (NaN rows are empty slots).
std::vector<std::vector<Vec<3>>> frames_of(const std::string& file) {
  std::vector<std::vector<Vec<3>>> out;
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  EXPECT_GE(f, 0) << file;
  if (f < 0) return out;
  const hid_t d = H5Dopen2(f, "/particles/all/position/value", H5P_DEFAULT);
  const hid_t sp = H5Dget_space(d);
  hsize_t dims[3] = {0, 0, 0};
  H5Sget_simple_extent_dims(sp, dims, nullptr);
  std::vector<double> x(dims[0] * dims[1] * dims[2]);
  H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, x.data());
  H5Sclose(sp);
  H5Dclose(d);
  H5Fclose(f);
  for (hsize_t k = 0; k < dims[0]; ++k) {
    out.emplace_back();
    for (hsize_t i = 0; i < dims[1]; ++i) {
      const double* p = &x[(k * dims[1] + i) * 3];
      if (std::isfinite(p[0])) out.back().emplace_back(p[0], p[1], p[2]);
    }
  }
  return out;
}

double radius_about_axis(const Vec<3>& x) {
  return std::hypot(x.x() - 0.5 * kTubeD, x.z() - 0.5 * kTubeD);
}

}  // namespace

TEST(TubeRun, GrainsStayInTheTubeAndLeaveOnlyThroughTheOrifice) {
  const std::string file = temp_path("tube.h5");
  const RunSummary r = tube_run(file, kOrificeD);
  ASSERT_EQ(r.status, "complete");
  EXPECT_EQ(r.inserted, static_cast<long long>(r.particles) + r.removed);
  EXPECT_GT(r.removed, 50);
  const auto frames = frames_of(file);
  ASSERT_EQ(frames.size(), 21u);
  std::size_t below = 0;
  for (const auto& frame : frames)
    for (const Vec<3>& x : frame) {
      if (x.y() >= 0) {
        // Inside the tube, less the radius and at most the guard's 5% overlap.
        EXPECT_LE(radius_about_axis(x), 0.5 * kTubeD - 0.95 * kBeadR);
      } else if (x.y() > -2 * kBeadR) {
        // Just below the plate: in the orifice's column (a leak through the plate is anywhere).
        EXPECT_LE(radius_about_axis(x), 0.5 * kOrificeD);
        ++below;
      }
    }
  EXPECT_GT(below, 0u);
  // The file records the tube: its shape, diameter and orifice.
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const hid_t g = H5Gopen2(f, "/parameters", H5P_DEFAULT);
  const auto geometry = io::read_channel_geometry(g, file);
  H5Gclose(g);
  H5Fclose(f);
  ASSERT_TRUE(geometry.has_value());
  EXPECT_EQ(geometry->shape, "tube");
  EXPECT_DOUBLE_EQ(geometry->width_m, kTubeD);
  EXPECT_DOUBLE_EQ(geometry->depth_m, kTubeD);
  EXPECT_NEAR(geometry->exit_width_m(), kOrificeD, 1e-15);
  std::filesystem::remove(file);
}

// The axial plane's number density, integrated over the annuli and heights (2 pi r dr dy), is
// the mean count of grains per frame: the kernel (Gaussian, w = 0.09 mm, cut at 0.27 mm) does not
// reach through the tube's wall from a centre a bead's radius (0.275 mm) inside it, and a grid of
// 0.1 mm samples it to 1e-6 (Poisson summation: 2 exp(-2 pi^2 w^2 / h^2)). Allowed 1%.
TEST(TubeRun, TheAxialPlaneOfATubesFieldsHoldsEveryGrain) {
  const std::string file = temp_path("tube_cg.h5"), fields = temp_path("tube_fields.h5");
  ASSERT_EQ(tube_run(file, 0.0).status, "complete");
  const std::string cmd = std::string(GRANFLOW_BINARY) + " cg '" + file + "' --width 9e-5 " +
                          "--spacing 1e-4 --from 0.02 -o '" + fields + "' > /dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  double grains = 0, frames = 0;
  const auto all = frames_of(file);
  for (std::size_t k = 10; k < all.size(); ++k, ++frames)  // t = 0.02 ... 0.04 s
    grains += static_cast<double>(all[k].size());
  const hid_t f = H5Fopen(fields.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  auto read = [&](const char* name) {
    const hid_t d = H5Dopen2(f, name, H5P_DEFAULT);
    const hid_t sp = H5Dget_space(d);
    std::vector<double> v(static_cast<std::size_t>(H5Sget_simple_extent_npoints(sp)));
    H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    H5Sclose(sp);
    H5Dclose(d);
    return v;
  };
  const auto r = read("/axial_plane/r"), y = read("/axial_plane/y"),
             n = read("/axial_plane/number_density");
  H5Fclose(f);
  ASSERT_EQ(n.size(), r.size() * y.size());
  const double dr = 1e-4, dy = y[1] - y[0], tube_r = 0.5 * kTubeD;
  double integral = 0;
  for (std::size_t j = 0; j < y.size(); ++j)
    for (std::size_t b = 0; b < r.size(); ++b) {
      const double inner = static_cast<double>(b) * dr, outer = std::min(inner + dr, tube_r);
      integral += n[j * r.size() + b] * M_PI * (outer * outer - inner * inner) * dy;
    }
  EXPECT_NEAR(integral / (grains / frames), 1.0, 0.01);
  std::filesystem::remove(file);
  std::filesystem::remove(fields);
  std::filesystem::remove(fields.substr(0, fields.size() - 3) + ".xdmf");
}

TEST(TubeRun, AClosedTubeKeepsEveryGrain) {
  const std::string file = temp_path("closed_tube.h5");
  const RunSummary r = tube_run(file, 0.0);
  ASSERT_EQ(r.status, "complete");
  EXPECT_EQ(r.removed, 0);
  EXPECT_EQ(r.inserted, static_cast<long long>(r.particles));
  EXPECT_GT(r.particles, 500u);
  for (const auto& frame : frames_of(file))
    for (const Vec<3>& x : frame) {
      EXPECT_GE(x.y(), 0.95 * kBeadR);
      EXPECT_LE(radius_about_axis(x), 0.5 * kTubeD - 0.95 * kBeadR);
    }
  std::filesystem::remove(file);
}
