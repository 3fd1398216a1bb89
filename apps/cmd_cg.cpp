// granflow cg TRAJECTORY [options]: coarse-grained fields from a granflow H5MD trajectory or a
// LAMMPS/LIGGGHTS dump, time-averaged over a window, written to fields.h5 + fields.xdmf.
#include <unistd.h>
#include <algorithm>
#include <boost/program_options.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <limits>
#include <sstream>

#include "apps/app_util.hpp"
#include "apps/subcommands.hpp"
#include "coarsegrain/field_writer.hpp"
#include "coarsegrain/fields.hpp"
#include "io/adaptive_team.hpp"
#include "io/hdf5_errors.hpp"
#include "io/output_file.hpp"
#include "io/system_memory.hpp"

namespace po = boost::program_options;
using namespace granflow::cg;

namespace granflow::app {

namespace {
// Grid points per axis at most (--points and --spacing alike); the memory the grid needs is
// checked against the machine's separately.
constexpr double kMaxPointsPerAxis = 1e5;

// Two where the process may run on two cores and OMP_NUM_THREADS, where set, allows two (a
// sweep's or ctest's children get 1: side by side, one thread each).
int cg_threads_available() {
  int n = std::min(2, affinity_cores());
  if (const char* omp = std::getenv("OMP_NUM_THREADS"); omp && std::atoi(omp) >= 1)
    n = std::min(n, std::atoi(omp));
  return std::max(1, n);
}

std::vector<double> parse_list(const std::string& s, const char* what) {
  std::vector<double> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const double v = std::strtod(item.c_str(), &end);
    if (item.empty() || *end)
      throw std::invalid_argument(std::string(what) + ": '" + item + "' is not a number");
    out.push_back(v);
  }
  return out;
}
}  // namespace

