// Tests of io/actuator_dataset.h: actuator-test descriptions (every key
// checked, defaults, the data-directory rule), reading MAT files written
// here (v5 and v7.3, Simulink structure-with-time and plain arrays) into SI
// units with the linear map, resampling onto the output's time base, and
// the shipped description of ../shared/data/actuator-linear-pwm.

#include "io/actuator_dataset.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <numbers>
#include <string>
#include <vector>

#include "io/mat_file.h"
#include "tests/mat_writer.h"
#include "tests/shared_data.h"

namespace smasim::io {
namespace {

namespace fs = std::filesystem;

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError";
  return "";
}

std::vector<double> sample_times(std::size_t n, double dt, double t0 = 0.0) {
  std::vector<double> t;
  for (std::size_t k = 0; k < n; ++k) t.push_back(t0 + static_cast<double>(k) * dt);
  return t;
}

class ActuatorDatasetTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("smasim_test_actuator_" + std::string(info->name()) + "_" +
                                        std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "data");
  }
  void TearDown() override { fs::remove_all(dir_); }

  /// A test's three files in data/: the duty cycle at 1 kHz (v5, %, a step
  /// from 0 to 20 % at t = 0.2 s), the potentiometer voltage at 100 Hz
  /// (v7.3, a ramp from 0.2 V to 1.2 V), the wire temperature as plain
  /// arrays (v5, K, time in ms, linear in time).
  void write_rig_files() const {
    input_time_ = sample_times(1001, 0.001);  // 0 … 1 s
    std::vector<double> duty_percent;
    for (double t : input_time_) duty_percent.push_back(t >= 0.2 ? 20.0 : 0.0);
    std::vector<test::MatValue> in;
    in.push_back(test::simulink_structure_with_time("Duty", input_time_, duty_percent));
    test::write_mat_file(dir_ / "data" / "input.mat", test::mat_formats()[1], std::move(in));

    output_time_ = sample_times(100, 0.01, 0.005);  // 0.005 … 0.995 s, between input samples
    voltage_.clear();
    for (double t : output_time_) voltage_.push_back(0.2 + t);
    std::vector<test::MatValue> out;
    out.push_back(test::simulink_structure_with_time("Pot", output_time_, voltage_));
    test::write_mat_file(dir_ / "data" / "output.mat", test::mat_formats()[2], std::move(out));

    std::vector<double> t_ms = sample_times(11, 100.0);  // 0 … 1000 ms
    std::vector<double> kelvin;
    for (double t : t_ms) kelvin.push_back(300.0 + 0.05 * t);  // 300 K + 50 K/s
    std::vector<test::MatValue> temp;
    temp.push_back(test::mat_double("t_ms", 1, t_ms.size(), t_ms));
    temp.push_back(test::mat_column("T_wire", kelvin));
    test::write_mat_file(dir_ / "data" / "temperature.mat", test::mat_formats()[0], std::move(temp));
  }

  fs::path write_description(const std::string& text) const {
    const fs::path p = dir_ / "dataset.toml";
    std::ofstream(p) << text;
    return p;
  }

  static std::string good_description() {
    return R"(kind = "actuator"
name = "rig"
data_directory = "data"
[input]
quantity = "pwm_duty"
variable = "Duty"
field = "signals.values"
unit = "%"
supply_voltage_v = 12.0
interpolation = "previous"
[output]
quantity = "displacement"
variable = "Pot"
field = "signals.values"
unit = "mm"
map = { a = 20.0, b = -4.0, raw_unit = "V" }
[[tests]]
name = "step"
input = { file = "input.mat" }
output = { file = "output.mat" }
temperature = { file = "temperature.mat", variable = "T_wire", time_variable = "t_ms", time_unit = "ms", unit = "K" }
)";
  }

  /// The message of loading a description with `text` (data present).
  std::string description_error(const std::string& text) const {
    write_rig_files();
    const fs::path p = write_description(text);
    return error_of([&] { (void)load_actuator_dataset(p); });
  }

  fs::path dir_;
  mutable std::vector<double> input_time_, output_time_, voltage_;
};

