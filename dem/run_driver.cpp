#include "dem/run_driver.hpp"

#include <omp.h>

#include "dem/law_registry.hpp"
#include "dem/run_geometries.hpp"

namespace granflow {

RunSummary run_scene(const Scene& s, const RunOptions& opt) {
  const TimeStepCheck tc = check_time_step(s);
  if (opt.log) *opt.log << "granflow: " << tc.explain() << "\n";
  if (s.threads > 0) omp_set_num_threads(s.threads);
  const NormalLaw normal = make_normal(s);
  const TangentialLaw tangential = make_tangential(s);
  if (s.dimension == 3 && s.channel_shape == "tube")
    return run_detail::run_tube(s, opt, normal, tangential);
  if (s.dimension == 3) return run_detail::run_slab(s, opt, normal, tangential);
  return run_detail::run_planar(s, opt, normal, tangential);
}

}  // namespace granflow
