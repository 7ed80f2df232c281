// The latent-heat path of the thermal model (MODEL.md §1.3, H > 0) on IDA
// (difference-quotient Jacobian: ActuatorDae offers none with H > 0) and
// CVODE, against two independent references:
//  - a fixed-step trapezoidal discretisation of §1.1–1.4 written here, with
//    its own parameters-to-coefficients arithmetic and cosine branch, and ξ'
//    taken as the difference quotient (ξ_{n+1} − ξ_n)/Δt rather than the
//    closed form of §1.6 that smasim's rates use;
//  - the energy balance of §1.3 integrated over the run:
//    m c_p ΔT = ∫ V²/R_e dt − ∫ h A_s (T − T_amb) dt + m H Δξ.
// And IDA's difference-quotient Jacobian path against its analytic one where
// both exist (H = 0).
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "models/wire_actuator.h"
#include "solver/cvode_integrator.h"
#include "solver/hybrid_driver.h"
#include "solver/ida_integrator.h"

using namespace smasim;
using models::ActuatorDae;
using models::WireActuator;
namespace ix = models::actuator_index;

namespace {

// The run: constant V from the cold equilibrium, heating through the whole
// A band (M→A from τ_A = A_s to ξ = 0 at τ_A = A_f) and on towards the
// steady temperature. Monotone heating with s_A > 0 throughout (the
// reference checks this), so for both Liang variants the process is none,
// then MA with ξ_M = 1, then none with ξ = 0: ξ = ξ_br(τ_A) with ξ_M = 1 and
// the clamping of §1.4 describes all three.
constexpr double kVoltage = 3.5;    // [V]
constexpr double kEnd = 10.0;       // [s]
constexpr double kOutput = 0.01;    // [s]
constexpr double kLatentHeat = 24.2e3;  // [J/kg], MODEL.md §5 "when on"

models::PlantParameters plant_parameters(double latent_heat) {
  models::PlantParameters p;
  p.wire.latent_heat = latent_heat;
  return p;
}

struct Row {
  double t, theta, omega, temperature, sigma, xi;
  double temperature_rate = 0;  ///< T' [°C/s], smasim's runs only
};

/// Fixed-step trapezoidal rule on the DAE of MODEL.md §1.1–1.4, written from
/// the document, not from smasim's models/: per step a Newton iteration on
/// z = (θ, ω, T, σ, ξ) at t_{n+1}.
class TrapezoidalReference {
 public:
  explicit TrapezoidalReference(const models::PlantParameters& p) : p_(p) {
    const double pi = std::numbers::pi;
    area_ = pi * p.wire.diameter * p.wire.diameter / 4;
    mass_ = p.wire.density * area_ * p.wire.length;
    conductance_ = p.wire.heat_transfer_coefficient * pi * p.wire.diameter * p.wire.length;
    resistance_ = p.wire.resistance_per_length * p.wire.length;
    omega_mpa_ = -p.material.max_recoverable_strain * p.material.youngs_modulus_mpa;
  }

  /// ξ on the heating branch with ξ_M = 1, clamped outside [A_s, A_f].
  double xi_heating(double temperature, double sigma) const {
    const auto& m = p_.material;
    const double tau = temperature - sigma / m.stress_influence_a_mpa_per_c;
    if (tau <= m.austenite_start_c) return 1.0;
    if (tau >= m.austenite_finish_c) return 0.0;
    return 0.5 * (1 + std::cos(std::numbers::pi * (tau - m.austenite_start_c) /
                               (m.austenite_finish_c - m.austenite_start_c)));
  }
  double tau_a(const Row& r) const { return r.temperature - r.sigma / p_.material.stress_influence_a_mpa_per_c; }
  /// V²/R_e − h A_s (T − T_amb) [W]
  double net_heating(double temperature) const {
    return kVoltage * kVoltage / resistance_ - conductance_ * (temperature - p_.rig.ambient_temperature_c);
  }