TEST_F(ActuatorDatasetTest, ReadsEverySignalInSiUnitsOntoTheOutputTimeBase) {
  write_rig_files();
  const ActuatorDataset d = load_actuator_dataset(write_description(good_description()));
  ASSERT_EQ(d.tests.size(), 1u);
  const ActuatorTest& t = d.tests[0];
  EXPECT_EQ(t.name, "step");
  EXPECT_EQ(d.description.data_directory, (dir_ / "data").lexically_normal());
  EXPECT_EQ(t.source.input.quantity, ActuatorQuantity::pwm_duty);
  EXPECT_EQ(t.source.input.supply_voltage_v, 12.0);
  EXPECT_EQ(t.source.output.raw_unit, "V");

  // As recorded, converted: % → fraction, a · V + b in mm → m, K → °C, ms → s.
  ASSERT_EQ(t.input.time_s, input_time_);
  for (std::size_t i = 0; i < t.input.values.size(); ++i)
    EXPECT_EQ(t.input.values[i], input_time_[i] >= 0.2 ? 0.2 : 0.0) << i;
  ASSERT_EQ(t.output.time_s, output_time_);
  for (std::size_t i = 0; i < voltage_.size(); ++i)
    EXPECT_EQ(t.output.values[i], 1e-3 * (20.0 * voltage_[i] - 4.0)) << i;
  ASSERT_TRUE(t.temperature);
  ASSERT_EQ(t.temperature->time_s.size(), 11u);
  EXPECT_DOUBLE_EQ(t.temperature->time_s.back(), 1.0);
  EXPECT_DOUBLE_EQ(t.temperature->values.front(), 300.0 - 273.15);

  // The common time base is the output's; the duty cycle is held (the
  // sample at or before each output time), the temperature interpolated
  // linearly, which is exact for a linear history.
  EXPECT_EQ(t.time_s, output_time_);
  ASSERT_EQ(t.input_on_time_base.size(), output_time_.size());
  for (std::size_t i = 0; i < output_time_.size(); ++i) {
    EXPECT_EQ(t.input_on_time_base[i], output_time_[i] >= 0.2 ? 0.2 : 0.0) << output_time_[i];
    EXPECT_EQ(t.output_on_time_base[i], t.output.values[i]);
    EXPECT_NEAR((*t.temperature_on_time_base)[i], 300.0 - 273.15 + 50.0 * output_time_[i], 1e-11)
        << output_time_[i];
  }
}

TEST_F(ActuatorDatasetTest, InputTimeBaseAndLinearInterpolation) {
  write_rig_files();
  std::string text = good_description();
  text.replace(text.find("name = \"rig\""), 12, "name = \"rig\"\ntime_base = \"input\"");
  // The output, 0.005 … 0.995 s, does not cover the input's 0 … 1 s.
  const std::string msg = error_of([&] { (void)load_actuator_dataset(write_description(text)); });
  EXPECT_NE(msg.find((dir_ / "data" / "output.mat").lexically_normal().string() +
                     ": Pot.time: test \"step\": the time base (the input's time, 0.0 … 1.0 s) must lie "
                     "within this signal's time 0.005 … 0.995 s (no extrapolation)"),
            std::string::npos) << msg;
}

TEST(ActuatorResample, LinearAndPrevious) {
  const std::vector<double> t{0.0, 1.0, 3.0};
  const std::vector<double> v{10.0, 20.0, -20.0};
  const std::vector<double> at{0.0, 0.25, 1.0, 2.0, 2.5, 3.0};
  EXPECT_EQ(resample(t, v, at, Interpolation::linear), (std::vector<double>{10.0, 12.5, 20.0, 0.0, -10.0, -20.0}));
  EXPECT_EQ(resample(t, v, at, Interpolation::previous), (std::vector<double>{10.0, 10.0, 20.0, 20.0, 20.0, -20.0}));
}

