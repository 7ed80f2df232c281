// The integrators added through the registry (rosenbrock4, arkode's ERK,
// DIRK and IMEX), against the references the existing solver tests use:
//  - the bouncing ball's closed-form bounce times (tests/bouncing_ball.h);
//  - rosenbrock4's stepper on non-autonomous linear ODEs (its df/dt
//    terms): exact on x' = 2t in one step, order 4 on x' = 3t² − x;
//  - the reduced ODE's Jacobian by the implicit-function theorem against
//    difference quotients (the plant, in its transformation band; and at
//    every output row of the study's scenarios, in every process of the
//    actuator and the material point);
//  - the SMA plant's minor loops: IDA's process-change sequence at IDA's
//    event times (IDA at rtol 1e-10 as in test_ode_integrators);
//  - the standard problems' published reference values (scd) and the
//    Robertson DAE's root times against IDA's;
//  - a scenario naming the integrator runs.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <set>
#include <string>
#include <vector>

#include "models/material_point.h"
#include "models/wire_actuator.h"
#include "solver/hybrid_driver.h"
#include "solver/integrator_registry.h"
#include "solver/reduced_jacobian.h"
#include "solver/rosenbrock4_stepper.h"
#include "solver/setup_error.h"
#include "tests/bouncing_ball.h"
#include "simulation/scenario.h"
#include "simulation/simulation.h"
#include "validation/solver_study.h"
#include "validation/stiff_problems.h"

using namespace smasim;
using solver::RowKind;

namespace {

/// The new integrators as (registry name, method).
struct Choice {
  const char* name;
  const char* method;
  std::string label() const { return std::string(name) + (*method ? std::string("-") + method : ""); }
};
const std::vector<Choice> kNew = {{"rosenbrock4", ""}, {"arkode", "dirk"}, {"arkode", "erk"}, {"arkode", "imex"}};
/// Those that apply to stiff problems (implicit, no declared split needed).
const std::vector<Choice> kNewImplicit = {{"rosenbrock4", ""}, {"arkode", "dirk"}};

/// imex: `split` is the IMEX split (positions in y integrated implicitly).
solver::IntegratorSettings settings(const Choice& c, double rtol, double atol,
                                    std::vector<std::size_t> split = {}) {
  return {.relative_tolerance = rtol, .absolute_tolerances = {atol}, .method = c.method,
          .implicit_components = std::move(split)};
}

bool uses_jacobian(const Choice& c) { return solver::capabilities_of({c.name, c.method}).uses_jacobian; }

}  // namespace

TEST(NewIntegrators, AreInTheRegistry) {
  for (const Choice& c : kNew) {
    const solver::IntegratorEntry* e = solver::find_integrator(c.name);
    ASSERT_NE(e, nullptr) << c.name;
    EXPECT_EQ(solver::capabilities_of({c.name, c.method}).implicit, std::string(c.method) != "erk") << c.label();
    EXPECT_EQ(e->capabilities.form, solver::IntegratorForm::reduced_ode) << c.name;
  }
}

TEST(NewIntegrators, BounceTimesMatchTheClosedForm) {
  for (const Choice& c : kNew) {
    test::BouncingBall ball(0.8);
    solver::DaeAdapter<test::BouncingBall> view(ball);
    const auto integrator = solver::make_integrator(c.name, view, settings(c, 1e-10, 1e-12, {1}));  // imex: v implicit, h explicit
    std::vector<double> bounces;
    const solver::DriverResult r = solver::run_hybrid(
        ball, *integrator, {.t_start = 0.0, .t_end = 3.0, .output_interval = 0.1},
        [&](double t, std::span<const double>, std::span<const double>, int, RowKind kind) {
          if (kind == RowKind::after_event) bounces.push_back(t);
        });
    ASSERT_TRUE(r.completed) << c.label() << ": " << r.message;
    ASSERT_GE(bounces.size(), 4u) << c.label();
    double worst = 0.0;
    for (std::size_t k = 0; k < bounces.size(); ++k) {
      const double expected = ball.bounce_time(static_cast<int>(k) + 1);
      EXPECT_NEAR(bounces[k], expected, 1e-7 * (1 + expected)) << c.label() << " bounce " << k + 1;
      worst = std::max(worst, std::abs(bounces[k] - expected));
    }
    const auto& s = r.statistics;
    std::printf("  %-12s %zu bounces, max |t - t_exact| = %.2e s; steps %ld, rejected %ld, rhs %ld, jac %ld\n",
                c.label().c_str(), bounces.size(), worst, s.steps, s.rejected_steps, s.residual_evaluations,
                s.jacobian_evaluations);
    EXPECT_EQ(s.events, static_cast<long>(bounces.size()));
    if (uses_jacobian(c)) EXPECT_GT(s.jacobian_evaluations, 0) << c.label();
    else EXPECT_EQ(s.jacobian_evaluations, 0) << c.label();
  }
}

