// The tube: its Runners (runner.hpp), in a file of their own to compile beside the others.
#include "dem/run_geometries.hpp"
#include "dem/runner.hpp"

namespace granflow::run_detail {

RunSummary run_tube(const Scene& s, const RunOptions& opt, const NormalLaw& normal,
                    const TangentialLaw& tangential) {
  return run_with_laws<3, RevolvedWall>(s, opt, normal, tangential);
}

}  // namespace granflow::run_detail
