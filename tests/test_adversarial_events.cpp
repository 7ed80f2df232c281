// Adversarial event cases (issue 6, item 1): the scenario files in
// data/scenarios/adversarial/ run on every integrator — ida, cvode, dopri5
// and rosenbrock4 at rtol 1e-8, rk4 at the paper's step 0.05 s and at 1 ms —
// and the process-change log (SimulationResult::changes, MODEL.md §1.7) is
// checked against the sequence derived by hand in each test's comment.
//
// Where an integrator cannot meet the derived sequence the test asserts what
// the run says instead (a failed run with its message, a missing event and
// the ξ it leaves), so that a change in behaviour is noticed either way.
//
// Notation: A band = A_s ≤ τ_A < A_f, M band = M_f < τ_M ≤ M_s (MODEL.md
// §1.4–1.5), τ_A = T − σ/C_A, τ_M = T − σ/C_M; defaults (MODEL.md §5):
// A_s = 34.5, A_f = 49, M_s = 18.4, M_f = 9 °C, C_A = 13.8, C_M = 8 MPa/°C.
// σ = 138 MPa makes σ/C_A = 10 and σ/C_M = 17.25 exact in binary, so the
// band edges are T = 44.5 and 59 (A), 35.65 and 26.25 (M) with
// τ − edge == 0.0 exactly there.
//
// Set SMASIM_ADVERSARIAL_DUMP=1 to print every run's log.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "io/hdf5_file.h"
#include "models/liang_kinetics.h"
#include "models/parameters.h"
#include "models/process_change.h"
#include "simulation/scenario.h"
#include "simulation/simulation.h"

using namespace smasim;
namespace fs = std::filesystem;
using models::KineticsVariant;
using P = models::TransformationProcess;
using simulation::SimulationResult;

namespace {

const fs::path kDir = fs::path(SMASIM_SOURCE_DIR) / "data" / "scenarios" / "adversarial";
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// ---------------------------------------------------------------------------
// Integrators

struct Integrator {
  std::string label;  ///< gtest parameter name
  std::string name;   ///< [solver] name
  double rtol = 1e-8;
  double atol = 1e-10;
  double step = 0.05;  ///< rk4 only
  /// How far an event time may lie from the exact one on a material point,
  /// whose T and σ every integrator reproduces exactly (constant rates):
  /// the root finder's resolution (SUNDIALS ~100 u t; rk4's bisection 1e-10 s;
  /// dopri5 and rosenbrock4 4 ulp), except rk4 at 1 ms, where 10⁵ steps
  /// accumulate round-off in T and σ (about 1e-8 s after 200 s, see
  /// simultaneous_handover).
  double material_point_time_tol = 1e-9;
};

const Integrator kIda{"ida", "ida"};
const Integrator kCvode{"cvode", "cvode"};
const Integrator kDopri5{"dopri5", "dopri5"};
const Integrator kRk4{"rk4", "rk4"};
const Integrator kRk4Small{"rk4_1ms", "rk4", 1e-8, 1e-10, 1e-3, 1e-7};
const Integrator kRosenbrock4{"rosenbrock4", "rosenbrock4"};
const std::vector<Integrator> kEvery = {kIda, kCvode, kDopri5, kRk4, kRk4Small, kRosenbrock4};
// "Loose" tolerance, for the double crossing.
const Integrator kIdaLoose{"ida_rtol1e3", "ida", 1e-3, 1e-6};
const Integrator kCvodeLoose{"cvode_rtol1e3", "cvode", 1e-3, 1e-6};
const Integrator kDopri5Loose{"dopri5_rtol1e3", "dopri5", 1e-3, 1e-6};

std::string label(const testing::TestParamInfo<Integrator>& info) { return info.param.label; }

// gtest prints parameters of failed tests; the label says it all.
void PrintTo(const Integrator& in, std::ostream* os) { *os << in.label; }

simulation::Scenario load(const std::string& file, const Integrator& in) {
  simulation::Scenario s = simulation::load_scenario(kDir / file);
  s.solver.name = in.name;
  s.solver.relative_tolerance = in.rtol;
  s.solver.absolute_tolerance = in.atol;
  s.solver.fixed_step_s = in.step;
  return s;
}

void dump(const std::string& what, const SimulationResult& r) {
  if (!std::getenv("SMASIM_ADVERSARIAL_DUMP")) return;
  std::printf("%s: %s %s\n", what.c_str(), r.driver.completed ? "completed" : "FAILED",
              r.driver.message.c_str());
  for (const models::ProcessChange& c : r.changes)
    std::printf("  t = %.17g  %-22s %s -> %s  xi %.17g -> %.17g\n", c.t, c.cause.c_str(),
                std::string(models::to_string(c.from)).c_str(),
                std::string(models::to_string(c.to)).c_str(), c.xi_before, c.xi_after);
  if (!r.xi.empty()) std::printf("  xi(t_end) = %.17g\n", r.xi.back());
}

SimulationResult run(const std::string& file, const Integrator& in, KineticsVariant v) {
  const SimulationResult r = simulation::simulate(load(file, in), v);
  dump(file + " " + in.label + " " + std::string(models::to_string(v)), r);
  return r;
}

// ---------------------------------------------------------------------------
// Expected sequences

struct Change {
  double t;
  std::vector<std::string> causes;  ///< any of these is accepted (simultaneous indicators)
  P from, to;
  double xi_after = kNaN;  ///< checked when given
};

std::string describe(const std::vector<models::ProcessChange>& changes) {
  std::string s;
  for (const auto& c : changes)
    s += "\n  t = " + std::to_string(c.t) + " " + c.cause + " " +
         std::string(models::to_string(c.from)) + "->" + std::string(models::to_string(c.to));
  return s.empty() ? " (none)" : s;
}

/// The log equals `expected` change by change: processes exactly, cause one
/// of those allowed, time within `time_tol`, ξ after within `xi_tol`; ξ is
/// continuous at every change (no jump in either variant in these cases: every
/// process starts at a band edge or with the memory that makes it continuous).
void expect_sequence(const std::vector<models::ProcessChange>& got,
                     const std::vector<Change>& expected, double time_tol, double xi_tol = 1e-9) {
  ASSERT_EQ(got.size(), expected.size()) << "log:" << describe(got);
  for (std::size_t i = 0; i < got.size(); ++i) {
    const auto& g = got[i];
    const auto& e = expected[i];
    SCOPED_TRACE("change " + std::to_string(i) + " (" + g.cause + " at t = " + std::to_string(g.t) + ")");
    EXPECT_EQ(g.from, e.from);
    EXPECT_EQ(g.to, e.to);
    EXPECT_NE(std::find(e.causes.begin(), e.causes.end(), g.cause), e.causes.end()) << g.cause;
    EXPECT_NEAR(g.t, e.t, time_tol);
    if (!std::isnan(e.xi_after)) {
      EXPECT_NEAR(g.xi_after, e.xi_after, xi_tol);
    }
    EXPECT_NEAR(g.xi_after, g.xi_before, 1e-9) << "xi jumped";
  }
}

/// Joins changes less than `gap` apart into one (p → q, q → r becomes
/// p → r with cause "c1,c2"): two crossings located a few ulp apart that
/// are one instant in exact arithmetic.
std::vector<models::ProcessChange> merge_instants(const std::vector<models::ProcessChange>& in,
                                                  double gap) {
  std::vector<models::ProcessChange> out;
  for (const auto& c : in) {
    if (!out.empty() && c.t - out.back().t <= gap && c.from == out.back().to) {
      out.back().to = c.to;
      out.back().cause += "," + c.cause;
      out.back().xi_after = c.xi_after;
      out.back().memory_after = c.memory_after;
      if (out.back().to == out.back().from) out.pop_back();
    } else {
      out.push_back(c);
    }
  }
  return out;
}

const models::MaterialParameters kM;  // MODEL.md §5 defaults, as parameters = "default"
const double kAA = std::numbers::pi / (kM.austenite_finish_c - kM.austenite_start_c);  // a_A

}  // namespace