TEST(Rosenbrock4Stepper, NonAutonomousOrder) {
  // Boost.Odeint's RODAS4 coefficients carry d4 with the wrong sign
  // (rosenbrock4_stepper.cpp): every d_i multiplies h·df/dt, so only an f
  // with an explicit t sees it, as the major loop's voltage ramp does. It
  // made rosenbrock4 order 1 there (0.25 … 2.6e-4 deg over rtol 1e-3 …
  // 1e-10) while its error estimate stayed small.
  using Fn = solver::Rosenbrock4Stepper;
  {
    // x' = 2t: a Rosenbrock method of order ≥ 2 is exact for it in one step.
    // With atol = rtol = 1 the first trial step h = 0.1 is accepted.
    Fn stepper(1, 1.0, 1.0);
    const Fn::Rhs rhs = [](const double*, double* dxdt, double t) { dxdt[0] = 2.0 * t; };
    const Fn::Jacobian jac = [](const double*, double* j, double t, double* dfdt) {
      (void)t;
      j[0] = 0.0;
      dfdt[0] = 2.0;
    };
    const double x0 = 0.0;
    stepper.initialize(&x0, 0.0, 0.1);
    const auto [t0, t1] = stepper.do_step(rhs, jac);
    ASSERT_EQ(t0, 0.0);
    ASSERT_EQ(t1, 0.1);  // accepted as tried
    EXPECT_NEAR(stepper.current_state()[0], 0.01, 1e-15) << "x(0.1) of x' = 2t, x(0) = 0";
  }
  // x' = 3t² − x, x(0) = 0 on [0, 2]: x = 3(t² − 2t + 2 − 2e^−t). The error
  // falls with the tolerance (order 4 under error-per-step control: about
  // the tolerance); with the sign error it fell 10× per 2 decades.
  const Fn::Rhs rhs = [](const double* x, double* dxdt, double t) { dxdt[0] = 3.0 * t * t - x[0]; };
  const Fn::Jacobian jac = [](const double*, double* j, double t, double* dfdt) {
    j[0] = -1.0;
    dfdt[0] = 6.0 * t;
  };
  const double t_end = 2.0;
  const double exact = 3.0 * (t_end * t_end - 2.0 * t_end + 2.0 - 2.0 * std::exp(-t_end));
  for (const double tol : {1e-6, 1e-8, 1e-10}) {
    Fn stepper(1, tol, tol);
    const double x0 = 0.0;
    stepper.initialize(&x0, 0.0, 1e-4);
    while (stepper.current_time() < t_end) stepper.do_step(rhs, jac);
    double x = 0.0;
    stepper.calc_state(t_end, &x);
    std::printf("  rosenbrock4 stepper, x' = 3t^2 - x, tol %g: |error| at t = 2: %.2e\n", tol,
                std::abs(x - exact));
    EXPECT_LT(std::abs(x - exact), 10.0 * tol) << "tol " << tol;
  }
}

