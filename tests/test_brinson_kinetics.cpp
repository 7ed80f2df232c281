// Brinson's (1993) law (models/brinson_kinetics.h, models/README.md
// "Brinson"): its austenite branch is Liang's cosine, so with E_A = E_M
// and no temperature-induced martensite it heats exactly like `modified`;
// the two-fraction DAEs' analytic Jacobians against difference quotients;
// continuity at every process change of the minor-loop sequences; the
// hysteresis scenarios run it; bad [brinson] parameters are refused naming
// file and key; the closed-form fit path refuses it naming [simulation] path.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "io/input_error.h"
#include "simulation/parameter_file.h"
#include "models/brinson_kinetics.h"
#include "models/isobaric_path.h"
#include "models/liang_kinetics.h"
#include "models/material_point.h"
#include "models/wire_actuator.h"
#include "simulation/embedded_data.h"
#include "simulation/integrator_choice.h"
#include "simulation/simulation.h"
#include "solver/hybrid_driver.h"
#include "validation/hysteresis_study.h"
#include "validation/regression_fit.h"

using namespace smasim;
using models::KineticsVariant;
using models::TransformationProcess;
using simulation::SimulationResult;

namespace {

/// Brinson's material with E_A = E_M = E: its constitutive law is then
/// Liang's (models/README.md "Brinson", Eq. B1 with E(ξ) = E).
models::PlantParameters equal_moduli() {
  models::PlantParameters p;
  p.material.brinson.austenite_modulus_mpa = p.material.youngs_modulus_mpa;
  p.material.brinson.martensite_modulus_mpa = p.material.youngs_modulus_mpa;
  return p;
}

SimulationResult run(simulation::Scenario s, KineticsVariant v) {
  SimulationResult r = simulation::simulate(s, v);
  EXPECT_TRUE(r.driver.completed) << s.name << "/" << models::to_string(v) << ": " << r.driver.message;
  return r;
}

/// The regular output rows of a run up to t_max, by time.
std::map<double, std::size_t> output_rows(const SimulationResult& r, double t_max) {
  std::map<double, std::size_t> rows;
  for (std::size_t i = 0; i < r.t.size(); ++i)
    if (r.row_kind[i] == static_cast<int>(solver::RowKind::output) && r.t[i] <= t_max) rows[r.t[i]] = i;
  return rows;
}

}  // namespace

TEST(BrinsonKinetics, AusteniteBranchIsLiangsCosineBitForBit) {
  const models::MaterialParameters m = equal_moduli().material;
  const models::BrinsonKinetics brinson(m);
  const models::LiangKinetics liang(m, KineticsVariant::modified);
  // M→A from fully detwinned martensite: ξ_M = 1, ξ_S0 = 1, ξ_T0 = 0.
  models::KineticsState s;
  s.process = TransformationProcess::martensite_to_austenite;
  s.xi_m = 1.0;
  for (double sigma : {0.0, 150.0, 300.0})
    for (double t = 20.0; t <= 80.0; t += 0.37) {
      const models::FractionValues f = brinson.fractions(s, t, sigma);
      const models::BranchValue l = liang.heating_branch(liang.tau_austenite(t, sigma), 1.0);
      EXPECT_EQ(f.xi[0], l.xi) << "T = " << t << ", sigma = " << sigma;
      EXPECT_EQ(f.xi[1], l.xi);  // all of it stress-induced
      EXPECT_EQ(f.d_temperature[0], l.dxi_dtau);
      EXPECT_DOUBLE_EQ(f.d_sigma[0], -l.dxi_dtau / m.stress_influence_a_mpa_per_c);
    }
}

