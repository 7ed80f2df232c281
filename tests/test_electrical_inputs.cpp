// Electrical inputs beside voltage (models/input_profile.h ElectricalInput,
// models::switched_pwm; scenario tables [current], [pwm]; models/README.md
// "Electrical inputs"): a current I runs as the voltage I R_e, a PWM duty at
// mean power as the constant voltage sqrt(d) V_s, and the switched PWM
// converges to the mean-power run as its frequency grows.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "io/input_error.h"
#include "models/input_profile.h"
#include "simulation/scenario.h"
#include "simulation/simulation.h"

using namespace smasim;

namespace {

simulation::Scenario scenario(const std::string& drive, double t_end = 20.0,
                              const std::string& parameters = "default") {
  const std::string text = "name = \"s\"\nt_end = " + std::to_string(t_end) + "\nparameters = \"" + parameters +
                           "\"\n" + drive +
                           "\n[output]\ninterval = 0.05\n[solver]\nrtol = 1e-10\natol = 1e-12\n";
  return simulation::parse_scenario(text, "<test>", SMASIM_SOURCE_DIR "/data/scenarios");
}

simulation::SimulationResult run(const simulation::Scenario& s) {
  simulation::SimulationResult r = simulation::simulate(s, models::KineticsVariant::modified);
  EXPECT_TRUE(r.driver.completed) << r.driver.message;
  return r;
}

/// max |a − b| over the rows both runs have at the same times.
double max_difference(const std::vector<double>& ta, const std::vector<double>& a,
                      const std::vector<double>& tb, const std::vector<double>& b) {
  double worst = 0;
  std::size_t j = 0;
  for (std::size_t i = 0; i < ta.size(); ++i) {
    while (j < tb.size() && tb[j] < ta[i]) ++j;
    if (j < tb.size() && tb[j] == ta[i]) worst = std::max(worst, std::abs(a[i] - b[j]));
  }
  return worst;
}

/// The output-grid rows only (row_kind 0): event rows of two runs need not
/// fall at the same times.
simulation::SimulationResult grid(const simulation::SimulationResult& r) {
  simulation::SimulationResult g;
  for (std::size_t i = 0; i < r.t.size(); ++i) {
    if (r.row_kind[i] != 0) continue;
    g.t.push_back(r.t[i]);
    g.theta.push_back(r.theta[i]);
    g.temperature.push_back(r.temperature[i]);
    g.xi.push_back(r.xi[i]);
  }
  return g;
}

}  // namespace

// P = I² R_e = (I R_e)²/R_e: the same run to round-off, transformations included.
TEST(ElectricalInputs, CurrentRunsAsTheVoltageIRe) {
  const double resistance = models::derive(models::PlantParameters{}).electrical_resistance;  // 16.5 Ω
  const auto current = scenario(
      "[current]\ntimes = [0.0, 10.0, 20.0]\nvalues = [0.0, 0.2, 0.05]\ninterpolation = \"linear\"");
  ASSERT_EQ(current.electrical.quantity, models::ElectricalQuantity::current);
  const auto voltage = scenario("[voltage]\ntimes = [0.0, 10.0, 20.0]\nvalues = [0.0, " +
                                std::to_string(0.2 * resistance) + ", " + std::to_string(0.05 * resistance) +
                                "]\ninterpolation = \"linear\"");
  const auto a = run(current), b = run(voltage);
  ASSERT_GE(a.changes.size(), 2u);  // M→A and back: the wire reaches 64 °C
  ASSERT_EQ(a.changes.size(), b.changes.size());
  const auto ga = grid(a), gb = grid(b);
  ASSERT_EQ(ga.t.size(), gb.t.size());
  EXPECT_LT(max_difference(ga.t, ga.theta, gb.t, gb.theta), 1e-8);        // rad
  // °C: the two inputs are equal to round-off only (V = I R_e), so the two
  // runs' step sequences part after the first event; their difference is
  // global error, a few rtol |T| (rtol 1e-10, |T| ≤ 64 °C). Measured 1.9e-8
  // since IDA locates events on the completed interpolant (ida_integrator.h).
  EXPECT_LT(max_difference(ga.t, ga.temperature, gb.t, gb.temperature), 1e-7);
  EXPECT_LT(max_difference(ga.t, ga.xi, gb.t, gb.xi), 1e-9);
  // The record: V is I R_e, the current its own channel.
  EXPECT_NEAR(a.voltage.back(), 0.05 * resistance, 1e-12);
  EXPECT_EQ(a.input_name, "I");
  EXPECT_DOUBLE_EQ(a.input.back(), 0.05);
}

