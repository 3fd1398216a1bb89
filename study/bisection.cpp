#include "study/bisection.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace granflow::study {

namespace {
std::string shown(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}
}  // namespace

Bisection::Bisection(double dense_end, double dilute_end, double tolerance, double grid)
    : dense_(dense_end), dilute_(dilute_end), tolerance_(tolerance), grid_(grid) {
  if (!(tolerance > 0) || !(grid > 0) || !std::isfinite(dense_end) || !std::isfinite(dilute_end))
    throw std::invalid_argument("bisection: need finite ends, tolerance > 0 and grid > 0");
  if (dense_end == dilute_end)
    throw std::invalid_argument("bisection: the bracket's ends are equal (" + shown(dense_end) +
                                ")");
  if (grid > tolerance)
    throw std::invalid_argument("bisection: the grid " + shown(grid) +
                                " is coarser than the tolerance " + shown(tolerance));
}

std::vector<double> Bisection::wanted() const {
  if (failed() || converged_ || undecided_) return {};
  std::vector<double> v;
  if (!dense_checked_) v.push_back(dense_);
  if (!dilute_checked_) v.push_back(dilute_);
  if (v.empty()) v.push_back(grid_ * std::round(0.5 * (dense_ + dilute_) / grid_));
  return v;
}

void Bisection::record(double value, FlowState state, const std::string& reason) {
  ++runs_;
  const std::string why = reason.empty() ? "" : " (" + reason + ")";
  // An end the guard stopped is no sign that the end is on the wrong side.
  const auto outcome = [&](const char* advice) {
    return state == FlowState::stopped
               ? " was stopped by the stability guard" + why + ": the run has no flow state"
               : " came out " + to_string(state) + why + ": " + advice;
  };
  if (!dense_checked_ && value == dense_) {
    dense_checked_ = true;
    if (state != FlowState::dense)
      failure_ = "the bracket's dense end " + shown(value) +
                 outcome("move it further into the dense side");
  } else if (!dilute_checked_ && value == dilute_) {
    dilute_checked_ = true;
    if (state != FlowState::dilute)
      failure_ += (failure_.empty() ? "" : "; ") + std::string("the bracket's dilute end ") +
                  shown(value) + outcome("move it further into the dilute side");
  } else if (state == FlowState::dense) {
    dense_ = value;
  } else if (state == FlowState::dilute) {
    dilute_ = value;
  } else {
    undecided_ = true;  // undecided or stopped: the transition lies in the bracket as it stands
    stopped_ = state == FlowState::stopped;
    return;
  }
  if (failed()) return;
  if (dense_checked_ && dilute_checked_) {
    const double mid = grid_ * std::round(0.5 * (dense_ + dilute_) / grid_);
    // Done when the bracket is within tolerance, or the grid has no value strictly inside it.
    // The ends are rounded grid multiples: a bracket as wide as the tolerance can come out a few
    // ulps wider (5.5000000000000005 - 5 mm), and is within it.
    converged_ =
        std::abs(dilute_ - dense_) <= tolerance_ * (1 + 1e-9) || mid == dense_ || mid == dilute_;
  }
}

}  // namespace granflow::study
