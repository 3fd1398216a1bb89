// granflow check-stability SCENE.ini [--set k=v ...]: the set-up check plus binary collisions
// with the scene's own law, grains and time step at the largest expected impact speed and at
// twice it (head-on pairs), grain-grain and grain-wall, each compared with the independent ODE
// solution; overlaps against the in-run guard's threshold. Exit 0 when every check passes, 3
// when one fails (with the numbers), 2 on a bad scene.
#include <boost/program_options.hpp>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <variant>

#include "apps/app_util.hpp"
#include "apps/subcommands.hpp"
#include "dem/binary_collision.hpp"
#include "dem/collision_reference.hpp"
#include "dem/law_registry.hpp"
#include "dem/run_driver.hpp"
#include "dem/scene.hpp"

namespace po = boost::program_options;

namespace granflow::app {

int cmd_check_stability(int argc, char** argv) {
  po::options_description opts("granflow check-stability options");
  double tolerance = 5e-3;
  opts.add_options()("help,h", "this help")("scene", po::value<std::string>(), "scene file")(
      "set", po::value<std::vector<std::string>>()->composing(),
      "override a key: section.key=value")(
      "tolerance", with_default(&tolerance, 5e-3),
      "largest accepted restitution error against the ODE reference");
  po::positional_options_description pos;
  pos.add("scene", 1);
  po::variables_map vm;
  if (!parse_command_line(argc, argv, opts, pos, vm, "granflow check-stability")) return 2;
  if (vm.count("help")) {
    std::cout << "usage: granflow check-stability [SCENE.ini] [--set k=v ...]\n\n" << opts;
    return 0;
  }
  std::vector<std::string> sets;
  if (vm.count("set")) sets = vm["set"].as<std::vector<std::string>>();
  try {
    Scene s = load_scene(vm.count("scene") ? vm["scene"].as<std::string>() : "", sets);
    const bool guard = s.guard_enabled;
    s.guard_enabled = false;  // report the set-up check here instead of throwing
    const TimeStepCheck t = check_time_step(s);
    bool ok = true;
    std::printf("set-up check: %s\n", t.explain().c_str());
    if (guard && t.dt_s > t.dt_limit_s * (1 + 1e-12)) {
      std::printf("  FAIL: run.dt_s is above the limit; granflow run would refuse this scene\n");
      ok = false;
    } else if (t.dt_s > t.dt_limit_s * (1 + 1e-12)) {
      std::printf(
          "  warning: dt is %.3g times the limit (allowed only because guard.enabled = false)\n",
          t.dt_s / t.dt_limit_s);
    } else {
      std::printf("  ok: dt is %.3g of the limit\n", t.dt_s / t.dt_limit_s);
    }
    const double r = s.min_radius();
    const double m = grain_spec(s).mass(r);
    auto check_law = [&](const auto& law) {
      std::printf("binary collisions at dt = %.4g s (law %s):\n", t.dt_s, law.name);
      std::printf("  %-12s %9s %9s %11s %11s %9s %13s %13s %9s %10s\n", "contact", "v [m/s]",
                  "dt/t_c", "e engine", "e ODE", "|error|", "t_c engine", "t_c ODE", "t_c err",
                  "overlap/R");
      for (bool wall : {false, true})
        for (double factor : {1.0, 2.0}) {
          const double v = t.impact_speed_m_s * factor;
          const double m_eff = wall ? m : 0.5 * m;
          CollisionSetup c;
          c.radius_m = r;
          c.mass_kg = m;
          c.speed_m_s = v;
          c.wall = wall;
          c.dt_s = t.dt_s;
          const CollisionOutcome o = run_binary_collision(law, c);
          const auto ref =
              reference_collision([&](double x, double xd) { return law.force(x, xd); }, m_eff, v,
                                  law.contact_time(m_eff, v));
          const double err = std::abs(o.restitution - ref.restitution);
          const double ov = o.max_overlap_m / r;
          const bool good = o.finite && err <= tolerance && ov <= s.max_overlap_fraction &&
                            o.min_normal_force_N >= 0;
          ok = ok && good;
          // The contact time is reported beside the restitution; it is not a pass criterion
          // (the engine resolves it to within a step, dt / t_c).
          std::printf("  %-12s %9.3g %9.3g %11.6f %11.6f %9.2g %13.7g %13.7g %9.2g %10.3g  %s\n",
                      wall ? "grain-wall" : "grain-grain", v, t.dt_s / law.contact_time(m_eff, v),
                      o.restitution, ref.restitution, err, o.duration_s, ref.duration_s,
                      std::abs(o.duration_s / ref.duration_s - 1), ov, good ? "ok" : "FAIL");
        }
    };
    std::visit(check_law, make_normal(s));
    std::printf(
        "%s (restitution tolerance %.3g, overlap threshold guard.max_overlap_fraction = %.3g)\n",
        ok ? "all checks passed" : "some checks FAILED", tolerance, s.max_overlap_fraction);
    return ok ? 0 : 3;
  } catch (const SceneError& e) {
    std::cerr << "granflow check-stability: bad scene: " << e.what() << "\n";
    return 2;
  }
}

}  // namespace granflow::app