TEST_F(ActuatorDatasetTest, UnknownKeysAreNamedWithTheAllowedOnes) {
  std::string text = good_description();
  text.replace(text.find("[input]"), 7, "sampling = 3\n[input]\nvariabel = \"x\"");
  text.replace(text.find("output = { file"), 15, "output = { colour = 1, file");
  const std::string msg = description_error(text);
  const std::string src = (dir_ / "dataset.toml").string();
  EXPECT_NE(msg.find(src + ": sampling: unknown key; allowed here: kind, name, description, data_directory, "
                           "shared_data_subfolder, time_base, input, output, temperature, start, tests"),
            std::string::npos) << msg;
  EXPECT_NE(msg.find(src + ": input.variabel: unknown key; allowed here: file, quantity, variable, field, "
                           "column, time_variable, time_field, time_unit, unit, map, interpolation, supply_voltage_v"),
            std::string::npos) << msg;
  EXPECT_NE(msg.find(src + ": tests[0].output.colour: unknown key"), std::string::npos) << msg;
  // A bad default is reported once, not once per test.
  EXPECT_EQ(msg.find("input.variabel"), msg.rfind("input.variabel")) << msg;
}

TEST_F(ActuatorDatasetTest, EveryBadValueIsReportedAtOnce) {
  std::string text = good_description();
  auto replace = [&](const std::string& from, const std::string& to) {
    const auto at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
  };
  replace("quantity = \"pwm_duty\"", "quantity = \"duty\"");
  replace("unit = \"mm\"", "unit = \"V\"");
  replace("a = 20.0", "a = 0.0, c = 1");
  replace("field = \"signals.values\"\nunit = \"%\"", "field = \"signals..values\"\nunit = \"%\"");
  replace("interpolation = \"previous\"", "interpolation = \"cubic\"");
  replace("unit = \"K\" }", "unit = \"K\", quantity = \"angle\" }");
  const std::string msg = description_error(text);
  const std::string src = (dir_ / "dataset.toml").string();
  for (const std::string& expected : {
           src + ": input.quantity: must be one of \"voltage\", \"current\", \"power\", \"pwm_duty\", got \"duty\"",
           src + ": output.unit: a displacement unit must be one of \"m\", \"mm\", \"um\", \"µm\", got \"V\"",
           src + ": output.map.a: must not be 0",
           src + ": output.map.c: unknown key; allowed here: a, b, raw_unit",
           src + ": input.field: must be a MATLAB field path like \"signals.values\" or \"signals(2).values\"",
           src + ": input.interpolation: must be one of \"linear\", \"previous\", got \"cubic\"",
           src + ": tests[0].temperature.quantity: must be one of \"temperature\", got \"angle\""})
    EXPECT_NE(msg.find(expected), std::string::npos) << "missing: " << expected << "\nin:\n" << msg;
}

TEST_F(ActuatorDatasetTest, RequiredKeysAndRoleRules) {
  const std::string src_prefix = (dir_ / "dataset.toml").string() + ": ";
  EXPECT_NE(description_error("name = \"x\"\n[[tests]]\nname = \"a\"\n").find(src_prefix + "kind: is required"),
            std::string::npos);
  EXPECT_NE(description_error("kind = \"isobaric\"\n").find(src_prefix + "kind: must be \"actuator\""),
            std::string::npos);
  std::string no_supply = good_description();
  no_supply.erase(no_supply.find("supply_voltage_v = 12.0\n"), 24);
  EXPECT_NE(description_error(no_supply).find(
                src_prefix + "tests[0].input.supply_voltage_v: is required (in this table or the top-level [input] table)"),
            std::string::npos);
  std::string supply_on_voltage = good_description();
  supply_on_voltage.replace(supply_on_voltage.find("\"pwm_duty\""), 10, "\"voltage\"");
  supply_on_voltage.replace(supply_on_voltage.find("unit = \"%\""), 10, "unit = \"V\"");
  EXPECT_NE(description_error(supply_on_voltage).find(
                src_prefix + "input.supply_voltage_v: is for quantity = \"pwm_duty\" only, this is voltage"),
            std::string::npos);
  const std::string two = good_description() + "[[tests]]\nname = \"step\"\n";
  EXPECT_NE(description_error(two).find(src_prefix + "tests[1].name: \"step\" is used twice"), std::string::npos);
  const std::string no_file = good_description() + "[[tests]]\nname = \"other\"\n";
  EXPECT_NE(description_error(no_file).find(src_prefix + "tests[1].input.file: is required"), std::string::npos);
  const std::string no_output =
      "kind = \"actuator\"\ndata_directory = \"data\"\n[[tests]]\nname = \"a\"\n"
      "input = { file = \"input.mat\", quantity = \"voltage\", variable = \"v\", unit = \"V\" }\n";
  EXPECT_NE(description_error(no_output).find(src_prefix + "tests[0].output: is required"), std::string::npos);
}

