// The critical exit size from calibrations at several exits, without carrying any of them to
// other exits.
//
// A single calibration carries its laws to other exits as the model says (n and the heights
// independent of D, the speeds as sqrt(g D), so Q_max ~ D^{3/2}). Engine runs show Q_max growing
// faster than that at high arrival speed (D^1.8-2.2 at v0 = 2-4 m/s between 14 and 24 mm,
// data/results/pile_calibration/README.md), so a calibration far from d_c carries badly. Here
// each calibration gives the model's Q_max at its own exit only, with its propagated error, and
// Q_max(D) is interpolated between the two exits that bracket Q_in as a power law,
// Q_max = Q_1 (D/D_1)^alpha. Outside the calibrated exits the nearest two are extrapolated, and
// the result says so.
#pragma once

#include <vector>

#include "theory/pile_calibration.hpp"

namespace granflow::theory {

struct ExitMaximum {
  double exit_m = 0;
  double q_max_per_s = 0, sigma_per_s = 0;  // the model's maximum at this exit, one s.e.
  double h_at_max_m = 0;
};

struct CriticalFromExits {
  std::vector<ExitMaximum> exits;  // sorted by exit size
  double d_c_m = 0, sigma_m = 0;   // sigma from the two maxima's errors (independent fits)
  double alpha = 0;                // local exponent of Q_max ~ D^alpha between the two exits
  std::size_t lower = 0;           // exits[lower] and exits[lower + 1] were used
  bool extrapolated = false;       // Q_in lies outside the calibrated maxima
};

// Throws FitRefused, naming the calibration, when there are fewer than two, two share an exit,
// their arrival speeds differ by more than 1%, or a model maximum lies outside the pile heights
// its samples span (the piles never passed it: not a measurement).
CriticalFromExits critical_exit_size_from_exits(const std::vector<PileCalibration>& calibrations,
                                                double inflow_per_s);

}  // namespace granflow::theory
