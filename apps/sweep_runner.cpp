#include "apps/sweep_runner.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <set>
#include <thread>
#include <vector>

#include "apps/child_process.hpp"
#include "apps/run_pool.hpp"
#include "coarsegrain/frame.hpp"
#include "dem/checkpoint.hpp"
#include "dem/continuation.hpp"
#include "dem/progress.hpp"
#include "dem/scene.hpp"
#include "io/output_file.hpp"
#include "study/keep_observables.hpp"
#include "study/run_analysis.hpp"

namespace fs = std::filesystem;

namespace granflow::app {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

std::string minutes_text(double s) {
  char b[48];
  if (s < 120)
    std::snprintf(b, sizeof b, "%.0f s", s);
  else if (s < 7200)
    std::snprintf(b, sizeof b, "%.1f min", s / 60);
  else
    std::snprintf(b, sizeof b, "%.1f h", s / 3600);
  return b;
}

// The overrides of one point: the user's, then the point's own (which win: an extended point
// sets run.duration_s even when the user set it), then one thread.
std::vector<std::string> point_overrides(const SweepSettings& s, const study::SweepPoint& p) {
  std::vector<std::string> own = p.overrides();
  std::vector<std::string> all;
  for (const auto& set : s.sets) {
    const std::string key = set.substr(0, set.find('='));
    bool replaced = false;
    for (const auto& o : own) replaced |= o.substr(0, o.find('=')) == key;
    if (!replaced) all.push_back(set);
  }
  all.insert(all.end(), own.begin(), own.end());
  all.push_back("run.threads=1");
  return all;
}

}  // namespace

namespace {
Scene point_scene(const std::string& scene_path, const std::vector<std::string>& sets,
                  const study::SweepPoint& p) {
  SweepSettings s;
  s.sets = sets;
  return load_scene(scene_path, point_overrides(s, p));
}
}  // namespace

std::string sweep_point_key(const std::string& scene_path, const std::vector<std::string>& sets,
                            const study::SweepPoint& p) {
  return study::hex_key(study::scene_key(point_scene(scene_path, sets, p)));
}

SweepRunner::SweepRunner(SweepSettings settings, const std::atomic<int>* stop_request)
    : s_(std::move(settings)), stop_(stop_request) {}

SweepRunner::Prepared SweepRunner::prepare(const study::SweepPoint& p) const {
  Prepared r;
  r.point = p;
  const Scene scene = point_scene(s_.scene_path, s_.sets, p);  // read once: key and duration
  r.key = study::hex_key(study::scene_key(scene));
  r.duration_s = scene.duration_s;
  r.name = p.label() + "_" + r.key.substr(0, 8);
  const std::string runs = (fs::path(s_.dir) / "runs").string();
  r.trajectory = (fs::path(runs) / (r.name + ".h5")).string();
  r.log = (fs::path(runs) / (r.name + ".log")).string();
  r.record = (fs::path(runs) / (r.name + ".row")).string();
  return r;
}

void SweepRunner::check(const std::vector<study::SweepPoint>& points) const {
  for (const auto& p : points) {
    try {
      (void)load_scene(s_.scene_path, point_overrides(s_, p));
    } catch (const SceneError& e) {
      throw SceneError("sweep point " + p.label() + ": " + e.what());
    }
  }
}

std::vector<std::string> SweepRunner::run_arguments(const Prepared& p) const {
  const std::string checkpoint = checkpoint_path(p.trajectory);
  // Not quiet: the run's plain progress lines (one per 10 s of wall time) go to its log, where
  // the sweep reads how far it is.
  // A run that may be extended keeps its end, which the longer run continues.
  const bool may_extend = s_.extend_undecided_to_s > p.duration_s;
  if (fs::exists(checkpoint)) {
    std::vector<std::string> a{"run", "--restart", checkpoint};
    if (may_extend) a.push_back("--end-checkpoint");
    return a;
  }
  std::vector<std::string> a{"run"};
  if (may_extend) a.push_back("--end-checkpoint");
  if (!s_.scene_path.empty()) a.push_back(s_.scene_path);
  for (const auto& o : point_overrides(s_, p.point)) {
    a.push_back("--set");
    a.push_back(o);
  }
  a.insert(a.end(), {"-o", p.trajectory});
  return a;
}

