// granflow bench: engine throughput in particle-steps per second, measured side by side for one
// and for all threads, on (a) a dense packing of about 3000 grains settled in the closed paper
// channel (by default the poured pile data/bench/dense_poured_3000.csv, copied beside the
// executable at build time; `--packing lattice` for a hexagonal lattice), (b) the paper's
// dilute inflow scene, (c) hexagonal packings of 10^3 ... 10^6 grains in a wide closed box, so
// cost versus N is visible, all with the paper's contact law and stiffness; (d) the experiment's
// closed tube full of beads (3D, apps/bench_tube.hpp, its scene's softened law).
#include <omp.h>
#include <unistd.h>

#include <array>
#include <boost/program_options.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <stdexcept>
#include <string>

#include "apps/app_util.hpp"
#include "apps/bench_busy_core.hpp"
#include "apps/bench_lattice.hpp"
#include "apps/bench_parts.hpp"
#include "apps/bench_sim.hpp"
#include "apps/bench_tube.hpp"
#include "apps/cpu_clock.hpp"
#include "apps/packing_csv.hpp"
#include "apps/subcommands.hpp"
#include "coarsegrain/fields.hpp"
#include "coarsegrain/planar_contact.hpp"
#include "dem/channel.hpp"
#include "dem/h5md_writer.hpp"
#include "dem/inflow.hpp"
#include "dem/law_registry.hpp"
#include "dem/run_driver.hpp"
#include "dem/scene.hpp"
#include "dem/simulation.hpp"
#include "io/cpu_features.hpp"

namespace po = boost::program_options;

