// granflow bench --case tube: the experiment's tube (Huang et al. 2006, Sec. 2; the scene
// data/scenes/experiment3d.ini, which apps/CMakeLists.txt copies beside the executable), closed
// and filled with its beads, so the 3D neighbour search and the walls of revolution are timed at
// a known contact count beside the 2D dense pile.
#pragma once

#include "dem/law_registry.hpp"
#include "dem/revolved_wall.hpp"
#include "dem/scene.hpp"
#include "dem/simulation.hpp"

namespace granflow::app {

using TubeSim = Simulation<3, KuwabaraKonoNormal, ViscousCoulombTangential, RevolvedWall>;

// The scene's tube closed at the bottom, filled with its beads (monodisperse at radius_m) on a
// face-centred cubic lattice of touching neighbours up to the lid, and stepped `settle_steps`
// under gravity. Throws std::invalid_argument unless the scene is a tube with the paper's laws
// (Kuwabara-Kono, viscous Coulomb).
TubeSim tube_packing(const Scene& scene, int settle_steps);
// The bench's settling: touching beads loaded through the column (about 4 contacts per bead).
inline constexpr int kTubeSettleSteps = 5000;

}  // namespace granflow::app
