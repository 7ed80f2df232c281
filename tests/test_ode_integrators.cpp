// The ODE integrators (cvode, rk4, dopri5) on the reduced ODE, through the
// same hybrid driver as IDA:
//  - a bouncing ball (tests/bouncing_ball.h): bounce times against the
//    closed form, Zeno stopped by the chattering guard, NaN in the
//    right-hand side or an indicator and too much work returned as failures;
//  - rk4's fourth order on event-free problems (a harmonic oscillator in
//    closed form, and the SMA plant in its linear range against IDA);
//  - the SMA plant (MODEL.md §6): the major loop and the actuator minor
//    loops of both Liang variants, where cvode and dopri5 must produce
//    IDA's process-change sequence at IDA's times, and rk4's event-time and
//    angle errors must fall with h.
// The measured numbers are printed (they are the work–precision study's
// first rows).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "models/wire_actuator.h"
#include "solver/cvode_integrator.h"
#include "solver/hybrid_driver.h"
#include "solver/ida_integrator.h"
#include "solver/odeint_integrators.h"
#include "tests/bouncing_ball.h"

using namespace smasim;
using solver::ChatteringGuard;
using solver::CvodeIntegrator;
using solver::CvodeOptions;
using solver::DaeAdapter;
using solver::Dopri5Integrator;
using solver::Dopri5Options;
using solver::DriverResult;
using solver::IdaIntegrator;
using solver::IdaOptions;
using solver::Rk4Integrator;
using solver::Rk4Options;
using solver::RowKind;
using test::BouncingBall;