// ===========================================================================
// 1. A run that starts exactly on a band edge
//
// start_on_band_edge.toml: material point, σ = 138 MPa, T_p = 44.5 + t °C
// (t ≤ 20 s). At t = 0: g1 = τ_A − A_s = 44.5 − 10 − 34.5 = 0.0 exactly,
// so SUNDIALS will not report it (a root function exactly 0 at the start
// is inactive). The start's own re-evaluation must select the process:
// A_s ≤ τ_A (sign 0 counts as inside, MODEL.md §1.5), s_A = T' − σ'/C_A
// = 1 > 0, ξ = 1 > 0 ⇒ M→A at t = 0 with ξ_M = 2ξ/(1 + cos 0) = 1 (cause
// "start"). M→A then runs on ξ = (1 + cos(a_A (T − 44.5)))/2 until
// τ_A = A_f: T = 59 at t = 14.5 s, where g2 rises (MA → none, ξ = 0).
// Original model: the same (heating began at ξ = 1, so ξ_M = 1).
//   t = 0     start      none → MA   ξ 1
//   t = 14.5  tau_A-A_f  MA → none   ξ 0
// Every integrator meets it.
class StartOnBandEdge : public testing::TestWithParam<Integrator> {};

TEST_P(StartOnBandEdge, MaterialPointSelectsMAAtTheStartAndFinishesAtAf) {
  for (const KineticsVariant v : {KineticsVariant::modified, KineticsVariant::original}) {
    SCOPED_TRACE(std::string(models::to_string(v)));
    const SimulationResult r = run("start_on_band_edge.toml", GetParam(), v);
    ASSERT_TRUE(r.driver.completed) << r.driver.message;
    expect_sequence(r.changes,
                    {{0.0, {"start"}, P::none, P::martensite_to_austenite, 1.0},
                     {14.5, {"tau_A-A_f"}, P::martensite_to_austenite, P::none, 0.0}},
                    GetParam().material_point_time_tol);
    // ξ on the heating branch of MODEL.md §1.4 at every row while M→A runs.
    for (std::size_t i = 0; i < r.t.size(); ++i) {
      if (r.t[i] > 14.5) break;
      const double expected = 0.5 * (1.0 + std::cos(kAA * (r.temperature[i] - 44.5)));
      EXPECT_NEAR(r.xi[i], expected, 1e-8) << "t = " << r.t[i];
    }
  }
}

// start_on_band_edge_actuator.toml: the actuator, T_amb moved to exactly
// A_s + σ_0/C_A (edge_start_params.toml), 3 V from t = 0. At the initial
// equilibrium θ = ω = 0, σ = σ_0, T = T_amb: g1 = 0.0 exactly, s_A = T'_0
// (C_A − Θ) > 0 (T'_0 ≈ 19 °C/s) ⇒ M→A at t = 0 ("start", ξ_M = 1). M→A
// runs while the wire heats towards T_ss = T_amb + 9/16·(88.6 − 20) ≈ 84 °C;
// it ends at τ_A = A_f with ξ = 0, near T ≈ 64 °C (MODEL.md §6: ξ = 0 at
// 63.9 °C, σ ≈ 206 MPa quasi-statically), which the thermal lag
// T(t) = T_ss − (T_ss − T_amb) e^{−t/2 s} puts at t ≈ 1.3 s; the pulley's
// lag raises σ at the end a little, so t ∈ [1.2, 1.6] s. Reference time:
// dopri5 at rtol 1e-11. Original: the same (heating from ξ = 1).
//   t = 0       start      none → MA
//   t ≈ 1.430   tau_A-A_f  MA → none   ξ 0
// Every integrator meets it. (Until the driver re-initialised after every
// root, IDA and CVODE did not: the start's algebraic re-solve in M→A leaves
// σ = σ_0 + 6e-12, so g1 = −4.5e-13 at t = 0 is active; it crosses 0 at
// t = 2.5e-14 s without a discrete change, and SUNDIALS' next call found g1
// exactly 0 both at the root and ~1e-21 s after it — g1's resolution,
// 7e-15 °C, is far coarser than what it moves in the time tolerance there —
// and stopped with IDA_ILL_INPUT / CV_ILL_INPUT "Root found at and very near
// t". After a re-initialisation a component at exactly 0 is inactive.)
class StartOnBandEdgeActuator : public testing::TestWithParam<Integrator> {};

