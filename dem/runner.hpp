// The run itself, one scene from set-up to summary: Runner<D, Normal, Tangential, WallT> owns
// the channel, the simulation, the inflow, the observers and the output, and steps them. Its
// instantiations (three laws each way, three geometries) are split over run_planar.cpp,
// run_slab.cpp and run_tube.cpp, so that they compile side by side; run_scene (run_driver.cpp)
// picks one. Only those files include this header.
#pragma once

#include <omp.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <memory>
#include <numeric>
#include <ostream>
#include <sstream>
#include <type_traits>
#include <variant>

#include "dem/channel.hpp"
#include "dem/checkpoint.hpp"
#include "dem/contact_laws.hpp"
#include "dem/continuation.hpp"
#include "dem/h5md_writer.hpp"
#include "dem/inflow.hpp"
#include "dem/law_registry.hpp"
#include "dem/overlap_diagnosis.hpp"
#include "dem/progress.hpp"
#include "dem/run_driver.hpp"
#include "dem/scene_geometry.hpp"
#include "dem/scene_resolve.hpp"
#include "dem/simulation.hpp"
#include "dem/time_grid.hpp"
#include "io/adaptive_team.hpp"
#include "io/cpu_time.hpp"
#include "io/output_file.hpp"

namespace granflow::run_detail {

// Steps between progress-line updates (the line itself throttles to its interval in seconds).
constexpr std::int64_t kProgressEvery = 1024;

inline std::string fmt(double x) {
  std::ostringstream o;
  o.precision(4);
  o << x;
  return o.str();
}

// WallT: flat patches for the slot channel, walls of revolution for the tube (channel.hpp).
template <int D, class Normal, class Tangential, class WallT = Wall<D>>
class Runner {
 public:
  Runner(const Scene& s, Normal normal, Tangential tangential, const RunOptions& opt)
      : s_(s),
        opt_(opt),
        channel_(build_channel<D, WallT>(s)),
        sim_(normal, tangential, sim_config(s), channel_.walls),
        inflow_(inflow_config(s, channel_), grain_spec(s), s.seed) {
    energy_ref_ = Vec<D>::Zero();
    min_radius_ = s.min_radius();
    expected_impact_speed_ = expected_impact_speed(s);
  }

  RunSummary run() {
    RunSummary out;
    out.dt_s = s_.dt_s;
    wall_start_ = std::chrono::steady_clock::now();
    cpu_start_s_ = io::process_cpu_seconds();
    std::unique_ptr<H5mdWriter> writer;
    if (opt_.write_output) {
      std::vector<double> lo(D), hi(D);
      for (int a = 0; a < D; ++a) {
        lo[a] = channel_.lo[a];
        hi[a] = channel_.hi[a];
      }
      lo[1] = -s_.removal_depth_m;
      const std::size_t cap = s_.capacity > 0 ? static_cast<std::size_t>(s_.capacity) : 1024;
      partial_ = io::partial_path(s_.output_file);
      try {
        if (!opt_.restart_from.empty()) {
          restore(opt_.restart_from, writer);
        } else {
          writer = std::make_unique<H5mdWriter>(
              partial_, D, cap, lo, hi, given_ini(s_), resolved_ini(s_),
              s_.slots_by_id ? SlotLayout::by_id : SlotLayout::compact);
          writer->set_channel(channel_geometry(s_));
        }
      } catch (const io::OutputError& e) {
        if (!opt_.restart_from.empty()) throw;  // the partial is the run's own: keep it
        std::remove(partial_.c_str());          // it holds nothing yet
        throw io::OutputError("writing '" + partial_ + "': " + e.what() + " ('" + s_.output_file +
                              "' is untouched)");
      }
    }
    writer_ = writer.get();
    try {
      return run_with(writer, out);
    } catch (const io::OutputError& e) {
      if (writer) writer->abandon();
      throw io::OutputError("writing '" + partial_ + "': " + e.what() +
                            " (the run stopped at t = " + fmt(sim_.time()) +
                            " s; what was written before is in '" + partial_ + "', and '" +
                            s_.output_file + "' is untouched)");
    }
  }

