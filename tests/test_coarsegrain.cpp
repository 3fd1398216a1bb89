// Coarse-graining against analytic results: mass conservation of the kernel, the packing fraction
// of a lattice, rigid translation (V exact, T = 0), a sampled Maxwellian gas (T and drift within
// sampling error), 2D and 3D; the same trajectory as granflow H5MD and as a LAMMPS dump gives the
// same fields; the real LAMMPS trajectory in tests/data reads with its known frame facts; bad
// input gets a clear error.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>

#include "coarsegrain/erf_polynomial.hpp"
#include "coarsegrain/exit_sampler.hpp"
#include "coarsegrain/field_writer.hpp"
#include "coarsegrain/fields.hpp"
#include "coarsegrain/h5md_reader.hpp"
#include "coarsegrain/lammps_dump_reader.hpp"
#include "coarsegrain/planar_contact.hpp"
#include "dem/h5md_writer.hpp"
#include "tests/max_counting_nan.hpp"

using granflow::test_util::max_counting_nan;

using namespace granflow::cg;

namespace {

using MemoryReader = MemoryTrajectory;

Frame random_gas(int dim, std::size_t n, double box, double temperature,
                 const std::vector<double>& drift, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, box);
  std::normal_distribution<double> g(0, std::sqrt(temperature));
  Frame f;
  f.dim = dim;
  f.box_lo.assign(dim, 0.0);
  f.box_hi.assign(dim, box);
  for (std::size_t i = 0; i < n; ++i) {
    for (int a = 0; a < dim; ++a) {
      f.x.push_back(u(rng));
      f.v.push_back(drift[a] + g(rng));
    }
    f.radius.push_back(5e-4);
    f.mass.push_back(1e-6 * (1 + (i % 3)));
    f.id.push_back(static_cast<std::int64_t>(i));
  }
  return f;
}

Grid grid_for(int dim, double lo, double hi, int n) {
  Grid g;
  g.dim = dim;
  for (int a = 0; a < dim; ++a) {
    g.lo[a] = lo;
    g.hi[a] = hi;
    g.n[a] = n;
  }
  return g;
}

// The channel record of a tube of diameter W, 30 mm tall, with an orifice of diameter D.
granflow::io::ChannelGeometry tube_record(double W, double D) {
  granflow::io::ChannelGeometry g;
  g.dimension = 3;
  g.shape = "tube";
  g.width_m = g.depth_m = W;
  g.height_m = 0.03;
  g.exit_lo_x_m = (W - D) / 2;
  g.exit_hi_x_m = (W + D) / 2;
  return g;
}

CgResult one_frame(const Frame& f, const Grid& g, const Kernel& k) {
  MemoryReader r({f});
  return coarse_grain(r, g, k, {});
}

}  // namespace

TEST(CoarseGrain, MassIntegralEqualsTotalMass) {
  for (int dim : {2, 3}) {
    for (const char* kname : {"gaussian", "lucy", "bin"}) {
      Frame f = random_gas(dim, dim == 2 ? 300 : 100, 0.02, 0.0, {0, 0, 0}, 3);
      for (double& x : f.x) x += 0.01;  // particles in [0.01, 0.03], far from the grid's edges
      const Kernel k = Kernel::make(kname, 1e-3, dim);
      const int n = dim == 2 ? 400 : 60;
      const Grid g = grid_for(dim, 0.0, 0.04, n);
      const CgResult r = one_frame(f, g, k);
      double integral = 0, total = 0;
      for (double m : r.mean.mass_density) integral += m;
      for (int a = 0; a < dim; ++a) integral *= g.h(a);
      for (double m : f.mass) total += m;
      // Midpoint quadrature of a kernel cut at its support: the bin kernel's edge costs most.
      const double tol = std::string(kname) == "bin" ? 2e-2 : (dim == 2 ? 2e-3 : 1e-2);
      EXPECT_NEAR(integral / total, 1.0, tol) << kname << " " << dim << "D";
    }
  }
}

TEST(CoarseGrain, LatticePackingFraction) {
  // Square lattice, spacing a = 2.5 mm, R = 1 mm: area fraction pi R^2 / a^2 = 0.50265.
  Frame f;
  f.dim = 2;
  const double a = 2.5e-3, R = 1e-3;
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 40; ++j) {
      f.x.push_back((i + 0.5) * a);
      f.x.push_back((j + 0.5) * a);
      f.v.push_back(0);
      f.v.push_back(0);
      f.radius.push_back(R);
      f.mass.push_back(1e-5);
      f.id.push_back(i * 40 + j);
    }
  // Lucy is smooth at its cutoff, so the lattice sum converges fast (a truncated Gaussian
  // carries a 0.3% lattice-sum error from its jump at 3 w).
  const CgResult r = one_frame(f, grid_for(2, 0.0, 0.1, 100), Kernel::make("lucy", 8e-3, 2));
  const Grid& g = r.grid;
  for (int i = 0; i < g.n[0]; ++i)
    for (int j = 0; j < g.n[1]; ++j) {
      const double x = g.coord(0, i), y = g.coord(1, j);
      if (x < 0.03 || x > 0.07 || y < 0.03 || y > 0.07) continue;
      EXPECT_NEAR(r.mean.volume_fraction[g.index(i, j)], M_PI * R * R / (a * a), 1e-3);
    }
}

TEST(CoarseGrain, RigidTranslationGivesExactVelocityAndZeroTemperature) {
  for (int dim : {2, 3}) {
    Frame f = random_gas(dim, 2000, 0.02, 0.0, {0.7, -2.3, 0.4}, 5);
    const CgResult r =
        one_frame(f, grid_for(dim, 0.0, 0.02, dim == 2 ? 40 : 12), Kernel::make("lucy", 3e-3, dim));
    const double v[3] = {0.7, -2.3, 0.4};
    std::size_t checked = 0;
    for (std::size_t q = 0; q < r.grid.points(); ++q) {
      if (!(r.mean.mass_density[q] > 0)) continue;
      ++checked;
      for (int a = 0; a < dim; ++a) EXPECT_NEAR(r.mean.velocity[q * dim + a], v[a], 1e-12);
      EXPECT_NEAR(r.mean.temperature[q], 0.0, 1e-12);
    }
    EXPECT_GT(checked, 100u);
  }
}

TEST(CoarseGrain, MaxwellianGasTemperatureAndDrift) {
  // n = 2e6 / m^2 and w = 5 mm: about 600 grains per kernel, so the local-mean bias of T
  // (1 - 1/N_eff) is 0.2%; the interior average has a sampling error of about 0.3%.
  const double t0 = 0.25;  // m^2/s^2
  for (int dim : {2, 3}) {
    const std::size_t n = dim == 2 ? 20000 : 60000;
    const double box = dim == 2 ? 0.1 : 0.04;
    const double w = dim == 2 ? 5e-3 : 4e-3;
    Frame f = random_gas(dim, n, box, t0, {0.3, -1.0, 0.2}, 11);
    const CgResult r =
        one_frame(f, grid_for(dim, 0.0, box, dim == 2 ? 20 : 8), Kernel::make("gaussian", w, dim));
    double tsum = 0, vx = 0;
    int count = 0;
    const Grid& g = r.grid;
    for (std::size_t q = 0; q < g.points(); ++q) {
      const int i = static_cast<int>(q % g.n[0]), j = static_cast<int>((q / g.n[0]) % g.n[1]);
      const int k = dim == 3 ? static_cast<int>(q / (g.n[0] * g.n[1])) : 0;
      const double m = 3 * w;
      auto inside = [&](int a, int idx) {
        return g.coord(a, idx) > m && g.coord(a, idx) < box - m;
      };
      if (!inside(0, i) || !inside(1, j) || (dim == 3 && !inside(2, k))) continue;
      tsum += r.mean.temperature[q];
      vx += r.mean.velocity[q * dim];
      ++count;
    }
    ASSERT_GT(count, 3);
    EXPECT_NEAR(tsum / count / t0, 1.0, 0.02) << dim << "D";
    EXPECT_NEAR(vx / count, 0.3, 0.02) << dim << "D";
  }
}