  std::vector<Row> run(double dt, double t_end) const {
    const auto& m = p_.material;
    const auto& rig = p_.rig;
    const double R = rig.pulley_radius;
    auto torque = [&](const Row& r) {  // J ω' = torque
      return R * area_ * (r.sigma - rig.preload_stress_mpa) * 1e6 - rig.damping * r.omega -
             rig.spring_stiffness * R * R * r.theta;
    };
    std::vector<Row> rows{{0.0, 0.0, 0.0, rig.ambient_temperature_c, rig.preload_stress_mpa, 1.0}};
    const long steps = std::lround(t_end / dt);
    for (long n = 0; n < steps; ++n) {
      const Row a = rows.back();
      auto g = [&](const Eigen::Matrix<double, 5, 1>& z) {
        const Row b{static_cast<double>(n + 1) * dt, z[0], z[1], z[2], z[3], z[4]};
        Eigen::Matrix<double, 5, 1> r;
        r[0] = b.theta - a.theta - 0.5 * dt * (a.omega + b.omega);
        r[1] = rig.inertia * (b.omega - a.omega) - 0.5 * dt * (torque(a) + torque(b));
        r[2] = mass_ * p_.wire.specific_heat * (b.temperature - a.temperature) -
               0.5 * dt * (net_heating(a.temperature) + net_heating(b.temperature)) -
               mass_ * p_.wire.latent_heat * (b.xi - a.xi);
        r[3] = b.sigma - rig.preload_stress_mpa + m.youngs_modulus_mpa * R * b.theta / p_.wire.length -
               omega_mpa_ * (b.xi - 1.0) - m.thermal_coefficient_mpa_per_c * (b.temperature - rig.ambient_temperature_c);
        r[4] = b.xi - xi_heating(b.temperature, b.sigma);
        return r;
      };
      Eigen::Matrix<double, 5, 1> z{a.theta + dt * a.omega, a.omega, a.temperature, a.sigma, a.xi};
      for (int iteration = 0; iteration < 30; ++iteration) {
        const Eigen::Matrix<double, 5, 1> r0 = g(z);
        Eigen::Matrix<double, 5, 5> jac;
        for (int j = 0; j < 5; ++j) {
          Eigen::Matrix<double, 5, 1> zj = z;
          const double h = 1e-7 * std::max(1.0, std::abs(z[j]));
          zj[j] += h;
          jac.col(j) = (g(zj) - r0) / h;
        }
        const Eigen::Matrix<double, 5, 1> step = jac.partialPivLu().solve(r0);
        z -= step;
        if (std::abs(step[0]) < 1e-15 && std::abs(step[1]) < 1e-14 && std::abs(step[2]) < 1e-12 &&
            std::abs(step[3]) < 1e-10 && std::abs(step[4]) < 1e-14)
          break;
      }
      rows.push_back({static_cast<double>(n + 1) * dt, z[0], z[1], z[2], z[3], z[4]});
    }
    return rows;
  }

  double mass() const { return mass_; }
  double conductance() const { return conductance_; }
  double resistance() const { return resistance_; }

 private:
  models::PlantParameters p_;
  double area_, mass_, conductance_, resistance_, omega_mpa_;
};

/// A DaeView that hides the system's analytic Jacobian, so that IDA uses its
/// difference quotients (the path it takes for H > 0).
class WithoutJacobian final : public solver::DaeView {
 public:
  explicit WithoutJacobian(const solver::DaeView& inner) : inner_(inner) {}
  std::size_t size() const override { return inner_.size(); }
  void differential_ids(std::span<double> ids) const override { inner_.differential_ids(ids); }
  int residual(double t, std::span<const double> y, std::span<const double> yp,
               std::span<double> r) const override {
    return inner_.residual(t, y, yp, r);
  }
  bool provides_jacobian() const override { return false; }
  int jacobian(double, double, std::span<const double>, std::span<const double>,
               std::span<double>) const override {
    return -1;  // never called
  }
  std::size_t indicator_count() const override { return inner_.indicator_count(); }
  std::string indicator_name(std::size_t i) const override { return inner_.indicator_name(i); }
  int indicator_direction(std::size_t i) const override { return inner_.indicator_direction(i); }
  bool has_reduced_ode() const override { return inner_.has_reduced_ode(); }
  int indicators(double t, std::span<const double> y, std::span<const double> yp,
                 std::span<double> g) const override {
    return inner_.indicators(t, y, yp, g);
  }
  int complete_state(double t, std::span<double> y, std::span<double> yp) const override {
    return inner_.complete_state(t, y, yp);
  }

