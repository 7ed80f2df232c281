// The free event-location function (solver/event_location.h) on analytic
// interpolants whose roots are known in closed form. Its use by the
// integrators is tested in test_hidden_pair_in_one_step.cpp and
// test_adversarial_events.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <vector>

#include "solver/event_location.h"

using namespace smasim::solver;

namespace {

/// An interpolant from scalar functions of the offset, counting calls and
/// remembering the offset of the last `keep`.
struct Analytic {
  std::vector<std::function<double(double)>> g;
  int calls = 0;
  double last_offset = -1.0, kept_offset = -1.0;
  int fail_code = 0;           ///< returned by every call once fail_after calls were made
  int fail_after = 1 << 30;

  IndicatorInterpolant interpolant() {
    return [this](double s, std::span<double> out) {
      if (calls++ >= fail_after) return fail_code;
      for (std::size_t i = 0; i < g.size(); ++i) out[i] = g[i](s);
      last_offset = s;
      return 0;
    };
  }
  KeepLastEvaluation keep() {
    return [this] { kept_offset = last_offset; };
  }
  std::vector<double> at(double s) const {
    std::vector<double> v;
    for (const auto& f : g) v.push_back(f(s));
    return v;
  }
};

EventSearch run(Analytic& a, double span, const EventLocationOptions& o) {
  const auto g0 = a.at(0.0), g1 = a.at(span);
  return locate_event(a.interpolant(), StepEnds{.t0 = 0.0, .t1 = span, .g0 = g0, .g1 = g1}, o, a.keep());
}

}  // namespace

TEST(EventLocation, ParabolaWithTwoRootsInOneStepIsLocatedAtTheFirst) {
  // g(s) = (s − 0.3)(s − 0.7): positive at both ends of [0, 1], negative between.
  for (const auto refinement : {RootRefinement::bisection, RootRefinement::illinois}) {
    Analytic a{.g = {[](double s) { return (s - 0.3) * (s - 0.7); }}};
    const EventSearch r = run(a, 1.0, {.refinement = refinement, .time_tolerance = 1e-12});
    ASSERT_TRUE(r.found);
    EXPECT_GE(r.t, 0.3);  // the far end of the bracket: already crossed
    EXPECT_LE(r.t, 0.3 + 1e-12);
    EXPECT_LE(r.g[0], 0.0);
    EXPECT_EQ(r.directions, std::vector<int>{-1});
    ASSERT_EQ(r.hidden_pairs.size(), 1u);
    EXPECT_EQ(r.hidden_pairs[0].indicator, 0u);
    EXPECT_EQ(a.kept_offset, r.t);  // keep marked the located evaluation
    ASSERT_EQ(r.slope1.size(), 1u);      // estimated on the interpolant: g'(1) = 2·1 − 1
    EXPECT_NEAR(r.slope1[0], 1.0, 1e-6);
  }
}

TEST(EventLocation, WarnReportsTheHiddenPairAndOffLooksAtTheEndsOnly) {
  Analytic a{.g = {[](double s) { return (s - 0.3) * (s - 0.7); }}};
  const EventSearch warn = run(a, 1.0, {.double_crossings = DoubleCrossingCheck::warn});
  EXPECT_FALSE(warn.found);
  ASSERT_EQ(warn.hidden_pairs.size(), 1u);
  EXPECT_TRUE(warn.hidden_pairs[0].approach.crossed);
  EXPECT_GT(warn.hidden_pairs[0].approach.offset, 0.3);
  EXPECT_LT(warn.hidden_pairs[0].approach.offset, 0.7);
  a.calls = 0;
  const EventSearch off = run(a, 1.0, {.double_crossings = DoubleCrossingCheck::off});
  EXPECT_FALSE(off.found);
  EXPECT_TRUE(off.hidden_pairs.empty());
  EXPECT_EQ(a.calls, 0);  // nothing to refine, nothing checked
}