study::PointRecord SweepRunner::analysed(const Prepared& p, double wall_s,
                                         double stored_pile_height_m) const {
  const Scene scene = load_scene(s_.scene_path, point_overrides(s_, p.point));
  const study::RunAnalysis a =
      study::analyse_run(p.trajectory, scene, s_.rule, stored_pile_height_m);
  study::PointRecord r;
  r.name = p.name;
  r.scene_key = p.key;
  r.scene_key_version = study::kSceneKeyVersion;
  r.varied = p.point.varied;
  r.seed = p.point.seed;
  r.state = study::to_string(a.state.state);
  r.reason = a.state.reason;
  r.duration_s = scene.duration_s;
  r.window_from_s = a.state.window_from_s;
  r.window_to_s = a.state.window_to_s;
  r.outflow_per_s = a.state.outflow.value;
  r.outflow_stderr_per_s = a.state.outflow.error;
  r.inflow_per_s = a.state.inflow.value;
  r.inflow_stderr_per_s = a.state.inflow.error;
  r.growth_per_s = a.state.growth.value;
  r.growth_stderr_per_s = a.state.growth.error;
  r.final_count = a.state.final_count;
  r.pile_height_m = a.pile_height_m;
  r.wall_time_s = wall_s;
  r.steps = a.steps;
  r.trajectory = fs::path(p.trajectory).filename().string();
  r.rule = study::describe_rule(s_.rule);
  return r;
}

void SweepRunner::apply_keep(const Prepared& p, study::PointRecord& r) const {
  if (s_.keep == Keep::observables) {
    study::drop_frames(p.trajectory);
  } else if (s_.keep == Keep::none) {
    fs::remove(p.trajectory);
    r.trajectory.clear();
  }
}

bool SweepRunner::continue_from_end(const Prepared& p, const Prepared& q) const {
  const std::string end = end_checkpoint_path(p.trajectory);
  if (!fs::exists(end) || fs::exists(q.record) || fs::exists(checkpoint_path(q.trajectory)))
    return false;
  try {
    std::vector<std::string> o = point_overrides(s_, q.point);
    o.push_back("output.file=" + q.trajectory);
    prepare_continuation(p.trajectory, load_scene(s_.scene_path, o));
    return true;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "granflow sweep: %s cannot continue %s (%s): it runs from t = 0\n",
                 q.name.c_str(), p.name.c_str(), e.what());
    return false;
  }
}

study::PointRecord SweepRunner::reanalysed(const Prepared& p, const study::PointRecord& was,
                                           SweepOutcome& out) const {
  if (was.run_status != "complete") return was;  // a guard's stop has no state to derive again
  if (was.trajectory.empty() || !fs::exists(p.trajectory)) {
    std::fprintf(stderr, "granflow sweep: %s: its file was not kept; its row stands as stored\n",
                 p.name.c_str());
    return was;
  }
  study::PointRecord now;
  try {
    now = analysed(p, was.wall_time_s, was.pile_height_m);
    now.cpu_time_s = was.cpu_time_s;
  } catch (const cg::TrajectoryError& e) {
    std::fprintf(stderr, "granflow sweep: %s cannot be analysed again (%s); its row stands\n",
                 p.name.c_str(), e.what());
    return was;
  }
  ++out.reanalysed;
  if (now.state == was.state && now.reason == was.reason &&
      now.pile_height_m == was.pile_height_m) {
    if (now.rule != was.rule) study::write_record(p.record, now);  // the rule kept from now on
    return now;
  }
  if (now.state != was.state) ++out.changed_state;
  std::fprintf(stderr, "granflow sweep: %s analysed again: %s, was %s (%s)\n", p.name.c_str(),
               now.state.c_str(), was.state.c_str(), now.reason.c_str());
  study::write_record(p.record, now);
  return now;
}

