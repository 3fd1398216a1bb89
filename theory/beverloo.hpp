// Dense-branch discharge laws (physics.md section 3):
//   Beverloo:  Q = C A (D - k d)^p,   p = 3/2 in 2D, 5/2 in 3D, or free
//   Mankoc:    Q = C A (D - d)^p [1 - (1/2) exp(-b (D - d)/d)]   (k fixed at 1; form recalled
//              from Mankoc et al., Granular Matter 9, 407 (2007), marked [K] in physics.md)
//   Janda:     Q = C A D^p [1 - alpha1 exp(-D / (2 alpha2))]   (Janda, Zuriguel & Maza, PRL 108,
//              248001 (2012): self-similar outlet profiles; the exit-density deficit decays over
//              alpha2, a few d; no k d offset; C lumps phi_inf sqrt(gamma) and the profile
//              integral)
// with A = n sqrt(g) for a number rate (n: grains per area in 2D, per volume in 3D) or
// A = rho_bulk sqrt(g) for a mass rate. D exit size [m], d grain diameter [m].
#pragma once

#include "theory/fit.hpp"

namespace granflow::theory {

struct DischargeSetup {
  int dimension = 2;
  double grain_diameter_m = 2e-3;
  double prefactor = 1;  // A: n sqrt(g) [m^-(D) m^1/2 s^-1] or rho sqrt(g)
  bool free_exponent = false;
  // The file line of each point, for messages ("line 4: ..."); empty: "data row k" (1-based).
  std::vector<std::size_t> source_lines;
};

double beverloo_exponent(int dimension);

Model beverloo_model(const DischargeSetup& s);
Model mankoc_model(const DischargeSetup& s);
Model janda_model(const DischargeSetup& s);

// Fits Beverloo with a start from the linearised form Q^{1/p} = (C A)^{1/p} (D - k d).
// Refuses too few points and data with D <= k d.
FitResult fit_beverloo(const DischargeSetup& s, const std::vector<double>& exit_m,
                       const std::vector<double>& rate, const std::vector<double>& sigma = {});
FitResult fit_mankoc(const DischargeSetup& s, const std::vector<double>& exit_m,
                     const std::vector<double>& rate, const std::vector<double>& sigma = {});
// Three parameters: refuses fewer than four points.
FitResult fit_janda(const DischargeSetup& s, const std::vector<double>& exit_m,
                    const std::vector<double>& rate, const std::vector<double>& sigma = {});

}  // namespace granflow::theory
