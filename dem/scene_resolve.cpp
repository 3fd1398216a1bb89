#include "dem/scene_resolve.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <string>
#include <variant>

#include "dem/law_registry.hpp"
#include "dem/scene_keys.hpp"

namespace granflow {

namespace {

// Default dt: t_contact / 50 (physics.md 1.6).
constexpr double kAutoStepsPerContact = 50.0;

// The limits at the scene's largest expected impact, whatever its dt.
TimeStepCheck time_step_limits(const Scene& s) {
  TimeStepCheck c;
  c.impact_speed_m_s = expected_impact_speed(s);
  const double m_eff = 0.5 * grain_spec(s).mass(s.min_radius());
  const NormalLaw law = make_normal(s);
  c.contact_time_s =
      std::visit([&](const auto& l) { return l.contact_time(m_eff, c.impact_speed_m_s); }, law);
  // An explicit dashpot overshoots once dt exceeds m_eff / gamma (gamma = dF/dxi_dot at the
  // largest overlap of the impact): the limit of strongly damped contacts.
  const double gamma = std::visit(
      [&](const auto& l) { return l.damping(l.max_overlap(m_eff, c.impact_speed_m_s)); }, law);
  c.damping_limit_s = gamma > 0 ? m_eff / gamma : std::numeric_limits<double>::infinity();
  c.dt_s = s.dt_s;
  c.dt_limit_s = std::min(c.contact_time_s / s.min_steps_per_contact, c.damping_limit_s);
  return c;
}

}  // namespace

GrainSpec grain_spec(const Scene& s) {
  return {s.min_radius(), s.max_radius(), s.density_kg_m3, s.shape == "disc", s.disc_thickness_m};
}

double expected_impact_speed(const Scene& s) {
  return std::max(arrival_speed_m_s(s), kMinImpactSpeed);
}

void resolve(Scene& s) {
  // Softening that keeps every binary collision's restitution (physics.md 7): e depends on
  // beta ~ kappa_n k_n^{-3/5}; each stiffness-like key's exponent is in the key table.
  const double f = s.stiffness_scale;
  for (const auto& k : scene_keys()) {
    if (k.softening_exponent == 0) continue;
    double& x = s.*(k.real_member);
    x = k.softening_exponent == -1 ? x / f : x * std::pow(f, k.softening_exponent);
  }
  if (s.dt_s == 0.0) {
    const TimeStepCheck c = time_step_limits(s);
    s.dt_s = std::min(c.contact_time_s / kAutoStepsPerContact, 0.5 * c.damping_limit_s);
    // All 17 digits: the resolved scene, given back as a file, runs with this very step.
    char text[48];
    std::snprintf(text, sizeof text, "%.17g  # auto", s.dt_s);
    s.values["run.dt_s"] = text;
  }
}

std::string TimeStepCheck::explain() const {
  std::ostringstream o;
  o << "dt = " << dt_s << " s; contact time " << contact_time_s << " s at the largest expected "
    << "impact speed " << impact_speed_m_s << " m/s; dt / t_contact = " << dt_s / contact_time_s
    << " (limit " << dt_limit_s / contact_time_s << ", i.e. dt <= " << round_down_6(dt_limit_s)
    << " s";
  if (dt_limit_s == damping_limit_s)
    o << ", set by the damping: m_eff / gamma = " << damping_limit_s << " s";
  o << ")";
  return o.str();
}

TimeStepCheck check_time_step(const Scene& s) {
  if (!(s.dt_s > 0))
    throw SceneError("key 'run.dt_s' = " + std::to_string(s.dt_s) +
                     " s: the scene was not resolved (make it with load_scene or "
                     "scene_from_text); allowed: (0, 1] s");
  const TimeStepCheck c = time_step_limits(s);
  if (s.guard_enabled && c.dt_s > c.dt_limit_s * (1 + 1e-12)) {
    std::ostringstream o;
    o << "key 'run.dt_s' = " << s.dt_s << " s is above the stability limit: " << c.explain()
      << "; allowed: (0, " << round_down_6(c.dt_limit_s) << "] s (or guard.enabled = false)";
    throw SceneError(o.str());
  }
  return c;
}

double round_down_6(double x) {
  if (!(x > 0) || !std::isfinite(x)) return x;
  const double unit = std::pow(10.0, std::floor(std::log10(x)) - 5);
  double r = std::floor(x / unit) * unit;
  while (r > x) r -= unit;
  return r;
}

}  // namespace granflow
