// The solver layer on hybrid systems that are not SMAs (solver/ knows
// nothing of them): a bouncing ball as an index-1 DAE, whose bounce times
// are known in closed form and whose bounces accumulate (Zeno), which the
// chattering guard must stop; failures must come back with time, return
// code and state.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "solver/hybrid_driver.h"
#include "solver/ida_integrator.h"
#include "tests/bouncing_ball.h"

using namespace smasim::solver;
using smasim::test::BouncingBall;

namespace {

struct Recorded {
  std::vector<double> bounce_times;
  DriverResult result;
};

Recorded simulate(BouncingBall& ball, double t_end, IdaOptions options, ChatteringGuard guard = {}) {
  DaeAdapter<BouncingBall> view(ball);
  IdaIntegrator ida(view, options);
  Recorded rec;
  rec.result = run_hybrid(ball, ida,
                          {.t_start = 0.0, .t_end = t_end, .output_interval = 0.1, .chattering = guard},
                          [&](double t, std::span<const double>, std::span<const double>, int,
                              RowKind kind) {
                            if (kind == RowKind::after_event) rec.bounce_times.push_back(t);
                          });
  return rec;
}

}  // namespace

TEST(HybridDriver, BounceTimesMatchTheClosedForm) {
  const double e = 0.8;
  BouncingBall ball(e);
  const Recorded rec = simulate(ball, 3.0, {.relative_tolerance = 1e-10, .absolute_tolerances = {1e-12}});
  ASSERT_TRUE(rec.result.completed) << rec.result.message;
  const double first = std::sqrt(2.0 / BouncingBall::kGravity);
  // t_k = t_1 + 2 t_1 (e + e² + … + e^{k−1})
  double expected = first, flight = 2.0 * first;
  ASSERT_GE(rec.bounce_times.size(), 4u);
  for (double t : rec.bounce_times) {
    EXPECT_NEAR(t, expected, 1e-8 * (1 + expected));
    flight *= e;
    expected += flight;
  }
  EXPECT_EQ(rec.result.statistics.events, static_cast<long>(rec.bounce_times.size()));
  // The driver re-initialises after every root stop (a bounce, or the ball
  // leaving h = 0 upwards, which is a root without a discrete change).
  EXPECT_EQ(rec.result.statistics.reinitializations, rec.result.statistics.root_stops);
  EXPECT_LE(rec.result.statistics.root_stops, 2 * static_cast<long>(rec.bounce_times.size()));
  EXPECT_GT(rec.result.statistics.indicator_evaluations, 0);
}

TEST(HybridDriver, ChatteringGuardStopsZenoAndNamesTheIndicator) {
  // The bounces accumulate at t* = t_1 (1 + e)/(1 − e) ≈ 4.07 s for e = 0.6:
  // infinitely many events in finite time.
  BouncingBall ball(0.6);
  const double t_star = std::sqrt(2.0 / BouncingBall::kGravity) * 1.6 / 0.4;
  const Recorded rec = simulate(ball, 10.0, {.relative_tolerance = 1e-10, .absolute_tolerances = {1e-12}},
                                {.max_events = 10, .window_s = 1e-2});
  ASSERT_FALSE(rec.result.completed);
  EXPECT_NE(rec.result.message.find("chattering"), std::string::npos) << rec.result.message;
  EXPECT_NE(rec.result.message.find("height"), std::string::npos) << rec.result.message;
  EXPECT_LT(rec.result.t_reached, t_star + 1e-6);
  EXPECT_GT(rec.result.t_reached, t_star - 0.1);
}

TEST(HybridDriver, NaNInTheResidualStopsWithTimeCodeAndState) {
  BouncingBall ball(0.8, /*nan_after=*/0.25);
  const Recorded rec = simulate(ball, 1.0, {.relative_tolerance = 1e-8, .absolute_tolerances = {1e-10}});
  ASSERT_FALSE(rec.result.completed);
  EXPECT_NEAR(rec.result.t_reached, 0.25, 1e-3);
  EXPECT_NE(rec.result.message.find("IDA failed at t = "), std::string::npos) << rec.result.message;
  EXPECT_NE(rec.result.message.find("IDA_"), std::string::npos) << rec.result.message;  // code in words
  EXPECT_NE(rec.result.message.find("y = ["), std::string::npos) << rec.result.message;
}

TEST(HybridDriver, TooMuchWorkIsAFailureNotAHang) {
  BouncingBall ball(0.8);
  const Recorded rec = simulate(ball, 1.0, {.relative_tolerance = 1e-12, .absolute_tolerances = {1e-14},
                                            .max_steps_per_call = 3});
  ASSERT_FALSE(rec.result.completed);
  EXPECT_NE(rec.result.message.find("IDA_TOO_MUCH_WORK"), std::string::npos) << rec.result.message;
}

TEST(IdaIntegrator, RejectsBadOptionsAtSetUp) {
  BouncingBall ball(0.8);
  DaeAdapter<BouncingBall> view(ball);
  EXPECT_THROW(IdaIntegrator(view, {.relative_tolerance = -1.0}), SolverSetupError);
  EXPECT_THROW(IdaIntegrator(view, {.absolute_tolerances = {1e-8, 1e-8}}), SolverSetupError);
  EXPECT_THROW(IdaIntegrator(view, {.absolute_tolerances = {0.0}}), SolverSetupError);
}