namespace {

// ---------------------------------------------------------------------------
// The bouncing ball

struct BallRun {
  std::vector<double> bounce_times;
  DriverResult result;
};

template <class Integrator, class Options>
BallRun run_ball(BouncingBall& ball, double t_end, const Options& options,
                 ChatteringGuard guard = {}) {
  DaeAdapter<BouncingBall> view(ball);
  Integrator integrator(view, options);
  BallRun run;
  run.result = solver::run_hybrid(
      ball, integrator, {.t_start = 0.0, .t_end = t_end, .output_interval = 0.1, .chattering = guard},
      [&](double t, std::span<const double>, std::span<const double>, int, RowKind kind) {
        if (kind == RowKind::after_event) run.bounce_times.push_back(t);
      });
  return run;
}

template <class Integrator, class Options>
void expect_closed_form_bounces(const Options& options, double tolerance) {
  BouncingBall ball(0.8);
  const BallRun run = run_ball<Integrator>(ball, 3.0, options);
  ASSERT_TRUE(run.result.completed) << run.result.message;
  ASSERT_GE(run.bounce_times.size(), 4u);
  double worst = 0.0;
  for (std::size_t k = 0; k < run.bounce_times.size(); ++k) {
    const double expected = ball.bounce_time(static_cast<int>(k) + 1);
    EXPECT_NEAR(run.bounce_times[k], expected, tolerance * (1 + expected)) << "bounce " << k + 1;
    worst = std::max(worst, std::abs(run.bounce_times[k] - expected));
  }
  const auto& s = run.result.statistics;
  std::printf("  %-6s %zu bounces, max |t - t_exact| = %.2e s; steps %ld, rejected %ld, rhs %ld, "
              "indicator %ld, root stops %ld\n",
              Integrator::name(), run.bounce_times.size(), worst, s.steps, s.rejected_steps,
              s.residual_evaluations, s.indicator_evaluations, s.root_stops);
  EXPECT_EQ(s.events, static_cast<long>(run.bounce_times.size()));
  // Re-initialised after every root stop (a bounce, or the ball leaving h = 0
  // upwards: a root without a discrete change).
  EXPECT_EQ(s.reinitializations, s.root_stops);
  EXPECT_LE(s.root_stops, 2 * static_cast<long>(run.bounce_times.size()));
  EXPECT_GE(s.root_stops, static_cast<long>(run.bounce_times.size()));
  EXPECT_GT(s.steps, 0);
  EXPECT_GT(s.residual_evaluations, s.steps);
  EXPECT_GT(s.indicator_evaluations, 0);
}

template <class Integrator, class Options>
void expect_zeno_stopped(const Options& options) {
  // The bounces accumulate at t* ≈ 4.07 s for e = 0.6.
  BouncingBall ball(0.6);
  const BallRun run = run_ball<Integrator>(ball, 10.0, options, {.max_events = 10, .window_s = 1e-2});
  ASSERT_FALSE(run.result.completed) << Integrator::name() << " ran through the Zeno point";
  EXPECT_NE(run.result.message.find("chattering"), std::string::npos) << run.result.message;
  EXPECT_NE(run.result.message.find("height"), std::string::npos) << run.result.message;
  EXPECT_LT(run.result.t_reached, ball.zeno_time() + 1e-6);
  EXPECT_GT(run.result.t_reached, ball.zeno_time() - 0.1);
  std::printf("  %-6s stopped at t = %.9f s (t* = %.9f s) after %zu bounces\n", Integrator::name(),
              run.result.t_reached, ball.zeno_time(), run.bounce_times.size());
}

template <class Integrator, class Options>
void expect_failure(BouncingBall& ball, const Options& options, double t_expected, double t_latest,
                    const std::vector<std::string>& fragments) {
  const BallRun run = run_ball<Integrator>(ball, 1.0, options);
  ASSERT_FALSE(run.result.completed) << Integrator::name();
  // Where it stops depends on where the integrator next evaluates: not
  // before the failure, and not past the end.
  if (t_expected >= 0) {
    EXPECT_GE(run.result.t_reached, t_expected - 2e-2) << run.result.message;
    EXPECT_LE(run.result.t_reached, t_latest) << run.result.message;
  }
  for (const std::string& f : fragments)
    EXPECT_NE(run.result.message.find(f), std::string::npos) << "wanted \"" << f << "\" in: "
                                                             << run.result.message;
  EXPECT_NE(run.result.message.find("y = ["), std::string::npos) << run.result.message;
}

// ---------------------------------------------------------------------------
// An event-free problem in closed form: x'' = −x with x(0) = 1, x' = 0, as a
// DAE y = (x, v, a), a = −x algebraic; no indicators.

class Oscillator {
 public:
  struct Update {
    bool discrete_changed;
    bool mode_changed;
  };
  std::size_t size() const { return 3; }
  void differential_ids(std::span<double> ids) const { ids[0] = ids[1] = 1, ids[2] = 0; }
  int residual(double, std::span<const double> y, std::span<const double> yp,
               std::span<double> r) const {
    r[0] = yp[0] - y[1];
    r[1] = yp[1] - y[2];
    r[2] = y[2] + y[0];
    return 0;
  }
  bool provides_jacobian() const { return false; }
  int jacobian(double, double, std::span<const double>, std::span<const double>,
               std::span<double>) const {
    return -1;
  }
  int complete_state(double, std::span<double> y, std::span<double> yp) const {
    y[2] = -y[0];
    yp[0] = y[1], yp[1] = y[2], yp[2] = -y[1];
    return 0;
  }
  std::size_t indicator_count() const { return 0; }
  std::string indicator_name(std::size_t) const { return ""; }
  int indicators(double, std::span<const double>, std::span<const double>, std::span<double>) const {
    return 0;
  }
  void initial_state(double, std::span<double> y, std::span<double> yp) {
    y[0] = 1.0, y[1] = 0.0, y[2] = -1.0;
    yp[0] = 0.0, yp[1] = -1.0, yp[2] = 0.0;
  }
  Update begin_segment(double, std::span<double>, std::span<double>) { return {false, false}; }
  Update handle_event(double, std::span<double>, std::span<double>, std::span<const int>) {
    return {false, false};
  }
  double next_breakpoint(double) const { return std::numeric_limits<double>::infinity(); }
  int discrete_state() const { return 0; }
};

// ---------------------------------------------------------------------------
// The SMA plant

struct OutputRow {
  double t, theta;
};

struct PlantRun {
  DriverResult result;
  std::vector<models::ProcessChange> changes;
  std::vector<OutputRow> rows;  ///< output rows only
};

enum class Scenario { major_loop, minor_actuator };

models::ActuatorDae make_system(const models::WireActuator& plant, Scenario scenario) {
  if (scenario == Scenario::major_loop)
    return models::ActuatorDae(plant, models::ThermalDrive::voltage,
                               models::InputProfile({0, 100, 200}, {0, 4, 0}, models::Interpolation::linear));
  return models::ActuatorDae(
      plant, models::ThermalDrive::prescribed_temperature,
      models::InputProfile({0, 10, 20, 30, 40, 50, 60, 70}, {20, 52, 51, 60, 35, 36, 10, 20},
                           models::Interpolation::linear));
}

double t_end(Scenario s) { return s == Scenario::major_loop ? 200.0 : 70.0; }
double output_interval(Scenario s) { return s == Scenario::major_loop ? 0.1 : 0.05; }
const char* label(Scenario s) { return s == Scenario::major_loop ? "major loop" : "minor loops"; }

template <class Integrator, class Options>
PlantRun run_plant(Scenario scenario, models::KineticsVariant variant, const Options& options) {
  const models::WireActuator plant(models::PlantParameters{}, variant);
  models::ActuatorDae system = make_system(plant, scenario);
  solver::HybridContext<models::ActuatorDae> context;
  DaeAdapter<models::ActuatorDae> view(system, context);
  Integrator integrator(view, options);
  PlantRun run;
  auto r = solver::run_hybrid(
      system, context, integrator,
      {.t_start = 0.0,
       .t_end = t_end(scenario),
       .output_interval = output_interval(scenario),
       .chattering = {}},
      [&](double t, std::span<const double> y, std::span<const double>, const models::KineticsState&,
          RowKind kind) {
        if (kind == RowKind::output) run.rows.push_back({t, y[models::actuator_index::theta]});
      });
  run.result = r;
  run.changes = std::move(r.events);
  return run;
}

bool same_sequence(const PlantRun& a, const PlantRun& b) {
  if (a.changes.size() != b.changes.size()) return false;
  for (std::size_t i = 0; i < a.changes.size(); ++i)
    if (a.changes[i].from != b.changes[i].from || a.changes[i].to != b.changes[i].to ||
        a.changes[i].cause != b.changes[i].cause)
      return false;
  return true;
}

std::string sequence(const PlantRun& r) {
  std::string s;
  for (const auto& c : r.changes)
    s += std::string(models::to_string(c.from)) + ">" + std::string(models::to_string(c.to)) + " (" +
         c.cause + ") ";
  return s;
}

/// Largest |t − t_ref| over the process changes (same sequence required).
double event_time_error(const PlantRun& run, const PlantRun& reference) {
  double worst = 0.0;
  for (std::size_t i = 0; i < run.changes.size(); ++i)
    worst = std::max(worst, std::abs(run.changes[i].t - reference.changes[i].t));
  return worst;
}

/// Largest |θ − θ_ref| over the output rows, in degrees.
double max_theta_error_deg(const PlantRun& run, const PlantRun& reference) {
  EXPECT_EQ(run.rows.size(), reference.rows.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < std::min(run.rows.size(), reference.rows.size()); ++i) {
    EXPECT_NEAR(run.rows[i].t, reference.rows[i].t, 1e-9);
    worst = std::max(worst, std::abs(run.rows[i].theta - reference.rows[i].theta));
  }
  return worst * 180.0 / std::numbers::pi;
}

void print_work(const char* name, const PlantRun& run) {
  const auto& s = run.result.statistics;
  std::printf("      %-14s steps %7ld  rejected %5ld  rhs %8ld  jac %5ld  newton %7ld  g %8ld  "
              "roots %4ld  reinit %4ld  %.3f s\n",
              name, s.steps, s.rejected_steps, s.residual_evaluations, s.jacobian_evaluations,
              s.nonlinear_iterations, s.indicator_evaluations, s.root_stops, s.reinitializations,
              s.wall_time_s);
}

void compare_on_plant(Scenario scenario, models::KineticsVariant variant) {
  std::printf("  %s, %s:\n", label(scenario), std::string(models::to_string(variant)).c_str());
  const PlantRun ida = run_plant<IdaIntegrator>(
      scenario, variant, IdaOptions{.relative_tolerance = 1e-10, .absolute_tolerances = {1e-12}});
  ASSERT_TRUE(ida.result.completed) << ida.result.message;
  ASSERT_FALSE(ida.changes.empty());
  std::printf("    reference ida rtol 1e-10: %zu process changes: %s\n", ida.changes.size(),
              sequence(ida).c_str());
  print_work("ida 1e-10", ida);

  const PlantRun cvode = run_plant<CvodeIntegrator>(
      scenario, variant, CvodeOptions{.relative_tolerance = 1e-8, .absolute_tolerances = {1e-10}});
  const PlantRun dopri5 = run_plant<Dopri5Integrator>(
      scenario, variant, Dopri5Options{.relative_tolerance = 1e-8, .absolute_tolerance = 1e-10});
  for (const auto& [name, run] : {std::pair<const char*, const PlantRun&>{"cvode 1e-8", cvode},
                                  std::pair<const char*, const PlantRun&>{"dopri5 1e-8", dopri5}}) {
    ASSERT_TRUE(run.result.completed) << name << ": " << run.result.message;
    ASSERT_TRUE(same_sequence(run, ida)) << name << ": " << sequence(run) << "\n  ida: " << sequence(ida);
    const double dt = event_time_error(run, ida), dtheta = max_theta_error_deg(run, ida);
    std::printf("    %-12s same sequence, max event-time error %.2e s, max theta error %.2e deg\n", name,
                dt, dtheta);
    print_work(name, run);
    EXPECT_LT(dt, 1e-6) << name;
  }

  // rk4: errors must fall with h (the sequence must be IDA's to compare times).
  double previous_dt = std::numeric_limits<double>::infinity();
  double previous_theta = std::numeric_limits<double>::infinity();
  for (const double h : {0.05, 0.01, 0.002}) {
    const PlantRun rk4 = run_plant<Rk4Integrator>(scenario, variant, Rk4Options{.step = h});
    char name[32];
    std::snprintf(name, sizeof name, "rk4 h=%g", h);
    ASSERT_TRUE(rk4.result.completed) << name << ": " << rk4.result.message;
    const double dtheta = max_theta_error_deg(rk4, ida);
    if (same_sequence(rk4, ida)) {
      const double dt = event_time_error(rk4, ida);
      std::printf("    %-12s same sequence, max event-time error %.2e s, max theta error %.2e deg\n",
                  name, dt, dtheta);
      EXPECT_LT(dt, previous_dt) << name;
      previous_dt = dt;
    } else {
      std::printf("    %-12s DIFFERENT sequence (%zu changes: %s), max theta error %.2e deg\n", name,
                  rk4.changes.size(), sequence(rk4).c_str(), dtheta);
      EXPECT_GT(h, 0.01) << "rk4 at h = " << h << " must reproduce IDA's process changes";
    }
    print_work(name, rk4);
    EXPECT_LT(dtheta, previous_theta) << name;
    previous_theta = dtheta;
  }
}

}  // namespace

