// Actuator-level regression (validation/regression_actuator.h,
// regression_actuator_fit.h): the measured input reduced to pieces keeps
// its energy; a synthetic actuator dataset that smasim generates from known
// parameters, written as .mat files and read back through the dataset
// reader, is recovered by the fit within its standard errors; compare on
// the real PWM dataset stores an RMSE equal to one computed here from its
// stored trajectories; bad specifications name their file and key.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "io/actuator_dataset.h"
#include "io/hdf5_file.h"
#include "io/input_error.h"
#include "simulation/parameter_file.h"
#include "io/toml_support.h"
#include "tests/mat_writer.h"
#include "tests/shared_data.h"
#include "validation/regression_actuator.h"
#include "validation/regression_actuator_fit.h"
#include "validation/regression_fit.h"

namespace fs = std::filesystem;
using namespace smasim;

namespace {

fs::path source_dir() { return fs::path(SMASIM_SOURCE_DIR); }

models::PlantParameters rig_parameters() {
  return simulation::parse_parameters(io::read_input_file(source_dir() / "data/params/linear_pwm.toml"),
                              "linear_pwm.toml");
}

class ActuatorRegressionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("smasim_test_actreg_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "data");
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path write(const std::string& name, const std::string& text) const {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p;
  }

  fs::path dir_;
};

std::vector<double> times(std::size_t n, double dt) {
  std::vector<double> t(n);
  for (std::size_t k = 0; k < n; ++k) t[k] = static_cast<double>(k) * dt;
  return t;
}

/// The duty cycle of a synthetic test: 0, a first-order rise to `level`
/// from t_on (the rig's logged lag, about 3 ms), back to 0 from t_off.
std::vector<double> duty_history(const std::vector<double>& t, double t_on, double t_off, double level) {
  std::vector<double> d(t.size(), 0.0);
  double state = 0.0;
  for (std::size_t k = 0; k < t.size(); ++k) {
    const double u = t[k] >= t_on && t[k] < t_off ? level : 0.0;
    state = 0.7 * state + 0.3 * u;
    d[k] = state < 1e-12 ? 0.0 : state;
  }
  return d;
}

const char* kSyntheticDescription = R"(kind = "actuator"
name = "synthetic_pwm"
data_directory = "data"
[input]
quantity = "pwm_duty"
variable = "Duty"
field = "signals.values"
unit = "1"
supply_voltage_v = 25.0
interpolation = "previous"
[output]
quantity = "displacement"
variable = "Position"
field = "signals.values"
unit = "mm"
[[tests]]
name = "pulse"
input = { file = "in_pulse.mat" }
output = { file = "out_pulse.mat" }
[[tests]]
name = "long"
input = { file = "in_long.mat" }
output = { file = "out_long.mat" }
)";

}  // namespace

TEST(ActuatorInput, PiecesKeepTheEnergyAndBreakOnlyWhereTheDutyChanges) {
  io::ActuatorTest t;
  t.name = "t";
  t.source.input.quantity = io::ActuatorQuantity::pwm_duty;
  t.source.input.interpolation = io::Interpolation::previous;
  t.input.time_s = times(5001, 0.001);  // 5 s at 1 kHz
  // A ramp (a change at every sample) between two holds, then a lagged step.
  t.input.values.resize(t.input.time_s.size());
  for (std::size_t k = 0; k < t.input.values.size(); ++k) {
    const double s = t.input.time_s[k];
    t.input.values[k] = s < 1.0 ? 0.0 : s < 3.0 ? 0.1 * (s - 1.0) : 0.2;
  }
  t.time_s = times(501, 0.01);
  // Exact: a piece per run of equal samples.
  std::size_t changes = 0;
  for (std::size_t k = 1; k < t.input.values.size(); ++k) changes += t.input.values[k] != t.input.values[k - 1];
  const validation::PiecewiseInput exact = validation::piecewise_input(t, 0.0);
  EXPECT_EQ(exact.times_s.size(), changes + 1);
  EXPECT_EQ(exact.max_deviation, 0.0);
  // Reduced: far fewer pieces, each within the tolerance, the energy exact.
  const double tol = 0.005;
  const validation::PiecewiseInput p = validation::piecewise_input(t, tol);
  EXPECT_LT(p.times_s.size(), 250u);
  EXPECT_GT(p.times_s.size(), 50u);  // the ramp rises 0.2 in 2000 samples: > 2000 * 1e-4 / 1e-3 / 2 pieces
  EXPECT_LE(p.max_deviation, tol * 0.2 + 1e-15);
  auto energy = [&](const std::vector<double>& ts, const std::vector<double>& vs) {
    double e = 0.0;
    for (std::size_t k = 0; k < ts.size(); ++k) e += vs[k] * ((k + 1 < ts.size() ? ts[k + 1] : 5.0) - ts[k]);
    return e;
  };
  EXPECT_NEAR(energy(p.times_s, p.values), energy(t.input.time_s, t.input.values), 1e-12);
}

