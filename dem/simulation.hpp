// The time-stepping core: neighbours > forces > integrate, for one dimension and one pair of
// contact laws chosen at compile time. It coordinates its parts: the contact kernel
// (contact_kernel.hpp), the springs of a law with history (contact_history.hpp; an empty store
// for the others), the integrators (fused velocity Verlet here, Gear in gear_integrator.hpp) and
// the thread plan (thread_plan.hpp). A law without tangential force or history compiles to a
// loop without them; boundaries, observers and output live outside (run_driver.cpp).
//
// Integration is velocity Verlet. The forces depend on velocities (damping, friction), which at
// the force evaluation of step n+1 are not known yet: they are predicted as
// v~ = v_n + dt a_n (Groot & Warren, J. Chem. Phys. 107, 4423 (1997), lambda = 1), a first-order
// prediction with O(dt^2) error, so the velocity-dependent force is O(dt^2) accurate; the final
// half kick then uses that force. The same holds for spins.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "dem/contact_history.hpp"
#include "dem/contact_kernel.hpp"
#include "dem/contact_laws.hpp"
#include "dem/force_blocks.hpp"
#include "dem/gear_integrator.hpp"
#include "dem/neighbour_list.hpp"
#include "dem/particles.hpp"
#include "dem/planar_kick_drift.hpp"
#include "dem/spatial_kick_drift.hpp"
#include "dem/state_archive.hpp"
#include "dem/thread_plan.hpp"
#include "dem/walls.hpp"

namespace granflow {

// The time integrator, chosen once per run (advance() dispatches before its loops).
enum class Integrator {
  velocity_verlet,  // second order, symplectic for conservative forces; the default
  gear5,            // Gear's 6-value predictor-corrector (gear_integrator.hpp)
};

template <int D>
struct SimulationConfig {
  double dt_s = 1e-7;
  Vec<D> gravity_m_s2 = Vec<D>::Zero();
  double skin_m = 2e-4;
  // Velocity used by velocity-dependent forces: v_{n+1/2} + (2 lambda - 1) (dt/2) a_n, i.e.
  // v_n + lambda dt a_n (Groot & Warren 1997). 1: first-order prediction of v_{n+1} (default);
  // 0.5: the half-step velocity, as LAMMPS's velocity Verlet uses.
  double velocity_prediction = 1.0;
  Integrator integrator = Integrator::velocity_verlet;
};

// Snapshot of contact quantities, computed on demand (not in the hot loop).
struct ContactStats {
  double max_overlap_over_radius = 0.0;
  double max_approach_speed_m_s = 0.0;  // largest xi_dot among current contacts
  double elastic_energy_J = 0.0;
  std::size_t particle_contacts = 0;
  std::size_t wall_contacts = 0;
  double mean_contacts_per_particle = 0.0;  // each pair counts for both, each wall contact once
};

// WallT: the walls' geometry, one type per simulation (flat patches, walls.hpp, or surfaces of
// revolution, revolved_wall.hpp), so the wall kernel has no branch on the kind of wall.
template <int D, class Normal, class Tangential, class WallT = Wall<D>>
class Simulation {
 public:
  static constexpr int dim = D;
  using normal_law = Normal;
  using tangential_law = Tangential;

  Simulation(Normal normal, Tangential tangential, SimulationConfig<D> config,
             std::vector<WallT> walls = {})
      : kernel_(normal, tangential, config.dt_s),
        cfg_(config),
        walls_(std::move(walls)),
        nl_(config.skin_m) {}

  Particles<D>& particles() { return p_; }
  const Particles<D>& particles() const { return p_; }
  const std::vector<WallT>& walls() const { return walls_; }
  const NeighbourList<D>& neighbours() const { return nl_; }
  const Normal& normal() const { return kernel_.normal(); }
  const Tangential& tangential() const { return kernel_.tangential(); }
  const ContactKernel<D, Normal, Tangential, WallT>& kernel() const { return kernel_; }
  const SimulationConfig<D>& config() const { return cfg_; }
  double time() const { return time_s_; }
  std::int64_t step_count() const { return step_; }
  double dt() const { return cfg_.dt_s; }

