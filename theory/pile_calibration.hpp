// Calibration of the pile-height model's exit laws (pile_model.hpp) on measured exit states, and
// the critical exit size with its uncertainty propagated from the fitted parameters.
//
// Each sample is one frame's state just above the exit (coarsegrain/exit_sampler.hpp): pile
// height h, number density n, downward mean speed u and velocity spread sigma. The three laws
//     n(h) = n_sat (1 - exp(-h/h_n)),
//     u(h) = a v exp(-h/h_u) + sqrt(c g D) (1 - b exp(-h/h_r)) exp(-h/h_d)
//            + a_p sqrt(g D) (h/h_p) exp(1 - h/h_p),
//     sigma(h) = s v exp(-h/h_s) + sigma_floor
// are fitted separately (GSL nonlinear least squares, theory/fit.hpp), each in the form its
// samples support: u and sigma with or without the arrival-speed memory (a, h_u; s, h_s), u with
// or without the collisional slowing of the floor (h_d) and its build-up in a shallow pile
// (b, h_r; offered with the slowing and without the memory), and u as the pile-driven drift
// (a_p, h_p) alone, over a constant floor or over the slowed floor. The form with the lowest AIC
// among those whose every parameter exceeds its standard error is kept; a term left out is set
// absent (a = 0, s = 0, b = 0, a_p = 0, h_d = infinity) and its other parameter keeps its given
// value. At v = 0 the arrival-speed terms vanish and are never offered.
#pragma once

#include <functional>
#include <vector>

#include "theory/fit.hpp"
#include "theory/pile_model.hpp"

namespace granflow::theory {

struct PileSample {
  double h_m;        // pile height above the exit
  double n_per_m2;   // number density just above the exit
  double u_m_s;      // mean downward speed there
  double sigma_m_s;  // per-component velocity spread there
};

// The frames are not spread evenly in h: a run dwells at its steady pile height and crosses
// the heights of the flux maximum quickly, so a fit to the frames themselves is dominated by a
// few heights and flattens the maximum it is meant to find (on engine runs it put Q_max 10-15%
// below the measured peak). By default each law is fitted to the means of bins of h, weighted by
// their standard errors; the bins with fewer than min_bin_frames frames are left out. Where
// fewer than 5 bins qualify (or bin_width_m = 0) the frames are fitted directly, unweighted.
struct PileFitOptions {
  double bin_width_m = 2.5e-3;      // about one grain radius of pile height
  std::size_t min_bin_frames = 10;  // a bin's standard error from at least this many frames
};

struct PileCalibration {
  PileParameters parameters;
  double exit_m = 0, arrival_m_s = 0;  // where the samples were taken
  double h_min_m = 0, h_max_m = 0;     // the pile heights they span
  // The form chosen for each law (index into the candidates, pile_calibration.cpp).
  int form[3] = {0, 0, 0};
  FitResult density, speed, spread;  // n(h), u(h), sigma(h)
  // Bin means fitted (their number), or 0: the frames. A weighted fit with chi^2/dof > 1 (the
  // law is not exact, or frames 2 ms apart are not independent) has its errors scaled by
  // sqrt(chi^2/dof).
  std::size_t bins = 0;
};

// Throws FitRefused (with the reason) when the samples cannot determine a law: fewer samples
// than parameters, or no spread in h.
PileCalibration calibrate_pile(const std::vector<PileSample>& samples, double exit_m,
                               double arrival_m_s, const PileParameters& start = {},
                               const PileFitOptions& options = {});

struct CriticalSize {
  double d_c_m = 0;
  double sigma_m = 0;  // one standard error, linear propagation of the fit covariances
};
// The model's maximum dilute flux at the calibration's own exit and speed, and whether it lies
// within the pile heights the samples span (else the piles never passed it: not a measurement).
struct CalibratedMaximum {
  FluxMaximum flux;
  bool sampled;
};
CalibratedMaximum calibrated_maximum(const PileCalibration& cal);

// One standard error of any quantity computed from the calibrated parameters: sigma^2 = J C J^T,
// J the central-difference gradient of the quantity in the fitted parameters, C block-diagonal
// over the three independent fits. Infinite when the quantity depends on a parameter the samples
// do not determine (its error is infinite, theory/fit.hpp).
double propagated_sigma(const PileCalibration& cal,
                        const std::function<double(const PileParameters&)>& quantity);

// d_c from the calibrated laws, with its propagated_sigma.
CriticalSize critical_exit_size_with_error(const PileCalibration& cal, double inflow_per_s,
                                           double arrival_m_s, double d_lo_m, double d_hi_m);

}  // namespace granflow::theory