 private:
  RunSummary run_with(std::unique_ptr<H5mdWriter>& writer, RunSummary& out) {
    // A continued run's ETA is at this leg's own rate, from where the checkpoint left it.
    Progress progress(s_.duration_s, opt_.progress ? s_.progress_interval_s : 0.0, stderr,
                      sim_.time(), wall_before_s_);
    const double particle_steps_before = particle_steps_;
    const double dt = s_.dt_s;
    const auto per = [&](double interval_s) {
      return std::max<std::int64_t>(1, static_cast<std::int64_t>(std::llround(interval_s / dt)));
    };
    const std::int64_t boundary_every = per(s_.boundary_interval_s);
    const std::int64_t total_steps = static_cast<std::int64_t>(std::llround(s_.duration_s / dt));
    // Output happens on grids of simulated time (time_grid.hpp): frames, and the observers. An
    // observer at the frame interval is sampled with the frames (write_frame), into
    // observables/; one at another interval on its own grid, into series/.
    const TimeGrid frames(s_.frame_interval_s, dt);
    for (Observer& o : observers_) {
      const double interval_s = s_.*o.interval_s;
      o.at_frames = interval_s > 0 && s_.frame_interval_s > 0 && interval_s == s_.frame_interval_s;
      o.grid = o.at_frames ? TimeGrid() : TimeGrid(interval_s, dt);
    }
    constexpr Sampling own = Sampling::own_interval;

    if (!restored_) {
      sim_.prime();
      write_frame();
    }
    std::int64_t removed_since_pass = 0;
    const std::int64_t half = total_steps / 2;
    // A run continued from a shorter one's end (continuation.hpp) starts at or past its own
    // half-way mark, which the shorter run placed elsewhere: count the removals up to it.
    if (restored_ && sim_.step_count() >= half) {
      const double t_half = (static_cast<double>(half) + 0.5) * dt;
      removed_at_half_ = std::count_if(removal_times_.begin(), removal_times_.end(),
                                       [t_half](double t) { return t < t_half; });
    }
    // run.threads = 0: the team size is chosen as the run goes (adaptive_team.hpp), between the
    // cores this process may use and one; a given run.threads is kept.
    // OMP_NUM_THREADS, where set, bounds the team (ctest runs tests side by side at one each).
    const bool adaptive = s_.threads == 0;
    const int full_team = std::min(affinity_cores(), omp_get_max_threads());
    AdaptiveTeam team(adaptive ? full_team : 1);
    auto last_checkpoint = std::chrono::steady_clock::now();
    // The parts of the run outside the engine, each acting at its own steps, in this order
    // within a step: the boundary pass (removal and its log, the lost-grain check, inflow), the
    // guard, the observers, the frame writer, the half-way mark of the outflow rate, the
    // progress line with checkpoints and stop requests. The engine runs uninterrupted to the
    // nearest next step of any of them; adding a part is a row here.
    struct Part {
      std::function<std::int64_t(std::int64_t)> next;  // the first step after k it acts at
      std::function<bool(std::int64_t)> act;           // at step k; false stops the run
    };
    const auto every = [](std::int64_t n) {
      return [n](std::int64_t k) { return (k / n + 1) * n; };
    };
    std::vector<Part> parts;
    parts.push_back({every(boundary_every), [&](std::int64_t k) {
                       if (k % boundary_every != 0) return true;
                       const std::int64_t r = remove_outflow();
                       removed_since_pass += r;
                       removed_since_outflow_ += r;
                       removed_since_frame_ += r;
                       check_lost();
                       inflow_.pass(sim_, sim_.time(), removed_since_pass, energy_in_, energy_ref_);
                       removed_since_pass = 0;
                       warn_if_inflow_lags();
                       return true;
                     }});
    if (s_.guard_enabled)
      parts.push_back({every(s_.guard_interval_steps), [&](std::int64_t k) {
                         if (k % s_.guard_interval_steps == 0) guard();
                         return true;
                       }});
    for (const Observer& o : observers_)
      parts.push_back({[&o](std::int64_t k) { return o.grid.next_after(k); },
                       [this, &o, own](std::int64_t k) {
                         if (o.grid.due(k)) (this->*o.sample)(own);
                         return true;
                       }});
    parts.push_back({[&](std::int64_t k) { return frames.next_after(k); },
                     [&](std::int64_t k) {
                       if (frames.due(k) || k == total_steps) write_frame();
                       return true;
                     }});
    parts.push_back({[&](std::int64_t k) { return k < half ? half : total_steps; },
                     [&](std::int64_t k) {
                       if (k == half) removed_at_half_ = removed_;
                       return true;
                     }});
    parts.push_back({every(kProgressEvery), [&](std::int64_t k) {
                       if (k % kProgressEvery != 0) return true;
                       progress.update(sim_.time(), sim_.particles().size(), outflow_rate_);
                       const bool stop =
                           opt_.stop_request && opt_.stop_request->load() != 0 && k < total_steps;
                       const auto now = std::chrono::steady_clock::now();
                       const bool due =
                           s_.checkpoint_interval_s > 0 && k < total_steps &&
                           std::chrono::duration<double>(now - last_checkpoint).count() >=
                               s_.checkpoint_interval_s;
                       // The checkpoint holds the state after every event of step k; taking it
                       // changes nothing, so a run with checkpoints is the run without them.
                       if (writer_ && (stop || due)) {
                         write_checkpoint_now();
                         last_checkpoint = now;
                       }
                       if (!stop) return true;
                       // A last frame off the frame grid: the restarted run cuts it off again
                       // (the checkpoint recorded the frames before it).
                       if (!frames.due(k)) write_frame();
                       out.interrupted = true;
                       if (writer_) out.checkpoint = checkpoint_path(s_.output_file);
                       return false;
                     }});
    try {
      bool stopped = false;
      for (std::int64_t k = sim_.step_count(); k < total_steps && !stopped;) {
        std::int64_t next = total_steps;
        for (const Part& part : parts) next = std::min(next, part.next(k));
        if (adaptive) omp_set_num_threads(team.threads());
        const auto advance_start = std::chrono::steady_clock::now();
        sim_.advance(next - k);
        const double work =
            static_cast<double>(next - k) * static_cast<double>(sim_.particles().size());
        // Below the parallel threshold both teams run the same serial loop: nothing to learn.
        if (sim_.particles().size() >= kParallelThreshold)
          team.record(
              work, std::chrono::duration<double>(std::chrono::steady_clock::now() - advance_start)
                        .count());
        particle_steps_ += work;
        k = next;
        for (const Part& part : parts)
          if (!part.act(k)) {
            stopped = true;
            break;
          }
      }
      out.status = out.interrupted ? "interrupted at t = " + fmt(sim_.time()) + " s (step " +
                                         std::to_string(sim_.step_count()) + ")"
                                   : "complete";
    } catch (const StabilityError& e) {
      out.status = e.what();
      out.stopped_by_guard = true;
    }
    progress.finish(sim_.time(), sim_.particles().size(), outflow_rate_);
    if (adaptive) omp_set_num_threads(full_team);  // as found, for a next run in this process
    if (team.switches() > 0 && opt_.log)
      *opt_.log << "granflow: the thread team changed size " << team.switches()
                << (team.switches() == 1 ? " time" : " times") << ", between " << full_team
                << " threads and one, as the other cores' load changed (run.threads = 0; set it "
                   "to fix the team)\n";
    if (writer_) writer_->set_status(out.status);
    const bool complete = !out.interrupted && !out.stopped_by_guard;
    if (writer_ && complete && opt_.keep_end_checkpoint)
      write_checkpoint_now(end_checkpoint_path(s_.output_file));

    out.steps = sim_.step_count();
    out.sim_time_s = sim_.time();
    const double leg_wall_s = leg_wall_time_s();
    out.wall_time_s = wall_before_s_ + leg_wall_s;
    out.cpu_time_s = cpu_before_s_ + leg_cpu_time_s();
    out.particles = sim_.particles().size();
    out.inserted = inflow_.inserted();
    out.removed = removed_;
    const double t_half = out.sim_time_s - half * dt;
    out.outflow_rate_per_s =
        t_half > 0 ? static_cast<double>(removed_ - removed_at_half_) / t_half : 0.0;
    out.outflow_rate_stderr_per_s = block_stderr(half * dt, out.sim_time_s, 8);
    out.achieved_inflow_per_s = achieved_rate();
    out.queued = inflow_.queued();
    out.max_overlap_over_radius = max_overlap_seen_;
    out.kinetic_energy_J = sim_.kinetic_energy();
    out.particle_steps_per_s =
        (particle_steps_ - particle_steps_before) / std::max(leg_wall_s, 1e-9);
    out.frames = writer_ ? writer_->frames() : 0;
    if (!out.stopped_by_guard && s_.inflow_rate_per_s > 0) {
      const double want = s_.inflow_rate_per_s;
      if (out.achieved_inflow_per_s < 0.99 * want)
        warn("inflow achieved " + fmt(out.achieved_inflow_per_s) + " grains/s of the set " +
             fmt(want) + " /s (" + fmt(out.queued) + " still queued, " +
             std::to_string(inflow_.failed_attempts()) + " failed placements)");
    }
    if (writer) {
      writer->close();
      if (out.interrupted) {
        out.output_path = partial_;
      } else {
        io::commit_partial(partial_, s_.output_file);
        out.output_path = s_.output_file;
        std::remove(checkpoint_path(s_.output_file).c_str());  // the run it could continue is done
        if (!opt_.keep_end_checkpoint)  // one from an earlier run of this output is not this one's
          std::remove(end_checkpoint_path(s_.output_file).c_str());
      }
    }
    return out;
  }

