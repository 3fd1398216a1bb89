// A LAMMPS input deck for a granflow scene (issue 14): for runs too big for one node, on the
// engine that already scales over MPI. The mapping of the laws is physics.md 7; what LAMMPS
// cannot express exactly is listed in the deck, on the terminal and in the README.
#pragma once

#include <string>
#include <vector>

#include "dem/scene.hpp"

namespace granflow::app {

struct LammpsDeck {
  std::string input;      // in.granflow
  std::string molecule;   // grain.mol: the inserted grain (diameter, mass)
  std::string dump_name;  // the dump the deck writes, relative to the deck's directory
  std::string sidecar;    // DUMP.granflow: channel and time step for granflow cg / fit pile
  std::vector<std::string> differences;  // what the LAMMPS run does differently, one per line
  double dt_s = 0;
  long long steps = 0, insert_every_steps = 0, frame_every_steps = 0, removal_every_steps = 0;
};

// Throws SceneError naming the key when the scene uses what the deck cannot express at all
// (a law LAMMPS's pair granular has no form for, a size distribution). `match_speed_m_s`: the
// normal impact speed at which LAMMPS's tangential damping is matched to the scene's constant
// kappa_t on average over a binary collision (physics.md 7: 1 m/s).
LammpsDeck make_lammps_deck(Scene scene, double match_speed_m_s);

// Mean of sqrt(xi(t) / xi_max) over an undamped Hertz collision (0.7541...): the factor that
// turns LAMMPS's overlap-dependent tangential damping into a collision-averaged constant.
double hertz_mean_sqrt_overlap_fraction();

}  // namespace granflow::app
