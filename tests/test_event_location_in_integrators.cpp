// Every integrator locates events through solver/event_location.h, and so
// every one finds a pair of sign changes of one indicator inside one of its
// steps. The system, in closed form:
//   x' = 1, x(0) = 0 (x = t; every method integrates it exactly, so the
//   adaptive ones take steps that grow to max_step: IDA and CVODE double
//   theirs, dopri5 multiplies by up to 5, rosenbrock4 by up to 6);
//   g0 = (x − 1.5123)² − 1e-6: negative only on (1.5113, 1.5133), 2 ms inside a
//        step of about 0.5 s (IDA, CVODE, dopri5), 2 s (rosenbrock4) or 50 ms (rk4);
//   g1 = t − 2.25: an ordinary crossing, for reference.
// With the check `off`, each integrator looks at its step ends only (what
// IDA's and CVODE's own root finders did before, and what they still would
// do): the pair is missed, which proves that one step holds it; with
// `locate` both crossings are found at their closed-form times.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "solver/arkode_integrator.h"
#include "solver/cvode_integrator.h"
#include "solver/hybrid_driver.h"
#include "solver/hybrid_system.h"
#include "solver/ida_integrator.h"
#include "solver/odeint_integrators.h"
#include "solver/rosenbrock4_integrator.h"

using namespace smasim::solver;

namespace {

constexpr double kCentre = 1.5123, kHalfWidth = 1e-3, kLate = 2.25, kEnd = 3.0;

class NarrowBandOnALine {
 public:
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
    r[0] = yp[0] - 1.0;
    return 0;
  }
  bool provides_jacobian() const { return true; }
  int jacobian(double, double cj, std::span<const double>, std::span<const double>,
               std::span<double> jac) const {
    jac[0] = cj;
    return 0;
  }
  int complete_state(double, std::span<double>, std::span<double> yp) const {
    yp[0] = 1.0;
    return 0;
  }
  std::size_t indicator_count() const { return 2; }
  std::string indicator_name(std::size_t i) const { return i == 0 ? "band" : "late"; }
  int indicators(double t, std::span<const double> y, std::span<const double>, std::span<double> g) const {
    g[0] = (y[0] - kCentre) * (y[0] - kCentre) - kHalfWidth * kHalfWidth;
    g[1] = t - kLate;
    return 0;
  }
  void initial_state(double, std::span<double> y, std::span<double> yp) {
    y[0] = 0.0;
    yp[0] = 1.0;
  }
  Update begin_segment(double, std::span<double>, std::span<double>) { return {false, false}; }
  Update handle_event(double t, std::span<double>, std::span<double>, std::span<const int> dir) {
    roots_.push_back({t, std::vector<int>(dir.begin(), dir.end())});
    return {false, false};
  }
  double next_breakpoint(double) const { return std::numeric_limits<double>::infinity(); }
  int discrete_state() const { return 0; }
  const std::vector<Root>& roots() const { return roots_; }

 private:
  std::vector<Root> roots_;
};

template <class Integrator, class Options>
std::vector<NarrowBandOnALine::Root> roots_of(const Options& options, DriverResult& result) {
  NarrowBandOnALine system;
  DaeAdapter<NarrowBandOnALine> view(system);
  Integrator integrator(view, options);
  // One output interval: nothing but the events interrupts the steps.
  result = run_hybrid(system, integrator, {.t_start = 0.0, .t_end = kEnd, .output_interval = kEnd},
                      [](double, std::span<const double>, std::span<const double>, int, RowKind) {});
  return system.roots();
}

/// Both band crossings at their closed-form times, then the late one.
void expect_pair_found(const std::vector<NarrowBandOnALine::Root>& roots, const DriverResult& result,
                       double tolerance) {
  ASSERT_TRUE(result.completed) << result.message;
  ASSERT_EQ(roots.size(), 3u);
  EXPECT_NEAR(roots[0].t, kCentre - kHalfWidth, tolerance);
  EXPECT_GE(roots[0].t, kCentre - kHalfWidth - 1e-12);  // the far end: already inside
  EXPECT_EQ(roots[0].directions, (std::vector<int>{-1, 0}));
  EXPECT_NEAR(roots[1].t, kCentre + kHalfWidth, tolerance);
  EXPECT_EQ(roots[1].directions, (std::vector<int>{1, 0}));
  EXPECT_NEAR(roots[2].t, kLate, tolerance);
  EXPECT_EQ(roots[2].directions, (std::vector<int>{0, 1}));
  EXPECT_EQ(result.statistics.double_crossings, 1);
}

