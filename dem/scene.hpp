// The scene as plain, validated data. Parsed once at the edge (INI through
// Boost.Program_options, plus --set overrides); everything derived is resolved after all keys
// are read. The engine never parses.
#pragma once

#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace granflow {

class SceneError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Scene {
  int dimension = 2;
  // channel
  std::string channel_shape = "slot";  // or "tube" (3D)
  double width_m = 0, height_m = 0, exit_width_m = 0, depth_m = 0, removal_depth_m = 0;
  // particles
  double radius_m = 0;
  std::string radius_distribution;
  double radius_min_m = 0, radius_max_m = 0;
  double density_kg_m3 = 0;
  std::string shape;
  double disc_thickness_m = 0;
  // contact (after stiffness softening)
  std::string normal_law, tangential_law;
  double k_n = 0, kappa_n = 0, linear_k_n = 0, linear_gamma_n = 0;
  double kappa_t = 0, mu = 0, k_t = 0, gamma_t = 0;
  double stiffness_scale = 1;
  double g_m_s2 = 0;
  // inflow
  double inflow_rate_per_s = 0, inflow_speed_m_s = 0, band_height_m = 0;
  std::int64_t max_attempts = 0, fixed_n = 0;
  // run
  double duration_s = 0, dt_s = 0;  // dt_s = 0 until resolved
  std::uint64_t seed = 0;
  int threads = 0;
  double skin_m = 0, boundary_interval_s = 0, progress_interval_s = 0;
  double checkpoint_interval_s = 0;  // wall-clock seconds; 0: only on a stop request
  double velocity_prediction = 1;
  std::string integrator = "velocity_verlet";  // or "gear5"
  // output
  std::string output_file;
  double frame_interval_s = 0;
  std::int64_t capacity = 0;
  bool output_contacts = false;
  bool slots_by_id = false;  // output.slots = by_id
  // observers
  double outflow_interval_s = 0, count_interval_s = 0, energy_interval_s = 0,
         contacts_interval_s = 0;
  // guard
  bool guard_enabled = true;
  double min_steps_per_contact = 0, max_overlap_fraction = 0, energy_growth_tolerance = 0,
         max_step_travel_fraction = 0;
  std::int64_t guard_interval_steps = 0;

  double max_radius() const { return radius_distribution == "uniform" ? radius_max_m : radius_m; }
  double min_radius() const { return radius_distribution == "uniform" ? radius_min_m : radius_m; }

  // Every key with its final value (text), in table order; the record written to the output.
  std::map<std::string, std::string> values;
  // The inputs themselves, from which scene_from_text makes this scene again bit for bit (a
  // restart from a checkpoint does); given_ini shows them.
  std::string source_text, source_origin;
  std::vector<std::string> overrides;
};

// Reads `path` (may be empty: all defaults) and applies overrides "section.key=value".
// Throws SceneError naming the key, the value and the allowed range.
Scene load_scene(const std::string& path, const std::vector<std::string>& overrides);
Scene scene_from_text(const std::string& ini_text, const std::vector<std::string>& overrides,
                      const std::string& origin = "<text>");

std::string resolved_ini(const Scene& s);
// The scene as given: the file's text, then the --set overrides as comments.
std::string given_ini(const Scene& s);
std::string describe_keys();  // for --help

}  // namespace granflow