TEST_P(StartOnBandEdgeActuator, SelectsMAAtTheStart) {
  static const double t_finish = [] {
    const SimulationResult ref = run("start_on_band_edge_actuator.toml",
                                     {"reference", "dopri5", 1e-11, 1e-13}, KineticsVariant::modified);
    EXPECT_TRUE(ref.driver.completed) << ref.driver.message;
    return ref.changes.size() == 2 ? ref.changes[1].t : kNaN;
  }();
  ASSERT_GT(t_finish, 1.2);
  ASSERT_LT(t_finish, 1.6);
  const Integrator& in = GetParam();
  for (const KineticsVariant v : {KineticsVariant::modified, KineticsVariant::original}) {
    SCOPED_TRACE(std::string(models::to_string(v)));
    const SimulationResult r = run("start_on_band_edge_actuator.toml", in, v);
    ASSERT_FALSE(r.changes.empty());
    EXPECT_EQ(r.changes[0].cause, "start");
    EXPECT_EQ(r.changes[0].t, 0.0);
    EXPECT_EQ(r.changes[0].to, P::martensite_to_austenite);
    ASSERT_TRUE(r.driver.completed) << r.driver.message;
    const double tol = in.label == "rk4" ? 1e-4 : 1e-6;  // rk4 at 0.05 s: its truncation error
    expect_sequence(r.changes,
                    {{0.0, {"start"}, P::none, P::martensite_to_austenite, 1.0},
                     {t_finish, {"tau_A-A_f"}, P::martensite_to_austenite, P::none, 0.0}},
                    tol, 1e-9);
  }
}

// ===========================================================================
// 2. An event immediately after a re-initialisation (and the converse)
//
// breakpoint_before_band_entry.toml: σ = 138 MPa; T_p: 20 °C at t = 0,
// 44.499999999 °C at t_b = 24.499999999 s, 59.000000001 °C at
// t_c = 31.750000001 s, then held. On [t_b, t_c] the slope is
// s = (59.000000001 − 44.499999999)/(31.750000001 − 24.499999999)
//   = 14.500000002/7.250000002 ≈ 2 °C/s.
//   t_b: breakpoint, τ_A < A_s: no change (none stays none).
//   t_b + (44.5 − 44.499999999)/s ≈ t_b + 0.5 ns: g1 rises ⇒ none → MA
//       (0.5 ns after the integrator was re-initialised at t_b).
//   t_b + (59 − 44.499999999)/s ≈ t_c − 0.5 ns: g2 rises ⇒ MA → none, ξ = 0
//       (0.5 ns before the next re-initialisation at t_c, where T_p holds:
//       nothing is admissible, no change).
// Every integrator meets it (rk4 to its 1e-10 s bisection tolerance).
class EventNextToReinitialisation : public testing::TestWithParam<Integrator> {};

TEST_P(EventNextToReinitialisation, BandEntryHalfANanosecondAfterABreakpoint) {
  const double tb = 24.499999999, Tb = 44.499999999, tc = 31.750000001, Tc = 59.000000001;
  const double slope = (Tc - Tb) / (tc - tb);
  const double t_entry = tb + (44.5 - Tb) / slope, t_exit = tb + (59.0 - Tb) / slope;
  ASSERT_GT(t_entry - tb, 4e-10);
  ASSERT_GT(tc - t_exit, 4e-10);
  for (const KineticsVariant v : {KineticsVariant::modified, KineticsVariant::original}) {
    SCOPED_TRACE(std::string(models::to_string(v)));
    const SimulationResult r = run("breakpoint_before_band_entry.toml", GetParam(), v);
    ASSERT_TRUE(r.driver.completed) << r.driver.message;
    // The entry must lie after the breakpoint, the exit before the next one.
    const double tol = std::min(GetParam().material_point_time_tol, 2e-10);
    expect_sequence(r.changes,
                    {{t_entry, {"tau_A-A_s"}, P::none, P::martensite_to_austenite, 1.0},
                     {t_exit, {"tau_A-A_f"}, P::martensite_to_austenite, P::none, 0.0}},
                    tol);
    if (r.changes.size() == 2) {
      EXPECT_GT(r.changes[0].t, tb);
      EXPECT_LE(r.changes[1].t, tc);
    }
  }
}

// ===========================================================================
// 3. Two indicators crossing at the same instant
//
// simultaneous_crossing.toml: σ* = (A_s − M_s)/(1/C_M − 1/C_A)
// = 306.455… MPa, where A_s + σ*/C_A = M_s + σ*/C_M = T* = 56.7069 °C.
// T_p: 20 → 80 °C (t ≤ 60 s), 80 → 20 °C (t ≤ 120 s), 1 °C/s.
// Heating: g4 = τ_M − M_f rises at T = M_f + σ*/C_M = 47.307 (t = 27.307):
//   AM not admissible (s_M = T' > 0, ξ = 1): no change.
//   At T*: g1 (enter A band) and g3 (leave M band) rise together,
//   t = T* − 20 = 36.707 s: none → MA (ξ_M = 1).
//   g2 at T = A_f + σ*/C_A = 71.207, t = 51.207 s: MA → none, ξ = 0.
// Cooling: g2 falls at t = 60 + (80 − 71.207) (A band entered from above,
//   s_A < 0: no change); at T* (t = 60 + 80 − T* = 83.293 s) g1 and g3
//   fall together: the M band is entered, s_M < 0, ξ = 0 < 1 ⇒ none → AM
//   (ξ_A = 0 is continuous at τ_M = M_s); g4 falls at T = 47.307,
//   t = 92.693 s: AM → none, ξ = 1.
// Original: the same (heating / cooling are the directions here).
// The cause names both indicators when the root finder reports them in one
// event; dopri5 and rosenbrock4 (one search, dense_output_events.h) locate
// each root to 4 ulp and may report the one a few ulp earlier alone (dopri5
// did on heating), which leaves the sequence unchanged — the other
// indicator (g3 on heating, g1 on cooling) does not affect it.
class SimultaneousCrossing : public testing::TestWithParam<Integrator> {};

