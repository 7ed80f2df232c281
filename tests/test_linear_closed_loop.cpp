// The closed loop on a linear load (simulation/closed_loop.h, the metre
// branch): the shipped linear PWM rig tracks a displacement step, its
// quantized samples are whole multiples of the sensor resolution and the
// slider stays inside the wire's stroke; the metre branch on a slider that
// is the rotary load in x = Rθ gives the degree branch's commands; the
// keys of the other load are refused, naming the file and the key.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "io/input_error.h"
#include "simulation/closed_loop.h"
#include "simulation/gains_file.h"
#include "simulation/parameter_file.h"
#include "simulation/scenario.h"
#include "simulation/scenario_run.h"

using namespace smasim;
using simulation::ClosedLoopResult;
using simulation::ClosedLoopSettings;
using simulation::ControlLaw;
using simulation::LoopOutput;

namespace {

const std::string kSource = SMASIM_SOURCE_DIR;
const std::string kScenarioDir = kSource + "/data/scenarios";

/// The shipped example's settings (data/scenarios/linear_pwm_tdc.toml).
simulation::Scenario shipped_example() {
  return simulation::load_scenario(kScenarioDir + "/linear_pwm_tdc.toml");
}

/// The error text of parsing `text` as a scenario in data/scenarios/ ("" if accepted).
std::string refusal(const std::string& text) {
  try {
    simulation::parse_scenario(text, "bad.toml", kScenarioDir);
  } catch (const io::InputError& e) {
    return e.what();
  }
  return "";
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

}  // namespace

TEST(LinearClosedLoop, ShippedExampleTracksTheDisplacementStep) {
  const simulation::Scenario s = shipped_example();
  ASSERT_TRUE(s.controller.has_value());
  ASSERT_EQ(s.parameters.load.kind, models::LoadKind::linear);
  const ClosedLoopSettings settings = simulation::closed_loop_settings(s);
  EXPECT_EQ(settings.gains.output, LoopOutput::displacement_m);
  EXPECT_EQ(settings.reference_m, 0.008);
  const ClosedLoopResult r = simulation::simulate_closed_loop(s.parameters, s.variants.front(), settings);
  ASSERT_TRUE(r.trajectory.driver.completed) << r.trajectory.driver.message;
  ASSERT_EQ(r.trajectory.load, models::LoadKind::linear);

  // MODEL.md §4 on the measured displacement: settled in the 2 % band
  // (0.16 mm) within 10 s (the scenario's header: 7.2 s), and from then on
  // every sample inside the band; little overshoot.
  ASSERT_TRUE(r.measured_metrics.settled);
  EXPECT_LT(r.measured_metrics.t_settle_s, 10.0);
  const double band = 0.02 * settings.reference_m;
  double peak = 0;
  for (std::size_t k = 0; k < r.t_sample.size(); ++k) {
    peak = std::max(peak, r.measured_deg[k]);
    if (r.t_sample[k] >= r.measured_metrics.t_settle_s) {
      EXPECT_LE(std::abs(r.measured_deg[k] - settings.reference_m), band) << "t = " << r.t_sample[k];
    }
  }
  EXPECT_LT(peak, settings.reference_m + band);
  EXPECT_GT(peak, settings.reference_m - band);

  // The sensor's output is a whole number of quanta q = 10 µm.
  const double q = settings.position_sensor.resolution_m;
  ASSERT_EQ(q, 1e-5);
  for (double m : r.measured_deg) EXPECT_NEAR(m / q, std::round(m / q), 1e-9) << m;
  // … and within half a quantum of the true displacement (no noise).
  for (std::size_t k = 0; k < r.t_sample.size(); ++k)
    EXPECT_LE(std::abs(r.measured_deg[k] - r.theta_true_deg[k]), 0.5 * q * (1 + 1e-12));

  // The slider stays inside what the wire can pull: from its rest at x = 0
  // (the spring's preload holds the wire at ε_0 there; heating only
  // shortens the wire) up to the recoverable strain plus the thermoelastic
  // contraction at the hottest temperature reached, L_w (ε_L + Θ ΔT/E_min)
  // (the spring adds stress, which lengthens the wire: this is an upper bound).
  const models::PlantParameters& p = s.parameters;
  const auto& tr = r.trajectory;
  const double t_max = *std::max_element(tr.temperature.begin(), tr.temperature.end());
  const double thermal_strain =
      p.material.thermal_coefficient_mpa_per_c * (t_max - p.rig.ambient_temperature_c) / p.material.youngs_modulus_mpa;
  const double x_max = p.wire.length * (p.material.max_recoverable_strain + thermal_strain);
  for (std::size_t i = 0; i < tr.t.size(); ++i) {
    EXPECT_GE(tr.theta[i], -1e-9) << "t = " << tr.t[i];
    EXPECT_LE(tr.theta[i], x_max) << "t = " << tr.t[i];
    EXPECT_GE(tr.xi[i], -1e-12);
    EXPECT_LE(tr.xi[i], 1.0 + 1e-12);
  }
  // The inner loop's voltage stays inside [0, V_max].
  for (double v : r.voltage) {
    EXPECT_GE(v, 0.0);
    EXPECT_LE(v, p.rig.max_voltage + 1e-12);
  }

  // The record: the sample channels and the metrics in metres.
  const io::RunRecord rec = simulation::to_record(r, settings, "linear_pwm_tdc/modified");
  auto units = [&rec](const std::string& name) {
    for (const auto& c : rec.channels)
      if (c.name == name) return c.units;
    return std::string("(missing)");
  };
  EXPECT_EQ(units("x"), "m");
  EXPECT_EQ(units("x_sample"), "m");
  EXPECT_EQ(units("measured"), "m");
  EXPECT_EQ(units("reference"), "m");
  EXPECT_EQ(units("theta_sample_deg"), "(missing)");
  for (const auto& m : rec.metrics)
    if (m.name == "mean_error" || m.name == "delta_error") {
      EXPECT_EQ(m.units, "m");
    }
}

// The slider of tests/test_linear_load.cpp EquivalentSliderReproducesTheRotaryLoad:
// m = J/R², k = K, F_0 = σ_0 A_w, c = ρ/R², whose x = Rθ satisfies the same
// equations as the rotary load. The loop's output is then scaled by
// c = (180/π)/R deg per metre, and TDC's law (paper Eq. 16) is homogeneous:
// u_k depends on e, ė, ẍ only through their ratio to b̂. With b̂, Φ, the
// reference and the resolution in metres equal to the degree values / c,
// the command sequence is the same, up to the round-off of the two plants
// (different operations on the same numbers): with an ideal sensor and with
// the paper's 12-bit one (its quantum mapped to metres likewise).
TEST(LinearClosedLoop, MetreBranchOnTheEquivalentSliderGivesTheDegreeBranchsCommands) {
  const models::PlantParameters rotary;  // MODEL.md §5
  models::PlantParameters slider = rotary;
  const double R = rotary.rig.pulley_radius;
  const double area = std::numbers::pi * rotary.wire.diameter * rotary.wire.diameter / 4.0;
  slider.load = {.kind = models::LoadKind::linear,
                 .mass = rotary.rig.inertia / (R * R),
                 .stiffness = rotary.rig.spring_stiffness,
                 .preload = rotary.rig.preload_stress_mpa * 1e6 * area,
                 .damping = rotary.rig.damping / (R * R)};
  ASSERT_TRUE(models::validate(slider).empty());
  const double deg_per_m = 180.0 / std::numbers::pi / R;

  for (ControlLaw law : {ControlLaw::tdc, ControlLaw::smcte_bl, ControlLaw::pid_tdc}) {
    for (double q_deg : {0.0, 360.0 / 4096.0}) {
      ClosedLoopSettings a;
      a.law = law;
      a.t_end_s = 12.0;
      a.gains = simulation::default_gains();
      a.reference_deg = 80.0;
      a.sensor.resolution_deg = q_deg;
      ClosedLoopSettings b = a;
      b.gains.output = LoopOutput::displacement_m;
      b.gains.b_hat = a.gains.b_hat / deg_per_m;
      b.gains.phi = a.gains.phi / deg_per_m;
      b.reference_m = a.reference_deg / deg_per_m;
      b.position_sensor.resolution_m = q_deg / deg_per_m;
      const ClosedLoopResult ra = simulation::simulate_closed_loop(rotary, models::KineticsVariant::modified, a);
      const ClosedLoopResult rb = simulation::simulate_closed_loop(slider, models::KineticsVariant::modified, b);
      const std::string name(simulation::to_string(law));
      ASSERT_TRUE(ra.trajectory.driver.completed) << name << ": " << ra.trajectory.driver.message;
      ASSERT_TRUE(rb.trajectory.driver.completed) << name << ": " << rb.trajectory.driver.message;
      ASSERT_EQ(ra.t_sample.size(), rb.t_sample.size());
      EXPECT_EQ(ra.trajectory.changes.size(), rb.trajectory.changes.size()) << name;
      double worst_u = 0, worst_x = 0;
      for (std::size_t k = 0; k < ra.t_sample.size(); ++k) {
        worst_u = std::max(worst_u, std::abs(ra.u[k] - rb.u[k]));
        worst_x = std::max(worst_x, std::abs(rb.theta_true_deg[k] - ra.theta_true_deg[k] / deg_per_m));
      }
      // Round-off of the two plants, amplified by the law's 1/(b̂ L²).
      EXPECT_LT(worst_u, 1e-5) << name;  // measured: ≤ 5.3e-7 °C (ideal), 6e-14 °C (quantized)
      EXPECT_LT(worst_x, 1e-9) << name;  // [m], on a stroke of ~14 mm; measured ≤ 1.7e-10 m
      // The same settling, to the sample.
      ASSERT_EQ(ra.measured_metrics.settled, rb.measured_metrics.settled) << name;
      if (ra.measured_metrics.settled) {
        EXPECT_EQ(ra.measured_metrics.t_settle_s, rb.measured_metrics.t_settle_s) << name;
      }
      // With the quantized sensor, every sample reads the same number of
      // quanta on both (the true outputs differ by ~2e-5 quanta, so a sample
      // that close to an edge would read differently; none does here).
      if (q_deg > 0) {
        for (std::size_t k = 0; k < ra.t_sample.size(); ++k)
          EXPECT_EQ(std::lround(ra.measured_deg[k] / a.sensor.resolution_deg),
                    std::lround(rb.measured_deg[k] / b.position_sensor.resolution_m))
              << name << ", t = " << ra.t_sample[k];
      }
    }
  }
}

TEST(LinearClosedLoop, KeysOfTheOtherLoadAreRefusedByName) {
  const std::string linear = "name = \"c\"\nt_end = 5\nparameters = \"../params/linear_pwm.toml\"\n";
  const std::string rotary = "name = \"c\"\nt_end = 5\n";
  const std::string gains = "gains = \"../gains/linear_pwm.toml\"\n";
  const std::string linear_ok = "[controller]\nlaw = \"tdc\"\nreference_m = 0.008\n" + gains;
  // Accepted as shipped, and read in metres.
  ASSERT_EQ(refusal(linear + linear_ok), "");
  const simulation::Scenario ok = simulation::parse_scenario(
      linear + linear_ok + "[controller.sensor]\nresolution_m = 2e-5\nnoise_std_m = 1e-6\n", "ok.toml",
      kScenarioDir);
  EXPECT_EQ(ok.controller->reference_m, 0.008);
  EXPECT_EQ(ok.controller->sensor_resolution_m, 2e-5);
  EXPECT_EQ(ok.controller->sensor_noise_std_m, 1e-6);

  struct Case {
    std::string text, key, allowed;
  };
  const Case cases[] = {
      // An angle on a linear load.
      {linear + "[controller]\nlaw = \"tdc\"\nreference = 80\nreference_m = 0.008\n" + gains, "controller.reference",
       "reference_m"},
      {linear + linear_ok + "[controller.sensor]\nresolution = 0.1\n", "controller.sensor.resolution", "resolution_m"},
      {linear + linear_ok + "[controller.sensor]\nnoise_std = 0.1\n", "controller.sensor.noise_std", "noise_std_m"},
      {linear + "[controller]\nlaw = \"tdc\"\nreference_m = 0.008\n", "controller.gains", "b_hat_m"},
      {linear + "[controller]\nlaw = \"tdc\"\nreference_m = 0.008\ngains = \"../gains/default.toml\"\n",
       "tdc.b_hat", "b_hat_m"},
      {linear + "[controller]\nlaw = \"pid_zn\"\nreference_m = 0.008\ngains = \"../gains/linear_pwm.toml\"\n",
       "controller.law", "pid_tdc"},
      {linear + "[controller]\nlaw = \"tdc\"\ngains = \"../gains/linear_pwm.toml\"\n", "controller.reference_m", ""},
      {linear + "[controller]\nlaw = \"tdc\"\nreference_m = 2.0\ngains = \"../gains/linear_pwm.toml\"\n",
       "controller.reference_m", ""},
      // Metres on the rotary load.
      {rotary + "[controller]\nlaw = \"tdc\"\nreference_m = 0.008\n", "controller.reference_m", "reference [deg]"},
      {rotary + "[controller]\nlaw = \"tdc\"\n[controller.sensor]\nresolution_m = 1e-5\n",
       "controller.sensor.resolution_m", "resolution [deg]"},
      {rotary + "[controller]\nlaw = \"tdc\"\ngains = \"../gains/linear_pwm.toml\"\n", "tdc.b_hat_m", "b_hat"},
  };
  for (const Case& c : cases) {
    const std::string e = refusal(c.text);
    ASSERT_NE(e, "") << "accepted:\n" << c.text;
    EXPECT_TRUE(contains(e, ": " + c.key + ":")) << e;
    if (!c.allowed.empty()) {
      EXPECT_TRUE(contains(e, c.allowed)) << e;
    }
    // The file is named: the scenario, or for a gain key the gain file.
    EXPECT_TRUE(contains(e, c.key.starts_with("tdc.") ? std::string("gains/") : std::string("bad.toml: ")))
        << e;
  }
}

TEST(LinearClosedLoop, GainFilesPerMetreReadAndWriteTheirOwnKeys) {
  simulation::ControllerGains g =
      simulation::load_gains(kSource + "/data/gains/linear_pwm.toml", LoopOutput::displacement_m);
  EXPECT_EQ(g.output, LoopOutput::displacement_m);
  EXPECT_EQ(g.b_hat, 0.05);
  EXPECT_EQ(g.phi, 0.02);
  const std::string text = simulation::gains_to_toml(g, "test");
  EXPECT_TRUE(contains(text, "b_hat_m = ")) << text;
  EXPECT_TRUE(contains(text, "phi_m = ")) << text;
  const simulation::ControllerGains back = simulation::parse_gains(text, "back.toml", LoopOutput::displacement_m);
  EXPECT_EQ(back.b_hat, g.b_hat);
  EXPECT_EQ(back.phi, g.phi);
  EXPECT_EQ(back.omega_n, g.omega_n);
  // The same text read as per-degree gains is refused at each key, with the key expected.
  try {
    simulation::parse_gains(text, "back.toml", LoopOutput::angle_deg);
    ADD_FAILURE() << "per-metre gains read as per-degree";
  } catch (const io::InputError& e) {
    EXPECT_TRUE(contains(e.what(), "back.toml: tdc.b_hat_m:")) << e.what();
    EXPECT_TRUE(contains(e.what(), "back.toml: smcte.phi_m:")) << e.what();
    EXPECT_TRUE(contains(e.what(), "give b_hat instead")) << e.what();
  }
  // Settings built in code: gains in the wrong unit for the load are refused
  // before any run (make_closed_loop_parts, as check_runnable calls it).
  models::PlantParameters p = simulation::load_parameters(kSource + "/data/params/linear_pwm.toml");
  ClosedLoopSettings s;
  s.reference_m = 0.008;
  EXPECT_THROW(simulation::make_closed_loop_parts(p, s), std::invalid_argument);  // default gains: per degree
  s.gains = g;
  EXPECT_NO_THROW(simulation::make_closed_loop_parts(p, s));
  s.reference_m = 0.0;
  EXPECT_THROW(simulation::make_closed_loop_parts(p, s), std::invalid_argument);
  s.reference_m = 0.008;
  s.law = ControlLaw::pid_zn;
  EXPECT_THROW(simulation::make_closed_loop_parts(p, s), std::invalid_argument);
  ClosedLoopSettings rotary_with_metres;
  rotary_with_metres.gains = g;
  EXPECT_THROW(simulation::make_closed_loop_parts(models::PlantParameters{}, rotary_with_metres),
               std::invalid_argument);
}
