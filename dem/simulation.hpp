// The time-stepping core: neighbours > forces > integrate, for one dimension and one pair of
// contact laws chosen at compile time. A law without tangential force or history compiles to a
// loop without them; boundaries, observers and output live outside (run_driver.cpp).
//
// Integration is velocity Verlet. The forces depend on velocities (damping, friction), which at
// the force evaluation of step n+1 are not known yet: they are predicted as
// v~ = v_n + dt a_n (Groot & Warren, J. Chem. Phys. 107, 4423 (1997), lambda = 1), a first-order
// prediction with O(dt^2) error, so the velocity-dependent force is O(dt^2) accurate; the final
// half kick then uses that force. The same holds for spins.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "dem/contact_laws.hpp"
#include "dem/force_blocks.hpp"
#include "dem/neighbour_list.hpp"
#include "dem/particles.hpp"
#include "dem/state_archive.hpp"
#include "dem/walls.hpp"

namespace granflow {

// Below this many particles the loops run on one thread: fork/join costs more than it saves.
inline constexpr std::size_t kParallelThreshold = 1024;

// The time integrator, chosen once per run (advance() dispatches before its loops).
enum class Integrator {
  velocity_verlet,  // second order, symplectic for conservative forces; the default
  gear5,            // Gear's 6-value predictor-corrector (Allen & Tildesley, Computer Simulation
                    // of Liquids (1987), app. E), as older DEM codes used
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

template <int D, class Normal, class Tangential>
class Simulation {
 public:
  static constexpr int dim = D;
  using normal_law = Normal;
  using tangential_law = Tangential;

  Simulation(Normal normal, Tangential tangential, SimulationConfig<D> config,
             std::vector<Wall<D>> walls = {})
      : normal_(normal),
        tangential_(tangential),
        cfg_(config),
        walls_(std::move(walls)),
        nl_(config.skin_m) {}

  Particles<D>& particles() { return p_; }
  const Particles<D>& particles() const { return p_; }
  const std::vector<Wall<D>>& walls() const { return walls_; }
  const NeighbourList<D>& neighbours() const { return nl_; }
  const Normal& normal() const { return normal_; }
  const Tangential& tangential() const { return tangential_; }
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
    if (cfg_.integrator == Integrator::gear5) push_gear_state(p_.size() - 1);
    lists_dirty_ = true;
  }
  void remove_particle(std::size_t i) {
    p_.swap_remove(i);
    if (!gear_.empty()) {
      gear_[i] = gear_.back();
      gear_.pop_back();
    }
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
    if (cfg_.integrator == Integrator::gear5) {
      // Higher derivatives start at zero, the acceleration from the forces just computed.
      gear_.clear();
      for (std::size_t i = 0; i < p_.size(); ++i) push_gear_state(i);
    }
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
    const auto [dirty, parallel, limit2] = prepare_advance();
#pragma omp parallel if (parallel)
    {
      double& my_slot = displacement_slot();
      double busy_s = 0.0;
      drift(dt, h, !dirty, my_slot);
      team_barrier();
      for (std::int64_t s = 0; s < steps; ++s) {
        if ((s == 0 && dirty) || largest_displacement2() > limit2) {
#pragma omp single
          {
            rebuild();
            predict_velocities(h);
          }
        }
        forces_kick_drift(h, dt, s + 1 < steps, my_slot, busy_s);
        team_barrier();
      }
      record_busy_time(busy_s);
    }
    update_thread_speeds();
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
    a.items("sim.gear", gear_);
    a.items("sim.pair_hist", pair_hist_);
    a.items("sim.wall_hist", wall_hist_);
    a.items("sim.p_id_at_build", p_id_at_build_);
    if (a.restoring()) {
      blocks_.build(p_.size(), nl_.first, nl_.second);
      thread_speed_.clear();
      blocks_.plan(planned_threads_, thread_speed_);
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
      s.elastic_energy_J += normal_.elastic_energy(xi);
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
        s.elastic_energy_J += normal_.elastic_energy(xi);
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
        out[nl_.wall_entry[e]] -= wall_contact<false>(i, e).force;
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
      if constexpr (Tangential::has_history) spring = pair_hist_[q];
      out.push_back({p_.id[i], p_.id[j], evaluate_pair<false>(i, j, &spring).force, d});
    }
    for (std::size_t i = 0; i < p_.size(); ++i)
      for (auto e = nl_.wall_begin[i]; e < nl_.wall_begin[i + 1]; ++e) {
        const Vec<D> c = walls_[nl_.wall_entry[e]].closest_point(p_.x[i]);
        if ((p_.x[i] - c).squaredNorm() >= p_.radius[i] * p_.radius[i]) continue;
        out.push_back({p_.id[i], -1 - static_cast<std::int64_t>(nl_.wall_entry[e]),
                       wall_contact<false>(i, e).force, p_.x[i] - c});
      }
    return out;
  }