// Slots by id (output.slots = by_id): grains 7, 2 and 12 in frame 0, grain 2 gone and 30 new
// in frame 1 (the capacity grows past 30). The reader gives back each frame's grains with their
// own values, the box from the per-frame edges element, and the channel record.
TEST(CoarseGrain, SlotsByIdRoundTripThroughTheH5mdReader) {
  const std::string h5 = (std::filesystem::temp_directory_path() / "granflow_cg_by_id.h5").string();
  std::vector<std::vector<std::int64_t>> ids = {{2, 7, 12}, {7, 12, 30}};
  {
    granflow::H5mdWriter w(h5, 2, 4, {0, -0.01}, {0.06, 0.3}, "", "", granflow::SlotLayout::by_id);
    granflow::io::ChannelGeometry g;
    g.width_m = 0.06;
    g.height_m = 0.3;
    g.exit_lo_x_m = 0.021;
    g.exit_hi_x_m = 0.039;
    w.set_channel(g);
    for (std::size_t k = 0; k < ids.size(); ++k) {
      const std::size_t n = ids[k].size();
      granflow::FrameBuffers b(n, 2, 1, 0.0);
      for (std::size_t i = 0; i < n; ++i) {
        const double id = static_cast<double>(ids[k][i]);
        b.position[2 * i] = 1e-3 * id;
        b.position[2 * i + 1] = 1e-2 * k;
        b.velocity[2 * i] = -id;
        b.velocity[2 * i + 1] = static_cast<double>(k);
        b.radius[i] = 1e-3;
        b.mass[i] = 1e-5 * id;
        b.id[i] = ids[k][i];
      }
      w.write_frame(b.view(static_cast<std::int64_t>(1000 * k), 0.01 * k, 2, 1));
    }
    w.set_status("complete");
    w.close();
  }
  H5mdReader r(h5);
  ASSERT_TRUE(r.channel().has_value());
  EXPECT_DOUBLE_EQ(r.channel()->exit_width_m(), 0.018);
  EXPECT_DOUBLE_EQ(r.channel()->exit_centre_x_m(), 0.03);
  Frame f;
  for (std::size_t k = 0; k < ids.size(); ++k) {
    ASSERT_TRUE(r.next(f));
    EXPECT_EQ(f.id, ids[k]);
    EXPECT_EQ(f.box_lo, (std::vector<double>{0, -0.01}));
    EXPECT_EQ(f.box_hi, (std::vector<double>{0.06, 0.3}));
    for (std::size_t i = 0; i < f.size(); ++i) {
      const double id = static_cast<double>(ids[k][i]);
      EXPECT_EQ(f.x[2 * i], 1e-3 * id);
      EXPECT_EQ(f.v[2 * i], -id);
      EXPECT_EQ(f.mass[i], 1e-5 * id);
    }
  }
  EXPECT_FALSE(r.next(f));
  std::filesystem::remove(h5);
}

TEST(CoarseGrain, SameFieldsFromH5mdAndLammpsDump) {
  const auto dir = std::filesystem::temp_directory_path();
  const std::string h5 = (dir / "granflow_cg_same.h5").string(),
                    dump = (dir / "granflow_cg_same.dump").string();
  std::vector<Frame> frames;
  for (int k = 0; k < 4; ++k) {
    Frame f = random_gas(2, 300, 0.03, 0.1, {0, -1, 0}, 20 + k);
    f.step = 1000 * k;
    f.time_s = 1000 * k * 1e-6;
    frames.push_back(f);
  }
  {
    granflow::H5mdWriter w(h5, 2, 256, {0, 0}, {0.03, 0.03}, "", "");
    std::ofstream d(dump);
    d.precision(17);
    for (const auto& f : frames) {
      std::vector<double> spin(f.size(), 0.0);
      granflow::FrameData fd;
      fd.step = f.step;
      fd.time_s = f.time_s;
      fd.count = f.size();
      fd.position = f.x.data();
      fd.velocity = f.v.data();
      fd.angular_velocity = spin.data();
      fd.radius = f.radius.data();
      fd.mass = f.mass.data();
      fd.id = f.id.data();
      w.write_frame(fd);
      d << "ITEM: TIMESTEP\n"
        << f.step << "\nITEM: NUMBER OF ATOMS\n"
        << f.size()
        << "\nITEM: BOX BOUNDS ff ff pp\n0 0.03\n0 0.03\n-0.001 0.001\nITEM: ATOMS vy id mass x "
           "radius y vx\n";
      for (std::size_t i = 0; i < f.size(); ++i)
        d << f.v[2 * i + 1] << " " << f.id[i] << " " << f.mass[i] << " " << f.x[2 * i] << " "
          << f.radius[i] << " " << f.x[2 * i + 1] << " " << f.v[2 * i] << "\n";
    }
  }
  ReaderOptions ro;
  ro.dump_dt_s = 1e-6;
  auto a = open_trajectory(h5, ro);
  auto b = open_trajectory(dump, ro);
  const Grid g = grid_for(2, 0.0, 0.03, 30);
  const Kernel k = Kernel::make("gaussian", 1e-3, 2);
  CgOptions o;
  o.blocks = 2;
  const CgResult ra = coarse_grain(*a, g, k, o), rb = coarse_grain(*b, g, k, o);
  EXPECT_EQ(ra.frames, 4u);
  EXPECT_EQ(rb.frames, 4u);
  for (std::size_t q = 0; q < g.points(); ++q) {
    EXPECT_NEAR(ra.mean.mass_density[q], rb.mean.mass_density[q],
                1e-12 * (1 + std::abs(ra.mean.mass_density[q])));
    if (ra.mean.mass_density[q] > 0) {
      EXPECT_NEAR(ra.mean.temperature[q], rb.mean.temperature[q],
                  1e-10 * (1 + std::abs(ra.mean.temperature[q])));
    }
  }
  std::filesystem::remove(h5);
  std::filesystem::remove(dump);
}

TEST(CoarseGrain, RealLammpsTrajectory) {
  // tests/data/lammps_channel/README.md: 21 frames every 0.04 s from t = 0 to 0.8 s, 0 to 1952
  // grains, box 60 mm x [-50, 305] mm, dt = 7.003e-7 s, all at z = 0.
  const std::string path =
      std::string(GRANFLOW_SOURCE_DIR) + "/tests/data/lammps_channel/channel_D10_v0_f100.lammpstrj";
  ASSERT_TRUE(std::filesystem::exists(path)) << path;
  ReaderOptions ro;
  ro.dump_dt_s = 7.003e-7;
  auto r = open_trajectory(path, ro);
  const auto times = r->frame_times();
  ASSERT_EQ(times.size(), 21u);
  EXPECT_NEAR(times.back(), 0.8, 1e-3);
  Frame f;
  std::size_t first = 1, last = 0;
  int frames = 0;
  while (r->next(f)) {
    if (frames == 0) first = f.size();
    last = f.size();
    EXPECT_EQ(f.dim, 2);
    ++frames;
  }
  EXPECT_EQ(first, 0u);
  EXPECT_EQ(last, 1952u);
  EXPECT_NEAR(f.box_hi[0], 0.06, 1e-12);
  EXPECT_NEAR(f.box_lo[1], -0.05, 1e-12);
  // The pile above the exit (below the critical size) against the dilute stream higher up.
  const Grid g = [] {
    Grid x = grid_for(2, 0.0, 0.06, 60);
    x.lo[1] = 0.0;
    x.hi[1] = 0.3;
    x.n[1] = 300;
    return x;
  }();
  CgOptions o;
  o.t_from = 0.6;
  const CgResult c = coarse_grain(*r, g, Kernel::make("gaussian", 1e-3, 2), o);
  EXPECT_EQ(c.frames, 6u);
  auto nu_at = [&](double x, double y) {
    return c.mean
        .volume_fraction[c.grid.index(static_cast<int>(x / 1e-3), static_cast<int>(y / 1e-3))];
  };
  EXPECT_GT(nu_at(0.03, 0.01), 0.5);  // dense pile just above the exit
  // The free-falling stream: area fraction Q pi R^2 / (W v), v = sqrt(2 g (0.29 m - y)) from a
  // release near the middle of the insertion band; 0.095 at y = 0.15 m. Row average, 30%.
  double row = 0;
  for (int i = 2; i < 58; ++i) row += nu_at((i + 0.5) * 1e-3, 0.1505);
  row /= 56;
  const double expected = 3000 * M_PI * 1e-6 / (0.06 * std::sqrt(2 * 9.8 * (0.29 - 0.15)));
  EXPECT_NEAR(row / expected, 1.0, 0.3) << row;
}

