// The one-step integrators' double-crossing check (solver/hidden_crossing.h)
// at the places where it once went wrong, on a system whose solution and
// event times are known in closed form:
//   x' = v, v = −1 on [0, 0.5), v = 14 from the input breakpoint t = 0.5;
//   x(0) = 0.9, so x(0.5) = 0.4 and x(t) = 0.4 + 14 (t − 0.5) after it
//   (every Runge–Kutta method integrates this exactly).
//   g0 = (x − 1)² − 1e-4: negative only while |x − 1| < 0.01, i.e. on
//        (t_in, t_out) = (0.5 + 0.59/14, 0.5 + 0.61/14) ≈ (0.54214, 0.54357),
//        1.4 ms, inside rk4's first 50 ms step after the breakpoint [0.5, 0.55].
//   g1 = t − t_late: an ordinary crossing at t_late (0.549, later in that
//        same step, or 1e9: never).
// Before the breakpoint g0 moves away from 0 (x falls below 1 − 0.1 and on);
// after it, towards 0 at the step start and away at the step end: a hidden
// pair the step ends cannot show.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "solver/hybrid_driver.h"
#include "solver/hybrid_system.h"
#include "solver/odeint_integrators.h"

using namespace smasim::solver;

namespace {

constexpr double kBreakpoint = 0.5;
const double kTimeIn = kBreakpoint + 0.59 / 14.0;
const double kTimeOut = kBreakpoint + 0.61 / 14.0;

class SweepThroughNarrowBand {
 public:
  explicit SweepThroughNarrowBand(double t_late) : t_late_(t_late) {}
  struct Update {
    bool discrete_changed;
    bool mode_changed;
  };
  struct Root {
    double t;
    std::vector<int> directions;
  };
  std::size_t size() const { return 1; }
  void differential_ids(std::span<double> ids) const { ids[0] = 1; }
  int residual(double, std::span<const double>, std::span<const double> yp, std::span<double> r) const {
    r[0] = yp[0] - velocity_;
    return 0;
  }
  bool provides_jacobian() const { return false; }
  int jacobian(double, double, std::span<const double>, std::span<const double>, std::span<double>) const {
    return -1;
  }
  int complete_state(double, std::span<double>, std::span<double> yp) const {
    yp[0] = velocity_;
    return 0;
  }
  std::size_t indicator_count() const { return 2; }
  std::string indicator_name(std::size_t i) const { return i == 0 ? "band" : "late"; }
  int indicators(double t, std::span<const double> y, std::span<const double>, std::span<double> g) const {
    g[0] = (y[0] - 1.0) * (y[0] - 1.0) - 1e-4;
    g[1] = t - t_late_;
    return 0;
  }
  void initial_state(double, std::span<double> y, std::span<double> yp) {
    velocity_ = -1.0;
    y[0] = 0.9;
    yp[0] = velocity_;
  }
  Update begin_segment(double t, std::span<double>, std::span<double> yp) {
    velocity_ = t >= kBreakpoint ? 14.0 : -1.0;
    yp[0] = velocity_;
    return {true, false};
  }
  Update handle_event(double t, std::span<double>, std::span<double>, std::span<const int> dir) {
    roots_.push_back({t, std::vector<int>(dir.begin(), dir.end())});
    return {false, false};
  }
  double next_breakpoint(double t) const {
    return t < kBreakpoint ? kBreakpoint : std::numeric_limits<double>::infinity();
  }
  int discrete_state() const { return 0; }
  const std::vector<Root>& roots() const { return roots_; }

 private:
  double t_late_;
  double velocity_ = -1.0;
  std::vector<Root> roots_;
};

template <class Integrator, class Options>
std::vector<SweepThroughNarrowBand::Root> roots_of(double t_late, const Options& options,
                                                   DriverResult& result) {
  SweepThroughNarrowBand system(t_late);
  DaeAdapter<SweepThroughNarrowBand> view(system);
  Integrator integrator(view, options);
  result = run_hybrid(system, integrator, {.t_start = 0.0, .t_end = 0.7, .output_interval = 0.05},
                      [](double, std::span<const double>, std::span<const double>, int, RowKind) {});
  return system.roots();
}

/// The band entry (g0 falling) and exit (g0 rising), then g1 when given.
void expect_roots(const std::vector<SweepThroughNarrowBand::Root>& roots, double t_late,
                  double tolerance) {
  const std::size_t expected = t_late < 0.7 ? 3u : 2u;
  ASSERT_EQ(roots.size(), expected);
  EXPECT_NEAR(roots[0].t, kTimeIn, tolerance);
  EXPECT_EQ(roots[0].directions, (std::vector<int>{-1, 0}));
  EXPECT_NEAR(roots[1].t, kTimeOut, tolerance);
  EXPECT_EQ(roots[1].directions, (std::vector<int>{1, 0}));
  if (expected == 3u) {
    EXPECT_NEAR(roots[2].t, t_late, tolerance);
    EXPECT_EQ(roots[2].directions, (std::vector<int>{0, 1}));
  }
}

}  // namespace

// The first step after a breakpoint: the check must use the slopes of the
// new segment, not those the last step before it ended with (which say g0
// moves away from 0, so the pair would not even be suspected).
TEST(DoubleCrossingCheck, Rk4FindsAPairInTheFirstStepAfterABreakpoint) {
  const double never = 1e9;  // g1 never crosses (finite: indicators must be)
  DriverResult result;
  const auto roots = roots_of<Rk4Integrator>(
      never, Rk4Options{.step = 0.05, .double_crossings = DoubleCrossingCheck::locate}, result);
  ASSERT_TRUE(result.completed) << result.message;
  expect_roots(roots, never, 1e-9);
  EXPECT_EQ(result.statistics.double_crossings, 1);
  // `warn` says where instead, and finds no root.
  const auto warned = roots_of<Rk4Integrator>(
      never, Rk4Options{.step = 0.05, .double_crossings = DoubleCrossingCheck::warn}, result);
  EXPECT_TRUE(warned.empty());
  ASSERT_EQ(result.warnings.size(), 1u);
  EXPECT_NE(result.warnings[0].find("indicator band changed sign and back inside the step [0.5, 0.55] s"),
            std::string::npos)
      << result.warnings[0];
}

// A pair before an ordinary crossing (g1 at 0.549 s) in the same step: the
// bisection on the step ends alone would step over the pair (its first
// midpoints, 0.525 and 0.5375 s, lie before it and 0.54375 s after it) and
// stop at g1.
TEST(DoubleCrossingCheck, Rk4FindsAPairBeforeALaterCrossingInTheSameStep) {
  const double t_late = 0.549;
  DriverResult result;
  const auto roots = roots_of<Rk4Integrator>(
      t_late, Rk4Options{.step = 0.05, .double_crossings = DoubleCrossingCheck::locate}, result);
  ASSERT_TRUE(result.completed) << result.message;
  expect_roots(roots, t_late, 1e-9);
}

// dopri5 on the same two cases (it checks every step from the start).
TEST(DoubleCrossingCheck, Dopri5FindsBothCases) {
  for (const double t_late : {1e9, 0.549}) {
    SCOPED_TRACE(t_late);
    DriverResult result;
    const auto roots = roots_of<Dopri5Integrator>(
        t_late, Dopri5Options{.relative_tolerance = 1e-3, .absolute_tolerance = 1e-6}, result);
    ASSERT_TRUE(result.completed) << result.message;
    expect_roots(roots, t_late, 1e-9);
  }
}