TEST(EventLocation, GivenSlopesAreUsedInsteadOfDifferenceQuotients) {
  Analytic a{.g = {[](double s) { return (s - 0.3) * (s - 0.7); }}};
  const auto g0 = a.at(0.0), g1 = a.at(1.0);
  // Slopes that say "monotone" hide the pair from the check: nothing found,
  // and no evaluation spent on slopes.
  const std::vector<double> falling{-1.0}, still_falling{-0.1};
  const EventSearch r = locate_event(
      a.interpolant(), StepEnds{.t0 = 0.0, .t1 = 1.0, .g0 = g0, .g1 = g1, .slope0 = falling, .slope1 = still_falling},
      {});
  EXPECT_FALSE(r.found);
  EXPECT_EQ(a.calls, 0);
  EXPECT_EQ(r.slope1, still_falling);
}

TEST(EventLocation, TwoIndicatorsCrossingAlmostTogetherFireInOrder) {
  // g_a = s − 0.5 and g_b = 0.5 + 1e-9 − s: the rising one first by 1 ns.
  Analytic a{.g = {[](double s) { return s - 0.5; }, [](double s) { return 0.5 + 1e-9 - s; }}};
  for (const auto refinement : {RootRefinement::bisection, RootRefinement::illinois}) {
    a.calls = 0;
    const EventSearch r = run(a, 1.0, {.refinement = refinement, .time_tolerance = 1e-12});
    ASSERT_TRUE(r.found);
    EXPECT_GE(r.t, 0.5);
    EXPECT_LE(r.t, 0.5 + 1e-12);
    EXPECT_EQ(r.directions, (std::vector<int>{1, 0}));
  }
  // With a bracket wider than their distance both may fire at once.
  const EventSearch wide = run(a, 1.0, {.refinement = RootRefinement::bisection, .time_tolerance = 1e-3});
  ASSERT_TRUE(wide.found);
  EXPECT_LE(wide.t, 0.5 + 1e-3);
  EXPECT_EQ(wide.directions[0], 1);
}

TEST(EventLocation, TangentTouchIsNoEventButADipOfWidth2e5Is) {
  // (s − 0.4)² + 1e-12 touches 1e-12 above 0: the closest approach is
  // found, it did not cross.
  Analytic touch{.g = {[](double s) { return (s - 0.4) * (s - 0.4) + 1e-12; }}};
  const EventSearch t = run(touch, 1.0, {});
  EXPECT_FALSE(t.found);
  EXPECT_TRUE(t.hidden_pairs.empty());
  // (s − 0.4)² − 1e-10: below 0 on (0.4 − 1e-5, 0.4 + 1e-5).
  Analytic dip{.g = {[](double s) { return (s - 0.4) * (s - 0.4) - 1e-10; }}};
  const EventSearch d = run(dip, 1.0, {.time_tolerance = 1e-13});
  ASSERT_TRUE(d.found);
  EXPECT_NEAR(d.t, 0.4 - 1e-5, 1e-12);
  EXPECT_EQ(d.directions, std::vector<int>{-1});
}

TEST(EventLocation, RootExactlyAtTheStepEndIsTheStepEnd) {
  // g = s − 1 reaches exactly 0 at s = 1 (counts as crossed, SUNDIALS' rule).
  for (const auto refinement : {RootRefinement::bisection, RootRefinement::illinois}) {
    Analytic a{.g = {[](double s) { return s - 1.0; }}};
    const EventSearch r = run(a, 1.0, {.refinement = refinement});
    ASSERT_TRUE(r.found);
    EXPECT_EQ(r.t, 1.0);
    EXPECT_EQ(r.g[0], 0.0);
    EXPECT_EQ(r.directions, std::vector<int>{1});
    EXPECT_EQ(a.kept_offset, -1.0);  // no evaluation kept: the step end itself
  }
}