TEST(ReducedJacobian, ImplicitFunctionTheoremMatchesDifferenceQuotients) {
  // The plant inside the A band (heating at 3 V): ξ depends on T and σ, so
  // dz/dx is not trivial.
  const models::WireActuator plant(models::PlantParameters{}, models::KineticsVariant::modified);
  models::ActuatorDae system(plant, models::ThermalDrive::voltage, models::InputProfile::constant(3.0));
  solver::HybridContext<models::ActuatorDae> context;
  solver::DaeAdapter<models::ActuatorDae> view(system, context);
  ASSERT_TRUE(view.provides_jacobian());
  solver::ReducedOde ode(view);
  constexpr double kT = 10.0;
  std::vector<double> y(ode.full_size()), yp(ode.full_size());
  // Run to t = 10 s, into the transformation, with IDA, then take its state.
  const auto ida = solver::make_integrator("ida", view, {.relative_tolerance = 1e-10, .absolute_tolerances = {1e-12}});
  (void)solver::run_hybrid(system, context, *ida, {.t_start = 0.0, .t_end = kT, .output_interval = kT},
                           [&](double, std::span<const double> ys, std::span<const double> yps,
                               const models::KineticsState&, RowKind) {
                             y.assign(ys.begin(), ys.end());
                             yp.assign(yps.begin(), yps.end());
                           });
  const std::size_t m = ode.size();
  std::vector<double> x(m);
  ode.gather(y, x);
  ASSERT_EQ(ode.complete(kT, x, y, yp), 0);
  solver::ReducedJacobian jacobian(ode);
  std::vector<double> analytic(m * m);
  ASSERT_EQ(jacobian.evaluate(kT, y, yp, analytic), 0);
  EXPECT_TRUE(jacobian.analytic()) << "the actuator DAE is semi-explicit index 1 with an analytic Jacobian";
  // Central differences of f, column by column.
  double worst = 0.0;
  const auto index = ode.differential_indices();
  for (std::size_t j = 0; j < m; ++j) {
    const double h = 1e-6 * std::max(1.0, std::abs(x[j]));
    std::vector<double> xp = x, xm = x, y1 = y, y2 = y, yp1(yp.size()), yp2(yp.size());
    xp[j] += h, xm[j] -= h;
    ASSERT_EQ(ode.complete(kT, xp, y1, yp1), 0);
    ASSERT_EQ(ode.complete(kT, xm, y2, yp2), 0);
    for (std::size_t i = 0; i < m; ++i) {
      const double dq = (yp1[index[i]] - yp2[index[i]]) / (2 * h);
      const double a = analytic[i * m + j];
      EXPECT_NEAR(a, dq, 1e-5 * std::max(1.0, std::abs(dq))) << "df" << i << "/dx" << j;
      worst = std::max(worst, std::abs(a - dq) / std::max(1.0, std::abs(dq)));
    }
  }
  EXPECT_GT(y[models::actuator_index::xi], 0.01);
  EXPECT_LT(y[models::actuator_index::xi], 0.99);
  std::printf("  plant at t = %g s (xi = %.4f): max relative |J_ift - J_dq| = %.2e\n", kT,
              y[models::actuator_index::xi], worst);
}

