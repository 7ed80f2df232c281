// Tanaka (1986) exponential kinetics (models/tanaka_kinetics.h,
// models/README.md): the branches against Tanaka's formulas in T and σ,
// the transformations start at Liang's band edges, ξ is continuous at
// every mode change of every continuous law on the minor-loop sequences
// (MODEL.md §6), and every jump of the original treatments is in the event
// table.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "models/tanaka_kinetics.h"
#include "solver/hybrid_driver.h"
#include "simulation/scenario.h"
#include "simulation/simulation.h"

namespace fs = std::filesystem;
using namespace smasim;
using models::KineticsVariant;

namespace {

const fs::path kScenarios = fs::path(SMASIM_SOURCE_DIR) / "data/scenarios";

simulation::SimulationResult run(const std::string& scenario, KineticsVariant v) {
  const simulation::Scenario s = simulation::load_scenario(kScenarios / (scenario + ".toml"));
  simulation::SimulationResult r = simulation::simulate(s, v);
  EXPECT_TRUE(r.driver.completed) << scenario << " " << to_string(v) << ": " << r.driver.message;
  return r;
}

}  // namespace

// The formulas, in T and σ: cooling ξ = 1 − exp[a_M(M_s − T) + b_M σ],
// heating ξ = exp[a_A(A_s − T) + b_A σ], a_M = ln(0.01)/(M_s − M_f),
// b_M = a_M/C_M, a_A = ln(0.01)/(A_s − A_f), b_A = a_A/C_A.
TEST(TanakaKinetics, BranchesAreTanakasExponentials) {
  const models::MaterialParameters m;
  const models::TanakaKinetics k(m, KineticsVariant::tanaka);
  const double a_m = std::log(0.01) / (m.martensite_start_c - m.martensite_finish_c);
  const double a_a = std::log(0.01) / (m.austenite_start_c - m.austenite_finish_c);
  const double b_m = a_m / m.stress_influence_m_mpa_per_c, b_a = a_a / m.stress_influence_a_mpa_per_c;
  for (const double sigma : {0.0, 150.0, 300.0}) {
    for (double T = 0.0; T <= 100.0; T += 2.5) {
      models::KineticsState heating, cooling;
      heating.process = models::TransformationProcess::martensite_to_austenite;
      heating.xi_m = 1.0;
      cooling.process = models::TransformationProcess::austenite_to_martensite;
      cooling.xi_a = 0.0;
      const double xi_a = T >= m.austenite_start_c + sigma / m.stress_influence_a_mpa_per_c
                              ? std::exp(a_a * (m.austenite_start_c - T) + b_a * sigma)
                              : 1.0;
      const double xi_m = T <= m.martensite_start_c + sigma / m.stress_influence_m_mpa_per_c
                              ? 1.0 - std::exp(a_m * (m.martensite_start_c - T) + b_m * sigma)
                              : 0.0;
      EXPECT_NEAR(k.branch(heating, T, sigma).xi, xi_a, 1e-13) << T << " " << sigma;
      EXPECT_NEAR(k.branch(cooling, T, sigma).xi, xi_m, 1e-13) << T << " " << sigma;
    }
  }
  // 1 % left at the nominal finish temperatures (τ = A_f, M_f).
  EXPECT_NEAR(k.heating_branch(m.austenite_finish_c, 1.0).xi, 0.01, 1e-15);
  EXPECT_NEAR(k.cooling_branch(m.martensite_finish_c, 0.0).xi, 0.99, 1e-15);
}

// Isobaric at 150 MPa (data/scenarios/minor_isobaric.toml): M→A starts at
// τ_A = A_s and A→M at τ_M = M_s, the same events at the same times as
// Liang's, for both treatments.
TEST(TanakaKinetics, TransformationsStartAtLiangsBandEdges) {
  const auto liang = run("minor_isobaric", KineticsVariant::modified);
  ASSERT_GE(liang.changes.size(), 5u);
  for (const KineticsVariant v : {KineticsVariant::tanaka, KineticsVariant::tanaka_original}) {
    const auto tanaka = run("minor_isobaric", v);
    ASSERT_GE(tanaka.changes.size(), 5u);
    for (const std::size_t i : {std::size_t{0}, std::size_t{4}}) {
      EXPECT_EQ(tanaka.changes[i].cause, liang.changes[i].cause) << i;
      EXPECT_EQ(tanaka.changes[i].to, liang.changes[i].to) << i;
      EXPECT_NEAR(tanaka.changes[i].t, liang.changes[i].t, 1e-9) << to_string(v) << " change " << i;
    }
    EXPECT_EQ(tanaka.changes[0].cause, "tau_A-A_s");
    EXPECT_EQ(tanaka.changes[4].cause, "tau_M-M_s");
  }
}

// |Δξ| ≤ 1e-9 at every mode change of every continuous law, on both
// minor-loop sequences, in the event table and in the before/after rows.
TEST(TanakaKinetics, ContinuousLawsAreContinuousOnTheMinorLoops) {
  for (const char* scenario : {"minor_isobaric", "minor_actuator"}) {
    for (const KineticsVariant v : {KineticsVariant::modified, KineticsVariant::tanaka}) {
      const auto r = run(scenario, v);
      EXPECT_GE(r.changes.size(), 8u) << scenario;
      for (const models::ProcessChange& c : r.changes)
        EXPECT_LE(std::abs(c.xi_after - c.xi_before), 1e-9) << scenario << " " << to_string(v) << " t " << c.t;
      for (std::size_t i = 0; i + 1 < r.t.size(); ++i)
        if (r.row_kind[i] == static_cast<int>(solver::RowKind::before_event)) {
          EXPECT_LE(std::abs(r.xi[i + 1] - r.xi[i]), 1e-9) << scenario << " " << to_string(v) << " t " << r.t[i];
        }
    }
  }
}

// Every jump of ξ in the trajectory of the original treatments is a
// before/after row pair with an event-table row of the same t and the same
// jump, every event has its pair, and there are jumps to find (MODEL.md
// §6: re-heating inside the A band).
TEST(TanakaKinetics, OriginalTreatmentsLogEveryJump) {
  for (const char* scenario : {"minor_isobaric", "minor_actuator"}) {
    for (const KineticsVariant v : {KineticsVariant::original, KineticsVariant::tanaka_original}) {
      const auto r = run(scenario, v);
      double largest_jump = 0.0;
      std::size_t pairs = 0;
      for (std::size_t i = 0; i + 1 < r.t.size(); ++i) {
        if (r.row_kind[i] != static_cast<int>(solver::RowKind::before_event)) continue;
        ++pairs;
        ASSERT_EQ(r.row_kind[i + 1], static_cast<int>(solver::RowKind::after_event));
        const double jump = r.xi[i + 1] - r.xi[i];
        largest_jump = std::max(largest_jump, std::abs(jump));
        // The before row is the integrator's state, the event's ξ_before
        // the same state projected onto the constraints (within the
        // integration error); ξ after is the same value.
        bool logged = false;
        for (const models::ProcessChange& c : r.changes)
          logged = logged || (c.t == r.t[i] && std::abs(c.xi_after - r.xi[i + 1]) <= 1e-12 &&
                              std::abs((c.xi_after - c.xi_before) - jump) <= 1e-6);
        EXPECT_TRUE(logged) << scenario << " " << to_string(v) << ": jump " << jump << " at t "
                            << r.t[i] << " not in the event table";
      }
      EXPECT_EQ(pairs, r.changes.size()) << scenario << " " << to_string(v);
      EXPECT_GT(largest_jump, 0.01) << scenario << " " << to_string(v);
    }
  }
}