  std::size_t listed_pairs() const {
    return nl_.first.size();
  }

  std::size_t neighbour_builds() const {
    return nl_.builds();
  }

 private:
  // Per particle and block: the force (and torque, only with tangential force) summed so far.
  struct ForceAndTorque {
    Vec<D> force = Vec<D>::Zero();
    Spin<D> torque = zero_spin<D>();
  };
  struct ForceOnly {
    Vec<D> force = Vec<D>::Zero();
  };
  using Accumulator = std::conditional_t<Tangential::has_force, ForceAndTorque, ForceOnly>;

  // The paper's law in 2D (the default scene's) has a scalar kernel of its own: the pair force
  // is a chain of two roots and a division, too long for the processor to overlap many pairs,
  // and this form shortens it. Eigen's two-vectors spent shuffles on every dot product, and
  // their stores, which may alias anything, made every array pointer reload after each pair.
  static constexpr bool kPlanarViscous =
      D == 2 && std::is_same_v<Tangential, ViscousCoulombTangential>;
  struct PlanarForce {
    double fx, fy;  // on i, N
    double ft;      // tangential component along t = (-n_y, n_x); n x F_t = ft
  };
  // Pair force on i at separation (dx, dy) = x_i - x_j with r2 = |d|^2 < (r_i + r_j)^2,
  // relative velocity (dvx, dvy) = v_i - v_j and rim speeds s_i = r_i w_i, s_j = r_j w_j.
  PlanarForce planar_viscous_force(double dx, double dy, double dvx, double dvy, double r2,
                                   double ri, double rj, double si, double sj) const {
    // |d| times the normal and tangential relative speeds, while the root is computed.
    const double dv_n = dx * dvx + dy * dvy, dv_t = dx * dvy - dy * dvx;
    // 1/r as r / r^2: the root and the division run side by side, not one after the other.
    const double r = std::sqrt(r2);
    const double inv_r = r * (1.0 / r2);
    const double nx = dx * inv_r, ny = dy * inv_r;
    const double fn = normal_.force(ri + rj - r, -dv_n * inv_r);
    // In 2D v_t is a scalar: the law's planar form.
    const double ft = tangential_.planar_force(dv_t * inv_r - (si + sj), fn);
    return {fn * nx - ft * ny, fn * ny + ft * nx, ft};
  }

  // Row i's pairs into `own` and the slice (first particle lo); returns its contacts.
  std::uint32_t planar_viscous_row(std::uint32_t i, std::uint32_t lo, Accumulator* __restrict slice,
                                   Accumulator& own) const {
    const double* __restrict const x = p_.x.data()->data();
    const double* __restrict const v = predicted_v_.data()->data();
    const double* __restrict const w = predicted_w_.data();
    const double* __restrict const radius = p_.radius.data();
    const std::uint32_t* __restrict const second = nl_.second.data();
    const std::uint32_t q0 = blocks_.row_begin(i), q1 = blocks_.row_begin(i + 1);
    const double xi_x = x[2 * i], xi_y = x[2 * i + 1], vi_x = v[2 * i], vi_y = v[2 * i + 1];
    const double ri = radius[i], si = ri * w[i];
    double fx_own = 0, fy_own = 0, t_own = 0;
    std::uint32_t count = 0;
    for (std::uint32_t q = q0; q < q1; ++q) {
      const std::uint32_t j = second[q];
      const double dx = xi_x - x[2 * j], dy = xi_y - x[2 * j + 1];
      const double rj = radius[j];
      const double sum = ri + rj;
      const double r2 = dx * dx + dy * dy;
      if (r2 >= sum * sum) continue;
      ++count;
      const PlanarForce c = planar_viscous_force(dx, dy, vi_x - v[2 * j], vi_y - v[2 * j + 1], r2,
                                                 ri, rj, si, rj * w[j]);
      fx_own += c.fx;
      fy_own += c.fy;
      t_own -= ri * c.ft;
      Accumulator& other = slice[j - lo];
      other.force[0] -= c.fx;
      other.force[1] -= c.fy;
      other.torque -= rj * c.ft;
    }
    own.force[0] = fx_own;
    own.force[1] = fy_own;
    own.torque = t_own;
    return count;
  }

