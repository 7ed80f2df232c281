// The linear loads (models/load.h, models/README.md "Loads"): the slider
// against a bias spring and the dead weight in closed form without
// transformation, on IDA and on every integrator of the registry; the
// linear load that is the rotary one in x = Rθ; the analytic Jacobian.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "models/load.h"
#include "models/wire_actuator.h"
#include "simulation/integrator_choice.h"
#include "solver/hybrid_driver.h"
#include "solver/ida_integrator.h"

using namespace smasim;
using models::ActuatorDae;
using models::LoadKind;
using models::WireActuator;
namespace ix = models::actuator_index;

namespace {

struct Row {
  double t, q, q_rate, temperature, sigma, xi;
};

/// Output-grid rows (no event rows) of `system` on integrator `settings`;
/// the driver's event log into `events` when given.
std::vector<Row> run(ActuatorDae& system, const simulation::SolverSettings& settings, double t_end,
                     double output_interval, std::vector<models::ProcessChange>* events = nullptr,
                     models::ActuatorDiscreteState* final_state = nullptr) {
  std::vector<Row> rows;
  solver::HybridContext<ActuatorDae> context;
  const auto r = simulation::with_integrator(system, context, settings, [&](auto& integrator) {
    return solver::run_hybrid(
        system, context, integrator, {.t_start = 0.0, .t_end = t_end, .output_interval = output_interval},
        [&](double t, std::span<const double> y, std::span<const double>, const auto&, solver::RowKind kind) {
          if (kind == solver::RowKind::output)
            rows.push_back({t, y[ix::theta], y[ix::omega], y[ix::temperature], y[ix::sigma], y[ix::xi]});
        });
  });
  EXPECT_TRUE(r.completed) << settings.name << ": " << r.message;
  if (events) *events = r.events;
  if (final_state) *final_state = context.x;
  return rows;
}

simulation::SolverSettings tight(const std::string& name) {
  simulation::SolverSettings s;
  s.name = name;
  s.relative_tolerance = 1e-10;
  s.absolute_tolerance = 1e-12;
  s.fixed_step_s = 1e-4;  // rk4: well inside its stability limit at ω_0 ≈ 300 rad/s
  return s;
}

/// The default wire with a linear load at σ_0 = 150 MPa (MODEL.md §5's
/// preload), so that the bands sit where they do for the rotary plant.
models::PlantParameters linear_plant(LoadKind kind) {
  models::PlantParameters p;
  p.load.kind = kind;
  const double area = std::numbers::pi * p.wire.diameter * p.wire.diameter / 4.0;
  if (kind == LoadKind::linear) p.load.preload = 150e6 * area;
  if (kind == LoadKind::dead_weight) p.load.mass = 150e6 * area / models::kStandardGravity;
  EXPECT_TRUE(models::validate(p).empty());
  return p;
}

/// The closed form of models/README.md ("Loads"): x(t) and T(t) at a
/// constant voltage that transforms nothing.
struct ClosedForm {
  double tau, dT_ss, ambient, F, k, lambda, alpha, beta, A, B, C;
  ClosedForm(const models::PlantParameters& p, double voltage) {
    const auto d = models::derive(p);
    const models::MechanicalLoad load = models::mechanical_load(p);
    tau = d.heat_capacity / d.conductance;
    dT_ss = voltage * voltage / d.electrical_resistance / d.conductance;
    ambient = p.rig.ambient_temperature_c;
    k = load.stiffness + d.wire_area * p.material.youngs_modulus_mpa * 1e6 / p.wire.length;
    F = d.wire_area * p.material.thermal_coefficient_mpa_per_c * 1e6 * dT_ss;
    const double m = load.inertia, c = load.damping;
    lambda = 1.0 / tau;
    alpha = c / (2 * m);
    beta = std::sqrt(k / m - alpha * alpha);
    C = -F / (m * lambda * lambda - c * lambda + k);
    A = -F / k - C;
    B = (lambda * C + alpha * A) / beta;
  }
  double x(double t) const {
    return F / k + C * std::exp(-lambda * t) +
           std::exp(-alpha * t) * (A * std::cos(beta * t) + B * std::sin(beta * t));
  }
  double temperature(double t) const { return ambient + dT_ss * (1 - std::exp(-t / tau)); }
};

struct Errors {
  double x = 0, temperature = 0, x_scale = 0;
};

Errors against_closed_form(const std::vector<Row>& rows, const ClosedForm& exact) {
  Errors e;
  for (const Row& r : rows) {
    e.x = std::max(e.x, std::abs(r.q - exact.x(r.t)));
    e.temperature = std::max(e.temperature, std::abs(r.temperature - exact.temperature(r.t)));
    e.x_scale = std::max(e.x_scale, std::abs(exact.x(r.t)));
    EXPECT_EQ(r.xi, 1.0);
  }
  return e;
}

}  // namespace