// ---------------------------------------------------------------------------

TEST(OdeIntegrators, BounceTimesMatchTheClosedForm) {
  expect_closed_form_bounces<CvodeIntegrator>(
      CvodeOptions{.relative_tolerance = 1e-10, .absolute_tolerances = {1e-12}}, 1e-7);
  expect_closed_form_bounces<Dopri5Integrator>(
      Dopri5Options{.relative_tolerance = 1e-10, .absolute_tolerance = 1e-12}, 1e-7);
  // RK4 is exact on the parabola; bisection locates the root to 1e-10 s.
  expect_closed_form_bounces<Rk4Integrator>(Rk4Options{.step = 1e-3}, 1e-8);
}

TEST(OdeIntegrators, ChatteringGuardStopsZeno) {
  expect_zeno_stopped<CvodeIntegrator>(
      CvodeOptions{.relative_tolerance = 1e-10, .absolute_tolerances = {1e-12}});
  expect_zeno_stopped<Dopri5Integrator>(
      Dopri5Options{.relative_tolerance = 1e-10, .absolute_tolerance = 1e-12});
  // A fixed step sees a flight only while it lasts longer than h: the guard
  // (10 bounces within 10 ms) needs flights down to about 10 µs.
  expect_zeno_stopped<Rk4Integrator>(Rk4Options{.step = 2e-6});
}

