// The rotary actuator DAE on IDA (MODEL.md §1.1–1.3, §1.6): a closed-form
// linear case, the analytic Jacobian against difference quotients, and
// consistency of the algebraic pair.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "models/wire_actuator.h"
#include "solver/hybrid_driver.h"
#include "solver/ida_integrator.h"

using namespace smasim;
using models::ActuatorDae;
using models::WireActuator;
namespace ix = models::actuator_index;

namespace {

struct Row {
  double t, theta, temperature, sigma, xi;
};

std::vector<Row> run(ActuatorDae& system, double t_end, double rtol, double atol,
                     double output_interval, solver::DriverResult* result = nullptr,
                     std::vector<models::ProcessChange>* events = nullptr,
                     models::ActuatorDiscreteState* final_state = nullptr) {
  std::vector<Row> rows;
  solver::HybridContext<ActuatorDae> context;
  solver::DaeAdapter<ActuatorDae> view(system, context);
  solver::IdaIntegrator ida(view, {.relative_tolerance = rtol, .absolute_tolerances = {atol}});
  const auto r = solver::run_hybrid(
      system, context, ida, {.t_start = 0.0, .t_end = t_end, .output_interval = output_interval},
      [&](double t, std::span<const double> y, std::span<const double>, const auto&,
          solver::RowKind) {
        rows.push_back({t, y[ix::theta], y[ix::temperature], y[ix::sigma], y[ix::xi]});
      });
  EXPECT_TRUE(r.completed) << r.message;
  if (result) *result = r;
  if (events) *events = r.events;
  if (final_state) *final_state = context.x;
  return rows;
}

}  // namespace

// With a constant voltage small enough that τ_A stays below A_s, nothing
// transforms (ξ ≡ 1) and the plant is linear: a first-order thermal lag
// driving a damped oscillator, J θ'' + ρ θ' + k θ = F (1 − e^{−t/τ}), with
// k = K R² + R² A_w E/L_w and F = R A_w Θ ΔT_ss.
TEST(WireActuator, LinearCaseMatchesTheClosedForm) {
  const models::PlantParameters p;
  const WireActuator plant(p, models::KineticsVariant::modified);
  const double voltage = 1.5;
  ActuatorDae system(plant, models::ThermalDrive::voltage, models::InputProfile::constant(voltage));
  std::vector<models::ProcessChange> events;
  const std::vector<Row> rows = run(system, 20.0, 1e-10, 1e-12, 0.01, nullptr, &events);
  EXPECT_TRUE(events.empty());

  const auto d = models::derive(p);
  const double tau = d.heat_capacity / d.conductance;
  const double dT_ss = voltage * voltage / d.electrical_resistance / d.conductance;
  const double R = p.rig.pulley_radius;
  const double k = p.rig.spring_stiffness * R * R +
                   R * R * d.wire_area * p.material.youngs_modulus_mpa * 1e6 / p.wire.length;
  const double F = R * d.wire_area * p.material.thermal_coefficient_mpa_per_c * 1e6 * dT_ss;
  const double J = p.rig.inertia, rho = p.rig.damping, lambda = 1.0 / tau;
  const double alpha = rho / (2 * J), beta = std::sqrt(k / J - alpha * alpha);
  const double C = -F / (J * lambda * lambda - rho * lambda + k);
  const double A = -F / k - C, B = (lambda * C + alpha * A) / beta;

  double max_theta_error = 0, max_temperature_error = 0, theta_scale = 0;
  for (const Row& r : rows) {
    const double theta = F / k + C * std::exp(-lambda * r.t) +
                         std::exp(-alpha * r.t) * (A * std::cos(beta * r.t) + B * std::sin(beta * r.t));
    const double temperature = p.rig.ambient_temperature_c + dT_ss * (1 - std::exp(-r.t / tau));
    max_theta_error = std::max(max_theta_error, std::abs(r.theta - theta));
    max_temperature_error = std::max(max_temperature_error, std::abs(r.temperature - temperature));
    theta_scale = std::max(theta_scale, std::abs(theta));
    EXPECT_EQ(r.xi, 1.0);
  }
  ASSERT_GT(theta_scale, 1e-4);  // the wire does move: Θ ΔT stretches the spring
  // The global error of a BDF run at rtol 1e-10 stays within a few hundred
  // times the local tolerance.
  EXPECT_LT(max_theta_error, 1e-7 * theta_scale);
  EXPECT_LT(max_temperature_error, 1e-7 * dT_ss);
}