namespace {

// A copy of dump `src` in the temporary directory under `name`, with every 'ITEM: ATOMS' header
// replaced by `atoms_header`, every atom line's cells (k counts atom lines) by `cells`' result,
// and, when `box_header` is given, every 'ITEM: BOX BOUNDS' line by it.
std::string rewrite_dump(
    const std::string& src, const std::string& name, const std::string& atoms_header,
    const std::function<std::vector<std::string>(std::vector<std::string>, int k)>& cells,
    const std::string& box_header = "") {
  std::ifstream in(src);
  const std::string out_path =
      (std::filesystem::temp_directory_path() / ("granflow_cg_" + name)).string();
  std::ofstream out(out_path);
  bool atoms = false;
  int k = 0;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("ITEM:", 0) == 0) {
      atoms = line.rfind("ITEM: ATOMS", 0) == 0;
      if (atoms) line = atoms_header;
      if (!box_header.empty() && line.rfind("ITEM: BOX BOUNDS", 0) == 0) line = box_header;
      out << line << "\n";
      continue;
    }
    if (!atoms) {
      out << line << "\n";
      continue;
    }
    std::istringstream split(line);
    std::vector<std::string> c;
    for (std::string cell; split >> cell;) c.push_back(cell);
    c = cells(std::move(c), k++);
    for (std::size_t i = 0; i < c.size(); ++i) out << (i ? " " : "") << c[i];
    out << "\n";
  }
  return out_path;
}

// The real channel dump rewritten with a vz column (zeros, after vy), as LAMMPS writes a
// 'dimension 2' run with `dump custom ... vx vy vz`; `z_of(k)` sets the z of atom line k.
std::string channel_dump_with_vz(const std::string& name, const std::function<double(int)>& z_of) {
  return rewrite_dump(
      std::string(GRANFLOW_SOURCE_DIR) + "/tests/data/lammps_channel/channel_D10_v0_f100.lammpstrj",
      name, "ITEM: ATOMS id type x y z vx vy vz omegaz radius mass",
      [&](std::vector<std::string> c, int k) {
        c[4] = std::to_string(z_of(k));
        c.insert(c.begin() + 7, "0");
        return c;
      });
}

CgResult coarse_grain_channel(const std::string& path, int dimension = 0) {
  ReaderOptions ro;
  ro.dump_dt_s = 7.003e-7;
  ro.dimension = dimension;
  auto r = open_trajectory(path, ro);
  Grid g = grid_for(2, 0.0, 0.06, 30);
  g.hi[1] = 0.3;
  g.n[1] = 150;
  CgOptions o;
  o.t_from = 0.6;
  return coarse_grain(*r, g, Kernel::make("gaussian", 1e-3, 2), o);
}

}  // namespace

// A 2D LAMMPS run writes z (constant), vz (zero) and a z extent (+-1 mm here): it is read as
// 2D, and gives the same fields, to rounding, as the dump without vz (once read as 3D: a
// density in m^-3, half the area fraction, 2/3 of the temperature).
TEST(CoarseGrain, TwoDimensionalLammpsDumpWithZAndVzIsTwoDimensional) {
  const std::string plain =
      std::string(GRANFLOW_SOURCE_DIR) + "/tests/data/lammps_channel/channel_D10_v0_f100.lammpstrj";
  const std::string with_vz = channel_dump_with_vz("vz.dump", [](int) { return 0.0; });
  ReaderOptions ro;
  ro.dump_dt_s = 7.003e-7;
  auto r = open_trajectory(with_vz, ro);
  Frame f;
  ASSERT_TRUE(r->next(f));
  EXPECT_EQ(f.dim, 2);
  EXPECT_NE(r->dimension_note().find("vz = 0 in every frame"), std::string::npos)
      << r->dimension_note();
  EXPECT_TRUE(r->warning().empty());
  const CgResult a = coarse_grain_channel(plain), b = coarse_grain_channel(with_vz);
  ASSERT_EQ(a.mean.volume_fraction.size(), b.mean.volume_fraction.size());
  for (std::size_t q = 0; q < a.mean.volume_fraction.size(); ++q) {
    EXPECT_NEAR(a.mean.number_density[q], b.mean.number_density[q],
                1e-9 * (1 + a.mean.number_density[q]));
    EXPECT_NEAR(a.mean.volume_fraction[q], b.mean.volume_fraction[q], 1e-12);
    if (a.mean.mass_density[q] > 0) {
      EXPECT_NEAR(a.mean.temperature[q], b.mean.temperature[q],
                  1e-9 * (1 + std::abs(a.mean.temperature[q])));
    }
  }
  std::filesystem::remove(with_vz);
}

// A dump that LAMMPS itself wrote from a 'dimension 2' run (tests/data/lammps_2d): read as 2D,
// and its number density, on a grid reaching 3 kernel widths past the box so no kernel mass is
// cut, integrates to the 147 grains (in m^-2: the integral over the area), within 1%.
TEST(CoarseGrain, DumpOfALammpsTwoDimensionalRunIsTwoDimensional) {
  ReaderOptions ro;
  ro.dump_dt_s = 4e-7;
  auto r =
      open_trajectory(std::string(GRANFLOW_SOURCE_DIR) + "/tests/data/lammps_2d/falling.dump", ro);
  const auto times = r->frame_times();
  ASSERT_EQ(times.size(), 5u);
  Frame f;
  ASSERT_TRUE(r->next(f));
  EXPECT_EQ(f.dim, 2);
  EXPECT_EQ(f.size(), 147u);
  EXPECT_NE(r->dimension_note().find("vz = 0"), std::string::npos) << r->dimension_note();
  Grid g = grid_for(2, -0.003, 0.033, 72);
  g.lo[1] = -0.003;
  g.hi[1] = 0.063;
  g.n[1] = 132;
  const CgResult c = coarse_grain(*r, g, Kernel::make("gaussian", 1e-3, 2), CgOptions{});
  double grains = 0;
  for (double n : c.mean.number_density) grains += n * g.h(0) * g.h(1);
  EXPECT_NEAR(grains, 147, 0.01 * 147);
}

namespace {

std::vector<Frame> all_frames(const std::string& path, const ReaderOptions& ro) {
  auto r = open_trajectory(path, ro);
  std::vector<Frame> frames;
  for (Frame f; r->next(f);) frames.push_back(f);
  return frames;
}

// Frame by frame, the same grains at the same places (within pos_tol_m) with the same
// velocities, radii and masses.
void expect_same_frames(const std::vector<Frame>& a, const std::vector<Frame>& b,
                        double pos_tol_m) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    ASSERT_EQ(a[k].dim, b[k].dim);
    ASSERT_EQ(a[k].id, b[k].id);
    EXPECT_EQ(a[k].step, b[k].step);
    for (std::size_t i = 0; i < a[k].x.size(); ++i) {
      EXPECT_NEAR(a[k].x[i], b[k].x[i], pos_tol_m) << "frame " << k << " entry " << i;
      EXPECT_EQ(a[k].v[i], b[k].v[i]);
    }
    for (std::size_t i = 0; i < a[k].size(); ++i) {
      EXPECT_EQ(a[k].radius[i], b[k].radius[i]);
      EXPECT_NEAR(a[k].mass[i], b[k].mass[i], 1e-12 * a[k].mass[i]);
    }
  }
}