TEST_P(SimultaneousCrossing, BothBandEdgesAtOneInstant) {
  const double sigma = (kM.austenite_start_c - kM.martensite_start_c) /
                       (1.0 / kM.stress_influence_m_mpa_per_c - 1.0 / kM.stress_influence_a_mpa_per_c);
  const double t_star = kM.austenite_start_c + sigma / kM.stress_influence_a_mpa_per_c - 20.0;
  const double t_af = kM.austenite_finish_c + sigma / kM.stress_influence_a_mpa_per_c - 20.0;
  const double t_mf = 60.0 + 80.0 - (kM.martensite_finish_c + sigma / kM.stress_influence_m_mpa_per_c);
  const std::vector<std::string> both = {"tau_A-A_s+tau_M-M_s", "tau_A-A_s", "tau_M-M_s"};
  for (const KineticsVariant v : {KineticsVariant::modified, KineticsVariant::original}) {
    SCOPED_TRACE(std::string(models::to_string(v)));
    const SimulationResult r = run("simultaneous_crossing.toml", GetParam(), v);
    ASSERT_TRUE(r.driver.completed) << r.driver.message;
    expect_sequence(r.changes,
                    {{t_star, both, P::none, P::martensite_to_austenite, 1.0},
                     {t_af, {"tau_A-A_f"}, P::martensite_to_austenite, P::none, 0.0},
                     {140.0 - (t_star + 20.0), both, P::none, P::austenite_to_martensite, 0.0},
                     {t_mf, {"tau_M-M_f"}, P::austenite_to_martensite, P::none, 1.0}},
                    GetParam().material_point_time_tol);
    // The SUNDIALS root finders and rk4's bisection see both at once, except
    // that IDA and CVODE pass the modified kinetics' declared directions
    // (LiangKinetics::indicator_direction; test_root_directions): on heating
    // g3 = τ_M − M_s rises, on cooling g1 = τ_A − A_s falls, and neither can
    // change the process, so only the other one fires.
    const bool ulp_apart = GetParam().name == "dopri5" || GetParam().name == "rosenbrock4";
    const bool directed = v == KineticsVariant::modified && (GetParam().name == "ida" || GetParam().name == "cvode");
    if (!ulp_apart && r.changes.size() == 4) {
      EXPECT_EQ(r.changes[0].cause, directed ? "tau_A-A_s" : "tau_A-A_s+tau_M-M_s");
      EXPECT_EQ(r.changes[2].cause, directed ? "tau_M-M_s" : "tau_A-A_s+tau_M-M_s");
    }
  }
}

// simultaneous_handover.toml: T' = 0.5 °C/s, σ' = 5 MPa/s on one segment,
// so τ_A' = 0.5 − 5/13.8 = 0.1377 > 0 and τ_M' = 0.5 − 5/8 = −0.125 < 0:
// both directions admissible (s_A > 0, s_M < 0). The ramp passes through
// τ_A = A_f and τ_M = M_s at once: σ = (A_f − M_s)/(1/C_M − 1/C_A)
// = 582.455 MPa, T = 91.207 °C, at t* = 110 s (file values to the last digit;
// the two roots lie 1 ulp of t apart).
//   t1 = (A_s − τ_A(0))/τ_A' = 4.684 s: g1 rises ⇒ none → MA (ξ_M = 1).
//   t* = 110 s: M→A reaches ξ = 0 and leaves its band as the M band is
//       entered ⇒ MA → AM with ξ = 0 continuous (ξ_A = 0 at τ_M = M_s).
//   t3 = t* + (M_s − M_f)/0.125 = 185.2 s: g4 falls ⇒ AM → none, ξ = 1.
// Modified model: the instant may be logged as one change MA → AM (cause
// g3, or both) or as MA → none (g2) and none → AM (g3) a few ulp apart; the
// process history is the same, so the log is compared with changes closer
// than 1e-7 s joined (observed: ida and rk4 at 0.05 s log MA → AM at once;
// cvode, dopri5 and rk4 at 1 ms pass through none for 2e-13 … 1.4e-8 s).
// Original model: AM needs cooling (T' < 0), so at t* M→A ends and nothing
// follows: ξ = 0 to the end.
class SimultaneousHandover : public testing::TestWithParam<Integrator> {};

