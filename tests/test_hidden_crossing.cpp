// The double-crossing check's pieces (solver/hidden_crossing.h) on
// functions whose closest approach to 0 is known in closed form; the
// integrators' use of it is tested on the plant in
// test_adversarial_events.cpp (DoubleCrossingInOneStep, DoubleCrossingCheckModes).
#include <gtest/gtest.h>

#include <cmath>

#include "solver/hidden_crossing.h"

using namespace smasim::solver;

TEST(HiddenCrossing, SuspectsOnlyAnExtremumOnTheNearSide) {
  // g > 0 at both ends, falling then rising: a minimum between.
  EXPECT_TRUE(may_hide_crossing(1.0, -2.0, 0.5, 3.0));
  // The same below 0 (a maximum between).
  EXPECT_TRUE(may_hide_crossing(-1.0, 2.0, -0.5, -3.0));
  // Monotone, or an extremum on the far side (a maximum above 0).
  EXPECT_FALSE(may_hide_crossing(1.0, -2.0, 0.5, -1.0));
  EXPECT_FALSE(may_hide_crossing(1.0, 2.0, 0.5, -3.0));
  // A sign change over the step is an ordinary root, not a hidden one.
  EXPECT_FALSE(may_hide_crossing(1.0, -2.0, -0.5, 3.0));
  // Exactly 0 at an end, or a zero slope: nothing to suspect.
  EXPECT_FALSE(may_hide_crossing(0.0, -2.0, 0.5, 3.0));
  EXPECT_FALSE(may_hide_crossing(1.0, 0.0, 0.5, 3.0));
}

TEST(HiddenCrossing, FindsTheCrossingOfADipBelowZero) {
  // g(s) = (s − 0.3)² − 0.0004 on (0, 1): negative on (0.28, 0.32).
  int calls = 0, crossed_calls = 0;
  double last_value = 1.0;
  const ClosestApproach a = closest_approach(
      [&](double s) {
        ++calls;
        last_value = (s - 0.3) * (s - 0.3) - 0.0004;
        if (last_value <= 0.0) ++crossed_calls;
        return last_value;
      },
      1.0, +1);
  EXPECT_TRUE(a.crossed);
  EXPECT_GT(a.offset, 0.28);
  EXPECT_LT(a.offset, 0.32);
  EXPECT_LE(a.value, 0.0);
  // It stopped at the first evaluation that crossed: exactly one did, the last.
  EXPECT_EQ(crossed_calls, 1);
  EXPECT_EQ(a.value, last_value);
  EXPECT_EQ(a.evaluations, calls);
  EXPECT_LE(calls, 40);
}

TEST(HiddenCrossing, GrazingAboveZeroIsNoCrossing) {
  // g(s) = −(s − 0.7)² − 1e-6 below 0 everywhere: closest approach at 0.7.
  const ClosestApproach a =
      closest_approach([](double s) { return -(s - 0.7) * (s - 0.7) - 1e-6; }, 2.0, -1);
  EXPECT_FALSE(a.crossed);
  EXPECT_NEAR(a.offset, 0.7, 1e-6);
  EXPECT_NEAR(a.value, -1e-6, 1e-12);
  EXPECT_LE(a.evaluations, 40);
}

TEST(HiddenCrossing, EvaluationFailuresPassThrough) {
  struct Failed {};
  EXPECT_THROW(closest_approach([](double) -> double { throw Failed{}; }, 1.0, 1), Failed);
}