  // A new particle starts with its weight as force, so its first half kick is right (it is
  // inserted without overlaps).
  void add_particle(const Vec<D>& x, const Vec<D>& v, double radius, double mass, double inertia,
                    std::int64_t id) {
    p_.add(x, v, radius, mass, inertia, id);
    p_.f.back() = mass * cfg_.gravity_m_s2;
    if (cfg_.integrator == Integrator::gear5) gear_.add(p_, p_.size() - 1, cfg_.dt_s);
    lists_dirty_ = true;
  }
  void remove_particle(std::size_t i) {
    p_.swap_remove(i);
    gear_.swap_remove(i);
    lists_dirty_ = true;
  }

  // Computes the forces of the current state; call once before the first step (and after
  // setting particles by hand).
  void prime() {
    rebuild();
    predict_velocities(0.0);
    block_forces();
    double unused = 0.0;
    sum_kick_drift(0.0, 0.0, false, unused);
    if (cfg_.integrator == Integrator::gear5) gear_.start(p_, cfg_.dt_s);
  }

  void step() { advance(1); }

  // `steps` velocity-Verlet steps in one parallel region. Per step: the block pair loop, then
  // one per-particle pass that sums the forces, gives the second half kick and, unless it is the
  // last step, the next step's half kick and drift with its displacement check; two barriers per
  // step. Each thread leaves its largest displacement in its own slot and every thread reads all
  // slots after the barrier, so the rebuild decision needs no extra synchronisation.
  void advance(std::int64_t steps) {
    if (steps <= 0) return;
    if (cfg_.integrator == Integrator::gear5) {
      advance_gear(steps);
      return;
    }
    const double dt = cfg_.dt_s, h = 0.5 * dt;
    const auto [dirty, limit2] = prepare_advance();
    const auto legs = [&, dirty = dirty, limit2 = limit2] {
      double& my_slot = threads_.displacement_slot();
      double busy_s = 0.0;
      drift(dt, h, !dirty, my_slot);
      ThreadPlan::team_barrier();
      for (std::int64_t s = 0; s < steps; ++s) {
        if ((s == 0 && dirty) || threads_.largest_displacement2() > limit2) {
#pragma omp single
          {
            rebuild();
            predict_velocities(h);
          }
        }
        forces_kick_drift(h, dt, s + 1 < steps, my_slot, busy_s);
        ThreadPlan::team_barrier();
      }
      threads_.record_busy_time(busy_s);
    };
    run_team(legs);
    threads_.update_speeds(blocks_);
    step_ += steps;
    time_s_ = time0_s_ + static_cast<double>(step_ - step0_) * dt;  // no drift from summing dt
  }

  // Saves or restores everything that changes during a run (checkpoints): the particles, the
  // neighbour lists as built (so the restored run sums its forces in the same order), contact
  // history, Gear's derivatives, the predicted velocities and the clock. The block split is
  // rebuilt from the lists; it never changes a result (ForceBlocks::plan).
  void visit_state(StateArchive& a) {
    a.items("sim.x", p_.x);
    a.items("sim.v", p_.v);
    a.items("sim.f", p_.f);
    a.items("sim.w", p_.w);
    a.items("sim.tau", p_.tau);
    a.items("sim.radius", p_.radius);
    a.items("sim.inv_mass", p_.inv_mass);
    a.items("sim.inv_inertia", p_.inv_inertia);
    a.items("sim.id", p_.id);
    nl_.visit_state(a);
    a.value("sim.time", time_s_);
    a.value("sim.time0", time0_s_);
    a.value("sim.step", step_);
    a.value("sim.step0", step0_);
    a.value("sim.lists_dirty", lists_dirty_);
    a.items("sim.vp", predicted_v_);
    a.items("sim.wp", predicted_w_);
    gear_.visit_state(a);
    history_.visit_state(a);
    if (a.restoring()) {
      blocks_.build(p_.size(), nl_.first, nl_.second, nl_.wall_begin);
      threads_.forget_speeds();
      threads_.plan(blocks_);
      accumulator_.assign(blocks_.buffer_size(), Accumulator{});
    }
  }

  void set_time(double t_s, std::int64_t step) {
    time_s_ = time0_s_ = t_s;
    step_ = step0_ = step;
  }