namespace granflow::app {

namespace {

using PaperSim = Simulation<2, KuwabaraKonoNormal, ViscousCoulombTangential>;

// The default scene (the paper's, data/scenes/huang2006.ini, whose defaults the key table
// holds): its law (from the law registry), grains, gravity, channel and its auto dt,
// t_c(2.42 m/s)/50.
struct Paper {
  Scene scene = scene_from_text("", {});
  double dt = 0;
  GrainSpec grain = grain_spec(scene);
  Paper() { dt = check_time_step(scene).dt_s; }
  // Steps between insertion passes: the scene's boundary interval.
  std::int64_t inflow_pass_steps() const {
    return static_cast<std::int64_t>(scene.boundary_interval_s / dt);
  }
  // The closed channel (exit_m = 0) or one with an exit.
  Channel<2> channel(double exit_m = 0) const {
    return build_channel<2>(scene.width_m, scene.height_m, exit_m, 0.0);
  }
  PaperSim make(const Channel<2>& ch) const { return bench_sim<2>(scene, ch.walls, "bench"); }
};

// The default scene's insertion: 3000 grains/s at v0 = 0, at random in the 20 mm band under
// the lid, with the scene's seed (fixed-N mode off: the pour fills a closed channel).
Inflow<2> paper_inflow(const Paper& paper) {
  const Scene& s = paper.scene;
  Inflow<2>::Config ic;
  ic.rate_per_s = s.inflow_rate_per_s;
  ic.band_lo = Vec<2>(0, s.height_m - s.band_height_m);
  ic.band_hi = Vec<2>(s.width_m, s.height_m);
  ic.max_attempts = s.max_attempts;
  return Inflow<2>(ic, paper.grain, s.seed);
}

// Hexagonal packing of n grains resting in a closed box of width w (rows touching, 1e-7 m gaps).
void fill_hex(PaperSim& sim, const Paper& paper, std::size_t n, double w) {
  const double r = paper.scene.radius_m, dx = 2 * r + 1e-7, dy = std::sqrt(3.0) * r + 1e-7;
  const auto per_row = static_cast<std::size_t>((w - 2 * r) / dx);
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t row = k / per_row, col = k % per_row;
    const double x = r + 1e-7 + col * dx + (row % 2 ? 0.5 * dx : 0.0);
    const double y = r + 1e-7 + row * dy;
    sim.add_particle(Vec<2>(x, y), Vec<2>::Zero(), r, paper.grain.mass(r), paper.grain.inertia(r),
                     static_cast<std::int64_t>(k));
  }
}

struct Timing {
  double particle_steps_per_s;
  double steps;
  double particle_steps = 0, seconds = 0;  // of this round
};

template <class Sim>
Timing time_steps(Sim& sim, std::int64_t steps) {
  const auto t0 = std::chrono::steady_clock::now();
  // Chunks of 100 steps, as a run between its observer passes: without insertions or removals
  // the particle count is fixed within a chunk.
  constexpr std::int64_t kChunk = 100;
  double ps = 0;
  for (std::int64_t k = 0; k < steps; k += kChunk) {
    const std::int64_t m = std::min(kChunk, steps - k);
    sim.advance(m);
    ps += static_cast<double>(m) * static_cast<double>(sim.particles().size());
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return {ps / s, static_cast<double>(steps), ps, s};
}

void report(const char* name, std::size_t n, const Timing& one, const Timing& all, int threads) {
  if (threads == 1) {
    std::printf("%-22s N = %8zu   1 thread: %6.3g particle-steps/s (%5.1f ns each)\n", name, n,
                one.particle_steps_per_s, 1e9 / one.particle_steps_per_s);
    std::fflush(stdout);
    return;
  }
  std::printf(
      "%-22s N = %8zu   1 thread: %6.3g particle-steps/s (%5.1f ns each)   %d threads: "
      "%6.3g /s (%5.1f ns), speed-up %.2f\n",
      name, n, one.particle_steps_per_s, 1e9 / one.particle_steps_per_s, threads,
      all.particle_steps_per_s, 1e9 / all.particle_steps_per_s,
      all.particle_steps_per_s / one.particle_steps_per_s);
  std::fflush(stdout);
}

PaperSim dense_packing(const Paper& paper) {
  PaperSim sim = paper.make(paper.channel());
  fill_hex(sim, paper, 3000, paper.scene.width_m);
  sim.prime();
  for (int k = 0; k < 20000; ++k) sim.step();  // let the lattice take its weight
  return sim;
}

// A packing poured the paper's way (3000 grains/s at v0 = 0 from a 20 mm band under the lid,
// the default scene's insertion) into the closed channel for 1 s, then left to settle for
// 0.6 s more: a random pile, unlike the lattice, whose contacts hold still while it is timed.
// Written as CSV (x, y, vx, vy, w; SI units; 17 digits) for --packing.
int pour_packing(const Paper& paper, const std::string& path) {
  PaperSim sim = paper.make(paper.channel());
  Inflow<2> inflow = paper_inflow(paper);
  double e = 0;
  sim.prime();
  const std::int64_t pass_every = paper.inflow_pass_steps();
  const auto chunk = static_cast<std::int64_t>(0.1 / paper.dt);
  while (sim.time() < 1.6) {
    if (sim.time() < 1.0) {
      for (std::int64_t k = 0; k < chunk && sim.time() < 1.0; k += pass_every) {
        sim.advance(pass_every);
        inflow.pass(sim, sim.time(), 0, e, Vec<2>::Zero());
      }
    } else {
      sim.advance(chunk);
    }
    const ContactStats c = sim.contact_stats();
    std::printf("t = %.2f s: %zu grains, kinetic energy %.3g J, %.2f contacts per grain\n",
                sim.time(), sim.particles().size(), sim.kinetic_energy(),
                c.mean_contacts_per_particle);
    std::fflush(stdout);
  }
  std::ofstream o(path);
  o.precision(17);
  o << "x_m,y_m,vx_m_s,vy_m_s,w_rad_s\n";
  const auto& p = sim.particles();
  for (std::size_t i = 0; i < p.size(); ++i)
    o << p.x[i].x() << "," << p.x[i].y() << "," << p.v[i].x() << "," << p.v[i].y() << "," << p.w[i]
      << "\n";
  if (!o) {
    std::cerr << "granflow bench: cannot write " << path << "\n";
    return 1;
  }
  std::printf("wrote %zu grains to %s\n", p.size(), path.c_str());
  return 0;
}

// The rows (x, y, vx, vy, w) of pour_packing's CSV; throws naming the file or the bad line.
using PackingRow = std::array<double, 5>;
std::vector<PackingRow> read_packing(const std::string& path) {
  return read_packing_rows<5>(path, "x,y,vx,vy,w", "make one with --pour");
}

// Paper grains at those positions and velocities in the closed paper channel.
PaperSim packing_sim(const Paper& paper, const std::vector<PackingRow>& rows) {
  PaperSim sim = paper.make(paper.channel());
  const double r = paper.grain.radius_min_m;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const PackingRow& c = rows[k];
    sim.add_particle(Vec<2>(c[0], c[1]), Vec<2>(c[2], c[3]), r, paper.grain.mass(r),
                     paper.grain.inertia(r), static_cast<std::int64_t>(k));
    sim.particles().w.back() = c[4];
  }
  sim.prime();
  return sim;
}

void write_lammps_data(const PaperSim& sim, const std::string& path) {
  std::ofstream o(path);
  o.precision(17);
  const auto& p = sim.particles();
  o << "granflow dense packing (3000 grains, closed paper channel)\n\n"
    << p.size() << " atoms\n1 atom types\n\n"
    << "0 0.06 xlo xhi\n-0.001 0.301 ylo yhi\n-0.001 0.001 zlo zhi\n\nAtoms # sphere\n\n";
  for (std::size_t i = 0; i < p.size(); ++i)
    o << i + 1 << " 1 " << 2 * p.radius[i] << " "
      << 1.0 / p.inv_mass[i] / (4.0 / 3.0 * M_PI * std::pow(p.radius[i], 3)) << " " << p.x[i].x()
      << " " << p.x[i].y() << " 0\n";
  o << "\nVelocities\n\n";
  for (std::size_t i = 0; i < p.size(); ++i)
    o << i + 1 << " " << p.v[i].x() << " " << p.v[i].y() << " 0 0 0 " << p.w[i] << "\n";
}

// Coarse-graining throughput on the paper's grid (1 mm spacing over the 60 x 300 mm channel,
// Gaussian w = 1 mm): particle-frames per second on the direct and FFT paths, and how the cost
// grows with particles, grid points and width. Frames are random grains in the channel (the cost
// does not depend on where they are, only on how many grid points each one reaches).
namespace fs = std::filesystem;

// The experiment's scene (data/scenes/experiment3d.ini, copied beside the executable), or
// nullopt after saying why it cannot be read, for `user`.
std::optional<Scene> experiment_scene(const char* user) {
  try {
    return load_scene(path_beside_executable("experiment3d.ini"), {});
  } catch (const std::exception& e) {
    std::cerr << "granflow bench: the scene of " << user << ": " << e.what() << "\n";
    return std::nullopt;
  }
}

int bench_cg() {
  using namespace granflow::cg;
  class Frames : public TrajectoryReader {
   public:
    // contacts: pairs per frame, each of a grain with a neighbour at 2R in a random direction
    // (a dense pile has about two per grain), so the contact stress has its real work.
    Frames(std::size_t n, std::size_t frames, std::size_t contacts = 0)
        : n_(n), count_(frames), contacts_(contacts) {}
    bool next(Frame& f) override {
      if (k_ >= count_) return false;
      SplitMix64 rng(k_ + 1);
      f = Frame{};
      f.time_s = 0.01 * static_cast<double>(k_++);
      for (std::size_t i = 0; i < n_; ++i) {
        f.x.push_back(rng.uniform(0, 0.06));
        f.x.push_back(rng.uniform(0, 0.3));
        f.v.push_back(rng.uniform(-1, 1));
        f.v.push_back(rng.uniform(-3, 0));
        f.radius.push_back(1e-3);
        f.mass.push_back(1.6085e-5);
        f.id.push_back(static_cast<std::int64_t>(i));
      }
      f.has_contacts = contacts_ > 0;
      for (std::size_t c = 0; c < contacts_; ++c) {
        const std::size_t i = c % n_;
        const double angle = rng.uniform(0, 6.283185307179586);
        f.contact_branch.push_back(2e-3 * std::cos(angle));
        f.contact_branch.push_back(2e-3 * std::sin(angle));
        f.contact_centre.push_back(f.x[2 * i]);
        f.contact_centre.push_back(f.x[2 * i + 1]);
        f.contact_force.push_back(rng.uniform(-1e-3, 1e-3));
        f.contact_force.push_back(rng.uniform(-1e-3, 1e-3));
        f.contact_wall.push_back(0);
      }
      return true;
    }
    std::vector<double> frame_times() override {
      std::vector<double> t;
      for (std::size_t k = 0; k < count_; ++k) t.push_back(0.01 * static_cast<double>(k));
      return t;
    }
    void rewind() override { k_ = 0; }

   private:
    std::size_t n_, count_, contacts_, k_ = 0;
  };
  auto grid = [](double h) {
    Grid g;
    g.dim = 2;
    g.lo = {0, 0, 0};
    g.hi = {0.06, 0.3, 0};
    g.n = {static_cast<int>(std::lround(0.06 / h)), static_cast<int>(std::lround(0.3 / h)), 1};
    return g;
  };
  std::printf("granflow bench cg: 2D, channel 60 x 300 mm, 100 frames per window unless said\n");
  std::printf("%10s %9s %9s %11s %16s %16s\n", "particles", "h [mm]", "w [mm]", "points",
              "direct [p-fr/s]", "fft [p-fr/s]");
  auto one = [&](std::size_t n, double h, double w, std::size_t contacts = 0, bool print = true,
                 std::size_t window = 100) {
    const Grid g = grid(h);
    const Kernel k = Kernel::make("gaussian", w, 2);
    double rate[2];
    const cg::CgPath paths[2] = {cg::CgPath::direct, cg::CgPath::fft};
    for (int p = 0; p < 2; ++p) {
      Frames frames(n, window, contacts);
      CgOptions o;
      o.path = paths[p];
      // Frame generation is timed apart and subtracted.
      const auto g0 = std::chrono::steady_clock::now();
      Frame f;
      while (frames.next(f)) {
      }
      const double gen =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - g0).count();
      frames.rewind();
      const auto t0 = std::chrono::steady_clock::now();
      coarse_grain(frames, g, k, o);
      const double s =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() - gen;
      rate[p] = static_cast<double>(n * window) / std::max(s, 1e-9);
    }
    std::string note;
    if (contacts) note += "  with " + std::to_string(contacts) + " contacts per frame";
    if (window != 100) note += "  " + std::to_string(window) + " frames in the window";
    if (print)
      std::printf("%10zu %9.2f %9.2f %11zu %16.3g %16.3g%s\n", n, h * 1e3, w * 1e3,
                  grid(h).points(), rate[0], rate[1], note.c_str());
    return rate[0];
  };
  // One untimed window first, so the first row does not carry the process's first allocations.
  one(1000, 1e-3, 1e-3, 0, false);
  const double plain = one(1000, 1e-3, 1e-3);  // the paper's grid
  // A whole 15 s run's frames (100 frames/s) in one window: what a window costs once, whatever
  // its frames (the grids' memory, ten blocks' derived fields and moments), spread over them.
  one(1000, 1e-3, 1e-3, 0, true, 1500);
  one(10000, 1e-3, 1e-3);
  one(1000, 0.5e-3, 1e-3);
  one(1000, 1e-3, 2e-3);
  one(1000, 1e-3, 4e-3);
  // The contact stress beside the fields of the grains alone (issue 17: within 3x of them):
  // the two alternating, best of three each, as one shared core's load drifts.
  double stress = one(1000, 1e-3, 1e-3, 2000), alone = plain;
  for (int round = 0; round < 2; ++round) {
    alone = std::max(alone, one(1000, 1e-3, 1e-3));
    stress = std::max(stress, one(1000, 1e-3, 1e-3, 2000));
  }
  std::printf(
      "contact stress (2 contacts per grain, line integrals along the branches): the "
      "direct path %.2fx the cost of the grains' fields alone (best of 3 each)\n",
      alone / stress);
  // The two deposits alone, on the same frames held in memory (no window, reader or derived
  // fields): what each costs per grain and per contact, the kernels' own share of the rows.
  {
    const Grid g = grid(1e-3);
    const Kernel k = Kernel::make("gaussian", 1e-3, 2);
    std::vector<Frame> held(100);
    Frames source(1000, held.size(), 2000);
    for (Frame& f : held) source.next(f);
    RawFields sums;
    sums.resize(g.points(), 2);
    double grains_s = 1e30, contacts_s = 1e30;
    for (int round = 0; round < 5; ++round) {
      const auto t0 = std::chrono::steady_clock::now();
      for (const Frame& f : held) accumulate(f, g, k, sums);
      const auto t1 = std::chrono::steady_clock::now();
      for (const Frame& f : held) accumulate_contacts(f, g, k, sums);
      const auto t2 = std::chrono::steady_clock::now();
      grains_s = std::min(grains_s, std::chrono::duration<double>(t1 - t0).count());
      contacts_s = std::min(contacts_s, std::chrono::duration<double>(t2 - t1).count());
    }
    const double frames = static_cast<double>(held.size());
    std::printf(
        "the deposits alone (100 such frames held in memory, best of 5): %.1f ns per grain, "
        "%.1f ns per contact (its boxes' %s path); grains and contacts %.2fx the grains "
        "alone\n",
        1e9 * grains_s / (frames * 1000), 1e9 * contacts_s / (frames * 2000),
        cg::detail::name(cg::detail::widest_planar_contact_path()),
        (grains_s + contacts_s) / grains_s);
  }

