// Why a contact is deeper than guard.max_overlap_fraction allows, in words a user can act on.
// The overlap found is set against the deepest overlaps a head-on impact at the scene's arrival
// speed (or the run's top speed so far, if higher) would press: on a wall (effective mass m) and
// between two grains (m/2), physics.md 1.4. Within those, impacts explain it and a stiffer contact
// or a slower arrival cures it; well beyond them the contacts carry load (the weight of the grains
// above), which neither the time step nor the arrival speed changes, only the stiffness.
#pragma once

#include <sstream>
#include <string>

namespace granflow {

struct OverlapFacts {
  double found_over_radius = 0;        // the deepest overlap of the failing check, in R
  double wall_impact_over_radius = 0;  // a head-on wall impact at speed_m_s, in R
  double pair_impact_over_radius = 0;  // a head-on grain-grain impact at speed_m_s, in R
  double speed_m_s = 0;  // the expected arrival speed, or the run's top speed if higher
};

// Beyond this factor over the wall impact the overlap is called load: a grain hitting a jammed
// pile is at most wall-like (effective mass m), and a chain of grains adds little within the
// short contact time; 1.5 leaves room for the damping and the step's discreteness.
inline constexpr double kLoadOverImpactFactor = 1.5;

inline bool overlap_is_load(const OverlapFacts& f) {
  return f.found_over_radius > kLoadOverImpactFactor * f.wall_impact_over_radius;
}

inline std::string explain_overlap(const OverlapFacts& f) {
  std::ostringstream o;
  o << "a head-on impact at " << f.speed_m_s
    << " m/s (the scene's arrival speed, or the run's top speed if higher) presses at most "
    << f.wall_impact_over_radius << " R on a wall and " << f.pair_impact_over_radius
    << " R between two grains: ";
  if (overlap_is_load(f))
    o << "this overlap is more than " << kLoadOverImpactFactor
      << " times that, so it comes from load (the weight of the grains above), not impacts, "
         "and no time step cures it; soften the contact less (contact.stiffness_scale) or "
         "hold a lower pile";
  else
    o << "impacts explain this overlap; soften the contact less (contact.stiffness_scale) or "
         "slow the arrivals";
  return o.str();
}

}  // namespace granflow