  // Tangential force on i for contact point relative velocity vc and normal n (from the other
  // body to i); `hist` is the contact's spring for laws with history (else unused). kAdvance
  // false evaluates the spring as it stands (for reports between steps) without stretching it.
  template <bool kAdvance = true>
  Vec<D> tangential_force(const Vec<D>& vc, const Vec<D>& n, double fn, Vec<D>* hist) const {
    const Vec<D> vt = vc - vc.dot(n) * n;
    if constexpr (Tangential::has_history) {
      return tangential_.template force<kAdvance>(vt, n, fn, *hist, cfg_.dt_s);
    } else {
      (void)hist;
      return tangential_.force(vt, fn);
    }
  }

  struct WallContact {
    Vec<D> force = Vec<D>::Zero();
    Spin<D> torque = zero_spin<D>();
    Vec<D> spring = Vec<D>::Zero();  // updated history (laws with history only)
  };

  // Force and torque on particle i from its wall entry e, with the predicted velocities of the
  // last force evaluation. Does not modify state: the caller stores the updated spring.
  template <bool kAdvance = true>
  WallContact wall_contact(std::size_t i, std::uint32_t e) const {
    WallContact out;
    const Wall<D>& wall = walls_[nl_.wall_entry[e]];
    const Vec<D> d = p_.x[i] - wall.closest_point(p_.x[i]);
    const double r2 = d.squaredNorm();
    const double ri = p_.radius[i];
    if (r2 >= ri * ri) return out;
    const Vec<D>& vi = predicted_v_[i];
    if constexpr (kPlanarViscous) {
      // The pair kernel with a body of radius and speed zero (effective_pair's wall).
      const PlanarForce c = planar_viscous_force(d.x(), d.y(), vi.x(), vi.y(), r2, ri, 0.0,
                                                 ri * predicted_w_[i], 0.0);
      out.force = Vec<D>(c.fx, c.fy);
      out.torque = -ri * c.ft;
      return out;
    }
    const double r = std::sqrt(r2);
    const Vec<D> n = d / r;
    const double fn = normal_.force(ri - r, -n.dot(vi));
    out.force = fn * n;
    if constexpr (Tangential::has_force) {
      const Spin<D> arm = ri * predicted_w_[i];
      const Vec<D> vc = vi - cross(arm, n);
      if constexpr (Tangential::has_history) out.spring = wall_hist_[e];
      const Vec<D> ft = tangential_force<kAdvance>(vc, n, fn, &out.spring);
      out.force += ft;
      out.torque = -ri * cross(n, ft);
    }
    return out;
  }

  // Force on i from the pair (i, j) and n x F_t (the torque of both bodies is -R n x F_t,
  // physics.md 1.1), with the predicted velocities.
  struct PairForce {
    bool touching = false;
    Vec<D> force = Vec<D>::Zero();
    Spin<D> spin = zero_spin<D>();
  };
  template <bool kAdvance = true>
  PairForce evaluate_pair(std::uint32_t i, std::uint32_t j, Vec<D>* hist) const {
    PairForce out;
    const Vec<D> d = p_.x[i] - p_.x[j];
    const double sum = p_.radius[i] + p_.radius[j];
    const double r2 = d.squaredNorm();
    if (r2 >= sum * sum) return out;
    out.touching = true;
    if constexpr (kPlanarViscous) {
      (void)hist;
      const Vec<D> dv = predicted_v_[i] - predicted_v_[j];
      const PlanarForce c =
          planar_viscous_force(d.x(), d.y(), dv.x(), dv.y(), r2, p_.radius[i], p_.radius[j],
                               p_.radius[i] * predicted_w_[i], p_.radius[j] * predicted_w_[j]);
      out.force = Vec<D>(c.fx, c.fy);
      out.spin = c.ft;  // n x (ft t) = ft
      return out;
    }
    const double r = std::sqrt(r2);
    const Vec<D> nrm = d * (1.0 / r);
    const Vec<D> vrel = predicted_v_[i] - predicted_v_[j];
    const double fn = normal_.force(sum - r, -nrm.dot(vrel));
    out.force = fn * nrm;
    if constexpr (Tangential::has_force) {
      const Spin<D> arm = p_.radius[i] * predicted_w_[i] + p_.radius[j] * predicted_w_[j];
      const Vec<D> vc = vrel - cross(arm, nrm);
      const Vec<D> ft = tangential_force<kAdvance>(vc, nrm, fn, hist);
      out.force += ft;
      out.spin = cross(nrm, ft);
    } else {
      (void)hist;
    }
    return out;
  }

