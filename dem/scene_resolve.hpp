// What a scene resolves to once all its keys are read: the softened stiffnesses, the automatic
// time step, its grains. `resolve` runs inside scene_from_text, so every Scene is resolved and
// nothing downstream changes one (run, sweep keys, exports and checks see the same numbers).
#pragma once

#include <cmath>
#include <string>

#include "dem/grain_spec.hpp"
#include "dem/scene.hpp"

namespace granflow {

// Applies contact.stiffness_scale to each stiffness-like key (its exponent is in the key table)
// and sets run.dt_s = 0 to the automatic step. Called once, by scene_from_text.
void resolve(Scene& scene);

GrainSpec grain_spec(const Scene& s);

// The speed at the exit of a grain inserted at v0 that falls the channel's height,
// sqrt(v0^2 + 2 g L) (the paper's arrival speed; physics.md 1.6): the largest expected impact
// speed, and the speed the pile-height model is calibrated at.
inline double arrival_speed_m_s(const Scene& s) {
  return std::sqrt(s.inflow_speed_m_s * s.inflow_speed_m_s + 2.0 * s.g_m_s2 * s.height_m);
}

// The least impact speed any estimate assumes, so that a scene with g = 0 and v0 = 0 still gets a
// finite Hertz contact time (own choice).
inline constexpr double kMinImpactSpeed = 0.1;  // m/s

// The largest impact speed a scene expects: its arrival speed sqrt(v0^2 + 2 g L), at least
// kMinImpactSpeed.
double expected_impact_speed(const Scene& s);

struct TimeStepCheck {
  double impact_speed_m_s;  // largest expected impact speed, sqrt(v0^2 + 2 g L)
  double contact_time_s;    // of a pair of the smallest grains at that speed
  double dt_s;              // the scene's (resolved) time step
  double dt_limit_s;        // min(contact_time / guard.min_steps_per_contact, damping limit)
  double damping_limit_s;   // m_eff / (dF/dxi_dot at the largest overlap): explicit dashpot
  std::string explain() const;
};

// The scene's time step against its limit; throws SceneError when above it (with
// guard.enabled), naming the key, the numbers and the allowed range.
TimeStepCheck check_time_step(const Scene& scene);

// x rounded down to 6 significant digits: an advised limit printed this way is itself accepted
// (rounded to nearest, 1.02848e-06 could print as a value just above the limit).
double round_down_6(double x);

}  // namespace granflow