TEST(EventLocation, IllinoisIsSuperlinearBisectionHalves) {
  // exp(s) − 2 on [0, 1]: root ln 2.
  Analytic a{.g = {[](double s) { return std::exp(s) - 2.0; }}};
  const EventLocationOptions b{.refinement = RootRefinement::bisection, .time_tolerance = 1e-12,
                               .double_crossings = DoubleCrossingCheck::off};
  const EventSearch rb = run(a, 1.0, b);
  const int bisections = a.calls;
  a.calls = 0;
  EventLocationOptions i = b;
  i.refinement = RootRefinement::illinois;
  const EventSearch ri = run(a, 1.0, i);
  ASSERT_TRUE(rb.found && ri.found);
  EXPECT_NEAR(rb.t, std::log(2.0), 1e-12);
  EXPECT_NEAR(ri.t, std::log(2.0), 1e-12);
  EXPECT_GE(ri.t, std::log(2.0) - 1e-15);  // on the crossed side
  EXPECT_EQ(bisections, 40);                    // ⌈log2(1/1e-12)⌉
  EXPECT_LE(a.calls, 15);
}

TEST(EventLocation, AnIndicatorAtZeroAtTheStartIsInactive) {
  Analytic a{.g = {[](double s) { return s; }, [](double s) { return 0.25 - s; }}};
  const EventSearch r = run(a, 1.0, {.time_tolerance = 1e-12});
  ASSERT_TRUE(r.found);
  EXPECT_NEAR(r.t, 0.25, 1e-12);
  EXPECT_EQ(r.directions, (std::vector<int>{0, -1}));
}

TEST(EventLocation, FailuresStopTheSearchOrSkipTheCheck) {
  // A recoverable failure inside the check skips it; the ordinary crossing
  // is still located (by evaluations that succeed again).
  Analytic a{.g = {[](double s) { return s - 0.5; }}};
  IndicatorInterpolant first_fails = [&a](double s, std::span<double> g) {
    if (a.calls == 0) {
      ++a.calls;
      return 1;
    }
    for (std::size_t i = 0; i < a.g.size(); ++i) g[i] = a.g[i](s);
    ++a.calls;
    return 0;
  };
  const auto g0 = a.at(0.0), g1 = a.at(1.0);
  const EventSearch skipped = locate_event(first_fails, StepEnds{.t0 = 0.0, .t1 = 1.0, .g0 = g0, .g1 = g1}, {});
  EXPECT_EQ(skipped.check_skipped_code, 1);
  EXPECT_EQ(skipped.code, 0);
  ASSERT_TRUE(skipped.found);
  EXPECT_NEAR(skipped.t, 0.5, 1e-9);
  // A fatal failure in the refinement ends it without a result.
  // (calls 0 and 1: the slopes; 2: the first refinement)
  Analytic b{.g = {[](double s) { return s - 0.5; }}, .fail_code = -1, .fail_after = 2};
  const EventSearch failed = run(b, 1.0, {});
  EXPECT_FALSE(failed.found);
  EXPECT_EQ(failed.code, -1);
  EXPECT_FALSE(failed.failed_in_check);
  // A fatal failure in the check ends it too.
  Analytic c{.g = {[](double s) { return s - 0.5; }}, .fail_code = -1, .fail_after = 0};
  const EventSearch fatal = run(c, 1.0, {});
  EXPECT_FALSE(fatal.found);
  EXPECT_TRUE(fatal.failed_in_check);
  EXPECT_EQ(fatal.code, -1);
}

TEST(EventLocation, RootDirectionsPassOverTheOtherDirection) {
  // g0 falls through 0 at 0.25, g1 rises at 0.5: with g0 declared
  // rising-only (IDASetRootDirection's +1), the first event is g1's.
  Analytic a{.g = {[](double s) { return 0.25 - s; }, [](double s) { return s - 0.5; }}};
  const std::vector<int> rising_only{1, 0};
  const EventSearch r = run(a, 1.0, {.time_tolerance = 1e-12, .root_directions = rising_only});
  ASSERT_TRUE(r.found);
  EXPECT_NEAR(r.t, 0.5, 1e-12);
  EXPECT_EQ(r.directions, (std::vector<int>{0, 1}));
  // A hidden pair whose first crossing falls is not looked for then.
  Analytic pair{.g = {[](double s) { return (s - 0.3) * (s - 0.7); }}};
  const std::vector<int> rising{1};
  const EventSearch p = run(pair, 1.0, {.root_directions = rising});
  EXPECT_FALSE(p.found);
  EXPECT_TRUE(p.hidden_pairs.empty());
}