// P = d V_s²/R_e = (sqrt(d) V_s)²/R_e.
TEST(ElectricalInputs, MeanPowerPwmRunsAsTheConstantVoltageSqrtDVs) {
  const auto pwm = scenario("[pwm]\ntimes = [0.0]\nvalues = [0.64]\nsupply = 4.0");
  ASSERT_EQ(pwm.electrical.quantity, models::ElectricalQuantity::duty_cycle);
  const auto voltage = scenario("[voltage]\ntimes = [0.0]\nvalues = [3.2]");  // sqrt(0.64) 4 V
  const auto a = run(pwm), b = run(voltage);
  ASSERT_GE(a.changes.size(), 1u);  // heats into M→A
  const auto ga = grid(a), gb = grid(b);
  EXPECT_LT(max_difference(ga.t, ga.theta, gb.t, gb.theta), 1e-8);
  EXPECT_LT(max_difference(ga.t, ga.temperature, gb.t, gb.temperature), 1e-8);
  EXPECT_NEAR(a.voltage.back(), 3.2, 1e-12);  // the RMS voltage
  EXPECT_EQ(a.input_name, "duty");
}

// Switched at f, the temperature ripples by about P d(1 − d)/(m c_p f)
// around the mean-power run and the duty is latched once a period: the
// difference falls as 1/f. Returns the largest differences in T [°C] and
// θ [rad] at f = 20, 80, 320 Hz against the mean-power run.
namespace {
struct SwitchedErrors {
  std::vector<double> temperature, theta;
};
SwitchedErrors switched_against_mean(const std::string& duty) {
  const auto mean = grid(run(scenario(duty, 8.0)));
  SwitchedErrors e;
  for (const double f : {20.0, 80.0, 320.0}) {
    const auto s = scenario(duty + "mode = \"switched\"\nfrequency = " + std::to_string(f), 8.0);
    EXPECT_EQ(s.electrical.quantity, models::ElectricalQuantity::voltage);
    // Two edges a period, over the whole run.
    EXPECT_NEAR(static_cast<double>(s.voltage.times().size()), 2.0 * f * 8.0, 3.0) << f;
    const auto g = grid(run(s));
    e.temperature.push_back(max_difference(g.t, g.temperature, mean.t, mean.temperature));
    e.theta.push_back(max_difference(g.t, g.theta, mean.t, mean.theta));
  }
  return e;
}
}  // namespace

// Below the A band (T < 41 °C, no transformation) the plant is linear in
// the power and the switched run converges to the mean-power run in T and θ.
TEST(ElectricalInputs, SwitchedPwmConvergesToTheMeanPowerRun) {
  const SwitchedErrors e = switched_against_mean(
      "[pwm]\ntimes = [0.0, 4.0]\nvalues = [0.2, 0.3]\ninterpolation = \"linear\"\nsupply = 4.0\n");
  for (std::size_t i = 1; i < e.temperature.size(); ++i) {
    // ×4 in frequency: at least ×3 less error (first order).
    EXPECT_LT(e.temperature[i], e.temperature[i - 1] / 3.0) << i;
    EXPECT_LT(e.theta[i], e.theta[i - 1] / 3.0) << i;
  }
  EXPECT_LT(e.temperature.back(), 0.02);  // °C, at 320 Hz
  EXPECT_GT(e.temperature.front(), 0.05);  // and visible at 20 Hz
}

// Through M→A the temperature still converges, but θ does not: every
// switch-off reverses τ_A, the kinetics stop (s_A < 0) and re-enter M→A from
// the current ξ at the next switch-on, so each period transforms as if τ_A
// had risen by its ripple too (no return-point memory, models/README.md
// "Electrical inputs"). The ripple falls as 1/f but the periods grow as f:
// the extra transformation does not vanish (measured: about 0.075 rad, 4°,
// at 20 to 320 Hz).
TEST(ElectricalInputs, SwitchedPwmThroughTheTransformationRatchets) {
  const SwitchedErrors e = switched_against_mean(
      "[pwm]\ntimes = [0.0, 4.0]\nvalues = [0.4, 0.64]\ninterpolation = \"linear\"\nsupply = 4.0\n");
  for (std::size_t i = 1; i < e.temperature.size(); ++i) EXPECT_LT(e.temperature[i], e.temperature[i - 1] / 3.0) << i;
  EXPECT_LT(e.temperature.back(), 0.05);
  EXPECT_GT(e.theta.back(), 0.5 * e.theta.front());
  EXPECT_GT(e.theta.back(), 0.03);  // rad
}