  void rebuild() {
    std::vector<std::pair<std::uint64_t, Vec<D>>> old_pairs, old_walls;
    if constexpr (Tangential::has_history) save_history(old_pairs, old_walls);
    const std::vector<std::uint32_t> order = nl_.build(p_, walls_, true);
    if (!gear_.empty()) {
      std::vector<GearState> permuted(order.size());
      for (std::size_t k = 0; k < order.size(); ++k) permuted[k] = gear_[order[k]];
      gear_.swap(permuted);
    }
    blocks_.build(p_.size(), nl_.first, nl_.second);
    blocks_.plan(planned_threads_, thread_speed_);
    // Zero between steps: the per-particle pass zeroes each entry as it reads it.
    accumulator_.assign(blocks_.buffer_size(), Accumulator{});
    if constexpr (Tangential::has_history) restore_history(old_pairs, old_walls);
    predicted_v_.resize(p_.size());
    if constexpr (Tangential::has_force) predicted_w_.resize(p_.size());
    lists_dirty_ = false;
  }

  static std::uint64_t pair_key(std::int64_t a, std::int64_t b) {
    return (static_cast<std::uint64_t>(a) << 32) ^ static_cast<std::uint64_t>(b);
  }

  // Histories are keyed by particle ids (indices change on re-ordering); a pair's spring is
  // stored as seen from the particle with the smaller id.
  void save_history(std::vector<std::pair<std::uint64_t, Vec<D>>>& pairs,
                    std::vector<std::pair<std::uint64_t, Vec<D>>>& wallh) const {
    for (std::size_t q = 0; q < pair_hist_.size() && q < nl_.first.size(); ++q) {
      if (pair_hist_[q].squaredNorm() == 0.0) continue;
      const auto a = p_id_at_build_[nl_.first[q]], b = p_id_at_build_[nl_.second[q]];
      pairs.emplace_back(a < b ? pair_key(a, b) : pair_key(b, a),
                         a < b ? pair_hist_[q] : Vec<D>(-pair_hist_[q]));
    }
    for (std::size_t i = 0; i + 1 < nl_.wall_begin.size(); ++i)
      for (auto e = nl_.wall_begin[i]; e < nl_.wall_begin[i + 1]; ++e)
        if (e < wall_hist_.size() && wall_hist_[e].squaredNorm() != 0.0)
          wallh.emplace_back(pair_key(p_id_at_build_[i], nl_.wall_entry[e]), wall_hist_[e]);
    std::sort(pairs.begin(), pairs.end(), [](auto& l, auto& r) { return l.first < r.first; });
    std::sort(wallh.begin(), wallh.end(), [](auto& l, auto& r) { return l.first < r.first; });
  }