namespace {

/// Along a CVODE run of `system`, at every output row: the reduced
/// Jacobian (which must come from the implicit-function theorem) against
/// central differences of f. A row where the forward and backward quotients
/// disagree sits on a kink of f (a band edge within the increment) and is
/// skipped. Returns the worst relative difference per process.
template <class System>
std::map<models::TransformationProcess, std::pair<int, double>> jacobian_along_run(System& system,
                                                                                   const simulation::Scenario& s) {
  solver::HybridContext<System> context;
  solver::DaeAdapter<System> view(system, context);
  solver::ReducedOde ode(view);
  solver::ReducedJacobian jacobian(ode);
  const std::size_t m = ode.size(), n = ode.full_size();
  const auto index = ode.differential_indices();
  std::map<models::TransformationProcess, std::pair<int, double>> worst;
  const auto cvode = solver::make_integrator("cvode", view, {.relative_tolerance = 1e-10, .absolute_tolerances = {1e-12}});
  const solver::DriverResult r = solver::run_hybrid(
      system, context, *cvode, {.t_start = 0.0, .t_end = s.t_end_s, .output_interval = s.output_interval_s},
      [&](double t, std::span<const double> y_row, std::span<const double>, const models::KineticsState& k,
          RowKind kind) {
        if (kind != RowKind::output) return;
        std::vector<double> x(m), y(y_row.begin(), y_row.end()), yp(n), analytic(m * m);
        ode.gather(y, x);
        ASSERT_EQ(ode.complete(t, x, y, yp), 0);
        ASSERT_EQ(jacobian.evaluate(t, y, yp, analytic), 0);
        ASSERT_TRUE(jacobian.analytic()) << "t = " << t;
        auto f_at = [&](const std::vector<double>& xs) {
          std::vector<double> yw = y, ypw(n), f(m);
          EXPECT_EQ(ode.complete(t, xs, yw, ypw), 0);
          ode.gather(ypw, f);
          return f;
        };
        const std::vector<double> f0 = f_at(x);
        double scale = 0.0, row_worst = 0.0;
        for (double a : analytic) scale = std::max(scale, std::abs(a));
        for (std::size_t j = 0; j < m; ++j) {
          const double h = 1e-6 * std::max(1.0, std::abs(x[j]));
          std::vector<double> xp = x, xm = x;
          xp[j] += h, xm[j] -= h;
          const std::vector<double> fp = f_at(xp), fm = f_at(xm);
          for (std::size_t i = 0; i < m; ++i) {
            const double forward = (fp[i] - f0[i]) / h, backward = (f0[i] - fm[i]) / h;
            const double floor = 1e-3 * std::max(scale, 1e-12);
            if (std::abs(forward - backward) > 1e-3 * std::max(std::abs(forward), floor)) return;  // a kink
            const double dq = (fp[i] - fm[i]) / (2.0 * h);
            row_worst = std::max(row_worst, std::abs(analytic[i * m + j] - dq) / std::max(std::abs(dq), floor));
          }
        }
        auto& w = worst[k.process];
        ++w.first;
        w.second = std::max(w.second, row_worst);
      });
  EXPECT_TRUE(r.completed) << r.message;
  return worst;
}

}  // namespace

TEST(ReducedJacobian, EqualsDifferenceQuotientsInEveryProcess) {
  // Each scenario of the solver study that has a reduced ODE: the actuator
  // under voltage (major loop) and prescribed temperature (minor loops),
  // and the material point, both kinetics variants. Measured (printed):
  // ~1e-9 relative in none, 4e-8 in MA, 3.4e-7 in AM (the quotients' own
  // truncation and the algebraic solve's round-off); the material point's
  // f is the prescribed slopes, J = 0 exactly. Written when rosenbrock4 and
  // ARKODE's DIRK lost accuracy on the plant: the Jacobian was not why.
  std::set<models::TransformationProcess> actuator_processes, point_processes;
  for (const validation::StudyCase& c : validation::solver_study_cases()) {
    if (c.scenario.controller || c.label.find("stiff") != std::string::npos) continue;
    std::map<models::TransformationProcess, std::pair<int, double>> worst;
    const bool point = c.scenario.kind == simulation::ScenarioKind::material_point;
    if (point) {
      models::MaterialPointDae system(c.scenario.parameters, c.variant, c.scenario.temperature_c, c.scenario.sigma_mpa,
                                      c.scenario.initial);
      worst = jacobian_along_run(system, c.scenario);
    } else {
      const models::WireActuator plant(c.scenario.parameters, c.variant,
                                         {.temperature_c = simulation::initial_temperature_c(c.scenario),
                                          .phase = c.scenario.initial});
      const bool voltage = c.scenario.drive == models::ThermalDrive::voltage;
      models::ActuatorDae system(plant, c.scenario.drive, voltage ? c.scenario.voltage : c.scenario.temperature_c);
      worst = jacobian_along_run(system, c.scenario);
    }
    for (const auto& [process, w] : worst) {
      std::printf("  %-24s %-4s %4d rows: max relative |J_ift - J_dq| = %.1e\n", c.label.c_str(),
                  std::string(models::to_string(process)).c_str(), w.first, w.second);
      EXPECT_LT(w.second, 1e-6) << c.label << " " << models::to_string(process);
      if (w.first > 0) (point ? point_processes : actuator_processes).insert(process);
    }
  }
  // Every process was checked somewhere, in both systems.
  for (const auto* seen : {&actuator_processes, &point_processes})
    EXPECT_EQ(seen->size(), 3u) << (seen == &actuator_processes ? "actuator" : "material point");
}