  // A file as long as a 15 s run of the paper's scene at 100 frames/s (1500 frames of 800
  // grains, 1.2e6 particle-frames), written as granflow H5MD to the temporary directory: the
  // reader alone, then the whole coarse-graining of the file (reader included). And the same
  // particle-frames in ten times the frames (80 grains each): a reader whose cost per frame
  // grows with the file (libhdf5's chunk queries that walk the whole index) shows there.
  const std::size_t file_grains = 800, file_frames = 1500;
  const auto write_file = [](const fs::path& at, std::size_t grains, std::size_t frames) {
    granflow::H5mdWriter w(at.string(), 2, grains, {0, 0}, {0.06, 0.3}, "", "");
    Frames gen(grains, frames);
    Frame f;
    std::int64_t step = 0;
    while (gen.next(f)) {
      const std::vector<double> spin(f.size(), 0.0);
      granflow::FrameData fd;
      fd.step = step++;
      fd.time_s = f.time_s;
      fd.count = f.size();
      fd.position = f.x.data();
      fd.velocity = f.v.data();
      fd.angular_velocity = spin.data();
      fd.radius = f.radius.data();
      fd.mass = f.mass.data();
      fd.id = f.id.data();
      w.write_frame(fd);
    }
  };
  const auto read_all_frames = [](TrajectoryReader& reader) {
    reader.rewind();
    const auto r0 = std::chrono::steady_clock::now();
    Frame f;
    std::size_t read = 0;
    while (reader.next(f)) ++read;
    return std::make_pair(
        read, std::chrono::duration<double>(std::chrono::steady_clock::now() - r0).count());
  };
  const std::string stem = "granflow_bench_cg_" + std::to_string(::getpid());
  const fs::path file = fs::temp_directory_path() / (stem + ".h5"),
                 long_file = fs::temp_directory_path() / (stem + "_long.h5");
  try {
    write_file(file, file_grains, file_frames);
    const double pf = static_cast<double>(file_grains * file_frames);
    auto reader = open_trajectory(file.string(), ReaderOptions{});
    const auto [read, read_s] = read_all_frames(*reader);
    // Coarse-grained with the reader on one thread, then with the frames read on a second
    // (the same fields: frame_pipeline.hpp), alternating, best of three each.
    double cg_s[2] = {1e300, 1e300};
    for (int round = 0; round < 3; ++round)
      for (int t = 0; t < 2; ++t) {
        reader->rewind();
        const auto c0 = std::chrono::steady_clock::now();
        CgOptions o;
        o.path = cg::CgPath::direct;
        o.threads = t + 1;
        coarse_grain(*reader, grid(1e-3), Kernel::make("gaussian", 1e-3, 2), o);
        cg_s[t] = std::min(
            cg_s[t], std::chrono::duration<double>(std::chrono::steady_clock::now() - c0).count());
      }
    std::printf(
        "file: %zu frames of %zu grains (a 15 s paper run at 100 frames/s), granflow H5MD: "
        "reader alone %.3f s (%.3g p-fr/s), coarse-grained with the reader %.3f s (%.3g p-fr/s; "
        "1 mm Gaussian, 1 mm grid, direct), frames read on a second thread %.3f s (%.3g p-fr/s, "
        "%.2fx; best of 3)\n",
        read, file_grains, read_s, pf / read_s, cg_s[0], pf / cg_s[0], cg_s[1], pf / cg_s[1],
        cg_s[0] / cg_s[1]);
    const std::size_t long_grains = file_grains / 10, long_frames = file_frames * 10;
    write_file(long_file, long_grains, long_frames);
    auto long_reader = open_trajectory(long_file.string(), ReaderOptions{});
    const auto [long_read, long_s] = read_all_frames(*long_reader);
    std::printf(
        "long file: %zu frames of %zu grains (the same particle-frames in ten times the "
        "frames): reader alone %.3f s, %.0f ns per particle-frame against %.0f above\n",
        long_read, long_grains, long_s, 1e9 * long_s / pf, 1e9 * read_s / pf);
  } catch (...) {
    fs::remove(file);
    fs::remove(long_file);
    throw;
  }
  fs::remove(long_file);
  fs::remove(file);
  return 0;
}

}  // namespace

