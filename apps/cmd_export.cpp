// granflow export lammps [SCENE.ini] [--set section.key=value ...] -o DIR
#include <boost/program_options.hpp>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "apps/app_util.hpp"
#include "apps/lammps_export.hpp"
#include "apps/subcommands.hpp"
#include "coarsegrain/dump_sidecar.hpp"
#include "dem/scene.hpp"
#include "io/output_file.hpp"

namespace po = boost::program_options;
namespace fs = std::filesystem;

namespace granflow::app {

int cmd_export(int argc, char** argv) {
  po::options_description opts("granflow export lammps options");
  double match_speed = 1;
  opts.add_options()("help,h", "this help")("format", po::value<std::string>(),
                                            "what to export: lammps")(
      "scene", po::value<std::string>(), "scene file (INI); omitted: the defaults")(
      "set", po::value<std::vector<std::string>>()->composing(),
      "override a scene key: --set section.key=value (repeatable)")(
      "output,o", po::value<std::string>(), "the directory to write the deck into")(
      "match-speed", with_default(&match_speed, 1.0),
      "m/s: impact speed at which LAMMPS's overlap-dependent tangential damping is matched "
      "to the scene's constant kappa_t, on average over a collision (physics.md 7: 1 m/s)");
  po::positional_options_description pos;
  pos.add("format", 1).add("scene", 1);
  po::variables_map vm;
  if (!parse_command_line(argc, argv, opts, pos, vm, "granflow export")) return 2;
  if (vm.count("help")) {
    std::cout
        << "usage: granflow export lammps [SCENE.ini] [--set section.key=value ...] -o DIR\n\n"
           "Writes a LAMMPS input deck for the scene: DIR/in.granflow, DIR/grain.mol (the\n"
           "inserted grain), DIR/scene.ini (the resolved scene) and DIR/dump.lammpstrj.granflow\n"
           "(the channel and time step, which granflow cg and fit pile read with the dump the\n"
           "deck writes, DIR/dump.lammpstrj). Run it with: cd DIR && lmp -in in.granflow\n"
           "The contact law maps as in physics.md 7; the deck's header, and this command, list\n"
           "what LAMMPS does differently (the paper's constant-kappa_t friction, fixed-N mode).\n\n"
        << opts;
    return 0;
  }
  if (!vm.count("format") || vm["format"].as<std::string>() != "lammps") {
    std::cerr << "granflow export: say what to export: 'granflow export lammps [SCENE.ini] -o "
                 "DIR' (allowed: lammps)\n";
    return 2;
  }
  if (!vm.count("output")) {
    std::cerr << "granflow export: give the output directory: -o DIR\n";
    return 2;
  }
  const std::string dir = vm["output"].as<std::string>();
  const std::string scene_path = vm.count("scene") ? vm["scene"].as<std::string>() : "";
  std::vector<std::string> overrides;
  if (vm.count("set")) overrides = vm["set"].as<std::vector<std::string>>();
  try {
    const Scene scene = load_scene(scene_path, overrides);
    const LammpsDeck deck = make_lammps_deck(scene, match_speed);
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec || !fs::is_directory(dir))
      throw io::OutputPathError("-o '" + dir + "' is not a directory that can be made (" +
                                ec.message() + ")");
    const std::vector<std::pair<std::string, std::string>> files{
        {"in.granflow", deck.input},
        {"grain.mol", deck.molecule},
        {"scene.ini", resolved_ini(scene)},
        {cg::sidecar_path(deck.dump_name), deck.sidecar}};
    for (const auto& [name, text] : files)
      io::check_output_path((fs::path(dir) / name).string(), {scene_path}, "-o");
    for (const auto& [name, text] : files)
      io::write_text_file((fs::path(dir) / name).string(), text);
    std::fprintf(stderr,
                 "granflow export: wrote %s/in.granflow (%lld steps of %.6g s, a frame every "
                 "%lld steps); run it with: cd %s && lmp -in in.granflow\n",
                 dir.c_str(), deck.steps, deck.dt_s, deck.frame_every_steps, dir.c_str());
    std::fprintf(stderr, "what LAMMPS does differently (also in the deck's header):\n");
    for (const auto& d : deck.differences) std::fprintf(stderr, "  - %s\n", d.c_str());
    return 0;
  } catch (const SceneError& e) {
    std::cerr << "granflow export: bad scene: " << e.what() << "\n";
    return 2;
  } catch (const io::OutputPathError& e) {
    std::cerr << "granflow export: bad output path: " << e.what() << "\n";
    return 2;
  } catch (const io::OutputError& e) {
    std::cerr << "granflow export: output failed: " << e.what() << "\n";
    return 5;
  } catch (const std::exception& e) {
    std::cerr << "granflow export: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace granflow::app