  double kinetic_energy() const {
    double e = 0.0;
    for (std::size_t i = 0; i < p_.size(); ++i)
      e += 0.5 *
           (p_.v[i].squaredNorm() / p_.inv_mass[i] + squared_norm(p_.w[i]) / p_.inv_inertia[i]);
    return e;
  }
  // Potential energy in gravity, relative to the plane through `reference` normal to g.
  double potential_energy(const Vec<D>& reference) const {
    double e = 0.0;
    for (std::size_t i = 0; i < p_.size(); ++i)
      e -= cfg_.gravity_m_s2.dot(p_.x[i] - reference) / p_.inv_mass[i];
    return e;
  }

  // Brings the lists up to date after insertions or removals (between steps).
  void refresh_lists() {
    if (!lists_dirty_) return;
    rebuild();
    // Re-ordered particles: per-pair results are re-evaluated with the current velocities (the
    // next step evaluates everything afresh anyway).
    predicted_v_ = p_.v;
    if constexpr (Tangential::has_force) predicted_w_ = p_.w;
  }

  ContactStats contact_stats() {
    refresh_lists();
    ContactStats s;
    const std::size_t n = p_.size();
    for (std::size_t q = 0; q < nl_.first.size(); ++q) {
      const auto i = nl_.first[q], j = nl_.second[q];
      const Vec<D> d = p_.x[i] - p_.x[j];
      const double sum = p_.radius[i] + p_.radius[j];
      const double r2 = d.squaredNorm();
      if (r2 >= sum * sum) continue;
      const double r = std::sqrt(r2);
      const double xi = sum - r;
      s.max_overlap_over_radius =
          std::max(s.max_overlap_over_radius, xi / std::min(p_.radius[i], p_.radius[j]));
      s.max_approach_speed_m_s =
          std::max(s.max_approach_speed_m_s, -(d / r).dot(p_.v[i] - p_.v[j]));
      s.elastic_energy_J += normal().elastic_energy(xi);
      ++s.particle_contacts;
    }
    for (std::size_t i = 0; i < n; ++i) {
      for (auto e = nl_.wall_begin[i]; e < nl_.wall_begin[i + 1]; ++e) {
        const Vec<D> d = p_.x[i] - walls_[nl_.wall_entry[e]].closest_point(p_.x[i]);
        const double r2 = d.squaredNorm();
        if (r2 >= p_.radius[i] * p_.radius[i]) continue;
        const double r = std::sqrt(r2);
        const double xi = p_.radius[i] - r;
        s.max_overlap_over_radius = std::max(s.max_overlap_over_radius, xi / p_.radius[i]);
        s.max_approach_speed_m_s = std::max(s.max_approach_speed_m_s, -(d / r).dot(p_.v[i]));
        s.elastic_energy_J += normal().elastic_energy(xi);
        ++s.wall_contacts;
      }
    }
    if (n > 0)
      s.mean_contacts_per_particle =
          (2.0 * static_cast<double>(s.particle_contacts) + static_cast<double>(s.wall_contacts)) /
          static_cast<double>(n);
    return s;
  }

  // Force on each wall from the particles (N), summed in a fixed order.
  std::vector<Vec<D>> wall_forces() {
    refresh_lists();
    std::vector<Vec<D>> out(walls_.size(), Vec<D>::Zero());
    for (std::size_t i = 0; i < p_.size(); ++i)
      for (auto e = nl_.wall_begin[i]; e < nl_.wall_begin[i + 1]; ++e)
        out[nl_.wall_entry[e]] -= kernel_.template wall<false>(inputs(), history_, i, e).force;
    return out;
  }

  // Every contact of the current state with the force of the last evaluation: pairs (force on
  // the first body, branch vector r_i - r_j) and wall contacts (force on the grain, branch
  // vector r_i - contact point, other = -1 - wall index). For the contact stress.
  struct ContactRecord {
    std::int64_t id, other;
    Vec<D> force, branch;
  };
  std::vector<ContactRecord> contacts() {
    refresh_lists();
    std::vector<ContactRecord> out;
    for (std::size_t q = 0; q < nl_.first.size(); ++q) {
      const auto i = nl_.first[q], j = nl_.second[q];
      const Vec<D> d = p_.x[i] - p_.x[j];
      const double sum = p_.radius[i] + p_.radius[j];
      if (d.squaredNorm() >= sum * sum) continue;
      Vec<D> spring = Vec<D>::Zero();  // a copy: reporting must not stretch the springs
      if constexpr (Tangential::has_history) spring = history_.pair(q);
      out.push_back(
          {p_.id[i], p_.id[j], kernel_.template pair<false>(inputs(), i, j, &spring).force, d});
    }
    for (std::size_t i = 0; i < p_.size(); ++i)
      for (auto e = nl_.wall_begin[i]; e < nl_.wall_begin[i + 1]; ++e) {
        const Vec<D> c = walls_[nl_.wall_entry[e]].closest_point(p_.x[i]);
        if ((p_.x[i] - c).squaredNorm() >= p_.radius[i] * p_.radius[i]) continue;
        out.push_back({p_.id[i], -1 - static_cast<std::int64_t>(nl_.wall_entry[e]),
                       kernel_.template wall<false>(inputs(), history_, i, e).force, p_.x[i] - c});
      }
    return out;
  }