TEST_P(SimultaneousHandover, MAHandsOverToAMAtOneInstant) {
  const simulation::Scenario s = load("simultaneous_handover.toml", GetParam());
  const double T0 = s.temperature_c.values()[0], S0 = s.sigma_mpa.values()[0];
  const double dT = (s.temperature_c.values()[1] - T0) / 200.0, dS = (s.sigma_mpa.values()[1] - S0) / 200.0;
  const double CA = kM.stress_influence_a_mpa_per_c, CM = kM.stress_influence_m_mpa_per_c;
  const double t1 = (kM.austenite_start_c - (T0 - S0 / CA)) / (dT - dS / CA);
  const double t_star = (kM.austenite_finish_c - (T0 - S0 / CA)) / (dT - dS / CA);
  const double t_star_m = (kM.martensite_start_c - (T0 - S0 / CM)) / (dT - dS / CM);
  const double t3 = (kM.martensite_finish_c - (T0 - S0 / CM)) / (dT - dS / CM);
  ASSERT_NEAR(t_star, 110.0, 1e-12);
  ASSERT_NEAR(t_star_m, t_star, 1e-12);  // the same instant by construction
  const double tol = GetParam().material_point_time_tol;
  {
    const SimulationResult r = run("simultaneous_handover.toml", GetParam(), KineticsVariant::modified);
    ASSERT_TRUE(r.driver.completed) << r.driver.message;
    const auto merged = merge_instants(r.changes, 1e-7);
    ASSERT_EQ(merged.size(), 3u) << describe(r.changes);
    expect_sequence(merged,
                    {{t1, {"tau_A-A_s"}, P::none, P::martensite_to_austenite, 1.0},
                     {t_star,
                      {"tau_M-M_s", "tau_A-A_f+tau_M-M_s", "tau_A-A_f,tau_M-M_s"},
                      P::martensite_to_austenite,
                      P::austenite_to_martensite,
                      0.0},
                     {t3, {"tau_M-M_f"}, P::austenite_to_martensite, P::none, 1.0}},
                    tol);
    // Between t* and t3 A→M runs: ξ rises from 0 to 1 on the cooling branch.
    for (std::size_t i = 0; i < r.t.size(); ++i)
      if (r.t[i] > t_star + 1.0 && r.t[i] < t3 - 1.0) {
        EXPECT_EQ(r.process[i], static_cast<int>(P::austenite_to_martensite)) << r.t[i];
        EXPECT_GT(r.xi[i], 0.0);
        EXPECT_LT(r.xi[i], 1.0);
      }
  }
  {
    const SimulationResult r = run("simultaneous_handover.toml", GetParam(), KineticsVariant::original);
    ASSERT_TRUE(r.driver.completed) << r.driver.message;
    expect_sequence(r.changes,
                    {{t1, {"tau_A-A_s"}, P::none, P::martensite_to_austenite, 1.0},
                     {t_star,
                      {"tau_A-A_f", "tau_M-M_s", "tau_A-A_f+tau_M-M_s"},
                      P::martensite_to_austenite,
                      P::none,
                      0.0}},
                    tol);
    EXPECT_EQ(r.xi.back(), 0.0);
  }
}

// ===========================================================================
// 4. A double crossing of one indicator inside one step
//
// With piecewise-linear prescribed inputs (material point) every τ is
// linear between breakpoints and every breakpoint ends a step, so a short
// excursion into a band and out again is always seen at the breakpoint at
// its peak. A double crossing needs an extremum between breakpoints: the
// pulley's ringing (17.9 rad/s, damping 0.28) in the actuator.
//
// double_crossing_in_one_step.toml: prescribed T_p: 20 → 63 °C at 1 °C/s
// (t = 43 s), +0.001 °C/s (still heating), +0.72 °C in 1 ms at t = 48.016 s,
// +0.001 °C/s to t = 50 s.
//   t ≈ 25.40 s: g1 rises (quasi-static σ ≈ σ_0 + 0.017 (T − 20) MPa: the
//       stiff wire keeps σ near σ_0, so T ≈ 45.40 °C) ⇒ none → MA.
//   M→A runs; the step at 48.016 s rings the pulley and τ_A − A_f is
//   positive for 40 ms only, on (48.2523, 48.292) s (found with ida at 1e-8
//   and 1 ms output; the reference time below is ida at rtol 1e-10):
//   t ≈ 48.2523 s: g2 rises ⇒ MA → none with ξ = 0, and ξ = 0 is final:
//       M→A needs ξ > 0, so nothing runs when τ_A falls back into the band.
// Modified model, in addition: when the 1 °C/s ramp stops at 43 s the
// pulley still turns and swings back; s_A = T_p'(C_A − Θ) + E R ω/L_w < 0
// while it swings back, which pauses M→A twice (MA → none → MA with ξ
// continuous, the memory re-set for continuity): four s_A changes between
// 43.2 and 44 s, then the g2 one at 48.2523 s.
// Original model: the direction is the sign of T_p' alone (> 0 throughout):
//   none → MA at 25.40 (g1), MA → none at 48.2545 (g2), nothing else.
//
// Who meets it: ida, cvode, dopri5 at 1e-8, rk4 at 1 ms; ida and cvode at
// rtol 1e-3 too. rk4 at 0.05 s steps from 48.25 to 48.30 s; g2 is negative
// at both ends.
//   Modified: s_A changes sign once inside that step (τ_A's maximum), so the
//   step is bisected and the earliest sign change, g2's, is found: rk4 meets
//   the sequence (to its truncation error, ~1 ms). In general a double
//   crossing of a band edge brackets an extremum of τ, and s_A, s_M have the
//   sign of τ' (MODEL.md §1.5), so the modified model misses it only if τ'
//   also changes sign twice inside the step.
//   Original: nothing else changes sign in that step. The step ends alone
//   cannot show the pair; the slope check does (solver/hidden_crossing.h):
//   g2 rises at 48.25 s and falls at 48.30 s, so its closest approach to 0
//   on the step polynomial is searched and found positive. dopri5 at rtol
//   1e-3 (default `locate`), whose steps there are longer than 40 ms,
//   solves for the first crossing on its dense output and meets the
//   sequence. rk4 at 0.05 s keeps the paper's method by default (`warn`):
//   it misses both crossings, M→A keeps running and ξ returns to
//   ξ_br(τ_A) ≈ 4.1e-4 when τ_A falls back (the exact answer is 0), and the
//   run says so; with `locate` it bisects the first crossing (48.2536 s
//   against the reference's 48.2545 s: RK4's truncation error); with `off`
//   (both integrators before the check existed) the miss is silent
//   (DoubleCrossingCheckModes below).
namespace {
/// The original model's exact sequence: band entry, then MA → none at A_f
/// with ξ = 0 for good.
void expect_pair_found(const SimulationResult& r, double t_entry, double t_af, double tol) {
  ASSERT_TRUE(r.driver.completed) << r.driver.message;
  expect_sequence(r.changes,
                  {{t_entry, {"tau_A-A_s"}, P::none, P::martensite_to_austenite, 1.0},
                   {t_af, {"tau_A-A_f"}, P::martensite_to_austenite, P::none, 0.0}},
                  tol);
  EXPECT_EQ(r.xi.back(), 0.0);
  EXPECT_EQ(r.process.back(), static_cast<int>(P::none));
  EXPECT_TRUE(r.driver.warnings.empty());
}

/// The pair missed: only the band entry, M→A still running at the end with
/// ξ ≈ 4.1e-4 although the transformation had completed; with `said`, one
/// warning naming the indicator (and the HDF5 group carries it), else none.
void expect_pair_missed(const SimulationResult& r, const std::string& integrator, bool said) {
  ASSERT_TRUE(r.driver.completed) << r.driver.message;
  ASSERT_EQ(r.changes.size(), 1u) << describe(r.changes);
  EXPECT_EQ(r.changes[0].cause, "tau_A-A_s");
  EXPECT_EQ(r.process.back(), static_cast<int>(P::martensite_to_austenite));
  EXPECT_NEAR(r.xi.back(), 4.1e-4, 0.5e-4);
  if (!said) {
    EXPECT_TRUE(r.driver.warnings.empty());
    EXPECT_EQ(r.driver.statistics.double_crossings, 0);
    return;
  }
  ASSERT_EQ(r.driver.warnings.size(), 1u);
  const std::string& w = r.driver.warnings[0];
  EXPECT_NE(w.find(integrator + ": indicator tau_A-A_f changed sign and back"), std::string::npos) << w;
  EXPECT_NE(w.find("double_crossings = warn"), std::string::npos) << w;
  EXPECT_EQ(r.driver.statistics.double_crossings, 1);
  const io::RunRecord rec = simulation::to_record(r, "x/original");
  ASSERT_TRUE(rec.attributes.contains("warnings"));
  EXPECT_EQ(rec.attributes.at("warnings"), w);
}
}  // namespace

