// The three geometries' runs, each compiled in a file of its own (runner.hpp).
#pragma once

#include "dem/law_registry.hpp"
#include "dem/run_driver.hpp"

namespace granflow::run_detail {

// The slot channel in 2D (the paper's scene).
RunSummary run_planar(const Scene& s, const RunOptions& opt, const NormalLaw& normal,
                      const TangentialLaw& tangential);
// The slot channel extruded in z (3D, flat walls).
RunSummary run_slab(const Scene& s, const RunOptions& opt, const NormalLaw& normal,
                    const TangentialLaw& tangential);
// The tube (3D, walls of revolution: experiment3d.ini).
RunSummary run_tube(const Scene& s, const RunOptions& opt, const NormalLaw& normal,
                    const TangentialLaw& tangential);

}  // namespace granflow::run_detail
