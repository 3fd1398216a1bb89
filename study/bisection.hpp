// The critical value of one scene key (the exit size, or the inflow rate) by bisection between a
// run that is dense and one that is dilute. Pure logic: the caller runs the points it asks for and
// reports their states, so the same code drives the engine (granflow critical) and the tests'
// synthetic models.
//
// The two ends of the bracket are run first and must come out dense and dilute; then the
// midpoint of the bracket (rounded to `grid`, so a restarted search asks for the same values and
// reuses their runs) replaces the end of its state, until the bracket is no wider than the
// tolerance. An undecided midpoint does not end the search: the flow there is neither clearly
// dense nor clearly dilute, so the search goes on with two brackets, from the dense end to the
// undecided points and from them to the dilute end, each bisected to the tolerance (a point in
// either that comes out undecided, or on the wrong side, widens the undecided band). The result
// is the bracket [last dense, first dilute] around the band: its middle and half-width, as
// without a band. A midpoint the stability guard stops (no flow state) ends the search with the
// bracket as it stands.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "study/classifier.hpp"

namespace granflow::study {

class Bisection {
 public:
  // dense_end: a value expected dense; dilute_end: one expected dilute (either may be the larger:
  // small exits are dense, large inflows are dense). tolerance > 0, grid > 0 (the values asked for
  // are multiples of grid).
  Bisection(double dense_end, double dilute_end, double tolerance, double grid);

  // The values to run now: both ends at first (they are independent), then one midpoint at a
  // time; empty when the search has ended (converged(), failed(), ended_stopped() say how).
  std::vector<double> wanted() const;
  // The state of the run at `value` (one wanted() gave).
  void record(double value, FlowState state, const std::string& reason = "");

  // Both ends came out as expected and the bracket(s) are within tolerance.
  bool converged() const {
    return dense_checked_ && dilute_checked_ && !failed() && !stopped_ &&
           std::isnan(next_midpoint());
  }
  bool failed() const { return !failure_.empty(); }  // the ends did not come out as expected
  const std::string& failure() const { return failure_; }
  // A midpoint was stopped by the engine's stability guard (no flow state): the search ended
  // there, its bracket as it stood.
  bool ended_stopped() const { return stopped_; }
  // Some midpoints came out undecided (or on the wrong side of one that did): they lie in
  // [band_near_dense(), band_near_dilute()], inside the final bracket.
  bool has_undecided_band() const { return band_; }
  double band_near_dense() const { return band_dense_side_; }
  double band_near_dilute() const { return band_dilute_side_; }
  int band_runs() const { return band_runs_; }
  // The midpoint of the final bracket and half its width.
  double estimate() const { return 0.5 * (dense_ + dilute_); }
  double half_width() const { return 0.5 * std::abs(dilute_ - dense_); }
  double dense_value() const { return dense_; }
  double dilute_value() const { return dilute_; }
  int runs() const { return runs_; }

 private:
  // The next value to run once both ends are in; NaN when the bracket(s) are within tolerance.
  double next_midpoint() const;
  double midpoint(double a, double b) const;
  bool within_tolerance(double a, double b) const;

  double dense_, dilute_, tolerance_, grid_;
  bool dense_checked_ = false, dilute_checked_ = false;
  bool stopped_ = false, band_ = false;
  double band_dense_side_ = 0, band_dilute_side_ = 0;
  std::string failure_;
  int runs_ = 0, band_runs_ = 0;
};

}  // namespace granflow::study