const std::string kLammps2d = std::string(GRANFLOW_SOURCE_DIR) + "/tests/data/lammps_2d/";

}  // namespace

// LAMMPS wrote the same run as falling.dump, as `dump custom/gz`, and in scaled (xs ys zs) and
// unwrapped (xu yu zu) coordinates (tests/data/lammps_2d/in.falling). Each reads as the plain
// dump: the gzip and unwrapped ones exactly; the scaled one to the rounding of the 6 digits
// LAMMPS prints in both files: 5e-8 m of a plain x < 0.1 m, 5e-7 of the 60 mm box (3e-8 m) of a
// scaled one; 1e-7 m in all.
TEST(CoarseGrain, GzipScaledAndUnwrappedLammpsDumpsReadAsThePlainDump) {
  ReaderOptions ro;
  ro.dump_dt_s = 4e-7;
  const auto plain = all_frames(kLammps2d + "falling.dump", ro);
  ASSERT_EQ(plain.size(), 5u);
  ASSERT_EQ(plain[0].dim, 2);
  expect_same_frames(plain, all_frames(kLammps2d + "falling.dump.gz", ro), 0.0);
  expect_same_frames(plain, all_frames(kLammps2d + "falling_unwrapped.dump", ro), 0.0);
  expect_same_frames(plain, all_frames(kLammps2d + "falling_scaled.dump", ro), 1e-7);
  auto gz = open_trajectory(kLammps2d + "falling.dump.gz", ro);
  EXPECT_EQ(gz->frame_times(), open_trajectory(kLammps2d + "falling.dump", ro)->frame_times());
}

