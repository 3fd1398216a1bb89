// A fit as a figure's legend gives it: the model, each parameter with its standard error to the
// error's precision, and chi^2/dof (weighted) or the rms residual (unweighted).
#pragma once

#include <string>

#include "theory/fit.hpp"

namespace granflow::app {

std::string fit_legend(const theory::FitResult& f);

}  // namespace granflow::app