TEST_F(ActuatorRegressionTest, SyntheticDatasetIsRecoveredWithinItsStandardErrors) {
  // Known parameters: the rig's, with the bands, eps_L, h and c_p moved.
  models::PlantParameters truth = rig_parameters();
  truth.material.austenite_start_c = 92.0;
  truth.material.austenite_finish_c = 118.0;
  truth.material.max_recoverable_strain = 0.0125;
  truth.wire.heat_transfer_coefficient = 70.0;
  truth.wire.specific_heat = 560.0;
  // Two tests generated by smasim itself (the plant driven by a lagged duty
  // step), the position sampled at 50 Hz with 30 µm of seeded noise,
  // written as Simulink logs in .mat files.
  struct Spec {
    const char* name;
    double t_on, t_off, t_end;
  };
  std::mt19937 rng(12);
  std::normal_distribution<double> noise(0.0, 0.03);  // [mm]
  for (const Spec& s : {Spec{"pulse", 1.0, 7.0, 20.0}, Spec{"long", 1.0, 14.0, 26.0}}) {
    io::ActuatorTest t;
    t.name = s.name;
    t.source.input.quantity = io::ActuatorQuantity::pwm_duty;
    t.source.input.interpolation = io::Interpolation::previous;
    t.source.input.supply_voltage_v = 25.0;
    t.source.output.quantity = io::ActuatorQuantity::displacement;
    const auto n_in = static_cast<std::size_t>(std::lround(s.t_end / 0.001)) + 1;
    t.input.time_s = times(n_in, 0.001);
    t.input.values = duty_history(t.input.time_s, s.t_on, s.t_off, 0.2);
    t.time_s = times(static_cast<std::size_t>(std::lround(s.t_end / 0.02)) + 1, 0.02);
    const validation::ActuatorSimulation sim =
        validation::simulate_actuator_test(t, truth, {.input_tolerance = 0.0});
    ASSERT_TRUE(sim.completed()) << sim.driver.message;
    std::vector<double> mm;
    for (double x : sim.output_model) mm.push_back(1e3 * x + noise(rng));
    std::vector<test::MatValue> in, out;
    in.push_back(test::simulink_structure_with_time("Duty", t.input.time_s, t.input.values));
    out.push_back(test::simulink_structure_with_time("Position", t.time_s, mm));
    test::write_mat_file(dir_ / "data" / (std::string("in_") + s.name + ".mat"), test::mat_formats()[1], std::move(in));
    test::write_mat_file(dir_ / "data" / (std::string("out_") + s.name + ".mat"), test::mat_formats()[2],
                         std::move(out));
  }
  const io::ActuatorDataset data = io::load_actuator_dataset(write("dataset.toml", kSyntheticDescription));
  ASSERT_EQ(data.tests.size(), 2u);

  // The fit starts from the rig's parameter file (the hand-fitted values).
  const models::PlantParameters start = rig_parameters();
  const validation::FitSpecification spec = validation::parse_fit_specification(R"(
[parameters]
A_s = { lower = 20.0, upper = 200.0 }
A_f = { lower = 20.0, upper = 200.0 }
eps_L = { lower = 0.002, upper = 0.05 }
h = { lower = 10.0, upper = 300.0 }
c_p = { lower = 200.0, upper = 2000.0 }
[offsets]
fit = false
[simulation]
input_tolerance = 0.0
atol = 1e-7
[solver]
max_iterations = 30
relative_step = 1e-3
)", "synthetic_fit.toml", start);
  std::ostringstream progress;
  const validation::ActuatorFitResult r = validation::fit_actuator(data, spec, start, &progress);
  ASSERT_TRUE(r.fit.converged) << r.fit.termination << "\n" << progress.str();
  ASSERT_TRUE(r.fit.covariance_message.empty()) << r.fit.covariance_message;
  const std::vector<std::pair<std::string, double>> expected{
      {"A_s", 92.0}, {"A_f", 118.0}, {"eps_L", 0.0125}, {"h", 70.0}, {"c_p", 560.0}};
  for (const auto& [name, value] : expected) {
    const validation::FittedValue* v = nullptr;
    for (const auto& f : r.fit.values)
      if (f.name == name) v = &f;
    ASSERT_NE(v, nullptr) << name;
    EXPECT_GT(v->standard_error, 0.0) << name;
    EXPECT_LT(v->standard_error, 0.02 * std::abs(value)) << name << ": identified to better than 2 %";
    EXPECT_LE(std::abs(v->value - value), 3.0 * v->standard_error)
        << name << " = " << v->value << " +- " << v->standard_error << ", true " << value;
  }
  // The residual is the noise: its sd near 30 µm.
  EXPECT_NEAR(std::sqrt(r.fit.sigma2), 30e-6, 5e-6);
  for (const validation::ActuatorComparison& c : r.comparisons) EXPECT_LT(c.error.rmse, 40e-6) << c.name;
  // Progress: one line per iteration with its cost and elapsed time.
  EXPECT_NE(progress.str().find("iteration   0  cost"), std::string::npos) << progress.str();
}