  std::size_t listed_pairs() const {
    return nl_.first.size();
  }

  std::size_t neighbour_builds() const {
    return nl_.builds();
  }
  // The radius every particle had at the last list build (the paper laws' kernel then takes its
  // equal-radii path), 0 where they differ.
  double common_radius() const {
    return nl_.common_radius();
  }

 private:
  using Kernel = ContactKernel<D, Normal, Tangential, WallT>;
  using Accumulator = typename Kernel::Accumulator;

  ContactInputs<D, WallT> inputs() const {
    return {p_, predicted_v_.data(), predicted_w_.data(), nl_, walls_};
  }

  void rebuild() {
    const typename Kernel::History::Saved springs = history_.save(nl_);
    gear_.permute(nl_.build(p_, walls_, true));
    blocks_.build(p_.size(), nl_.first, nl_.second, nl_.wall_begin);
    threads_.plan(blocks_);
    // Zero between steps: the per-particle pass zeroes each entry as it reads it.
    accumulator_.assign(blocks_.buffer_size(), Accumulator{});
    history_.restore(springs, nl_, p_.id);
    predicted_v_.resize(p_.size());
    if constexpr (Tangential::has_force) predicted_w_.resize(p_.size());
    lists_dirty_ = false;
  }

  // Velocities at the force evaluation: v_{n+1/2} + (dt/2) a_n = v_n + dt a_n (h = dt/2).
  // Orphaned loops: inside advance()'s parallel region they are shared among the threads,
  // called outside one (prime(), after a rebuild) they run on the calling thread. The largest
  // squared displacement since the last build of this thread's particles goes to `my_max_disp2`.
  // With valid lists (check_displacement) the loop runs over the force blocks, so each thread
  // drifts the particles whose forces it will compute; after insertions or removals the blocks
  // are stale and it runs over the particles.
  void drift(double dt, double h, bool check_displacement, double& my_max_disp2) {
    const std::size_t n = p_.size();
    const double extra = 2 * cfg_.velocity_prediction - 1;  // see SimulationConfig
    const Vec<D>* ref = nl_.reference_positions().data();
    double m = 0.0;
    auto one = [&](std::size_t i) {
      const Vec<D> dv = (h * p_.inv_mass[i]) * p_.f[i];
      p_.v[i] += dv;
      p_.x[i] += dt * p_.v[i];
      predicted_v_[i] = p_.v[i] + extra * dv;
      const Spin<D> dw = (h * p_.inv_inertia[i]) * p_.tau[i];
      p_.w[i] += dw;
      if constexpr (Tangential::has_force) predicted_w_[i] = p_.w[i] + extra * dw;
    };
    if (check_displacement) {
      const auto [b0, b1] = ThreadPlan::my_blocks(blocks_);
      for (std::uint32_t b = b0; b < b1; ++b) {
        for (std::size_t i = blocks_.rows_begin(b); i < blocks_.rows_end(b); ++i) {
          one(i);
          m = std::max(m, (p_.x[i] - ref[i]).squaredNorm());
        }
      }
    } else {
#pragma omp for schedule(static) nowait
      for (std::size_t i = 0; i < n; ++i) one(i);
    }
    my_max_disp2 = m;
  }

  void predict_velocities(double h) {
    const std::size_t n = p_.size();
    const double e = (2 * cfg_.velocity_prediction - 1) * h;
    for (std::size_t i = 0; i < n; ++i) {
      predicted_v_[i] = p_.v[i] + (e * p_.inv_mass[i]) * p_.f[i];
      if constexpr (Tangential::has_force)
        predicted_w_[i] = p_.w[i] + (e * p_.inv_inertia[i]) * p_.tau[i];
    }
  }