TEST(OdeIntegrators, NaNInTheRightHandSideIsAFailureNotAHang) {
  {
    BouncingBall ball(0.8, /*nan_after=*/0.25);
    expect_failure<CvodeIntegrator>(ball, CvodeOptions{}, 0.25, 0.25, {"CVODE failed at t = ", "CV_"});
  }
  {
    BouncingBall ball(0.8, 0.25);
    expect_failure<Dopri5Integrator>(ball, Dopri5Options{}, 0.25, 0.25,
                                     {"dopri5 failed at t = ", "complete_state returned 1"});
  }
  {
    BouncingBall ball(0.8, 0.25);
    expect_failure<Rk4Integrator>(ball, Rk4Options{}, 0.25, 0.25,
                                  {"rk4 failed at t = ", "complete_state returned 1"});
  }
}

TEST(OdeIntegrators, NaNInAnIndicatorIsAFailureNotALoop) {
  const double inf = std::numeric_limits<double>::infinity();
  {
    BouncingBall ball(0.8, inf, /*nan_indicator_after=*/0.25);
    expect_failure<CvodeIntegrator>(ball, CvodeOptions{}, 0.25, 0.35,
                                    {"CVODE failed at t = ", "CV_RTFUNC_FAIL", "indicator height is nan"});
  }
  {
    BouncingBall ball(0.8, inf, 0.25);
    // dopri5's steps grow fast on this parabola: the first indicator
    // evaluation past 0.25 s may be far beyond it.
    expect_failure<Dopri5Integrator>(ball, Dopri5Options{}, 0.25, 1.0,
                                     {"dopri5 failed at t = ", "indicator height is nan"});
  }
  {
    BouncingBall ball(0.8, inf, 0.25);
    expect_failure<Rk4Integrator>(ball, Rk4Options{}, 0.25, 0.3 + 1e-12,
                                  {"rk4 failed at t = ", "indicator height is nan"});
  }
}