/// The check off: the pair inside one step is missed, the late one found.
void expect_pair_missed(const std::vector<NarrowBandOnALine::Root>& roots, const DriverResult& result,
                        double tolerance) {
  ASSERT_TRUE(result.completed) << result.message;
  ASSERT_EQ(roots.size(), 1u);
  EXPECT_NEAR(roots[0].t, kLate, tolerance);
  EXPECT_EQ(result.statistics.double_crossings, 0);
}

}  // namespace

TEST(EventLocationInIntegrators, IdaFindsAPairInsideOneStep) {
  DriverResult off, on;
  expect_pair_missed(roots_of<IdaIntegrator>(
                         IdaOptions{.max_step = 1.0, .double_crossings = DoubleCrossingCheck::off}, off),
                     off, 1e-9);
  expect_pair_found(roots_of<IdaIntegrator>(IdaOptions{.max_step = 1.0}, on), on, 1e-9);
}

TEST(EventLocationInIntegrators, CvodeFindsAPairInsideOneStep) {
  DriverResult off, on;
  expect_pair_missed(
      roots_of<CvodeIntegrator>(CvodeOptions{.max_step = 1.0, .double_crossings = DoubleCrossingCheck::off}, off),
      off, 1e-9);
  expect_pair_found(roots_of<CvodeIntegrator>(CvodeOptions{.max_step = 1.0}, on), on, 1e-9);
}

// ARKODE locates through the same search as CVODE (arkode_integrator.h):
// its own root finder (ARKStepRootInit) would miss the pair, as `off` does.
TEST(EventLocationInIntegrators, ArkodeFindsAPairInsideOneStep) {
  for (const ArkodeMethod method : {ArkodeMethod::dirk, ArkodeMethod::erk}) {
    SCOPED_TRACE(std::string(to_string(method)));
    DriverResult off, on;
    expect_pair_missed(roots_of<ArkodeIntegrator>(ArkodeOptions{.method = method, .max_step = 1.0,
                                                                .double_crossings = DoubleCrossingCheck::off},
                                                  off),
                       off, 1e-9);
    expect_pair_found(roots_of<ArkodeIntegrator>(ArkodeOptions{.method = method, .max_step = 1.0}, on), on, 1e-9);
  }
}

TEST(EventLocationInIntegrators, Dopri5FindsAPairInsideOneStep) {
  DriverResult off, on;
  expect_pair_missed(
      roots_of<Dopri5Integrator>(Dopri5Options{.double_crossings = DoubleCrossingCheck::off}, off), off, 1e-9);
  expect_pair_found(roots_of<Dopri5Integrator>(Dopri5Options{}, on), on, 1e-9);
}

TEST(EventLocationInIntegrators, Rosenbrock4FindsAPairInsideOneStep) {
  DriverResult off, on;
  expect_pair_missed(
      roots_of<Rosenbrock4Integrator>(Rosenbrock4Options{.double_crossings = DoubleCrossingCheck::off}, off), off,
      1e-9);
  expect_pair_found(roots_of<Rosenbrock4Integrator>(Rosenbrock4Options{}, on), on, 1e-9);
}

TEST(EventLocationInIntegrators, Rk4FindsAPairInsideOneStepWhenAskedAndWarnsByDefault) {
  DriverResult off, warn, on;
  expect_pair_missed(roots_of<Rk4Integrator>(Rk4Options{.double_crossings = DoubleCrossingCheck::off}, off),
                     off, 1e-9);
  // The paper's method (rk4's default): missed, but said.
  const auto warned = roots_of<Rk4Integrator>(Rk4Options{}, warn);
  ASSERT_EQ(warned.size(), 1u);
  EXPECT_EQ(warn.statistics.double_crossings, 1);
  ASSERT_FALSE(warn.warnings.empty());
  EXPECT_NE(warn.warnings[0].find("indicator band changed sign and back"), std::string::npos) << warn.warnings[0];
  expect_pair_found(roots_of<Rk4Integrator>(Rk4Options{.double_crossings = DoubleCrossingCheck::locate}, on),
                    on, 1e-9);
}