class DoubleCrossingInOneStep : public testing::TestWithParam<Integrator> {};

TEST_P(DoubleCrossingInOneStep, ExcursionAboveAfInsideOneStep) {
  struct Reference {
    std::vector<models::ProcessChange> modified, original;
  };
  static const Reference ref = [] {
    const Integrator tight{"reference", "ida", 1e-10, 1e-12};
    return Reference{run("double_crossing_in_one_step.toml", tight, KineticsVariant::modified).changes,
                     run("double_crossing_in_one_step.toml", tight, KineticsVariant::original).changes};
  }();
  ASSERT_EQ(ref.modified.size(), 6u) << describe(ref.modified);
  ASSERT_EQ(ref.original.size(), 2u) << describe(ref.original);
  const double t_entry = ref.original[0].t, t_af_original = ref.original[1].t;
  const double t_af_modified = ref.modified[5].t;
  // The hand estimates above.
  EXPECT_NEAR(t_entry, 25.40, 0.01);
  EXPECT_GT(t_af_original, 48.25);
  EXPECT_LT(t_af_original, 48.26);
  EXPECT_GT(t_af_modified, 48.25);
  EXPECT_LT(t_af_modified, 48.26);

  const Integrator& in = GetParam();
  // Event-time agreement with the reference: the integration error at the
  // event (rk4 at 0.05 s: ~1e-3 s; rtol 1e-3: up to 1.5e-2 s, dopri5's
  // long steps). The s_A events at 43–44 s sit where ω turns slowly, which
  // magnifies the state error into the time: ~1e-6 s at rtol 1e-8.
  const double tol = in.label == "rk4" ? 5e-3 : in.rtol > 1e-5 ? 2e-2 : 1e-5;

  {
    const SimulationResult r = run("double_crossing_in_one_step.toml", in, KineticsVariant::modified);
    ASSERT_TRUE(r.driver.completed) << r.driver.message;
    std::vector<Change> expected;
    for (const auto& c : ref.modified) expected.push_back({c.t, {c.cause}, c.from, c.to, kNaN});
    expected.back().causes = {"tau_A-A_f", "tau_A-A_f+s_M", "tau_A-A_f+s_A+s_M"};
    expected.back().xi_after = 0.0;
    // The s_A pauses at 43.2–44 s depend on the ringing's phase, which rk4 at
    // 0.05 s reproduces only roughly (MODEL.md §5: ωh = 0.9).
    expect_sequence(r.changes, expected, in.label == "rk4" ? 2e-2 : tol, 1e-6);
    EXPECT_EQ(r.xi.back(), 0.0);
  }
  {
    const SimulationResult r = run("double_crossing_in_one_step.toml", in, KineticsVariant::original);
    if (in.label == "rk4") {
      // The paper's RK4 (its default, double_crossings = warn) misses the
      // pair and says so.
      expect_pair_missed(r, in.name, true);
      return;
    }
    expect_pair_found(r, t_entry, t_af_original, tol);
    if (in.label == "dopri5_rtol1e3") {
      EXPECT_GE(r.driver.statistics.double_crossings, 1);  // inside one step
    }
  }
}

// The three settings of the check on the original model, for the two
// integrators whose steps hold the whole excursion (rk4 at 0.05 s, dopri5
// at rtol 1e-3): `locate` meets the sequence; `warn` misses the pair but
// the run says where; `off` (the check as it was before, and the solver
// study's rk4) misses it and says nothing.
class DoubleCrossingCheckModes : public testing::TestWithParam<Integrator> {};

TEST_P(DoubleCrossingCheckModes, LocateMeetsWarnSaysOffMissesSilently) {
  const Integrator& in = GetParam();
  const Integrator tight{"reference", "ida", 1e-10, 1e-12};
  const SimulationResult ref = run("double_crossing_in_one_step.toml", tight, KineticsVariant::original);
  ASSERT_EQ(ref.changes.size(), 2u);
  const double tol = in.label == "rk4" ? 5e-3 : 2e-2;
  using C = solver::DoubleCrossingCheck;
  for (const C mode : {C::locate, C::warn, C::off}) {
    SCOPED_TRACE(std::string(solver::to_string(mode)));
    simulation::Scenario sc = load("double_crossing_in_one_step.toml", in);
    sc.solver.double_crossings = mode;
    const SimulationResult r = simulation::simulate(sc, KineticsVariant::original);
    dump("double_crossing_in_one_step.toml " + in.label + " " + std::string(solver::to_string(mode)), r);
    if (mode == C::locate) {
      expect_pair_found(r, ref.changes[0].t, ref.changes[1].t, tol);
      EXPECT_EQ(r.driver.statistics.double_crossings, 1);
    } else {
      expect_pair_missed(r, in.name, mode == C::warn);
    }
  }
}