int cmd_bench(int argc, char** argv) {
  po::options_description opts("granflow bench options");
  std::string which, export_path, packing_path, pour_path;
  std::int64_t steps = 0;
  std::size_t max_n = 0;
  int settle_steps = kTubeSettleSteps;
  opts.add_options()("help,h", "this help")("case",
                                            po::value<std::string>(&which)->default_value("all"),
                                            "dense | dilute | scaling | tube | all "
                                            "(engine), parts (the neighbour search and the "
                                            "wall kernel apart, 2D and 3D), cg, "
                                            "busy-core (1, 2 and adaptive threads beside a "
                                            "process spinning on CPU 1)")(
      "steps", po::value<std::int64_t>(&steps)->default_value(2000), "steps timed per case")(
      "max-n", po::value<std::size_t>(&max_n)->default_value(1000000),
      "largest N of the scaling case")(
      "settle-steps", po::value<int>(&settle_steps)->default_value(kTubeSettleSteps),
      "tube case: steps under gravity before it is timed (0 to 1000000; fewer leave the "
      "lattice's contacts less loaded)")(
      "export-lammps", po::value<std::string>(&export_path),
      "write the settled dense packing as a LAMMPS data file (for "
      "scripts/bench_lammps.sh) and exit")(
      "packing", po::value<std::string>(&packing_path)->default_value("poured", "poured"),
      "dense case and --export-lammps: 'poured' (data/bench/dense_poured_3000.csv, found beside "
      "the executable), 'lattice' (a hexagonal lattice of 3000 grains after 20000 steps; it keeps "
      "ringing while it is timed) or a CSV file from --pour")(
      "pour", po::value<std::string>(&pour_path),
      "pour 3000 grains into the closed paper channel, let them settle, write the packing CSV "
      "and exit");
  po::variables_map vm;
  try {
    po::store(po::parse_command_line(argc, argv, opts), vm);
    po::notify(vm);
  } catch (const po::error& e) {
    std::cerr << "granflow bench: " << e.what() << "\n";
    return 2;
  }
  if (vm.count("help")) {
    std::cout << opts;
    return 0;
  }
  if (which != "all" && which != "dense" && which != "dilute" && which != "scaling" &&
      which != "tube" && which != "parts" && which != "cg" && which != "busy-core") {
    std::cerr << "granflow bench: --case '" << which
              << "' unknown; allowed: dense|dilute|scaling|tube|all|parts|cg|busy-core\n";
    return 2;
  }
  if (steps < 1) {
    std::cerr << "granflow bench: --steps " << steps << " out of range; allowed: 1 or more\n";
    return 2;
  }
  if (settle_steps < 0 || settle_steps > 1000000) {
    std::cerr << "granflow bench: --settle-steps " << settle_steps
              << " out of range; allowed: 0 to 1000000\n";
    return 2;
  }
  if (which == "cg") return bench_cg();
  if (which == "busy-core") return bench_busy_core(0.2);
  const Paper paper;
  if (!pour_path.empty()) return pour_packing(paper, pour_path);
  const bool lattice = packing_path == "lattice";
  if (packing_path == "poured") packing_path = path_beside_executable("dense_poured_3000.csv");
  std::vector<PackingRow> packing;
  if (!lattice) {
    try {
      packing = read_packing(packing_path);
    } catch (const std::exception& e) {
      std::cerr << "granflow bench: --packing: " << e.what() << "\n";
      return 2;
    }
  }
  const auto dense = [&] { return lattice ? dense_packing(paper) : packing_sim(paper, packing); };
  const int threads = omp_get_max_threads();
  if (!export_path.empty()) {
    omp_set_num_threads(threads);
    const PaperSim sim = dense();
    write_lammps_data(sim, export_path);
    std::printf("wrote %zu grains to %s (dt = %.6g s)\n", sim.particles().size(),
                export_path.c_str(), paper.dt);
    return 0;
  }
  std::printf(
      "granflow bench: paper law (k_n = %.3g N m^-3/2, kappa_n = %.3g, kappa_t = %.3g, "
      "mu = %.2g), dt = %.4g s, %d threads available; the pair forces in %s vectors (%s=0 for "
      "AVX2)\n",
      paper.scene.k_n, paper.scene.kappa_n, paper.scene.kappa_t, paper.scene.mu, paper.dt, threads,
      paper.make(paper.channel()).kernel().pair_vectors(), kAvx512Variable);
  // The speed-up below means little without the CPUs' own speeds (cpu_clock.hpp).
  if (const std::vector<CpuClock> clocks = measure_cpu_clocks(); !clocks.empty()) {
    std::printf("CPU clocks (dependent adds, one CPU at a time):");
    for (const CpuClock& c : clocks) std::printf(" cpu%d %.2f GHz", c.cpu, c.ghz);
    std::printf("; %d threads cannot beat a speed-up of %.2f over the fastest\n", threads,
                speed_up_bound(clocks, threads));
  }
  // Shared machines are noisy: the 1-thread and all-thread timings alternate in kRepeats rounds
  // on the same two systems, and each reports its best round (noise only ever slows a round).
  constexpr int kRepeats = 5;
  auto measure = [&](auto make, const char* name) {
    omp_set_num_threads(1);
    auto a = make();
    // A second system for the team only when there is one: with one thread the second would
    // time the same thing again (and a dense one takes its settling again).
    std::optional<decltype(a)> b;
    if (threads > 1) {
      omp_set_num_threads(threads);
      b.emplace(make());
    }
    Timing one{0, 0}, all{0, 0}, whole_one{0, 0}, whole_all{0, 0};
    const std::int64_t per_round = std::max<std::int64_t>(1, steps / kRepeats);
    for (int r = 0; r < kRepeats; ++r) {
      omp_set_num_threads(1);
      const Timing t1 = time_steps(a, per_round);
      omp_set_num_threads(threads);
      const Timing tn = b ? time_steps(*b, per_round) : t1;
      if (t1.particle_steps_per_s > one.particle_steps_per_s) one = t1;
      if (tn.particle_steps_per_s > all.particle_steps_per_s) all = tn;
      whole_one.particle_steps += t1.particle_steps;
      whole_one.seconds += t1.seconds;
      whole_all.particle_steps += tn.particle_steps;
      whole_all.seconds += tn.seconds;
    }
    report(name, a.particles().size(), one, all, threads);
    // The best round is the figure least disturbed by a shared machine, but a state that
    // changes while it is timed (the dense lattice gains contacts for 6e4 steps, and its cost
    // per step rises from 15 to 22 ns) makes the rounds unequal. The whole run covers the same
    // steps from the same state as LAMMPS's run in scripts/bench_lammps.sh.
    whole_one.particle_steps_per_s = whole_one.particle_steps / whole_one.seconds;
    whole_all.particle_steps_per_s = whole_all.particle_steps / whole_all.seconds;
    if (threads == 1)
      std::printf(
          "%-22s whole run (%lld steps): 1 thread: %6.3g particle-steps/s (%5.1f ns each)\n", "",
          static_cast<long long>(per_round * kRepeats), whole_one.particle_steps_per_s,
          1e9 / whole_one.particle_steps_per_s);
    else
      std::printf(
          "%-22s whole run (%lld steps): 1 thread: %6.3g particle-steps/s (%5.1f ns each)   "
          "%d threads: %6.3g /s (%5.1f ns)\n",
          "", static_cast<long long>(per_round * kRepeats), whole_one.particle_steps_per_s,
          1e9 / whole_one.particle_steps_per_s, threads, whole_all.particle_steps_per_s,
          1e9 / whole_all.particle_steps_per_s);
    // What the timed state is: the cost per grain follows its contacts and listed pairs.
    const ContactStats c = a.contact_stats();
    // Per contact: the 2D and 3D kernels compared at their own contact counts.
    std::printf(
        "%-22s at the end: %.2f contacts per grain (pairs and walls), %.2f listed pairs; 1 "
        "thread %.1f ns per contact-step (the whole step over the contacts)\n",
        "", c.mean_contacts_per_particle,
        static_cast<double>(a.listed_pairs()) / static_cast<double>(a.particles().size()),
        1e9 / one.particle_steps_per_s / c.mean_contacts_per_particle);
  };
  if (which == "all" || which == "dense")
    measure(dense, lattice ? "dense packing (lattice)" : "dense packing (poured)");
  if (which == "all" || which == "dilute") {
    // The channel after 0.3 s of the paper's inflow at v0 = 0 (exit 18 mm): a dilute stream.
    auto make = [&] {
      PaperSim sim = paper.make(paper.channel(paper.scene.exit_width_m));
      Inflow<2> inflow = paper_inflow(paper);
      double e = 0;
      sim.prime();
      const std::int64_t pass_every = paper.inflow_pass_steps();
      for (std::int64_t k = 1; sim.time() < 0.3; ++k) {
        sim.step();
        if (k % pass_every == 0) inflow.pass(sim, sim.time(), 0, e, Vec<2>::Zero());
      }
      return sim;
    };
    measure(make, "dilute inflow (0.3 s)");
  }
  if (which == "all" || which == "tube") {
    // The experiment's tube, full of beads: the 3D pair kernel, neighbour search and walls of
    // revolution (the scene's softened law and its own dt).
    const std::optional<Scene> beads = experiment_scene("the tube case");
    if (!beads) return 2;
    const Scene& tube_scene = *beads;
    std::printf(
        "tube case: experiment3d.ini, W = %g mm, h = %g mm, beads of R = %g mm, k_n / f = %.3g N "
        "m^-3/2 (f = %g), dt = %.4g s, %d settling steps\n",
        tube_scene.width_m * 1e3, tube_scene.height_m * 1e3, tube_scene.radius_m * 1e3,
        tube_scene.k_n, tube_scene.stiffness_scale, check_time_step(tube_scene).dt_s, settle_steps);
    measure([&] { return tube_packing(tube_scene, settle_steps); }, "tube packing (3D)");
    // The same tube holding a poured pile (data/bench/README.md): random contacts, a quarter of
    // the beads on the wall, as the study's dense runs have them.
    std::vector<TubeRow> poured;
    try {
      poured = read_tube_packing(path_beside_executable("tube_poured_5000.csv"));
    } catch (const std::exception& e) {
      std::cerr << "granflow bench: the tube case: " << e.what() << "\n";
      return 2;
    }
    measure([&] { return tube_poured(tube_scene, poured); }, "tube poured pile (3D)");
  }
  if (which == "parts") {
    // Issue 19's comparison: 2D and 3D states, each the search and the wall kernel per contact
    // (apps/bench_parts.hpp); one thread.
    omp_set_num_threads(1);
    const std::optional<Scene> beads = experiment_scene("the parts case");
    if (!beads) return 2;
    std::printf("the neighbour search and the wall kernel apart, one thread, best of 5 rounds\n");
    {
      PaperSim pile = dense();
      print_parts("2D poured pile", time_parts(pile));
    }
    {
      LatticeSim2 hex = touching_hex_lattice(paper.scene, 10000, 100);
      print_parts("2D hex lattice", time_parts(hex));
    }
    {
      TubeSim tube = tube_packing(*beads, settle_steps);
      print_parts("3D tube (fcc)", time_parts(tube));
    }
    try {
      TubeSim poured =
          tube_poured(*beads, read_tube_packing(path_beside_executable("tube_poured_5000.csv")));
      print_parts("3D poured pile (tube)", time_parts(poured));
    } catch (const std::exception& e) {
      std::cerr << "granflow bench: the parts case: " << e.what() << "\n";
      return 2;
    }
    {
      LatticeSim3 fcc = touching_fcc_lattice(*beads, 10000, 100);
      print_parts("3D fcc lattice, box", time_parts(fcc));
    }
    return 0;
  }
  if (which == "all" || which == "scaling") {
    for (std::size_t n = 1000; n <= max_n; n *= 10) {
      const double w = std::sqrt(static_cast<double>(n)) * 2.2e-3;  // about square
      auto make = [&] {
        const Channel<2> ch = build_channel<2>(w, 2 * w, 0.0, 0.0);
        PaperSim sim = paper.make(ch);
        fill_hex(sim, paper, n, w);
        sim.prime();
        for (int k = 0; k < 200; ++k) sim.step();
        return sim;
      };
      const std::int64_t saved = steps;
      steps = std::max<std::int64_t>(20, static_cast<std::int64_t>(2e7 / n));
      measure(make, "hex packing, wide box");
      steps = saved;
    }
    // The same N with contacts (issue 17 §4): lattices of touching grains under gravity, 2D
    // (the paper's grains and law) and 3D (the experiment's beads and law, as the tube case, in
    // a box of flat walls), after kLatticeSettleSteps; each reports its contacts per grain.
    // 2e7 particle-steps a size, or --steps if fewer.
    constexpr int kLatticeSettleSteps = 100;
    const std::optional<Scene> beads = experiment_scene("the 3D lattices");
    if (!beads) return 2;
    std::printf(
        "contact-rich lattices: touching neighbours in closed boxes, %d steps under "
        "gravity before they are timed\n",
        kLatticeSettleSteps);
    for (std::size_t n = 10000; n <= max_n; n *= 10) {
      const std::int64_t saved = steps;
      steps = std::min(saved, std::max<std::int64_t>(20, static_cast<std::int64_t>(2e7 / n)));
      measure([&] { return touching_hex_lattice(paper.scene, n, kLatticeSettleSteps); },
              "hex lattice, 2D");
      measure([&] { return touching_fcc_lattice(*beads, n, kLatticeSettleSteps); },
              "fcc lattice, 3D");
      steps = saved;
    }
  }
  return 0;
}

}  // namespace granflow::app