  void restore_history(const std::vector<std::pair<std::uint64_t, Vec<D>>>& pairs,
                       const std::vector<std::pair<std::uint64_t, Vec<D>>>& wallh) {
    auto find = [](const auto& table, std::uint64_t key) -> const Vec<D>* {
      auto it = std::lower_bound(table.begin(), table.end(), key,
                                 [](const auto& e, std::uint64_t k) { return e.first < k; });
      return (it != table.end() && it->first == key) ? &it->second : nullptr;
    };
    pair_hist_.assign(nl_.first.size(), Vec<D>::Zero());
    for (std::size_t q = 0; q < nl_.first.size(); ++q) {
      const auto a = p_.id[nl_.first[q]], b = p_.id[nl_.second[q]];
      if (const Vec<D>* h = find(pairs, a < b ? pair_key(a, b) : pair_key(b, a)))
        pair_hist_[q] = a < b ? *h : Vec<D>(-*h);
    }
    wall_hist_.assign(nl_.wall_entry.size(), Vec<D>::Zero());
    for (std::size_t i = 0; i < p_.size(); ++i)
      for (auto e = nl_.wall_begin[i]; e < nl_.wall_begin[i + 1]; ++e)
        if (const Vec<D>* h = find(wallh, pair_key(p_.id[i], nl_.wall_entry[e])))
          wall_hist_[e] = *h;
    p_id_at_build_ = p_.id;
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
      const auto [b0, b1] = my_blocks();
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
    const auto [b0, b1] = my_blocks();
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
    const auto [b0, b1] = my_blocks();
    const std::uint32_t shared_end = b0 < b1 ? blocks_.reach_before(b0) : 0;
    double m = 0.0;
    // Only a team has a split to balance: a single thread (small systems, whose step can be
    // shorter than two clock reads) is not timed.
    const bool timed = planned_threads_ > 1;
    const double start_s = timed ? wall_clock_s() : 0.0;
    for (std::uint32_t b = b0; b < b1; ++b) {
      block_force(b);
      const std::uint32_t r0 = std::max(blocks_.rows_begin(b), shared_end);
      if (r0 < blocks_.rows_end(b))
        kick_drift_rows(b, r0, blocks_.rows_end(b), h, dt, and_drift, m);
    }
    if (timed) busy_s += wall_clock_s() - start_s;
    team_barrier();
    for (std::uint32_t b = b0; b < b1 && blocks_.rows_begin(b) < shared_end; ++b)
      kick_drift_rows(b, blocks_.rows_begin(b), std::min(blocks_.rows_end(b), shared_end), h, dt,
                      and_drift, m);
    my_max_disp2 = m;
  }

  // Block b's pairs and its rows' walls into its buffer slice, counting its contacts.
  void block_force(std::uint32_t b) {
    {
      std::uint32_t touching = 0;
      Accumulator* const slice = accumulator_.data() + blocks_.offset(b);
      const std::uint32_t lo = blocks_.first_particle(b);
      // The slice is zero: the per-particle pass that read it last cleared it.
      const std::uint32_t r1 = blocks_.rows_end(b);
      for (std::uint32_t i = blocks_.rows_begin(b); i < r1; ++i) {
        Accumulator own{};
        const double ri = p_.radius[i];
        if constexpr (kPlanarViscous) {
          touching += planar_viscous_row(i, lo, slice, own);
        } else {
          for (std::uint32_t q = blocks_.row_begin(i); q < blocks_.row_begin(i + 1); ++q) {
            const std::uint32_t j = nl_.second[q];
            Vec<D>* hist = nullptr;
            if constexpr (Tangential::has_history) hist = &pair_hist_[q];
            const PairForce c = evaluate_pair(i, j, hist);
            if (!c.touching) {
              if constexpr (Tangential::has_history) pair_hist_[q].setZero();
              continue;
            }
            ++touching;
            own.force += c.force;
            Accumulator& other = slice[j - lo];
            other.force -= c.force;
            if constexpr (Tangential::has_force) {
              own.torque -= ri * c.spin;
              other.torque -= p_.radius[j] * c.spin;
            }
          }
        }
        for (auto e = nl_.wall_begin[i]; e < nl_.wall_begin[i + 1]; ++e) {
          const WallContact c = wall_contact(i, e);
          own.force += c.force;
          if constexpr (Tangential::has_force) own.torque += c.torque;
          if constexpr (Tangential::has_history) wall_hist_[e] = c.spring;
        }
        Accumulator& mine = slice[i - lo];
        mine.force += own.force;
        if constexpr (Tangential::has_force) mine.torque += own.torque;
      }
      blocks_.set_touching(b, touching);
    }
  }

  // What both integrators need before their parallel region: whether the lists are stale, whether
  // to fork, the rebuild threshold (half the skin, squared), sized buffers and slots.
  struct AdvanceSetup {
    bool dirty, parallel;
    double limit2;
  };
  AdvanceSetup prepare_advance() {
    const std::size_t n = p_.size();
    const bool dirty = lists_dirty_ || n != nl_.reference_positions().size();
    predicted_v_.resize(n);
    if constexpr (Tangential::has_force) predicted_w_.resize(n);
    const bool parallel = n >= kParallelThreshold;
    reset_displacement_slots(parallel);
    const int threads = static_cast<int>(displacement_slot_.size() / kSlotStride);
    if (threads != planned_threads_) thread_speed_.clear();
    planned_threads_ = threads;
    busy_slot_.assign(displacement_slot_.size(), 0.0);
    if (!dirty) blocks_.plan(planned_threads_, thread_speed_);
    return {dirty, parallel, 0.25 * nl_.skin() * nl_.skin()};
  }