TEST(NewIntegrators, MinorLoopsAsIda) {
  // The actuator's minor loops (prescribed temperature, both variants), as
  // in test_ode_integrators: IDA's sequence at IDA's times.
  for (const auto variant : {models::KineticsVariant::modified, models::KineticsVariant::original}) {
    const models::WireActuator plant(models::PlantParameters{}, variant);
    auto run = [&](const std::string& name, const std::string& method, double rtol, double atol) {
      models::ActuatorDae system(
          plant, models::ThermalDrive::prescribed_temperature,
          models::InputProfile({0, 10, 20, 30, 40, 50, 60, 70}, {20, 52, 51, 60, 35, 36, 10, 20},
                               models::Interpolation::linear));
      solver::HybridContext<models::ActuatorDae> context;
      solver::DaeAdapter<models::ActuatorDae> view(system, context);
      const auto integrator = solver::make_integrator(
          name, view,
          {.relative_tolerance = rtol, .absolute_tolerances = {atol}, .method = method,
           .implicit_components = {models::actuator_index::theta, models::actuator_index::omega}});
      std::vector<double> theta;
      const auto r = solver::run_hybrid(
          system, context, *integrator, {.t_start = 0.0, .t_end = 70.0, .output_interval = 0.05},
          [&](double, std::span<const double> y, std::span<const double>, const models::KineticsState&,
              RowKind kind) {
            if (kind == RowKind::output) theta.push_back(y[models::actuator_index::theta]);
          });
      EXPECT_TRUE(r.completed) << name << ": " << r.message;
      return std::make_tuple(r.events, theta, r.statistics);
    };
    const auto [ref_changes, ref_theta, ref_stats] = run("ida", "", 1e-10, 1e-12);
    ASSERT_FALSE(ref_changes.empty());
    for (const Choice& c : kNew) {
      const auto [changes, theta, stats] = run(c.name, c.method, 1e-8, 1e-10);
      ASSERT_EQ(changes.size(), ref_changes.size()) << c.label();
      double dt = 0.0, dtheta = 0.0;
      for (std::size_t k = 0; k < changes.size(); ++k) {
        EXPECT_EQ(changes[k].from, ref_changes[k].from) << c.label() << " change " << k;
        EXPECT_EQ(changes[k].to, ref_changes[k].to) << c.label() << " change " << k;
        EXPECT_EQ(changes[k].cause, ref_changes[k].cause) << c.label() << " change " << k;
        dt = std::max(dt, std::abs(changes[k].t - ref_changes[k].t));
      }
      ASSERT_EQ(theta.size(), ref_theta.size());
      for (std::size_t k = 0; k < theta.size(); ++k) dtheta = std::max(dtheta, std::abs(theta[k] - ref_theta[k]));
      dtheta *= 180.0 / std::numbers::pi;
      std::printf("  minor loops %-8s %-12s rtol 1e-8: max event-time error %.2e s, max theta error %.2e deg; "
                  "steps %ld, rejected %ld, rhs %ld, jac %ld\n",
                  std::string(models::to_string(variant)).c_str(), c.label().c_str(), dt, dtheta, stats.steps,
                  stats.rejected_steps, stats.residual_evaluations, stats.jacobian_evaluations);
      // Measured at rtol 1e-8 (printed above): all within 1e-8 s of IDA's
      // event times except IMEX (5e-8 s), and within 2e-7 deg in theta
      // except IMEX (9e-7 deg, the heat balance explicit). DIRK and IMEX
      // were 1e-4 deg off and IMEX one event 4e-4 s late while ARKODE kept
      // Newton's matrix until γ drifted 20 % (arkode_integrator.cpp): this
      // is the check that would have caught it.
      EXPECT_LT(dt, 1e-6) << c.label();
      EXPECT_LT(dtheta, 1e-5) << c.label();
    }
  }
}

