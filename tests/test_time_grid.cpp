// The output time grid (dem/time_grid.hpp) against the nominal times j * interval.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "dem/time_grid.hpp"

using granflow::TimeGrid;

namespace {
std::vector<std::int64_t> events_up_to(const TimeGrid& g, std::int64_t last_step) {
  std::vector<std::int64_t> out;
  for (std::int64_t k = g.next_after(0); k <= last_step; k = g.next_after(k)) out.push_back(k);
  return out;
}
}  // namespace

// The paper scene's dt (4.11391e-7 s at stiffness scale 100) does not divide 0.01 s: the j-th
// event stays within half a step of j * 0.01 s for all 35 events of a 0.35 s run, and the last
// one is the run's last step (a grid of whole steps per event, 24308, would put event 35 at
// 0.350005 s, past the run's end, and event j off by j * 2.5e-8 s).
TEST(TimeGrid, EventsStayWithinHalfAStepOfTheirNominalTimes) {
  const double dt = 4.11391e-7, interval = 0.01;
  const TimeGrid g(interval, dt);
  const std::int64_t total = std::llround(0.35 / dt);
  const auto ev = events_up_to(g, total);
  ASSERT_EQ(ev.size(), 35u);
  EXPECT_EQ(ev.back(), total);
  for (std::size_t j = 0; j < ev.size(); ++j) {
    EXPECT_LE(std::abs(static_cast<double>(ev[j]) * dt - static_cast<double>(j + 1) * interval),
              0.5 * dt + 1e-15)
        << "event " << j + 1;
    EXPECT_TRUE(g.due(ev[j]));
    EXPECT_FALSE(g.due(ev[j] - 1));
    EXPECT_FALSE(g.due(ev[j] + 1));
  }
}

// Intervals shorter than a step are due every step; a zero interval never.
TEST(TimeGrid, ShortAndZeroIntervals) {
  const TimeGrid every(1e-9, 1e-6), never(0.0, 1e-6);
  EXPECT_EQ(events_up_to(every, 5), (std::vector<std::int64_t>{1, 2, 3, 4, 5}));
  EXPECT_FALSE(never.active());
  EXPECT_FALSE(never.due(1));
  EXPECT_EQ(never.next_after(0), INT64_MAX);
  EXPECT_FALSE(every.due(0));
}
