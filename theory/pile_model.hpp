// The paper's explanation made quantitative: in dilute flow the outflow Q(h) first rises with
// the pile height h above the exit (more grains at the exit) and then falls (collisions in the
// pile slow them), so it has a maximum Q_max(D, v_arr). An inflow above Q_max cannot be carried
// dilutely: the flow turns dense. The critical exit size d_c(v_arr) is the root of
// Q_max(D, v_arr) = Q_in.
//
// Q(h) is the effusion flux of a gas with number density n, downward mean speed u and
// per-component velocity variance sigma^2 at the exit (physics.md 4, item 4):
//     Q = n A [u Phi(u/sigma) + sigma phi(u/sigma)]
// with A the exit's measure: its width D in 2D (n per area), the area pi D^2/4 of a circular
// orifice in 3D (n per volume). The one-way flux through a plane element depends only on the
// velocity component normal to it, so the same bracket holds in both.
// with laws for n, u, sigma against h (own proposal, to be calibrated on coarse-grained fields):
//     n(h)     = n_sat (1 - exp(-h/h_n))
//     u(h)     = a v_arr exp(-h/h_u) + sqrt(c g D) (1 - b exp(-h/h_r)) exp(-h/h_d)
//                + a_p sqrt(g D) (h/h_p) exp(1 - h/h_p)
//                (arrival speed decays in the pile; a floor from the Beverloo exit speed, which
//                 a shallow pile has not yet built up (b, h_r; b = 0: no rise) and collisions in
//                 a deep pile slow over h_d (h_d = infinity: no slowing); and a pile-driven
//                 drift: at small h the grains at the exit are mostly rebounds off the floor
//                 beside it, with no net downward speed, a growing pile damps the rebounds and
//                 drives a downward drift, a deep one slows it by collisions; the one-hump law
//                 peaks at a_p sqrt(g D) at h = h_p (a_p = 0: none). The sqrt(g D) makes the
//                 exit speed scale as Beverloo's, so Q_max ~ D^{3/2}: measured on engine runs
//                 at D = 14, 18 and 24 mm, data/results/pile_calibration/README.md)
//     sigma(h) = s v_arr exp(-h/h_s) + sigma_floor
#pragma once

#include <cmath>
#include <string>

namespace granflow::theory {

struct PileParameters {
  // 2: an exit slot (n per m^2); 3: a circular orifice (n per m^3: n_sat_per_m2 keeps the 2D
  // name, as the samples CSV's column does).
  int dimension = 2;
  double n_sat_per_m2 = 4 * 0.65 / (3.14159265358979 * 4e-6);  // Hou's exit packing 0.65, d = 2 mm
  double h_n_m = 4e-3;      // pile height over which the exit density builds up
  double a = 1.0;           // fraction of the arrival speed kept at the exit
  double h_u_m = 6e-3;      // pile height over which the arrival speed is lost
  double c = 1.0;           // exit-speed floor u_floor = sqrt(c g D)
  double h_d_m = INFINITY;  // pile height over which collisions slow the floor (inf: never)
  double b = 0.0;           // deficit of the floor in a shallow pile (0: none)
  double h_r_m = 5e-3;      // pile height over which the floor builds up
  double a_p = 0.0;         // peak pile-driven exit speed in units of sqrt(g D) (0: none)
  double h_p_m = 25e-3;     // pile height of that peak (engine runs: 20-25 mm, D = 14-24 mm)
  double s = 0.3;           // fluctuation fraction of the arrival speed
  double h_s_m = 6e-3;
  double sigma_floor_m_s = 0.0;
  double g_m_s2 = 9.8;
};

struct PileState {
  double n_per_m2, u_m_s, sigma_m_s;
};

PileState pile_state(const PileParameters& p, double h_m, double exit_m, double arrival_m_s);
// The exit's measure A: its width in 2D, its area pi D^2/4 in 3D.
double exit_measure(int dimension, double exit_m);
// Number flux through an exit of measure A [grains/s] (2D: per unit depth folded into n
// [1/m^2]; 3D: n [1/m^3] through the area A [m^2]).
double effusion_flux(double n, double exit_measure, double u_m_s, double sigma_m_s);
double dilute_flux(const PileParameters& p, double h_m, double exit_m, double arrival_m_s);

struct FluxMaximum {
  double q_max_per_s;
  double h_at_max_m;
};
// Maximum over h in (0, h_limit] (golden-section/Brent minimisation, GSL) after a coarse scan
// that brackets the global maximum.
FluxMaximum max_dilute_flux(const PileParameters& p, double exit_m, double arrival_m_s,
                            double h_limit_m = 0.1);

// Root of Q_max(D) = Q_in for D in [d_lo, d_hi] (GSL Brent). Throws std::domain_error naming the
// bracket when Q_max - Q_in does not change sign in it.
double critical_exit_size(const PileParameters& p, double inflow_per_s, double arrival_m_s,
                          double d_lo_m, double d_hi_m);

}  // namespace granflow::theory
