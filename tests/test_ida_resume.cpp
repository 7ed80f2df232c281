// IDA across segment starts where only the input changed (issue 13 §2,
// ida_integrator.h "resume"): the history repair must give the closed-form
// solution of a piecewise-constant input, restart where it must, and on the
// 80° closed-loop step agree with a tight reference sample for sample.
#include <gtest/gtest.h>
#include <sundials/sundials_config.h>

#include <cmath>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "solver/hybrid_driver.h"
#include "solver/ida_integrator.h"
#include "validation/solver_study.h"
#include "simulation/embedded_data.h"

using namespace smasim;

namespace {

/// x' = −x + u_k on [kL, (k+1)L), u_k = sin(3k) + 2 (a new value at every
/// sample, the discrete state never changes), with an algebraic z = 2x:
/// x((k + s)L) = u_k + (x_k − u_k) e^{−sL} in closed form.
class HeldInputLag {
 public:
  struct Update {
    bool discrete_changed = false;
    bool mode_changed = false;
  };
  static constexpr double kPeriod = 0.05;
  static double input(int k) { return std::sin(3.0 * k) + 2.0; }

  std::size_t size() const { return 2; }
  void differential_ids(std::span<double> ids) const { ids[0] = 1.0, ids[1] = 0.0; }
  int residual(double, std::span<const double> y, std::span<const double> yp, std::span<double> r) const {
    r[0] = yp[0] + y[0] - u_;
    r[1] = y[1] - 2.0 * y[0];
    return 0;
  }
  bool provides_jacobian() const { return true; }
  int jacobian(double, double cj, std::span<const double>, std::span<const double>, std::span<double> j) const {
    j[0] = cj + 1.0, j[1] = -2.0;  // column 0: d/dx
    j[2] = 0.0, j[3] = 1.0;        // column 1: d/dz
    return 0;
  }
  std::size_t indicator_count() const { return 0; }
  std::string indicator_name(std::size_t) const { return {}; }
  int indicators(double, std::span<const double>, std::span<const double>, std::span<double>) const { return 0; }
  void initial_state(double, std::span<double> y, std::span<double> yp) {
    u_ = input(0);
    y[0] = 0.0, y[1] = 0.0;
    yp[0] = u_, yp[1] = 2.0 * u_;
  }
  /// The sample hook's command: u_k from the next segment on.
  void hold(double t) { held_ = input(static_cast<int>(std::lround(t / kPeriod))); }
  Update begin_segment(double, std::span<double> y, std::span<double> yp) {
    u_ = held_;
    yp[0] = u_ - y[0];
    yp[1] = 2.0 * yp[0];
    return {};
  }
  Update handle_event(double, std::span<double>, std::span<double>, std::span<const int>) { return {}; }
  /// The reduced ODE (x' = u - x, z = 2x): what the second-order repair uses.
  int complete_state(double, std::span<double> y, std::span<double> yp) const {
    y[1] = 2.0 * y[0];
    yp[0] = u_ - y[0];
    yp[1] = 2.0 * yp[0];
    return 0;
  }
  double next_breakpoint(double) const { return std::numeric_limits<double>::infinity(); }
  int discrete_state() const { return 0; }

 private:
  double u_ = 0.0, held_ = 0.0;
};

double exact_lag(double t) {
  double x = 0.0;
  int k = 0;
  for (; (k + 1) * HeldInputLag::kPeriod <= t + 1e-12; ++k)
    x = HeldInputLag::input(k) + (x - HeldInputLag::input(k)) * std::exp(-HeldInputLag::kPeriod);
  const double s = t - k * HeldInputLag::kPeriod;
  return HeldInputLag::input(k) + (x - HeldInputLag::input(k)) * std::exp(-s);
}

}  // namespace

/// IDA without resume: the driver re-initialises it at every segment start
/// (what it did before issue 13).
class RestartingIda {
 public:
  RestartingIda(const solver::DaeView& view, const solver::IdaOptions& o) : ida_(view, o) {}
  void reinitialize(double t, std::span<const double> y, std::span<const double> yp) { ida_.reinitialize(t, y, yp); }
  solver::StepResult advance(double t_out, double t_stop) { return ida_.advance(t_out, t_stop); }
  std::span<const double> y() const { return ida_.y(); }
  std::span<const double> yp() const { return ida_.yp(); }
  solver::IntegratorStatistics statistics() const { return ida_.statistics(); }

 private:
  solver::IdaIntegrator ida_;
};
static_assert(solver::Resumable<solver::IdaIntegrator> && !solver::Resumable<RestartingIda>);

