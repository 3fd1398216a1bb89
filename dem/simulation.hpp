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
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "dem/contact_laws.hpp"
#include "dem/neighbour_list.hpp"
#include "dem/particles.hpp"
#include "dem/walls.hpp"

namespace granflow {

// Below this many particles the loops run on one thread: fork/join costs more than it saves.
inline constexpr std::size_t kParallelThreshold = 1024;

template <int D>
struct SimulationConfig {
  double dt_s = 1e-7;
  Vec<D> gravity_m_s2 = Vec<D>::Zero();
  double skin_m = 2e-4;
  // Velocity used by velocity-dependent forces: v_{n+1/2} + (2 lambda - 1) (dt/2) a_n, i.e.
  // v_n + lambda dt a_n (Groot & Warren 1997). 1: first-order prediction of v_{n+1} (default);
  // 0.5: the half-step velocity, as LAMMPS's velocity Verlet uses.
  double velocity_prediction = 1.0;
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
    lists_dirty_ = true;
  }
  void remove_particle(std::size_t i) {
    p_.swap_remove(i);
    lists_dirty_ = true;
  }

  // Computes the forces of the current state; call once before the first step (and after
  // setting particles by hand).
  void prime() {
    rebuild();
    predict_velocities(0.0);
    pair_forces();
    sum_forces_and_kick(0.0);
  }

  // One velocity-Verlet step: half kick + drift (with the predicted velocities and the largest
  // displacement in the same pass), neighbour check, pair forces, then per-particle sums with the
  // second half kick: one parallel region per step, three loops with their barriers.
  void step() {
    const double dt = cfg_.dt_s, h = 0.5 * dt;
    const std::size_t n = p_.size();
    const bool dirty = lists_dirty_ || n != nl_.reference_positions().size();
    if (vp_.size() != n) {
      vp_.resize(n);
      if constexpr (Tangential::has_force) wp_.resize(n);
    }
    ++step_;
    time_s_ = time0_s_ + static_cast<double>(step_ - step0_) * dt;  // no drift from summing dt
    const double limit2 = 0.25 * nl_.skin() * nl_.skin();
    double max_disp2 = 0.0;
    // One parallel region per step; the rare rebuild runs on one thread between the loops.
#pragma omp parallel if (n >= kParallelThreshold)
    {
      drift(dt, h, dirty, max_disp2);
#pragma omp single
      if (dirty || max_disp2 > limit2) {
        rebuild();
        predict_velocities(h);
      }
      pair_forces();
      sum_forces_and_kick(h);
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
    vp_ = p_.v;
    if constexpr (Tangential::has_force) wp_ = p_.w;
    if constexpr (Tangential::has_history) {
      const auto springs = pair_hist_;  // an extra evaluation must not stretch the springs
      pair_forces();
      pair_hist_ = springs;
    } else {
      pair_forces();
    }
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
        out[nl_.wall_entry[e]] -= wall_contact(i, e).force;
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
      out.push_back({p_.id[i], p_.id[j], pair_[q].force, d});
    }
    for (std::size_t i = 0; i < p_.size(); ++i)
      for (auto e = nl_.wall_begin[i]; e < nl_.wall_begin[i + 1]; ++e) {
        const Vec<D> c = walls_[nl_.wall_entry[e]].closest_point(p_.x[i]);
        if ((p_.x[i] - c).squaredNorm() >= p_.radius[i] * p_.radius[i]) continue;
        out.push_back({p_.id[i], -1 - static_cast<std::int64_t>(nl_.wall_entry[e]),
                       wall_contact(i, e).force, p_.x[i] - c});
      }
    return out;
  }

  std::size_t neighbour_builds() const {
    return nl_.builds();
  }