TEST(IdaIntegrator, AFailedSetUpCallNamesTheCallTheCodeAndIdasMessage) {
  // IDA refuses the order limit only at IDASetMaxOrd, after the context,
  // the vectors and IDA's memory exist: the throw must free them (run under
  // valgrind) and say what failed.
  BouncingBall ball(0.8);
  DaeAdapter<BouncingBall> view(ball);
  IdaIntegrator ida(view, {.max_order = 0});
  std::vector<double> y(3), yp(3);
  ball.initial_state(0.0, y, yp);
  try {
    ida.reinitialize(0.0, y, yp);
    FAIL() << "IDA accepted a maximum order of 0";
  } catch (const SolverSetupError& e) {
    EXPECT_STREQ(e.what(), "IDA set-up: IDASetMaxOrd failed with IDA_ILL_INPUT: "
                           "IDA/IDASetMaxOrd: maxord <= 0 illegal.");
  }
}

// ---------------------------------------------------------------------------
// The event log is the driver's (hybrid_driver.h): a system without a record
// type gets one ModeChange {t, cause} per mode change; a system's own record
// that undoes the previous one at the same instant removes both.

TEST(HybridDriverEventLog, OneModeChangePerBounceAtTheClosedFormTimes) {
  BouncingBall ball(0.8);
  DaeAdapter<BouncingBall> view(ball);
  IdaIntegrator ida(view, {.relative_tolerance = 1e-10, .absolute_tolerances = {1e-12}});
  const HybridResult<ModeChange> r = run_hybrid(
      ball, ida, {.t_start = 0.0, .t_end = 3.0, .output_interval = 0.1},
      [](double, std::span<const double>, std::span<const double>, int, RowKind) {});
  ASSERT_TRUE(r.completed) << r.message;
  ASSERT_GE(r.events.size(), 4u);
  EXPECT_EQ(static_cast<long>(r.events.size()), r.statistics.events);
  for (std::size_t k = 0; k < r.events.size(); ++k) {
    const double expected = ball.bounce_time(static_cast<int>(k) + 1);
    EXPECT_NEAR(r.events[k].t, expected, 1e-8 * (1 + expected)) << "bounce " << k + 1;
    EXPECT_EQ(r.events[k].cause, "height");
  }
}

namespace {

/// A mode that flips at every sample, with its own record type: the start
/// sets mode 1 ("start" row), the first sample at the same instant sets it
/// back to 0, which undoes the start's row; later samples flip it at
/// distinct instants. y' = 1 (y = t); one indicator that never crosses.
struct Flip {
  double t;
  std::string cause;
  int from, to;
  bool undoes(const Flip& previous) const { return previous.to == from && to == previous.from; }
};

class Flipper {
 public:
  using EventRecord = Flip;
  struct Update {
    bool discrete_changed = false;
    bool mode_changed = false;
    std::optional<Flip> event;
  };
  std::size_t size() const { return 1; }
  void differential_ids(std::span<double> ids) const { ids[0] = 1.0; }
  int residual(double, std::span<const double>, std::span<const double> yp, std::span<double> r) const {
    r[0] = yp[0] - 1.0;
    return 0;
  }
  bool provides_jacobian() const { return true; }
  int jacobian(double, double cj, std::span<const double>, std::span<const double>,
               std::span<double> j) const {
    j[0] = cj;
    return 0;
  }
  std::size_t indicator_count() const { return 1; }
  std::string indicator_name(std::size_t) const { return "never"; }
  int indicators(double, std::span<const double>, std::span<const double>, std::span<double> g) const {
    g[0] = 1.0;
    return 0;
  }
  Update initial_state(double t, std::span<double> y, std::span<double> yp) {
    y[0] = t, yp[0] = 1.0;
    mode_ = 1;
    return {true, true, Flip{t, "start", 0, 1}};
  }
  Update begin_segment(double t, std::span<double>, std::span<double>) {
    const int from = mode_;
    mode_ = 1 - mode_;
    return {true, true, Flip{t, "sample", from, mode_}};
  }
  Update handle_event(double, std::span<double>, std::span<double>, std::span<const int>) { return {}; }
  double next_breakpoint(double) const { return std::numeric_limits<double>::infinity(); }
  int discrete_state() const { return mode_; }

 private:
  int mode_ = 0;
};

}  // namespace

TEST(HybridDriverEventLog, AChangeUndoneAtTheSameInstantRemovesBothRows) {
  Flipper flipper;
  DaeAdapter<Flipper> view(flipper);
  IdaIntegrator ida(view, {.relative_tolerance = 1e-8, .absolute_tolerances = {1e-10}});
  std::vector<std::pair<double, int>> after_rows;  // (t, mode) of every after_event row
  const HybridResult<Flip> r = run_hybrid(
      flipper, ida, {.t_start = 0.0, .t_end = 2.5, .output_interval = 0.5, .sample_period = 1.0},
      [&](double t, std::span<const double>, std::span<const double>, int mode, RowKind kind) {
        if (kind == RowKind::after_event) after_rows.emplace_back(t, mode);
      },
      [](double, std::span<const double>) {});
  ASSERT_TRUE(r.completed) << r.message;
  // start (0 → 1) and the sample at t = 0 (1 → 0) cancel; t = 1: 0 → 1, t = 2: 1 → 0.
  ASSERT_EQ(r.events.size(), 2u);
  EXPECT_EQ(r.events[0].t, 1.0);
  EXPECT_EQ(r.events[0].from, 0);
  EXPECT_EQ(r.events[0].to, 1);
  EXPECT_EQ(r.events[1].t, 2.0);
  EXPECT_EQ(r.events[1].from, 1);
  EXPECT_EQ(r.events[1].to, 0);
  EXPECT_EQ(r.statistics.events, 2);  // the start and the first sample are not counted
  const std::vector<std::pair<double, int>> expected{{1.0, 1}, {2.0, 0}};
  EXPECT_EQ(after_rows, expected);
}