  static double wall_clock_s() {
#ifdef _OPENMP
    return omp_get_wtime();
#else
    return 0.0;
#endif
  }
  // Each thread's time in the force and integration loops of the last advance(), before it
  // waits: with the work its run held, how fast its core went, for the next split. The split
  // never changes a result (ForceBlocks::plan), only who waits.
  void record_busy_time(double busy_s) {
#ifdef _OPENMP
    const auto t = static_cast<std::size_t>(omp_get_thread_num());
    if (omp_get_num_threads() == planned_threads_ && t < busy_slot_.size() / kSlotStride)
      busy_slot_[t * kSlotStride] = busy_s;
#else
    (void)busy_s;
#endif
  }
  void update_thread_speeds() {
    const int threads = planned_threads_;
    if (threads < 2 || static_cast<int>(busy_slot_.size() / kSlotStride) != threads) return;
    std::vector<double> speed(static_cast<std::size_t>(threads), 0.0);
    for (int t = 0; t < threads; ++t) {
      const double busy = busy_slot_[static_cast<std::size_t>(t) * kSlotStride];
      const double work = blocks_.planned_work(t);
      // Too little to time (a few steps, or an empty run): keep the last estimate.
      if (!(busy > 1e-4) || !(work > 0)) return;
      speed[static_cast<std::size_t>(t)] = work / busy;
    }
    thread_speed_ = std::move(speed);
  }

  // The runtime's barrier, skipped by a team of one: a step of a few thousand grains on one
  // thread ran 5% faster without its two crossings (18.0 against 19.0 ns per particle-step
  // on the poured pile).
  static void team_barrier() {
#ifdef _OPENMP
    if (omp_get_num_threads() > 1) {
#pragma omp barrier
    }
#endif
  }

  // This thread's run of blocks (ForceBlocks::plan); all of them outside a parallel region.
  std::pair<std::uint32_t, std::uint32_t> my_blocks() const {
#ifdef _OPENMP
    return blocks_.range(omp_get_thread_num(), omp_get_num_threads());
#else
    return blocks_.range(0, 1);
#endif
  }

