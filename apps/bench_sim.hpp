// The benchmarks' simulations: the scene's Kuwabara-Kono normal and viscous Coulomb tangential
// laws (the paper's family, the only one the benchmarks time), its auto dt, gravity and skin,
// on the walls given. One place for the dense, dilute, tube and lattice cases.
#pragma once

#include <stdexcept>
#include <variant>
#include <vector>

#include "dem/law_registry.hpp"
#include "dem/scene.hpp"
#include "dem/scene_resolve.hpp"
#include "dem/simulation.hpp"

namespace granflow::app {

template <int D, class WallT>
using BenchSim = Simulation<D, KuwabaraKonoNormal, ViscousCoulombTangential, WallT>;

// Throws std::invalid_argument, naming `user`, unless the scene's laws are those two.
template <int D, class WallT>
BenchSim<D, WallT> bench_sim(const Scene& scene, const std::vector<WallT>& walls,
                             const char* user) {
  const NormalLaw normal = make_normal(scene);
  const TangentialLaw tangential = make_tangential(scene);
  if (!std::holds_alternative<KuwabaraKonoNormal>(normal) ||
      !std::holds_alternative<ViscousCoulombTangential>(tangential))
    throw std::invalid_argument(std::string(user) +
                                " needs contact.normal_law = kuwabara_kono and "
                                "contact.tangential_law = viscous_coulomb");
  SimulationConfig<D> config;
  config.dt_s = check_time_step(scene).dt_s;
  config.gravity_m_s2 = Vec<D>::Zero();
  config.gravity_m_s2[1] = -scene.g_m_s2;
  config.skin_m = scene.skin_m;
  return BenchSim<D, WallT>(std::get<KuwabaraKonoNormal>(normal),
                            std::get<ViscousCoulombTangential>(tangential), config, walls);
}

}  // namespace granflow::app