TEST(WireActuator, AnalyticJacobianMatchesDifferenceQuotients) {
  const models::PlantParameters p;
  const WireActuator plant(p, models::KineticsVariant::modified);
  // A run that ends inside M→A, so the Jacobian is checked with ξ_br' ≠ 0.
  for (const double t_end : {5.0, 9.0}) {
    ActuatorDae system(plant, models::ThermalDrive::voltage, models::InputProfile::constant(3.5));
    run(system, t_end, 1e-8, 1e-10, 0.5);
    std::vector<double> y(5), yp(5), r0(5), r1(5), jac(25);
    // A state near the end of the run, made consistent by the model.
    system.initial_state(0.0, y, yp);
    y[ix::theta] = 0.4;
    y[ix::omega] = 0.1;
    y[ix::temperature] = 50.0;
    y[ix::sigma] = 180.0;
    y[ix::xi] = 0.6;
    yp = {0.1, 0.3, 2.0, 1.0, -0.05};
    const double cj = 37.0;
    ASSERT_EQ(system.jacobian(1.0, cj, y, yp, jac), models::EvaluationStatus::ok);
    ASSERT_EQ(system.residual(1.0, y, yp, r0), models::EvaluationStatus::ok);
    for (std::size_t j = 0; j < 5; ++j) {
      const double h = 1e-7 * std::max(1.0, std::abs(y[j]));
      std::vector<double> y1 = y, yp1 = yp;
      y1[j] += h;
      yp1[j] += cj * h;  // dF/dy + cj dF/dy' along y' = cj δy
      system.residual(1.0, y1, yp1, r1);
      for (std::size_t i = 0; i < 5; ++i) {
        const double fd = (r1[i] - r0[i]) / h;
        EXPECT_NEAR(jac[j * 5 + i], fd, 1e-5 * std::max(1.0, std::abs(fd)))
            << "t_end " << t_end << " entry (" << i << ", " << j << ")";
      }
    }
  }
}

TEST(WireActuator, AlgebraicSolveSatisfiesTheConstraintsInEveryProcess) {
  const models::PlantParameters p;
  const WireActuator plant(p, models::KineticsVariant::modified);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> theta(0.0, 2.0), temperature(20.0, 80.0), memory(0.0, 1.2);
  for (int trial = 0; trial < 300; ++trial) {
    models::KineticsState k;
    k.process = static_cast<models::TransformationProcess>(trial % 3);
    k.xi_m = memory(rng);
    k.xi_a = memory(rng) - 0.2;
    k.xi_hold = std::min(1.0, memory(rng));
    const double th = theta(rng), T = temperature(rng);
    const auto a = plant.solve_algebraic(th, T, k);
    ASSERT_TRUE(a.has_value());
    // F4 and F5 of MODEL.md §1.6.
    EXPECT_NEAR(a->sigma_mpa, plant.constitutive_stress(th, T, a->xi), 1e-9);
    EXPECT_NEAR(a->xi, plant.kinetics().branch(k, T, a->sigma_mpa).xi, 1e-11);
  }
  EXPECT_FALSE(plant.solve_algebraic(std::nan(""), 20.0, models::KineticsState{}).has_value());
}

TEST(WireActuator, IndicatorNaNIsRefusedNotLooped) {
  const models::PlantParameters p;
  const WireActuator plant(p, models::KineticsVariant::modified);
  ActuatorDae system(plant, models::ThermalDrive::voltage, models::InputProfile::constant(1.0));
  std::vector<double> y(5), yp(5), g(system.indicator_count());
  system.initial_state(0.0, y, yp);
  y[ix::temperature] = std::nan("");
  EXPECT_EQ(system.indicators(0.0, y, yp, g), models::EvaluationStatus::fatal);
  EXPECT_EQ(system.residual(0.0, y, yp, g), models::EvaluationStatus::recoverable);
}

