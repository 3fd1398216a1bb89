// The largest deviation seen so far, a NaN counting as infinitely large: std::max(worst, NaN)
// returns worst, so a test accumulating with it passes on a NaN result.
#pragma once

#include <algorithm>
#include <cmath>

namespace granflow::test_util {

inline double max_counting_nan(double worst, double deviation) {
  return std::isnan(deviation) || std::isnan(worst) ? HUGE_VAL : std::max(worst, deviation);
}

}  // namespace granflow::test_util