  // Per block (force_blocks.hpp): its pairs and its rows' walls into its buffer slice, counting
  // the contacts for the next split. Every loop of the step gives a thread the same run of
  // blocks, balanced by work (ForceBlocks::plan), so a thread reads and writes mostly the
  // particles it integrated itself (a dynamic schedule, which would not change any sum either,
  // cost more in cache-line transfers than it gained in balance).
  void block_forces() {
    const auto [b0, b1] = ThreadPlan::my_blocks(blocks_);
    for (std::uint32_t b = b0; b < b1; ++b) block_force(b);
      // The per-particle sums read other threads' slices.
#pragma omp barrier
  }

  // The velocity-Verlet step's force pass and per-particle pass fused by block: a particle is
  // integrated as soon as the blocks that reach it are done, while its slice and state are
  // still in cache. This thread's particles that a slice of another thread's block reaches (the
  // first few of its run, ForceBlocks::reach_before) are read by that thread's pair loop and
  // wait for the barrier. Same operations in the same order as the two passes: same results.
  void forces_kick_drift(double h, double dt, bool and_drift, double& my_max_disp2,
                         double& busy_s) {
    const auto [b0, b1] = ThreadPlan::my_blocks(blocks_);
    const std::uint32_t shared_end = b0 < b1 ? blocks_.reach_before(b0) : 0;
    double m = 0.0;
    const bool timed = threads_.timed();
    const double start_s = timed ? ThreadPlan::wall_clock_s() : 0.0;
    for (std::uint32_t b = b0; b < b1; ++b) {
      block_force(b);
      const std::uint32_t r0 = std::max(blocks_.rows_begin(b), shared_end);
      if (r0 < blocks_.rows_end(b))
        kick_drift_rows(b, r0, blocks_.rows_end(b), h, dt, and_drift, m);
    }
    if (timed) busy_s += ThreadPlan::wall_clock_s() - start_s;
    ThreadPlan::team_barrier();
    for (std::uint32_t b = b0; b < b1 && blocks_.rows_begin(b) < shared_end; ++b)
      kick_drift_rows(b, blocks_.rows_begin(b), std::min(blocks_.rows_end(b), shared_end), h, dt,
                      and_drift, m);
    my_max_disp2 = m;
  }

  void block_force(std::uint32_t b) {
    kernel_.block(inputs(), blocks_, accumulator_.data(), history_, b);
  }

  // What both integrators need before their parallel region: whether the lists are stale, the
  // rebuild threshold (half the skin, squared), sized buffers and slots, the team planned.
  struct AdvanceSetup {
    bool dirty;
    double limit2;
  };
  // An advance's steps on the planned team, or, for a team of one, on this thread without
  // entering a parallel region: libgomp's region of one thread still ends with a futex call,
  // and a run advances a few dozen steps at a time between its boundary passes and frames
  // (87025 calls in the README's run; bench/README.md, "The output's cost by time"). The
  // orphaned worksharing and barriers in `legs` bind to this thread alone there.
  template <class Legs>
  void run_team(const Legs& legs) {
    if (threads_.planned_threads() == 1) {
      legs();
      return;
    }
#pragma omp parallel
    legs();
  }

  AdvanceSetup prepare_advance() {
    const std::size_t n = p_.size();
    const bool dirty = lists_dirty_ || n != nl_.reference_positions().size();
    predicted_v_.resize(n);
    if constexpr (Tangential::has_force) predicted_w_.resize(n);
    threads_.reset(n >= kParallelThreshold);
    if (!dirty) threads_.plan(blocks_);
    return {dirty, 0.25 * nl_.skin() * nl_.skin()};
  }

  // Gravity plus the slices that cover particle i, in block order, into f and t; the entries
  // read are cleared for the next force pass (each belongs to this particle alone), so that
  // pass needs no separate clearing sweep.
  void take_totals(std::size_t i, const Vec<D>& g, Vec<D>& f, Spin<D>& t) {
    f = g / p_.inv_mass[i];
    t = zero_spin<D>();
    for (auto c = blocks_.cover_begin(i); c < blocks_.cover_begin(i + 1); ++c) {
      Accumulator& a = accumulator_[blocks_.cover(c)];
      f += a.force;
      if constexpr (Tangential::has_force) t += a.torque;
      a = Accumulator{};
    }
  }

