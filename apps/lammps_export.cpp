#include "apps/lammps_export.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "coarsegrain/dump_sidecar.hpp"
#include "dem/channel.hpp"
#include "dem/contact_laws.hpp"
#include "dem/run_driver.hpp"

namespace granflow::app {

namespace {

std::string num(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}

// The time step to the last bit: the dump sidecar's time step is the same number.
std::string exact(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

long long steps_of(double interval_s, double dt_s) {
  return std::max(1LL, std::llround(interval_s / dt_s));
}

// One contact (grain-grain or grain-wall) in pair granular's words: the normal model, its
// damping, the tangential model and the clamp.
struct ContactWords {
  std::string text;
  double x_gamma_t = 0;  // LAMMPS's tangential damping over its normal damping
};

ContactWords contact_words(const Scene& s, double m_eff, double r_eff, double match_speed_m_s) {
  // physics.md 7: LAMMPS's Hertz force is kL a xi with a = sqrt(R_eff xi), its viscoelastic
  // damping eta0 m_eff a dxi/dt: the scene's k_n xi^3/2 + kappa_n xi^1/2 dxi/dt exactly.
  const double kL = s.k_n / std::sqrt(r_eff);
  const double kappa_n = s.normal_law == "kuwabara_kono" ? s.kappa_n : 0.0;
  const double eta0 = kappa_n / (m_eff * std::sqrt(r_eff));
  ContactWords w;
  if (s.tangential_law == "viscous_coulomb" && s.kappa_t > 0) {
    // LAMMPS's tangential damping is x_gamma_t times the normal one, kappa_n sqrt(xi): matched
    // to the constant kappa_t on the mean of sqrt(xi) over a collision at match_speed_m_s.
    const double xi_max = KuwabaraKonoNormal{s.k_n, kappa_n}.max_overlap(m_eff, match_speed_m_s);
    w.x_gamma_t = s.kappa_t / (kappa_n * std::sqrt(xi_max) * hertz_mean_sqrt_overlap_fraction());
  }
  const double mu = s.tangential_law == "none" ? 0.0 : s.mu;
  w.text = "hertz " + num(kL) + " " + num(eta0) + " damping viscoelastic tangential " +
           "linear_nohistory " + num(w.x_gamma_t) + " " + num(mu) + " limit_damping";
  return w;
}

}  // namespace

double hertz_mean_sqrt_overlap_fraction() {
  // Over an undamped Hertz collision dt ~ dx / sqrt(1 - x^5/2) with x = xi / xi_max; with
  // y = x^5/2 both integrals are Beta functions: B(3/5, 1/2) / B(2/5, 1/2).
  return std::tgamma(0.6) * std::tgamma(0.9) / (std::tgamma(1.1) * std::tgamma(0.4));
}

LammpsDeck make_lammps_deck(Scene s, double match_speed_m_s) {
  if (s.channel_shape != "slot")
    throw SceneError("key 'channel.shape' = " + s.channel_shape +
                     ": the LAMMPS export writes the slot channel only (its walls are planes); "
                     "allowed here: slot");
  if (s.radius_distribution != "mono")
    throw SceneError("key 'particles.radius_distribution' = " + s.radius_distribution +
                     ": the LAMMPS export inserts one grain size (one molecule template); "
                     "allowed here: mono");
  if (s.normal_law != "kuwabara_kono" && s.normal_law != "hertz")
    throw SceneError("key 'contact.normal_law' = " + s.normal_law +
                     ": not mapped to LAMMPS yet; allowed here: kuwabara_kono, hertz");
  if (s.tangential_law != "viscous_coulomb" && s.tangential_law != "none")
    throw SceneError("key 'contact.tangential_law' = " + s.tangential_law +
                     ": not mapped to LAMMPS yet; allowed here: viscous_coulomb, none");
  if (s.normal_law == "hertz" && s.tangential_law == "viscous_coulomb" && s.kappa_t > 0)
    throw SceneError(
        "key 'contact.tangential_law' = viscous_coulomb with contact.normal_law = hertz: LAMMPS's "
        "tangential damping is a multiple of the normal damping, which hertz has none of; "
        "allowed here: tangential_law = none, or normal_law = kuwabara_kono");
  if (!(match_speed_m_s > 0))
    throw SceneError("--match-speed " + num(match_speed_m_s) + " m/s: allowed (0, inf) m/s");

  const TimeStepCheck tc = check_time_step(s);  // refuses what `granflow run` refuses
  LammpsDeck d;
  d.dt_s = s.dt_s;
  const bool three_d = s.dimension == 3;
  const double R = s.radius_m;
  const double m = grain_spec(s).mass(R);
  const io::ChannelGeometry ch = channel_geometry(s);
  const double W = ch.width_m, L = ch.height_m, depth = ch.depth_m;

  d.steps = std::llround(s.duration_s / s.dt_s);
  d.insert_every_steps = steps_of(1.0 / s.inflow_rate_per_s, s.dt_s);
  d.removal_every_steps = steps_of(s.boundary_interval_s, s.dt_s);
  d.frame_every_steps = s.frame_interval_s > 0 ? steps_of(s.frame_interval_s, s.dt_s) : d.steps;
  const double achieved_rate = 1.0 / (static_cast<double>(d.insert_every_steps) * s.dt_s);

  // Grains fall past the removal plane for at most one removal interval before they are
  // deleted: the box reaches that far below it, and a margin of grains beyond.
  const double v_fall =
      std::sqrt(s.inflow_speed_m_s * s.inflow_speed_m_s + 2 * s.g_m_s2 * (L + s.removal_depth_m));
  const double y_remove = -s.removal_depth_m;
  const double y_box_lo =
      y_remove - 2 * v_fall * static_cast<double>(d.removal_every_steps) * s.dt_s - 4 * R;
  const double plate_m = 0.1 * R;  // LAMMPS regions have volume: the plate's thickness

  const ContactWords pair = contact_words(s, m / 2, R / 2, match_speed_m_s);
  const ContactWords wall = contact_words(s, m, R, match_speed_m_s);

  auto& diff = d.differences;
  if (s.tangential_law == "viscous_coulomb" && s.kappa_t > 0)
    diff.push_back(
        "friction: the scene's |F_t| = min(kappa_t |v_t|, mu F_n) with constant kappa_t = " +
        num(s.kappa_t) +
        " N s/m has no LAMMPS form; tangential linear_nohistory gives min(x kappa_n sqrt(xi) "
        "|v_t|, mu F_n), with x = " +
        num(pair.x_gamma_t) + " (grains) and " + num(wall.x_gamma_t) +
        " (walls) matching kappa_t on average over a collision at " + num(match_speed_m_s) +
        " m/s (physics.md 7); faster impacts get more viscous friction, slow lasting contacts "
        "much less (the Coulomb cap is the same)");
  if (s.fixed_n > 0)
    diff.push_back(
        "inflow: the scene's fixed-N mode (inflow.fixed_n = " + std::to_string(s.fixed_n) +
        ": re-insert what leaves once N is reached) has no LAMMPS form; the deck "
        "keeps the constant rate for the whole run");
  if (std::abs(achieved_rate - s.inflow_rate_per_s) > 1e-9 * s.inflow_rate_per_s)
    diff.push_back("inflow rate: one grain every " + std::to_string(d.insert_every_steps) +
                   " steps is " + num(achieved_rate) +
                   " grains/s (the scene: " + num(s.inflow_rate_per_s) + ")");
  diff.push_back(
      "insertion: fix deposit places one grain at a time and skips it when " +
      std::to_string(s.max_attempts) +
      " attempts find no room; granflow keeps an unplaced grain queued for the next pass");
  if (s.exit_width_m > 0)
    diff.push_back("exit rims: the bottom plate is two region blocks " + num(plate_m) +
                   " m thick, so each rim is two corners that far apart, not one edge");
  if (s.shape == "disc")
    diff.push_back(
        "rotation: LAMMPS's grains are spheres, I = 2/5 m R^2; the scene's discs "
        "have 1/2 m R^2 (the mass is the disc's)");
  if (s.integrator != "velocity_verlet")
    diff.push_back("integrator: LAMMPS's nve/sphere is velocity Verlet; the scene uses " +
                   s.integrator);
  if (std::abs(s.velocity_prediction - 0.5) > 1e-12)
    diff.push_back(
        "damping velocity: LAMMPS's forces see the half-step velocity "
        "(run.velocity_prediction = 0.5); the scene uses " +
        num(s.velocity_prediction));

  std::ostringstream o;
  o << "# LAMMPS input deck for a granflow scene, written by granflow export lammps "
    << GRANFLOW_VERSION << "\n# Scene: " << s.source_origin
    << " (scene.ini beside this file is the resolved scene).\n"
    << "# Run: lmp -in in.granflow   (in this directory; -var steps N for a shorter run)\n"
    << "# Contact law mapping (physics.md 7): Kuwabara-Kono k_n xi^3/2 + kappa_n xi^1/2 dxi/dt "
       "is LAMMPS's\n# hertz kL = k_n / sqrt(R_eff) with damping viscoelastic eta0 = kappa_n / "
       "(m_eff sqrt(R_eff)):\n# exact for one grain size. Differences from the granflow run:\n";
  for (const auto& line : diff) o << "#  - " << line << "\n";
  o << "\nunits           si\n"
    << "dimension       " << (three_d ? 3 : 2) << "\n"
    << "atom_style      sphere\n"
    << "boundary        f f " << (three_d ? "f" : "p") << "\n"
    << "comm_modify     vel yes\n"
    << "variable        steps index " << d.steps << "\n"
    << "# x: the channel; y: from below the removal plane to the lid; "
    << (three_d ? "z: the depth" : "z: a slab around the plane z = 0") << "\n"
    << "region          box block 0 " << num(W) << " " << num(y_box_lo) << " " << num(L + R) << " "
    << (three_d ? "0 " + num(depth) : num(-R) + " " + num(R)) << " units box\n"
    << "create_box      1 box\n"
    << "# the grain: R = " << num(R) << " m, m = " << num(m) << " kg ("
    << (s.shape == "disc" ? "disc" : "sphere") << ", " << num(s.density_kg_m3) << " kg/m^3)\n"
    << "molecule        grain grain.mol\n"
    << "neighbor        " << num(s.skin_m) << " bin\n"
    << "neigh_modify    delay 0 every 1 check yes\n"
    << "timestep        " << exact(s.dt_s) << "   # " << tc.explain() << "\n"
    << "# grain-grain: R_eff = R/2, m_eff = m/2\n"
    << "pair_style      granular\n"
    << "pair_coeff      * * " << pair.text << "\n"
    << "# walls: R_eff = R, m_eff = m\n"
    << "fix             side_walls all wall/gran granular " << wall.text << " xplane 0 " << num(W)
    << "\n"
    << "fix             lid all wall/gran granular " << wall.text << " yplane NULL " << num(L)
    << "\n";
  if (three_d)
    o << "fix             front_back all wall/gran granular " << wall.text << " zplane 0 "
      << num(depth) << "\n";
  const std::string zr = three_d ? "-1 " + num(depth + 1) : "-1 1";
  if (s.exit_width_m > 0) {
    o << "# the bottom plate at y = 0 with the exit [" << num(ch.exit_lo_x_m) << ", "
      << num(ch.exit_hi_x_m) << "] m between its two halves\n"
      << "region          plate_left block " << num(-W) << " " << num(ch.exit_lo_x_m) << " "
      << num(-plate_m) << " 0 " << zr << " side out units box\n"
      << "region          plate_right block " << num(ch.exit_hi_x_m) << " " << num(2 * W) << " "
      << num(-plate_m) << " 0 " << zr << " side out units box\n"
      << "fix             plate_l all wall/gran/region granular " << wall.text
      << " region plate_left\n"
      << "fix             plate_r all wall/gran/region granular " << wall.text
      << " region plate_right\n";
  } else {
    o << "fix             bottom all wall/gran granular " << wall.text << " yplane 0 NULL\n";
  }
  o << "fix             gravity all gravity " << num(s.g_m_s2) << " vector 0 -1 0\n"
    << "fix             integrate all nve/sphere\n";
  if (!three_d) o << "fix             plane all enforce2d\n";
  const double v_down = s.inflow_speed_m_s > 0 ? -s.inflow_speed_m_s : 0.0;  // no "-0"
  // The band: centres at least R inside it; in 2D a zero z range (physics.md 7: grains drawn at
  // different z would overlap in the plane).
  o << "# inflow: " << num(achieved_rate) << " grains/s at " << num(s.inflow_speed_m_s)
    << " m/s downwards, in the top " << num(s.band_height_m) << " m\n"
    << "region          band block " << num(R) << " " << num(W - R) << " "
    << num(L - s.band_height_m + R) << " " << num(L - R) << " "
    << (three_d ? num(R) + " " + num(depth - R) : std::string("0 0")) << " units box\n"
    << "fix             inflow all deposit " << (d.steps / d.insert_every_steps + 1) << " 0 "
    << d.insert_every_steps << " " << (s.seed % 900000000 + 1) << " region band near " << num(2 * R)
    << " attempt " << s.max_attempts << " vx 0 0 vy " << num(v_down) << " " << num(v_down)
    << (three_d ? " vz 0 0" : "") << " mol grain units box\n"
    << "# outflow: grains below y = " << num(y_remove) << " m are deleted every "
    << d.removal_every_steps << " steps; f_outflow counts them\n"
    << "region          below block INF INF INF " << num(y_remove) << " INF INF units box\n"
    << "fix             outflow all evaporate " << d.removal_every_steps << " 1000000000 below "
    << (s.seed % 900000000 + 2) << "\n"
    << "dump            trajectory all custom " << d.frame_every_steps
    << " dump.lammpstrj id type x y z vx vy vz omegax omegay omegaz radius mass\n"
    << "dump_modify     trajectory sort id\n"
    << "thermo_style    custom step time atoms f_outflow\n"
    << "thermo_modify   lost ignore norm no\n"
    << "thermo          " << d.frame_every_steps << "\n"
    << "run             ${steps}\n";
  d.input = o.str();

  std::ostringstream mol;
  mol << "# granflow grain: one sphere, R = " << num(R) << " m, m = " << num(m) << " kg\n\n"
      << "1 atoms\n\nCoords\n\n1 0 0 0\n\nTypes\n\n1 1\n\nDiameters\n\n1 " << num(2 * R)
      << "\n\nMasses\n\n1 " << num(m) << "\n";
  d.molecule = mol.str();
  d.dump_name = "dump.lammpstrj";
  d.sidecar = cg::sidecar_text({ch, s.dt_s});
  return d;
}

}  // namespace granflow::app