TEST_F(ActuatorRegressionTest, CompareOnThePwmDatasetStoresTheRmseOfItsTrajectories) {
  SMASIM_REQUIRE_SHARED_DATA(shared, "actuator-linear-pwm", "SensorInput_Step01.mat");
  ::setenv("SMASIM_SHARED_DATA", shared.parent_path().c_str(), 1);
  const fs::path out = dir_ / "compare.h5";
  std::ostringstream log;
  ASSERT_EQ(validation::run_compare_actuator(source_dir() / "data/measured/actuator_linear_pwm/dataset.toml",
                                             source_dir() / "data/params/linear_pwm.toml", out, {}, false, log),
            0)
      << log.str();
  for (const char* name : {"Step01", "Step02", "Ramp01"}) {
    const io::RunRecord rec = io::read_run(out, std::string("tests/") + name);
    const io::Channel* measured = nullptr;
    const io::Channel* simulated = nullptr;
    for (const io::Channel& c : rec.channels) {
      if (c.name == "output_measured") measured = &c;
      if (c.name == "output_simulated") simulated = &c;
    }
    ASSERT_TRUE(measured && simulated) << name;
    ASSERT_EQ(measured->values.size(), simulated->values.size());
    double sum = 0.0, worst = 0.0;
    for (std::size_t i = 0; i < measured->values.size(); ++i) {
      const double e = simulated->values[i] - measured->values[i];
      sum += e * e;
      worst = std::max(worst, std::abs(e));
    }
    const double rmse = std::sqrt(sum / static_cast<double>(measured->values.size()));
    double stored_rmse = NAN, stored_max = NAN;
    for (const io::Scalar& m : rec.metrics) {
      if (m.name == "rmse") {
        stored_rmse = m.value;
        EXPECT_EQ(m.units, "m");
      }
      if (m.name == "max_error") stored_max = m.value;
    }
    EXPECT_NEAR(stored_rmse, rmse, 1e-12 * rmse) << name;
    EXPECT_NEAR(stored_max, worst, 1e-15) << name;
    EXPECT_EQ(rec.attributes.at("units"), "m");
    // The hand-fitted parameter file: RMSE a few mm over a 17 mm stroke.
    EXPECT_GT(rmse, 0.5e-3) << name;
    EXPECT_LT(rmse, 4e-3) << name;
    EXPECT_EQ(rec.attributes.at("data_files").find("sha256") != std::string::npos, true);
  }
  EXPECT_NE(log.str().find("RMSE [mm]"), std::string::npos) << log.str();
}

