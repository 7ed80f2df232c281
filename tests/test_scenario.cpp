/// Tests of validation/scenario: the shipped scenario files load with the
/// contents MODEL.md §6 describes, the documented defaults apply, every kind
/// of bad input is reported as io::InputError naming the file and the key,
/// and parameter paths resolve against the scenario's folder.

#include "simulation/scenario.h"

#include <gtest/gtest.h>

#include "solver/integrator_registry.h"
#include <unistd.h>

#include <cstddef>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include "io/input_error.h"

#ifndef SMASIM_SOURCE_DIR
#error "SMASIM_SOURCE_DIR must name the repository root (tests/CMakeLists.txt defines it)"
#endif

namespace smasim::simulation {
namespace {

namespace fs = std::filesystem;
using models::Interpolation;
using models::KineticsVariant;

const fs::path kScenarioDir = fs::path(SMASIM_SOURCE_DIR) / "data" / "scenarios";

/// A fresh directory under the system's temporary directory, removed with
/// everything in it at the end of the test.
class TempDir {
 public:
  explicit TempDir(const std::string& name)
      : path_(fs::temp_directory_path() /
              ("smasim_test_scenario_" + std::to_string(::getpid()) + "_" + name)) {
    std::error_code ec;
    fs::remove_all(path_, ec);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const fs::path& path() const { return path_; }
  /// Writes `text` to `relative` (creating folders) and returns its path.
  fs::path write(const fs::path& relative, const std::string& text) const {
    const fs::path p = path_ / relative;
    fs::create_directories(p.parent_path());
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }

 private:
  fs::path path_;
};

/// The message of the InputError that `parse_scenario(text, source, base)`
/// throws; fails the test when nothing or something else is thrown.
std::string error_of(const std::string& text, const fs::path& base,
                     const std::string& source = "bad.toml") {
  try {
    parse_scenario(text, source, base);
  } catch (const io::InputError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "threw something other than io::InputError: " << e.what();
    return {};
  }
  ADD_FAILURE() << "no io::InputError for:\n" << text;
  return {};
}

/// The message of the InputError that `load_scenario(path)` throws.
std::string load_error_of(const fs::path& path) {
  try {
    load_scenario(path);
  } catch (const io::InputError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "threw something other than io::InputError: " << e.what();
    return {};
  }
  ADD_FAILURE() << "no io::InputError for " << path;
  return {};
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

/// Problems are reported one per line as `<source>: <key>: ...`; nested
/// messages (a parameter file's, toml11's) add lines that do not start so.
std::size_t problem_count(const std::string& message, const std::string& source = "bad.toml") {
  std::size_t n = 0;
  for (const std::string& line : lines_of(message))
    if (line.rfind(source + ": ", 0) == 0) ++n;
  return n;
}

// --------------------------------------------------------------------------
// The shipped scenarios (data/scenarios/, MODEL.md §6)

TEST(ShippedScenario, MajorLoopIsTheVoltageTriangleOfFig3) {
  const fs::path path = kScenarioDir / "major_loop.toml";
  const Scenario s = load_scenario(path);
  EXPECT_EQ(s.name, "major_loop");
  EXPECT_EQ(s.kind, ScenarioKind::actuator);
  EXPECT_EQ(s.drive, models::ThermalDrive::voltage);
  EXPECT_EQ(s.variants, (std::vector<KineticsVariant>{KineticsVariant::modified, KineticsVariant::original,
                                                      KineticsVariant::tanaka, KineticsVariant::tanaka_original,
                                                      KineticsVariant::brinson}));
  EXPECT_EQ(s.t_end_s, 200.0);
  EXPECT_EQ(s.voltage.times(), (std::vector<double>{0.0, 100.0, 200.0}));
  EXPECT_EQ(s.voltage.values(), (std::vector<double>{0.0, 4.0, 0.0}));
  EXPECT_EQ(s.voltage.interpolation(), Interpolation::linear);
  EXPECT_EQ(s.voltage.value(50.0), 2.0);
  EXPECT_EQ(s.output_interval_s, 0.1);
  EXPECT_EQ(s.solver.name, "ida");
  EXPECT_EQ(s.solver.relative_tolerance, 1e-8);
  EXPECT_EQ(s.solver.absolute_tolerance, 1e-10);
  EXPECT_EQ(s.parameters_source, "default");
  EXPECT_EQ(s.parameters.rig.inertia, models::PlantParameters{}.rig.inertia);
  EXPECT_EQ(s.source, path.string());
  EXPECT_FALSE(s.description.empty());
}

TEST(ShippedScenario, MinorActuatorIsSequenceBOfFig4) {
  const Scenario s = load_scenario(kScenarioDir / "minor_actuator.toml");
  EXPECT_EQ(s.name, "minor_actuator");
  EXPECT_EQ(s.kind, ScenarioKind::actuator);
  EXPECT_EQ(s.drive, models::ThermalDrive::prescribed_temperature);
  EXPECT_EQ(s.variants,
            (std::vector<KineticsVariant>{KineticsVariant::modified, KineticsVariant::original,
                                          KineticsVariant::tanaka, KineticsVariant::tanaka_original,
                                                      KineticsVariant::brinson}));
  EXPECT_EQ(s.t_end_s, 70.0);
  EXPECT_EQ(s.temperature_c.times(),
            (std::vector<double>{0, 10, 20, 30, 40, 50, 60, 70}));
  EXPECT_EQ(s.temperature_c.values(),
            (std::vector<double>{20, 52, 51, 60, 35, 36, 10, 20}));
  EXPECT_EQ(s.temperature_c.interpolation(), Interpolation::linear);
  EXPECT_EQ(s.output_interval_s, 0.05);
  EXPECT_EQ(s.parameters_source, "default");
}

TEST(ShippedScenario, MinorIsobaricIsSequenceAOfFig4) {
  const Scenario s = load_scenario(kScenarioDir / "minor_isobaric.toml");
  EXPECT_EQ(s.name, "minor_isobaric");
  EXPECT_EQ(s.kind, ScenarioKind::material_point);
  EXPECT_EQ(s.variants,
            (std::vector<KineticsVariant>{KineticsVariant::modified, KineticsVariant::original,
                                          KineticsVariant::tanaka, KineticsVariant::tanaka_original,
                                                      KineticsVariant::brinson}));
  EXPECT_EQ(s.t_end_s, 80.0);
  EXPECT_EQ(s.temperature_c.times(),
            (std::vector<double>{0, 10, 20, 30, 40, 50, 60, 70, 80}));
  EXPECT_EQ(s.temperature_c.values(),
            (std::vector<double>{20, 53, 50, 58, 32, 35, 30, 10, 20}));
  EXPECT_EQ(s.temperature_c.interpolation(), Interpolation::linear);
  EXPECT_EQ(s.sigma_mpa.times(), std::vector<double>{0.0});
  EXPECT_EQ(s.sigma_mpa.values(), std::vector<double>{150.0});
  EXPECT_EQ(s.sigma_mpa.value(79.0), 150.0);  // one point: held for ever
  EXPECT_EQ(s.output_interval_s, 0.05);
  EXPECT_EQ(s.parameters_source, "default");
}

TEST(ShippedScenario, EveryFileInTheFolderLoadsAndIsNamedAfterItself) {
  int count = 0;
  for (const auto& entry : fs::directory_iterator(kScenarioDir)) {
    if (entry.path().extension() != ".toml") continue;
    ++count;
    SCOPED_TRACE(entry.path().string());
    Scenario s;
    ASSERT_NO_THROW(s = load_scenario(entry.path()));
    EXPECT_EQ(s.name, entry.path().stem().string());
    std::ifstream in(entry.path(), std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    EXPECT_EQ(s.text, text.str());  // stored verbatim in every output
  }
  EXPECT_EQ(count, 6);  // major_loop, minor_isobaric, minor_actuator, step_tdc, linear_pwm_step, linear_pwm_tdc
}

// --------------------------------------------------------------------------
// Defaults and accepted forms

TEST(Scenario, MinimalFileTakesTheDocumentedDefaults) {
  const Scenario s = parse_scenario(
      "name = \"m\"\nt_end = 10\n[voltage]\ntimes = [0]\nvalues = [2]\n", "m.toml", "/nowhere");
  EXPECT_EQ(s.name, "m");
  EXPECT_EQ(s.description, "");
  EXPECT_EQ(s.kind, ScenarioKind::actuator);
  EXPECT_EQ(s.drive, models::ThermalDrive::voltage);
  EXPECT_EQ(s.variants, std::vector<KineticsVariant>{KineticsVariant::modified});
  EXPECT_EQ(s.t_end_s, 10.0);  // integers are numbers
  EXPECT_EQ(s.parameters_source, "default");
  EXPECT_EQ(s.voltage.interpolation(), Interpolation::linear);
  EXPECT_EQ(s.voltage.value(5.0), 2.0);
  EXPECT_EQ(s.output_interval_s, 0.05);
  EXPECT_EQ(s.solver.name, "ida");
  EXPECT_EQ(s.solver.relative_tolerance, 1e-8);
  EXPECT_EQ(s.solver.absolute_tolerance, 1e-10);
  EXPECT_EQ(s.solver.max_steps, 50000);
  EXPECT_EQ(s.solver.max_step_s, 0.0);
  EXPECT_FALSE(s.solver.double_crossings.has_value());  // each integrator its default
  EXPECT_EQ(s.chattering.max_events, 25);
  EXPECT_EQ(s.chattering.window_s, 1e-6);
  EXPECT_EQ(s.source, "m.toml");
}

TEST(Scenario, EveryOptionalKeyIsRead) {
  const Scenario s = parse_scenario(
      "name = \"All_keys_2\"\ndescription = \"d\"\nkind = \"actuator\"\n"
      "variants = [\"original\", \"modified\"]\nparameters = \"default\"\nt_end = 5.0\n"
      "[voltage]\ntimes = [0.0, 1.0, 2.5]\nvalues = [0.0, 4.0, 1]\ninterpolation = \"constant\"\n"
      "[output]\ninterval = 5.0\n"
      "[solver]\nname = \"ida\"\nrtol = 1e-6\natol = 1e-9\nmax_steps = 1000\nmax_step = 0.01\n"
      "double_crossings = \"warn\"\n"
      "[events]\nmax_events_in_window = 7\nwindow = 0.5\n",
      "all.toml", "/nowhere");
  EXPECT_EQ(s.name, "All_keys_2");
  EXPECT_EQ(s.description, "d");
  EXPECT_EQ(s.variants,
            (std::vector<KineticsVariant>{KineticsVariant::original, KineticsVariant::modified}));
  EXPECT_EQ(s.voltage.interpolation(), Interpolation::constant);
  EXPECT_EQ(s.voltage.value(0.5), 0.0);   // constant: the left point's value
  EXPECT_EQ(s.voltage.value(1.0), 4.0);
  EXPECT_EQ(s.voltage.value(100.0), 1.0); // held after the last point
  EXPECT_EQ(s.output_interval_s, 5.0);    // = t_end is allowed
  EXPECT_EQ(s.solver.relative_tolerance, 1e-6);
  EXPECT_EQ(s.solver.absolute_tolerance, 1e-9);
  EXPECT_EQ(s.solver.max_steps, 1000);
  EXPECT_EQ(s.solver.max_step_s, 0.01);
  EXPECT_EQ(s.solver.double_crossings, smasim::solver::DoubleCrossingCheck::warn);
  EXPECT_EQ(s.chattering.max_events, 7);
  EXPECT_EQ(s.chattering.window_s, 0.5);
}

TEST(Scenario, RangeEndsAreAllowed) {
  // t_end = 1e9 s needs an output interval of at least 100 s (at most 1e7 rows).
  const Scenario s = parse_scenario(
      "name = \"_\"\nt_end = 1e9\n[voltage]\ntimes = [0.0, 1e9]\nvalues = [0.0, 4.0]\n"
      "[output]\ninterval = 100.0\n"
      "[solver]\nrtol = 1e-14\natol = 1.0\nmax_steps = 100000000\nmax_step = 0.0\n"
      "[events]\nmax_events_in_window = 1\n",
      "ends.toml", "/nowhere");
  EXPECT_EQ(s.solver.relative_tolerance, 1e-14);
  EXPECT_EQ(s.solver.absolute_tolerance, 1.0);
  EXPECT_EQ(s.solver.max_steps, 100000000);
  EXPECT_EQ(s.chattering.max_events, 1);
  EXPECT_EQ(s.voltage.value(5e8), 2.0);
  const Scenario upper = parse_scenario(
      "name = \"u\"\nt_end = 1.0\n[voltage]\ntimes = [0.0]\nvalues = [0.0]\n[solver]\nrtol = 1e-2\n",
      "ends.toml", "/nowhere");
  EXPECT_EQ(upper.solver.relative_tolerance, 1e-2);
}

TEST(Scenario, WorkLimitsAcceptTheirBoundsAndIgnoreWhatTheRunDoesNotUse) {
  // The printed bounds themselves are accepted (t_end/1e8 and t_end/1e9),
  // with the evaluation limit that 1e9 rk4 steps need (4 per step).
  const Scenario s = parse_scenario(
      "name = \"w\"\nt_end = 10.0\n[voltage]\ntimes = [0.0]\nvalues = [1.0]\n"
      "[output]\ninterval = 1e-07\n[solver]\nname = \"rk4\"\nstep = 1e-08\nmax_step = 1e-08\n"
      "max_evaluations = 4000000000\n",
      "w.toml", "/nowhere");
  EXPECT_EQ(s.output_interval_s, 1e-7);
  EXPECT_EQ(s.solver.fixed_step_s, 1e-8);
  EXPECT_EQ(s.solver.max_step_s, 1e-8);
  // rk4's step is not used by ida; [output] is not used by a closed loop.
  EXPECT_NO_THROW(parse_scenario(
      "name = \"w\"\nt_end = 10.0\n[voltage]\ntimes = [0.0]\nvalues = [1.0]\n[solver]\nstep = 1e-300\n",
      "w.toml", "/nowhere"));
  EXPECT_NO_THROW(parse_scenario(
      "name = \"w\"\nt_end = 10.0\n[controller]\nlaw = \"tdc\"\n[output]\ninterval = 1e-300\n",
      "w.toml", "/nowhere"));
}

TEST(Scenario, AFixedStepWhoseWorkExceedsTheEvaluationLimitIsRefusedBeforeTheRun) {
  // 200 s at h = 4e-7 s: 5e8 rk4 steps (within their own bound of 1e9), at
  // least 2e9 evaluations, over the default limit of 1e9 (the run would
  // stop there after hours).
  const std::string text =
      "name = \"w\"\nt_end = 200.0\n[voltage]\ntimes = [0.0]\nvalues = [1.0]\n"
      "[solver]\nname = \"rk4\"\nstep = 4e-07\n";
  try {
    (void)parse_scenario(text, "w.toml", "/nowhere");
    ADD_FAILURE() << "accepted";
  } catch (const io::InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("w.toml: solver.step: rk4 at step 4e-07 s over t_end = 200.0 s needs at least 2e+09 "
                     "right-hand-side evaluations (4 per step), more than solver.max_evaluations = 1e+09 "
                     "(the default)"),
              std::string::npos)
        << m;
  }
  // Raised to what the step needs, it is accepted; ida ignores the step.
  EXPECT_NO_THROW(parse_scenario(text + "max_evaluations = 2000000000\n", "w.toml", "/nowhere"));
  EXPECT_NO_THROW(parse_scenario(
      "name = \"w\"\nt_end = 200.0\n[voltage]\ntimes = [0.0]\nvalues = [1.0]\n[solver]\nstep = 1e-07\n",
      "w.toml", "/nowhere"));
}

TEST(Scenario, ActuatorWithPrescribedTemperature) {
  const Scenario s = parse_scenario(
      "name = \"t\"\nt_end = 20.0\n[temperature]\ntimes = [0.0, 10.0]\nvalues = [20.0, -10.5]\n",
      "t.toml", "/nowhere");
  EXPECT_EQ(s.kind, ScenarioKind::actuator);
  EXPECT_EQ(s.drive, models::ThermalDrive::prescribed_temperature);
  EXPECT_EQ(s.temperature_c.value(5.0), 4.75);
  EXPECT_EQ(s.temperature_c.value(-1.0), 20.0);  // held before the first point
}

TEST(Scenario, VoltageLimitIsTheParameterFilesVmax) {
  TempDir dir("vmax");
  dir.write("v5.toml", "[rig]\nV_max = 5.0\n");
  const Scenario s = parse_scenario(
      "name = \"v\"\nt_end = 1.0\nparameters = \"v5.toml\"\n[voltage]\ntimes = [0.0]\nvalues = [4.5]\n",
      "v.toml", dir.path());
  EXPECT_EQ(s.parameters.rig.max_voltage, 5.0);
  EXPECT_EQ(s.voltage.value(0.0), 4.5);
}

// --------------------------------------------------------------------------
// Bad input: one row per problem

/// One row: a bad scenario text, the key its problem must be reported at
/// (empty for problems of the whole file), further substrings of the message,
/// and how many problem lines (`bad.toml: ...`) the message must have.
struct BadScenario {
  std::string name;
  std::string text;
  std::string key;
  std::vector<std::string> expected;
  std::size_t problems = 1;
};

// gtest prints a parameter as its row name, not as a byte dump.
void PrintTo(const BadScenario& row, std::ostream* out) { *out << row.name; }

// Pieces of valid files that rows combine with one fault each.
const std::string kHead = "name = \"x\"\nt_end = 10.0\n";
const std::string kVoltage = "[voltage]\ntimes = [0.0, 5.0]\nvalues = [0.0, 1.0]\n";
const std::string kTemperature = "[temperature]\ntimes = [0.0, 5.0]\nvalues = [20.0, 50.0]\n";
const std::string kStress = "[stress]\ntimes = [0.0]\nvalues = [150.0]\n";
const std::string kMaterialPoint = "name = \"x\"\nt_end = 10.0\nkind = \"material_point\"\n";

/// A [voltage] table with the given arrays (TOML text).
std::string voltage(const std::string& times, const std::string& values,
                    const std::string& extra = "") {
  return "[voltage]\ntimes = " + times + "\nvalues = " + values + "\n" + extra;
}

// clang-format off
const BadScenario kBadScenarios[] = {
    // wrong types
    {"t_end_string",          "name = \"x\"\nt_end = \"10\"\n" + kVoltage, "t_end", {"must be a number (s), got a string \"10\""}},
    {"t_end_boolean",         "name = \"x\"\nt_end = true\n" + kVoltage, "t_end", {"got a boolean true"}},
    {"name_number",           "name = 5\nt_end = 10.0\n" + kVoltage, "name", {"must be a string, got an integer 5"}},
    {"description_number",    kHead + "description = 1.5\n" + kVoltage, "description", {"must be a string"}},
    {"kind_number",           kHead + "kind = 1\n" + kVoltage, "kind", {"must be a string"}},
    {"times_element_string",  kHead + voltage("[0.0, \"5\"]", "[0.0, 1.0]"), "voltage.times[1]", {"must be a number (s), got a string \"5\""}},
    {"values_element_boolean",kHead + voltage("[0.0, 5.0]", "[0.0, false]"), "voltage.values[1]", {"must be a number (V), got a boolean false"}},
    {"values_element_array",  kHead + voltage("[0.0, 5.0]", "[0.0, [1.0]]"), "voltage.values[1]", {"got an array"}},
    {"times_not_array",       kHead + voltage("5.0", "[0.0]"), "voltage.times", {"must be a non-empty array of numbers (s), got a float 5.0"}},
    {"times_empty",           kHead + voltage("[]", "[0.0]"), "voltage.times", {"non-empty array"}},
    {"voltage_not_table",     kHead + "voltage = 3.0\n", "voltage", {"must be a table, got a float 3.0"}},
    {"output_not_table",      kHead + "output = 0.1\n" + kVoltage, "output", {"must be a table"}},
    {"variants_not_array",    kHead + "variants = \"modified\"\n" + kVoltage, "variants", {"non-empty array of strings"}},
    {"max_steps_float",       kHead + kVoltage + "[solver]\nmax_steps = 1000.5\n", "solver.max_steps", {"must be an integer in [1, 100000000], got a float"}},
    {"max_steps_string",      kHead + kVoltage + "[solver]\nmax_steps = \"many\"\n", "solver.max_steps", {"must be an integer"}},
    {"max_events_float",      kHead + kVoltage + "[events]\nmax_events_in_window = 2.5\n", "events.max_events_in_window", {"must be an integer"}},
    // unknown keys and tables
    {"unknown_top_level_key", kHead + "speed = 1\n" + kVoltage, "speed", {"unknown key", "allowed here: name, description, kind"}},
    {"unknown_top_level_table", kHead + kVoltage + "[plant]\nJ = 1e-6\n", "plant", {"unknown table"}},
    {"unknown_solver_key",    kHead + kVoltage + "[solver]\norder = 2\n", "solver.order", {"unknown key", "allowed here: name, method, rtol, atol, max_steps, max_step"}},
    {"arkode_method_unknown", kHead + kVoltage + "[solver]\nname = \"arkode\"\nmethod = \"bdf\"\n", "solver.method", {"must be one of \"dirk\", \"erk\", \"imex\" for integrator \"arkode\"", "got \"bdf\""}},
    {"method_without_methods", kHead + kVoltage + "[solver]\nname = \"ida\"\nmethod = \"bdf\"\n", "solver.method", {"is not used by integrator \"ida\"", "got \"bdf\""}},
    {"double_crossings_bad",  kHead + kVoltage + "[solver]\ndouble_crossings = \"maybe\"\n", "solver.double_crossings", {"\"locate\"", "\"warn\"", "\"off\"", "maybe"}},
    {"double_crossings_bool", kHead + kVoltage + "[solver]\ndouble_crossings = true\n", "solver.double_crossings", {"must be"}},
    {"unknown_output_key",    kHead + kVoltage + "[output]\nstep = 0.1\n", "output.step", {"unknown key", "allowed here: interval"}},
    {"unknown_voltage_key",   kHead + voltage("[0.0, 5.0]", "[0.0, 1.0]", "slope = 1.0\n"), "voltage.slope", {"unknown key", "allowed here: times, values, interpolation"}},
    {"unknown_voltage_table", kHead + kVoltage + "[voltage.extra]\na = 1\n", "voltage.extra", {"unknown table"}},
    {"unknown_events_key",    kHead + kVoltage + "[events]\nlimit = 3\n", "events.limit", {"unknown key", "max_events_in_window, window"}},
    {"misspelt_times",        kHead + "[voltage]\ntime = [0.0]\nvalues = [0.0]\n", "voltage.time", {"unknown key"}, 2},
    // missing keys
    {"missing_name",          "t_end = 10.0\n" + kVoltage, "name", {"is required"}},
    {"missing_t_end",         "name = \"x\"\n" + kVoltage, "t_end", {"is required"}},
    {"missing_times",         kHead + "[voltage]\nvalues = [0.0]\n", "voltage.times", {"is required"}},
    {"missing_values",        kHead + "[voltage]\ntimes = [0.0]\n", "voltage.values", {"is required"}},
    // ranges and non-finite numbers
    {"t_end_zero",            "name = \"x\"\nt_end = 0.0\n" + kVoltage, "t_end", {"must be in (0.0, 1e+09] s, got 0.0"}},
    {"t_end_negative",        "name = \"x\"\nt_end = -5\n" + kVoltage, "t_end", {"got -5.0"}},
    {"t_end_nan",             "name = \"x\"\nt_end = nan\n" + kVoltage, "t_end", {"got nan"}},
    {"t_end_inf",             "name = \"x\"\nt_end = inf\n" + kVoltage, "t_end", {"got inf"}},
    {"times_nan",             kHead + voltage("[0.0, nan]", "[0.0, 1.0]"), "voltage.times[1]", {"got nan"}},
    {"values_minus_inf",      kHead + voltage("[0.0, 5.0]", "[0.0, -inf]"), "voltage.values[1]", {"got -inf"}},
    {"times_negative",        kHead + voltage("[-1.0, 5.0]", "[0.0, 1.0]"), "voltage.times[0]", {"must be in [0.0, 1e+09] s"}},
    {"times_repeated",        kHead + voltage("[0.0, 5.0, 5.0]", "[0.0, 1.0, 2.0]"), "voltage.times[2]", {"times must increase strictly, got 5.0 after 5.0"}},
    {"times_decreasing",      kHead + voltage("[0.0, 5.0, 3.0]", "[0.0, 1.0, 2.0]"), "voltage.times[2]", {"got 3.0 after 5.0"}},
    {"values_too_few",        kHead + voltage("[0.0, 5.0, 6.0]", "[0.0, 1.0]"), "voltage.values", {"must have as many entries as times (3), got 2"}},
    {"values_too_many",       kHead + voltage("[0.0]", "[0.0, 1.0]"), "voltage.values", {"as many entries as times (1), got 2"}},
    {"voltage_above_vmax",    kHead + voltage("[0.0, 5.0]", "[0.0, 4.5]"), "voltage.values[1]", {"must be in [0.0, 4.0] V, got 4.5"}},
    {"voltage_negative",      kHead + voltage("[0.0, 5.0]", "[-0.1, 1.0]"), "voltage.values[0]", {"must be in [0.0, 4.0] V, got -0.1"}},
    {"voltage_above_file_vmax", kHead + "parameters = \"vmax3.toml\"\n" + voltage("[0.0, 5.0]", "[0.0, 3.5]"), "voltage.values[1]", {"must be in [0.0, 3.0] V"}},
    {"temperature_below_absolute_zero", kHead + "[temperature]\ntimes = [0.0]\nvalues = [-300.0]\n", "temperature.values[0]", {"degC"}},
    {"stress_negative",       kMaterialPoint + kTemperature + "[stress]\ntimes = [0.0]\nvalues = [-1.0]\n", "stress.values[0]", {"must be in [0.0, 2000.0] MPa"}},
    {"interpolation_cubic",   kHead + voltage("[0.0, 5.0]", "[0.0, 1.0]", "interpolation = \"cubic\"\n"), "voltage.interpolation", {"must be one of \"linear\", \"constant\", got \"cubic\""}},
    {"interpolation_number",  kHead + voltage("[0.0, 5.0]", "[0.0, 1.0]", "interpolation = 1\n"), "voltage.interpolation", {"must be a string"}},
    {"rtol_too_large",        kHead + kVoltage + "[solver]\nrtol = 0.1\n", "solver.rtol", {"must be in [1e-14, 0.01] 1, got 0.1"}},
    {"rtol_too_small",        kHead + kVoltage + "[solver]\nrtol = 1e-16\n", "solver.rtol", {"got 1e-16"}},
    {"rtol_nan",              kHead + kVoltage + "[solver]\nrtol = nan\n", "solver.rtol", {"got nan"}},
    {"atol_zero",             kHead + kVoltage + "[solver]\natol = 0.0\n", "solver.atol", {"must be in (0.0, 1.0]"}},
    {"max_steps_zero",        kHead + kVoltage + "[solver]\nmax_steps = 0\n", "solver.max_steps", {"got an integer 0"}},
    {"max_step_negative",     kHead + kVoltage + "[solver]\nmax_step = -1.0\n", "solver.max_step", {"must be in [0.0, 1e+09] s"}},
    {"solver_unknown",        kHead + kVoltage + "[solver]\nname = \"euler\"\n", "solver.name", {"must be one of \"ida\", \"cvode\", \"dopri5\", \"rk4\"", "got \"euler\""}},
    {"rk4_step_zero",         kHead + kVoltage + "[solver]\nname = \"rk4\"\nstep = 0.0\n", "solver.step", {"must be in (0.0, 10.0] s"}},
    {"output_interval_above_t_end", kHead + kVoltage + "[output]\ninterval = 20.0\n", "output.interval", {"must be in (0.0, 10.0] s, got 20.0"}},
    {"output_interval_zero",  kHead + kVoltage + "[output]\ninterval = 0\n", "output.interval", {"got 0.0"}},
    // work limits: at most 1e8 output rows or samples, 1e9 forced steps (scenario.h)
    {"output_interval_tiny",  kHead + kVoltage + "[output]\ninterval = 1e-300\n", "output.interval", {"must be at least t_end/1e8 = 1e-07 s (at most 1e8 output rows), got 1e-300"}},
    {"output_interval_just_below", kHead + kVoltage + "[output]\ninterval = 9.99e-8\n", "output.interval", {"got 9.99e-08"}},
    {"output_interval_default_for_huge_t_end", "name = \"x\"\nt_end = 1e9\n" + kVoltage, "output.interval", {"must be at least t_end/1e8 = 10.0 s", "got 0.05 (the default, too small for t_end = 1e+09 s)"}},
    {"output_interval_invalid_reported_once", "name = \"x\"\nt_end = 1e9\n" + kVoltage + "[output]\ninterval = 0\n", "output.interval", {"must be in (0.0, 1e+09] s, got 0.0"}},
    {"rk4_step_tiny",         kHead + kVoltage + "[solver]\nname = \"rk4\"\nstep = 1e-300\n", "solver.step", {"must be at least t_end/1e9 = 1e-08 s (at most 1e9 rk4 steps), got 1e-300"}},
    {"rk4_step_default_for_huge_t_end", "name = \"x\"\nt_end = 1e9\n" + kVoltage + "[output]\ninterval = 1e6\n[solver]\nname = \"rk4\"\n", "solver.step", {"must be at least t_end/1e9 = 1.0 s", "got 0.05 (the default"}},
    {"max_step_tiny",         kHead + kVoltage + "[solver]\nmax_step = 1e-300\n", "solver.max_step", {"must be 0 (no limit) or at least t_end/1e9 = 1e-08 s (at most 1e9 steps), got 1e-300"}},
    {"controller_period_tiny", kHead + "[controller]\nlaw = \"tdc\"\nperiod = 1e-300\n", "controller.period", {"must be at least t_end/1e8 = 1e-07 s (at most 1e8 samples, one output row each), got 1e-300"}},
    {"controller_period_default_for_huge_t_end", "name = \"x\"\nt_end = 1e9\n[controller]\nlaw = \"tdc\"\n", "controller.period", {"got 0.05 (the default, too small for t_end = 1e+09 s)"}},
    {"events_window_zero",    kHead + kVoltage + "[events]\nwindow = 0.0\n", "events.window", {"must be in (0.0, 1e+09] s"}},
    {"events_max_zero",       kHead + kVoltage + "[events]\nmax_events_in_window = 0\n", "events.max_events_in_window", {"in [1, 1000000]"}},
    // choices and lists
    {"kind_not_allowed",      kHead + "kind = \"beam\"\n" + kVoltage, "kind", {"must be one of \"actuator\", \"material_point\", got \"beam\""}},
    {"variants_unknown",      kHead + "variants = [\"modified\", \"brinson1993\"]\n" + kVoltage, "variants", {"entries must be strings from \"modified\", \"original\", \"tanaka\", \"tanaka_original\", \"brinson\", got a string \"brinson1993\""}},
    {"variants_not_strings",  kHead + "variants = [1]\n" + kVoltage, "variants", {"got an integer 1"}},
    {"variants_duplicate",    kHead + "variants = [\"original\", \"modified\", \"original\"]\n" + kVoltage, "variants", {"lists \"original\" twice"}},
    {"variants_empty",        kHead + "variants = []\n" + kVoltage, "variants", {"non-empty array"}},
    // rules between tables
    {"actuator_both_drives",  kHead + kVoltage + kTemperature, "voltage", {"exactly one of [voltage], [current], [pwm], [temperature] and [controller]"}},
    {"actuator_no_drive",     kHead, "voltage", {"exactly one of [voltage], [current], [pwm], [temperature] and [controller]"}},
    {"actuator_with_stress",  kHead + kVoltage + kStress, "stress", {"only a material_point scenario has a [stress] table"}},
    {"material_point_no_stress", kMaterialPoint + kTemperature, "stress", {"a material_point scenario needs [stress]"}},
    {"material_point_no_temperature", kMaterialPoint + kStress, "temperature", {"needs [temperature]"}},
    {"material_point_with_voltage", kMaterialPoint + kVoltage + kTemperature + kStress, "voltage", {"a material_point scenario has no [voltage] table"}},
    // parameters
    {"parameters_missing_file", kHead + "parameters = \"no_such_params.toml\"\n" + kVoltage, "parameters", {"cannot be used", "no_such_params.toml: cannot be read: no such file"}},
    {"parameters_bad_value",  kHead + "parameters = \"bad_params.toml\"\n" + kVoltage, "parameters", {"cannot be used", "bad_params.toml: rig.J: must be greater than 0"}},
    {"parameters_bad_type",   kHead + "parameters = \"wrong_type.toml\"\n" + kVoltage, "parameters", {"wrong_type.toml: material.E: must be a number (MPa), got a string"}},
    {"parameters_directory",  kHead + "parameters = \"sub\"\n" + kVoltage, "parameters", {"is a directory"}},
    {"parameters_number",     kHead + "parameters = 5\n" + kVoltage, "parameters", {"must be a string"}},
    // the name
    {"name_with_dash",        "name = \"major-loop\"\nt_end = 10.0\n" + kVoltage, "name", {"must be letters, digits and '_'", "got \"major-loop\""}},
    {"name_with_space",       "name = \"a b\"\nt_end = 10.0\n" + kVoltage, "name", {"got \"a b\""}},
    {"name_with_slash",       "name = \"a/b\"\nt_end = 10.0\n" + kVoltage, "name", {"HDF5 group"}},
    {"name_non_ascii",        "name = \"caf\xC3\xA9\"\nt_end = 10.0\n" + kVoltage, "name", {"must be letters"}},
    {"name_empty",            "name = \"\"\nt_end = 10.0\n" + kVoltage, "name", {"got \"\""}},
    // not TOML at all
    {"syntax_error",          "name = \nt_end = 10.0\n", "", {"bad.toml: not valid TOML"}},
    {"unterminated_string",   "name = \"x\nt_end = 10.0\n", "", {"bad.toml: not valid TOML"}},
    {"duplicate_key",         kHead + "t_end = 20.0\n" + kVoltage, "", {"bad.toml: not valid TOML"}},
    {"empty_text",            "", "name", {"is required", "bad.toml: t_end: is required", "bad.toml: voltage: an actuator scenario needs"}, 3},
};
// clang-format on

class BadScenarioFile : public ::testing::TestWithParam<BadScenario> {
 protected:
  /// The folder the rows' relative parameter paths resolve against.
  static void SetUpTestSuite() {
    dir_ = new TempDir("bad_rows");
    dir_->write("bad_params.toml", "[rig]\nJ = -1.0\n");
    dir_->write("wrong_type.toml", "[material]\nE = \"26.3e3\"\n");
    dir_->write("vmax3.toml", "[rig]\nV_max = 3.0\n");
    fs::create_directories(dir_->path() / "sub");
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static TempDir* dir_;
};
TempDir* BadScenarioFile::dir_ = nullptr;

TEST_P(BadScenarioFile, ThrowsInputErrorNamingFileAndKey) {
  const BadScenario& row = GetParam();
  const std::string message = error_of(row.text, dir_->path());
  ASSERT_FALSE(message.empty());
  EXPECT_EQ(message.rfind("bad.toml: ", 0), 0u) << "must start with the file:\n" << message;
  if (!row.key.empty()) {
    EXPECT_NE(message.find("bad.toml: " + row.key + ": "), std::string::npos)
        << "key \"" << row.key << "\" not reported in:\n" << message;
  }
  for (const std::string& part : row.expected)
    EXPECT_NE(message.find(part), std::string::npos) << "missing \"" << part << "\" in:\n" << message;
  EXPECT_EQ(problem_count(message), row.problems) << message;
}

INSTANTIATE_TEST_SUITE_P(Rows, BadScenarioFile, ::testing::ValuesIn(kBadScenarios),
                         [](const ::testing::TestParamInfo<BadScenario>& info) { return info.param.name; });

TEST(BadScenarioTable, HasAtLeast25RowsWithDistinctNames) {
  const std::size_t n = std::size(kBadScenarios);
  EXPECT_GE(n, 25u);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) EXPECT_NE(kBadScenarios[i].name, kBadScenarios[j].name);
}

TEST(BadScenario, EveryProblemOfAFileIsReportedOnItsOwnLine) {
  const std::string text =
      "name = \"not ok\"\n"
      "t_end = 10.0\n"
      "colour = \"red\"\n"
      "variants = [\"modified\", \"modified\"]\n"
      "[voltage]\n"
      "times = [0.0, 2.0, 3.0]\n"
      "values = [0.0, 9.0, 1.0]\n"
      "interpolation = \"spline\"\n"
      "[output]\n"
      "interval = 11.0\n"
      "[solver]\n"
      "rtol = 1.0\n"
      "max_steps = 2.5\n"
      "[events]\n"
      "window = -1.0\n";
  const std::string message = error_of(text, "/nowhere");
  const std::vector<std::string> lines = lines_of(message);
  const std::vector<std::string> keys = {
      "colour",          "name",        "variants",         "voltage.values[1]", "voltage.interpolation",
      "output.interval", "solver.rtol", "solver.max_steps", "events.window"};
  EXPECT_EQ(lines.size(), keys.size()) << message;
  EXPECT_EQ(problem_count(message), keys.size()) << message;
  for (const std::string& key : keys)
    EXPECT_NE(message.find("bad.toml: " + key + ": "), std::string::npos) << key << " in:\n" << message;
}

TEST(BadScenario, MaterialPointWithEveryTableWrongReportsEachRule) {
  const std::string message =
      error_of("name = \"x\"\nt_end = 1.0\nkind = \"material_point\"\n" + kVoltage, "/nowhere");
  EXPECT_EQ(problem_count(message), 3u) << message;
  for (const char* key : {"voltage", "temperature", "stress"})
    EXPECT_NE(message.find(std::string("bad.toml: ") + key + ": "), std::string::npos) << message;
}

// A missing or invalid t_end is one problem: output.interval is checked
// against t_end only when t_end was read.
TEST(BadScenario, InvalidTEndIsReportedOnlyOnce) {
  const std::string message =
      error_of("name = \"x\"\nt_end = \"100\"\n" + kVoltage + "[output]\ninterval = 5.0\n", "/nowhere");
  EXPECT_EQ(problem_count(message), 1u) << message;
  EXPECT_EQ(message.find("output.interval"), std::string::npos) << message;
}

// Every problem of a profile is reported: a time that does not increase
// beside a value out of range.
TEST(BadScenario, BadTimesAndBadValuesOfOneProfileAreBothReported) {
  const std::string message =
      error_of(kHead + voltage("[0.0, 2.0, 1.0]", "[0.0, 9.0, 1.0]"), "/nowhere");
  EXPECT_EQ(problem_count(message), 2u) << message;
  EXPECT_NE(message.find("bad.toml: voltage.times[2]: "), std::string::npos) << message;
  EXPECT_NE(message.find("bad.toml: voltage.values[1]: "), std::string::npos) << message;
}

// --------------------------------------------------------------------------
// Files and paths

TEST(LoadScenario, MissingFileIsAnInputErrorNamingThePath) {
  TempDir dir("missing");
  const fs::path path = dir.path() / "does_not_exist.toml";
  const std::string message = load_error_of(path);
  EXPECT_EQ(message.rfind(path.string() + ": ", 0), 0u) << message;
  EXPECT_NE(message.find("no such file"), std::string::npos) << message;
}

TEST(LoadScenario, DirectoryIsAnInputErrorNamingThePath) {
  TempDir dir("directory");
  const fs::path path = dir.path() / "folder.toml";
  fs::create_directories(path);
  const std::string message = load_error_of(path);
  EXPECT_EQ(message.rfind(path.string() + ": ", 0), 0u) << message;
  EXPECT_NE(message.find("is a directory"), std::string::npos) << message;
}

TEST(LoadScenario, ProblemsInAFileNameItsPath) {
  TempDir dir("named");
  const fs::path path = dir.write("broken.toml", "name = \"x\"\nt_end = -1.0\n" + kVoltage);
  const std::string message = load_error_of(path);
  EXPECT_EQ(message, path.string() + ": t_end: must be in (0.0, 1e+09] s, got -1.0");
}

TEST(LoadScenario, RelativeParameterPathResolvesAgainstTheScenariosFolder) {
  TempDir dir("relative");
  const fs::path params = dir.write("params/light.toml", "name = \"light\"\n[rig]\nJ = 1e-6\n");
  const fs::path scenario = dir.write(
      "scenarios/light.toml",
      "name = \"light\"\nt_end = 1.0\nparameters = \"../params/light.toml\"\n" + kVoltage);
  // The working directory is not the scenario's folder, so only resolution
  // against that folder finds the file.
  ASSERT_FALSE(fs::exists(fs::current_path() / "../params/light.toml"));
  const Scenario s = load_scenario(scenario);
  EXPECT_EQ(s.parameters.rig.inertia, 1e-6);
  models::PlantParameters expected;
  EXPECT_EQ(s.parameters.rig.spring_stiffness, expected.rig.spring_stiffness);  // others default
  EXPECT_EQ(s.parameters.material.austenite_finish_c, expected.material.austenite_finish_c);
  EXPECT_EQ(fs::weakly_canonical(s.parameters_source), fs::weakly_canonical(params));
}

TEST(LoadScenario, FileInTheSameFolderAndAbsolutePathsWork) {
  TempDir dir("same_folder");
  const fs::path params = dir.write("p.toml", "[rig]\nJ = 1e-6\n");
  const fs::path scenario = dir.write(
      "s.toml", "name = \"s\"\nt_end = 1.0\nparameters = \"p.toml\"\n" + kVoltage);
  EXPECT_EQ(load_scenario(scenario).parameters.rig.inertia, 1e-6);
  EXPECT_EQ(load_scenario(scenario).parameters_source, params.string());

  const Scenario absolute = parse_scenario(
      "name = \"s\"\nt_end = 1.0\nparameters = \"" + params.string() + "\"\n" + kVoltage, "abs.toml",
      "/nowhere");
  EXPECT_EQ(absolute.parameters.rig.inertia, 1e-6);
  EXPECT_EQ(absolute.parameters_source, params.string());
}

TEST(LoadScenario, ShippedStiffParametersResolveFromTheScenarioFolder) {
  const Scenario s = parse_scenario(
      "name = \"stiff_loop\"\nt_end = 1.0\nparameters = \"../params/stiff.toml\"\n" + kVoltage,
      "stiff_loop.toml", kScenarioDir);
  EXPECT_EQ(s.parameters.rig.inertia, 1e-6);
  EXPECT_EQ(s.parameters_source, (kScenarioDir / "../params/stiff.toml").string());
}

}  // namespace
}  // namespace smasim::simulation

namespace smasim::simulation {

// --------------------------------------------------------------------------
// Closed-loop scenarios

TEST(ClosedLoopScenario, ControllerTableIsReadWithItsSensorAndDefaults) {
  const Scenario s = load_scenario(kScenarioDir / "step_tdc.toml");
  ASSERT_TRUE(s.controller.has_value());
  EXPECT_EQ(s.controller->law, "tdc");
  EXPECT_EQ(s.controller->reference_deg, 80.0);
  EXPECT_EQ(s.controller->sensor_resolution_deg, 360.0 / 4096.0);
  EXPECT_TRUE(s.controller->anti_windup);
  const Scenario minimal = parse_scenario(
      "name = \"c\"\nt_end = 5\n[controller]\nlaw = \"pid_tdc\"\npid_form = \"i_pd\"\nanti_windup = false\n",
      "c.toml", kScenarioDir);
  EXPECT_EQ(minimal.controller->pid_form, "i_pd");
  EXPECT_FALSE(minimal.controller->anti_windup);
  EXPECT_EQ(minimal.controller->period_s, 0.05);
}

TEST(ClosedLoopScenario, BadControllerTablesNameTheKey) {
  struct Case {
    const char* text;
    const char* key;
  };
  for (const Case c : {
           Case{"[controller]\nlaw = \"lqr\"\n", "controller.law"},
           Case{"[controller]\n", "controller.law"},
           Case{"[controller]\nlaw = \"tdc\"\nanti_windup = 1\n", "controller.anti_windup"},
           Case{"[controller]\nlaw = \"tdc\"\nreference = 400\n", "controller.reference"},
           Case{"[controller]\nlaw = \"tdc\"\npid_form = \"serial\"\n", "controller.pid_form"},
           Case{"[controller]\nlaw = \"tdc\"\n[controller.sensor]\nnoise_std = -1\n", "controller.sensor.noise_std"},
           Case{"[controller]\nlaw = \"tdc\"\n[controller.sensor]\ngain = 2\n", "controller.sensor.gain"},
           Case{"[controller]\nlaw = \"tdc\"\n[voltage]\ntimes = [0]\nvalues = [1]\n", "voltage"},
       }) {
    try {
      parse_scenario(std::string("name = \"c\"\nt_end = 5\n") + c.text, "bad.toml", kScenarioDir);
      ADD_FAILURE() << "accepted: " << c.text;
    } catch (const smasim::io::InputError& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("bad.toml: ") + c.key + ":"), std::string::npos)
          << e.what();
    }
  }
}

TEST(ClosedLoopScenario, AnySolverRunsTheClosedLoop) {
  // simulate_closed_loop builds the scenario's integrator
  // (simulation/integrator_choice.h): the [solver] table is read as for an
  // open loop.
  for (const std::string& solver : solver::integrator_names()) {
    const Scenario s = parse_scenario(std::string("name = \"c\"\nt_end = 5\n[controller]\nlaw = \"tdc\"\n"
                                                  "[solver]\nname = \"") + solver + "\"\nstep = 0.01\n",
                                      "ok.toml", kScenarioDir);
    ASSERT_TRUE(s.controller.has_value());
    EXPECT_EQ(s.solver.name, solver);
    EXPECT_EQ(s.solver.fixed_step_s, 0.01);
  }
}

}  // namespace smasim::simulation