TEST(BrinsonKinetics, HeatsLikeLiangModifiedOnTheMajorLoop) {
  simulation::Scenario s = simulation::embedded_scenario("major_loop");
  s.parameters = equal_moduli();
  s.t_end_s = 100.0;  // the heating half of the triangle
  const SimulationResult liang = run(s, KineticsVariant::modified);
  const SimulationResult brinson = run(s, KineticsVariant::brinson);
  const auto a = output_rows(liang, 100.0), b = output_rows(brinson, 100.0);
  ASSERT_EQ(a.size(), b.size());
  double worst_theta = 0.0, worst_xi = 0.0, worst_t = 0.0;
  for (const auto& [t, i] : a) {
    const std::size_t j = b.at(t);
    worst_theta = std::max(worst_theta, std::abs(liang.theta[i] - brinson.theta[j]));
    worst_xi = std::max(worst_xi, std::abs(liang.xi[i] - brinson.xi[j]));
    worst_t = std::max(worst_t, std::abs(liang.temperature[i] - brinson.temperature[j]));
  }
  // The same DAE up to round-off in Eq. B1 (E·(σ_0/E) for σ_0) and the
  // extra roots Brinson's indicators add (σ_eff crossing σ_s^cr, where IDA
  // restarts): agreement to the integration tolerance (rtol 1e-8).
  EXPECT_LT(worst_theta, 1e-5) << "rad";
  EXPECT_LT(worst_xi, 1e-6);
  EXPECT_LT(worst_t, 1e-5) << "degC";
  // And both transform: M→A starts and completes in the first 100 s.
  ASSERT_GE(brinson.changes.size(), 2u);
  EXPECT_EQ(brinson.changes.front().to, TransformationProcess::martensite_to_austenite);
  EXPECT_NEAR(brinson.changes.front().t, liang.changes.front().t, 1e-6);
  EXPECT_NEAR(brinson.changes[1].t, liang.changes[1].t, 1e-6);
}

namespace {
/// dF/dy + cj dF/dy' by central differences of the residual, column-major.
template <class Dae>
std::vector<double> difference_jacobian(const Dae& dae, const typename Dae::DiscreteState& x,
                                        double t, double cj, std::vector<double> y,
                                        std::vector<double> yp) {
  const std::size_t n = y.size();
  std::vector<double> jac(n * n), rp(n), rm(n);
  for (std::size_t c = 0; c < n; ++c) {
    const double h = 1e-6 * std::max(1.0, std::abs(y[c]));
    std::vector<double> y1 = y, y2 = y, yp1 = yp, yp2 = yp;
    y1[c] += h;
    y2[c] -= h;
    yp1[c] += cj * h;
    yp2[c] -= cj * h;
    EXPECT_EQ(dae.residual(x, t, y1, yp1, rp), models::EvaluationStatus::ok);
    EXPECT_EQ(dae.residual(x, t, y2, yp2, rm), models::EvaluationStatus::ok);
    for (std::size_t r = 0; r < n; ++r) jac[c * n + r] = (rp[r] - rm[r]) / (2.0 * h);
  }
  return jac;
}

/// Runs `scenario` with Brinson through the hybrid driver and, at every
/// output row, compares the DAE's analytic Jacobian with difference
/// quotients in the mode then running; returns the modes checked
/// (0 none, 1 M→A, 2 detwinning, 3 twinning).
template <class Dae>
std::set<int> check_jacobian_along(Dae& dae, double t_end, double output_interval) {
  std::set<int> modes;
  const double cj = 7.0;
  const solver::DriverOptions options{.t_start = 0.0, .t_end = t_end, .output_interval = output_interval};
  simulation::SolverSettings settings;
  settings.name = "ida";
  solver::HybridContext<Dae> context;
  const solver::DriverResult result = simulation::with_integrator(dae, context, settings, [&](auto& integrator) {
    return solver::run_hybrid(dae, context, integrator, options,
                              [&](double t, std::span<const double> y, std::span<const double> yp,
                                  const models::KineticsState& k, solver::RowKind kind) {
                                if (kind != solver::RowKind::output) return;
                                const std::size_t n = y.size();
                                std::vector<double> analytic(n * n);
                                ASSERT_EQ(dae.jacobian(context.x, t, cj, y, yp, analytic), models::EvaluationStatus::ok);
                                const std::vector<double> numeric = difference_jacobian(
                                    dae, context.x, t, cj, {y.begin(), y.end()}, {yp.begin(), yp.end()});
                                for (std::size_t i = 0; i < n * n; ++i) {
                                  const double scale = std::max(1.0, std::abs(numeric[i]));
                                  EXPECT_NEAR(analytic[i], numeric[i], 1e-5 * scale)
                                      << "t = " << t << ", row " << i % n << ", column " << i / n
                                      << ", process " << models::to_string(k.process);
                                }
                                int mode = static_cast<int>(k.process);
                                if (k.process == TransformationProcess::austenite_to_martensite)
                                  mode = k.twinned ? 3 : 2;
                                modes.insert(mode);
                              });
  });
  EXPECT_TRUE(result.completed) << result.message;
  return modes;
}
}  // namespace