TEST(OdeIntegrators, TooMuchWorkIsAFailureNotAHang) {
  {
    BouncingBall ball(0.8);
    expect_failure<CvodeIntegrator>(
        ball, CvodeOptions{.relative_tolerance = 1e-12, .absolute_tolerances = {1e-14}, .max_steps_per_call = 3},
        -1, 1.0, {"CV_TOO_MUCH_WORK"});
  }
  {
    BouncingBall ball(0.8);
    expect_failure<Dopri5Integrator>(
        ball, Dopri5Options{.relative_tolerance = 1e-12, .absolute_tolerance = 1e-14, .max_steps_per_call = 3},
        -1, 1.0, {"dopri5 failed at t = ", "too much work"});
  }
}

TEST(OdeIntegrators, RejectBadOptionsAtSetUp) {
  BouncingBall ball(0.8);
  DaeAdapter<BouncingBall> view(ball);
  using solver::SolverSetupError;
  EXPECT_THROW(CvodeIntegrator(view, {.relative_tolerance = -1.0}), SolverSetupError);
  EXPECT_THROW(CvodeIntegrator(view, {.absolute_tolerances = {1e-8, 1e-8, 1e-8, 1e-8}}), SolverSetupError);
  EXPECT_THROW(CvodeIntegrator(view, {.absolute_tolerances = {0.0}}), SolverSetupError);
  EXPECT_THROW(CvodeIntegrator(view, {.max_order = 6}), SolverSetupError);
  EXPECT_NO_THROW(CvodeIntegrator(view, {.absolute_tolerances = {1e-8, 1e-8}}));       // per x
  EXPECT_NO_THROW(CvodeIntegrator(view, {.absolute_tolerances = {1e-8, 1e-8, 1e-8}}));  // per y
  EXPECT_THROW(Rk4Integrator(view, {.step = 0.0}), SolverSetupError);
  EXPECT_THROW(Rk4Integrator(view, {.event_time_tolerance = -1.0}), SolverSetupError);
  EXPECT_THROW(Dopri5Integrator(view, {.absolute_tolerance = 0.0}), SolverSetupError);
  EXPECT_THROW(Dopri5Integrator(view, {.initial_step = std::nan("")}), SolverSetupError);
}