// With a constant voltage that keeps τ_A below A_s, ξ ≡ 1 and the slider
// (or the weight) is a damped oscillator driven by the thermal strain
// through the first-order thermal lag: m x'' + c x' + (k + E A_w/L_w) x =
// A_w Θ ΔT_ss (1 − e^{−t/τ}). Mirrors WireActuator.LinearCaseMatchesTheClosedForm.
TEST(LinearLoad, SpringAndDeadWeightMatchTheClosedFormWithoutTransformation) {
  for (const LoadKind kind : {LoadKind::linear, LoadKind::dead_weight}) {
    const models::PlantParameters p = linear_plant(kind);
    const WireActuator plant(p, models::KineticsVariant::modified);
    const double voltage = 1.5;
    ActuatorDae system(plant, models::ThermalDrive::voltage, models::InputProfile::constant(voltage));
    std::vector<models::ProcessChange> events;
    const std::vector<Row> rows = run(system, tight("ida"), 20.0, 0.01, &events);
    EXPECT_TRUE(events.empty());
    const ClosedForm exact(p, voltage);
    const Errors e = against_closed_form(rows, exact);
    // The thermal strain contracts the wire: a few µm at ΔT ≈ 10 °C.
    ASSERT_GT(e.x_scale, 1e-6) << models::to_string(kind);
    EXPECT_GT(exact.x(20.0), 0.0);
    EXPECT_LT(e.x, 1e-7 * e.x_scale) << models::to_string(kind);
    EXPECT_LT(e.temperature, 1e-7 * exact.dT_ss) << models::to_string(kind);
  }
}

// The load is one more set of coefficients in the same DAE / reduced ODE:
// every integrator of the registry runs it and meets the closed form.
TEST(LinearLoad, EveryIntegratorOfTheRegistryMeetsTheClosedForm) {
  const models::PlantParameters p = linear_plant(LoadKind::linear);
  const WireActuator plant(p, models::KineticsVariant::modified);
  const ClosedForm exact(p, 1.5);
  for (const std::string& name : solver::integrator_names()) {
    ActuatorDae system(plant, models::ThermalDrive::voltage, models::InputProfile::constant(1.5));
    const std::vector<Row> rows = run(system, tight(name), 2.0, 0.01);
    ASSERT_GT(rows.size(), 100u) << name;
    const Errors e = against_closed_form(rows, exact);
    EXPECT_LT(e.x, 1e-5 * e.x_scale) << name;
    EXPECT_LT(e.temperature, 1e-6 * exact.dT_ss) << name;
  }
}

// Dividing the rotary F2 by R and writing θ = x/R gives the linear load with
// m = J/R², c = ρ/R², k = K, F_0 = σ_0 A_w (models/README.md): the same σ,
// ξ, T and x = Rθ along a run through both transformations.
TEST(LinearLoad, EquivalentSliderReproducesTheRotaryLoad) {
  const models::PlantParameters rotary;  // MODEL.md §5
  models::PlantParameters linear = rotary;
  const double R = rotary.rig.pulley_radius;
  const double area = std::numbers::pi * rotary.wire.diameter * rotary.wire.diameter / 4.0;
  linear.load = {.kind = LoadKind::linear,
                 .mass = rotary.rig.inertia / (R * R),
                 .stiffness = rotary.rig.spring_stiffness,
                 .preload = rotary.rig.preload_stress_mpa * 1e6 * area,
                 .damping = rotary.rig.damping / (R * R)};
  ASSERT_TRUE(models::validate(linear).empty());
  // Heating into M→A past A_f and cooling back through A→M (MODEL.md §6).
  const models::InputProfile voltage({0.0, 10.0, 20.0, 40.0}, {0.0, 4.0, 4.0, 0.0},
                                     models::Interpolation::linear);
  const WireActuator rotary_plant(rotary, models::KineticsVariant::modified);
  const WireActuator slider_plant(linear, models::KineticsVariant::modified);
  ActuatorDae rotary_system(rotary_plant, models::ThermalDrive::voltage, voltage);
  ActuatorDae linear_system(slider_plant, models::ThermalDrive::voltage, voltage);
  std::vector<models::ProcessChange> rotary_events, linear_events;
  const std::vector<Row> a = run(rotary_system, tight("ida"), 40.0, 0.05, &rotary_events);
  const std::vector<Row> b = run(linear_system, tight("ida"), 40.0, 0.05, &linear_events);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_EQ(rotary_events.size(), linear_events.size());
  ASSERT_GE(rotary_events.size(), 2u);  // both transformations ran
  for (std::size_t i = 0; i < rotary_events.size(); ++i)
    EXPECT_NEAR(rotary_events[i].t, linear_events[i].t, 1e-6);
  double stroke = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    stroke = std::max(stroke, R * a[i].q);
    EXPECT_NEAR(b[i].q, R * a[i].q, 1e-9) << "t = " << a[i].t;  // [m]; the stroke is ~20 mm
    EXPECT_NEAR(b[i].q_rate, R * a[i].q_rate, 1e-8) << "t = " << a[i].t;
    EXPECT_NEAR(b[i].sigma, a[i].sigma, 1e-5) << "t = " << a[i].t;
    EXPECT_NEAR(b[i].xi, a[i].xi, 1e-8) << "t = " << a[i].t;
    EXPECT_NEAR(b[i].temperature, a[i].temperature, 1e-7) << "t = " << a[i].t;
  }
  EXPECT_GT(stroke, 0.015);  // 114° on a 10 mm pulley
}

