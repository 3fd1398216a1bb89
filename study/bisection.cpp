#include "study/bisection.hpp"

#include <algorithm>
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

double Bisection::midpoint(double a, double b) const {
  return grid_ * std::round(0.5 * (a + b) / grid_);
}

// The ends are rounded grid multiples: a bracket as wide as the tolerance can come out a few
// ulps wider (5.5000000000000005 - 5 mm), and is within it; so is one with no grid value
// strictly inside.
bool Bisection::within_tolerance(double a, double b) const {
  const double mid = midpoint(a, b);
  return std::abs(b - a) <= tolerance_ * (1 + 1e-9) || mid == a || mid == b;
}

double Bisection::next_midpoint() const {
  if (!band_) return within_tolerance(dense_, dilute_) ? NAN : midpoint(dense_, dilute_);
  if (!within_tolerance(dense_, band_dense_side_)) return midpoint(dense_, band_dense_side_);
  if (!within_tolerance(band_dilute_side_, dilute_)) return midpoint(band_dilute_side_, dilute_);
  return NAN;
}

std::vector<double> Bisection::wanted() const {
  if (failed() || stopped_) return {};
  std::vector<double> v;
  if (!dense_checked_) v.push_back(dense_);
  if (!dilute_checked_) v.push_back(dilute_);
  if (v.empty()) {
    const double next = next_midpoint();
    if (!std::isnan(next)) v.push_back(next);
  }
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
  const auto between = [](double x, double a, double b) {
    return x >= std::min(a, b) && x <= std::max(a, b);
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
  } else if (state == FlowState::stopped) {
    stopped_ = true;  // no flow state: the transition lies in the bracket as it stands
    return;
  } else if (!band_) {
    if (state == FlowState::dense) {
      dense_ = value;
    } else if (state == FlowState::dilute) {
      dilute_ = value;
    } else {
      band_ = true;
      band_dense_side_ = band_dilute_side_ = value;
      ++band_runs_;
    }
  } else {
    // Between an end and the band: the end's own state narrows that side; anything else there
    // (undecided, or the other side's state next to an undecided point) widens the band.
    const bool dense_side = between(value, dense_, band_dense_side_);
    if (dense_side || between(value, band_dilute_side_, dilute_)) {
      if (state == (dense_side ? FlowState::dense : FlowState::dilute)) {
        (dense_side ? dense_ : dilute_) = value;
      } else {
        (dense_side ? band_dense_side_ : band_dilute_side_) = value;
        ++band_runs_;
      }
    }
  }
}

}  // namespace granflow::study