  // Everything of the run that a checkpoint saves: the engine, the inflow, this driver's
  // counters and accumulators, and how far each series of the trajectory is written.
  void visit_state(StateArchive& a, H5mdWriter::Counts& c) {
    sim_.visit_state(a);
    inflow_.visit_state(a);
    a.value("run.energy_initial", energy_initial_);
    a.value("run.energy_in", energy_in_);
    a.value("run.energy_out", energy_out_);
    a.value("run.max_overlap_seen", max_overlap_seen_);
    a.value("run.top_speed_passed", top_speed_passed_);
    a.value("run.particle_steps", particle_steps_);
    a.value("run.removed", removed_);
    a.items("run.removal_times", removal_times_);
    a.value("run.removed_since_outflow", removed_since_outflow_);
    a.value("run.removed_since_frame", removed_since_frame_);
    a.value("run.last_frame_step", last_frame_step_);
    a.value("run.last_outflow_step", last_outflow_step_);
    a.value("run.removed_at_half", removed_at_half_);
    a.value("run.outflow_rate", outflow_rate_);
    a.value("run.warned_queue", warned_queue_);
    a.value("writer.frames", c.frames);
    a.value("writer.outflow_rows", c.outflow_rows);
    a.value("writer.contact_frames", c.contact_frames);
    a.value("writer.contact_rows", c.contact_rows);
    a.value("writer.last_contacts", c.last_contacts);
    a.items("writer.series_rows", c.series_rows);
    std::string names;
    for (const auto& n : c.series) names += n + "\n";
    std::vector<char> bytes(names.begin(), names.end());
    a.items("writer.series_names", bytes);
    if (a.restoring()) {
      c.series.clear();
      std::string n;
      for (char ch : bytes) {
        if (ch != '\n') {
          n += ch;
        } else {
          c.series.push_back(n);
          n.clear();
        }
      }
      if (c.series.size() != c.series_rows.size())
        throw CheckpointError("checkpoint: the series names and their row counts disagree");
    }
  }