  void advance_gear(std::int64_t steps) {
    const double dt = cfg_.dt_s;
    gear_.catch_up(p_, dt);
    const auto [dirty, limit2] = prepare_advance();
    const Vec<D> g = cfg_.gravity_m_s2;
    run_team([&, dirty = dirty, limit2 = limit2] {
      double& my_slot = threads_.displacement_slot();
      for (std::int64_t s = 0; s < steps; ++s) {
        const bool stale = s == 0 && dirty;
        gear_.template predict<Tangential::has_force>(p_, predicted_v_.data(), predicted_w_.data(),
                                                      dt, nl_.reference_positions().data(), !stale,
                                                      my_slot);
#pragma omp barrier
        if (stale || threads_.largest_displacement2() > limit2) {
#pragma omp single
          {
            rebuild();
            predicted_v_ = p_.v;
            if constexpr (Tangential::has_force) predicted_w_ = p_.w;
          }
        }
        block_forces();
        gear_.correct(p_, dt,
                      [&](std::size_t i, Vec<D>& f, Spin<D>& t) { take_totals(i, g, f, t); });
      }
    });
    step_ += steps;
    time_s_ = time0_s_ + static_cast<double>(step_ - step0_) * dt;
  }

  // Per particle: gravity plus its slices in block order, the half kick with the new force
  // (h = 0 only sets the forces), then, with `and_drift`, the next step's half kick and drift.
  void sum_kick_drift(double h, double dt, bool and_drift, double& my_max_disp2) {
    double m = 0.0;
    const auto [b0, b1] = ThreadPlan::my_blocks(blocks_);
    for (std::uint32_t b = b0; b < b1; ++b)
      kick_drift_rows(b, blocks_.rows_begin(b), blocks_.rows_end(b), h, dt, and_drift, m);
    my_max_disp2 = m;
  }
  // Particles [r0, r1): their sums, kick and, with `and_drift`, the next half kick and drift;
  // the largest squared displacement since the last build into m.
  void kick_drift_rows(std::uint32_t b, std::uint32_t r0, std::uint32_t r1, double h, double dt,
                       bool and_drift, double& m) {
    if (and_drift)
      kick_drift_rows_impl<true>(b, r0, r1, h, dt, m);
    else
      kick_drift_rows_impl<false>(b, r0, r1, h, dt, m);
  }
  // Raw pointers and one store per array: Eigen's vector stores may alias anything, so through
  // the vectors' members every store would make the compiler reload every data pointer.
  // Flattened: the per-particle arithmetic must be inlined whatever the inliner's budget for the
  // large function this lands in (a 3D build once called an out-of-line Eigen sum per particle
  // from it, 40% slower).
  // The laws with torque take the per-particle pass of planar_kick_drift.hpp (2D) or
  // spatial_kick_drift.hpp (3D), the same values, where one entry holds a particle's force.
  static constexpr bool kEntryPass = Tangential::has_force && Kernel::kTorqueAt == D &&
                                     sizeof(Accumulator) == (D == 2 ? 4 : 6) * sizeof(double);
  template <bool kDrift>
  [[gnu::flatten]] void kick_drift_rows_impl(std::uint32_t b, std::uint32_t r0, std::uint32_t r1,
                                             double h, double dt, double& m) {
    const Vec<D> g = cfg_.gravity_m_s2;
    const double extra = 2 * cfg_.velocity_prediction - 1;
    const Vec<D>* const ref = nl_.reference_positions().data();
    Vec<D>* const x = p_.x.data();
    Vec<D>* const v = p_.v.data();
    Vec<D>* const f = p_.f.data();
    Vec<D>* const vp = predicted_v_.data();
    Spin<D>* const w = p_.w.data();
    Spin<D>* const tau = p_.tau.data();
    Spin<D>* const wp = Tangential::has_force ? predicted_w_.data() : nullptr;
    const double* const inv_mass = p_.inv_mass.data();
    const double* const inv_inertia = p_.inv_inertia.data();
    Accumulator* const acc = accumulator_.data();
    // One particle's force and torque: gravity plus the entries `take(i, fi, ti)` adds (in block
    // order, clearing them: see take_totals).
    auto one = [&](std::size_t i, auto&& take) {
      Vec<D> fi = g / inv_mass[i];
      Spin<D> ti = zero_spin<D>();
      take(i, fi, ti);
      f[i] = fi;
      tau[i] = ti;
    };
    auto add = [&](std::size_t entry, Vec<D>& fi, Spin<D>& ti) {
      Accumulator& a = acc[entry];
      fi += a.force;
      if constexpr (Tangential::has_force) ti += a.torque;
      a = Accumulator{};
    };
    std::size_t kick_from = r0;  // the kicks below from here on
    const ForceBlocks::Cover cover = blocks_.simple_cover(b);
    if (cover.simple) {
      // Entries by arithmetic: block b's slice, and before it block b - 1's where it reaches.
      const std::size_t own = cover.own_offset, prev = cover.previous_offset;
      const std::size_t split = std::clamp<std::size_t>(cover.previous_reach, r0, r1);
      // Left to the plain loops: [two_from, split) with two entries, [one_from, r1) with one.
      std::size_t two_from = r0, one_from = split;
#ifdef GRANFLOW_KICK_PASS_AVX2
      if constexpr (kEntryPass) {
        // Nearly every particle, four at a time: its entries, the kicks and the drift.
        const KickDriftPass pass{reinterpret_cast<double*>(acc),
                                 own,
                                 prev,
                                 {g[0], g[1], D == 3 ? g[D - 1] : 0.0},
                                 doubles<D>(f),
                                 doubles(tau),
                                 inv_mass,
                                 inv_inertia,
                                 doubles<D>(x),
                                 doubles<D>(v),
                                 doubles<D>(vp),
                                 doubles(w),
                                 doubles(wp),
                                 doubles<D>(ref)};
        const auto entry_pass = [&]<bool kTwo>(std::size_t i0, std::size_t i1) {
          if constexpr (D == 2)
            return planar_sum_kick_drift<kDrift, kTwo>(pass, i0, i1, h, dt, extra, m);
          else
            return spatial_sum_kick_drift<kDrift, kTwo>(pass, i0, i1, h, dt, extra, m);
        };
        two_from = entry_pass.template operator()<true>(r0, split);
        one_from = entry_pass.template operator()<false>(split, r1);
      }
#endif
      for (std::size_t i = two_from; i < split; ++i)
        one(i, [&](std::size_t k, Vec<D>& fi, Spin<D>& ti) {
          add(prev + k, fi, ti);
          add(own + k, fi, ti);
        });
      kick_from = two_from;
      if (one_from != split) {
        // The pass took rows after split: the ones it left before split take their kicks now.
        m = kick_and_drift<kDrift>(two_from, split, h, dt, extra, m, doubles<D>(x), doubles<D>(v),
                                   doubles<D>(vp), doubles<D>(f), doubles<D>(ref), doubles(w),
                                   doubles(wp), doubles(tau), inv_mass, inv_inertia);
        kick_from = one_from;
      }
      // The rest with one entry, summed over plain doubles so that the loop vectorises.
      sum_one_entry(one_from, r1, own, g, reinterpret_cast<double*>(acc), doubles<D>(f),
                    doubles(tau), inv_mass);
    } else {
      for (std::size_t i = r0; i < r1; ++i)
        one(i, [&](std::size_t k, Vec<D>& fi, Spin<D>& ti) {
          for (auto c = blocks_.cover_begin(k); c < blocks_.cover_begin(k + 1); ++c)
            add(blocks_.cover(c), fi, ti);
        });
    }
    // Then the kicks and the drift, a loop of its own over plain doubles that the compiler
    // vectorises (12% fewer instructions than inside `one`; bench/README.md, "Rows with nothing
    // listed").
    m = kick_and_drift<kDrift>(kick_from, r1, h, dt, extra, m, doubles<D>(x), doubles<D>(v),
                               doubles<D>(vp), doubles<D>(f), doubles<D>(ref), doubles(w),
                               doubles(wp), doubles(tau), inv_mass, inv_inertia);
  }