// A gzip dump cut short (a run killed while writing it) reads up to the cut and then names the
// line where the text ends; it is never read as a shorter, valid trajectory without a word.
TEST(CoarseGrain, TruncatedGzipDumpNamesWhereItEnds) {
  std::ifstream in(kLammps2d + "falling.dump.gz", std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), {});
  const std::string cut =
      (std::filesystem::temp_directory_path() / "granflow_cg_cut.dump.gz").string();
  std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  ReaderOptions ro;
  ro.dump_dt_s = 4e-7;
  try {
    (void)all_frames(cut, ro);
    ADD_FAILURE() << "a half gzip dump read without an error";
  } catch (const TrajectoryError& e) {
    EXPECT_NE(std::string(e.what()).find("granflow_cg_cut.dump.gz:"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
  }
  std::filesystem::remove(cut);
}

// LIGGGHTS's own examples dump 'id type type x y z ix iy iz vx vy vz fx fy fz omegax omegay
// omegaz radius' (type twice, no mass column): read with the grains' density, the frames are
// falling.dump's, masses from 4/3 pi R^3 rho (rho = 3840 kg/m^3: 1.6085e-5 kg at R = 1 mm).
TEST(CoarseGrain, LiggghtsStyleDumpReadsWithTheDensity) {
  const std::string path = rewrite_dump(
      kLammps2d + "falling.dump", "liggghts.dump",
      "ITEM: ATOMS id type type x y z ix iy iz vx vy vz fx fy fz omegax omegay omegaz radius",
      [](std::vector<std::string> c, int) {  // id type x y z vx vy vz radius mass
        return std::vector<std::string>{c[0], c[1], c[1], c[2], c[3], c[4], "0", "0", "0", c[5],
                                        c[6], c[7], "0",  "0",  "0",  "0",  "0", "0", c[8]};
      },
      "ITEM: BOX BOUNDS ff ff ff");
  ReaderOptions ro;
  ro.dump_dt_s = 4e-7;
  try {
    (void)all_frames(path, ro);
    ADD_FAILURE() << "a dump without mass read without a density";
  } catch (const TrajectoryError& e) {
    EXPECT_NE(std::string(e.what()).find("--density"), std::string::npos) << e.what();
  }
  ro.density_kg_m3 = 1.6085e-5 / (4.0 / 3.0 * M_PI * 1e-9);
  expect_same_frames(all_frames(kLammps2d + "falling.dump", ro), all_frames(path, ro), 0.0);
  std::filesystem::remove(path);
}

// Grains off one plane: 3D. In a box barely deeper than a grain (+-1 mm, R = 1 mm) that is
// stated as a doubt; --dimension 2 projects onto the plane.
TEST(CoarseGrain, LammpsDumpOffThePlaneIsThreeDimensionalWithAWarning) {
  const std::string off = channel_dump_with_vz("off.dump", [](int k) { return k % 2 ? 1e-4 : 0; });
  ReaderOptions ro;
  ro.dump_dt_s = 7.003e-7;
  auto r = open_trajectory(off, ro);
  Frame f;
  ASSERT_TRUE(r->next(f));
  EXPECT_EQ(f.dim, 3);
  EXPECT_NE(r->warning().find("--dimension 2"), std::string::npos) << r->warning();
  ro.dimension = 2;
  auto forced = open_trajectory(off, ro);
  ASSERT_TRUE(forced->next(f));
  EXPECT_EQ(f.dim, 2);
  std::filesystem::remove(off);
}

TEST(CoarseGrain, BadInputIsReported) {
  const auto dir = std::filesystem::temp_directory_path();
  const std::string junk = (dir / "granflow_cg_junk.txt").string();
  std::ofstream(junk) << "hello\n";
  EXPECT_THROW(open_trajectory(junk, {}), TrajectoryError);
  const std::string trunc = (dir / "granflow_cg_trunc.dump").string();
  std::ofstream(trunc)
      << "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n3\nITEM: BOX BOUNDS ff ff pp\n0 1\n0 1\n0 0\n"
         "ITEM: ATOMS id x y vx vy radius mass\n1 0.1 0.1 0 0 0.01 1\n";
  ReaderOptions ro;
  ro.dump_dt_s = 1e-6;
  auto r = open_trajectory(trunc, ro);
  Frame f;
  try {
    r->next(f);
    FAIL();
  } catch (const TrajectoryError& e) {
    EXPECT_NE(std::string(e.what()).find("truncated frame"), std::string::npos) << e.what();
  }
  EXPECT_THROW(open_trajectory(trunc, {}), TrajectoryError);  // no dt
  MemoryReader m({random_gas(2, 10, 0.01, 0, {0, 0, 0}, 1)});
  CgOptions o;
  o.t_from = 5;
  o.t_to = 6;
  EXPECT_THROW(coarse_grain(m, grid_for(2, 0, 0.01, 10), Kernel::make("lucy", 1e-3, 2), o),
               TrajectoryError);
  EXPECT_THROW(Kernel::make("gaussian", -1e-3, 2), std::invalid_argument);
  std::filesystem::remove(junk);
  std::filesystem::remove(trunc);
}

TEST(CoarseGrain, FftPathEqualsDirectOnGridPoints) {
  // Particles placed on points of the FFT's deposition grid (refine 3): cloud-in-cell puts all
  // weight on one node and the convolution is the direct sum, to rounding.
  for (int dim : {2, 3}) {
    const int n = dim == 2 ? 30 : 12;
    const Grid g = grid_for(dim, 0.0, 0.03, n);
    const double hf = g.h(0) / 3;
    Frame f = random_gas(dim, dim == 2 ? 400 : 300, 0.03, 0.2, {0.1, -0.5, 0.2}, 8);
    for (double& x : f.x) x = (std::floor(x / hf) + 0.5) * hf;
    for (const char* kname : {"gaussian", "lucy"}) {
      // A width whose cutoff is no multiple of the grid: the truncated Gaussian jumps at its
      // cutoff, and a point exactly there would fall on either side by rounding.
      const Kernel k = Kernel::make(kname, 2.05e-3, dim);
      MemoryReader a({f}), b({f});
      CgOptions od, of;
      od.path = CgPath::direct;
      of.path = CgPath::fft;
      const CgResult rd = coarse_grain(a, g, k, od), rf = coarse_grain(b, g, k, of);
      EXPECT_EQ(rf.path, CgPath::fft);
      double scale = 0;
      for (double m : rd.mean.mass_density) scale = std::max(scale, m);
      for (std::size_t q = 0; q < g.points(); ++q) {
        EXPECT_NEAR(rf.mean.mass_density[q], rd.mean.mass_density[q], 1e-10 * scale)
            << kname << dim;
        EXPECT_NEAR(rf.mean.number_density[q] * 1e-6, rd.mean.number_density[q] * 1e-6,
                    1e-10 * scale);
      }
    }
  }
}

TEST(CoarseGrain, FftPathOffGridIsCloseAndConservesMass) {
  // Off the fine grid, cloud-in-cell widens the kernel by (h/3)^2/6 per axis: with w = 2 h the
  // interior fields of a dense random gas agree with the direct path to about 1e-3.
  const Grid g = grid_for(2, 0.0, 0.05, 50);
  Frame f = random_gas(2, 20000, 0.05, 0.2, {0, 0, 0}, 9);
  const Kernel k = Kernel::make("gaussian", 2e-3, 2);
  MemoryReader a({f}), b({f});
  CgOptions od, of;
  od.path = CgPath::direct;
  of.path = CgPath::fft;
  const CgResult rd = coarse_grain(a, g, k, od), rf = coarse_grain(b, g, k, of);
  double worst = 0;
  for (int j = 8; j < 42; ++j)
    for (int i = 8; i < 42; ++i) {
      const std::size_t q = g.index(i, j);
      worst =
          max_counting_nan(worst, std::abs(rf.mean.mass_density[q] / rd.mean.mass_density[q] - 1));
    }
  EXPECT_LT(worst, 5e-3);
  double mf = 0, md = 0;
  for (std::size_t q = 0; q < g.points(); ++q) {
    mf += rf.mean.mass_density[q];
    md += rd.mean.mass_density[q];
  }
  EXPECT_NEAR(mf / md, 1.0, 1e-3);
}

TEST(CoarseGrain, LammpsContactDumpGivesTheColumnsWeight) {
  // A static column from LAMMPS (tests/data/lammps_column/README.md): with its pair forces the
  // coarse-grained sigma_yy equals the weight above, g * integral of rho, away from the floor
  // (the wall contacts are not in LAMMPS's local dump, so the floor region is left out) and the
  // top surface. 5%: three frames of a crystal-like packing.
  const std::string dir = std::string(GRANFLOW_SOURCE_DIR) + "/tests/data/lammps_column/";
  ReaderOptions ro;
  ro.dump_dt_s = 4e-7;
  ro.contacts_path = dir + "contacts.dump";
  ro.contact_columns = "c_ids[1],c_ids[2],c_pl[1],c_pl[2]";
  auto r = open_trajectory(dir + "atoms.dump", ro);
  Grid g = grid_for(2, 0.0, 0.03, 30);
  g.hi[1] = 0.08;
  g.n[1] = 160;
  CgOptions o;
  o.resolve = {false, true, false};
  o.blocks = 3;
  const double w = 1e-3;
  const CgResult c = coarse_grain(*r, g, Kernel::make("gaussian", w, 2), o);
  ASSERT_EQ(c.frames, 3u);
  ASSERT_FALSE(c.mean.stress.empty());
  const double h = c.grid.h(1);
  std::vector<double> weight(c.grid.n[1]);
  double acc = 0;
  for (int j = c.grid.n[1] - 1; j >= 0; --j) {
    acc += c.mean.mass_density[j] * 9.8 * h;
    weight[j] = acc - 0.5 * c.mean.mass_density[j] * 9.8 * h;
  }
  Frame f;
  r->rewind();
  r->next(f);
  double top = 0;
  for (std::size_t i = 0; i < f.size(); ++i) top = std::max(top, f.x[2 * i + 1]);
  int checked = 0;
  for (int j = 0; j < c.grid.n[1]; ++j) {
    const double y = c.grid.coord(1, j);
    if (y < 3 * w || y > top - 5 * w) continue;
    EXPECT_NEAR(c.mean.stress[j * 4 + 3] / weight[j], 1.0, 0.05) << "y = " << y;
    ++checked;
  }
  EXPECT_GT(checked, 50);
  // A wrong column name is reported.
  ro.contact_columns = "c_ids[1],c_ids[2],c_fx,c_fy";
  auto bad = open_trajectory(dir + "atoms.dump", ro);
  EXPECT_THROW(bad->next(f), TrajectoryError);
}

TEST(CoarseGrain, KernelLineIntegralAgainstQuadrature) {
  // psi over a segment against a 200000-point midpoint sum, for random points and segments
  // that cross the cutoff; the midpoint rule's own error (the Gaussian and the bin jump at the
  // cutoff) is below 1e-5 of the peak.
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(-2e-3, 2e-3);
  for (int dim : {2, 3})
    for (const char* kname : {"gaussian", "lucy", "bin"}) {
      const Kernel k = Kernel::make(kname, 1e-3, dim);
      const double peak = k(0.0);
      for (int trial = 0; trial < 50; ++trial) {
        double p[3] = {0, 0, 0}, c[3] = {0, 0, 0}, b[3] = {0, 0, 0};
        for (int a = 0; a < dim; ++a) {
          p[a] = u(rng);
          c[a] = u(rng);
          b[a] = 1.5 * u(rng);
        }
        const int n = 200000;
        double sum = 0;
        for (int i = 0; i < n; ++i) {
          const double s = (i + 0.5) / n;
          double r2 = 0;
          for (int a = 0; a < dim; ++a)
            r2 += (p[a] - (c[a] - s * b[a])) * (p[a] - (c[a] - s * b[a]));
          sum += k(r2);
        }
        EXPECT_NEAR(k.line_integral(p, c, b), sum / n, 1e-5 * peak) << kname << " " << dim << "D";
      }
    }
}

// The polynomial erf (erf_polynomial.hpp) against std::erf over its whole range, sampled at
// 400001 points: the fit errs by 2.8e-14 in double arithmetic (scripts/fit_erf_polynomial.py);
// below 5e-14 with the library's own rounding. Odd, so signs come out right by construction.
TEST(CoarseGrain, PolynomialErfMatchesTheLibrary) {
  namespace ep = erf_polynomial;
  double worst = 0;
  for (int i = -200000; i <= 200000; ++i) {
    const double x = ep::kLast * i / 200000.0;
    worst = max_counting_nan(worst, std::abs(ep::inside(x) - std::erf(x)));
  }
  EXPECT_LT(worst, 5e-14);
  EXPECT_EQ(ep::anywhere(3.0), std::erf(3.0));  // beyond the fit: the library's
  EXPECT_EQ(ep::inside(0.0), 0.0);
  EXPECT_EQ(ep::inside(-1.3), -ep::inside(1.3));
#ifdef GRANFLOW_ERF_AVX2
  // Four differences at a time, lanes in order, against the library's erf.
  double worst4 = 0;
  for (int i = -200000; i <= 200000; i += 4) {
    alignas(32) double x2[4], x1[4], y[4];
    for (int l = 0; l < 4; ++l) {
      x2[l] = ep::kLast * (i + 3 * l) / 200009.0;
      x1[l] = -ep::kLast * (i + 7 * l) / 200029.0;
    }
    _mm256_store_pd(y, ep::difference4(_mm256_load_pd(x2), _mm256_load_pd(x1)));
    for (int l = 0; l < 4; ++l)
      worst4 = max_counting_nan(worst4, std::abs(y[l] - (std::erf(x2[l]) - std::erf(x1[l]))));
  }
  EXPECT_LT(worst4, 1e-13);
#endif
}

// The contact stress as accumulate_contacts deposits it (the 2D Gaussian a box at a time by its
// recurrences, rows in whole vectors of four; the rest point by point within each contact's box)
// against the sum over every grid point of f (x) b line_integral(p, centre, b) (tested against
// quadrature above): within 1e-10 of the largest value, for every kernel, 2D and 3D, branches
// along the axes and oblique, long and short, and a wall contact among them; widths from 4
// grid steps (boxes of 26 x 30 points, long recurrences) to 1/25 of one (boxes the recurrences
// cannot span go point by point; the next test holds one that would lose its values).
TEST(CoarseGrain, ContactDepositMatchesThePointwiseLineIntegral) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int dim : {2, 3})
    for (const char* kname : {"gaussian", "lucy", "bin"})
      for (double width_m : {1e-3, 0.25e-3, 4e-3, 0.1e-3, 0.06e-3, 0.04e-3}) {
        // Below a quarter of a grid step, the 2D Gaussian only (the path with the recurrences):
        // other kernels and 3D would reach few grid points or none.
        if (width_m < 0.25e-3 && (dim == 3 || std::string(kname) != "gaussian")) continue;
        Grid g;
        g.dim = dim;
        g.lo = {0, 0, 0};
        g.hi = {0.02, 0.03, dim == 3 ? 0.01 : 0.0};
        g.n = {20, 30, dim == 3 ? 10 : 1};
        const Kernel k = Kernel::make(kname, width_m, dim);
        Frame f;
        f.dim = dim;
        f.has_contacts = true;
        for (int q = 0; q < 40; ++q) {
          for (int a = 0; a < dim; ++a) {
            f.contact_centre.push_back(0.5 * (g.lo[a] + g.hi[a]) +
                                       0.4 * (g.hi[a] - g.lo[a]) * u(rng));
            // Along an axis (q % 4 == 0: along x; 1: along y), else oblique; 0.2-3 mm long.
            const bool zero = (q % 4 == 0 && a != 0) || (q % 4 == 1 && a != 1);
            f.contact_branch.push_back(zero ? 0.0 : (q % 3 == 0 ? 2e-3 : 0.2e-3) * u(rng));
            f.contact_force.push_back(u(rng));
          }
          f.contact_wall.push_back(q == 7 ? 1 : 0);
        }
        RawFields got;
        accumulate_contacts(f, g, k, got);
        const std::size_t dd = static_cast<std::size_t>(dim * dim);
        std::vector<double> want(g.points() * dd, 0.0);
        for (std::size_t q = 0; q < f.contacts(); ++q) {
          const double* c = &f.contact_centre[q * dim];
          const double* b = &f.contact_branch[q * dim];
          const double* fo = &f.contact_force[q * dim];
          for (int kz = 0; kz < g.n[2]; ++kz)
            for (int jy = 0; jy < g.n[1]; ++jy)
              for (int ix = 0; ix < g.n[0]; ++ix) {
                const double p[3] = {g.coord(0, ix), g.coord(1, jy), dim == 3 ? g.coord(2, kz) : 0};
                const double psi = k.line_integral(p, c, b);
                for (int a = 0; a < dim; ++a)
                  for (int bb = 0; bb < dim; ++bb)
                    want[g.index(ix, jy, kz) * dd + static_cast<std::size_t>(a * dim + bb)] +=
                        fo[a] * b[bb] * psi;
              }
        }
        ASSERT_EQ(got.contact.size(), want.size());
        double largest = 0, worst = 0;
        for (std::size_t i = 0; i < want.size(); ++i) {
          largest = std::max(largest, std::abs(want[i]));
          const double d = std::abs(got.contact[i] - want[i]);
          worst = max_counting_nan(worst, d);
        }
        ASSERT_GT(largest, 0) << kname << " " << dim << "D, w = " << width_m;
        EXPECT_LT(worst, 1e-10 * largest)
            << kname << " " << dim << "D, w = " << width_m << " m: " << worst << " of " << largest;
      }
}