// A measured electrical power drives the plant with that power: a wire
// driven by a held voltage history V(t) and the same wire driven by the
// power P = V²/R_e (R_e = r_e L_w, independent of the temperature, MODEL.md
// §1.3) follow the same trajectory, through the voltage drive and the
// duty-cycle drive the power is mapped onto (regression_actuator.h); and a
// held power piece keeps the measured energy (the mean power).
TEST(ActuatorInput, APowerHistoryDrivesThePlantAsTheVoltageThatDissipatesIt) {
  const models::PlantParameters p = rig_parameters();
  const double resistance = models::derive(p).electrical_resistance;
  io::ActuatorTest by_voltage;
  by_voltage.name = "v";
  by_voltage.source.input.quantity = io::ActuatorQuantity::voltage;
  by_voltage.source.input.interpolation = io::Interpolation::previous;
  by_voltage.source.output.quantity = io::ActuatorQuantity::displacement;
  by_voltage.input.time_s = times(2001, 0.01);  // 20 s at 100 Hz
  // 0, a 10 s pulse rising in steps to 11 V (the rig's mean d V_s² = 0.2 · 25²
  // is 125 V², 11.2 V RMS), then cooling.
  for (const double t : by_voltage.input.time_s)
    by_voltage.input.values.push_back(t < 1.0 || t >= 11.0 ? 0.0 : std::min(11.0, 4.0 + 7.0 * std::floor(t - 1.0) / 3.0));
  by_voltage.time_s = times(401, 0.05);
  by_voltage.output_on_time_base.assign(by_voltage.time_s.size(), 0.0);
  io::ActuatorTest by_power = by_voltage;
  by_power.name = "P";
  by_power.source.input.quantity = io::ActuatorQuantity::power;
  for (double& u : by_power.input.values) u = u * u / resistance;

  validation::ActuatorOptions options;
  options.input_tolerance = 0.0;  // a piece per held value in both (the merge tolerance is relative to V or P)
  const validation::ActuatorSimulation v = validation::simulate_actuator_test(by_voltage, p, options);
  const validation::ActuatorSimulation w = validation::simulate_actuator_test(by_power, p, options);
  ASSERT_TRUE(v.completed()) << v.driver.message;
  ASSERT_TRUE(w.completed()) << w.driver.message;
  ASSERT_EQ(v.input_profile.times_s, w.input_profile.times_s);
  double stroke = 0.0, worst = 0.0, worst_temperature = 0.0;
  for (std::size_t i = 0; i < v.output_model.size(); ++i) {
    stroke = std::max(stroke, std::abs(v.output_model[i]));
    worst = std::max(worst, std::abs(v.output_model[i] - w.output_model[i]));
    worst_temperature = std::max(worst_temperature, std::abs(v.temperature_c[i] - w.temperature_c[i]));
  }
  std::cout << "voltage vs power drive: stroke " << stroke * 1e3 << " mm, max |dx| " << worst * 1e6
            << " um, max |dT| " << worst_temperature << " K\n";
  EXPECT_GT(stroke, 1e-3);  // the wire contracted (mm), so the comparison means something
  EXPECT_LT(worst, 1e-6) << "of a " << stroke << " m stroke";  // IDA at rtol 1e-6, atol 1e-7
  EXPECT_LT(worst_temperature, 1e-3);
  // The power channel the plant was driven by is P itself.
  for (std::size_t i = 0; i < w.input.size(); ++i)
    ASSERT_NEAR(w.input[i], v.input[i] * v.input[i] / resistance, 1e-12 * (1.0 + w.input[i])) << i;

  // Reduced pieces keep the energy: the mean power over each piece.
  const validation::PiecewiseInput reduced = validation::piecewise_input(by_power, 0.2);
  EXPECT_LT(reduced.times_s.size(), validation::piecewise_input(by_power, 0.0).times_s.size());
  double reduced_energy = 0.0, energy = 0.0;
  for (std::size_t k = 0; k < reduced.times_s.size(); ++k)
    reduced_energy += reduced.values[k] * ((k + 1 < reduced.times_s.size() ? reduced.times_s[k + 1] : 20.0) - reduced.times_s[k]);
  for (std::size_t k = 0; k + 1 < by_power.input.time_s.size(); ++k)
    energy += by_power.input.values[k] * (by_power.input.time_s[k + 1] - by_power.input.time_s[k]);
  EXPECT_NEAR(reduced_energy, energy, 1e-9 * energy);
}