  // One slot per thread for its largest squared displacement since the last build: written by
  // its thread before a barrier, read by all after it.
  void reset_displacement_slots(bool parallel) {
#ifdef _OPENMP
    const int max_threads = parallel ? omp_get_max_threads() : 1;
#else
    (void)parallel;
    const int max_threads = 1;
#endif
    displacement_slot_.assign(static_cast<std::size_t>(max_threads) * kSlotStride, 0.0);
  }
  double& displacement_slot() {
#ifdef _OPENMP
    return displacement_slot_[static_cast<std::size_t>(omp_get_thread_num()) * kSlotStride];
#else
    return displacement_slot_[0];
#endif
  }
  double largest_displacement2() const {
#ifdef _OPENMP
    const int threads = omp_get_num_threads();
#else
    const int threads = 1;
#endif
    double m = 0.0;
    for (int t = 0; t < threads; ++t)
      m = std::max(m, displacement_slot_[static_cast<std::size_t>(t) * kSlotStride]);
    return m;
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

  // Gear 6-value predictor-corrector (Allen & Tildesley 1987, app. E). The state holds scaled
  // derivatives r_k = dt^k/k! x^(k) for k = 2..5 and w_k = dt^k/k! w^(k) for k = 1..4; x, v and
  // w live in the particles. The forces are evaluated at the predicted x and v, so the damping
  // and friction see the predicted velocity; the corrector coefficients are those for
  // velocity-dependent forces (c0 = 3/16 rather than 3/20) and, for the spins (a first-order
  // equation), the 5-value set.
  struct GearState {
    std::array<Vec<D>, 4> r;
    std::array<Spin<D>, 4> w;
  };
  void push_gear_state(std::size_t i) {
    const double dt = cfg_.dt_s;
    GearState s;
    s.r.fill(Vec<D>::Zero());
    s.w.fill(zero_spin<D>());
    s.r[0] = (0.5 * dt * dt * p_.inv_mass[i]) * p_.f[i];
    s.w[0] = (dt * p_.inv_inertia[i]) * p_.tau[i];
    gear_.push_back(s);
  }

  void advance_gear(std::int64_t steps) {
    const double dt = cfg_.dt_s;
    while (gear_.size() < p_.size()) push_gear_state(gear_.size());  // particles set by hand
    const auto [dirty, parallel, limit2] = prepare_advance();
#pragma omp parallel if (parallel)
    {
      double& my_slot = displacement_slot();
      for (std::int64_t s = 0; s < steps; ++s) {
        const bool stale = s == 0 && dirty;
        gear_predict(dt, !stale, my_slot);
#pragma omp barrier
        if (stale || largest_displacement2() > limit2) {
#pragma omp single
          {
            rebuild();
            predicted_v_ = p_.v;
            if constexpr (Tangential::has_force) predicted_w_ = p_.w;
          }
        }
        block_forces();
        gear_correct(dt);
      }
    }
    step_ += steps;
    time_s_ = time0_s_ + static_cast<double>(step_ - step0_) * dt;
  }

  void gear_predict(double dt, bool check_displacement, double& my_max_disp2) {
    const std::size_t n = p_.size();
    const double inv_dt = 1 / dt;
    const Vec<D>* ref = nl_.reference_positions().data();
    double m = 0.0;
#pragma omp for schedule(static) nowait
    for (std::size_t i = 0; i < n; ++i) {
      auto& [r2, r3, r4, r5] = gear_[i].r;
      const Vec<D> r1 = dt * p_.v[i];
      p_.x[i] += r1 + r2 + r3 + r4 + r5;
      p_.v[i] = (r1 + 2 * r2 + 3 * r3 + 4 * r4 + 5 * r5) * inv_dt;
      r2 += 3 * r3 + 6 * r4 + 10 * r5;
      r3 += 4 * r4 + 10 * r5;
      r4 += 5 * r5;
      predicted_v_[i] = p_.v[i];
      auto& [w1, w2, w3, w4] = gear_[i].w;
      p_.w[i] += w1 + w2 + w3 + w4;
      w1 += 2 * w2 + 3 * w3 + 4 * w4;
      w2 += 3 * w3 + 6 * w4;
      w3 += 4 * w4;
      if constexpr (Tangential::has_force) predicted_w_[i] = p_.w[i];
      if (check_displacement) m = std::max(m, (p_.x[i] - ref[i]).squaredNorm());
    }
    my_max_disp2 = m;
  }

  // Under constant forces (free flight) the corrector drives the higher derivatives geometrically
  // towards zero, through the subnormal range, where every operation on them costs ~100 cycles:
  // measured, free-flying grains made the Gear step 2.7x slower. Far below any physical scale
  // they are set to zero.
  static double flush_subnormal(double x) {
    return std::abs(x) < 1e-250 ? 0.0 : x;
  }
  static Vec<D> flush_subnormal(const Vec<D>& x) {
    return x.unaryExpr([](double c) { return std::abs(c) < 1e-250 ? 0.0 : c; });
  }

  void gear_correct(double dt) {
    constexpr double c0 = 3.0 / 16, c1 = 251.0 / 360, c3 = 11.0 / 18, c4 = 1.0 / 6, c5 = 1.0 / 60;
    constexpr double s0 = 251.0 / 720, s2 = 11.0 / 12, s3 = 1.0 / 3, s4 = 1.0 / 24;
    const std::size_t n = p_.size();
    const Vec<D> g = cfg_.gravity_m_s2;
#pragma omp for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      Vec<D> f;
      Spin<D> t;
      take_totals(i, g, f, t);
      p_.f[i] = f;
      p_.tau[i] = t;
      auto& [r2, r3, r4, r5] = gear_[i].r;
      const Vec<D> delta = (0.5 * dt * dt * p_.inv_mass[i]) * f - r2;
      p_.x[i] += c0 * delta;
      p_.v[i] += (c1 / dt) * delta;
      r2 += delta;
      r3 = flush_subnormal(r3 + c3 * delta);
      r4 = flush_subnormal(r4 + c4 * delta);
      r5 = flush_subnormal(r5 + c5 * delta);
      auto& [w1, w2, w3, w4] = gear_[i].w;
      const Spin<D> dw = (dt * p_.inv_inertia[i]) * t - w1;
      p_.w[i] += s0 * dw;
      w1 += dw;
      w2 = flush_subnormal(w2 + s2 * dw);
      w3 = flush_subnormal(w3 + s3 * dw);
      w4 = flush_subnormal(w4 + s4 * dw);
    }
  }