 private:
  const solver::DaeView& inner_;
};

enum class Solver { ida, ida_without_jacobian, cvode };

struct SmasimRun {
  std::vector<Row> rows;
  std::vector<models::ProcessChange> changes;
  solver::DriverResult result;
};

SmasimRun simulate(double latent_heat, models::KineticsVariant variant, Solver which) {
  const WireActuator plant(plant_parameters(latent_heat), variant);
  ActuatorDae system(plant, models::ThermalDrive::voltage, models::InputProfile::constant(kVoltage));
  solver::HybridContext<ActuatorDae> context;
  solver::DaeAdapter<ActuatorDae> view(system, context);
  WithoutJacobian hidden(view);
  SmasimRun run;
  auto observe = [&](double t, std::span<const double> y, std::span<const double> yp, const auto&,
                     solver::RowKind kind) {
    if (kind == solver::RowKind::output)
      run.rows.push_back({t, y[ix::theta], y[ix::omega], y[ix::temperature], y[ix::sigma], y[ix::xi],
                          yp[ix::temperature]});
  };
  const solver::DriverOptions options{.t_start = 0.0, .t_end = kEnd, .output_interval = kOutput};
  if (which == Solver::cvode) {
    solver::CvodeIntegrator cvode(view, {.relative_tolerance = 1e-10, .absolute_tolerances = {1e-12}});
    auto r = solver::run_hybrid(system, context, cvode, options, observe);
    run.result = r;
    run.changes = std::move(r.events);
  } else {
    const solver::DaeView& v = which == Solver::ida ? static_cast<const solver::DaeView&>(view) : hidden;
    solver::IdaIntegrator ida(v, {.relative_tolerance = 1e-10, .absolute_tolerances = {1e-12}});
    auto r = solver::run_hybrid(system, context, ida, options, observe);
    run.result = r;
    run.changes = std::move(r.events);
  }
  return run;
}

const char* name(Solver s) {
  return s == Solver::cvode ? "cvode" : s == Solver::ida ? "ida" : "ida (difference-quotient Jacobian)";
}

/// The reference at the output times, by Richardson extrapolation of two
/// trapezoidal runs (Δt and Δt/2): the trapezoidal rule's error is
/// c Δt² + O(Δt⁴) (ξ_br is C¹ at the band edges, so no order is lost there).
std::vector<Row> reference_at_outputs(const TrapezoidalReference& ref) {
  const double dt = 1e-3;
  const std::vector<Row> coarse = ref.run(dt, kEnd), fine = ref.run(dt / 2, kEnd);
  const long stride = std::lround(kOutput / dt);
  std::vector<Row> out;
  for (std::size_t i = 0; i < coarse.size(); i += static_cast<std::size_t>(stride)) {
    const Row& c = coarse[i];
    const Row& f = fine[2 * i];
    auto extrapolate = [](double fine_value, double coarse_value) {
      return (4 * fine_value - coarse_value) / 3;
    };
    out.push_back({c.t, extrapolate(f.theta, c.theta), extrapolate(f.omega, c.omega),
                   extrapolate(f.temperature, c.temperature), extrapolate(f.sigma, c.sigma),
                   extrapolate(f.xi, c.xi)});
  }
  return out;
}

}  // namespace