struct LagRun {
  solver::DriverResult driver;
  double max_error = 0.0, max_constraint = 0.0;
  std::size_t rows = 0;
};

template <class I>
LagRun run_lag() {
  HeldInputLag system;
  const solver::DaeAdapter<HeldInputLag> view(system);
  I ida(view, {.relative_tolerance = 1e-10, .absolute_tolerances = {1e-12}});
  LagRun run;
  run.driver = solver::run_hybrid(
      system, ida, {.t_start = 0.0, .t_end = 5.0, .output_interval = 0.01, .sample_period = HeldInputLag::kPeriod},
      [&](double t, std::span<const double> y, std::span<const double>, int, solver::RowKind) {
        run.max_error = std::max(run.max_error, std::abs(y[0] - exact_lag(t)));
        run.max_constraint = std::max(run.max_constraint, std::abs(y[1] - 2.0 * y[0]));
        ++run.rows;
      },
      [&](double t, std::span<const double>) { system.hold(t); });
  return run;
}

TEST(IdaResume, PiecewiseConstantInputFollowsTheClosedFormWithFewerStepsThanRestarts) {
  const LagRun resumed = run_lag<solver::IdaIntegrator>();
  const LagRun restarted = run_lag<RestartingIda>();
  ASSERT_TRUE(resumed.driver.completed) << resumed.driver.message;
  ASSERT_TRUE(restarted.driver.completed) << restarted.driver.message;
  EXPECT_EQ(resumed.rows, restarted.rows);
  EXPECT_GE(resumed.rows, 500u);
  // 99 input changes: the restarting run re-initialises at each, the
  // resumed one at none (its history is repaired instead).
  EXPECT_EQ(restarted.driver.statistics.reinitializations, 99);
  EXPECT_EQ(resumed.driver.statistics.reinitializations, 0);
  // Both hold the closed form to the tolerance's scale (rtol 1e-10 on x ~ 2).
  EXPECT_LT(restarted.max_error, 1e-8);
  EXPECT_LT(resumed.max_error, 1e-8);
  EXPECT_LT(resumed.max_constraint, 1e-9);
  // The repair saves steps: a restart climbs from order 1 and IDA's tiny
  // first step at every breakpoint.
  EXPECT_LT(resumed.driver.statistics.steps, restarted.driver.statistics.steps * 3 / 4)
      << resumed.driver.statistics.steps << " vs " << restarted.driver.statistics.steps;
}

TEST(IdaResume, ClosedLoopStepAgreesWithATightReferenceSampleForSample) {
  // The 80° TDC step (data/scenarios/step_tdc.toml) over its transient and
  // into the settled loop, at the tolerance that reaches 1e-6°.
  validation::StudyCase c{.label = "step_tdc/modified",
                          .scenario = simulation::embedded_scenario("step_tdc"),
                          .variant = models::KineticsVariant::modified};
  c.scenario.t_end_s = 8.0;
  const simulation::ClosedLoopResult reference =
      validation::run_case(validation::reference_scenario(c, 1e-12, 1e-14), c.variant);
  ASSERT_TRUE(reference.trajectory.driver.completed) << reference.trajectory.driver.message;
  // An independent reference: dopri5 (no history, restarts for free).
  simulation::Scenario dopri = c.scenario;
  dopri.solver = validation::sweep_settings(c.scenario, "dopri5", 1e-10);
  const simulation::ClosedLoopResult explicit_reference = validation::run_case(dopri, c.variant);
  simulation::Scenario s = c.scenario;
  s.solver = validation::sweep_settings(c.scenario, "ida", 1e-9);
  const simulation::ClosedLoopResult run = validation::run_case(s, c.variant);
  ASSERT_TRUE(run.trajectory.driver.completed) << run.trajectory.driver.message;
  for (const simulation::ClosedLoopResult* ref : {&reference, &explicit_reference}) {
    const validation::RunComparison cmp = validation::compare_runs(run, *ref, c.scenario.parameters);
    EXPECT_LE(cmp.max_angle_error_deg, 1e-6);
    EXPECT_EQ(cmp.command_differences, 0);
    EXPECT_TRUE(cmp.same_events);
    EXPECT_EQ(cmp.samples_compared, 160u);
  }
  // Restarts only where the process changed (and at roots), not at the
  // 160 samples.
  const auto& st = run.trajectory.driver.statistics;
  EXPECT_LE(st.reinitializations, st.root_stops + st.events + 1);
  EXPECT_LT(st.reinitializations, 40);
}