// A box many kernel widths across (a branch 8 mm long from grid point (5, 6) to (13, 5) of a
// 1 mm grid): its first corner lies 0.99 mm from the branch's line. With w = 0.039 mm the
// recurrences' factors reach exp(+-640), near the doubles' range, and the box still goes by
// them; with w = 0.02 mm (50 w from the line, exp(-t^2 / 2w^2) = exp(-1230) there, below the
// smallest double) they cannot, and a box built from that corner would lose the branch's ends
// (NaN). Both must match the point-by-point integral, within 1e-10 of the largest value.
TEST(CoarseGrain, ContactBoxesManyWidthsAcrossMatchThePointwiseIntegral) {
  for (double width_m : {0.039e-3, 0.02e-3}) {
    Grid g;
    g.dim = 2;
    g.lo = {0, 0, 0};
    g.hi = {0.02, 0.03, 0};
    g.n = {20, 30, 1};
    const Kernel k = Kernel::make("gaussian", width_m, 2);
    Frame f;
    f.dim = 2;
    f.has_contacts = true;
    f.contact_centre = {g.coord(0, 5), g.coord(1, 6)};
    f.contact_branch = {g.coord(0, 5) - g.coord(0, 13), g.coord(1, 6) - g.coord(1, 5)};
    f.contact_force = {0.3, -0.7};
    f.contact_wall = {0};
    RawFields got;
    accumulate_contacts(f, g, k, got);
    double largest = 0, worst = 0;
    for (int jy = 0; jy < g.n[1]; ++jy)
      for (int ix = 0; ix < g.n[0]; ++ix) {
        const double p[3] = {g.coord(0, ix), g.coord(1, jy), 0};
        const double psi = k.line_integral(p, f.contact_centre.data(), f.contact_branch.data());
        for (int a = 0; a < 2; ++a)
          for (int bb = 0; bb < 2; ++bb) {
            const double want = f.contact_force[a] * f.contact_branch[bb] * psi;
            largest = std::max(largest, std::abs(want));
            const double d = std::abs(got.contact[g.index(ix, jy, 0) * 4 + a * 2 + bb] - want);
            worst = max_counting_nan(worst, d);
          }
      }
    ASSERT_GT(largest, 0) << "w = " << width_m;
    EXPECT_LT(worst, 1e-10 * largest) << "w = " << width_m << ": " << worst << " of " << largest;
  }
}