TEST(BrinsonJacobian, ActuatorDaeMatchesDifferenceQuotientsInEveryMode) {
  // A cold room (T_amb = 5 °C, below M_s): heat for 60 s, then cool to
  // ambient. At the default 150 MPa preload the cooling detwins (σ_eff
  // reaches σ_s^cr above M_s); at 60 MPa it stays below σ_s^cr and the
  // austenite twins below M_s.
  std::set<int> modes;
  for (const double preload : {150.0, 60.0}) {
    models::PlantParameters p;
    p.rig.ambient_temperature_c = 5.0;
    p.rig.preload_stress_mpa = preload;
    const models::WireActuator plant(p, KineticsVariant::brinson);
    models::ActuatorDae dae(plant, models::ThermalDrive::voltage,
                            models::InputProfile({0.0, 60.0, 61.0, 200.0}, {4.0, 4.0, 0.0, 0.0},
                                                 models::Interpolation::linear));
    ASSERT_EQ(dae.size(), 6u);
    ASSERT_TRUE(dae.provides_jacobian());
    modes.merge(check_jacobian_along(dae, 200.0, 0.3));
  }
  EXPECT_TRUE(modes.count(1)) << "M->A never ran";
  EXPECT_TRUE(modes.count(2)) << "detwinning never ran";
  EXPECT_TRUE(modes.count(3)) << "twinning never ran";
}

TEST(BrinsonJacobian, MaterialPointDaeMatchesDifferenceQuotientsInEveryMode) {
  // 130 MPa: cool from 80 °C through the detwinning band above M_s (where
  // σ_eff = σ − C_M(T − M_s) rises through σ_s^cr, up to 130 MPa at M_s),
  // then below M_s twin the austenite left, then heat back through the
  // A band.
  models::MaterialPointDae dae(models::PlantParameters{}, KineticsVariant::brinson,
                               models::InputProfile({0.0, 100.0, 200.0}, {80.0, 0.0, 80.0}, models::Interpolation::linear),
                               models::InputProfile::constant(130.0), {.rule = models::InitialPhaseRule::from_hot});
  ASSERT_EQ(dae.size(), 4u);
  // Output rows every 0.9 s: none lands on T = M_s (the kink of σ_eff,
  // where a central difference straddles two slopes).
  const std::set<int> modes = check_jacobian_along(dae, 200.0, 0.9);
  EXPECT_TRUE(modes.count(1)) << "M->A never ran";
  EXPECT_TRUE(modes.count(2)) << "detwinning never ran";
  EXPECT_TRUE(modes.count(3)) << "twinning never ran";
}

TEST(BrinsonMinorLoops, ContinuousAtEveryProcessChange) {
  for (const char* name : {"minor_isobaric", "minor_actuator"}) {
    const SimulationResult r = run(simulation::embedded_scenario(name), KineticsVariant::brinson);
    ASSERT_FALSE(r.changes.empty()) << name;
    for (const models::ProcessChange& c : r.changes)
      EXPECT_LE(std::abs(c.xi_after - c.xi_before), 1e-9)
          << name << " at t = " << c.t << " (" << c.cause << ", " << models::to_string(c.from) << " -> "
          << models::to_string(c.to) << ")";
  }
}

TEST(BrinsonHysteresis, TheStudysScenariosListAndRunBrinson) {
  for (const simulation::Scenario& s : validation::hysteresis_scenarios()) {
    ASSERT_TRUE(std::find(s.variants.begin(), s.variants.end(), KineticsVariant::brinson) != s.variants.end())
        << s.name;
  }
  const SimulationResult r = run(simulation::embedded_scenario("major_loop"), KineticsVariant::brinson);
  const validation::MajorLoopSummary m = validation::summarize_major_loop(r);
  // M→A starts where τ_A = A_s, A→M (detwinning above M_s) where
  // σ_eff = σ − C_M(T − M_s) reaches σ_s^cr: check both at the rows.
  const models::MaterialParameters mat;
  const models::ProcessChange& start = r.changes.front();
  ASSERT_EQ(start.to, TransformationProcess::martensite_to_austenite);
  for (std::size_t i = 0; i < r.t.size(); ++i) {
    if (r.t[i] != start.t || r.row_kind[i] != static_cast<int>(solver::RowKind::after_event)) continue;
    EXPECT_NEAR(r.temperature[i] - r.sigma[i] / mat.stress_influence_a_mpa_per_c, mat.austenite_start_c, 1e-6);
  }
  for (const models::ProcessChange& c : r.changes) {
    if (c.to != TransformationProcess::austenite_to_martensite) continue;
    for (std::size_t i = 0; i < r.t.size(); ++i) {
      if (r.t[i] != c.t || r.row_kind[i] != static_cast<int>(solver::RowKind::after_event)) continue;
      const double sigma_eff =
          r.sigma[i] - mat.stress_influence_m_mpa_per_c * std::max(r.temperature[i] - mat.martensite_start_c, 0.0);
      EXPECT_NEAR(sigma_eff, mat.brinson.critical_stress_start_mpa, 1e-5);
    }
    break;
  }
  EXPECT_GT(m.stroke_deg, 10.0);
  EXPECT_GT(m.ma_end_c, m.ma_start_c);
  EXPECT_LT(m.am_end_c, m.am_start_c);
}