TEST(LatentHeat, IdaAndCvodeMatchAnIndependentTrapezoidalDiscretisation) {
  const models::PlantParameters p = plant_parameters(kLatentHeat);
  const TrapezoidalReference ref(p);
  const std::vector<Row> reference = reference_at_outputs(ref);
  ASSERT_EQ(reference.size(), static_cast<std::size_t>(std::lround(kEnd / kOutput)) + 1);

  // What makes the reference valid for both variants: heating all along
  // (T'_0 > 0, the original model's condition), τ_A increasing while in the
  // band (s_A > 0, the modified model's), and no return below A_f once there.
  const auto& m = p.material;
  bool entered = false, finished = false;
  double t_enter = 0, t_finish = 0;
  for (std::size_t i = 1; i < reference.size(); ++i) {
    const Row &a = reference[i - 1], &b = reference[i];
    ASSERT_GT(ref.net_heating(b.temperature), 0.0) << b.t;
    if (ref.tau_a(b) > m.austenite_start_c && ref.tau_a(b) < m.austenite_finish_c) {
      ASSERT_GT(ref.tau_a(b), ref.tau_a(a)) << b.t;
    }
    if (finished) {
      ASSERT_GE(ref.tau_a(b), m.austenite_finish_c) << b.t;
    }
    auto crossing = [&](double level) {  // linear interpolation of τ_A = level
      return a.t + (level - ref.tau_a(a)) / (ref.tau_a(b) - ref.tau_a(a)) * (b.t - a.t);
    };
    if (!entered && ref.tau_a(b) >= m.austenite_start_c) {
      entered = true;
      t_enter = crossing(m.austenite_start_c);
    }
    if (!finished && ref.tau_a(b) >= m.austenite_finish_c) {
      finished = true;
      t_finish = crossing(m.austenite_finish_c);
    }
  }
  ASSERT_TRUE(entered && finished) << "the run must cross the whole A band";
  ASSERT_LT(t_finish, kEnd - 1.0);

  // The latent heat matters far beyond the tolerances below: without it the
  // wire is several degrees hotter at the end of the band.
  const SmasimRun without = simulate(0.0, models::KineticsVariant::modified, Solver::ida);
  ASSERT_TRUE(without.result.completed) << without.result.message;
  const std::size_t i_finish = static_cast<std::size_t>(t_finish / kOutput);
  EXPECT_GT(std::abs(without.rows[i_finish].temperature - reference[i_finish].temperature), 3.0);

  for (const auto variant : {models::KineticsVariant::modified, models::KineticsVariant::original}) {
    for (const Solver s : {Solver::ida, Solver::cvode}) {
      const SmasimRun run = simulate(kLatentHeat, variant, s);
      ASSERT_TRUE(run.result.completed) << name(s) << ": " << run.result.message;
      ASSERT_EQ(run.rows.size(), reference.size()) << name(s);
      double theta_error = 0, temperature_error = 0, sigma_error = 0, xi_error = 0;
      for (std::size_t i = 0; i < reference.size(); ++i) {
        ASSERT_NEAR(run.rows[i].t, reference[i].t, 1e-12);
        theta_error = std::max(theta_error, std::abs(run.rows[i].theta - reference[i].theta));
        temperature_error = std::max(temperature_error, std::abs(run.rows[i].temperature - reference[i].temperature));
        sigma_error = std::max(sigma_error, std::abs(run.rows[i].sigma - reference[i].sigma));
        xi_error = std::max(xi_error, std::abs(run.rows[i].xi - reference[i].xi));
      }
      // Measured (IDA and CVODE alike): 3e-10 … 5e-10 rad, 8e-9 … 1.5e-8 °C,
      // 1.6e-7 MPa, 2.4e-10 in ξ, i.e. about 1e-10 of each scale (θ ≈ 2 rad,
      // T ≈ 70 °C, σ ≈ 210 MPa) at rtol 1e-10; the bounds leave 20×.
      SCOPED_TRACE(std::string(name(s)) + ", " + std::string(to_string(variant)));
      std::printf("%-8s %-8s max |error|: theta %.2e rad, T %.2e degC, sigma %.2e MPa, xi %.2e; events at %.6f, %.6f s (reference %.6f, %.6f)\n",
                  name(s), std::string(to_string(variant)).c_str(), theta_error, temperature_error, sigma_error, xi_error,
                  run.changes.empty() ? 0.0 : run.changes[0].t, run.changes.size() < 2 ? 0.0 : run.changes[1].t, t_enter, t_finish);
      EXPECT_LT(theta_error, 1e-8);
      EXPECT_LT(temperature_error, 3e-7);
      EXPECT_LT(sigma_error, 3e-6);
      EXPECT_LT(xi_error, 5e-9);
      // The process changes: none → MA at τ_A = A_s, MA → none at A_f.
      ASSERT_EQ(run.changes.size(), 2u);
      EXPECT_EQ(run.changes[0].to, models::TransformationProcess::martensite_to_austenite);
      EXPECT_EQ(run.changes[1].to, models::TransformationProcess::none);
      // (t_enter, t_finish: linear interpolation of the 0.01 s reference rows.)
      EXPECT_NEAR(run.changes[0].t, t_enter, 5e-5);
      EXPECT_NEAR(run.changes[1].t, t_finish, 5e-5);
      EXPECT_NEAR(run.changes[1].xi_after, 0.0, 1e-12);
    }
  }
}