  // Particles [r0, r1) whose forces lie in one accumulator each, particle i's at own + i (own
  // wraps as ForceBlocks::simple_cover says): f = m g + its force, tau = 0 + its torque (the
  // operations of take_totals), the entry cleared. Restrict-qualified for the reason
  // kick_and_drift gives.
  static void sum_one_entry(std::size_t r0, std::size_t r1, std::size_t own, const Vec<D>& g,
                            double* __restrict entries, double* __restrict fs,
                            double* __restrict taus, const double* __restrict inv_mass) {
    constexpr std::size_t A = sizeof(Accumulator) / sizeof(double);
    static_assert(sizeof(Accumulator) % sizeof(double) == 0 && A >= D);
    constexpr int S = spin_components<D>();
    double gs[D];
    for (int c = 0; c < D; ++c) gs[c] = g[c];
    for (std::size_t i = r0; i < r1; ++i) {
      double* const e = entries + A * (own + i);
      for (int c = 0; c < D; ++c) fs[D * i + c] = gs[c] / inv_mass[i] + e[c];
      for (int c = 0; c < S; ++c)
        taus[S * i + c] = Tangential::has_force ? 0.0 + e[Kernel::kTorqueAt + c] : 0.0;
      for (std::size_t c = 0; c < A; ++c) e[c] = 0.0;
    }
  }