TEST(IdaResume, ThirdOrderRepairSavesStepsOnTheClosedLoopAtEqualAccuracy) {
#if !(SUNDIALS_VERSION_MAJOR == 6 && SUNDIALS_VERSION_MINOR == 4)
  GTEST_SKIP() << "IDA's history repair is compiled for SUNDIALS 6.4 only (solver/ida_integrator.h)";
#endif
  // The 80° TDC step over 8 s (160 samples, a command change at nearly
  // every one) at rtol 1e-8: the history repaired to third order, against
  // dopri5 at 1e-10 (no history at all). Measured: 2527 steps and 107
  // error-test failures with the cubic correction, 3283 and 222 with the
  // quadratic one it replaced (one-sided y'' at √ε max(1 s, |t|)); the
  // bound sits between, so a repair that loses its third-order term, or
  // whose differences fall into the completion's noise, fails here.
  validation::StudyCase c{.label = "step_tdc/modified",
                          .scenario = simulation::embedded_scenario("step_tdc"),
                          .variant = models::KineticsVariant::modified};
  c.scenario.t_end_s = 8.0;
  simulation::Scenario dopri = c.scenario;
  dopri.solver = validation::sweep_settings(c.scenario, "dopri5", 1e-10);
  const simulation::ClosedLoopResult reference = validation::run_case(dopri, c.variant);
  ASSERT_TRUE(reference.trajectory.driver.completed) << reference.trajectory.driver.message;
  simulation::Scenario s = c.scenario;
  s.solver = validation::sweep_settings(c.scenario, "ida", 1e-8);
  const simulation::ClosedLoopResult run = validation::run_case(s, c.variant);
  ASSERT_TRUE(run.trajectory.driver.completed) << run.trajectory.driver.message;
  const validation::RunComparison cmp = validation::compare_runs(run, reference, c.scenario.parameters);
  EXPECT_LE(cmp.max_angle_error_deg, 1e-6);
  EXPECT_EQ(cmp.command_differences, 0);
  EXPECT_TRUE(cmp.same_events);
  const auto& st = run.trajectory.driver.statistics;
  EXPECT_LT(st.steps, 2900) << "rejected " << st.rejected_steps;
  EXPECT_LT(st.rejected_steps, 170);
  EXPECT_LE(st.reinitializations, st.root_stops + st.events + 1);
}

TEST(IdaResume, StiffPlantClosedLoopAgreesWithCvodeSampleForSample) {
  // The stiff plant (data/params/stiff.toml, λ ≈ −5000 s⁻¹ in the
  // mechanics) under the same 80° TDC step: the resumed IDA against CVODE's
  // BDF, which restarts at every sample and shares none of IDA's history
  // repair, so that an error in the repair cannot hide in its own reference.
  validation::StudyCase c{.label = "step_tdc_stiff/modified",
                          .scenario = simulation::embedded_scenario("step_tdc"),
                          .variant = models::KineticsVariant::modified};
  for (const validation::StudyCase& s : validation::solver_study_cases())
    if (s.label == "major_loop_stiff/modified") {
      c.scenario.parameters = s.scenario.parameters;
      c.scenario.parameters_text = s.scenario.parameters_text;
      c.scenario.parameters_source = s.scenario.parameters_source;
    }
  ASSERT_NE(c.scenario.parameters_source.find("stiff.toml"), std::string::npos);
  c.scenario.t_end_s = 4.0;
  simulation::Scenario bdf = c.scenario;
  bdf.solver = validation::sweep_settings(c.scenario, "cvode", 1e-11);
  const simulation::ClosedLoopResult reference = validation::run_case(bdf, c.variant);
  ASSERT_TRUE(reference.trajectory.driver.completed) << reference.trajectory.driver.message;
  simulation::Scenario s = c.scenario;
  s.solver = validation::sweep_settings(c.scenario, "ida", 1e-9);
  const simulation::ClosedLoopResult run = validation::run_case(s, c.variant);
  ASSERT_TRUE(run.trajectory.driver.completed) << run.trajectory.driver.message;
  const validation::RunComparison cmp = validation::compare_runs(run, reference, c.scenario.parameters);
  EXPECT_LE(cmp.max_angle_error_deg, 1e-6) << "reinitializations " << run.trajectory.driver.statistics.reinitializations;
  EXPECT_EQ(cmp.command_differences, 0);
  EXPECT_TRUE(cmp.same_events);
  EXPECT_EQ(cmp.samples_compared, 80u);
  const auto& st = run.trajectory.driver.statistics;
  EXPECT_LE(st.reinitializations, st.root_stops + st.events + 1);
}