TEST_F(ActuatorDatasetTest, DataDirectoryRuleAndOverrides) {
  write_rig_files();
  std::string text = good_description();
  text.replace(text.find("data_directory = \"data\""), 23,
               "data_directory = \"nowhere\"\nshared_data_subfolder = \"rig-data\"");
  const fs::path p = write_description(text);
  const std::string msg = error_of([&] { (void)load_actuator_dataset_description(p); });
  EXPECT_NE(msg.find(p.string() + ": data_directory: the data directory " + (dir_ / "nowhere").string() +
                     " (data_directory, relative to the description's folder) does not exist; set "
                     "SMASIM_SHARED_DATA to the folder holding rig-data/ or give the directory explicitly"),
            std::string::npos) << msg;
  // A caller's directory wins; a shared-data root finds <root>/rig-data.
  EXPECT_EQ(load_actuator_dataset_description(p, {.data_directory = dir_ / "data"}).tests[0].input.file,
            dir_ / "data" / "input.mat");
  fs::create_directories(dir_ / "root");
  fs::create_directory_symlink(dir_ / "data", dir_ / "root" / "rig-data");
  const ActuatorDataset d = load_actuator_dataset(p, {.shared_data_root = dir_ / "root"});
  EXPECT_EQ(d.description.data_directory, dir_ / "root" / "rig-data");
  EXPECT_EQ(d.tests[0].output.time_s.size(), 100u);
}

/// Writes data/input.mat with the given duty samples (fractions) at `time`.
void write_duty(const fs::path& file, const std::vector<double>& time, const std::vector<double>& duty) {
  std::vector<test::MatValue> in;
  in.push_back(test::simulink_structure_with_time("Duty", time, duty));
  test::write_mat_file(file, test::mat_formats()[0], std::move(in));
}

TEST_F(ActuatorDatasetTest, BadDataAreRefusedWithFilePathSampleAndValue) {
  write_rig_files();
  const fs::path p = write_description(good_description());
  const fs::path input = (dir_ / "data" / "input.mat").lexically_normal();
  auto message = [&] { return error_of([&] { (void)load_actuator_dataset(p); }); };

  write_duty(input, {0.0, 0.5, 0.5, 1.0}, {0, 0, 0, 0});
  EXPECT_NE(message().find(input.string() + ": Duty.time: sample 3: time must increase strictly, got 0.5 "
                                            "after 0.5 at sample 2"), std::string::npos) << message();
  write_duty(input, {0.0, 0.5, 1.0}, {0, 150.0, 0});
  EXPECT_NE(message().find(input.string() + ": Duty.signals.values: sample 2 (t = 0.5): a duty cycle must be "
                                            "in [0, 1] (or [0, 100] %), got 150.0 %"), std::string::npos) << message();
  write_duty(input, {0.0, 0.5, 1.0}, {0, std::nan(""), 0});
  EXPECT_NE(message().find(input.string() + ": Duty.signals.values: sample 2 (t = 0.5): value is not finite, got nan"),
            std::string::npos) << message();
  write_duty(input, {0.0, 0.5}, {0, 0});  // ends before the output's last time 0.995 s
  EXPECT_NE(message().find(input.string() + ": Duty.time: test \"step\": the time base (the output's time, "
                                            "0.005 … 0.995 s) must lie within this signal's time 0.0 … 0.5 s"),
            std::string::npos) << message();
  std::vector<test::MatValue> in;
  in.push_back(test::mat_column("Duty", {0.0, 1.0}));
  test::write_mat_file(input, test::mat_formats()[2], std::move(in));
  EXPECT_NE(message().find(input.string() + ": Duty.time: field \"time\" asked of Duty, which is not a "
                                            "struct, got double 2×1"), std::string::npos) << message();
  fs::remove(input);
  EXPECT_NE(message().find(input.string() + ": cannot open MAT file: no such file"), std::string::npos) << message();
}