TEST(OdeIntegrators, NeverStepPastTheStopTime) {
  // advance(t_out, t_stop) by hand: t_out inside a step, then t_stop, with
  // the ball in free fall (a quadratic: every integrator is exact on it up
  // to its tolerance). No evaluation may happen past t_stop.
  class Watched : public solver::DaeView {
   public:
    explicit Watched(const solver::DaeView& inner) : inner_(inner) {}
    std::size_t size() const override { return inner_.size(); }
    void differential_ids(std::span<double> ids) const override { inner_.differential_ids(ids); }
    int residual(double t, std::span<const double> y, std::span<const double> yp,
                 std::span<double> r) const override {
      return inner_.residual(t, y, yp, r);
    }
    bool provides_jacobian() const override { return false; }
    int jacobian(double, double, std::span<const double>, std::span<const double>,
                 std::span<double>) const override {
      return -1;
    }
    std::size_t indicator_count() const override { return inner_.indicator_count(); }
    std::string indicator_name(std::size_t i) const override { return inner_.indicator_name(i); }
    int indicator_direction(std::size_t i) const override { return inner_.indicator_direction(i); }
    bool has_reduced_ode() const override { return inner_.has_reduced_ode(); }
    int indicators(double t, std::span<const double> y, std::span<const double> yp,
                   std::span<double> g) const override {
      latest = std::max(latest, t);
      return inner_.indicators(t, y, yp, g);
    }
    int complete_state(double t, std::span<double> y, std::span<double> yp) const override {
      latest = std::max(latest, t);
      return inner_.complete_state(t, y, yp);
    }
    mutable double latest = -std::numeric_limits<double>::infinity();

   private:
    const solver::DaeView& inner_;
  };
  BouncingBall ball(0.8);
  DaeAdapter<BouncingBall> inner(ball);
  auto check = [&](auto integrator_tag, auto options) {
    using I = typename decltype(integrator_tag)::type;
    Watched watched(inner);
    I integrator(watched, options);
    std::vector<double> y(3), yp(3);
    ball.initial_state(0.0, y, yp);
    integrator.reinitialize(0.0, y, yp);
    const double t_stop = 0.3;  // before the first bounce at 0.4515 s
    for (const double t_out : {0.0123, 0.2, t_stop}) {
      const solver::StepResult r = integrator.advance(t_out, t_stop);
      ASSERT_EQ(r.outcome, solver::StepOutcome::reached) << I::name() << ": " << r.message;
      EXPECT_EQ(r.t, t_out) << I::name();
      EXPECT_NEAR(integrator.y()[0], 1.0 - 0.5 * BouncingBall::kGravity * t_out * t_out, 1e-9) << I::name();
      EXPECT_NEAR(integrator.yp()[1], -BouncingBall::kGravity, 1e-12) << I::name();
      EXPECT_LE(watched.latest, t_stop) << I::name() << " evaluated past t_stop";
    }
  };
  check(std::type_identity<CvodeIntegrator>{},
        CvodeOptions{.relative_tolerance = 1e-10, .absolute_tolerances = {1e-12}});
  check(std::type_identity<Dopri5Integrator>{},
        Dopri5Options{.relative_tolerance = 1e-10, .absolute_tolerance = 1e-12, .initial_step = 0.5});
  check(std::type_identity<Rk4Integrator>{}, Rk4Options{.step = 0.05});
}