// The model as const functions of an explicit discrete state
// (models/README.md): a re-evaluation from a given state changes nothing
// the DAE holds, and the members are those functions applied to the held
// state — the same y, y', discrete state and update, bit for bit.
TEST(WireActuator, ConstReevaluationsMatchTheMembersAndLeaveTheHeldStateAlone) {
  const WireActuator plant(models::PlantParameters{}, models::KineticsVariant::modified);
  ActuatorDae system(plant, models::ThermalDrive::voltage, models::InputProfile::constant(3.5));
  std::vector<double> y(5), yp(5), y2(5), yp2(5);
  const auto start = system.start(0.0, y, yp);
  system.initial_state(0.0, y2, yp2);
  EXPECT_EQ(y, y2);
  EXPECT_EQ(yp, yp2);
  EXPECT_EQ(start.state.kinetics, system.state().kinetics);
  EXPECT_EQ(start.update.mode_changed, start.update.event.has_value());

  models::ActuatorDiscreteState after_run;
  (void)run(system, 3.0, 1e-10, 1e-12, 0.5, nullptr, nullptr, &after_run);  // heats through M→A
  // The run's discrete state is the driver's (its HybridContext): the DAE's
  // own one is still the start's.
  EXPECT_NE(after_run.kinetics.process, start.state.kinetics.process);
  EXPECT_EQ(system.state().kinetics, start.state.kinetics);
  const models::ActuatorDiscreteState held = system.state();
  // From a state at rest with ξ = 0.7 the segment start re-evaluates; the
  // DAE's own state stays what it was.
  models::ActuatorDiscreteState rest = held;
  rest.kinetics.process = models::TransformationProcess::none;
  rest.kinetics.xi_hold = 0.7;
  std::vector<double> ya{0.3, 0.0, 60.0, 150.0, 0.7}, ypa(5);
  const auto from_rest = system.begin_segment(rest, 3.0, ya, ypa);
  EXPECT_EQ(system.state().kinetics, held.kinetics);
  ASSERT_TRUE(from_rest.update.failure.empty()) << from_rest.update.failure;
  EXPECT_EQ(from_rest.update.mode_changed, from_rest.update.event.has_value());
  if (from_rest.update.event) {
    EXPECT_EQ(from_rest.update.event->t, 3.0);
    EXPECT_EQ(from_rest.update.event->from, models::TransformationProcess::none);
    EXPECT_EQ(from_rest.update.event->to, from_rest.state.kinetics.process);
    EXPECT_EQ(from_rest.update.event->xi_after, ya[ix::xi]);
  }
  // The member is the const function applied to the held state.
  std::vector<double> yc{0.3, 0.0, 60.0, 150.0, 0.7}, ypc(5), yd = yc, ypd(5);
  const auto expected = system.begin_segment(held, 3.0, yc, ypc);
  const models::DiscreteUpdate u = system.begin_segment(3.0, yd, ypd);
  EXPECT_EQ(yc, yd);
  EXPECT_EQ(ypc, ypd);
  EXPECT_EQ(system.state().kinetics, expected.state.kinetics);
  EXPECT_EQ(u.mode_changed, expected.update.mode_changed);
  EXPECT_EQ(u.discrete_changed, expected.update.discrete_changed);
  // And the residual at the new state reads the held state: zero at the
  // consistent (y, y') the re-evaluation returned.
  std::vector<double> r(5), r_const(5);
  ASSERT_EQ(system.residual(3.0, yd, ypd, r), models::EvaluationStatus::ok);
  ASSERT_EQ(system.residual(expected.state, 3.0, yc, ypc, r_const), models::EvaluationStatus::ok);
  EXPECT_EQ(r, r_const);
  for (double v : r) EXPECT_NEAR(v, 0.0, 1e-6);
}