  void write_checkpoint_now() { write_checkpoint_now(checkpoint_path(s_.output_file)); }
  void write_checkpoint_now(const std::string& path) {
    writer_->flush();  // the trajectory on disk holds every row the checkpoint counts
    StateArchive a(StateArchive::Mode::save);
    H5mdWriter::Counts c = writer_->counts();
    visit_state(a, c);
    write_checkpoint(path, s_, partial_, sim_.time(), wall_before_s_ + leg_wall_time_s(),
                     cpu_before_s_ + leg_cpu_time_s(), a);
  }

  void restore(const std::string& path, std::unique_ptr<H5mdWriter>& writer) {
    Checkpoint ck = read_checkpoint(path);
    if (ck.trajectory != partial_)
      throw CheckpointError("checkpoint '" + path + "' continues '" + ck.trajectory +
                            "', but this run writes '" + partial_ + "'");
    H5mdWriter::Counts c;
    visit_state(ck.state, c);
    writer = std::make_unique<H5mdWriter>(partial_, D, c);
    restored_ = true;
    wall_before_s_ = std::max(0.0, ck.wall_time_s);  // unrecorded (< 0): this leg's only
    cpu_before_s_ = std::max(0.0, ck.cpu_time_s);
  }

  double leg_cpu_time_s() const { return io::process_cpu_seconds() - cpu_start_s_; }