// Each form of the 2D Gaussian's boxes this CPU runs (scalar, AVX2, AVX-512; accumulate_contacts
// takes the widest), contact by contact against the point-by-point integral: within 1e-10 of the
// contact's largest value, for oblique and axis-aligned branches 0.2-2 mm long, widths from 4
// grid steps to 0.039 of one (rows of 1 to 30 points: every padding of a row's last vector).
TEST(CoarseGrain, EveryPlanarContactPathMatchesThePointwiseIntegral) {
  using detail::PlanarContactPath;
  Grid g;
  g.dim = 2;
  g.lo = {0, 0, 0};
  g.hi = {0.02, 0.03, 0};
  g.n = {20, 30, 1};
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> u(-1, 1);
  const PlanarContactPath widest = detail::widest_planar_contact_path();
  for (PlanarContactPath path :
       {PlanarContactPath::scalar, PlanarContactPath::avx2, PlanarContactPath::avx512}) {
    if (path > widest) continue;  // this CPU or build cannot run it
    for (double width_m : {1e-3, 0.25e-3, 4e-3, 0.039e-3}) {
      const Kernel k = Kernel::make("gaussian", width_m, 2);
      int deposited = 0;
      double largest = 0, worst = 0;  // over the contacts deposited
      for (int q = 0; q < 60; ++q) {
        const double ctr[2] = {0.01 + 0.008 * u(rng), 0.015 + 0.012 * u(rng)};
        const double length = (q % 3 == 0 ? 2e-3 : 0.2e-3) * (0.5 + 0.5 * std::abs(u(rng)));
        const double angle = q % 4 == 0 ? 0.0 : q % 4 == 1 ? M_PI / 2 : M_PI * u(rng);
        const double b[2] = {length * std::cos(angle), length * std::sin(angle)};
        const double fo[2] = {u(rng), u(rng)};
        int lo[2], hi[2];
        for (int a = 0; a < 2; ++a) {
          lo[a] = std::max(0, static_cast<int>(std::ceil(
                                  (std::min(ctr[a], ctr[a] - b[a]) - k.cutoff_m) / g.h(a) - 0.5)));
          hi[a] = std::min(g.n[a] - 1,
                           static_cast<int>(std::floor(
                               (std::max(ctr[a], ctr[a] - b[a]) + k.cutoff_m) / g.h(a) - 0.5)));
        }
        if (lo[0] > hi[0] || lo[1] > hi[1]) continue;
        std::vector<double> got(g.points() * 4, 0.0), scratch;
        if (!detail::planar_gaussian_contact(path, g, k, ctr, fo, b, lo[0], hi[0], lo[1], hi[1],
                                             got.data(), scratch))
          continue;
        ++deposited;
        for (int jy = 0; jy < g.n[1]; ++jy)
          for (int ix = 0; ix < g.n[0]; ++ix) {
            const double p[3] = {g.coord(0, ix), g.coord(1, jy), 0};
            const double psi = k.line_integral(p, ctr, b);
            for (int a = 0; a < 2; ++a)
              for (int bb = 0; bb < 2; ++bb) {
                const double want = fo[a] * b[bb] * psi;
                largest = std::max(largest, std::abs(want));
                const double d = std::abs(got[g.index(ix, jy, 0) * 4 + a * 2 + bb] - want);
                worst = max_counting_nan(worst, d);
              }
          }
      }
      EXPECT_LT(worst, 1e-10 * largest)
          << detail::name(path) << ", w = " << width_m << " m: " << worst << " of " << largest;
      // Every width takes the path for some contacts (the narrowest falls back for many).
      EXPECT_GT(deposited, 5) << detail::name(path) << ", w = " << width_m << " m";
    }
  }
}

TEST(CoarseGrain, ExitSamplerAgainstHandCounts) {
  // 20 grains in the exit band with v_x = +-a, v_y = -u +- b: mean downward speed u, unbiased
  // variances a^2 N/(N-1) and b^2 N/(N-1); 10 more in the column above; 5 outside the exit.
  const double D = 0.02, band = 4e-3, R = 1e-3, u = 1.5, a = 0.3, b = 0.2;
  Frame f;
  f.dim = 2;
  auto add = [&](double x, double y, double vx, double vy) {
    f.x.insert(f.x.end(), {x, y});
    f.v.insert(f.v.end(), {vx, vy});
    f.radius.push_back(R);
    f.mass.push_back(1e-5);
    f.id.push_back(static_cast<std::int64_t>(f.id.size()));
  };
  for (int k = 0; k < 20; ++k)
    add(0.03 - 0.009 + 0.0009 * k, 0.5e-3 + 0.15e-3 * k, k % 2 ? a : -a, -u + (k % 2 ? b : -b));
  for (int k = 0; k < 10; ++k) add(0.03, 0.01 + 0.003 * k, 0.0, -3.0);
  for (int k = 0; k < 5; ++k) add(0.005, 1e-3, 0.0, -3.0);  // beside the exit, on the plate
  ExitRegion r;
  r.x_centre_m = 0.03;
  r.exit_width_m = D;
  r.band_height_m = band;
  const auto s = sample_exit(f, r);
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->band_grains, 20u);
  EXPECT_EQ(s->column_grains, 30u);
  EXPECT_NEAR(s->n_per_m2, 20 / (D * band), 1e-6);
  EXPECT_NEAR(s->u_m_s, u, 1e-12);
  EXPECT_NEAR(s->sigma_m_s, std::sqrt(20.0 / 19.0 * 0.5 * (a * a + b * b)), 1e-12);
  EXPECT_NEAR(s->direct_flux_per_s, 20 * u / band, 1e-9);
  EXPECT_NEAR(s->pile_height_m, 30 * M_PI * R * R / (0.82 * D), 1e-15);
  // Too few grains in the band: no sample; 3D or a bad region: an error naming it.
  r.band_height_m = 0.4e-3;
  EXPECT_FALSE(sample_exit(f, r).has_value());
  r.band_height_m = band;
  r.exit_width_m = 0;
  EXPECT_THROW(sample_exit(f, r), TrajectoryError);
  f.dim = 3;
  r.exit_width_m = D;
  EXPECT_THROW(sample_exit(f, r), TrajectoryError);
}

// Over a tube's orifice (3D) the band and column are cylinders about the axis: 16 grains in the
// band with v_x = +-a, v_z = +-c, v_y = -u +- b (unbiased variances a^2, b^2, c^2 times N/(N-1),
// averaged over the three components); 6 above them in the column; 8 on the plate outside the
// orifice's disc but inside its bounding square, which count for nothing.
TEST(CoarseGrain, ExitSamplerOverATubesOrificeAgainstHandCounts) {
  const double W = 7e-3, D = 4e-3, band = 1.1e-3, R = 0.275e-3, u = 2.0, a = 0.3, b = 0.2, c = 0.5;
  Frame f;
  f.dim = 3;
  auto add = [&](double x, double y, double z, double vx, double vy, double vz) {
    f.x.insert(f.x.end(), {x, y, z});
    f.v.insert(f.v.end(), {vx, vy, vz});
    f.radius.push_back(R);
    f.mass.push_back(1e-7);
    f.id.push_back(static_cast<std::int64_t>(f.id.size()));
  };
  for (int k = 0; k < 16; ++k) {
    const double phi = 2 * M_PI * k / 16, rho = 1.5e-3 * (k % 4 + 1) / 4;
    add(W / 2 + rho * std::cos(phi), 0.1e-3 + 0.05e-3 * k, W / 2 + rho * std::sin(phi),
        k % 2 ? a : -a, -u + (k / 2 % 2 ? b : -b), k / 4 % 2 ? c : -c);
  }
  for (int k = 0; k < 6; ++k) add(W / 2, 3e-3 + 1e-3 * k, W / 2, 0.0, -3.0, 0.0);
  for (int k = 0; k < 8; ++k) {  // at radius 2.3 mm > D/2, in the square |dx|, |dz| < D/2
    const double phi = M_PI / 4 + M_PI / 2 * (k % 4);
    add(W / 2 + 2.3e-3 * std::cos(phi), 0.3e-3, W / 2 + 2.3e-3 * std::sin(phi), 0, -1, 0);
  }
  ExitRegion r = exit_region(tube_record(W, D));
  r.band_height_m = band;
  const auto s = sample_exit(f, r);
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->band_grains, 16u);
  EXPECT_EQ(s->column_grains, 22u);
  const double area = M_PI * D * D / 4;
  EXPECT_NEAR(s->n_per_m2, 16 / (area * band), 1e-6 * 16 / (area * band));
  EXPECT_NEAR(s->u_m_s, u, 1e-12);
  EXPECT_NEAR(s->sigma_m_s, std::sqrt(16.0 / 15.0 * (a * a + b * b + c * c) / 3), 1e-12);
  EXPECT_NEAR(s->direct_flux_per_s, 16 * u / band, 1e-9);
  EXPECT_NEAR(s->pile_height_m, 22 * 4.0 / 3.0 * M_PI * R * R * R / (0.637 * area), 1e-15);
}