 private:
  // Tangential force on i for contact point relative velocity vc and normal n (from the other
  // body to i); `hist` is the contact's spring for laws with history (else unused).
  Vec<D> tangential_force(const Vec<D>& vc, const Vec<D>& n, double fn, Vec<D>* hist) const {
    const Vec<D> vt = vc - vc.dot(n) * n;
    if constexpr (std::is_same_v<Tangential, ViscousCoulombTangential>) {
      (void)hist;
      return -tangential_.factor(vt.norm(), fn) * vt;
    } else if constexpr (std::is_same_v<Tangential, CundallStrackTangential>) {
      Vec<D>& xi_t = *hist;
      xi_t -= xi_t.dot(n) * n;  // keep the spring in the current tangent plane
      xi_t += cfg_.dt_s * vt;
      Vec<D> ft = -tangential_.k_t * xi_t - tangential_.gamma_t * vt;
      const double cap = tangential_.mu * fn;
      const double ftn = ft.norm();
      if (ftn > cap) {
        ft *= (ftn > 0.0 ? cap / ftn : 0.0);
        xi_t = -(ft + tangential_.gamma_t * vt) / tangential_.k_t;
      }
      return ft;
    } else {
      static_assert(sizeof(Tangential) == 0, "unknown tangential law");
    }
  }

  struct WallContact {
    Vec<D> force = Vec<D>::Zero();
    Spin<D> torque = zero_spin<D>();
    Vec<D> spring = Vec<D>::Zero();  // updated history (laws with history only)
  };

  // Force and torque on particle i from its wall entry e, with the predicted velocities of the
  // last force evaluation. Does not modify state: the caller stores the updated spring.
  WallContact wall_contact(std::size_t i, std::uint32_t e) const {
    WallContact out;
    const Wall<D>& wall = walls_[nl_.wall_entry[e]];
    const Vec<D> d = p_.x[i] - wall.closest_point(p_.x[i]);
    const double r2 = d.squaredNorm();
    const double ri = p_.radius[i];
    if (r2 >= ri * ri) return out;
    const double r = std::sqrt(r2);
    const Vec<D> n = d / r;
    const Vec<D>& vi = vp_[i];
    const double fn = normal_.force(ri - r, -n.dot(vi));
    out.force = fn * n;
    if constexpr (Tangential::has_force) {
      const Spin<D> arm = ri * wp_[i];
      const Vec<D> vc = vi - cross(arm, n);
      if constexpr (Tangential::has_history) out.spring = wall_hist_[e];
      const Vec<D> ft = tangential_force(vc, n, fn, &out.spring);
      out.force += ft;
      out.torque = -ri * cross(n, ft);
    }
    return out;
  }