// ===========================================================================
// 5. A grazing touch without crossing
//
// grazing_touch.toml: σ = 138 MPa, T_p: 20 → 44.5 °C (t = 24.5 s) → 20 °C
// (t = 49 s). τ_A − A_s rises to exactly 0.0 at the breakpoint t = 24.5 s
// and falls. Nothing may transform: ξ = 1 at every row, and the log holds
// no process that lasts.
// What the integrators say: at the end of the rising segment g1 is 0 or
// one ulp either side, depending on how the integrated T lands. Where it is
// ≥ 0, SUNDIALS' rule (reaching exactly 0 counts) reports a root at
// t = 24.5 s; M→A is admissible at that instant (A_s ≤ τ_A, s_A = 1 > 0,
// ξ > 0), so none → MA, and the breakpoint's re-evaluation at the same t
// (s_A = −1) gives MA → none: a zero-length M→A with ξ unchanged (seen with
// ida at 1e-8 and dopri5 at 1e-3, not with cvode, dopri5 at 1e-8 or rk4,
// so the event count depended on the integrator). The log drops such a
// pair (models/process_change.h, log_process_change) and the driver's
// count takes it back: the log must be empty on every integrator.
class GrazingTouch : public testing::TestWithParam<Integrator> {};

TEST_P(GrazingTouch, NothingTransforms) {
  for (const KineticsVariant v : {KineticsVariant::modified, KineticsVariant::original}) {
    SCOPED_TRACE(std::string(models::to_string(v)));
    const SimulationResult r = run("grazing_touch.toml", GetParam(), v);
    ASSERT_TRUE(r.driver.completed) << r.driver.message;
    EXPECT_TRUE(r.changes.empty()) << describe(r.changes);
    EXPECT_EQ(r.driver.statistics.events, 0);
    for (std::size_t i = 0; i < r.xi.size(); ++i) EXPECT_EQ(r.xi[i], 1.0) << "t = " << r.t[i];
  }
}

// ===========================================================================
// 6. An indicator held at exactly zero over an interval
//
// hold_at_band_edge.toml: σ = 138 MPa; T_p: 20 → 44.5 (t = 24.5 s), held to
// t = 34.5 s (g1 = 0.0 exactly: an inactive SUNDIALS root function that
// never moves, ARCHITECTURE.md), → 64.5 (t = 54.5 s) → 35.65 (t = 83.35 s),
// held to 93.35 s (g3 = τ_M − M_s = 0.0 exactly), → 20 (t = 109 s).
//   24.5–34.5: on the edge, s_A = 0: M→A not admissible (needs s_A > 0).
//   34.5 breakpoint: s_A = 1 > 0, A_s ≤ τ_A (sign 0 is inside) ⇒ none → MA.
//   49 (T = 59): g2 rises ⇒ MA → none, ξ = 0.
//   54.5–83.35 cooling: g2 falls (no change, s_A < 0), g1 falls (none).
//   83.35–93.35: on the M_s edge, s_M = 0: A→M not admissible.
//   93.35 breakpoint: s_M = −1 < 0, τ_M ≤ M_s (sign 0 is inside), ξ = 0 < 1
//       ⇒ none → AM (ξ_A = 0).
//   102.75 (T = 26.25): g4 falls ⇒ AM → none, ξ = 1.
// Original: the same. No integrator may fail on the held zero ("root found at
// and very near t") and none may report a root inside a hold.
// As in the grazing case, where the integrated T reaches the edge at 24.5 or
// 83.35 s a root is reported there and the hold's breakpoint undoes it: a
// zero-length M→A at 24.5 s or A→M at 83.35 s with ξ unchanged (seen with
// ida at 1e-8, dopri5 at 1e-8 (A→M only) and at 1e-3), which the log drops
// (log_process_change): the sequence below on every integrator.
class HoldAtBandEdge : public testing::TestWithParam<Integrator> {};

TEST_P(HoldAtBandEdge, ProcessesStartWhenTheHoldsEnd) {
  for (const KineticsVariant v : {KineticsVariant::modified, KineticsVariant::original}) {
    SCOPED_TRACE(std::string(models::to_string(v)));
    const SimulationResult r = run("hold_at_band_edge.toml", GetParam(), v);
    ASSERT_TRUE(r.driver.completed) << r.driver.message;
    EXPECT_EQ(r.driver.statistics.events, 4);
    expect_sequence(r.changes,
                    {{34.5, {"breakpoint"}, P::none, P::martensite_to_austenite, 1.0},
                     {49.0, {"tau_A-A_f"}, P::martensite_to_austenite, P::none, 0.0},
                     {93.35, {"breakpoint"}, P::none, P::austenite_to_martensite, 0.0},
                     {102.75, {"tau_M-M_f"}, P::austenite_to_martensite, P::none, 1.0}},
                    GetParam().material_point_time_tol);
    // ξ = 1 through the first hold, 0 through the second.
    for (std::size_t i = 0; i < r.t.size(); ++i) {
      if (r.t[i] <= 34.5) {
        EXPECT_EQ(r.xi[i], 1.0) << r.t[i];
      }
      if (r.t[i] >= 83.35 && r.t[i] <= 93.35) {
        EXPECT_EQ(r.xi[i], 0.0) << r.t[i];
      }
    }
  }
}