// MODEL.md §1.3 integrated over the run on smasim's own output rows:
// m c_p (T(t) − T_amb) = V² t/R_e − h A_s ∫(T − T_amb) + m H (ξ(t) − 1).
TEST(LatentHeat, EnergyBalanceHoldsOnIdaAndCvode) {
  const models::PlantParameters p = plant_parameters(kLatentHeat);
  const TrapezoidalReference ref(p);  // for its coefficients only
  const double heat_capacity = ref.mass() * p.wire.specific_heat;
  for (const Solver s : {Solver::ida, Solver::cvode}) {
    const SmasimRun run = simulate(kLatentHeat, models::KineticsVariant::modified, s);
    ASSERT_TRUE(run.result.completed) << name(s) << ": " << run.result.message;
    double convected = 0, worst = 0, latent = 0;
    for (std::size_t i = 1; i < run.rows.size(); ++i) {
      const Row &a = run.rows[i - 1], &b = run.rows[i];
      // Trapezoidal quadrature on the 0.01 s rows with the Euler–Maclaurin
      // end correction −Δt²/12 (T'_b − T'_a): the plain rule's error,
      // Δt²/12 ∫|T''| h A_s, would be 3e-6 J; T' is continuous (ξ_br' = 0 at
      // the band edges), so the corrected rule's is O(Δt³) at the kinks.
      const double dt = b.t - a.t;
      convected += ref.conductance() * (0.5 * dt * (a.temperature + b.temperature - 2 * p.rig.ambient_temperature_c) -
                                        dt * dt / 12 * (b.temperature_rate - a.temperature_rate));
      const double electrical = kVoltage * kVoltage / ref.resistance() * b.t;
      latent = ref.mass() * p.wire.latent_heat * (b.xi - 1.0);
      const double stored = heat_capacity * (b.temperature - p.rig.ambient_temperature_c);
      worst = std::max(worst, std::abs(stored - (electrical - convected + latent)));
    }
    // The latent term is m H ≈ 0.83 J at the end of the band; the balance
    // closes to 9e-9 J (measured; the electrical energy is about 7 J).
    EXPECT_NEAR(latent, -ref.mass() * p.wire.latent_heat, 1e-12) << name(s);
    EXPECT_GT(ref.mass() * p.wire.latent_heat, 0.1);
    std::printf("%s: energy balance closes to %.2e J (latent %.4f J)\n", name(s), worst, latent);
    EXPECT_LT(worst, 1e-7) << name(s);
  }
}

TEST(LatentHeat, TheDifferenceQuotientJacobianIsTheOneIdaUsesWithLatentHeat) {
  const WireActuator with(plant_parameters(kLatentHeat), models::KineticsVariant::modified);
  const WireActuator without(plant_parameters(0.0), models::KineticsVariant::modified);
  const auto input = models::InputProfile::constant(kVoltage);
  EXPECT_FALSE(ActuatorDae(with, models::ThermalDrive::voltage, input).provides_jacobian());
  EXPECT_TRUE(ActuatorDae(without, models::ThermalDrive::voltage, input).provides_jacobian());
  // Under a prescribed temperature the latent heat plays no part.
  EXPECT_TRUE(ActuatorDae(with, models::ThermalDrive::prescribed_temperature, input).provides_jacobian());
}

// Where both exist (H = 0), IDA with its difference-quotient Jacobian and
// with the analytic one solve the same problem: same events, same
// trajectory to the tolerances.
TEST(LatentHeat, IdaDifferenceQuotientAndAnalyticJacobiansAgreeWithoutLatentHeat) {
  for (const auto variant : {models::KineticsVariant::modified, models::KineticsVariant::original}) {
    const SmasimRun analytic = simulate(0.0, variant, Solver::ida);
    const SmasimRun quotients = simulate(0.0, variant, Solver::ida_without_jacobian);
    ASSERT_TRUE(analytic.result.completed) << analytic.result.message;
    ASSERT_TRUE(quotients.result.completed) << quotients.result.message;
    // Both really did evaluate Jacobians (IDA counts its difference-quotient
    // ones too) and the quotients cost residual evaluations the analytic
    // path does not.
    EXPECT_GT(analytic.result.statistics.jacobian_evaluations, 0);
    EXPECT_GT(quotients.result.statistics.jacobian_evaluations, 0);
    EXPECT_GT(quotients.result.statistics.residual_evaluations,
              analytic.result.statistics.residual_evaluations);
    ASSERT_EQ(analytic.changes.size(), quotients.changes.size());
    ASSERT_EQ(analytic.changes.size(), 2u);
    for (std::size_t i = 0; i < analytic.changes.size(); ++i) {
      EXPECT_EQ(analytic.changes[i].to, quotients.changes[i].to);
      EXPECT_NEAR(analytic.changes[i].t, quotients.changes[i].t, 1e-6);
    }
    ASSERT_EQ(analytic.rows.size(), quotients.rows.size());
    for (std::size_t i = 0; i < analytic.rows.size(); ++i) {
      EXPECT_NEAR(analytic.rows[i].theta, quotients.rows[i].theta, 1e-6) << analytic.rows[i].t;
      EXPECT_NEAR(analytic.rows[i].temperature, quotients.rows[i].temperature, 5e-5) << analytic.rows[i].t;
      EXPECT_NEAR(analytic.rows[i].xi, quotients.rows[i].xi, 1e-6) << analytic.rows[i].t;
    }
  }
}