TEST(BrinsonParameters, BadValueNamesFileAndKey) {
  auto message = [](const std::string& text) -> std::string {
    try {
      simulation::parse_parameters(text, "plant.toml");
    } catch (const io::InputError& e) {
      return e.what();
    }
    return "";
  };
  const std::string inverted = message("[brinson]\nsigma_s_cr = 200.0\nsigma_f_cr = 150.0\n");
  EXPECT_NE(inverted.find("plant.toml"), std::string::npos) << inverted;
  EXPECT_NE(inverted.find("brinson.sigma_f_cr"), std::string::npos) << inverted;
  EXPECT_NE(inverted.find("brinson.sigma_s_cr"), std::string::npos) << inverted;
  const std::string modulus = message("[brinson]\nE_A = -5.0\n");
  EXPECT_NE(modulus.find("brinson.E_A"), std::string::npos) << modulus;
  EXPECT_NE(modulus.find("greater than 0"), std::string::npos) << modulus;
  const std::string unknown = message("[brinson]\nE_B = 5.0\n");
  EXPECT_NE(unknown.find("brinson.E_B"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("sigma_f_cr"), std::string::npos) << unknown;  // lists what is allowed
  // Read back what was written: a non-default [brinson] table round-trips,
  // the defaults are not written (outputs of the other laws are unchanged).
  models::PlantParameters p;
  EXPECT_EQ(simulation::to_toml(p).find("[brinson]"), std::string::npos);
  p.material.brinson.critical_stress_start_mpa = 90.0;
  const models::PlantParameters back = simulation::parse_parameters(simulation::to_toml(p), "written");
  EXPECT_EQ(back.material.brinson, p.material.brinson);
}

TEST(BrinsonFitPath, FitSpecificationRefusesTheClosedFormPathWithBrinson) {
  const models::PlantParameters start;
  const std::string base = "[parameters]\nA_s = {}\n[simulation]\nkinetics = \"brinson\"\n";
  try {
    (void)validation::parse_fit_specification(base, "spec.toml", start);
    ADD_FAILURE() << "the default closed-form path was accepted with brinson";
  } catch (const io::InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("spec.toml: simulation.path:"), std::string::npos) << m;
    EXPECT_NE(m.find("path = \"ida\""), std::string::npos) << m;
  }
  EXPECT_NO_THROW((void)validation::parse_fit_specification(base + "path = \"ida\"\n", "spec.toml", start));
}

TEST(BrinsonFitPath, ClosedFormPathRefusesBrinsonNamingTheKey) {
  const std::vector<double> t{0.0, 1.0}, temperature{20.0, 30.0}, sigma{150.0, 150.0};
  const models::IsobaricRows rows{t, temperature, sigma};
  try {
    (void)models::isobaric_path(rows, models::PlantParameters{}, KineticsVariant::brinson);
    ADD_FAILURE() << "no refusal";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("[simulation] path"), std::string::npos) << what;
    EXPECT_NE(what.find("\"ida\""), std::string::npos) << what;
  }
}

TEST(BrinsonFitPath, FittingEIsRefusedUnderBrinson) {
  // Brinson's moduli are E_A and E_M ([material.brinson]); `E` is not used.
  const models::PlantParameters start;
  const std::string fit_e = "[parameters]\nE = {}\n[simulation]\npath = \"ida\"\nkinetics = ";
  try {
    (void)validation::parse_fit_specification(fit_e + "\"brinson\"\n", "spec.toml", start);
    ADD_FAILURE() << "a fit of E was accepted with brinson";
  } catch (const io::InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("spec.toml: parameters.E: has no effect"), std::string::npos) << m;
    EXPECT_NE(m.find("E_A and E_M"), std::string::npos) << m;
  }
  EXPECT_NO_THROW((void)validation::parse_fit_specification(fit_e + "\"modified\"\n", "spec.toml", start));
}

