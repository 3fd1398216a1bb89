// Inflow at the top: grains due at `rate` are placed at uniformly random positions in the
// insertion band, never overlapping a grain or a wall (up to max_attempts tries each pass);
// what does not fit waits in the queue for the next pass. In fixed-N mode (the paper's dense
// runs) the constant-rate inflow stops once N reaches the threshold and every grain that leaves
// is re-inserted instead.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "dem/grain_spec.hpp"
#include "dem/rng.hpp"
#include "dem/state_archive.hpp"
#include "dem/vec.hpp"

namespace granflow {

template <int D>
class Inflow {
 public:
  struct Config {
    double rate_per_s = 0;
    double speed_m_s = 0;
    Vec<D> band_lo, band_hi;  // box the grain centres (less a radius) must fit in
    std::int64_t max_attempts = 50;
    std::int64_t fixed_n = 0;
    // A tube's band (3D): centres within this radius less a grain's of the tube's axis, the
    // vertical line through (disc_x_m, disc_z_m) (radius 0: the whole box).
    double disc_radius_m = 0;
    double disc_x_m = 0, disc_z_m = 0;
  };

  Inflow(Config c, GrainSpec g, std::uint64_t seed) : cfg_(c), grain_(g), rng_(seed) {}

  std::int64_t inserted() const { return inserted_; }
  std::int64_t inserted_by_rate() const { return inserted_by_rate_; }
  double queued() const { return owed_; }
  bool fixed_mode() const { return fixed_mode_; }
  double fixed_mode_since_s() const { return fixed_since_s_; }
  std::int64_t failed_attempts() const { return failed_attempts_; }

  // Saves or restores everything that changes during a run (checkpoints).
  void visit_state(StateArchive& a) {
    a.value("inflow.rng", rng_.state());
    a.value("inflow.owed", owed_);
    a.value("inflow.last_t", last_t_);
    a.value("inflow.fixed_since_s", fixed_since_s_);
    a.value("inflow.fixed_mode", fixed_mode_);
    a.value("inflow.inserted", inserted_);
    a.value("inflow.inserted_by_rate", inserted_by_rate_);
    a.value("inflow.failed_attempts", failed_attempts_);
    a.value("inflow.next_id", next_id_);
    a.items("inflow.near", near_);
  }

  // One boundary pass at time t; `removed_since_last` grains left since the previous pass.
  // `add(x, v, r, m, I, id)` inserts a grain; `energy_in` accumulates kinetic + potential energy
  // of what was inserted (for the guard's energy budget), with potential relative to `ref`.
  template <class Sim>
  void pass(Sim& sim, double t, std::int64_t removed_since_last, double& energy_in,
            const Vec<D>& ref) {
    auto& p = sim.particles();
    if (!fixed_mode_ && cfg_.fixed_n > 0 && static_cast<std::int64_t>(p.size()) >= cfg_.fixed_n) {
      fixed_mode_ = true;
      fixed_since_s_ = t;
      owed_ = 0;
    }
    if (fixed_mode_) {
      owed_ += static_cast<double>(removed_since_last);
    } else {
      owed_ += cfg_.rate_per_s * (t - last_t_);
    }
    last_t_ = t;
    if (owed_ < 1.0) return;

    // Grains that could touch the band: checked against every placement attempt.
    const double reach = grain_.radius_max_m;
    near_.clear();
    for (std::size_t i = 0; i < p.size(); ++i) {
      bool in = true;
      for (int a = 0; a < D; ++a)
        in = in && p.x[i][a] > cfg_.band_lo[a] - reach - p.radius[i] &&
             p.x[i][a] < cfg_.band_hi[a] + reach + p.radius[i];
      if (in) near_.push_back({p.x[i], p.radius[i]});
    }
    Vec<D> vel = Vec<D>::Zero();
    vel[1] = -cfg_.speed_m_s;
    const Vec<D> g = sim.config().gravity_m_s2;
    while (owed_ >= 1.0) {
      const double r = grain_.radius_min_m == grain_.radius_max_m
                           ? grain_.radius_min_m
                           : rng_.uniform(grain_.radius_min_m, grain_.radius_max_m);
      bool placed = false;
      for (std::int64_t k = 0; k < cfg_.max_attempts && !placed; ++k) {
        Vec<D> x = place(r);
        bool free = true;
        for (const auto& n : near_) {
          const double s = n.r + r;
          if ((n.x - x).squaredNorm() < s * s) {
            free = false;
            break;
          }
        }
        if (!free) {
          ++failed_attempts_;
          continue;
        }
        const double m = grain_.mass(r);
        sim.add_particle(x, vel, r, m, grain_.inertia(r), next_id_++);
        energy_in += 0.5 * m * vel.squaredNorm() - m * g.dot(x - ref);
        near_.push_back({x, r});
        placed = true;
      }
      if (!placed) break;  // the band is full for now: keep the rest queued
      owed_ -= 1.0;
      ++inserted_;
      if (!fixed_mode_) ++inserted_by_rate_;
    }
  }

 private:
  // A uniform position for a grain of radius r in the band: in the box less r, or (a tube) in the
  // disc less r, drawn from its square until inside (on average 4 / pi draws).
  Vec<D> place(double r) {
    Vec<D> x;
    for (int a = 0; a < D; ++a) x[a] = rng_.uniform(cfg_.band_lo[a] + r, cfg_.band_hi[a] - r);
    if constexpr (D == 3) {
      if (cfg_.disc_radius_m > 0) {
        const double cx = cfg_.disc_x_m, cz = cfg_.disc_z_m, q = cfg_.disc_radius_m - r;
        while ((x[0] - cx) * (x[0] - cx) + (x[2] - cz) * (x[2] - cz) > q * q) {
          x[0] = rng_.uniform(cx - q, cx + q);
          x[2] = rng_.uniform(cz - q, cz + q);
        }
      }
    }
    return x;
  }

  struct Near {
    Vec<D> x;
    double r;
  };
  Config cfg_;
  GrainSpec grain_;
  SplitMix64 rng_;
  double owed_ = 0, last_t_ = 0, fixed_since_s_ = -1;
  bool fixed_mode_ = false;
  std::int64_t inserted_ = 0, inserted_by_rate_ = 0, failed_attempts_ = 0, next_id_ = 0;
  std::vector<Near> near_;
};

}  // namespace granflow
