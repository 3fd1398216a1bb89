// The progress line's ETA: at the rate of the simulated time done in this leg of the run, so a
// run continued from a checkpoint does not count the earlier legs' time as done in this one.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <string>
#include <thread>

#include "dem/progress.hpp"

using granflow::eta_seconds;

TEST(Progress, EtaIsTheTimeLeftAtThisLegsRate) {
  // A fresh run: 0.25 s of 1 s simulated in 10 s of wall time leaves 30 s.
  EXPECT_DOUBLE_EQ(eta_seconds(1.0, 0.0, 0.25, 10.0), 30.0);
  // Continued from 0.5 s: 0.1 s more in 10 s, 0.4 s left -> 40 s (counting the earlier half as
  // done in this leg would give 10 * 0.4 / 0.6 = 6.7 s).
  EXPECT_NEAR(eta_seconds(1.0, 0.5, 0.6, 10.0), 40.0, 1e-9);
  EXPECT_EQ(eta_seconds(1.0, 0.5, 1.0, 10.0), 0.0);  // done
  EXPECT_LT(eta_seconds(1.0, 0.5, 0.5, 10.0), 0.0);  // no rate yet
}

TEST(Progress, AContinuedRunShowsTheWallTimeOfEveryLeg) {
  std::FILE* out = std::tmpfile();
  ASSERT_NE(out, nullptr);
  {
    // A plain file (not a terminal): one line per 10 intervals; 1 ns makes every update print.
    granflow::Progress p(1.0, 1e-10, out, 0.5, 120.0);
    p.update(0.5, 10, 0);  // nothing simulated in this leg yet: no ETA
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    p.update(0.75, 10, 0);
  }
  std::rewind(out);
  char line[256];
  ASSERT_NE(std::fgets(line, sizeof line, out), nullptr);
  EXPECT_NE(std::string(line).find("( 50.0%)  wall 120 s  ETA -:--:--"), std::string::npos) << line;
  ASSERT_NE(std::fgets(line, sizeof line, out), nullptr);
  // 0.25 s in a few ms of this leg: the same time again left, well under a second.
  EXPECT_NE(std::string(line).find("( 75.0%)  wall 120 s  ETA 0:00:00"), std::string::npos) << line;
  std::fclose(out);
}