// The standard errors come from blocks of consecutive frames: SE = std(block values) / sqrt(B)
// with the sample standard deviation. One grain at rest in position, its velocity changing from
// frame to frame: each block's velocity field is the mean of its frames' velocities (the kernel
// weight is the same), its mass density the same in every block (SE exactly zero).
TEST(CoarseGrain, BlockStandardErrorsAreTheSpreadOfTheBlockMeans) {
  const std::vector<double> vx = {0.1, 0.3, -0.2, 0.4, 1.0, 0.0, 0.5, 0.7};  // m/s, per frame
  std::vector<Frame> frames;
  for (std::size_t k = 0; k < vx.size(); ++k) {
    Frame f;
    f.dim = 2;
    f.time_s = 0.01 * static_cast<double>(k);
    f.x = {0.005, 0.005};
    f.v = {vx[k], 0.0};
    f.radius = {5e-4};
    f.mass = {1e-6};
    f.id = {0};
    frames.push_back(f);
  }
  MemoryReader r(frames);
  CgOptions o;
  o.blocks = 4;  // two frames each
  const CgResult res =
      coarse_grain(r, grid_for(2, 0.0, 0.01, 10), Kernel::make("gaussian", 1e-3, 2), o);
  ASSERT_EQ(res.blocks, 4u);
  std::vector<double> means;
  for (std::size_t b = 0; b < 4; ++b) means.push_back(0.5 * (vx[2 * b] + vx[2 * b + 1]));
  double mean = 0, var = 0;
  for (double m : means) mean += m / 4;
  for (double m : means) var += (m - mean) * (m - mean) / 3;
  const double expected = std::sqrt(var / 4);
  std::size_t checked = 0;
  for (std::size_t q = 0; q < res.grid.points(); ++q) {
    if (!(res.mean.mass_density[q] > 1e-3 * res.mean.mass_density[55])) continue;
    ++checked;
    EXPECT_NEAR(res.mean.velocity[2 * q], mean, 1e-12);
    EXPECT_NEAR(res.stderr_.velocity[2 * q], expected, 1e-12);
    EXPECT_EQ(res.stderr_.mass_density[q], 0.0);
  }
  EXPECT_GT(checked, 20u);
}

// The raw-field table (coarsegrain/raw_fields.hpp) sizes every field and drives the reduction
// over unresolved axes: each row, the contact rows too, becomes its mean over the merged points,
// computed here by hand; a row the frames did not fill stays empty.
TEST(CoarseGrain, ReducingAnAxisAveragesEveryRawFieldOverIt) {
  Grid g;
  g.dim = 2;
  g.n = {4, 3, 1};
  g.hi = {0.04, 0.03, 0};
  RawFields r;
  r.resize(g.points(), g.dim);
  for (const auto& f : kRawFields) {
    const auto& v = r.*f.member;
    EXPECT_EQ(v.size(), f.source == RawSource::particle
                            ? g.points() * static_cast<std::size_t>(components(f.rank, g.dim))
                            : 0u)
        << f.name;
  }
  EXPECT_EQ(particle_components(2), 3 + 2 + 4);
  EXPECT_EQ(particle_components(3), 3 + 3 + 9);
  r.contact.assign(g.points() * 4, 0.0);  // as accumulate_contacts leaves it; boundary unfilled
  double seed = 0.25;
  for (const auto& f : kRawFields)
    for (double& x : r.*f.member) x = (seed += 1.125);
  Grid out;
  const RawFields o = reduce(r, g, {false, true, false}, out);
  ASSERT_EQ(out.n[0], 1);
  ASSERT_EQ(out.n[1], 3);
  for (const auto& f : kRawFields) {
    const auto& from = r.*f.member;
    const auto& to = o.*f.member;
    if (from.empty()) {
      EXPECT_TRUE(to.empty()) << f.name;
      continue;
    }
    const auto n = static_cast<std::size_t>(components(f.rank, g.dim));
    ASSERT_EQ(to.size(), 3 * n) << f.name;
    for (int j = 0; j < 3; ++j)
      for (std::size_t c = 0; c < n; ++c) {
        double mean = 0;
        for (int i = 0; i < 4; ++i) mean += from[g.index(i, j) * n + c] / 4;
        EXPECT_NEAR(to[static_cast<std::size_t>(j) * n + c], mean, 1e-12 * std::abs(mean))
            << f.name << " row " << j << " component " << c;
      }
  }
}

// Over a tube's orifice (3D) the pile top is the first disc-shaped bin, of the orifice's
// diameter, whose volume fraction falls below half of random close packing: a simple cubic
// packing (volume fraction pi/6 = 0.52) 5.5 mm deep over the orifice, a few falling grains above
// it, and a taller packing beside the orifice that does not count.
TEST(CoarseGrain, TheDensePileTopOverATubesOrifice) {
  constexpr double R = 0.275e-3, W = 7e-3, D = 3e-3, top = 5.5e-3;
  Frame f;
  f.dim = 3;
  auto add = [&](double x, double y, double z) {
    f.x.insert(f.x.end(), {x, y, z});
    f.v.insert(f.v.end(), {0.0, 0.0, 0.0});
    f.radius.push_back(R);
    f.mass.push_back(1e-7);
    f.id.push_back(static_cast<std::int64_t>(f.id.size()));
  };
  for (double y = R; y < 10e-3; y += 2 * R)
    for (double x = R; x < W; x += 2 * R)
      for (double z = R; z < W; z += 2 * R) {
        const double rho = std::hypot(x - W / 2, z - W / 2);
        if (rho < W / 2 - R && (rho >= D / 2 || y < top)) add(x, y, z);
      }
  for (int k = 0; k < 4; ++k) add(W / 2, 7e-3 + 0.5e-3 * k, W / 2);  // falling onto the pile
  ExitRegion r = exit_region(tube_record(W, D));
  ASSERT_TRUE(r.tube);
  EXPECT_DOUBLE_EQ(r.z_centre_m, W / 2);
  r.band_height_m = 4 * R;
  const double h = dense_pile_top(f, r, 0.03);
  EXPECT_GE(h, top - r.band_height_m);
  EXPECT_LE(h, top + r.band_height_m);
  // A 3D slot has no such region.
  r.tube = false;
  EXPECT_THROW(dense_pile_top(f, r, 0.03), TrajectoryError);
}

// A full column over an orifice stands on the grains leaving through it: in its lowest two bins
// (2.2 mm, within the exit width) only every fourth grain of the packing remains (volume fraction
// 0.13, below half of random close packing), and the top is still the packing's; raised above the
// exit width, the same sparse layer is a gap under grains that no longer stand on the exit.
TEST(CoarseGrain, TheDensePileTopStandsOnTheGrainsLeavingTheOrifice) {
  constexpr double R = 0.275e-3, W = 7e-3, D = 3e-3, top = 5.5e-3;
  auto column = [&](double sparse_from, double sparse_to) {
    Frame f;
    f.dim = 3;
    std::size_t kept = 0;
    for (double y = R; y < top; y += 2 * R)
      for (double x = R; x < W; x += 2 * R)
        for (double z = R; z < W; z += 2 * R) {
          if (std::hypot(x - W / 2, z - W / 2) >= W / 2 - R) continue;
          if (y >= sparse_from && y < sparse_to && kept++ % 4 != 0) continue;
          f.x.insert(f.x.end(), {x, y, z});
          f.v.insert(f.v.end(), {0.0, 0.0, 0.0});
          f.radius.push_back(R);
          f.mass.push_back(1e-7);
          f.id.push_back(static_cast<std::int64_t>(f.id.size()));
        }
    return f;
  };
  ExitRegion r = exit_region(tube_record(W, D));
  r.band_height_m = 4 * R;
  const double h = dense_pile_top(column(0.0, 2 * r.band_height_m), r, 0.03);
  EXPECT_GE(h, top - r.band_height_m);
  EXPECT_LE(h, top + r.band_height_m);
  EXPECT_EQ(dense_pile_top(column(0.0, top), r, 0.03), 0.0);  // sparse throughout: no pile
  // Sparse from 3.3 mm up: the packing beneath is a pile 3.3 mm tall. Sparse up to 3.3 mm, more
  // than the 3 mm exit width: the packing above does not stand on the exit.
  EXPECT_NEAR(dense_pile_top(column(3 * r.band_height_m, top), r, 0.03), 3 * r.band_height_m,
              1e-12);
  EXPECT_EQ(dense_pile_top(column(0.0, 3 * r.band_height_m), r, 0.03), 0.0);
}