// ===========================================================================
// 7. Sustained chattering
//
// The plant itself does not chatter (both variants): at every band edge the
// branch slope ξ_br' vanishes (sin 0, sin π), at s = 0 the rate τ' vanishes,
// and the original model's jump keeps τ inside the band (g(σ) of MODEL.md
// §1.6 is monotone), so every switching surface is crossed transversally
// and nothing pushes the state back. Sustained chattering comes from the
// input: chattering_band_edge.toml is a temperature record hovering at the
// A band edge (σ = 138 MPa, samples every 0.1 ms alternating 44.4 / 44.6 °C,
// as a noisy thermocouple hold at A_s + σ/C_A would give), with the guard
// at 25 root-located changes within 10 ms. For k = 0, 1, …:
//   t = (2k + 0.5)·0.1 ms: g1 rises half-way up a rising sample interval
//       ⇒ none → MA (ξ_M = ξ: continuous at τ_A = A_s; original: heating
//       began at the trough with that ξ);
//   t = (2k + 1)·0.1 ms: breakpoint at the peak, s_A < 0 ⇒ MA → none,
//       ξ ← ξ·(1 + cos(a_A·0.1 °C))/2;
//   g1 falls half-way down: no change (none).
// The guard counts the changes at roots and at breakpoints alike: the 26th,
// the 13th MA → none at the breakpoint t = (2·12 + 1)·0.1 ms = 2.5 ms, makes
// 26 within 10 ms > 25 ⇒ the run stops there, "chattering: 26 process
// changes within 0.01 s (guard: at most 25), indicators tau_A-A_s,
// breakpoint". Log: 13 none → MA, 13 MA → none (26 changes).
class Chattering : public testing::TestWithParam<Integrator> {};

TEST_P(Chattering, GuardStopsTheRunAndNamesTheIndicator) {
  const double c = 0.5 * (1.0 + std::cos(kAA * 0.1));  // ξ factor per rise
  for (const KineticsVariant v : {KineticsVariant::modified, KineticsVariant::original}) {
    SCOPED_TRACE(std::string(models::to_string(v)));
    const SimulationResult r = run("chattering_band_edge.toml", GetParam(), v);
    ASSERT_FALSE(r.driver.completed);
    EXPECT_NE(r.driver.message.find("chattering: 26 process changes within 0.01 s (guard: at most 25), "
                                    "indicators tau_A-A_s, breakpoint"),
              std::string::npos)
        << r.driver.message;
    EXPECT_NEAR(r.driver.t_reached, 2.5e-3, 1e-9);
    std::vector<Change> expected;
    double xi = 1.0;
    for (int k = 0; k < 13; ++k) {
      expected.push_back({(2 * k + 0.5) * 1e-4, {"tau_A-A_s"}, P::none, P::martensite_to_austenite, xi});
      xi *= c;
      expected.push_back({(2 * k + 1) * 1e-4, {"breakpoint"}, P::martensite_to_austenite, P::none, xi});
    }
    expect_sequence(r.changes, expected, 2e-10, 1e-12);
    // What was computed up to the stop is kept.
    EXPECT_NEAR(r.t.back(), 2.5e-3, 1e-9);
  }
}

// Through the command line: exit 1 (a run failed), the file kept and marked
// failed with the guard's message (ARCHITECTURE.md, "Output").
TEST(ChatteringCommandLine, FileIsMarkedFailedWithTheGuardsMessage) {
  const fs::path dir = fs::temp_directory_path() / ("smasim_adversarial_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path out = dir / "chatter.h5";
  const std::string command = std::string(SMASIM_BINARY) + " run '" +
                              (kDir / "chattering_band_edge.toml").string() + "' -o '" + out.string() +
                              "' -q > '" + (dir / "log").string() + "' 2>&1";
  const int rc = std::system(command.c_str());
  ASSERT_TRUE(WIFEXITED(rc));
  EXPECT_EQ(WEXITSTATUS(rc), 1);
  ASSERT_TRUE(fs::exists(out));
  EXPECT_EQ(io::read_file_status(out), "failed");
  const auto message = io::read_file_attribute(out, "failure_message");
  ASSERT_TRUE(message.has_value());
  EXPECT_NE(message->find("indicators tau_A-A_s"), std::string::npos) << *message;
  for (const std::string& run : io::list_runs(out)) {
    const io::RunRecord rec = io::read_run(out, run);
    EXPECT_TRUE(rec.failed) << run;
    EXPECT_NE(rec.failure_message.find("chattering"), std::string::npos) << rec.failure_message;
    EXPECT_EQ(rec.events.size(), 26u) << run;
  }
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Every, StartOnBandEdge, testing::ValuesIn(kEvery), label);
INSTANTIATE_TEST_SUITE_P(Every, StartOnBandEdgeActuator, testing::ValuesIn(kEvery), label);
INSTANTIATE_TEST_SUITE_P(Every, EventNextToReinitialisation, testing::ValuesIn(kEvery), label);
INSTANTIATE_TEST_SUITE_P(Every, SimultaneousCrossing, testing::ValuesIn(kEvery), label);
INSTANTIATE_TEST_SUITE_P(Every, SimultaneousHandover, testing::ValuesIn(kEvery), label);
INSTANTIATE_TEST_SUITE_P(Every, DoubleCrossingInOneStep, testing::ValuesIn(kEvery), label);
INSTANTIATE_TEST_SUITE_P(Loose, DoubleCrossingInOneStep,
                         testing::Values(kIdaLoose, kCvodeLoose, kDopri5Loose), label);
INSTANTIATE_TEST_SUITE_P(OneStepHoldsThePair, DoubleCrossingCheckModes,
                         testing::Values(kRk4, kDopri5Loose), label);
INSTANTIATE_TEST_SUITE_P(Every, GrazingTouch, testing::ValuesIn(kEvery), label);
INSTANTIATE_TEST_SUITE_P(Every, HoldAtBandEdge, testing::ValuesIn(kEvery), label);
INSTANTIATE_TEST_SUITE_P(Every, Chattering, testing::ValuesIn(kEvery), label);
