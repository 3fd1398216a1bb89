#include "dem/scene_keys.hpp"

#include <limits>
#include <sstream>

#include "dem/law_registry.hpp"

namespace granflow {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

KeySpec base(std::string name, KeyKind kind, std::string unit, std::string def,
             std::string source) {
  KeySpec k;
  k.name = std::move(name);
  k.kind = kind;
  k.unit = std::move(unit);
  k.default_value = std::move(def);
  k.source = std::move(source);
  return k;
}

KeySpec real(std::string name, std::string unit, std::string def, std::string source, double lo,
             double hi, bool lo_in, bool hi_in, std::string help) {
  KeySpec k =
      base(std::move(name), KeyKind::Real, std::move(unit), std::move(def), std::move(source));
  k.min = lo;
  k.max = hi;
  k.min_inclusive = lo_in;
  k.max_inclusive = hi_in;
  k.help = std::move(help);
  return k;
}
KeySpec integer(std::string name, std::string unit, std::string def, std::string source, double lo,
                double hi, std::string help) {
  KeySpec k =
      base(std::move(name), KeyKind::Integer, std::move(unit), std::move(def), std::move(source));
  k.min = lo;
  k.max = hi;
  k.help = std::move(help);
  return k;
}
KeySpec choice(std::string name, std::string def, std::string source,
               std::vector<std::string> choices, std::string help) {
  KeySpec k = base(std::move(name), KeyKind::Choice, "", std::move(def), std::move(source));
  k.choices = std::move(choices);
  k.help = std::move(help);
  return k;
}
KeySpec boolean(std::string name, std::string def, std::string source, std::string help) {
  KeySpec k = base(std::move(name), KeyKind::Boolean, "", std::move(def), std::move(source));
  k.help = std::move(help);
  return k;
}
KeySpec text(std::string name, std::string def, std::string source, std::string help) {
  KeySpec k = base(std::move(name), KeyKind::Text, "", std::move(def), std::move(source));
  k.help = std::move(help);
  return k;
}

std::vector<KeySpec> make_table() {
  const std::string paper = "Huang et al., Acta Phys. Sin. 55 (2006), Sec. 3";
  return {
      integer("scene.dimension", "1", "2", paper + " (2D simulation)", 2, 3,
              "2: discs/spheres moving in a plane; 3: spheres in a box with a slot exit, or in a "
              "tube (channel.shape)")
          .to(&Scene::dimension),
      choice("channel.shape", "slot", paper + ": the 2D channel", {"slot", "tube"},
             "slot: walls at x = 0 and W (3D: and at z = 0 and depth), an exit of width D "
             "across the bottom plate; tube (3D only): a vertical tube of inner diameter W about "
             "the axis x = z = W/2 with a centred circular orifice of diameter D in its bottom "
             "plate, the experiment of Huang et al. 2006, Sec. 2")
          .to(&Scene::channel_shape),
      real("channel.width_m", "m", "0.06", paper + ": W_s = 60 mm", 0, 10, false, true,
           "channel width W (tube: inner diameter)")
          .to(&Scene::width_m),
      real("channel.height_m", "m", "0.3", paper + ": L_s = 300 mm", 0, 100, false, true,
           "channel height L (exit plane at y = 0, lid at y = L)")
          .to(&Scene::height_m),
      real("channel.exit_width_m", "m", "0.018", paper + ", Figs. 5-6: d = 18 mm", 0, kInf, true,
           false,
           "exit width D (tube: orifice diameter), centred in the bottom plate; 0 closes the "
           "channel; otherwise 2 r_max <= D < W")
          .to(&Scene::exit_width_m),
      real("channel.depth_m", "m", "0.01", "own choice: 5 grain diameters (3D only)", 0, 10, false,
           true, "extent along z of the 3D slot channel (a tube's is its diameter)")
          .to(&Scene::depth_m),
      real("channel.removal_depth_m", "m", "0.01", "own choice: 10 mm, clear of the exit rims", 0,
           1, false, true,
           "grains are removed (and logged as outflow) this far below the exit plane")
          .to(&Scene::removal_depth_m),
      real("particles.radius_m", "m", "0.001", paper + ": R = 1.0 mm", 0, 1, false, true,
           "grain radius (monodisperse)")
          .to(&Scene::radius_m),
      choice("particles.radius_distribution", "mono", paper + ": monodisperse", {"mono", "uniform"},
             "mono: every grain has radius_m; uniform: radius uniform in [radius_min_m, "
             "radius_max_m]")
          .to(&Scene::radius_distribution),
      real("particles.radius_min_m", "m", "0.001", "equal to radius_m (only used when uniform)", 0,
           1, false, true, "smallest radius of the uniform distribution")
          .to(&Scene::radius_min_m),
      real("particles.radius_max_m", "m", "0.001", "equal to radius_m (only used when uniform)", 0,
           1, false, true, "largest radius of the uniform distribution")
          .to(&Scene::radius_max_m),
      real("particles.density_kg_m3", "kg m-3", "3840",
           "the paper's experimental ZrSiO4 beads, 3.84 g/cm^3 (physics.md 1.3)", 0, 1e5, false,
           true, "material density")
          .to(&Scene::density_kg_m3),
      choice("particles.shape", "sphere", "physics.md 1.3: spheres moving in a plane",
             {"sphere", "disc"},
             "sphere: m = 4/3 pi R^3 rho, I = 2/5 m R^2; disc: m = pi R^2 t rho, I = 1/2 m R^2")
          .to(&Scene::shape),
      real("particles.disc_thickness_m", "m", "0.002", "own choice: one diameter", 0, 1, false,
           true, "thickness t of a disc (shape = disc only)")
          .to(&Scene::disc_thickness_m),
      choice("contact.normal_law", "kuwabara_kono", paper + ", Eq. (1) (Kuwabara-Kono)",
             normal_law_names(), normal_law_help())
          .to(&Scene::normal_law),
      real("contact.k_n", "N m-3/2", "5.0e9", paper + ", reading A of physics.md 1.2", 0, 1e16,
           false, true, "Hertz stiffness (kuwabara_kono, hertz)")
          .to(&Scene::k_n)
          .soften(-1),
      real("contact.kappa_n", "N s m-3/2", "300", paper + ", reading A of physics.md 1.2", 0, 1e12,
           true, true, "Kuwabara-Kono normal damping")
          .to(&Scene::kappa_n)
          .soften(-0.6),
      real("contact.linear_k_n", "N m-1", "7.5e6",
           "own choice: the paper's Hertz stiffness 1.5 k_n xi^0.5 at xi = 1 um", 0, 1e14, false,
           true, "linear spring stiffness (linear only)")
          .to(&Scene::linear_k_n)
          .soften(-1),
      real("contact.linear_gamma_n", "N s m-1", "0.25",
           "own choice: restitution about 0.95 at the default linear_k_n for R = 1 mm grains", 0,
           1e9, true, true, "linear dashpot (linear only)")
          .to(&Scene::linear_gamma_n)
          .soften(-0.5),
      choice("contact.tangential_law", "viscous_coulomb", paper + ", Eq. (2)",
             tangential_law_names(), tangential_law_help())
          .to(&Scene::tangential_law),
      real("contact.kappa_t", "N s m-1", "0.3", paper + ": kappa_t = 0.3 N s/m", 0, 1e9, true, true,
           "tangential viscous coefficient (viscous_coulomb)")
          .to(&Scene::kappa_t)
          .soften(-0.4),
      real("contact.mu", "1", "0.2", paper + ": mu = 0.2", 0, 100, true, true,
           "Coulomb friction coefficient")
          .to(&Scene::mu),
      real("contact.k_t", "N m-1", "2.0e6",
           "own choice: about 2/7 of linear_k_n (equal normal and tangential periods)", 0, 1e14,
           false, true, "Cundall-Strack tangential spring")
          .to(&Scene::k_t)
          .soften(-1),
      real("contact.gamma_t", "N s m-1", "0", "own choice: spring without dashpot", 0, 1e9, true,
           true, "Cundall-Strack tangential dashpot")
          .to(&Scene::gamma_t)
          .soften(-0.5),
      real("contact.stiffness_scale", "1", "1", "no softening (physics.md 7 for the rule)", 1, 1e8,
           true, true,
           "softening f: k_n -> k_n/f, kappa_n -> kappa_n f^(-3/5), kappa_t -> kappa_t f^(-2/5) "
           "(keeps every binary collision's restitution; contact times grow as f^(2/5))")
          .to(&Scene::stiffness_scale),
      real("gravity.g_m_s2", "m s-2", "9.8", paper + ": g = 9.8 m/s^2", 0, 1e4, true, true,
           "gravitational acceleration, along -y")
          .to(&Scene::g_m_s2),
      real("inflow.rate_per_s", "s-1", "3000", paper + ": Q0 = 3000 grains/s", 0, 1e9, true, true,
           "insertion rate at the top (0: no inflow)")
          .to(&Scene::inflow_rate_per_s),
      real("inflow.speed_m_s", "m s-1", "0", paper + ": v0 = 0, 2, 4 m/s", 0, 1e3, true, true,
           "downward speed of inserted grains")
          .to(&Scene::inflow_speed_m_s),
      real("inflow.band_height_m", "m", "0.02",
           "issue 2: a 20 mm band takes 3000 grains/s at v0 = 0", 0, 100, false, true,
           "insertion band below the lid: grains are placed at random in [L - band, L - r]")
          .to(&Scene::band_height_m),
      integer("inflow.max_attempts", "1", "50", "own choice", 1, 1e7,
              "random placements tried per grain per boundary pass before it waits in the queue")
          .to(&Scene::max_attempts),
      integer("inflow.fixed_n", "1", "800", paper + ": fixed N once 800 grains are present", 0, 1e9,
              "once N reaches this count every grain that leaves is re-inserted at the top "
              "(0: off)")
          .to(&Scene::fixed_n),
      real("run.duration_s", "s", "15", paper + ": 15 s per run", 0, 1e7, false, true,
           "simulated time")
          .to(&Scene::duration_s),
      real("run.dt_s", "s", "0",
           "0 = auto: t_c at the largest expected impact speed / 50 "
           "(physics.md 1.6)",
           0, 1, true, true, "time step")
          .to(&Scene::dt_s),
      integer("run.seed", "1", "1", "own choice", 0, 9.2e18, "seed of the insertion positions")
          .to(&Scene::seed),
      integer("run.threads", "1", "0",
              "0 = the cores this process may use (affinity; OMP_NUM_THREADS bounds it), or "
              "one while the others are busy (io/adaptive_team.hpp)",
              0, 4096, "threads; results do not depend on it; a number > 0 fixes the team")
          .to(&Scene::threads),
      real("run.velocity_prediction", "1", "1",
           "Groot & Warren, J. Chem. Phys. 107, 4423 (1997), lambda = 1", 0.5, 1, true, true,
           "integrator variant: damping and friction see v_n + lambda dt a_n (0.5: the half-step "
           "velocity, as LAMMPS; 1: a first-order prediction of v_(n+1))")
          .to(&Scene::velocity_prediction),
      choice("run.integrator", "velocity_verlet",
             "own choice: second order and symplectic; gear5 is Allen & Tildesley app. E",
             {"velocity_verlet", "gear5"},
             "time integrator (gear5: 6-value Gear predictor-corrector, a convergence knob)")
          .to(&Scene::integrator),
      real("run.skin_m", "m", "0.0002", "own choice: 0.1 grain diameter", 0, 1, false, true,
           "neighbour-list skin")
          .to(&Scene::skin_m),
      real("run.boundary_interval_s", "s", "1e-5",
           "own choice: a grain at 5 m/s moves 0.05 mm in 1e-5 s", 0, 1, false, true,
           "interval between insertion/removal passes")
          .to(&Scene::boundary_interval_s),
      real("run.progress_interval_s", "s", "1", "own choice: one line per wall-clock second", 0,
           1e6, true, true, "wall-clock interval between progress reports (0: silent)")
          .to(&Scene::progress_interval_s),
      real("run.checkpoint_interval_s", "s", "300",
           "own choice: a kill loses at most 5 minutes of computing; writing a checkpoint of "
           "1e4 grains takes milliseconds",
           0, 1e9, true, true,
           "wall-clock interval between checkpoints (OUTPUT.checkpoint; 0: only on SIGINT or "
           "SIGTERM); granflow run --restart OUTPUT.checkpoint continues the run")
          .to(&Scene::checkpoint_interval_s),
      text("output.file", "run.h5", "own choice", "H5MD trajectory file").to(&Scene::output_file),
      real("output.frame_interval_s", "s", "0.01", "own choice: 100 frames per simulated second", 0,
           1e7, true, true, "interval between trajectory frames (0: first and last only)")
          .to(&Scene::frame_interval_s),
      boolean("output.contacts", "false", "opt-in: no field nobody asked for",
              "write every contact (force, branch vector) with each frame, for the contact stress")
          .to(&Scene::output_contacts),
      integer("output.capacity", "1", "0", "0 = auto: grows by doubling as N grows", 0, 1e9,
              "particle slots per frame (id = -1 in empty slots)")
          .to(&Scene::capacity),
      choice("output.slots", "compact",
             "own choice: the smallest file; by_id is what index-following readers need "
             "(MDAnalysis, OVITO; issue 15)",
             {"compact", "by_id"},
             "trajectory slots: compact (a frame's grains in its first slots, in id order; a "
             "slot may hold another grain in the next frame) or by_id (slot = grain id)")
          .to([](Scene& s, const std::string& v) { s.slots_by_id = v == "by_id"; }),
      real("observers.outflow_interval_s", "s", "0.01", "own choice", 0, 1e7, true, true,
           "outflow rate from removals in each interval (0: off; at output.frame_interval_s it "
           "is sampled with the frames, in observables/, otherwise in series/)")
          .to(&Scene::outflow_interval_s),
      real("observers.count_interval_s", "s", "0.01", "own choice", 0, 1e7, true, true,
           "particle count and achieved insertion rate (0: off; observables/ or series/ as "
           "above)")
          .to(&Scene::count_interval_s),
      real("observers.energy_interval_s", "s", "0", "opt-in", 0, 1e7, true, true,
           "kinetic, potential, elastic energy and energy dissipated (by balance) (0: off)")
          .to(&Scene::energy_interval_s),
      real("observers.contacts_interval_s", "s", "0", "opt-in", 0, 1e7, true, true,
           "max overlap / R, mean contacts per particle, dt / t_contact (0: off)")
          .to(&Scene::contacts_interval_s),
      boolean("guard.enabled", "true", "issue 2: on by default", "stability guard")
          .to(&Scene::guard_enabled),
      real("guard.min_steps_per_contact", "1", "20",
           "own choice: restitution error below 1e-3 at 20 steps (tests/test_collisions)", 1, 1e6,
           true, true, "set-up check: dt <= t_contact / this")
          .to(&Scene::min_steps_per_contact),
      real("guard.max_overlap_fraction", "1", "0.05",
           "own choice: 10x the paper-stiffness overlap at 4.7 m/s", 0, 1, false, true,
           "run stops when an overlap exceeds this fraction of the smaller radius")
          .to(&Scene::max_overlap_fraction),
      real("guard.energy_growth_tolerance", "1", "0.05", "own choice", 0, 1e6, false, true,
           "run stops when mechanical energy exceeds the injected budget by this fraction")
          .to(&Scene::energy_growth_tolerance),
      real("guard.max_step_travel_fraction", "1", "0.1",
           "own choice: a grain may not move more than 0.1 R per step", 0, 1, false, true,
           "run stops when max |v| dt exceeds this fraction of the smallest radius")
          .to(&Scene::max_step_travel_fraction),
      integer("guard.interval_steps", "1", "100", "own choice", 1, 1e9,
              "steps between in-run guard checks")
          .to(&Scene::guard_interval_steps),
  };
}
}  // namespace

std::string KeySpec::range_text() const {
  std::ostringstream o;
  switch (kind) {
    case KeyKind::Real:
    case KeyKind::Integer:
      o << (min_inclusive ? "[" : "(") << min << ", ";
      if (max == kInf) {
        o << "inf)";
      } else {
        o << max << (max_inclusive ? "]" : ")");
      }
      if (kind == KeyKind::Integer) o << " (integer)";
      break;
    case KeyKind::Boolean:
      o << "true|false";
      break;
    case KeyKind::Choice:
      for (std::size_t i = 0; i < choices.size(); ++i) o << (i ? "|" : "") << choices[i];
      break;
    case KeyKind::Text:
      o << "text";
      break;
  }
  return o.str();
}

const std::vector<KeySpec>& scene_keys() {
  static const std::vector<KeySpec> table = make_table();
  return table;
}

const KeySpec* find_key(const std::string& name) {
  for (const auto& k : scene_keys())
    if (k.name == name) return &k;
  return nullptr;
}

}  // namespace granflow
