// One pair contact's stress term in 2D with the Gaussian, f (x) b psi added over the contact's
// box of grid points, psi the kernel's integral along the branch (SegmentIntegral's values, to
// rounding). Three forms of one method, chosen once per process (accumulate_contacts): scalar
// (the baseline build), four points a vector (AVX2) and eight (AVX-512, when the CPU runs it;
// compiled for it function by function, so the build's instruction set stays x86-64-v3).
#pragma once

#include <vector>

#include "coarsegrain/kernels.hpp"
#include "coarsegrain/raw_fields.hpp"

namespace granflow::cg::detail {

enum class PlanarContactPath { scalar, avx2, avx512 };

// The widest path this build and CPU can run.
PlanarContactPath widest_planar_contact_path();
const char* name(PlanarContactPath p);

// Adds contact (centre ctr, force fo, branch b, both 2-vectors) over grid points [ix0, ix1] x
// [jy0, jy1] to `contact` (4 components a point); false, and nothing added, when the box is
// too many kernel widths across for the recurrences (the caller then goes point by point).
// `path` must not be wider than widest_planar_contact_path().
bool planar_gaussian_contact(PlanarContactPath path, const Grid& g, const Kernel& k,
                             const double* ctr, const double* fo, const double* b, int ix0, int ix1,
                             int jy0, int jy1, double* contact, std::vector<double>& scratch);

}  // namespace granflow::cg::detail
