// Bad input through the `smasim` command line (issue 6, item 2): a table of
// bad scenario files, bad parameter files and output paths that cannot be
// written. Every row must end with exit code 2, a message on stderr that
// names the file, the key (or the line) and what is allowed, and no output
// file that looks complete (none at -o, and nothing beside it whose status
// attribute is "complete").
//
// Message fragments may use {scenario}, {params}, {out} and {dir}, replaced by
// the paths the row's files were written to.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "io/hdf5_file.h"

namespace fs = std::filesystem;

namespace {

// A valid actuator scenario (voltage drive) and a valid material point, in
// pieces so that rows can add top-level keys before the tables.
const std::string kName = "name = \"bad_input\"\n";
const std::string kTend = "t_end = 0.2\n";
const std::string kVoltage = "[voltage]\ntimes = [0]\nvalues = [1.0]\n";
const std::string kActuator = kName + kTend + kVoltage;
const std::string kPointHead = kName + "kind = \"material_point\"\n" + kTend;
const std::string kPointTables =
    "[temperature]\ntimes = [0, 0.2]\nvalues = [20, 30]\n[stress]\ntimes = [0]\nvalues = [150]\n";
const std::string kPoint = kPointHead + kPointTables;
/// An actuator scenario that reads its parameters from the row's parameter file.
const std::string kWithParams = kName + kTend + "parameters = \"{params}\"\n" + kVoltage;

/// A file the row's scenario reads, made before the run.
enum class Input {
  none,
  fifo,       ///< {dir}/input.fifo, a FIFO nobody writes to
  too_large,  ///< {dir}/input.toml, 4 MiB + 1 byte (sparse)
};

enum class Output {
  fresh,        ///< {dir}/out.h5, the directory exists and is writable
  missing_dir,  ///< {dir}/no_such_dir/out.h5
  under_file,   ///< {dir}/a_regular_file/out.h5 (root ignores permissions; this it cannot)
  proc,         ///< /proc/smasim_out.h5 (no regular files can be created in /proc)
  directory,    ///< {dir}/a_directory, which exists
};

struct Case {
  std::string name;
  std::string scenario;  ///< written to {dir}/scenario.toml
  std::string params;    ///< written to {dir}/params.toml when not empty
  std::vector<std::string> message;  ///< fragments stderr must contain
  Output output = Output::fresh;
  Input input = Input::none;
};

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

const fs::path kKnownCrashes = fs::path(SMASIM_SOURCE_DIR) / "tests" / "fuzz" / "known_crashes";

/// A shipped scenario cut right after the first occurrence of `after`
/// (inside an array, a table header, a key), and the 1-based line of the cut.
std::pair<std::string, int> truncated(const std::string& shipped, const std::string& after) {
  const std::string text = read(fs::path(SMASIM_SOURCE_DIR) / "data" / "scenarios" / shipped);
  const std::size_t at = text.find(after);
  if (at == std::string::npos) return {"", 0};
  const std::string cut = text.substr(0, at + after.size());
  int line = 1;
  for (const char c : cut) line += c == '\n';
  return {cut, line};
}

std::vector<Case> cases() {
  std::vector<Case> c;
  auto add = [&](std::string name, std::string scenario, std::vector<std::string> message,
                 std::string params = "", Output output = Output::fresh, Input input = Input::none) {
    c.push_back({std::move(name), std::move(scenario), std::move(params), std::move(message), output, input});
  };

  // --- empty and truncated files
  add("empty_file", "", {"{scenario}: name: is required", "{scenario}: t_end: is required"});
  add("only_comments", "# nothing here\n", {"{scenario}: name: is required"});
  {
    const auto [text, line] = truncated("minor_isobaric.toml", "values = [20, 53, 50");
    add("truncated_in_array", text,
        {"{scenario}: not valid TOML", "missing array separator", " " + std::to_string(line) + " | values = [20, 53, 50"});
  }
  {
    const auto [text, line] = truncated("minor_isobaric.toml", "[str");
    add("truncated_in_table_header", text,
        {"{scenario}: not valid TOML", "invalid key", " " + std::to_string(line) + " | [str"});
  }
  {
    const auto [text, line] = truncated("major_loop.toml", "[output]\ninterv");
    add("truncated_in_table", text,
        {"{scenario}: not valid TOML", " " + std::to_string(line) + " | interv"});
  }
  add("truncated_in_string", "name = \"minor_iso", {"{scenario}: not valid TOML", " 1 | name = \"minor_iso"});
  add("not_toml_at_all", "this is not a scenario\n", {"{scenario}: not valid TOML", " 1 | this is not"});
  add("binary_garbage", std::string("\x89HDF\r\n\x1a\n\0\0\0\0", 12),
      {"{scenario}: line 1, column 1: not valid UTF-8 (continuation byte without a lead byte); TOML files must be UTF-8, got the bytes 89"});

  add("line_too_long", kName + kTend + "[voltage]\ntimes = [0" + std::string(20000, ' ') + "]\nvalues = [1.0]\n",
      {"{scenario}: line 4: at most 16384 bytes (16 KiB) a line allowed", "got 20011 bytes"});

  // --- inputs that made toml11 3.7.1 read past its buffer (tests/fuzz/known_crashes/):
  // rejected as malformed UTF-8 before toml11 sees them, as scenario and as parameter file.
  {
    const std::string key = read(kKnownCrashes / "toml11_literal_key_truncated_utf8.toml");
    const std::string value = read(kKnownCrashes / "toml11_literal_value_truncated_utf8.toml");
    const std::string found = read(kKnownCrashes / "scenario_found_by_fuzzer.toml");
    const std::string utf8 = "TOML files must be UTF-8, got the bytes ";
    add("known_crash_literal_key", key,
        {"{scenario}: line 1, column 2: not valid UTF-8 (truncated 2-byte sequence); " + utf8 + "CF 27"});
    add("known_crash_literal_value", value,
        {"{scenario}: line 1, column 9: not valid UTF-8 (truncated 2-byte sequence); " + utf8 + "CF 27"});
    add("known_crash_found_by_fuzzer", found,
        {"{scenario}: line 1, column 9: not valid UTF-8 (continuation byte without a lead byte); " + utf8 + "81"});
    add("known_crash_literal_key_as_params", kWithParams,
        {"{scenario}: parameters: names a parameter file that cannot be used",
         "{params}: line 1, column 2: not valid UTF-8 (truncated 2-byte sequence)"},
        key);
    add("known_crash_literal_value_as_params", kWithParams,
        {"{scenario}: parameters: names a parameter file that cannot be used",
         "{params}: line 1, column 9: not valid UTF-8 (truncated 2-byte sequence)"},
        value);
  }

  // --- missing keys
  add("missing_name", kTend + kVoltage, {"{scenario}: name: is required"});
  add("missing_t_end", kName + kVoltage, {"{scenario}: t_end: is required"});
  add("missing_drive", kName + kTend,
      {"{scenario}: voltage: an actuator scenario needs exactly one of [voltage]", "[temperature]"});
  add("missing_times", kName + kTend + "[voltage]\nvalues = [1.0]\n",
      {"{scenario}: voltage.times: is required"});
  add("material_point_without_stress", kPointHead + "[temperature]\ntimes = [0]\nvalues = [20]\n",
      {"{scenario}: stress: a material_point scenario needs [stress]"});

  // --- wrong types
  add("name_not_a_string", "name = 5\n" + kTend + kVoltage,
      {"{scenario}: name: must be a string, got an integer 5"});
  add("t_end_string", kName + "t_end = \"ten\"\n" + kVoltage,
      {"{scenario}: t_end: must be a number (s), got a string"});
  add("voltage_not_a_table", kName + kTend + "voltage = 3\n",
      {"{scenario}: voltage: must be a table, got an integer 3"});
  add("value_entry_string", kName + kTend + "[voltage]\ntimes = [0, 1]\nvalues = [1.0, \"two\"]\n",
      {"{scenario}: voltage.values[1]: must be a number (V), got a string"});
  add("values_empty_array", kName + kTend + "[voltage]\ntimes = [0]\nvalues = []\n",
      {"{scenario}: voltage.values: must be a non-empty array of numbers (V)"});
  add("max_steps_float", kActuator + "[solver]\nmax_steps = 1000.0\n",
      {"{scenario}: solver.max_steps: must be an integer in [1, 100000000], got a float"});
  add("variants_not_array", kName + "variants = \"modified\"\n" + kTend + kVoltage,
      {"{scenario}: variants: must be a non-empty array of strings from \"modified\", \"original\""});

  // --- unknown keys and tables, bad choices
  add("unknown_top_level_key", kName + "colour = \"red\"\n" + kTend + kVoltage,
      {"{scenario}: colour: unknown key; allowed here: name, description, kind"});
  add("unknown_table", kActuator + "[plotting]\nstyle = 1\n", {"{scenario}: plotting: unknown table; allowed here:"});
  add("unknown_solver_key", kActuator + "[solver]\ntolerance = 1e-6\n",
      {"{scenario}: solver.tolerance: unknown key; allowed here: name, method, rtol, atol, max_steps, max_step, step, double_crossings, max_evaluations"});
  add("unknown_solver", kActuator + "[solver]\nname = \"euler\"\n",
      {"{scenario}: solver.name: must be one of \"ida\", \"cvode\", \"dopri5\", \"rk4\", \"rosenbrock4\", \"arkode\", got \"euler\""});
  add("unknown_kind", kName + "kind = \"spring\"\n" + kTend + kVoltage,
      {"{scenario}: kind: must be one of \"actuator\", \"material_point\", got \"spring\""});
  add("duplicate_variant", kName + "variants = [\"modified\", \"modified\"]\n" + kTend + kVoltage,
      {"{scenario}: variants: lists \"modified\" twice"});
  add("group_name_inputs", "name = \"inputs\"\n" + kTend + kVoltage,
      {"{scenario}: name: must not be \"inputs\" (the output file's group of stored inputs)"});
  add("bad_group_name", "name = \"my run!\"\n" + kTend + kVoltage,
      {"{scenario}: name: must be letters, digits and '_'", "got \"my run!\""});

  // --- out of range and non-finite
  add("t_end_negative", kName + "t_end = -1.0\n" + kVoltage, {"{scenario}: t_end: must be in (0.0, 1e+09] s, got -1.0"});
  add("t_end_nan", kName + "t_end = nan\n" + kVoltage, {"{scenario}: t_end: must be in (0.0, 1e+09] s, got nan"});
  add("t_end_inf", kName + "t_end = inf\n" + kVoltage, {"{scenario}: t_end: must be in (0.0, 1e+09] s, got inf"});
  add("voltage_above_v_max", kName + kTend + "[voltage]\ntimes = [0]\nvalues = [5.0]\n",
      {"{scenario}: voltage.values[0]: must be in [0.0, 4.0] V, got 5.0"});
  add("stress_negative", kPointHead + "[temperature]\ntimes = [0]\nvalues = [20]\n[stress]\ntimes = [0]\nvalues = [-5]\n",
      {"{scenario}: stress.values[0]: must be in [0.0, 2000.0] MPa, got -5.0"});
  add("temperature_nan", kPointHead + "[temperature]\ntimes = [0, 1]\nvalues = [20, nan]\n" +
                             "[stress]\ntimes = [0]\nvalues = [150]\n",
      {"{scenario}: temperature.values[1]: must be in [-273.15, 1000.0] degC, got nan"});
  add("rtol_too_loose", kActuator + "[solver]\nrtol = 0.1\n",
      {"{scenario}: solver.rtol: must be in [1e-14, 0.01]", "got 0.1"});
  add("rk4_step_zero", kActuator + "[solver]\nname = \"rk4\"\nstep = 0\n",
      {"{scenario}: solver.step: must be in (0.0, 10.0] s, got 0.0"});
  add("interval_beyond_t_end", kActuator + "[output]\ninterval = 1.0\n",
      {"{scenario}: output.interval: must be in (0.0, 0.2] s, got 1.0"});
  // --- work limits: a tiny interval, period or step would start a run that never ends
  add("output_interval_tiny", kActuator + "[output]\ninterval = 1e-300\n",
      {"{scenario}: output.interval: must be at least t_end/1e8 = 2e-09 s (at most 1e8 output rows), got 1e-300"});
  add("output_interval_default_for_huge_t_end", kName + "t_end = 1e9\n" + kVoltage,
      {"{scenario}: output.interval: must be at least t_end/1e8 = 10.0 s (at most 1e8 output rows), "
       "got 0.05 (the default, too small for t_end = 1e+09 s)"});
  add("rk4_step_tiny", kActuator + "[solver]\nname = \"rk4\"\nstep = 1e-300\n",
      {"{scenario}: solver.step: must be at least t_end/1e9 = 2e-10 s (at most 1e9 rk4 steps), got 1e-300"});
  add("max_step_tiny", kActuator + "[solver]\nname = \"cvode\"\nmax_step = 1e-300\n",
      {"{scenario}: solver.max_step: must be 0 (no limit) or at least t_end/1e9 = 2e-10 s (at most 1e9 steps), got 1e-300"});
  add("controller_period_tiny", kName + kTend + "[controller]\nlaw = \"tdc\"\nperiod = 1e-300\n",
      {"{scenario}: controller.period: must be at least t_end/1e8 = 2e-09 s (at most 1e8 samples, one output row each), "
       "got 1e-300"});
  add("guard_zero_events", kActuator + "[events]\nmax_events_in_window = 0\n",
      {"{scenario}: events.max_events_in_window: must be an integer in [1, 1000000], got an integer 0"});
  add("times_not_increasing", kName + kTend + "[voltage]\ntimes = [0, 2, 1]\nvalues = [0, 1, 2]\n",
      {"{scenario}: voltage.times[2]: times must increase strictly, got 1.0 after 2.0"});
  add("times_values_length", kName + kTend + "[voltage]\ntimes = [0, 1]\nvalues = [1]\n",
      {"{scenario}: voltage.values: must have as many entries as times (2), got 1"});

  // --- inconsistent tables
  add("two_drives", kActuator + "[temperature]\ntimes = [0]\nvalues = [20]\n",
      {"{scenario}: voltage: an actuator scenario needs exactly one of [voltage]"});
  add("material_point_with_voltage", kPoint + kVoltage,
      {"{scenario}: voltage: a material_point scenario has no [voltage] table"});

  // --- parameter files (read through `parameters = ...`)
  add("params_missing_file", kName + kTend + "parameters = \"no_such_params.toml\"\n" + kVoltage,
      {"{scenario}: parameters: names a parameter file that cannot be used", "no_such_params.toml: cannot be read: no such file"});
  add("params_is_directory", kName + kTend + "parameters = \".\"\n" + kVoltage,
      {"{scenario}: parameters: names a parameter file that cannot be used", "cannot be read: is a directory"});
  // Special files would be read forever (/dev/zero) or block the reader (a FIFO).
  add("params_dev_zero", kName + kTend + "parameters = \"/dev/zero\"\n" + kVoltage,
      {"{scenario}: parameters: names a parameter file that cannot be used",
       "/dev/zero: cannot be read: not a regular file (character device)"});
  add("params_fifo", kName + kTend + "parameters = \"input.fifo\"\n" + kVoltage,
      {"{scenario}: parameters: names a parameter file that cannot be used",
       "{dir}/input.fifo: cannot be read: not a regular file (FIFO)"},
      "", Output::fresh, Input::fifo);
  add("params_too_large", kName + kTend + "parameters = \"input.toml\"\n" + kVoltage,
      {"{scenario}: parameters: names a parameter file that cannot be used",
       "{dir}/input.toml: cannot be read: at most 4194304 bytes (4 MiB) allowed, got 4194305 bytes"},
      "", Output::fresh, Input::too_large);
  add("params_C_A_not_above_Theta", kWithParams, {"{params}: material.C_A: must be greater than material.Theta (0.55 MPa/°C), got 0.5"},
      "[material]\nC_A = 0.5\n");
  add("params_C_M_equal_Theta", kWithParams, {"{params}: material.C_M: must be greater than material.Theta (0.55 MPa/°C), got 0.55"},
      "[material]\nC_M = 0.55\n");
  add("params_A_s_not_below_A_f", kWithParams, {"{params}: material.A_f: must be greater than material.A_s (49 °C), got 49"},
      "[material]\nA_s = 49.0\n");
  add("params_M_f_not_below_M_s", kWithParams, {"{params}: material.M_s: must be greater than material.M_f (20 °C), got 18.4"},
      "[material]\nM_f = 20.0\n");
  add("params_diameter_negative", kWithParams, {"{params}: wire.diameter: must be greater than 0 m, got -0.00015"},
      "[wire]\ndiameter = -150e-6\n");
  add("params_eps_L_one", kWithParams, {"{params}: material.eps_L: must be in (0, 0.2] (", "got 1"},
      "[material]\neps_L = 1.0\n");
  add("params_J_nan", kWithParams, {"{params}: rig.J: must be a finite number (kg m²), got nan"}, "[rig]\nJ = nan\n");
  add("params_E_inf", kWithParams, {"{params}: material.E: must be a finite number (MPa), got inf"},
      "[material]\nE = inf\n");
  add("params_length_string", kWithParams, {"{params}: wire.length: must be a number (m), got a string \"long\""},
      "[wire]\nlength = \"long\"\n");
  add("params_unknown_key", kWithParams, {"{params}: material.Ms: unknown key; [material] allows E, eps_L, Theta"},
      "[material]\nMs = 18.4\n");
  add("params_unknown_table", kWithParams,
      {"{params}: thermal: unknown table; allowed at the top level: [material], [wire], [rig], [load], [brinson], name, description"},
      "[thermal]\nh = 100\n");
  add("params_table_not_a_table", kWithParams, {"{params}: material: must be a table, got an integer 5"},
      "material = 5\n");
  add("params_truncated", kWithParams, {"{params}: not valid TOML", " 2 | E = 26.3e"}, "[material]\nE = 26.3e");
  add("params_voltage_above_own_V_max", kName + kTend + "parameters = \"{params}\"\n[voltage]\ntimes = [0]\nvalues = [3.0]\n",
      {"{scenario}: voltage.values[0]: must be in [0.0, 2.0] V, got 3.0"}, "[rig]\nV_max = 2.0\n");

  // --- closed-loop inputs, checked before anything is created (issue 10, §3):
  // a gain file the scenario names (read through `gains = ...`, written to
  // {params}), the reference, the physical range of every parameter
  const std::string loop = kName + kTend + "[controller]\nlaw = \"tdc\"\n";
  add("gains_missing_file", loop + "gains = \"nope.toml\"\n",
      {"{scenario}: controller.gains: names a gain file that cannot be used",
       "{dir}/nope.toml: cannot be read: no such file"});
  add("gains_is_directory", loop + "gains = \".\"\n",
      {"{scenario}: controller.gains: names a gain file that cannot be used", "cannot be read: is a directory"});
  add("gains_out_of_range", loop + "gains = \"{params}\"\n",
      {"{scenario}: controller.gains: names a gain file that cannot be used",
       "{params}: tdc.b_hat: must be in (0.0, 1e+09] deg/s^2 per degC, got -1.0"},
      "[tdc]\nb_hat = -1\nzeta = 1\nomega_n = 2.75\n[smcte]\nphi = 10\n");
  add("gains_zeta_below_one", loop + "gains = \"{params}\"\n",
      {"{params}: tdc.zeta: must be in [1.0, 100.0] 1, got 0.5"},
      "[tdc]\nb_hat = 350\nzeta = 0.5\nomega_n = 2.75\n[smcte]\nphi = 10\n");
  add("gains_missing_table", loop + "gains = \"{params}\"\n", {"{params}: smcte: table is required"},
      "[tdc]\nb_hat = 350\nzeta = 1\nomega_n = 2.75\n");
  add("reference_zero", loop + "reference = 0.0\n",
      {"{scenario}: controller.reference: must be in (0.0, 180.0] deg, got 0.0"});
  add("period_beyond_one", loop + "period = 1.5\n",
      {"{scenario}: controller.period: must be in (0.0, 1.0] s, got 1.5"});
  // Well-typed but unphysical parameters used to reach the solver ("IDA_ILL_INPUT …
  // tstop is behind current t"): refused with the key and a physical range.
  add("params_E_huge", kWithParams, {"{params}: material.E: must be in [100, 1e+06] MPa (", "got 1e+300"},
      "[material]\nE = 1e300\n");
  add("params_V_max_huge", kWithParams, {"{params}: rig.V_max: must be in (0, 10000] V (", "got 1e+300"},
      "[rig]\nV_max = 1e300\n");
  add("params_V_max_melts_the_wire", kWithParams,
      {"{params}: rig.V_max: heats the wire to 1734.80", "above the melting point of NiTi (1310 °C)", "got 20"},
      "[rig]\nV_max = 20\n");
  add("params_h_near_vacuum_melts_the_wire", kWithParams, {"{params}: rig.V_max: heats the wire to "},
      "[wire]\nh = 0.1\n");
  add("params_diameter_tiny", kWithParams, {"{params}: wire.diameter: must be in [1e-06, 0.1] m (", "got 1e-300"},
      "[wire]\ndiameter = 1e-300\n");
  add("params_T_amb_below_absolute_zero", kWithParams,
      {"{params}: rig.T_amb: must be in (-273.15, 1000] °C (above absolute zero", "got -300"}, "[rig]\nT_amb = -300\n");
  add("params_in_closed_loop", kName + kTend + "parameters = \"{params}\"\n[controller]\nlaw = \"tdc\"\n",
      {"{scenario}: parameters: names a parameter file that cannot be used", "{params}: rig.J: must be in [1e-15, 10000]"},
      "[rig]\nJ = 1e9\n");

  // --- output paths that cannot be written (the scenario itself is valid)
  // Refused by io::check_outputs before anything is created.
  add("output_dir_missing", kActuator, {"{out}: directory", "does not exist"}, "", Output::missing_dir);
  add("output_under_regular_file", kActuator, {"{out}: ", "is not a directory"}, "", Output::under_file);
  add("output_in_proc", kActuator, {"{out}", "cannot create a file in directory '/proc'"}, "", Output::proc);
  add("output_is_directory", kActuator, {"{out}: exists and is a directory", "replaces only regular files"}, "",
      Output::directory);
  return c;
}

std::string replace_all(std::string s, const std::string& what, const std::string& with) {
  for (std::size_t at = s.find(what); at != std::string::npos; at = s.find(what, at + with.size()))
    s.replace(at, what.size(), with);
  return s;
}

class BadInput : public testing::TestWithParam<Case> {
 protected:
  void SetUp() override {
    // Neutral names (no row name in any path), so that no message fragment
    // can be found in a path by accident.
    static int row = 0;
    dir_ = fs::temp_directory_path() / ("smasim_bad_input_" + std::to_string(getpid()) + "_" + std::to_string(++row));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

TEST_P(BadInput, ExitsWithTwoNamesFileKeyAndAllowedAndLeavesNoCompleteFile) {
  const Case& c = GetParam();
  ASSERT_FALSE(c.name.empty());
  const fs::path scenario = dir_ / "scenario.toml";
  const fs::path params = dir_ / "params.toml";
  fs::path out = dir_ / "out.h5";
  switch (c.output) {
    case Output::fresh: break;
    case Output::missing_dir: out = dir_ / "no_such_dir" / "out.h5"; break;
    case Output::under_file:
      std::ofstream(dir_ / "a_regular_file") << "not a directory\n";
      out = dir_ / "a_regular_file" / "out.h5";
      break;
    case Output::proc: out = "/proc/smasim_bad_input_" + std::to_string(getpid()) + ".h5"; break;
    case Output::directory:
      fs::create_directories(dir_ / "a_directory");
      out = dir_ / "a_directory";
      break;
  }
  switch (c.input) {
    case Input::none: break;
    case Input::fifo: ASSERT_EQ(::mkfifo((dir_ / "input.fifo").c_str(), 0600), 0); break;
    case Input::too_large:
      std::ofstream(dir_ / "input.toml").put('#');
      fs::resize_file(dir_ / "input.toml", (std::uintmax_t{4} << 20) + 1);
      break;
  }
  auto fill = [&](std::string s) {
    s = replace_all(std::move(s), "{scenario}", scenario.string());
    s = replace_all(std::move(s), "{dir}", dir_.string());
    s = replace_all(std::move(s), "{params}", params.string());
    return replace_all(std::move(s), "{out}", out.string());
  };
  std::ofstream(scenario, std::ios::binary) << fill(c.scenario);
  if (!c.params.empty()) std::ofstream(params, std::ios::binary) << c.params;

  const fs::path stdout_log = dir_ / "stdout.log", stderr_log = dir_ / "stderr.log";
  const std::string command = std::string(SMASIM_BINARY) + " run '" + scenario.string() + "' -o '" +
                              out.string() + "' > '" + stdout_log.string() + "' 2> '" +
                              stderr_log.string() + "'";
  const int rc = std::system(command.c_str());
  ASSERT_TRUE(WIFEXITED(rc)) << command;
  const std::string err = read(stderr_log);
  EXPECT_EQ(WEXITSTATUS(rc), 2) << err;
  EXPECT_EQ(err.rfind("smasim: ", 0), 0u) << err;
  for (const std::string& fragment : c.message)
    EXPECT_NE(err.find(fill(fragment)), std::string::npos) << "missing \"" << fill(fragment) << "\" in:\n" << err;

  // Nothing that looks complete: no file at -o (unless it is the directory
  // the row made), and any file beside it is not a complete study.
  if (c.output != Output::directory) {
    EXPECT_FALSE(fs::exists(out)) << out;
  }
  // Bad input is found before any output exists (issue 10, §3): the row's
  // directory holds only what the row made itself.
  for (const auto& entry : fs::directory_iterator(dir_)) {
    const std::string name = entry.path().filename().string();
    const bool made_by_row = name == "scenario.toml" || name == "params.toml" || name == "stdout.log" ||
                             name == "stderr.log" || name == "input.fifo" || name == "input.toml" ||
                             name == "a_regular_file" || name == "a_directory";
    EXPECT_TRUE(made_by_row) << name << " was created by a run refused as bad input";
  }
  const fs::path beside = out.parent_path();
  std::error_code ec;
  if (fs::is_directory(beside, ec) && beside != "/proc") {
    for (const auto& entry : fs::directory_iterator(beside)) {
      const std::string name = entry.path().filename().string();
      if (!entry.is_regular_file() || name.rfind(out.filename().string(), 0) != 0) continue;
      try {
        EXPECT_NE(smasim::io::read_file_status(entry.path()), "complete") << name;
      } catch (const smasim::io::Hdf5Error&) {
        // Not even an HDF5 study: it cannot look complete.
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Table, BadInput, testing::ValuesIn(cases()),
                         [](const testing::TestParamInfo<Case>& info) { return info.param.name; });

TEST(BadInputTable, HasAtLeastThirtyRowsWithUniqueNames) {
  const std::vector<Case> all = cases();
  EXPECT_GE(all.size(), 30u);
  for (std::size_t i = 0; i < all.size(); ++i) {
    EXPECT_FALSE(all[i].message.empty()) << all[i].name;
    for (std::size_t j = i + 1; j < all.size(); ++j) EXPECT_NE(all[i].name, all[j].name);
  }
}

// `smasim run s.toml -o s.toml` must refuse rather than replace the
// scenario with its own output (found by this test, fixed in app/main.cpp).
TEST(BadInputOutput, OutputPathEqualToTheScenarioIsRefused) {
  const fs::path dir = fs::temp_directory_path() / ("smasim_bad_input_same_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path scenario = dir / "same.toml";
  std::ofstream(scenario) << kActuator;
  const std::string command = std::string(SMASIM_BINARY) + " run '" + scenario.string() + "' -o '" +
                              scenario.string() + "' -q 2> /dev/null";
  const int rc = std::system(command.c_str());
  ASSERT_TRUE(WIFEXITED(rc));
  EXPECT_EQ(WEXITSTATUS(rc), 2);
  EXPECT_TRUE(read(scenario) == kActuator) << "the scenario file was overwritten";
  fs::remove_all(dir);
}

}  // namespace