  // Per particle: gravity plus its slices in block order, the half kick with the new force
  // (h = 0 only sets the forces), then, with `and_drift`, the next step's half kick and drift.
  void sum_kick_drift(double h, double dt, bool and_drift, double& my_max_disp2) {
    double m = 0.0;
    const auto [b0, b1] = my_blocks();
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
  template <bool kDrift>
  void kick_drift_rows_impl(std::uint32_t b, std::uint32_t r0, std::uint32_t r1, double h,
                            double dt, double& m) {
    const Vec<D> g = cfg_.gravity_m_s2;
    const double extra = 2 * cfg_.velocity_prediction - 1;  // see SimulationConfig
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
    double mm = m;
    // One particle: gravity plus the entries `take(i, fi, ti)` adds (in block order, clearing
    // them: see take_totals), then the kicks and the drift.
    auto one = [&](std::size_t i, auto&& take) {
      Vec<D> fi = g / inv_mass[i];
      Spin<D> ti = zero_spin<D>();
      take(i, fi, ti);
      f[i] = fi;
      tau[i] = ti;
      const Vec<D> dv = (h * inv_mass[i]) * fi;
      const Spin<D> dw = (h * inv_inertia[i]) * ti;
      if constexpr (kDrift) {
        const Vec<D> vi = (v[i] + dv) + dv;
        const Spin<D> wi = (w[i] + dw) + dw;
        const Vec<D> xi = x[i] + dt * vi;
        v[i] = vi;
        x[i] = xi;
        vp[i] = vi + extra * dv;
        w[i] = wi;
        if constexpr (Tangential::has_force) wp[i] = wi + extra * dw;
        mm = std::max(mm, (xi - ref[i]).squaredNorm());
      } else {
        v[i] += dv;
        w[i] += dw;
      }
    };
    auto add = [&](std::size_t entry, Vec<D>& fi, Spin<D>& ti) {
      Accumulator& a = acc[entry];
      fi += a.force;
      if constexpr (Tangential::has_force) ti += a.torque;
      a = Accumulator{};
    };
    const ForceBlocks::Cover cover = blocks_.simple_cover(b);
    if (cover.simple) {
      // Entries by arithmetic: block b's slice, and before it block b - 1's where it reaches.
      const std::size_t own = cover.own_offset, prev = cover.previous_offset;
      const std::size_t split = std::clamp<std::size_t>(cover.previous_reach, r0, r1);
      for (std::size_t i = r0; i < split; ++i)
        one(i, [&](std::size_t k, Vec<D>& fi, Spin<D>& ti) {
          add(prev + k, fi, ti);
          add(own + k, fi, ti);
        });
      for (std::size_t i = split; i < r1; ++i)
        one(i, [&](std::size_t k, Vec<D>& fi, Spin<D>& ti) { add(own + k, fi, ti); });
    } else {
      for (std::size_t i = r0; i < r1; ++i)
        one(i, [&](std::size_t k, Vec<D>& fi, Spin<D>& ti) {
          for (auto c = blocks_.cover_begin(k); c < blocks_.cover_begin(k + 1); ++c)
            add(blocks_.cover(c), fi, ti);
        });
    }
    m = mm;
  }

  Normal normal_;
  Tangential tangential_;
  SimulationConfig<D> cfg_;
  std::vector<Wall<D>> walls_;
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
  std::vector<GearState> gear_;  // only with Integrator::gear5
  std::vector<Accumulator> accumulator_;
  // One slot per thread for its largest displacement, a cache line apart.
  static constexpr std::size_t kSlotStride = 8;
  int planned_threads_ = 1;           // team size the block split was planned for
  std::vector<double> busy_slot_;     // per thread, a cache line apart: see record_busy_time
  std::vector<double> thread_speed_;  // work per second of each thread in the last advance()
  std::vector<double> displacement_slot_;
  std::vector<Vec<D>> pair_hist_, wall_hist_;  // only with history
  std::vector<std::int64_t> p_id_at_build_;    // only with history
};

}  // namespace granflow
