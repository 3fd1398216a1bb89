// granflow bench --case tube: the experiment's tube (Huang et al. 2006, Sec. 2; the scene
// data/scenes/experiment3d.ini, which apps/CMakeLists.txt copies beside the executable), closed
// and filled with its beads, so the 3D neighbour search and the walls of revolution are timed at
// a known contact count beside the 2D dense pile.
#pragma once

#include <array>
#include <string>
#include <vector>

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
// A packing poured into the closed tube by the scene's own inflow, as the 2D pile is into the
// closed channel (data/bench/tube_poured_5000.csv, made by scripts/pour_tube_packing.sh; rows
// x, y, z, vx, vy, vz, wx, wy, wz in SI units). A random pile: the fcc lattice above is cut by
// the cylinder and lists 2.6 pairs a touching one, a poured pile about 1.3 as the 2D pile.
using TubeRow = std::array<double, 9>;
std::vector<TubeRow> read_tube_packing(const std::string& path);
// The scene's closed tube holding those beads (monodisperse at radius_m), primed, not stepped.
TubeSim tube_poured(const Scene& scene, const std::vector<TubeRow>& rows);

// The bench's settling: touching beads loaded through the column (about 4 contacts per bead).
inline constexpr int kTubeSettleSteps = 5000;

}  // namespace granflow::app