  // Particles [r0, r1): v += h F / m (twice with kDrift, the step's second half kick and the next
  // one's first), and with kDrift x += dt v, the predicted velocities (extra: see
  // SimulationConfig) and the largest squared displacement from ref, at least m, returned.
  // Restrict-qualified parameters: otherwise the compiler guards the vector loop with run-time
  // checks of every pair of arrays.
  template <bool kDrift>
  static double kick_and_drift(std::size_t r0, std::size_t r1, double h, double dt, double extra,
                               double m, double* __restrict xs, double* __restrict vs,
                               double* __restrict vps, const double* __restrict fs,
                               const double* __restrict refs, double* __restrict ws,
                               double* __restrict wps, const double* __restrict taus,
                               const double* __restrict inv_mass,
                               const double* __restrict inv_inertia) {
    constexpr int S = spin_components<D>();
    double mm = m;
    // The max is exact in any order; OpenMP's reduction lets the loop be vectorised without
    // relaxing IEEE arithmetic anywhere else.
#pragma omp simd reduction(max : mm)
    for (std::size_t i = r0; i < r1; ++i) {
      const double kv = h * inv_mass[i], kw = h * inv_inertia[i];
      if constexpr (kDrift) {
        double d2 = 0;
        for (int c = 0; c < D; ++c) {
          const std::size_t k = D * i + c;
          const double dv = kv * fs[k];
          const double vi = (vs[k] + dv) + dv;
          const double xi = xs[k] + dt * vi;
          vs[k] = vi;
          xs[k] = xi;
          vps[k] = vi + extra * dv;
          const double e = xi - refs[k];
          d2 = c == 0 ? e * e : d2 + e * e;
        }
        for (int c = 0; c < S; ++c) {
          const std::size_t k = S * i + c;
          const double dw = kw * taus[k];
          const double wi = (ws[k] + dw) + dw;
          ws[k] = wi;
          if constexpr (Tangential::has_force) wps[k] = wi + extra * dw;
        }
        mm = mm < d2 ? d2 : mm;
      } else {
        for (int c = 0; c < D; ++c) vs[D * i + c] += kv * fs[D * i + c];
        for (int c = 0; c < S; ++c) ws[S * i + c] += kw * taus[S * i + c];
      }
    }
    return mm;
  }

  Kernel kernel_;
  SimulationConfig<D> cfg_;
  std::vector<WallT> walls_;
  Particles<D> p_;
  NeighbourList<D> nl_;
  double time_s_ = 0.0, time0_s_ = 0.0;
  std::int64_t step_ = 0, step0_ = 0;
  bool lists_dirty_ = true;
  // What damping and friction see: v~ = v_n + lambda dt a_n (run.velocity_prediction), and the
  // spins alike (only for laws with a tangential force). Checkpoint names: sim.vp, sim.wp.
  std::vector<Vec<D>> predicted_v_;
  std::vector<Spin<D>> predicted_w_;
  ForceBlocks blocks_;
  std::vector<Accumulator> accumulator_;
  ThreadPlan threads_;
  GearIntegrator<D> gear_;                                  // empty unless Integrator::gear5
  [[no_unique_address]] typename Kernel::History history_;  // empty unless the law has history
};

}  // namespace granflow
