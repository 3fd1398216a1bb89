// The steps at which something happens every `interval` seconds of simulated time: event j at
// the step nearest to j * interval / dt. Rounding each event on its own keeps every event within
// half a step of its nominal time; a whole number of steps per event (the interval rounded to
// steps once) would drift by j times that rounding (frames at 0.5500054 s instead of 0.55 s, a
// window that should hold 11 frames holding 10; issue 15).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace granflow {

class TimeGrid {
 public:
  TimeGrid() = default;  // never due
  // interval_s <= 0: never due. An interval shorter than a step is due at every step.
  TimeGrid(double interval_s, double dt_s)
      : steps_per_event_(interval_s > 0 ? std::max(1.0, interval_s / dt_s) : 0.0) {}

  bool active() const { return steps_per_event_ > 0; }
  // Whether step k (> 0) is an event of this grid.
  bool due(std::int64_t k) const {
    if (!active() || k <= 0) return false;
    return step_of(std::llround(static_cast<double>(k) / steps_per_event_)) == k;
  }
  // The first event step after step k (INT64_MAX when never due).
  std::int64_t next_after(std::int64_t k) const {
    if (!active()) return INT64_MAX;
    auto j = static_cast<std::int64_t>(std::floor(static_cast<double>(k) / steps_per_event_));
    if (j < 1) j = 1;
    while (step_of(j) <= k) ++j;
    return step_of(j);
  }
  bool operator==(const TimeGrid& o) const { return steps_per_event_ == o.steps_per_event_; }

 private:
  std::int64_t step_of(std::int64_t j) const {
    return std::llround(static_cast<double>(j) * steps_per_event_);
  }
  double steps_per_event_ = 0;
};

}  // namespace granflow