// solve_brinson's bracket: the continuity memories may put the fractions
// outside [0, 1] (here ξ_M = 1.3 on the M→A branch, below A_s, so that
// ξ = ξ_S = 1.3 at every σ), where the four corners (ξ, ξ_S) ∈ {0, 1}²
// no longer bracket σ. With the fractions constant the root is explicit:
// σ = σ_B1(θ, T, 1.3, 1.3).
TEST(BrinsonSolve, BracketHoldsFractionsOutsideZeroOne) {
  const models::PlantParameters p;  // MODEL.md §5 with Brinson's defaults
  const models::WireActuator plant(p, KineticsVariant::brinson);
  const models::BrinsonKinetics law(p.material);
  models::KineticsState k = plant.initial_kinetics().state;
  const models::BrinsonReference ref{p.rig.preload_stress_mpa, p.rig.ambient_temperature_c, plant.initial_kinetics().xi,
                                     k.xi_s0};
  k.process = TransformationProcess::martensite_to_austenite;
  k.xi_m = 1.3;
  k.xi_s0 = 1.0;
  k.xi_t0 = 0.0;
  // τ_A = T − σ/C_A < A_s at the root (σ ≈ −200 MPa: E(1.3) is small and
  // ε_L (ξ_S − 1) large), so the branch is at ξ_M there.
  const double temperature = p.material.austenite_start_c - 40.0;
  for (const double theta : {0.0, -0.05, 0.05}) {
    const auto solved = plant.solve_algebraic(theta, temperature, k);
    ASSERT_TRUE(solved.has_value()) << "theta = " << theta;
    EXPECT_DOUBLE_EQ(solved->xi, 1.3);
    EXPECT_DOUBLE_EQ(solved->xi_s, 1.3);
    const double strain_change = -p.rig.pulley_radius * theta / p.wire.length;
    const double expected = law.stress(ref, strain_change, temperature, 1.3, 1.3).sigma;
    double corner_low = INFINITY;
    for (const double xi : {0.0, 1.0})
      for (const double xi_s : {0.0, 1.0})
        corner_low = std::min(corner_low, law.stress(ref, strain_change, temperature, xi, xi_s).sigma);
    EXPECT_LT(expected, corner_low) << "the case must lie outside the corners' bracket";
    EXPECT_NEAR(solved->sigma_mpa, expected, 1e-9 * std::abs(expected)) << "theta = " << theta;
  }
  // A branch that has no finite σ (a memory that is not a number) gives no
  // state instead of an unconverged σ: the run then fails with a message.
  k.xi_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(plant.solve_algebraic(0.0, temperature, k).has_value());
}

// ξ_S is a channel of Brinson's runs (actuator and material point), xi_S
// [1], and the material point's strain row is computed from the row's own
// ξ_S; the other laws' runs have no such channel.
TEST(BrinsonOutput, XiSIsWrittenForBrinsonOnly) {
  for (const char* name : {"minor_actuator", "minor_isobaric"}) {
    const simulation::Scenario s = simulation::embedded_scenario(name);
    for (const KineticsVariant v : {KineticsVariant::brinson, KineticsVariant::modified}) {
      const SimulationResult r = simulation::simulate(s, v);
      ASSERT_TRUE(r.driver.completed) << name << ": " << r.driver.message;
      const io::RunRecord rec = simulation::to_record(r, "x");
      const auto it = std::find_if(rec.channels.begin(), rec.channels.end(),
                                   [](const io::Channel& c) { return c.name == "xi_S"; });
      if (v != KineticsVariant::brinson) {
        EXPECT_EQ(it, rec.channels.end()) << name;
        EXPECT_TRUE(r.xi_s.empty());
        continue;
      }
      ASSERT_NE(it, rec.channels.end()) << name;
      EXPECT_EQ(it->units, "1");
      ASSERT_EQ(r.xi_s.size(), r.t.size());
      for (std::size_t i = 0; i < r.t.size(); ++i) {
        EXPECT_GE(r.xi_s[i], -1e-9) << name << " t = " << r.t[i];
        EXPECT_LE(r.xi_s[i], r.xi[i] + 1e-9) << name << " t = " << r.t[i];  // ξ_T = ξ − ξ_S ≥ 0
      }
      if (s.kind != simulation::ScenarioKind::material_point) continue;
      // ε − ε_0 of Eq. B1 at the row's own (σ, T, ξ, ξ_S), about the
      // material point's fixed reference (σ_0, T_amb, ξ = ξ_S = 1).
      const models::BrinsonKinetics law(s.parameters.material);
      const models::BrinsonReference ref{s.parameters.rig.preload_stress_mpa,
                                         s.parameters.rig.ambient_temperature_c, 1.0, 1.0};
      for (std::size_t i = 0; i < r.t.size(); ++i)
        EXPECT_EQ(r.strain[i], law.strain_change(ref, r.sigma[i], r.temperature[i], r.xi[i], r.xi_s[i]))
            << name << " t = " << r.t[i];
    }
  }
}