TEST(OdeIntegrators, Rk4IsFourthOrderWithoutEvents) {
  // Closed form: x = cos t.
  std::printf("  oscillator x'' = -x on [0, 5] s:\n");
  double previous = 0.0;
  for (const double h : {0.1, 0.05, 0.025, 0.0125}) {
    Oscillator osc;
    DaeAdapter<Oscillator> view(osc);
    Rk4Integrator rk4(view, {.step = h});
    double worst = 0.0;
    const DriverResult r = solver::run_hybrid(
        osc, rk4, {.t_start = 0.0, .t_end = 5.0, .output_interval = 0.1, .chattering = {}},
        [&](double t, std::span<const double> y, std::span<const double>, int, RowKind) {
          worst = std::max(worst, std::abs(y[0] - std::cos(t)));
        });
    ASSERT_TRUE(r.completed) << r.message;
    EXPECT_EQ(r.statistics.steps, std::lround(5.0 / h));
    if (previous > 0.0) {
      std::printf("    h = %-7g max error %.3e, ratio %.2f\n", h, worst, previous / worst);
      EXPECT_NEAR(previous / worst, 16.0, 2.0) << "h = " << h;
    } else {
      std::printf("    h = %-7g max error %.3e\n", h, worst);
    }
    previous = worst;
  }

  // The SMA plant in its linear range (1.5 V: τ_A stays below A_s), against
  // IDA at rtol 1e-12.
  std::printf("  SMA plant at 1.5 V on [0, 5] s (no events), against ida rtol 1e-12:\n");
  const models::WireActuator plant(models::PlantParameters{}, models::KineticsVariant::modified);
  auto theta_rows = [&](auto& integrator, models::ActuatorDae& system,
                        solver::HybridContext<models::ActuatorDae>& context) {
    std::vector<double> theta;
    const auto r = solver::run_hybrid(
        system, context, integrator, {.t_start = 0.0, .t_end = 5.0, .output_interval = 0.05, .chattering = {}},
        [&](double, std::span<const double> y, std::span<const double>, const models::KineticsState&,
            RowKind) { theta.push_back(y[models::actuator_index::theta]); });
    EXPECT_TRUE(r.completed) << r.message;
    EXPECT_TRUE(r.events.size() <= 1);  // the start only
    return theta;
  };
  std::vector<double> reference;
  {
    models::ActuatorDae system(plant, models::ThermalDrive::voltage, models::InputProfile::constant(1.5));
    solver::HybridContext<models::ActuatorDae> context;
    DaeAdapter<models::ActuatorDae> view(system, context);
    IdaIntegrator ida(view, {.relative_tolerance = 1e-12, .absolute_tolerances = {1e-14}});
    reference = theta_rows(ida, system, context);
  }
  previous = 0.0;
  for (const double h : {0.01, 0.005, 0.0025}) {
    models::ActuatorDae system(plant, models::ThermalDrive::voltage, models::InputProfile::constant(1.5));
    solver::HybridContext<models::ActuatorDae> context;
    DaeAdapter<models::ActuatorDae> view(system, context);
    Rk4Integrator rk4(view, {.step = h});
    const std::vector<double> theta = theta_rows(rk4, system, context);
    ASSERT_EQ(theta.size(), reference.size());
    double worst = 0.0;
    for (std::size_t i = 0; i < theta.size(); ++i) worst = std::max(worst, std::abs(theta[i] - reference[i]));
    if (previous > 0.0) {
      std::printf("    h = %-7g max theta error %.3e rad, ratio %.2f\n", h, worst, previous / worst);
      EXPECT_NEAR(previous / worst, 16.0, 2.0) << "h = " << h;
    } else {
      std::printf("    h = %-7g max theta error %.3e rad\n", h, worst);
    }
    previous = worst;
  }
}

TEST(OdeIntegrators, MajorLoopAsIda) {
  compare_on_plant(Scenario::major_loop, models::KineticsVariant::modified);
}

TEST(OdeIntegrators, MinorLoopsModifiedAsIda) {
  compare_on_plant(Scenario::minor_actuator, models::KineticsVariant::modified);
}

TEST(OdeIntegrators, MinorLoopsOriginalAsIda) {
  compare_on_plant(Scenario::minor_actuator, models::KineticsVariant::original);
}