  double leg_wall_time_s() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start_).count();
  }

  static SimulationConfig<D> sim_config(const Scene& s) {
    SimulationConfig<D> c;
    c.dt_s = s.dt_s;
    c.gravity_m_s2 = Vec<D>::Zero();
    c.gravity_m_s2[1] = -s.g_m_s2;
    c.skin_m = s.skin_m;
    c.velocity_prediction = s.velocity_prediction;
    c.integrator = s.integrator == "gear5" ? Integrator::gear5 : Integrator::velocity_verlet;
    return c;
  }
  static typename Inflow<D>::Config inflow_config(const Scene& s, const Channel<D, WallT>& ch) {
    typename Inflow<D>::Config c;
    c.rate_per_s = s.inflow_rate_per_s;
    c.speed_m_s = s.inflow_speed_m_s;
    c.band_lo = ch.lo;
    c.band_hi = ch.hi;
    c.band_lo[1] = s.height_m - s.band_height_m;
    c.max_attempts = s.max_attempts;
    c.fixed_n = s.fixed_n;
    c.disc_radius_m = ch.disc_radius_m;
    c.disc_x_m = ch.axis_x_m;
    c.disc_z_m = ch.axis_z_m;
    return c;
  }

  double achieved_rate() const {
    const double t_rate = inflow_.fixed_mode() ? inflow_.fixed_mode_since_s() : sim_.time();
    return t_rate > 0 ? static_cast<double>(inflow_.inserted_by_rate()) / t_rate : 0.0;
  }

  void warn(const std::string& msg) {
    if (opt_.log) *opt_.log << "granflow: warning: " << msg << "\n";
  }

  // Standard error of the outflow rate over [t0, t1] from `blocks` equal blocks; blocks much
  // longer than a grain's passage through the exit are close to independent.
  double block_stderr(double t0, double t1, int blocks) const {
    if (!(t1 > t0) || removal_times_.empty()) return std::numeric_limits<double>::quiet_NaN();
    std::vector<double> counts(blocks, 0.0);
    const double w = (t1 - t0) / blocks;
    for (double t : removal_times_)
      if (t >= t0 && t < t1) counts[std::min(blocks - 1, static_cast<int>((t - t0) / w))] += 1;
    double mean = 0, var = 0;
    for (double c : counts) mean += c / w;
    mean /= blocks;
    for (double c : counts) var += (c / w - mean) * (c / w - mean);
    return std::sqrt(var / (blocks - 1) / blocks);
  }

  std::int64_t remove_outflow() {
    auto& p = sim_.particles();
    std::int64_t n = 0;
    const double y_remove = -s_.removal_depth_m;
    for (std::size_t i = p.size(); i-- > 0;) {
      if (p.x[i][1] >= y_remove) continue;
      const double m = 1.0 / p.inv_mass[i];
      energy_out_ += 0.5 * m * p.v[i].squaredNorm() +
                     0.5 * squared_norm(p.w[i]) / p.inv_inertia[i] -
                     m * sim_.config().gravity_m_s2.dot(p.x[i] - energy_ref_);
      if (writer_) writer_->append_outflow(p.id[i], sim_.step_count(), sim_.time(), p.v[i].data());
      removal_times_.push_back(sim_.time());
      sim_.remove_particle(i);
      ++n;
    }
    removed_ += n;
    return n;
  }

  // A centre beyond a side wall, the lid or (3D) a front/back wall or the tube has crossed it.
  void check_lost() {
    const auto& p = sim_.particles();
    for (std::size_t i = 0; i < p.size(); ++i) {
      const Vec<D>& x = p.x[i];
      // Below the exit plane a grain has left through the exit and is no longer confined.
      bool out = x[1] > channel_.hi[1];
      if (x[1] >= channel_.lo[1]) {
        out = out || x[0] < channel_.lo[0] || x[0] > channel_.hi[0];
        if constexpr (D == 3) {
          out = out || x[2] < channel_.lo[2] || x[2] > channel_.hi[2];
          if constexpr (std::is_same_v<WallT, RevolvedWall>) {
            const double dx = x[0] - channel_.axis_x_m, dz = x[2] - channel_.axis_z_m;
            out = out || dx * dx + dz * dz > channel_.disc_radius_m * channel_.disc_radius_m;
          }
        }
      }
      if (out) {
        std::ostringstream o;
        o << "grain id " << p.id[i] << " crossed a wall: centre at (";
        for (int a = 0; a < D; ++a) o << (a ? ", " : "") << x[a];
        o << ") m at t = " << sim_.time() << " s, speed " << p.v[i].norm()
          << " m/s; run.dt_s = " << s_.dt_s << " s is too large for this impact or the contact "
          << "too soft (" << advice() << ")";
        throw StabilityError(o.str());
      }
    }
  }

  double largest_safe_dt(double speed) const {
    const double m = grain_spec(s_).mass(min_radius_);
    const double v = std::max(speed, kMinImpactSpeed);
    return std::min(sim_.normal().contact_time(0.5 * m, v) / s_.min_steps_per_contact,
                    s_.max_step_travel_fraction * min_radius_ / v);
  }

  // The speed the advice of the guard is computed at: the scene's largest expected impact
  // speed, or the top speed of the last check that passed if it was higher. Not the speed of
  // the check that failed: a run blowing up reaches hundreds of m/s, and a dt safe there
  // says nothing about the scene.
  double advice_speed() const { return std::max(expected_impact_speed_, top_speed_passed_); }
  std::string advice() const {
    std::ostringstream o;
    o << "largest safe dt at the speed the run had reached before (" << advice_speed()
      << " m/s): " << round_down_6(largest_safe_dt(advice_speed())) << " s";
    return o.str();
  }

  void guard() {
    const auto& p = sim_.particles();
    double vmax2 = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (!all_finite(p.x[i]) || !all_finite(p.v[i]) || !all_finite(p.w[i])) {
        std::ostringstream o;
        o << "non-finite state of grain id " << p.id[i] << " at t = " << sim_.time() << " s (step "
          << sim_.step_count() << "); last frame written is still valid; "
          << "reduce run.dt_s (now " << s_.dt_s << " s; " << advice() << ")";
        throw StabilityError(o.str());
      }
      vmax2 = std::max(vmax2, p.v[i].squaredNorm());
    }
    const double vmax = std::sqrt(vmax2);
    // Overlaps first, so the summary reports the overlap of the check that failed.
    const ContactStats cs = sim_.contact_stats();
    max_overlap_seen_ = std::max(max_overlap_seen_, cs.max_overlap_over_radius);
    if (vmax * s_.dt_s > s_.max_step_travel_fraction * min_radius_) {
      std::ostringstream o;
      o << "a grain moves " << vmax * s_.dt_s / min_radius_ << " R per step (speed " << vmax
        << " m/s, dt " << s_.dt_s << " s) at t = " << sim_.time()
        << " s, above guard.max_step_travel_fraction = " << s_.max_step_travel_fraction
        << "; largest overlap now " << cs.max_overlap_over_radius << " R; " << advice();
      throw StabilityError(o.str());
    }
    if (cs.max_overlap_over_radius > s_.max_overlap_fraction) {
      std::ostringstream o;
      // The largest grains press the deepest overlap per radius (xi / R grows as R^(1/5)).
      const double r = s_.max_radius(), m = grain_spec(s_).mass(r), v = advice_speed();
      OverlapFacts facts;
      facts.found_over_radius = cs.max_overlap_over_radius;
      facts.wall_impact_over_radius = sim_.normal().max_overlap(m, v) / r;
      facts.pair_impact_over_radius = sim_.normal().max_overlap(0.5 * m, v) / r;
      facts.speed_m_s = v;
      o << "overlap " << cs.max_overlap_over_radius << " R at t = " << sim_.time()
        << " s exceeds guard.max_overlap_fraction = " << s_.max_overlap_fraction << "; "
        << explain_overlap(facts) << " (dt " << s_.dt_s << " s; " << advice() << ")";
      throw StabilityError(o.str());
    }
    const double e_now =
        sim_.kinetic_energy() + sim_.potential_energy(energy_ref_) + cs.elastic_energy_J;
    const double budget = energy_initial_ + energy_in_ - energy_out_;
    const double excess = (e_now - budget) / std::max(std::abs(budget), 1e-30);
    if (excess > s_.energy_growth_tolerance) {
      std::ostringstream o;
      o << "energy grew: mechanical + elastic energy " << e_now << " J exceeds what was put in ("
        << budget << " J) by " << 100 * excess << "% at t = " << sim_.time()
        << " s (guard.energy_growth_tolerance = " << s_.energy_growth_tolerance
        << "); the integration is unstable at dt = " << s_.dt_s << " s; " << advice();
      throw StabilityError(o.str());
    }
    top_speed_passed_ = std::max(top_speed_passed_, vmax);
  }

  void observe(const char* name, const char* unit, double value, Sampling sampling) {
    if (writer_)
      writer_->append_observable(name, unit, sim_.step_count(), sim_.time(), value, sampling);
  }

  // The outflow rate: on its own grid, over the time since its previous sample; with the
  // frames, over the time since the previous frame (NaN at the first frame, which has none).
  void observe_outflow(Sampling sampling) {
    const std::int64_t k = sim_.step_count();
    if (sampling == Sampling::own_interval) {
      outflow_rate_ = static_cast<double>(removed_since_outflow_) /
                      (static_cast<double>(k - last_outflow_step_) * s_.dt_s);
      last_outflow_step_ = k;
      removed_since_outflow_ = 0;
      observe("outflow_rate", "s-1", outflow_rate_, sampling);
      return;
    }
    const double rate = k > last_frame_step_
                            ? static_cast<double>(removed_since_frame_) /
                                  (static_cast<double>(k - last_frame_step_) * s_.dt_s)
                            : std::numeric_limits<double>::quiet_NaN();
    if (k > last_frame_step_) outflow_rate_ = rate;
    observe("outflow_rate", "s-1", rate, sampling);
  }

  void observe_counts(Sampling sampling) {
    observe("particle_count", "", static_cast<double>(sim_.particles().size()), sampling);
    observe("inserted_count", "", static_cast<double>(inflow_.inserted()), sampling);
    observe("removed_count", "", static_cast<double>(removed_), sampling);
    observe("inflow_queue", "", inflow_.queued(), sampling);
    observe("achieved_inflow_rate", "s-1", achieved_rate(), sampling);
  }

  void observe_energy(Sampling sampling) {
    const double ke = sim_.kinetic_energy(), pe = sim_.potential_energy(energy_ref_);
    const double el = sim_.contact_stats().elastic_energy_J;
    observe("kinetic_energy", "J", ke, sampling);
    observe("potential_energy", "J", pe, sampling);
    observe("elastic_energy", "J", el, sampling);
    // Dissipated energy by balance: what came in, less what left and what is still there.
    observe("energy_dissipated", "J", energy_initial_ + energy_in_ - energy_out_ - ke - pe - el,
            sampling);
  }

  void observe_contacts(Sampling sampling) {
    const ContactStats cs = sim_.contact_stats();
    observe("max_overlap_over_radius", "", cs.max_overlap_over_radius, sampling);
    observe("mean_contacts_per_particle", "", cs.mean_contacts_per_particle, sampling);
    const double m = grain_spec(s_).mass(min_radius_);
    const double tc =
        sim_.normal().contact_time(0.5 * m, std::max(cs.max_approach_speed_m_s, kMinImpactSpeed));
    observe("dt_over_t_contact", "", s_.dt_s / tc, sampling);
  }

  // The observers at the frame interval, at the frame about to be written: a row per frame,
  // the same steps.
  void observe_at_frame() {
    for (const Observer& o : observers_)
      if (o.at_frames) (this->*o.sample)(Sampling::at_frames);
    removed_since_frame_ = 0;
    last_frame_step_ = sim_.step_count();
  }

  void write_frame() {
    observe_at_frame();
    if (!writer_) return;
    const auto& p = sim_.particles();
    const std::size_t n = p.size();
    // Slots in id order, so a grain keeps its slot between frames while no one leaves.
    std::vector<std::uint32_t> order(n);
    std::iota(order.begin(), order.end(), 0u);
    std::sort(order.begin(), order.end(), [&](auto a, auto b) { return p.id[a] < p.id[b]; });
    constexpr int sc = SpinTraits<D>::components;
    FrameBuffers slots(n, D, sc, 0.0);
    for (std::size_t k = 0; k < n; ++k) {
      const auto i = order[k];
      for (int a = 0; a < D; ++a) {
        slots.position[k * D + a] = p.x[i][a];
        slots.velocity[k * D + a] = p.v[i][a];
      }
      if constexpr (D == 2) {
        slots.angular_velocity[k] = p.w[i];
      } else {
        for (int a = 0; a < 3; ++a) slots.angular_velocity[k * 3 + a] = p.w[i][a];
      }
      slots.radius[k] = p.radius[i];
      slots.mass[k] = 1.0 / p.inv_mass[i];
      slots.id[k] = p.id[i];
    }
    const FrameData f = slots.view(sim_.step_count(), sim_.time(), D, sc);
    writer_->write_frame(f);
    if (s_.output_contacts) {
      const auto cs = sim_.contacts();
      std::vector<std::int64_t> a(cs.size()), b(cs.size());
      std::vector<double> fo(cs.size() * D), br(cs.size() * D);
      for (std::size_t k = 0; k < cs.size(); ++k) {
        a[k] = cs[k].id;
        b[k] = cs[k].other;
        for (int d = 0; d < D; ++d) {
          fo[k * D + d] = cs[k].force[d];
          br[k * D + d] = cs[k].branch[d];
        }
      }
      writer_->write_contacts(f.step, f.time_s, cs.size(), a.data(), b.data(), fo.data(),
                              br.data());
    }
  }

  // Once per run: the insertion band cannot take the rate (its queue keeps growing).
  void warn_if_inflow_lags() {
    if (!warned_queue_ &&
        inflow_.queued() > std::max(10.0, 0.05 * s_.inflow_rate_per_s * sim_.time())) {
      warned_queue_ = true;
      warn("inflow cannot keep up: " + fmt(inflow_.queued()) +
           " grains queued at t = " + fmt(sim_.time()) +
           " s (the insertion band is crowded; raise inflow.band_height_m or lower "
           "inflow.rate_per_s)");
    }
  }

  const Scene& s_;
  const RunOptions& opt_;
  Channel<D, WallT> channel_;
  Simulation<D, Normal, Tangential, WallT> sim_;
  Inflow<D> inflow_;
  H5mdWriter* writer_ = nullptr;
  std::string partial_;
  bool restored_ = false;  // continued from a checkpoint
  // Wall time: this leg's from its start; the earlier legs' from the checkpoint continued.
  std::chrono::steady_clock::time_point wall_start_ = std::chrono::steady_clock::now();
  double wall_before_s_ = 0;
  double cpu_start_s_ = 0, cpu_before_s_ = 0;  // the process's CPU seconds; earlier legs'
  // The run loop's own state between event steps (a checkpoint saves it).
  std::int64_t removed_since_outflow_ = 0, removed_at_half_ = 0;
  std::int64_t removed_since_frame_ = 0, last_frame_step_ = 0, last_outflow_step_ = 0;
  // The observers, each a part with its own interval (a scene key): sampled with the frames
  // when that is the frame interval (observables/), else on its own grid (series/). Adding an
  // observer is a row here, its sample function above and its interval key.
  struct Observer {
    double Scene::*interval_s;
    void (Runner::*sample)(Sampling);
    bool at_frames = false;  // set at the start of the run loop, with the grid
    TimeGrid grid;
  };
  std::array<Observer, 4> observers_{
      {{&Scene::outflow_interval_s, &Runner::observe_outflow, false, TimeGrid()},
       {&Scene::count_interval_s, &Runner::observe_counts, false, TimeGrid()},
       {&Scene::energy_interval_s, &Runner::observe_energy, false, TimeGrid()},
       {&Scene::contacts_interval_s, &Runner::observe_contacts, false, TimeGrid()}}};
  double outflow_rate_ = 0.0;
  bool warned_queue_ = false;
  Vec<D> energy_ref_;
  double min_radius_ = 0;
  double energy_initial_ = 0, energy_in_ = 0, energy_out_ = 0;
  double max_overlap_seen_ = 0;
  double expected_impact_speed_ = 0, top_speed_passed_ = 0;  // m/s, for the guard's advice
  double particle_steps_ = 0;
  std::int64_t removed_ = 0;
  std::vector<double> removal_times_;
};

// The scene's laws, dispatched once (std::visit) to the Runner compiled for them.
template <int D, class WallT>
RunSummary run_with_laws(const Scene& s, const RunOptions& opt, const NormalLaw& normal,
                         const TangentialLaw& tangential) {
  return std::visit(
      [&](const auto& n, const auto& t) -> RunSummary {
        using N = std::decay_t<decltype(n)>;
        using T = std::decay_t<decltype(t)>;
        return Runner<D, N, T, WallT>(s, n, t, opt).run();
      },
      normal, tangential);
}

}  // namespace granflow::run_detail