void SweepRunner::tell_old_keys() {
  told_old_keys_ = true;
  std::size_t old = 0;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(fs::path(s_.dir) / "runs", ec)) {
    if (e.path().extension() != ".row") continue;
    try {
      if (study::read_record(e.path().string()).scene_key_version < study::kSceneKeyVersion) ++old;
    } catch (const std::exception&) {
      // An unreadable record is reported when its point comes up.
    }
  }
  if (old > 0)
    std::fprintf(stderr,
                 "granflow sweep: %zu finished run(s) in %s were keyed by an older scene-key "
                 "version (< %d: before the automatic time step was part of the key); they are "
                 "kept but not reused, and their points run again\n",
                 old, (fs::path(s_.dir) / "runs").string().c_str(), study::kSceneKeyVersion);
}

void SweepRunner::keep_row(const study::PointRecord& r) {
  records_[r.name] = r;
  write_tables();
}

void SweepRunner::write_tables() const {
  std::vector<study::PointRecord> rows;
  for (const auto& name : order_)
    if (const auto it = records_.find(name); it != records_.end()) rows.push_back(it->second);
  study::write_sweep_csv((fs::path(s_.dir) / "sweep.csv").string(), rows, s_.table);
  study::write_sweep_h5((fs::path(s_.dir) / "sweep.h5").string(), rows, s_.table);
}

