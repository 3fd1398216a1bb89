#include "study/run_analysis.hpp"

#include "coarsegrain/exit_sampler.hpp"
#include "coarsegrain/h5md_reader.hpp"
#include "dem/scene_geometry.hpp"

namespace granflow::study {

cg::ExitRegion scene_exit_region(const Scene& scene) {
  cg::ExitRegion region = cg::exit_region(channel_geometry(scene));
  region.band_height_m = cg::exit_band_for_radius(scene.max_radius());
  return region;
}

bool exit_is_sampled(const Scene& scene) {
  return scene.dimension == 2 || scene.channel_shape == "tube";
}

RunAnalysis analyse_run(const std::string& trajectory, const Scene& scene,
                        const ClassifierRule& rule, double stored_pile_height_m) {
  const cg::ObservablesReader observables(trajectory);
  RunSeries run;
  run.duration_s = scene.duration_s;
  run.target_inflow_per_s = scene.inflow_rate_per_s;
  run.fixed_n = scene.fixed_n;
  const cg::TimeSeries count = observables.observable("particle_count");
  const cg::TimeSeries inserted = observables.observable("inserted_count");
  const cg::TimeSeries queue = observables.observable("inflow_queue");
  run.count_time_s = count.time_s;
  run.count = count.value;
  run.inserted_time_s = inserted.time_s;
  run.inserted = inserted.value;
  run.queue_time_s = queue.time_s;
  run.queue = queue.value;
  run.outflow_time_s = observables.outflow_times();

  RunAnalysis a;
  a.steps = count.step.empty() ? 0 : count.step.back();
  // The pile is measured where the state is: on the frames of the classifier's window. A file
  // without its frames (`sweep --keep observables`) has no pile to measure.
  if (exit_is_sampled(scene) && observables.has_frames()) {
    cg::H5mdReader reader(trajectory);
    const cg::ExitRegion region = scene_exit_region(scene);
    const double from = rule.window_start_fraction * scene.duration_s;
    cg::Frame f;
    double sum = 0;
    std::size_t k = 0;
    for (double t : reader.frame_times()) {
      if (!reader.next(f)) break;
      if (t < from) continue;
      sum += cg::dense_pile_top(f, region, scene.height_m);
      ++k;
    }
    if (k > 0) {
      a.pile_height_m = sum / static_cast<double>(k);
      a.pile_frames = k;
      run.pile_height_m = a.pile_height_m;
    }
  } else if (stored_pile_height_m >= 0) {
    a.pile_height_m = stored_pile_height_m;
    run.pile_height_m = stored_pile_height_m;
  }
  a.state = classify(run, rule);
  return a;
}

}  // namespace granflow::study