// The shipped description of the PWM-driven linear actuator: three tests,
// read from ../shared/data/actuator-linear-pwm (not copied into the project).
TEST(ShippedActuatorDataset, LoadsTheLinearPwmTests) {
  SMASIM_REQUIRE_SHARED_DATA(dir, "actuator-linear-pwm", "SensorInput_Step01.mat");
  const fs::path description = fs::path(SMASIM_SOURCE_DIR) / "data/measured/actuator_linear_pwm/dataset.toml";
  const ActuatorDataset d =
      load_actuator_dataset(description, {.shared_data_root = test::shared_data_root()});
  ASSERT_EQ(d.tests.size(), 3u);
  struct Expected {
    const char* name;
    std::size_t input_samples, output_samples;
    double end_s;
  };
  const Expected expected[] = {{"Step01", 50001, 5000, 50.0}, {"Step02", 70001, 7000, 70.0},
                               {"Ramp01", 50001, 5000, 50.0}};
  for (std::size_t k = 0; k < 3; ++k) {
    const ActuatorTest& t = d.tests[k];
    SCOPED_TRACE(t.name);
    EXPECT_EQ(t.name, expected[k].name);
    EXPECT_EQ(t.source.input.quantity, ActuatorQuantity::pwm_duty);
    EXPECT_EQ(t.source.input.supply_voltage_v, 25.0);
    EXPECT_EQ(t.source.output.quantity, ActuatorQuantity::displacement);
    // Duty at 1 kHz over [0, end], position at 100 Hz over [0, end − 0.01 s].
    ASSERT_EQ(t.input.time_s.size(), expected[k].input_samples);
    ASSERT_EQ(t.output.time_s.size(), expected[k].output_samples);
    EXPECT_EQ(t.input.time_s.front(), 0.0);
    EXPECT_NEAR(t.input.time_s.back(), expected[k].end_s, 1e-9);
    EXPECT_EQ(t.output.time_s.front(), 0.0);
    EXPECT_NEAR(t.output.time_s.back(), expected[k].end_s - 0.01, 1e-9);
    EXPECT_EQ(t.time_s, t.output.time_s);
    EXPECT_EQ(t.input_on_time_base.size(), t.time_s.size());
    // The duty cycle is a fraction in [0, 0.2], 0 before the test's start.
    const auto [dmin, dmax] = std::minmax_element(t.input.values.begin(), t.input.values.end());
    EXPECT_EQ(*dmin, 0.0);
    EXPECT_NEAR(*dmax, 0.2, 1e-12);
    EXPECT_EQ(t.input_on_time_base.front(), 0.0);
    // The slider starts within 0.3 mm of its zero and strokes 16.5-17 mm (README: about 16.5 mm).
    const auto [xmin, xmax] = std::minmax_element(t.output.values.begin(), t.output.values.end());
    EXPECT_LT(std::abs(t.output.values.front()), 0.3e-3);
    EXPECT_GT(*xmax - *xmin, 16.5e-3);
    EXPECT_LT(*xmax - *xmin, 17.5e-3);
    // The potentiometer map reproduces the rig's own position log.
    const MatFile position(dir / ("SensorPosition_" + t.name + ".mat"));
    const std::vector<double> logged = position.vector("SensorPosition", "signals.values");
    ASSERT_EQ(logged.size(), t.output.values.size());
    for (std::size_t i = 0; i < logged.size(); ++i) ASSERT_NEAR(t.output.values[i], logged[i], 1e-12) << i;
  }
  // Step02 heats from 10 s to 30 s and cools back: on at 20 s, off at 40 s.
  const ActuatorTest& step02 = d.tests[1];
  EXPECT_NEAR(step02.input_on_time_base[2000], 0.2, 1e-9);
  EXPECT_LT(step02.input_on_time_base[4000], 1e-12);
}

}  // namespace
}  // namespace smasim::io
