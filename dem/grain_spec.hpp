// A scene's grains as the engine sees them: radii, density, sphere or disc.
#pragma once

#include <cmath>

namespace granflow {

struct GrainSpec {
  double radius_min_m, radius_max_m;  // equal for monodisperse
  double density_kg_m3;
  bool disc;  // disc of thickness t, else sphere
  double disc_thickness_m;

  double mass(double r) const {
    return disc ? M_PI * r * r * disc_thickness_m * density_kg_m3
                : 4.0 / 3.0 * M_PI * r * r * r * density_kg_m3;
  }
  double inertia(double r) const { return (disc ? 0.5 : 0.4) * mass(r) * r * r; }
};

}  // namespace granflow