TEST(LinearLoad, AnalyticJacobianMatchesDifferenceQuotients) {
  for (const LoadKind kind : {LoadKind::linear, LoadKind::dead_weight}) {
    const models::PlantParameters p = linear_plant(kind);
    const WireActuator plant(p, models::KineticsVariant::modified);
    // A run that ends inside M→A, so the Jacobian is checked with ξ_br' ≠ 0.
    ActuatorDae system(plant, models::ThermalDrive::voltage, models::InputProfile::constant(3.5));
    models::ActuatorDiscreteState x;
    run(system, tight("ida"), 2.0, 0.5, nullptr, &x);  // M→A runs from 1.34 s to 2.88 s
    ASSERT_NE(x.kinetics.process, models::TransformationProcess::none);
    std::vector<double> y, yp, r0(5), r1(5), jac(25);
    y = {0.004, 0.001, 50.0, 180.0, 0.6};
    yp = {0.001, 0.003, 2.0, 1.0, -0.05};
    const double cj = 37.0;
    ASSERT_EQ(system.jacobian(x, 1.0, cj, y, yp, jac), models::EvaluationStatus::ok);
    ASSERT_EQ(system.residual(x, 1.0, y, yp, r0), models::EvaluationStatus::ok);
    for (std::size_t j = 0; j < 5; ++j) {
      const double h = 1e-7 * std::max(1e-3, std::abs(y[j]));
      std::vector<double> y1 = y, yp1 = yp;
      y1[j] += h;
      yp1[j] += cj * h;
      system.residual(x, 1.0, y1, yp1, r1);
      for (std::size_t i = 0; i < 5; ++i) {
        const double fd = (r1[i] - r0[i]) / h;
        EXPECT_NEAR(jac[j * 5 + i], fd, 1e-5 * std::max(1.0, std::abs(fd)))
            << models::to_string(kind) << " entry (" << i << ", " << j << ")";
      }
    }
  }
}

// The load names its coordinate; the rotary coefficients are MODEL.md §1.1's.
TEST(LinearLoad, CoefficientsAndNames) {
  models::PlantParameters p;
  const models::MechanicalLoad rotary = models::mechanical_load(p);
  EXPECT_EQ(rotary.transmission, p.rig.pulley_radius);
  EXPECT_EQ(rotary.stiffness, p.rig.spring_stiffness * p.rig.pulley_radius * p.rig.pulley_radius);
  EXPECT_EQ(rotary.preload_stress_mpa, p.rig.preload_stress_mpa);
  EXPECT_STREQ(rotary.coordinate_name, "theta");
  p.load.kind = LoadKind::dead_weight;
  p.load.mass = 0.5;
  const models::MechanicalLoad weight = models::mechanical_load(p);
  const double area = std::numbers::pi * p.wire.diameter * p.wire.diameter / 4.0;
  EXPECT_DOUBLE_EQ(weight.preload_stress_mpa, 0.5 * 9.80665 / area / 1e6);
  EXPECT_EQ(weight.stiffness, 0.0);
  EXPECT_EQ(weight.transmission, 1.0);
  EXPECT_STREQ(weight.coordinate_name, "x");
  EXPECT_STREQ(weight.rate_unit, "m/s");
  // A dead weight heavier than the wire can hold: refused on load.mass.
  p.load.mass = 10.0;  // 5.5 GPa on a 150 µm wire
  const auto v = models::validate(p);
  ASSERT_EQ(v.size(), 1u);
  EXPECT_EQ(v[0].key, "load.mass");
}
