// granflow bench --case scaling, its contact-rich series (issue 17 §4): lattices of touching
// grains in closed boxes under gravity, so the cost against N is timed where every grain has
// contacts, not only where the pair list is traversed (the gapped lattice of the same case holds
// none). 2D: the paper's grains and law; 3D: the experiment's beads and law, as the tube case,
// in a box of flat walls.
#pragma once

#include <cstddef>

#include "dem/law_registry.hpp"
#include "dem/scene.hpp"
#include "dem/simulation.hpp"
#include "dem/walls.hpp"

namespace granflow::app {

using LatticeSim2 = Simulation<2, KuwabaraKonoNormal, ViscousCoulombTangential, Wall<2>>;
using LatticeSim3 = Simulation<3, KuwabaraKonoNormal, ViscousCoulombTangential, Wall<3>>;

// About n grains of the scene on a hexagonal lattice of touching neighbours (2R apart, less 1e-5
// of it, so each contact carries a force from the start) filling a
// closed box about as wide as tall, stepped `settle_steps` under gravity. Throws
// std::invalid_argument unless the scene's laws are Kuwabara-Kono and viscous Coulomb.
LatticeSim2 touching_hex_lattice(const Scene& scene, std::size_t n, int settle_steps);
// The same in 3D: a face-centred cubic lattice of touching beads (12 neighbours in the bulk) in a
// closed cubic box (the side one cell and a diameter over the lattice: the walls leave it room).
LatticeSim3 touching_fcc_lattice(const Scene& scene, std::size_t n, int settle_steps);

}  // namespace granflow::app