TEST_F(ActuatorRegressionTest, BadSpecificationsNameTheirFileAndKey) {
  // A dataset start that is no phase.
  const std::string bad_start = std::string(kSyntheticDescription) + "start = { phase = \"lukewarm\" }\n";
  try {
    (void)io::parse_actuator_dataset_description(bad_start, "bad.toml", dir_);
    FAIL() << "accepted a bad start phase";
  } catch (const io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.toml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("tests[1].start.phase"), std::string::npos) << e.what();
  }
  // `given` without its fraction.
  try {
    (void)io::parse_actuator_dataset_description(std::string(kSyntheticDescription) + "[start]\nphase = \"given\"\n",
                                                 "given.toml", dir_);
    FAIL() << "accepted phase = \"given\" without xi";
  } catch (const io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("given.toml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("start.xi"), std::string::npos) << e.what();
  }
  // A rotary load's parameter on the linear rig.
  const models::PlantParameters rig = rig_parameters();
  try {
    (void)validation::parse_fit_specification("[parameters]\nK = {}\n", "rotary.toml", rig);
    FAIL() << "accepted K for a linear load";
  } catch (const io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("rotary.toml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("parameters.K"), std::string::npos) << e.what();
  }
  // An actuator fit asked to start from isobaric estimates.
  std::vector<double> t = times(11, 0.1);
  std::vector<test::MatValue> in, out;
  in.push_back(test::simulink_structure_with_time("Duty", t, std::vector<double>(t.size(), 0.0)));
  out.push_back(test::simulink_structure_with_time("Position", t, std::vector<double>(t.size(), 0.0)));
  test::write_mat_file(dir_ / "data" / "in_pulse.mat", test::mat_formats()[0], std::move(in));
  test::write_mat_file(dir_ / "data" / "out_pulse.mat", test::mat_formats()[0], std::move(out));
  std::string one_test(kSyntheticDescription);
  one_test = one_test.substr(0, one_test.find("[[tests]]\nname = \"long\""));
  const io::ActuatorDataset data = io::load_actuator_dataset(write("one.toml", one_test));
  const validation::FitSpecification from_data =
      validation::parse_fit_specification("[parameters]\nh = {}\n[start]\nfrom_data = true\n", "fd.toml", rig);
  try {
    (void)validation::fit_actuator(data, from_data, rig);
    FAIL() << "accepted from_data for an actuator fit";
  } catch (const io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("fd.toml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("start.from_data"), std::string::npos) << e.what();
  }
  // The output of a linear rig compared on a rotary plant.
  models::PlantParameters rotary;  // MODEL.md 5: the pulley
  try {
    validation::require_actuator_tests(data, rotary);
    FAIL() << "accepted a displacement for the rotary load";
  } catch (const io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("one.toml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("tests.pulse.output.quantity"), std::string::npos) << e.what();
  }
  // T_amb fitted while every test's start (= ambient) temperature is given.
  const io::ActuatorDataset given_start =
      io::load_actuator_dataset(write("given_start.toml", one_test + "[start]\ntemperature_c = 24.0\n"));
  const validation::FitSpecification ambient =
      validation::parse_fit_specification("[parameters]\nT_amb = {}\nh = {}\n", "ambient.toml", rig);
  try {
    (void)validation::fit_actuator(given_start, ambient, rig);
    FAIL() << "accepted T_amb with every start temperature given";
  } catch (const io::InputError& e) {
    std::cout << e.what() << "\n";
    EXPECT_NE(std::string(e.what()).find("ambient.toml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("parameters.T_amb"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("given_start.toml"), std::string::npos) << e.what();
  }
  // A negative measured power (a resistor only dissipates).
  {
    std::vector<test::MatValue> power;
    std::vector<double> watts(t.size(), 1.0);
    watts[3] = -0.5;
    power.push_back(test::simulink_structure_with_time("Duty", t, watts));
    test::write_mat_file(dir_ / "data" / "in_pulse.mat", test::mat_formats()[0], std::move(power));
    std::string by_power = one_test;
    by_power.replace(by_power.find("quantity = \"pwm_duty\""), 21, "quantity = \"power\"");
    by_power.replace(by_power.find("unit = \"1\"\nsupply_voltage_v = 25.0\n"), 35, "unit = \"W\"\n");
    try {
      (void)io::load_actuator_dataset(write("power.toml", by_power));
      FAIL() << "accepted a negative power";
    } catch (const io::InputError& e) {
      EXPECT_NE(std::string(e.what()).find("in_pulse.mat"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("Duty"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("sample 4"), std::string::npos) << e.what();
    }
    // r_e fitted on tests all driven by their power, which heats the wire
    // whatever its resistance is.
    watts[3] = 1.0;
    std::vector<test::MatValue> positive;
    positive.push_back(test::simulink_structure_with_time("Duty", t, watts));
    test::write_mat_file(dir_ / "data" / "in_pulse.mat", test::mat_formats()[0], std::move(positive));
    const io::ActuatorDataset powered = io::load_actuator_dataset(write("powered.toml", by_power));
    const validation::FitSpecification resistance =
        validation::parse_fit_specification("[parameters]\nr_e = {}\nh = {}\n", "resistance.toml", rig);
    try {
      (void)validation::fit_actuator(powered, resistance, rig);
      FAIL() << "accepted r_e with every test driven by its power";
    } catch (const io::InputError& e) {
      EXPECT_NE(std::string(e.what()).find("resistance.toml"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("parameters.r_e"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("powered.toml"), std::string::npos) << e.what();
    }
  }
  // A thermal parameter in an isobaric fit.
  const validation::FitSpecification thermal =
      validation::parse_fit_specification("[parameters]\nh = {}\n", "thermal.toml", rig);
  try {
    (void)validation::fit_isobaric({}, thermal, rig);
    FAIL() << "accepted h for an isobaric fit";
  } catch (const io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("thermal.toml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("parameters.h"), std::string::npos) << e.what();
  }
}
