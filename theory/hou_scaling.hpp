// Hou-style scaling of the critical inflow (Hou et al., PRL 91, 204301 (2003); physics.md 2): the
// rescaled critical rate depends on lambda = (D/d) (D/(W - D)) alone (D exit, d grain, W channel).
// The paper's functional form F(lambda) is not in our sources, so forms are offered and fitted:
//   power:        Q_c = a lambda^b
//   power_offset: Q_c = a lambda^b + c
//   saturating:   Q_c = a (1 - exp(-lambda / l0))
//   any other text is the user's form, an expression in lambda (theory/expression.hpp), e.g.
//                 "a * lambda^b / (1 + lambda / l0)": its other names are the parameters
// and the collapse is measured: how well points from different (W, d) fall on one curve.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "theory/fit.hpp"

namespace granflow::theory {

double hou_lambda(double exit_m, double grain_m, double width_m);

// A built-in form by name, or the user's expression; throws FitRefused for a malformed one.
Model hou_model(const std::string& form);
std::vector<std::string> hou_forms();

struct HouPoint {
  double exit_m, grain_m, width_m, critical_rate;
  std::size_t source_line = 0;  // the file line, for messages (0: "data row k")
};

struct CollapseResult {
  FitResult fit;
  // rms of relative residuals per (W, d) group, and over all points
  std::vector<std::pair<std::string, double>> group_rms_relative;
  double rms_relative = 0;
};

// `start` overrides start values by parameter name (a user's form starts every parameter it
// does not name at 1).
CollapseResult fit_hou(const std::string& form, const std::vector<HouPoint>& points,
                       const std::map<std::string, double>& start = {});

}  // namespace granflow::theory
