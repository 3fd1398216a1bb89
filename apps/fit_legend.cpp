#include "apps/fit_legend.hpp"

#include <cmath>
#include <cstdio>

namespace granflow::app {

namespace {
// v +- e with e to two significant digits and v to the same decimal place.
std::string with_error(double v, double e) {
  char buf[64];
  if (!(e > 0) || !std::isfinite(e)) {
    std::snprintf(buf, sizeof buf, e > 0 ? "%.4g (not determined)" : "%.4g", v);
    return buf;
  }
  const int digits = std::max(0, 1 - static_cast<int>(std::floor(std::log10(e))));
  if (std::abs(v) >= 1e5 || std::abs(v) < 1e-3 || digits > 6)
    std::snprintf(buf, sizeof buf, "%.3g +- %.2g", v, e);
  else
    std::snprintf(buf, sizeof buf, "%.*f +- %.*f", digits, v, digits, e);
  return buf;
}
}  // namespace

std::string fit_legend(const theory::FitResult& f) {
  std::string s = f.model + ":";
  for (std::size_t k = 0; k < f.values.size(); ++k)
    s += (k ? ", " : " ") + f.names[k] + " = " + with_error(f.values[k], f.errors[k]);
  char tail[64];
  if (f.weighted)
    std::snprintf(tail, sizeof tail, " (chi2/dof %.3g)", f.chi2_per_dof);
  else
    std::snprintf(tail, sizeof tail, " (rms residual %.3g)", std::sqrt(f.chi2_per_dof));
  return s + tail;
}

}  // namespace granflow::app
