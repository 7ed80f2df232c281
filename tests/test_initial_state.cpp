// The initial state (issue 10, section 4): ξ and the kinetics history at
// t = 0 follow from the initial temperature and stress and the scenario's
// [initial] rule (data/scenarios/README.md), for the material point, the
// actuator (voltage and prescribed temperature), `compare`/`fit`, and the
// record in the HDF5 file. Expected values come from the cosine branches of
// MODEL.md §1.4 written out here, not from models/.
//
// Most cases are at σ = 138 MPa, where σ/C_A = 10 and σ/C_M = 17.25 are
// exact: the A band is T in [44.5, 59] °C, the M band T in [26.25, 35.65] °C.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

#include <unistd.h>

#include "io/hdf5_file.h"
#include "io/input_error.h"
#include "models/liang_kinetics.h"
#include "models/parameters.h"
#include "models/wire_actuator.h"
#include "simulation/closed_loop.h"
#include "simulation/gains_file.h"
#include "validation/regression.h"
#include "simulation/scenario.h"
#include "simulation/simulation.h"

using namespace smasim;
using models::InitialHistory;
using models::InitialPhase;
using models::InitialPhaseRule;
using models::KineticsVariant;
using models::TransformationProcess;
namespace fs = std::filesystem;

namespace {

constexpr double kPi = std::numbers::pi;
const models::MaterialParameters kM;  // MODEL.md §5
constexpr double kSigma = 138.0;

/// ξ = (ξ_M/2)(1 + cos(π(τ_A − A_s)/(A_f − A_s))) inside the A band.
double heating_xi(double tau_a, double xi_m) {
  if (tau_a <= kM.austenite_start_c) return xi_m;
  if (tau_a >= kM.austenite_finish_c) return 0.0;
  return 0.5 * xi_m *
         (1.0 + std::cos(kPi * (tau_a - kM.austenite_start_c) /
                         (kM.austenite_finish_c - kM.austenite_start_c)));
}

/// ξ = (1+ξ_A)/2 + ((1−ξ_A)/2) cos(π(τ_M − M_f)/(M_s − M_f)) inside the M band.
double cooling_xi(double tau_m, double xi_a) {
  if (tau_m >= kM.martensite_start_c) return xi_a;
  if (tau_m <= kM.martensite_finish_c) return 1.0;
  return 0.5 * (1.0 + xi_a) +
         0.5 * (1.0 - xi_a) *
             std::cos(kPi * (tau_m - kM.martensite_finish_c) /
                      (kM.martensite_start_c - kM.martensite_finish_c));
}

double tau_a(double t_c, double sigma) { return t_c - sigma / kM.stress_influence_a_mpa_per_c; }
double tau_m(double t_c, double sigma) { return t_c - sigma / kM.stress_influence_m_mpa_per_c; }

simulation::Scenario material_point(std::vector<double> times, std::vector<double> temperatures,
                                    double sigma, InitialPhase initial = {}) {
  simulation::Scenario s;
  s.name = "initial";
  s.kind = simulation::ScenarioKind::material_point;
  s.drive = models::ThermalDrive::prescribed_temperature;
  s.t_end_s = times.back();
  s.output_interval_s = 0.25;
  s.temperature_c = models::InputProfile(std::move(times), std::move(temperatures),
                                         models::Interpolation::linear);
  s.sigma_mpa = models::InputProfile::constant(sigma);
  s.initial = initial;
  return s;
}

simulation::Scenario actuator(double ambient_c, double voltage, double t_end, InitialPhase initial = {}) {
  simulation::Scenario s;
  s.name = "initial";
  s.kind = simulation::ScenarioKind::actuator;
  s.drive = models::ThermalDrive::voltage;
  s.parameters.rig.ambient_temperature_c = ambient_c;
  s.voltage = models::InputProfile::constant(voltage);
  s.t_end_s = t_end;
  s.output_interval_s = 0.25;
  s.initial = initial;
  return s;
}

/// The first logged change, which must be the start's (t = 0, "start").
const models::ProcessChange& start_change(const simulation::SimulationResult& r) {
  EXPECT_FALSE(r.changes.empty());
  EXPECT_EQ(r.changes.front().t, 0.0);
  EXPECT_EQ(r.changes.front().cause, "start");
  return r.changes.front();
}

/// Largest |ξ(row) − expected(T, σ)| over the output rows.
template <class Expected>
double max_xi_error(const simulation::SimulationResult& r, Expected&& expected) {
  double worst = 0.0;
  for (std::size_t i = 0; i < r.t.size(); ++i)
    worst = std::max(worst, std::abs(r.xi[i] - expected(r.temperature[i], r.sigma[i])));
  return worst;
}

std::string initial_table_problem(const std::string& initial_table, double t0 = 50.0) {
  const std::string text = "name = \"s\"\nkind = \"material_point\"\nt_end = 1.0\n"
                           "[temperature]\ntimes = [0, 1]\nvalues = [" +
                           std::to_string(t0) + ", " + std::to_string(t0 + 1.0) +
                           "]\n[stress]\ntimes = [0]\nvalues = [138]\n" + initial_table;
  try {
    simulation::parse_scenario(text, "s.toml", ".");
  } catch (const io::InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

// ------------------------------------------------------ the pure function ---

TEST(InitialKinetics, TheRulesGiveAusteniteAboveTheABandAndMartensiteBelowTheMBand) {
  for (const auto variant : {KineticsVariant::modified, KineticsVariant::original}) {
    const models::LiangKinetics k(kM, variant);
    for (const auto rule : {InitialPhaseRule::from_cold, InitialPhaseRule::from_hot}) {
      // 90 °C at 150 MPa: τ_A = 79.1 ≥ A_f; 20 °C: τ_M = 1.25 ≤ M_f.
      const models::InitialKinetics hot = k.initial_kinetics(90.0, 150.0, {.rule = rule});
      EXPECT_EQ(hot.xi, 0.0);
      EXPECT_EQ(hot.state.process, TransformationProcess::none);
      EXPECT_EQ(hot.state.xi_hold, 0.0);
      EXPECT_EQ(hot.history, InitialHistory::rest);
      const models::InitialKinetics cold = k.initial_kinetics(20.0, 150.0, {.rule = rule});
      EXPECT_EQ(cold.xi, 1.0);
      // Exactly the state every run started from before the rule existed.
      EXPECT_EQ(cold.state, models::KineticsState{});
    }
    // In between the bands (T = 40 °C at 138 MPa) the rule decides.
    EXPECT_EQ(k.initial_kinetics(40.0, kSigma, {}).xi, 1.0);
    EXPECT_EQ(k.initial_kinetics(40.0, kSigma, {.rule = InitialPhaseRule::from_hot}).xi, 0.0);
  }
}

TEST(InitialKinetics, InsideABandTheHistorySetsTheMemory) {
  const models::LiangKinetics k(kM, KineticsVariant::original);
  // from_cold inside the A band: the heating branch from ξ_M = 1, heating under way.
  const models::InitialKinetics a = k.initial_kinetics(50.0, kSigma, {});
  EXPECT_DOUBLE_EQ(a.xi, heating_xi(40.0, 1.0));
  EXPECT_EQ(a.history, InitialHistory::heating);
  EXPECT_EQ(a.state.process, TransformationProcess::none);
  EXPECT_EQ(a.state.xi_hold, a.xi);
  EXPECT_EQ(a.state.xi_m, 1.0);
  EXPECT_EQ(a.state.xi_at_heating_start, 1.0);
  EXPECT_EQ(a.state.thermal_direction, +1);
  // from_hot inside the M band: the cooling branch from ξ_A = 0, cooling under way.
  const models::InitialKinetics m = k.initial_kinetics(30.0, kSigma, {.rule = InitialPhaseRule::from_hot});
  EXPECT_DOUBLE_EQ(m.xi, cooling_xi(12.75, 0.0));
  EXPECT_EQ(m.history, InitialHistory::cooling);
  EXPECT_EQ(m.state.xi_a, 0.0);
  EXPECT_EQ(m.state.xi_at_cooling_start, 0.0);
  EXPECT_EQ(m.state.thermal_direction, -1);
  // An explicit fraction on a heating branch: ξ_M by continuity.
  const models::InitialKinetics g = k.initial_kinetics(
      50.0, kSigma, {.rule = InitialPhaseRule::given, .xi = 0.3, .history = InitialHistory::heating});
  EXPECT_EQ(g.xi, 0.3);
  EXPECT_DOUBLE_EQ(heating_xi(40.0, g.state.xi_m), 0.3);
  EXPECT_EQ(g.state.xi_at_heating_start, g.state.xi_m);
  // … at rest: every memory at ξ, no direction.
  const models::InitialKinetics rest =
      k.initial_kinetics(50.0, kSigma, {.rule = InitialPhaseRule::given, .xi = 0.3});
  EXPECT_EQ(rest.state.xi_hold, 0.3);
  EXPECT_EQ(rest.state.xi_at_heating_start, 0.3);
  EXPECT_EQ(rest.state.xi_at_cooling_start, 0.3);
  EXPECT_EQ(rest.state.thermal_direction, 0);
}

// -------------------------------------------------------- material point ---

TEST(InitialStateMaterialPoint, HeldAbove_A_f_StartsAndStaysAustenitic) {
  // 90 °C at 150 MPa for 10 s: τ_A = 79.1 °C ≥ A_f.
  for (const auto variant : {KineticsVariant::modified, KineticsVariant::original}) {
    const auto r = simulation::simulate(material_point({0.0, 10.0}, {90.0, 90.0}, 150.0), variant);
    ASSERT_TRUE(r.driver.completed) << r.driver.message;
    EXPECT_TRUE(r.changes.empty());
    // The strain stays on the fixed reference (σ_0, T_amb, ξ = 1):
    // ε = (σ − σ_0 − Ω(0 − 1) − Θ(T − T_amb))/E = −ε_L − Θ·70/E.
    const double strain = -kM.max_recoverable_strain - kM.thermal_coefficient_mpa_per_c * 70.0 / kM.youngs_modulus_mpa;
    for (std::size_t i = 0; i < r.t.size(); ++i) {
      EXPECT_EQ(r.xi[i], 0.0) << "t = " << r.t[i];
      EXPECT_NEAR(r.strain[i], strain, 1e-15);
    }
  }
}

TEST(InitialStateMaterialPoint, HeatingFromInsideTheABandContinuesTheColdBranch) {
  // T = 50 → 64.5 °C at 1 °C/s: τ_A = 40 + t, M→A from t = 0 to τ_A = A_f (t = 9 s).
  for (const auto variant : {KineticsVariant::modified, KineticsVariant::original}) {
    const auto r = simulation::simulate(material_point({0.0, 14.5}, {50.0, 64.5}, kSigma), variant);
    ASSERT_TRUE(r.driver.completed) << r.driver.message;
    ASSERT_EQ(r.changes.size(), 2u) << models::to_string(variant);
    const models::ProcessChange& start = start_change(r);
    EXPECT_EQ(start.to, TransformationProcess::martensite_to_austenite);
    EXPECT_DOUBLE_EQ(start.xi_before, heating_xi(40.0, 1.0));
    EXPECT_NEAR(start.xi_after, start.xi_before, 1e-15);  // continuous, both variants
    EXPECT_NEAR(start.memory_after, 1.0, 1e-15);          // ξ_M of the branch from cold
    EXPECT_EQ(r.changes[1].to, TransformationProcess::none);
    EXPECT_NEAR(r.changes[1].t, 9.0, 1e-9);
    EXPECT_LT(max_xi_error(r, [](double T, double s) { return heating_xi(tau_a(T, s), 1.0); }), 1e-7);
  }
}

TEST(InitialStateMaterialPoint, CoolingFromInsideTheABandHoldsTheFraction) {
  // T = 50 → 40 °C: nothing transforms (τ_M stays above M_s), ξ stays where the rule put it.
  for (const auto variant : {KineticsVariant::modified, KineticsVariant::original}) {
    const auto r = simulation::simulate(material_point({0.0, 10.0}, {50.0, 40.0}, kSigma), variant);
    ASSERT_TRUE(r.driver.completed) << r.driver.message;
    EXPECT_TRUE(r.changes.empty());
    for (std::size_t i = 0; i < r.t.size(); ++i) {
      EXPECT_DOUBLE_EQ(r.xi[i], heating_xi(40.0, 1.0));
      EXPECT_EQ(r.process[i], 0);
    }
  }
}

TEST(InitialStateMaterialPoint, FromHotInsideTheMBandContinuesTheHotBranch) {
  // T = 30 → 20 °C: τ_M = 12.75 − t, A→M from t = 0 to τ_M = M_f (t = 3.75 s).
  for (const auto variant : {KineticsVariant::modified, KineticsVariant::original}) {
    const auto r = simulation::simulate(
        material_point({0.0, 10.0}, {30.0, 20.0}, kSigma, {.rule = InitialPhaseRule::from_hot}), variant);
    ASSERT_TRUE(r.driver.completed) << r.driver.message;
    ASSERT_EQ(r.changes.size(), 2u);
    const models::ProcessChange& start = start_change(r);
    EXPECT_EQ(start.to, TransformationProcess::austenite_to_martensite);
    EXPECT_DOUBLE_EQ(start.xi_before, cooling_xi(12.75, 0.0));
    EXPECT_NEAR(start.xi_after, start.xi_before, 1e-15);
    EXPECT_NEAR(start.memory_after, 0.0, 1e-15);
    EXPECT_NEAR(r.changes[1].t, 3.75, 1e-9);
    EXPECT_LT(max_xi_error(r, [](double T, double s) { return cooling_xi(tau_m(T, s), 0.0); }), 1e-7);
    EXPECT_EQ(r.xi.back(), 1.0);
  }
}

TEST(InitialStateMaterialPoint, ExplicitFractionAndHistory) {
  const double phase = 1.0 + std::cos(kPi * 5.5 / 14.5);  // 1 + cos(a_A(τ_A − A_s)) at τ_A = 40
  const double xi_m = 2.0 * 0.3 / phase;                   // the heating branch through ξ = 0.3
  for (const auto variant : {KineticsVariant::modified, KineticsVariant::original}) {
    // history = heating: both variants continue that branch.
    const auto r = simulation::simulate(
        material_point({0.0, 14.5}, {50.0, 64.5}, kSigma,
                       {.rule = InitialPhaseRule::given, .xi = 0.3, .history = InitialHistory::heating}),
        variant);
    ASSERT_TRUE(r.driver.completed) << r.driver.message;
    const models::ProcessChange& start = start_change(r);
    EXPECT_EQ(start.xi_before, 0.3);
    EXPECT_NEAR(start.xi_after, 0.3, 1e-15);
    EXPECT_NEAR(start.memory_after, xi_m, 1e-14);
    EXPECT_LT(max_xi_error(r, [&](double T, double s) { return heating_xi(tau_a(T, s), xi_m); }), 1e-7);
  }
  // history = rest (the default): the modified model enters M→A
  // continuously; the original one begins a new heating at ξ = 0.3, so
  // ξ_M = 0.3 and ξ jumps to 0.15·(1 + cos) (MODEL.md §1.5).
  const InitialPhase rest{.rule = InitialPhaseRule::given, .xi = 0.3};
  const auto modified = simulation::simulate(material_point({0.0, 14.5}, {50.0, 64.5}, kSigma, rest),
                                             KineticsVariant::modified);
  EXPECT_NEAR(start_change(modified).xi_after, 0.3, 1e-15);
  const auto original = simulation::simulate(material_point({0.0, 14.5}, {50.0, 64.5}, kSigma, rest),
                                             KineticsVariant::original);
  const models::ProcessChange& jump = start_change(original);
  EXPECT_EQ(jump.xi_before, 0.3);
  EXPECT_NEAR(jump.xi_after, 0.15 * phase, 1e-15);
  EXPECT_EQ(jump.memory_after, 0.3);
}

// --------------------------------------------------------------- actuator ---

TEST(InitialStateActuator, HotAmbientStartsAusteniticAndMovesOnlyElastically) {
  // T_amb = 70 °C, σ_0 = 150 MPa: τ_A = 59.1 °C ≥ A_f.
  for (const auto variant : {KineticsVariant::modified, KineticsVariant::original}) {
    const auto idle = simulation::simulate(actuator(70.0, 0.0, 2.0), variant);
    ASSERT_TRUE(idle.driver.completed) << idle.driver.message;
    EXPECT_TRUE(idle.changes.empty());
    for (std::size_t i = 0; i < idle.t.size(); ++i) {
      EXPECT_EQ(idle.xi[i], 0.0);
      EXPECT_EQ(idle.theta[i], 0.0);     // at rest at its initial equilibrium …
      EXPECT_EQ(idle.sigma[i], 150.0);   // … which carries the preload
    }
    // 3 V heats the austenitic wire to ≈ 108.6 °C: no transformation, θ
    // follows the elastic statics K R² θ = R A_w (−E Rθ/L_w + Θ(T − T_0))·10⁶.
    const auto heated = simulation::simulate(actuator(70.0, 3.0, 40.0), variant);
    ASSERT_TRUE(heated.driver.completed) << heated.driver.message;
    EXPECT_TRUE(heated.changes.empty());
    for (double xi : heated.xi) EXPECT_EQ(xi, 0.0);
    const models::PlantParameters p = actuator(70.0, 3.0, 40.0).parameters;
    const double a_w = models::derive(p).wire_area * 1e6;
    const double per_degree = a_w * kM.thermal_coefficient_mpa_per_c /
                              (p.rig.pulley_radius * (p.rig.spring_stiffness + a_w * kM.youngs_modulus_mpa / p.wire.length));
    EXPECT_NEAR(heated.theta.back(), per_degree * (heated.temperature.back() - 70.0), 1e-8);
    EXPECT_GT(heated.temperature.back(), 100.0);
  }
}

TEST(InitialStateActuator, StartInsideTheABand) {
  // T_amb = 52 °C: τ_A = 52 − 150/13.8 = 41.13 °C, inside the A band.
  const double xi0 = heating_xi(52.0 - 150.0 / 13.8, 1.0);
  for (const auto variant : {KineticsVariant::modified, KineticsVariant::original}) {
    // At rest (0 V): no process, ξ held, the pulley does not move.
    const auto idle = simulation::simulate(actuator(52.0, 0.0, 2.0), variant);
    ASSERT_TRUE(idle.driver.completed) << idle.driver.message;
    EXPECT_TRUE(idle.changes.empty());
    for (std::size_t i = 0; i < idle.t.size(); ++i) {
      EXPECT_DOUBLE_EQ(idle.xi[i], xi0);
      EXPECT_EQ(idle.theta[i], 0.0);
    }
    // Heating (2 V): M→A on the first step, ξ continuous, then θ grows.
    const auto heated = simulation::simulate(actuator(52.0, 2.0, 2.0), variant);
    ASSERT_TRUE(heated.driver.completed) << heated.driver.message;
    const models::ProcessChange& start = start_change(heated);
    EXPECT_EQ(start.to, TransformationProcess::martensite_to_austenite);
    EXPECT_DOUBLE_EQ(start.xi_before, xi0);
    EXPECT_NEAR(start.xi_after, xi0, 1e-15);
    EXPECT_NEAR(heated.sigma.front(), 150.0, 1e-9);  // re-solved on the M→A branch
    EXPECT_LT(heated.xi.back(), xi0);
    EXPECT_GT(heated.theta.back(), 0.0);
  }
}

TEST(InitialStateActuator, PrescribedHotTemperatureStartsAtRestAusteniticAtItsOwnTemperature) {
  // T_p = 70 °C held, T_amb = 20 °C: the start is (θ = 0, σ = σ_0, T_0 = 70 °C, ξ = 0).
  simulation::Scenario s = actuator(20.0, 0.0, 2.0);
  s.drive = models::ThermalDrive::prescribed_temperature;
  s.temperature_c = models::InputProfile::constant(70.0);
  EXPECT_EQ(simulation::initial_temperature_c(s), 70.0);
  for (const auto variant : {KineticsVariant::modified, KineticsVariant::original}) {
    const auto r = simulation::simulate(s, variant);
    ASSERT_TRUE(r.driver.completed) << r.driver.message;
    EXPECT_TRUE(r.changes.empty());
    for (std::size_t i = 0; i < r.t.size(); ++i) {
      EXPECT_EQ(r.xi[i], 0.0);
      EXPECT_EQ(r.theta[i], 0.0);
      EXPECT_EQ(r.sigma[i], 150.0);
    }
  }
}

TEST(InitialStateActuator, ColdStartIsTheOldStart) {
  // T_amb = 20 °C: ξ = 1, the state every run started from before.
  const models::WireActuator plant(models::PlantParameters{}, KineticsVariant::modified);
  EXPECT_EQ(plant.initial_temperature_c(), 20.0);
  EXPECT_EQ(plant.initial_kinetics().xi, 1.0);
  EXPECT_EQ(plant.initial_kinetics().state, models::KineticsState{});
  EXPECT_EQ(plant.constitutive_stress(0.0, 20.0, 1.0), 150.0);
}

TEST(InitialStateActuator, ClosedLoopStartsFromTheRuleToo) {
  // T_amb = 70 °C: the closed loop's plant starts austenitic (ξ = 0) at
  // θ = 0; with from_hot at T_amb = 40 °C (between the bands at σ_0) too,
  // while the default there is martensite.
  simulation::ClosedLoopSettings s;
  s.t_end_s = 0.5;
  s.gains = simulation::default_gains();
  models::PlantParameters p;
  p.rig.ambient_temperature_c = 70.0;
  const simulation::ClosedLoopResult hot = simulation::simulate_closed_loop(p, KineticsVariant::modified, s);
  ASSERT_TRUE(hot.trajectory.driver.completed) << hot.trajectory.driver.message;
  EXPECT_EQ(hot.trajectory.xi.front(), 0.0);
  EXPECT_EQ(hot.trajectory.theta.front(), 0.0);
  EXPECT_EQ(simulation::to_record(hot, s, "hot").attributes.at("initial_xi"), "0.0");
  p.rig.ambient_temperature_c = 40.0;
  EXPECT_EQ(simulation::simulate_closed_loop(p, KineticsVariant::modified, s).trajectory.xi.front(), 1.0);
  s.initial_phase.rule = InitialPhaseRule::from_hot;
  const simulation::ClosedLoopResult warm = simulation::simulate_closed_loop(p, KineticsVariant::modified, s);
  EXPECT_EQ(warm.trajectory.xi.front(), 0.0);
  EXPECT_EQ(simulation::to_record(warm, s, "warm").attributes.at("initial_phase_rule"), "from_hot");
}

// ----------------------------------------------------- the [initial] table ---

TEST(InitialTable, ReadsPhaseXiAndHistory) {
  const auto parse = [](const std::string& initial) {
    return simulation::parse_scenario(
        "name = \"s\"\nkind = \"material_point\"\nt_end = 1.0\n[temperature]\ntimes = [0]\n"
        "values = [50]\n[stress]\ntimes = [0]\nvalues = [138]\n" + initial, "s.toml", ".");
  };
  EXPECT_EQ(parse("").initial.rule, InitialPhaseRule::from_cold);
  EXPECT_EQ(parse("[initial]\nphase = \"from_hot\"\n").initial.rule, InitialPhaseRule::from_hot);
  const simulation::Scenario g = parse("[initial]\nxi = 0.3\nhistory = \"cooling\"\n");
  EXPECT_EQ(g.initial.rule, InitialPhaseRule::given);
  EXPECT_EQ(g.initial.xi, 0.3);
  EXPECT_EQ(g.initial.history, InitialHistory::cooling);
  EXPECT_EQ(parse("[initial]\nxi = 1\n").initial.history, InitialHistory::rest);
}

TEST(InitialTable, BadTablesNameFileKeyAndWhatIsAllowed) {
  EXPECT_NE(initial_table_problem("[initial]\nphase = \"warm\"\n").find("s.toml: initial.phase"), std::string::npos);
  EXPECT_NE(initial_table_problem("[initial]\nphase = \"warm\"\n").find("from_hot"), std::string::npos);
  EXPECT_NE(initial_table_problem("[initial]\nphase = \"from_hot\"\nxi = 0.5\n").find("initial.xi: give either phase or xi"),
            std::string::npos);
  EXPECT_NE(initial_table_problem("[initial]\nhistory = \"heating\"\n").find("initial.history: only with an explicit xi"),
            std::string::npos);
  EXPECT_NE(initial_table_problem("[initial]\nxi = 1.5\n").find("initial.xi: must be in [0.0, 1.0]"), std::string::npos);
  EXPECT_NE(initial_table_problem("[initial]\nxi = 0.5\nhistory = \"up\"\n").find("initial.history"), std::string::npos);
  EXPECT_NE(initial_table_problem("[initial]\nfraction = 0.5\n").find("initial.fraction: unknown key"), std::string::npos);
  // An explicit ξ that contradicts the phase the initial state forces.
  const std::string hot = initial_table_problem("[initial]\nxi = 0.5\n", 90.0);
  EXPECT_NE(hot.find("initial.xi: must be 0 there"), std::string::npos) << hot;
  EXPECT_NE(hot.find("A_f = 49.0"), std::string::npos) << hot;
  const std::string cold = initial_table_problem("[initial]\nxi = 0.5\n", 20.0);
  EXPECT_NE(cold.find("initial.xi: must be 1 there"), std::string::npos) << cold;
  EXPECT_EQ(initial_table_problem("[initial]\nxi = 0.0\n", 90.0), "");
  EXPECT_EQ(initial_table_problem("[initial]\nxi = 0.5\n", 50.0), "");
}

// ------------------------------------------------------ the HDF5 record ---

TEST(InitialStateRecord, AttributesReadBackFromTheFileTheBinaryWrote) {
  const fs::path dir = fs::temp_directory_path() / ("smasim_initial_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const auto run = [&](const std::string& name, const std::string& body) {
    std::ofstream(dir / (name + ".toml"))
        << "name = \"" << name << "\"\nkind = \"material_point\"\nvariants = [\"modified\", \"original\"]\n"
        << "t_end = 2.0\n" << body;
    const std::string command = std::string(SMASIM_BINARY) + " run " + (dir / (name + ".toml")).string() +
                                " -o " + (dir / (name + ".h5")).string() + " >/dev/null 2>&1";
    EXPECT_EQ(std::system(command.c_str()), 0) << command;
    return dir / (name + ".h5");
  };
  const fs::path hot = run("hot", "[temperature]\ntimes = [0]\nvalues = [90]\n[stress]\ntimes = [0]\nvalues = [150]\n");
  for (const char* variant : {"modified", "original"}) {
    const io::RunRecord r = io::read_run(hot, std::string("hot/") + variant);
    EXPECT_EQ(r.attributes.at("initial_phase_rule"), "from_cold");
    EXPECT_EQ(r.attributes.at("initial_history"), "rest");
    EXPECT_EQ(r.attributes.at("initial_xi"), "0.0");
    EXPECT_EQ(r.attributes.at("initial_process"), "none");
    EXPECT_EQ(r.attributes.at("initial_memory"), "0.0");
  }
  const fs::path given = run("given",
                             "[temperature]\ntimes = [0, 2]\nvalues = [50, 52]\n[stress]\ntimes = [0]\n"
                             "values = [138]\n[initial]\nxi = 0.25\nhistory = \"heating\"\n");
  const double xi_m = 2.0 * 0.25 / (1.0 + std::cos(kPi * 5.5 / 14.5));
  for (const char* variant : {"modified", "original"}) {
    const io::RunRecord r = io::read_run(given, std::string("given/") + variant);
    EXPECT_EQ(r.attributes.at("initial_phase_rule"), "given");
    EXPECT_EQ(r.attributes.at("initial_history"), "heating");
    EXPECT_EQ(r.attributes.at("initial_xi"), "0.25");
    EXPECT_EQ(r.attributes.at("initial_process"), "MA");
    EXPECT_NEAR(std::stod(r.attributes.at("initial_memory")), xi_m, 1e-14);
  }
  fs::remove_all(dir);
}

// ---------------------------------------------------------- compare / fit ---

TEST(InitialStateRegression, AHotFirstRowStartsAustenitic) {
  // A protocol that starts hot: 140 → 30 → 140 °C at 150 MPa on the
  // synthetic dataset's material (A_f = 88 °C: τ_A = 123 °C at the first row).
  io::MeasuredTest t;
  t.name = "hot_start";
  t.source = "hot_start.txt";
  t.nominal_stress_mpa = 150.0;
  std::vector<double> temperature;
  for (int i = 0; i <= 110; ++i) temperature.push_back(140.0 - i);
  for (int i = 1; i <= 110; ++i) temperature.push_back(30.0 + i);
  t.columns[io::Quantity::temperature] = temperature;
  t.columns[io::Quantity::strain] = std::vector<double>(temperature.size(), 0.0);
  t.line.resize(temperature.size());
  const models::PlantParameters p = validation::synthetic_isobaric_parameters();
  const validation::IsobaricSimulation s = validation::simulate_isobaric(t, p, {});
  ASSERT_TRUE(s.completed()) << s.driver.message;
  EXPECT_EQ(s.xi.front(), 0.0);
  EXPECT_EQ(s.initial_xi, 0.0);
  // The first temperature change cools: the rule is from_hot, whose
  // austenite plateau this start is on (no note).
  EXPECT_EQ(s.initial_phase_rule, models::InitialPhaseRule::from_hot);
  EXPECT_TRUE(s.start_note.empty()) << s.start_note;
  EXPECT_NEAR(s.xi[110], 1.0, 1e-9);  // martensite at 30 °C
  EXPECT_LT(s.xi.back(), 1e-9);       // austenite again at 140 °C
  // Cooling from austenite first: the first event is A→M, not M→A.
  const validation::TestComparison c = validation::compare_test(t, p, {}, 0.0, "given");
  const io::RunRecord rec = validation::to_record(c, "tests/hot_start");
  EXPECT_EQ(rec.attributes.at("initial_phase_rule"), "from_hot");
  EXPECT_NE(rec.attributes.at("initial_phase_source").find("cools"), std::string::npos);
  EXPECT_EQ(rec.attributes.at("initial_xi"), "0.0");
  EXPECT_EQ(rec.attributes.at("initial_process"), "none");
  // Forced from_cold (initial_phase in the description): the same xi = 0
  // above the A band, noted as off that rule's martensite plateau.
  t.initial_phase = io::InitialPhaseChoice::from_cold;
  const validation::IsobaricSimulation cold = validation::simulate_isobaric(t, p, {});
  EXPECT_EQ(cold.initial_xi, 0.0);
  EXPECT_NE(cold.start_note.find("starts austenitic"), std::string::npos) << cold.start_note;
  EXPECT_EQ(cold.strain_model, s.strain_model);  // above every band the two rules agree
}
