// granflow critical SCENE.ini [--speed 0,2,4] [--bracket 0.012,0.030] [--tolerance 0.0005]
//   [--seeds N] [--search channel.exit_width_m|inflow.rate_per_s] [--vary KEY=VALUES] -o DIR
//   The critical exit size (or inflow) by bisection between a dense and a dilute run, for each
//   arrival speed (and each value of the --vary keys), per seed; simulated d_c with its error
//   beside the pile-height model calibrated on the runs at the final bracket's dense end.
#include <algorithm>
#include <boost/program_options.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "apps/app_util.hpp"
#include "apps/pile_samples.hpp"
#include "apps/stop_signals.hpp"
#include "apps/subcommands.hpp"
#include "apps/sweep_options.hpp"
#include "apps/sweep_runner.hpp"
#include "coarsegrain/exit_sampler.hpp"
#include "dem/scene.hpp"
#include "dem/scene_geometry.hpp"
#include "io/hdf5_errors.hpp"
#include "io/output_file.hpp"
#include "study/bisection.hpp"
#include "study/run_analysis.hpp"
#include "theory/pile_calibration.hpp"

namespace po = boost::program_options;
namespace fs = std::filesystem;

namespace granflow::app {

namespace {

std::string shown(double v, const char* f = "%.12g") {
  char b[48];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

std::vector<double> two_numbers(const std::string& text, const std::string& what) {
  const auto comma = text.find(',');
  if (comma == std::string::npos) throw SceneError(what + " '" + text + "': expected A,B");
  std::vector<double> v;
  for (const std::string& part : {text.substr(0, comma), text.substr(comma + 1)}) {
    char* end = nullptr;
    const double x = std::strtod(part.c_str(), &end);
    if (part.empty() || *end != '\0' || !std::isfinite(x))
      throw SceneError(what + " '" + text + "': '" + part + "' is not a finite number");
    v.push_back(x);
  }
  if (v[0] == v[1]) throw SceneError(what + " '" + text + "': the two ends are equal");
  return v;
}

// The largest power of ten at most a tenth of the tolerance: the values a bisection asks for
// are multiples of it, so a restarted search asks for the same values and reuses their runs.
double grid_for(double tolerance) {
  return std::pow(10.0, std::floor(std::log10(tolerance / 10)));
}

// One bisection: a group (the speed and the --vary values) and a seed.
struct Search {
  std::size_t group;
  std::uint64_t seed;
  study::Bisection bisection;
  std::string failure;            // a run that failed (no record)
  std::string guard_stop;         // the run the stability guard stopped, with its reason
  std::vector<std::string> runs;  // the records' names, in order
};

struct Prediction {
  bool made = false;
  std::string note;
  double calibrated_at = 0, d_c = 0, d_c_error = 0, q_max_model = 0;
  double q_max_measured = 0, q_max_measured_error = 0;
  bool measured_at_edge = false;
  std::size_t frames = 0, runs = 0;
};

}  // namespace

int cmd_critical(int argc, char** argv) {
  SweepArguments args;
  std::string speeds_text, search_key = "channel.exit_width_m", bracket_text;
  double tolerance = 0;
  po::options_description opts("granflow critical options");
  opts.add_options()("help,h", "this text, with the state classifier's rule")(
      "scene", po::value<std::string>(), "scene file (INI); omitted: the defaults")(
      "speed", po::value<std::string>(&speeds_text),
      "insertion speeds v0, m/s, comma-separated (inflow.speed_m_s); omitted: the scene's")(
      "search", po::value<std::string>(&search_key)->default_value(search_key),
      "the key to bisect: channel.exit_width_m (small exits are dense) or inflow.rate_per_s "
      "(large inflows are dense: the critical inflow Q_c at a fixed exit)")(
      "bracket", po::value<std::string>(&bracket_text),
      "the two ends A,B (either order); default for the exit 0.012,0.030 m (issue 13's); "
      "required for the inflow")(
      "tolerance", po::value<double>(&tolerance),
      "stop when the bracket is this narrow; default 0.0005 m for the exit (0.25 grain "
      "diameters), required for the inflow")(
      "vary", po::value<std::vector<std::string>>()->composing(),
      "also search at every value of another key: section.key=V1,V2 or FIRST:STEP:LAST "
      "(e.g. channel.exit_width_m with --search inflow.rate_per_s)")(
      "json", "print the results as JSON on stdout");
  opts.add(sweep_options(args, "all"));
  po::positional_options_description pos;
  pos.add("scene", 1);
  po::variables_map vm;
  if (!parse_command_line(argc, argv, opts, pos, vm, "granflow critical")) return 2;
  if (vm.count("help")) {
    std::cout << "usage: granflow critical [SCENE.ini] [--speed 0,2,4] [--bracket A,B] "
                 "[--tolerance X] [--seeds N] -o DIR\n\n"
                 "For each speed (and --vary value) and each seed, bisects the key between a "
                 "dense and a dilute run until the bracket is within the tolerance; every run "
                 "goes through the sweep machinery (DIR/runs, DIR/sweep.csv; finished runs are "
                 "reused, so the same command continues a stopped search). d_c is the mean of "
                 "the per-seed bisections; its error combines their spread (sd / sqrt(seeds)) "
                 "and the final brackets (a value anywhere in a bracket: half-width / sqrt(3)). "
                 "A midpoint that comes out undecided (after --extend-undecided, if given) "
                 "starts a band of such points: the search then bisects from the dense end to "
                 "the band and from the band to the dilute end, each to the tolerance, and the "
                 "final bracket [last dense, first dilute] holds the band (the note gives it). "
                 "A midpoint the stability guard stops ends that search, its bracket as it "
                 "stands. With the exit searched, the pile-height model "
                 "(theory/pile_calibration.hpp) is calibrated on the frames of the runs at the "
                 "final dense end (their piles grow through the maximum dilute flux) and its "
                 "d_c is printed beside the simulated one; that needs --keep all (the default "
                 "here). Results: DIR/critical.csv, and --json.\n\n"
              << opts << sweep_help_tail(args.rule);
    return 0;
  }
  io::set_hdf5_diagnostics(vm.count("verbose") > 0);
  const bool by_exit = search_key == "channel.exit_width_m";
  SweepSettings s;
  for (int i = 0; i < argc; ++i)
    s.table.command += (i ? " " : "granflow critical") + std::string(i ? argv[i] : "");
  std::vector<study::SweepPoint> groups;
  std::vector<Search> searches;
  double dense_end = 0, dilute_end = 0;
  try {
    if (search_key != "channel.exit_width_m" && search_key != "inflow.rate_per_s")
      throw SceneError("--search '" + search_key +
                       "': allowed channel.exit_width_m, inflow.rate_per_s");
    if (!vm.count("bracket")) {
      if (!by_exit) throw SceneError("--search inflow.rate_per_s needs --bracket A,B");
      bracket_text = "0.012,0.030";
    }
    if (!vm.count("tolerance")) {
      if (!by_exit) throw SceneError("--search inflow.rate_per_s needs --tolerance");
      tolerance = 0.0005;
    }
    const auto ends = two_numbers(bracket_text, "--bracket");
    dense_end = by_exit ? std::min(ends[0], ends[1]) : std::max(ends[0], ends[1]);
    dilute_end = by_exit ? std::max(ends[0], ends[1]) : std::min(ends[0], ends[1]);
    // A tolerance as wide as the bracket runs its two ends only: the check of a bracket that
    // earlier points narrowed (their middle is then d_c).
    if (!(tolerance > 0) || !(tolerance <= std::abs(dilute_end - dense_end) * (1 + 1e-9)))
      throw SceneError("--tolerance " + shown(tolerance) + ": allowed (0, " +
                       shown(std::abs(dilute_end - dense_end)) + "] (the bracket's width)");
    std::vector<study::Variation> vary;
    if (vm.count("vary"))
      for (const auto& v : vm["vary"].as<std::vector<std::string>>())
        vary.push_back(study::parse_variation(v));
    if (!speeds_text.empty())
      vary.push_back(study::parse_variation("inflow.speed_m_s=" + speeds_text));
    for (const auto& v : vary) {
      if (v.key == search_key) throw SceneError("--vary " + v.key + ": it is the key searched");
      s.table.varied_keys.push_back(v.key);
    }
    s.table.varied_keys.push_back(search_key);
    const std::string bad = sweep_settings(vm, args, s.table.varied_keys, s);
    if (!bad.empty()) throw SceneError(bad);
    const Scene base = load_scene(s.scene_path, s.sets);
    groups = study::plan_sweep(vary, base.seed, 1);
    const double grid = grid_for(tolerance);
    for (std::size_t g = 0; g < groups.size(); ++g)
      for (int k = 0; k < args.seeds; ++k)
        searches.push_back({g,
                            base.seed + static_cast<std::uint64_t>(k),
                            study::Bisection(dense_end, dilute_end, tolerance, grid),
                            "",
                            "",
                            {}});
    // Both ends of every search, checked before anything runs.
    std::vector<study::SweepPoint> ends_points;
    for (const auto& sr : searches)
      for (double v : {dense_end, dilute_end}) {
        study::SweepPoint p = groups[sr.group];
        p.varied.emplace_back(search_key, shown(v));
        p.seed = sr.seed;
        ends_points.push_back(p);
      }
    SweepRunner(s, nullptr).check(ends_points);
    if (fs::exists(s.dir) && !fs::is_directory(s.dir))
      throw io::OutputPathError("-o '" + s.dir + "' exists and is not a directory");
    fs::create_directories(s.dir);
    for (const char* f : {"sweep.csv", "sweep.h5", "critical.csv"})
      io::check_output_path((fs::path(s.dir) / f).string(), {s.scene_path}, "-o");
  } catch (const SceneError& e) {
    std::cerr << "granflow critical: " << e.what() << "\n";
    return 2;
  } catch (const std::invalid_argument& e) {
    std::cerr << "granflow critical: " << e.what() << "\n";
    return 2;
  } catch (const io::OutputPathError& e) {
    std::cerr << "granflow critical: " << e.what() << "\n";
    return 2;
  } catch (const fs::filesystem_error& e) {
    std::cerr << "granflow critical: -o '" << s.dir << "': " << e.code().message() << "\n";
    return 2;
  }

  SweepRunner runner(s, &install_stop_signals());
  std::map<std::string, study::PointRecord> by_name;
  SweepOutcome last;
  // The points asked for and not yet answered: each search's next points run as soon as a core
  // frees (SweepRunner::FollowUp), not in rounds that wait for every search's slowest point.
  struct Asked {
    std::size_t search;
    double value;
    study::SweepPoint point;
  };
  std::vector<Asked> asked;
  const auto wanted_points = [&](std::size_t k) {
    std::vector<study::SweepPoint> out;
    if (!searches[k].failure.empty()) return out;
    for (double v : searches[k].bisection.wanted()) {
      study::SweepPoint p = groups[searches[k].group];
      p.varied.emplace_back(search_key, shown(v));
      p.seed = searches[k].seed;
      bool already = false;
      for (const Asked& a : asked) already |= a.search == k && a.value == v;
      if (already) continue;
      asked.push_back({k, v, p});
      out.push_back(p);
    }
    return out;
  };
  // A point's final record (an extension's for an extended point: the same keys and a longer
  // run.duration_s after them) answers the searches that asked for it and asks their next.
  const auto answer = [&](const study::PointRecord& rec) {
    auto keys = rec.varied;
    while (!keys.empty() && keys.back().first == "run.duration_s") keys.pop_back();
    std::vector<study::SweepPoint> next;
    for (std::size_t i = 0; i < asked.size();) {
      if (asked[i].point.varied != keys || asked[i].point.seed != rec.seed) {
        ++i;
        continue;
      }
      const Asked a = asked[i];
      asked.erase(asked.begin() + static_cast<std::ptrdiff_t>(i));
      Search& sr = searches[a.search];
      by_name[rec.name] = rec;
      sr.runs.push_back(rec.name);
      // A run the guard stopped has no state of the flow: the engine found its numbers
      // untrustworthy, and the search says so rather than calling the point undecided.
      const bool stopped = rec.run_status == "stopped by the stability guard";
      const study::FlowState state = stopped                 ? study::FlowState::stopped
                                     : rec.state == "dense"  ? study::FlowState::dense
                                     : rec.state == "dilute" ? study::FlowState::dilute
                                                             : study::FlowState::undecided;
      if (stopped)
        sr.guard_stop =
            "the stability guard stopped the run at " + shown(a.value) + " (" + rec.reason + ")";
      sr.bisection.record(a.value, state, rec.reason);
      for (auto& p : wanted_points(a.search)) next.push_back(std::move(p));
    }
    return next;
  };
  try {
    std::vector<study::SweepPoint> first;
    for (std::size_t k = 0; k < searches.size(); ++k)
      for (auto& p : wanted_points(k)) first.push_back(std::move(p));
    if (!first.empty()) last = runner.run(first, answer);
    // A point that finished without a record (its run failed) ends its search.
    if (!last.stop_signal && !last.output_failed)
      for (const Asked& a : asked)
        if (searches[a.search].failure.empty())
          searches[a.search].failure =
              "the run at " + shown(a.value) + " failed (its log is in " + s.dir + "/runs)";
  } catch (const io::OutputError& e) {
    std::cerr << "granflow critical: output failed: " << e.what() << "\n";
    return exit_after_output_failure();
  }
  if (last.output_failed) return exit_after_output_failure();
  if (last.stop_signal) {
    std::printf("stopped by signal %d: the same command continues the search\n", last.stop_signal);
    return exit_code_for_signal(last.stop_signal);
  }

  // Per group: the seeds' bisections combined, and the model beside them.
  std::ostringstream csv, json;
  std::vector<std::string> outer(s.table.varied_keys.begin(), s.table.varied_keys.end() - 1);
  for (const auto& k : outer) csv << k << ",";
  csv << "arrival_m_s,critical_" << search_key.substr(search_key.find('.') + 1)
      << ",error,seeds_used,"
      << "per_seed,runs,predicted,predicted_error,calibrated_at,model_q_max_per_s,"
      << "measured_q_max_per_s,measured_q_max_error_per_s,note\n";
  json << "{\n  \"search\": \"" << search_key << "\",\n  \"groups\": [";
  const Scene base = load_scene(s.scene_path, s.sets);
  int failed_groups = 0;
  for (std::size_t g = 0; g < groups.size(); ++g) {
    std::vector<double> est, half;
    std::string notes, per_seed;
    std::size_t runs = 0;
    double common_dense = NAN;
    for (const auto& sr : searches) {
      if (sr.group != g) continue;
      runs += sr.runs.size();
      const auto& b = sr.bisection;
      std::string tag = "seed " + std::to_string(sr.seed) + ": ";
      if (!sr.failure.empty()) {
        notes += tag + sr.failure + "; ";
      } else if (b.failed()) {
        notes += tag + b.failure() + "; ";
      } else {
        est.push_back(b.estimate());
        half.push_back(b.half_width());
        per_seed += (per_seed.empty() ? "" : ";") + shown(b.estimate(), "%.6g");
        const auto interval = [](double a, double b) {
          return "[" + shown(std::min(a, b), "%.6g") + ", " + shown(std::max(a, b), "%.6g") + "]";
        };
        const auto span = [&](double a, double b) {
          return a == b ? "at " + shown(a, "%.6g") : "over " + interval(a, b);
        };
        const std::string bracket = interval(b.dense_value(), b.dilute_value());
        if (b.ended_stopped())
          notes += tag + sr.guard_stop + "; the transition lies in " + bracket + "; ";
        else if (b.has_undecided_band())
          notes += tag + std::to_string(b.band_runs()) + " run" + (b.band_runs() == 1 ? "" : "s") +
                   " undecided " + span(b.band_near_dense(), b.band_near_dilute()) +
                   ", between the last dense and the first dilute: the transition lies in " +
                   bracket + "; ";
        if (std::isnan(common_dense)) common_dense = b.dense_value();
      }
    }
    const double n = static_cast<double>(est.size());
    double mean = 0, var = 0, h2 = 0;
    for (std::size_t i = 0; i < est.size(); ++i) mean += est[i] / n, h2 += half[i] * half[i] / n;
    for (double e : est) var += (e - mean) * (e - mean) / std::max(1.0, n - 1);
    const double error = std::sqrt((est.size() > 1 ? var / n : 0) + h2 / 3);

    Prediction pred;
    const Scene gs = load_scene(s.scene_path, [&] {
      std::vector<std::string> o = s.sets;
      for (const auto& [k, v] : groups[g].varied) o.push_back(k + "=" + v);
      return o;
    }());
    const double arrival = arrival_speed_m_s(gs);
    if (!by_exit) {
      pred.note = "no model prediction for the inflow search";
    } else if (est.empty()) {
      pred.note = "no bisection finished";
    } else if (s.keep != Keep::all) {
      pred.note = "no model prediction: the calibration reads the runs' frames (--keep all)";
    } else if (!study::exit_is_sampled(gs)) {
      pred.note = "no model prediction: a 3D slot's exit is not sampled (2D or a tube only)";
    } else {
      // Every run of this group (any seed) at the dense end of the first finished bracket.
      // The runs record their channel (the exit's centre and plane, a tube's axis); the searched
      // exit is checked against it.
      cg::ExitRegion region = study::scene_exit_region(gs);
      region.exit_width_m = common_dense;
      RegionGiven given;
      given.exit_width = true;
      given.exit_option = "the searched exit";
      cg::ReaderOptions ro;
      ro.dimension = gs.dimension;
      PileSampleSet set;
      try {
        for (const auto& [name, rec] : by_name) {
          bool in_group = rec.trajectory.size() > 0;
          for (const auto& [k, v] : groups[g].varied) {
            bool found = false;
            for (const auto& [k2, v2] : rec.varied) found |= k2 == k && v2 == v;
            in_group &= found;
          }
          bool at_dense = false;
          for (const auto& [k2, v2] : rec.varied)
            at_dense |= k2 == search_key && v2 == shown(common_dense);
          if (!in_group || !at_dense || rec.state != "dense") continue;
          add_pile_samples((fs::path(s.dir) / "runs" / rec.trajectory).string(), false, region,
                           given, ro, 0, set);
          ++pred.runs;
        }
      } catch (const std::exception& e) {  // a run's file that does not fit the search
        set = PileSampleSet{};
        pred.note = std::string("no model prediction: ") + e.what();
      }
      pred.frames = set.samples.size();
      if (pred.note.empty()) {
        try {
          theory::PileParameters start;
          start.dimension = gs.dimension;
          const theory::PileCalibration cal =
              theory::calibrate_pile(set.samples, common_dense, arrival, start);
          const auto dc = theory::critical_exit_size_with_error(
              cal, gs.inflow_rate_per_s, arrival, 2.5 * gs.radius_m, gs.width_m - gs.radius_m);
          const auto mx = theory::calibrated_maximum(cal);
          const MeasuredPeak peak = measured_peak_flux(set.kept);
          pred.made = true;
          pred.calibrated_at = common_dense;
          pred.d_c = dc.d_c_m;
          pred.d_c_error = dc.sigma_m;
          pred.q_max_model = mx.flux.q_max_per_s;
          pred.q_max_measured = peak.flux_per_s;
          pred.q_max_measured_error = peak.error_per_s;
          pred.measured_at_edge = peak.at_edge;
          if (!mx.sampled) pred.note = "the model's maximum lies outside the sampled pile heights";
          if (!std::isfinite(dc.sigma_m))
            pred.note += (pred.note.empty() ? "" : "; ") +
                         std::string(
                             "the predicted d_c's error is not determined: a fitted "
                             "law's parameter is not");
          if (peak.at_edge)
            pred.note +=
                (pred.note.empty() ? "" : "; ") +
                std::string("the measured peak is at the highest sampled pile: a lower bound");
        } catch (const std::exception& e) {
          pred.note = std::string("no model prediction: the calibration was refused: ") + e.what();
        }
      }
    }
    if (est.empty()) ++failed_groups;
    std::string label;
    for (const auto& [k, v] : groups[g].varied)
      label += (label.empty() ? "" : ", ") + k + " = " + v;
    if (label.empty()) label = "the scene";
    const bool exit_units = by_exit;
    auto shown_value = [&](double v) {
      if (!std::isfinite(v)) return std::string("(not determined)");
      return exit_units ? shown(v * 1e3, "%.2f") + " mm" : shown(v, "%.0f") + " /s";
    };
    // An undetermined error (infinite, theory/fit.hpp) is an empty cell and a JSON null.
    auto cell = [](double v) { return std::isfinite(v) ? shown(v) : std::string(); };
    if (!vm.count("json")) {
      std::printf("%s: ", label.c_str());
      if (est.empty())
        std::printf("no critical value (%s)\n", notes.c_str());
      else
        std::printf("simulated %s = %s +- %s (%zu seed%s, %zu runs)", by_exit ? "d_c" : "Q_c",
                    shown_value(mean).c_str(), shown_value(error).c_str(), est.size(),
                    est.size() == 1 ? "" : "s", runs);
      if (pred.made)
        std::printf(
            "; predicted %s +- %s (model calibrated at D = %s on %zu runs, %zu frames); "
            "Q_max at D = %s: model %.0f /s, measured %.0f +- %.0f /s",
            shown_value(pred.d_c).c_str(), shown_value(pred.d_c_error).c_str(),
            shown_value(pred.calibrated_at).c_str(), pred.runs, pred.frames,
            shown_value(pred.calibrated_at).c_str(), pred.q_max_model, pred.q_max_measured,
            pred.q_max_measured_error);
      if (!est.empty()) std::printf("\n");
      if (!notes.empty() && !est.empty()) std::printf("  note: %s\n", notes.c_str());
      if (!pred.note.empty()) std::printf("  model: %s\n", pred.note.c_str());
    }
    for (const auto& [k, v] : groups[g].varied) csv << v << ",";
    csv << shown(arrival) << "," << (est.empty() ? "" : shown(mean)) << ","
        << (est.empty() ? "" : shown(error)) << "," << est.size() << "," << per_seed << "," << runs
        << "," << (pred.made ? shown(pred.d_c) : "") << ","
        << (pred.made ? cell(pred.d_c_error) : "") << ","
        << (pred.made ? shown(pred.calibrated_at) : "") << ","
        << (pred.made ? shown(pred.q_max_model) : "") << ","
        << (pred.made ? shown(pred.q_max_measured) : "") << ","
        << (pred.made ? shown(pred.q_max_measured_error) : "") << ",\"" << notes + pred.note
        << "\"\n";
    json << (g ? "," : "") << "\n    {";
    for (const auto& [k, v] : groups[g].varied) json << "\"" << k << "\": \"" << v << "\", ";
    json << "\"arrival_m_s\": " << shown(arrival, "%.17g")
         << ", \"critical\": " << (est.empty() ? "null" : shown(mean, "%.17g"))
         << ", \"error\": " << (est.empty() ? "null" : shown(error, "%.17g"))
         << ", \"seeds_used\": " << est.size() << ", \"runs\": " << runs
         << ", \"predicted\": " << (pred.made ? shown(pred.d_c, "%.17g") : "null")
         << ", \"predicted_error\": " << (pred.made ? json_number(pred.d_c_error) : "null")
         << ", \"model_q_max_per_s\": " << (pred.made ? shown(pred.q_max_model, "%.17g") : "null")
         << ", \"measured_q_max_per_s\": "
         << (pred.made ? shown(pred.q_max_measured, "%.17g") : "null") << ", \"note\": \""
         << notes + pred.note << "\"}";
  }
  // Bisection steps: the ends (one step) and then one point per step, for the longest search.
  std::size_t steps = 0;
  for (const auto& sr : searches)
    steps = std::max(steps, sr.runs.size() > 0 ? sr.runs.size() - 1 : 0);
  json << "\n  ],\n  \"bisection_steps\": " << steps << "\n}\n";
  (void)base;
  try {
    io::write_text_file((fs::path(s.dir) / "critical.csv").string(), csv.str());
  } catch (const io::OutputError& e) {
    std::cerr << "granflow critical: output failed: " << e.what() << "\n";
    return exit_after_output_failure();
  }
  if (vm.count("json"))
    std::printf("%s", json.str().c_str());
  else
    std::printf("results: %s; every run: %s\n", (fs::path(s.dir) / "critical.csv").c_str(),
                (fs::path(s.dir) / "sweep.csv").c_str());
  return failed_groups > 0 ? 1 : 0;
}

}  // namespace granflow::app