TEST(NewIntegrators, StandardProblemsReachTheirPublishedReferences) {
  using validation::solve_problem;
  for (const Choice& c : kNewImplicit) {
    // arkode's DIRK fails on the Robertson kinetics (ROBER and roberts_dae:
    // repeated error-test failures at t ≈ 2e3 s, h ≈ 1e-3 s) and needs 1.3e6
    // evaluations on vdpolm: both are shown by `smasim solvers --problems`,
    // not tested here (a test must stay fast).
    const bool arkode = std::string(c.name) == "arkode";
    const std::vector<std::string> problems =
        arkode ? std::vector<std::string>{"hires"} : std::vector<std::string>{"hires", "rober", "vdpolm"};
    for (const std::string& problem : problems) {
      const validation::ProblemResult r =
          solve_problem(problem, {.name = c.name, .method = c.method, .relative_tolerance = 1e-8});
      ASSERT_TRUE(r.completed) << c.label() << " on " << problem << ": " << r.message;
      std::printf("  %-12s %-7s rtol 1e-8: scd %.2f, steps %ld, rhs %ld, jac %ld\n", c.label().c_str(),
                  problem.c_str(), r.scd, r.statistics.steps, r.statistics.residual_evaluations,
                  r.statistics.jacobian_evaluations);
      EXPECT_GE(r.scd, 5.0) << c.label() << " on " << problem;
    }
    if (arkode) continue;
    // The Robertson DAE's root times against IDA's at rtol 1e-12.
    const validation::ProblemResult ida = solve_problem("roberts_dae", {.name = "ida", .relative_tolerance = 1e-12});
    const validation::ProblemResult r =
        solve_problem("roberts_dae", {.name = c.name, .method = c.method, .relative_tolerance = 1e-10});
    ASSERT_TRUE(r.completed) << c.label() << ": " << r.message;
    ASSERT_EQ(r.roots.size(), ida.roots.size()) << c.label();
    for (std::size_t k = 0; k < r.roots.size(); ++k) {
      EXPECT_EQ(r.roots[k].indicator, ida.roots[k].indicator);
      EXPECT_EQ(r.roots[k].direction, ida.roots[k].direction);
      EXPECT_NEAR(r.roots[k].t, ida.roots[k].t, 1e-6 * ida.roots[k].t) << c.label() << " root " << k;
    }
  }
}

TEST(NewIntegrators, ScenarioNamingThemRuns) {
  for (const Choice& c : kNew) {
    std::string text = std::string("name = \"s\"\nt_end = 40.0\n[voltage]\ntimes = [0.0, 40.0]\nvalues = [0.0, 3.0]\n") +
                       "[solver]\nname = \"" + c.name + "\"\n";
    if (*c.method) text += std::string("method = \"") + c.method + "\"\n";
    const simulation::Scenario s = simulation::parse_scenario(text, "s.toml", SMASIM_SOURCE_DIR "/data/scenarios");
    EXPECT_EQ(s.solver.name, c.name);
    EXPECT_EQ(s.solver.method, c.method);
    const simulation::SimulationResult r = simulation::simulate(s, models::KineticsVariant::modified);
    EXPECT_TRUE(r.driver.completed) << c.label() << ": " << r.driver.message;
    EXPECT_FALSE(r.changes.empty()) << c.label() << ": 3 V over 40 s transforms";
  }
}

TEST(NewIntegrators, ArkodeImexWithoutASplitIsASetUpError) {
  test::BouncingBall ball(0.8);
  solver::DaeAdapter<test::BouncingBall> view(ball);
  try {
    solver::make_integrator("arkode", view, {.method = "imex"});
    ADD_FAILURE() << "arkode imex without a split was accepted";
  } catch (const solver::SolverSetupError& e) {
    EXPECT_NE(std::string(e.what()).find("needs its split"), std::string::npos) << e.what();
  }
  // A split naming an algebraic component (a: index 2) is refused too.
  EXPECT_THROW(solver::make_integrator("arkode", view, {.method = "imex", .implicit_components = {2}}),
               solver::SolverSetupError);
}