TEST(ElectricalInputs, SwitchedPwmProfileHasAnEdgeAtEverySwitching) {
  const models::InputProfile duty({0.0, 1.0}, {0.25, 1.0}, models::Interpolation::linear);
  const models::InputProfile v = models::switched_pwm(duty, 12.0, 10.0, 0.35);
  // Periods at 0, 0.1, 0.2, 0.3 with d latched at 0.25, 0.325, 0.4, 0.475.
  const std::vector<double> times{0.0, 0.025, 0.1, 0.1325, 0.2, 0.24, 0.3, 0.3475};
  ASSERT_EQ(v.times().size(), times.size());
  for (std::size_t k = 0; k < times.size(); ++k) {
    EXPECT_NEAR(v.times()[k], times[k], 1e-15) << k;
    EXPECT_EQ(v.values()[k], k % 2 == 0 ? 12.0 : 0.0) << k;
  }
  // d = 1 holds the supply without edges; d = 0 holds 0.
  const models::InputProfile full = models::switched_pwm(models::InputProfile::constant(1.0), 5.0, 100.0, 1.0);
  EXPECT_EQ(full.times().size(), 1u);
  EXPECT_EQ(full.value(0.5), 5.0);
  EXPECT_EQ(models::switched_pwm(models::InputProfile::constant(0.0), 5.0, 100.0, 1.0).value(0.5), 0.0);
}

TEST(ElectricalInputs, BadDrivesAreRefusedNamingTheKey) {
  auto refused = [](const std::string& drive, const std::string& expected) {
    try {
      scenario(drive);
      ADD_FAILURE() << "accepted: " << drive;
    } catch (const io::InputError& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    }
  };
  refused("[pwm]\ntimes = [0.0]\nvalues = [0.5]", "pwm.supply");
  refused("[pwm]\ntimes = [0.0]\nvalues = [1.5]\nsupply = 4.0", "pwm.values[0]");
  refused("[pwm]\ntimes = [0.0]\nvalues = [0.5]\nsupply = 8.0", "RMS wire voltage");  // sqrt(0.5) 8 V > 4 V
  refused("[pwm]\ntimes = [0.0]\nvalues = [0.5]\nsupply = 4.0\nfrequency = 100", "pwm.frequency");
  refused("[pwm]\ntimes = [0.0]\nvalues = [0.5]\nsupply = 4.0\nmode = \"switched\"", "pwm.frequency");
  refused("[pwm]\ntimes = [0.0]\nvalues = [0.5]\nsupply = 4.0\nmode = \"switched\"\nfrequency = 1e9",
          "switching edges");
  refused("[pwm]\ntimes = [0.0]\nvalues = [0.5]\nsupply = 4.0\nmode = \"pulsed\"", "pwm.mode");
  refused("[current]\ntimes = [0.0]\nvalues = [0.5]", "current.values[0]");  // 0.5 A · 16.5 Ω > V_max
  refused("[current]\ntimes = [0.0]\nvalues = [0.1]\n[voltage]\ntimes = [0.0]\nvalues = [1.0]",
          "exactly one of [voltage], [current], [pwm]");
}

// A linear rig's run: datasets x [m], x_dot [m/s] (not theta, omega), the
// load named on the group, the duty cycle beside the RMS voltage.
TEST(ElectricalInputs, LinearRigRecordNamesItsDisplacement) {
  const auto s = simulation::load_scenario(SMASIM_SOURCE_DIR "/data/scenarios/linear_pwm_step.toml");
  EXPECT_EQ(s.parameters.load.kind, models::LoadKind::linear);
  simulation::Scenario shorter = s;
  shorter.t_end_s = 12.0;
  const auto r = run(shorter);
  const io::RunRecord rec = simulation::to_record(r, "linear");
  std::vector<std::string> names;
  for (const auto& c : rec.channels) names.push_back(c.name + " [" + c.units + "]");
  const std::vector<std::string> expected{"t [s]",  "x [m]",    "x_dot [m/s]", "T [degC]",
                                          "sigma [MPa]", "xi [1]", "V [V]",       "duty [1]"};
  ASSERT_GE(names.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) EXPECT_EQ(names[i], expected[i]);
  EXPECT_EQ(rec.attributes.at("load"), "linear");
  // Contracted by about 15 mm 2 s after the duty steps to 0.2 (the shipped
  // scenario's header).
  EXPECT_GT(r.theta.back(), 0.012);
  EXPECT_LT(r.theta.back(), 0.020);
  // A closed loop on a linear load runs in metres (tests/test_linear_closed_loop.cpp):
  // without reference_m and a gain file per metre it is refused at both keys.
  try {
    simulation::parse_scenario("name = \"c\"\nt_end = 1.0\nparameters = \"../params/linear_pwm.toml\"\n"
                               "[controller]\nlaw = \"tdc\"\n",
                               "<test>", SMASIM_SOURCE_DIR "/data/scenarios");
    ADD_FAILURE() << "a closed loop on a linear load without reference_m was accepted";
  } catch (const io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("controller.reference_m"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("controller.gains"), std::string::npos) << e.what();
  }
}