int cmd_cg(int argc, char** argv) {
  po::options_description opts("granflow cg options");
  std::string kernel, out, resolve, spacing_s, points_s, lo_s, hi_s;
  double width = 0, t_from = -std::numeric_limits<double>::infinity(),
         t_to = std::numeric_limits<double>::infinity();
  ReaderOptions ro;
  int blocks = 10, threads = 0;
  std::string path = "auto";
  opts.add_options()("help,h", "this help")("input", po::value<std::string>(), "trajectory file")(
      "kernel", po::value<std::string>(&kernel)->default_value("gaussian"),
      "gaussian | lucy | bin")(
      "width", with_default(&width, 1e-3),
      "kernel width, m: Gaussian standard deviation (cut at 3 w) or Lucy/bin cutoff radius")(
      "spacing", po::value<std::string>(&spacing_s)->default_value("0.001"),
      "grid spacing per axis, m (one value or dx,dy[,dz])")(
      "points", po::value<std::string>(&points_s),
      "grid points per axis nx,ny[,nz] (instead of --spacing)")(
      "lo", po::value<std::string>(&lo_s),
      "domain lower corner x,y[,z], m (default: the trajectory's box)")(
      "hi", po::value<std::string>(&hi_s), "domain upper corner, m")(
      "from", po::value<double>(&t_from), "time window start, s (default: first frame)")(
      "to", po::value<double>(&t_to), "time window end, s (default: last frame)")(
      "resolve", po::value<std::string>(&resolve)->default_value("xyz"),
      "axes kept; the others are averaged over (e.g. y for vertical profiles)")(
      "blocks", po::value<int>(&blocks)->default_value(10),
      "blocks of frames for standard errors (>= 2)")(
      "contacts", po::value<std::string>(&ro.contacts_path),
      "LAMMPS: contact dump (dump local of property/local patom1 patom2 and pair/local fx fy "
      "[fz]) at the atom dump's steps, for the contact stress")(
      "contact-columns", po::value<std::string>(&ro.contact_columns),
      "LAMMPS: ENTRIES names of id1,id2,fx,fy[,fz], e.g. c_ids[1],c_ids[2],c_pl[1],c_pl[2]")(
      "maps", po::value<std::string>(),
      "also write PREFIX_area_fraction.png (3D: _volume_fraction) and PREFIX_speed.png, each "
      "with a CSV of its values (scripts/plot_maps.py, matplotlib; run it directly for --crop, "
      "--arrows, --dpi)")("window", po::value<double>(),
                          "running window: length, s (one fields file per window)")(
      "stride", po::value<double>(), "running window: stride, s (default: the window length)")(
      "path", po::value<std::string>(&path)->default_value("auto"),
      "accumulation: direct | fft (cloud-in-cell on a 3x finer grid, FFTW convolution) | auto")(
      "dt", po::value<double>(&ro.dump_dt_s),
      "LAMMPS dumps: time step, s (time = TIMESTEP * dt; default: from DUMP.granflow, which "
      "granflow export lammps writes beside the dump it asks for)")(
      "dimension", po::value<int>(&ro.dimension)->default_value(0),
      "LAMMPS dumps: 2 or 3 forces the dimension; 0 decides from the data (z constant and vz "
      "zero in every frame: 2D, as a LAMMPS 'dimension 2' run writes them)")(
      "density", po::value<double>(&ro.density_kg_m3),
      "LAMMPS dumps without mass or radius: grain density, kg/m^3")(
      "threads", po::value<int>(&threads)->default_value(0),
      "1: read and deposit in turn; 2: read the frames on a second thread, ahead of the deposit "
      "(the same fields to the bit); 0: 2 where this process may use two cores and "
      "OMP_NUM_THREADS (where set) allows it")(
      "output,o", po::value<std::string>(&out)->default_value("fields.h5"),
      "output file (.xdmf written beside it)")(
      "verbose", "also print HDF5's own error stack when a read or write fails");
  po::positional_options_description pos;
  pos.add("input", 1);
  po::variables_map vm;
  if (!parse_command_line(argc, argv, opts, pos, vm, "granflow cg")) return 2;
  if (vm.count("help") || !vm.count("input")) {
    std::cout << "usage: granflow cg TRAJECTORY [options]\n\n" << opts;
    return vm.count("help") ? 0 : 2;
  }
  io::set_hdf5_diagnostics(vm.count("verbose") > 0);
  try {
    if (blocks < 2)
      throw std::invalid_argument("--blocks " + std::to_string(blocks) + " must be >= 2");
    if (threads < 0 || threads > 2)
      throw std::invalid_argument("--threads " + std::to_string(threads) +
                                  ": allowed 0 (from the cores), 1 or 2");
    const CgPath accumulation = parse_cg_path(path);  // before any file is read
    const std::string input = vm["input"].as<std::string>();
    // Running windows write STEM_0000.h5 ... and STEM_series.xdmf.
    const std::string stem =
        out.size() > 3 && out.substr(out.size() - 3) == ".h5" ? out.substr(0, out.size() - 3) : out;
    {
      // Every file this command may write, checked before any is: none may be an input.
      const std::vector<std::string> inputs = {input, ro.contacts_path};
      if (vm.count("window")) {
        io::check_output_path(stem + "_0000.h5", inputs, "-o (first window)");
        io::check_output_path(stem + "_series.xdmf", inputs, "-o (series)");
      } else {
        io::check_output_path(out, inputs, "-o");
        io::check_output_path(xdmf_path_for(out), inputs, "-o (its .xdmf)");
      }
    }
    if (ro.dimension != 0 && ro.dimension != 2 && ro.dimension != 3)
      throw std::invalid_argument("--dimension " + std::to_string(ro.dimension) +
                                  ": allowed 0 (from the data), 2 or 3");
    auto reader = open_trajectory(input, ro);
    Frame first;
    if (!reader->next(first)) throw TrajectoryError("'" + input + "' has no frames");
    reader->rewind();
    const int dim = first.dim;
    if (!reader->dimension_note().empty())
      std::printf("dimension: %s\n", reader->dimension_note().c_str());
    if (!reader->warning().empty())
      std::cerr << "granflow cg: warning: " << reader->warning() << "\n";
    const Kernel k = Kernel::make(kernel, width, dim);
    Grid g;
    g.dim = dim;
    const auto lo = vm.count("lo") ? parse_list(lo_s, "--lo") : first.box_lo;
    const auto hi = vm.count("hi") ? parse_list(hi_s, "--hi") : first.box_hi;
    if (lo.size() != static_cast<std::size_t>(dim) || hi.size() != static_cast<std::size_t>(dim))
      throw std::invalid_argument("--lo/--hi need " + std::to_string(dim) + " values");
    for (int a = 0; a < dim; ++a) {
      if (!(hi[a] > lo[a]))
        throw std::invalid_argument("domain: --hi must exceed --lo on every axis");
      g.lo[a] = lo[a];
      g.hi[a] = hi[a];
    }
    if (vm.count("points")) {
      const auto n = parse_list(points_s, "--points");
      if (n.size() != static_cast<std::size_t>(dim))
        throw std::invalid_argument("--points needs " + std::to_string(dim) + " values");
      for (int a = 0; a < dim; ++a) {
        if (!(n[a] >= 1 && n[a] <= kMaxPointsPerAxis))
          throw std::invalid_argument("--points: each count must be in [1, 1e5]");
        g.n[a] = static_cast<int>(n[a]);
      }
    } else {
      auto h = parse_list(spacing_s, "--spacing");
      if (h.size() == 1) h.assign(dim, h[0]);
      if (h.size() != static_cast<std::size_t>(dim))
        throw std::invalid_argument("--spacing needs 1 or " + std::to_string(dim) + " values");
      for (int a = 0; a < dim; ++a) {
        if (!(h[a] > 0)) throw std::invalid_argument("--spacing must be > 0 m");
        const double n = std::ceil((g.hi[a] - g.lo[a]) / h[a] - 1e-9);
        if (!(n <= kMaxPointsPerAxis)) {
          std::ostringstream o;
          o << "the domain [" << g.lo[a] << ", " << g.hi[a] << "] m along "
            << "xyz"[a] << " at a spacing of " << h[a] << " m needs " << n
            << " points; allowed up to 1e5 per axis: give --lo/--hi, a larger --spacing or "
               "--points";
          throw std::invalid_argument(o.str());
        }
        g.n[a] = std::max(1, static_cast<int>(n));
      }
    }
    CgOptions o;
    o.t_from = t_from;
    o.t_to = t_to;
    o.blocks = blocks;
    o.path = accumulation;
    o.threads = threads > 0 ? threads : cg_threads_available();
    for (int a = 0; a < 3; ++a) o.resolve[a] = resolve.find("xyz"[a]) != std::string::npos;
    if (vm.count("window")) {
      // Running window: one fields file per window, and a temporal XDMF collection over them.
      const double win = vm["window"].as<double>();
      const double stride = vm.count("stride") ? vm["stride"].as<double>() : win;
      if (!(win > 0) || !(stride > 0))
        throw std::invalid_argument("--window and --stride must be > 0 s");
      const auto times = reader->frame_times();
      double start = std::max(t_from, times.empty() ? 0.0 : times.front());
      const double end = std::min(t_to, times.empty() ? 0.0 : times.back());
      std::vector<std::pair<std::string, CgResult>> series;
      for (int w = 0; start + win <= end + 1e-6 * win; ++w, start += stride) {
        CgOptions ow = o;  // coarse_grain allows for frame times half a step off nominal
        ow.t_from = start;
        ow.t_to = start + win;
        char name[32];
        std::snprintf(name, sizeof name, "_%04d.h5", w);
        const std::string file = stem + name;
        CgResult r = coarse_grain(*reader, g, k, ow);
        write_fields(file, r, input, reader->channel());
        series.emplace_back(file, std::move(r));
      }
      if (series.empty())
        throw TrajectoryError("no complete window of " + std::to_string(win) +
                              " s fits in the frames' span");
      write_series_xdmf(stem + "_series.xdmf", series);
      std::printf(
          "coarse-grained %zu windows of %.4g s every %.4g s (%s path); wrote %s_0000.h5 ... and "
          "%s_series.xdmf\n",
          series.size(), win, stride, cg_path_name(series.front().second.path), stem.c_str(),
          stem.c_str());
      return 0;
    }
    const auto t0 = std::chrono::steady_clock::now();
    const CgResult r = coarse_grain(*reader, g, k, o);
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    write_fields(out, r, input, reader->channel());
    if (vm.count("maps")) {
      const std::string args = "'" + out + "' '" + vm["maps"].as<std::string>() + "'";
      if (run_script_beside_executable("plot_maps.py", args) != 0) {
        std::cerr << "granflow cg: the maps were not written (plot_maps.py failed); fields.h5 is "
                     "complete\n";
        return 1;
      }
    }
    std::printf(
        "coarse-grained %zu frames (t = %.4g ... %.4g s, %zu blocks, %s path) with a %s kernel of "
        "width "
        "%.3g m "
        "onto %d x %d%s points in %.2f s (%s)\nwrote %s and its .xdmf\n",
        r.frames, r.t_first, r.t_last, r.blocks, cg_path_name(r.path), k.name(), k.width_m,
        r.grid.n[0], r.grid.n[1], dim == 3 ? (" x " + std::to_string(r.grid.n[2])).c_str() : "",
        secs, o.threads > 1 ? "the frames read on a second thread" : "one thread", out.c_str());
    return 0;
  } catch (const TrajectoryError& e) {
    std::cerr << "granflow cg: " << e.what() << "\n";
    return 2;
  } catch (const io::OutputPathError& e) {
    std::cerr << "granflow cg: bad output path: " << e.what() << "\n";
    return 2;
  } catch (const io::MemoryRequestError& e) {
    std::cerr << "granflow cg: " << e.what() << "\n";
    return 2;
  } catch (const io::OutputError& e) {
    std::cerr << "granflow cg: output failed: " << e.what() << "\n";
    return exit_after_output_failure();
  } catch (const std::invalid_argument& e) {
    std::cerr << "granflow cg: " << e.what() << "\n";
    return 2;
  }
}

}  // namespace granflow::app