SweepOutcome SweepRunner::run(std::vector<study::SweepPoint> points, const FollowUp& follow_up) {
  SweepOutcome out;
  out.planned = points.size();
  fs::create_directories(fs::path(s_.dir) / "runs");
  if (!told_old_keys_) tell_old_keys();
  std::vector<Prepared> prepared;
  for (const auto& p : points) {
    prepared.push_back(prepare(p));
    if (std::find(order_.begin(), order_.end(), prepared.back().name) == order_.end())
      order_.push_back(prepared.back().name);
  }
  std::map<std::size_t, study::PointRecord> done;  // by point index, for the table's order
  std::vector<std::size_t> pending;
  std::size_t resumed = 0;
  // The longer run of an undecided point (--extend-undecided), scheduled after the point.
  std::set<std::string> extension_names;
  // Continued from the point's end when it kept one (it just ran), else from t = 0.
  const auto extension = [&](const Prepared& p, double duration_s) {
    study::SweepPoint longer = p.point;
    const double t = std::min(2 * duration_s, s_.extend_undecided_to_s);
    char v[32];
    std::snprintf(v, sizeof v, "%.12g", t);
    // An extension of an extension replaces its duration (given twice, the scene refuses it).
    std::erase_if(longer.varied, [](const auto& kv) { return kv.first == "run.duration_s"; });
    longer.varied.emplace_back("run.duration_s", v);
    prepared.push_back(prepare(longer));
    order_.push_back(prepared.back().name);
    extension_names.insert(prepared.back().name);
    const bool continued = continue_from_end(p, prepared.back());
    fs::remove(end_checkpoint_path(p.trajectory));
    return std::string(v) + (continued ? " s, continuing its end" : " s");
  };
  // A final record asks the caller what to run next: those points join `prepared`, and the
  // admission below reuses or schedules them as it does the first ones.
  const auto follow = [&](const study::PointRecord& r) {
    if (!follow_up) return;
    for (const auto& q : follow_up(r)) {
      prepared.push_back(prepare(q));
      if (std::find(order_.begin(), order_.end(), prepared.back().name) == order_.end())
        order_.push_back(prepared.back().name);
    }
  };
  // Reused when its record exists (same resolved scene), else pending.
  std::size_t admitted = 0;
  const auto admit = [&](std::size_t i) {
    const Prepared p = prepared[i];  // a copy: an extension or a follow-up grows the vector
    if (fs::exists(p.record)) {
      try {
        study::PointRecord r = study::read_record(p.record);
        if (r.scene_key == p.key) {
          if (s_.reanalyse)
            r = reanalysed(p, r, out);
          else if (r.run_status == "complete" && r.rule.empty())
            ++out.unrecorded_rule;
          else if (r.run_status == "complete" && r.rule != study::describe_rule(s_.rule))
            ++out.other_rule;
          done[i] = r;
          records_[r.name] = r;
          ++out.reused;
          // Finished undecided before, with a longer run now allowed: the admission meets the
          // extension next (reused too if it ran, else pending).
          // A run the guard stopped is not extended: it would stop again where it did.
          if (s_.extend_undecided_to_s > r.duration_s && r.state == "undecided" &&
              r.run_status == "complete")
            std::fprintf(stderr, "granflow sweep: %s was undecided: extended to %s\n",
                         p.name.c_str(), extension(p, r.duration_s).c_str());
          else
            follow(r);
          fs::remove(end_checkpoint_path(p.trajectory));  // left by a sweep stopped just after it
          return;
        }
      } catch (const std::exception& e) {
        std::fprintf(stderr, "granflow sweep: %s; the point runs again\n", e.what());
      }
    }
    if (fs::exists(checkpoint_path(p.trajectory))) ++resumed;
    pending.push_back(i);
  };
  while (admitted < prepared.size()) admit(admitted++);
  auto table_rows = [&] {
    out.rows.clear();
    out.extended = 0;
    for (const auto& [i, r] : done) {
      out.rows.push_back(r);
      out.extended += extension_names.count(r.name);
    }
  };
  const std::unique_ptr<RunPool> pool = make_run_pool(s_.jobs);
  std::fprintf(stderr,
               "granflow sweep: %zu point%s in %s: %zu finished before (reused), %zu to run "
               "(%zu continue from their checkpoints), %s\n",
               prepared.size(), prepared.size() == 1 ? "" : "s", s_.dir.c_str(), out.reused,
               pending.size(), resumed, pool->describe().c_str());
  if (out.reused > 0) write_tables();

  // A point continued from its checkpoint: its log is appended to, and its rate is that of
  // this leg, from where the checkpoint left it; its wall time counts the earlier legs.
  struct Running {
    std::size_t index;
    Clock::time_point started;
    std::uintmax_t log_from = 0;  // the log's size at the start: this leg's lines follow it
    double start_fraction = 0;    // of the point's duration, done in earlier legs
    double wall_before_s = 0;     // wall seconds of the earlier legs (0 where unrecorded)
    double cpu_before_s = 0;      // CPU seconds of the earlier legs (NaN where unrecorded)
  };
  auto starting = [&](std::size_t i) {
    Running r{i, Clock::now()};
    std::error_code ec;
    const std::uintmax_t size = fs::file_size(prepared[i].log, ec);
    r.log_from = ec ? 0 : size;
    const std::string checkpoint = checkpoint_path(prepared[i].trajectory);
    if (fs::exists(checkpoint)) {
      try {
        const Checkpoint ck = read_checkpoint(checkpoint);
        r.start_fraction = std::clamp(ck.sim_time_s / prepared[i].duration_s, 0.0, 1.0);
        r.wall_before_s = std::max(0.0, ck.wall_time_s);
        r.cpu_before_s = ck.cpu_time_s >= 0 ? ck.cpu_time_s : std::nan("");
      } catch (const CheckpointError&) {
        // The run refuses it and says why in its log; the point's progress counts from zero.
      }
    }
    return r;
  };
  std::map<long, Running> running;  // by ticket: the point's index in `prepared`
  std::size_t next = 0;
  bool stopping = false;
  double cost_wall_s = 0, cost_sim_s = 0;  // of the points finished in this session
  const Clock::time_point start = Clock::now();
  Clock::time_point last_progress = start;
  const bool tty = isatty(STDERR_FILENO) != 0;
  const double progress_every_s = tty ? 2.0 : 60.0;
  bool progress_shown = false;

  auto clear_progress = [&] {
    if (tty && progress_shown) std::fprintf(stderr, "\r\033[K");
    progress_shown = false;
  };
  auto show_progress = [&] {
    if (s_.quiet) return;
    double remaining_sim = 0;
    for (std::size_t k = next; k < pending.size(); ++k)
      remaining_sim += prepared[pending[k]].duration_s;
    // A running point's share done, from the last progress line of this leg in its log
    // ("t = ... (P%)"); until there is one, what its checkpoint held.
    auto done_fraction = [&](const Running& r) {
      const std::string line = last_line(prepared[r.index].log, "t = ", r.log_from);
      const auto open = line.find('(');
      return open == std::string::npos ? r.start_fraction
                                       : std::atof(line.c_str() + open + 1) / 100;
    };
    // Of what this leg has to do, the share done: a rate is trusted past 5% of it.
    auto leg_fraction = [&](const Running& r, double f) {
      return r.start_fraction < 1 ? (f - r.start_fraction) / (1 - r.start_fraction) : 1.0;
    };
    // Wall seconds per simulated second: of the points finished here, else of the running
    // ones so far (a first estimate that dense points, which slow as their piles grow, beat).
    double per_sim = cost_sim_s > 0 ? cost_wall_s / cost_sim_s : 0;
    if (per_sim == 0) {
      double w = 0, t = 0;
      for (const auto& [ticket, r] : running) {
        const double f = done_fraction(r);
        if (leg_fraction(r, f) > 0.05)
          w += seconds_since(r.started), t += (f - r.start_fraction) * prepared[r.index].duration_s;
      }
      if (t > 0) per_sim = w / t;
    }
    bool known = per_sim > 0 || remaining_sim == 0;
    double running_left = 0;
    std::string now;
    for (const auto& [ticket, r] : running) {
      const double f = done_fraction(r);
      const double elapsed = seconds_since(r.started);
      now += (now.empty() ? "" : ", ") + prepared[r.index].point.label() + " (" +
             std::to_string(static_cast<int>(100 * f)) + "%)";
      if (leg_fraction(r, f) > 0.05)
        running_left += eta_seconds(1.0, r.start_fraction, f, elapsed);  // at this leg's rate
      else if (per_sim > 0)
        running_left += std::max(
            0.0, prepared[r.index].duration_s * (1 - r.start_fraction) * per_sim - elapsed);
      else
        known = false;
    }
    // Pending points at the cost per simulated second of those finished so far.
    const std::string eta =
        known ? minutes_text((remaining_sim * per_sim + running_left) / pool->slots())
              : std::string("after the first point");
    clear_progress();
    std::fprintf(stderr, "sweep: %zu/%zu done, running %s; ETA %s%s", done.size(), prepared.size(),
                 now.empty() ? "none" : now.c_str(), eta.c_str(), tty ? "" : "\n");
    progress_shown = tty;
  };

  while (next < pending.size() || !running.empty()) {
    if (stop_ && stop_->load() != 0 && !stopping) {
      stopping = true;
      out.stop_signal = stop_->load();
      clear_progress();
      std::fprintf(stderr, "granflow sweep: stopping; each running point writes its checkpoint\n");
      pool->stop_all();
    }
    while (!stopping && !out.output_failed &&
           running.size() < static_cast<std::size_t>(pool->slots()) && next < pending.size()) {
      const std::size_t i = pending[next++];
      pool->start(static_cast<long>(i), run_arguments(prepared[i]), prepared[i].log);
      running[static_cast<long>(i)] = starting(i);
    }
    if (running.empty()) break;
    const std::optional<FinishedRun> finished = pool->poll();
    if (!finished) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      if (seconds_since(last_progress) >= progress_every_s) {
        show_progress();
        last_progress = Clock::now();
      }
      continue;
    }
    const auto it = running.find(finished->ticket);
    if (it == running.end()) continue;
    const Running r = it->second;
    running.erase(it);
    const Prepared p = prepared[r.index];  // a copy: an extended point grows `prepared`
    const double leg_wall = seconds_since(r.started);
    const double wall = r.wall_before_s + leg_wall;  // the point's, over all its legs
    const double cpu = r.cpu_before_s + finished->cpu_s;
    const int code = finished->code;
    clear_progress();
    std::string line;
    try {
      if (code == 0) {
        study::PointRecord rec = analysed(p, wall, -1);
        rec.cpu_time_s = cpu;
        // The longer run is prepared before --keep thins this one's file: it continues it.
        const bool extend = s_.extend_undecided_to_s > p.duration_s && rec.state == "undecided";
        const std::string extended_to = extend ? extension(p, p.duration_s) : "";
        fs::remove(end_checkpoint_path(p.trajectory));
        apply_keep(p, rec);
        study::write_record(p.record, rec);
        done[r.index] = rec;
        ++out.ran;
        cost_wall_s += leg_wall;
        cost_sim_s += p.duration_s * (1 - r.start_fraction);
        char b[160];
        std::snprintf(b, sizeof b, ": %s, outflow %.4g +- %.2g /s, growth %.4g +- %.2g /s, %s",
                      rec.state.c_str(), rec.outflow_per_s, rec.outflow_stderr_per_s,
                      rec.growth_per_s, rec.growth_stderr_per_s, minutes_text(wall).c_str());
        line = b;
        if (extend)
          line += "; extended to " + extended_to;
        else
          follow(rec);
      } else if (code == 3) {
        study::PointRecord rec;
        rec.name = p.name;
        rec.scene_key = p.key;
        rec.scene_key_version = study::kSceneKeyVersion;
        rec.varied = p.point.varied;
        rec.seed = p.point.seed;
        rec.run_status = "stopped by the stability guard";
        rec.reason = last_line(p.log, "status: ");
        rec.duration_s = p.duration_s;
        rec.wall_time_s = wall;
        rec.cpu_time_s = cpu;
        rec.trajectory = fs::path(p.trajectory).filename().string();
        study::write_record(p.record, rec);
        done[r.index] = rec;
        ++out.ran;
        line = ": stopped by the stability guard (" + rec.reason + "); " + p.log;
        follow(rec);
      } else if (stopping && (code == 130 || code == 143)) {
        ++out.interrupted;
        line = ": interrupted; continues from " + checkpoint_path(p.trajectory);
      } else if (code == 5) {
        out.output_failed = true;
        line = ": output failed: " + last_line(p.log);
      } else {
        ++out.failed;
        line = ": failed (exit status " + std::to_string(code) + "): " + last_line(p.log) +
               "; its log: " + p.log;
      }
      if (code == 0 || code == 3) keep_row(done[r.index]);
    } catch (const io::OutputError& e) {
      out.output_failed = true;
      line = std::string(": output failed: ") + e.what();
    } catch (const cg::TrajectoryError& e) {
      ++out.failed;
      line = std::string(": its trajectory cannot be read: ") + e.what();
      fs::remove(end_checkpoint_path(p.trajectory));
    }
    if (!s_.quiet || code != 0)
      std::fprintf(stderr, "[%zu/%zu] %s%s%s\n", done.size(), prepared.size(),
                   p.point.label().c_str(),
                   finished->where.empty() ? "" : (" on " + finished->where).c_str(), line.c_str());
    if (out.output_failed && !stopping) {
      stopping = true;
      pool->stop_all();
    }
    while (admitted < prepared.size()) admit(admitted++);  // extensions and follow-ups
  }
  clear_progress();
  // Points reused after the last run finished (a search's next points, found finished) are in
  // no table written so far.
  if (!out.output_failed) {
    try {
      write_tables();
    } catch (const io::OutputError& e) {
      out.output_failed = true;
      std::fprintf(stderr, "granflow sweep: output failed: %s\n", e.what());
    }
  }
  table_rows();
  if (out.other_rule + out.unrecorded_rule > 0)
    std::fprintf(stderr,
                 "granflow sweep: %zu reused row(s) were classified by another rule than this "
                 "command's, %zu by one their record did not keep (made before 2026-12-21); "
                 "their states stand as stored: --reanalyse classifies them by this rule\n",
                 out.other_rule, out.unrecorded_rule);
  return out;
}

}  // namespace granflow::app