  void rebuild() {
    std::vector<std::pair<std::uint64_t, Vec<D>>> old_pairs, old_walls;
    if constexpr (Tangential::has_history) save_history(old_pairs, old_walls);
    nl_.build(p_, walls_, true);
    const std::size_t np = nl_.first.size();
    pair_.resize(np);
    if constexpr (Tangential::has_history) restore_history(old_pairs, old_walls);
    vp_.resize(p_.size());
    if constexpr (Tangential::has_force) wp_.resize(p_.size());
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
  // Orphaned loops: inside step()'s parallel region they are shared among the threads, called
  // outside one (prime(), after a rebuild) they run on the calling thread.
  void drift(double dt, double h, bool dirty, double& max_disp2) {
    const std::size_t n = p_.size();
    const double extra = 2 * cfg_.velocity_prediction - 1;  // see SimulationConfig
    const Vec<D>* ref = nl_.reference_positions().data();
#pragma omp for schedule(static) reduction(max : max_disp2)
    for (std::size_t i = 0; i < n; ++i) {
      const Vec<D> dv = (h * p_.inv_mass[i]) * p_.f[i];
      p_.v[i] += dv;
      p_.x[i] += dt * p_.v[i];
      vp_[i] = p_.v[i] + extra * dv;
      const Spin<D> dw = (h * p_.inv_inertia[i]) * p_.tau[i];
      p_.w[i] += dw;
      if constexpr (Tangential::has_force) wp_[i] = p_.w[i] + extra * dw;
      if (!dirty) max_disp2 = std::max(max_disp2, (p_.x[i] - ref[i]).squaredNorm());
    }
  }

  void predict_velocities(double h) {
    const std::size_t n = p_.size();
    const double e = (2 * cfg_.velocity_prediction - 1) * h;
    for (std::size_t i = 0; i < n; ++i) {
      vp_[i] = p_.v[i] + (e * p_.inv_mass[i]) * p_.f[i];
      if constexpr (Tangential::has_force) wp_[i] = p_.w[i] + (e * p_.inv_inertia[i]) * p_.tau[i];
    }
  }

  void pair_forces() {
    const std::size_t np = nl_.first.size();
#pragma omp for schedule(static)
    for (std::size_t q = 0; q < np; ++q) {
      const std::uint32_t i = nl_.first[q], j = nl_.second[q];
      const Vec<D> d = p_.x[i] - p_.x[j];
      const double sum = p_.radius[i] + p_.radius[j];
      const double r2 = d.squaredNorm();
      if (r2 >= sum * sum) {
        pair_[q] = PairResult{};
        if constexpr (Tangential::has_history) pair_hist_[q].setZero();
        continue;
      }
      const double r = std::sqrt(r2);
      const Vec<D> nrm = d * (1.0 / r);
      const Vec<D> vrel = vp_[i] - vp_[j];
      const double fn = normal_.force(sum - r, -nrm.dot(vrel));
      Vec<D> f = fn * nrm;
      if constexpr (D == 2 && std::is_same_v<Tangential, ViscousCoulombTangential>) {
        // In 2D the tangent is t = (-n_y, n_x) and v_t a scalar: no norm, no projection.
        const Vec<2> t(-nrm.y(), nrm.x());
        const double vt = vrel.dot(t) - (p_.radius[i] * wp_[i] + p_.radius[j] * wp_[j]);
        const double ft = -tangential_.factor(std::abs(vt), fn) * vt;
        f += ft * t;
        pair_[q].spin = ft;  // n x (ft t) = ft
      } else if constexpr (Tangential::has_force) {
        const Spin<D> arm = p_.radius[i] * wp_[i] + p_.radius[j] * wp_[j];
        const Vec<D> vc = vrel - cross(arm, nrm);
        Vec<D> scratch;
        Vec<D>* hist = &scratch;
        if constexpr (Tangential::has_history) hist = &pair_hist_[q];
        const Vec<D> ft = tangential_force(vc, nrm, fn, hist);
        f += ft;
        pair_[q].spin = cross(nrm, ft);
      }
      pair_[q].force = f;
    }
  }

  // Per particle: its pairs in a fixed order, its walls, gravity; then the half kick with the
  // new force (h = 0 only sets the forces).
  void sum_forces_and_kick(double h) {
    const std::size_t n = p_.size();
    const Vec<D> g = cfg_.gravity_m_s2;
#pragma omp for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      Vec<D> f = g / p_.inv_mass[i];
      Spin<D> spin_sum = zero_spin<D>();
      for (auto k = nl_.incident_begin[i]; k < nl_.incident_begin[i + 1]; ++k) {
        const std::uint32_t e = nl_.incident[k];
        const PairResult& r = pair_[e >> 1];
        if (e & 1u) {
          f -= r.force;
        } else {
          f += r.force;
        }
        if constexpr (Tangential::has_force) spin_sum += r.spin;
      }
      // Both bodies of a pair feel the torque -R (n x F_t) (physics.md 1.1).
      Spin<D> t = -p_.radius[i] * spin_sum;
      for (auto e = nl_.wall_begin[i]; e < nl_.wall_begin[i + 1]; ++e) {
        const WallContact c = wall_contact(i, e);
        f += c.force;
        if constexpr (Tangential::has_force) t += c.torque;
        if constexpr (Tangential::has_history) wall_hist_[e] = c.spring;
      }
      p_.f[i] = f;
      p_.tau[i] = t;
      p_.v[i] += (h * p_.inv_mass[i]) * f;
      p_.w[i] += (h * p_.inv_inertia[i]) * t;
    }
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
  std::vector<Vec<D>> vp_;
  std::vector<Spin<D>> wp_;
  // Per pair: the force on the first particle and n x F_t (only with tangential force), in one
  // record so the per-particle sum reads one stream.
  struct PairWithSpin {
    Vec<D> force = Vec<D>::Zero();
    Spin<D> spin = zero_spin<D>();
  };
  struct PairOnlyForce {
    Vec<D> force = Vec<D>::Zero();
  };
  using PairResult = std::conditional_t<Tangential::has_force, PairWithSpin, PairOnlyForce>;
  std::vector<PairResult> pair_;
  std::vector<Vec<D>> pair_hist_, wall_hist_;  // only with history
  std::vector<std::int64_t> p_id_at_build_;    // only with history
};

}  // namespace granflow
