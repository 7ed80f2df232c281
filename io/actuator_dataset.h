#pragma once
/// Actuator-test datasets (issue 12 §2): per test a measured input history
/// (voltage, current, power, or PWM duty cycle with its supply voltage), a
/// measured output (angle of a rotary load, displacement of a linear one)
/// and optionally a measured temperature, each read from a MATLAB .mat file
/// (io/mat_file.h) and converted to SI units, then resampled onto one
/// common time base. Formats only: no model, no simulation.
///
/// Dataset description (TOML; see data/measured/actuator_linear_pwm/dataset.toml):
///
///     kind = "actuator"                  # required
///     name = "..."                       # optional, free text
///     description = "..."                # optional, free text
///     data_directory = "..."             # optional: folder of the data files,
///                                        #   relative to this file's folder (default ".")
///     shared_data_subfolder = "..."      # optional: when the caller gives a shared-data
///                                        #   root ($SMASIM_SHARED_DATA), the data are
///                                        #   read from <root>/<this> instead
///     time_base = "output"               # "output" (default) | "input": whose time
///                                        #   vector the other signals are resampled onto
///     [input]                            # defaults for every test's input (any key below)
///     [output]                           # defaults for every test's output
///     [temperature]                      # defaults; its presence gives every test a temperature
///     [start]                            # defaults of every test's start (keys below)
///     [[tests]]
///     name = "Step01"                    # letters, digits, '_', '-', '.'; unique; required
///     description = "..."                # optional
///     file = "..."                       # optional: default file of this test's signals
///     input = { ... }                    # signal keys below, over the [input] defaults
///     output = { ... }
///     temperature = { ... }              # optional
///     start = { phase = "from_cold" }    # optional, over a top-level [start] table:
///                                        #   phase = "from_cold" (default) | "from_hot" |
///                                        #   "given" (with xi = 0 … 1); temperature_c = the
///                                        #   test's start (= ambient) temperature [°C]
///                                        #   (default: the first measured temperature, else
///                                        #   the parameter file's or the fit's T_amb)
///
/// Signal keys (in a test's table or the top-level default table):
///
///     file = "SensorInput_Step01.mat"    # relative to the data directory
///     quantity = "pwm_duty"              # input: "voltage" | "current" | "power" | "pwm_duty"
///                                        # output: "displacement" | "angle"
///                                        # temperature: "temperature" (the default there)
///     variable = "BeagleBoneInput_DutyCycle"
///     field = "signals.values"           # field path in the variable ("" = the variable
///                                        #   itself, a plain array); "signals(2).values"
///                                        #   for signal 2 of a multi-signal log
///     column = 2                         # optional: 1-based column of an n×k matrix
///     time_variable = "t"                # optional: default the variable itself
///     time_field = "time"                # default "time" without time_variable, else ""
///     time_unit = "s"                    # s | ms | min; default s
///     unit = "1"                         # the unit of the value (after `map`):
///                                        #   voltage V, mV · current A, mA · power W, mW ·
///                                        #   pwm_duty 1, % · displacement m, mm, um ·
///                                        #   angle rad, deg · temperature degC, °C, C, K
///     map = { a = 0.020563, b = -0.003866, raw_unit = "V" }
///                                        # optional: value = a · raw + b (in `unit`), e.g. a
///                                        #   potentiometer's voltage → position; b default 0;
///                                        #   raw_unit is recorded, not converted
///     interpolation = "linear"           # "linear" | "previous" (zero-order hold, for a
///                                        #   sampled command); onto the common time base
///     supply_voltage_v = 25.0            # pwm_duty only, required there [V]
///
/// Every key is checked: an unknown key is refused naming it and the keys
/// allowed there; every problem is reported at once
/// (`<file>: tests[1].input.unit: ...`). When reading the data: times must
/// be finite and strictly increasing (Simulink's fixed-step logs are),
/// values finite after conversion, a duty cycle within [0, 1], a power
/// ≥ 0 (the electrical power a wire dissipates), and the
/// common time base inside every other signal's time range (no
/// extrapolation); InputError naming the data file, the MATLAB path, the
/// sample and the value otherwise.
///
/// Units of what is returned: time s, voltage V, current A, power W,
/// pwm_duty fraction, displacement m, angle rad, temperature °C (smasim's
/// temperature unit, MODEL.md §0).

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "io/input_error.h"

namespace smasim::io {

enum class ActuatorQuantity { voltage, current, power, pwm_duty, displacement, angle, temperature };
/// "voltage", "current", "power", "pwm_duty", "displacement", "angle", "temperature".
std::string to_string(ActuatorQuantity q);
/// The unit of what the reader returns: "V", "A", "W", "1", "m", "rad", "degC".
std::string si_unit(ActuatorQuantity q);

enum class Interpolation { linear, previous };
enum class TimeBase { output, input };

/// Where one signal is found and how its raw values become SI values.
struct SignalDescription {
  ActuatorQuantity quantity = ActuatorQuantity::voltage;
  std::filesystem::path file;   ///< resolved
  std::string variable;
  std::string field;            ///< field path ("" = the variable)
  std::optional<std::size_t> column;  ///< 1-based column of a matrix
  std::string time_variable;
  std::string time_field;
  std::string time_unit = "s";
  std::string unit;             ///< as written (after map)
  double map_a = 1.0;           ///< value = map_a · raw + map_b, in `unit`
  double map_b = 0.0;
  std::string raw_unit;         ///< map.raw_unit, "" without a map
  Interpolation interpolation = Interpolation::linear;
  std::optional<double> supply_voltage_v;  ///< pwm_duty only [V]
};

/// How a test starts (validation/regression_actuator.h, "The start").
enum class StartPhase { from_cold, from_hot, given };
/// "from_cold", "from_hot", "given".
std::string to_string(StartPhase p);

struct StartDescription {
  StartPhase phase = StartPhase::from_cold;
  bool phase_given = false;              ///< the description named the phase
  double xi = 1.0;                       ///< `given` only [-]
  std::optional<double> temperature_c;   ///< start (= ambient) temperature [°C]
  std::string source;                    ///< where it was said ("tests[1].start", "[start]", "")
};

struct ActuatorTestDescription {
  std::string name;
  std::string description;
  SignalDescription input;
  SignalDescription output;
  std::optional<SignalDescription> temperature;
  StartDescription start;
};

struct ActuatorDatasetDescription {
  std::string name;
  std::string description;
  std::string source;   ///< the description file
  std::string text;     ///< its full text (for output headers)
  std::filesystem::path data_directory;  ///< resolved (see ActuatorDatasetOptions)
  TimeBase time_base = TimeBase::output;
  std::vector<ActuatorTestDescription> tests;
};

/// Where the data are, when not where the description says.
struct ActuatorDatasetOptions {
  /// Replaces the data directory (a CLI --data-dir); wins over the rest.
  std::optional<std::filesystem::path> data_directory;
  /// A shared-data root ($SMASIM_SHARED_DATA): with the description's
  /// shared_data_subfolder, the data directory is <root>/<subfolder>.
  std::optional<std::filesystem::path> shared_data_root;
};
/// shared_data_root from $SMASIM_SHARED_DATA when set and non-empty.
ActuatorDatasetOptions actuator_dataset_options_from_environment();

/// One signal as recorded, in SI units.
struct RecordedSignal {
  std::vector<double> time_s;
  std::vector<double> values;  ///< in si_unit(quantity)
};

/// One imported test.
struct ActuatorTest {
  std::string name;
  std::string description;
  ActuatorTestDescription source;  ///< what the description said
  RecordedSignal input;            ///< at its own sampling times
  RecordedSignal output;
  std::optional<RecordedSignal> temperature;
  /// The common time base (the output's or the input's time vector) and
  /// every signal on it.
  std::vector<double> time_s;
  std::vector<double> input_on_time_base;
  std::vector<double> output_on_time_base;
  std::optional<std::vector<double>> temperature_on_time_base;
};

struct ActuatorDataset {
  ActuatorDatasetDescription description;
  std::vector<ActuatorTest> tests;
};

/// Reads and checks a description; InputError listing every problem. The
/// data directory must exist (the message says how to point at it).
ActuatorDatasetDescription parse_actuator_dataset_description(
    const std::string& text, const std::string& source_name,
    const std::filesystem::path& base_directory, const ActuatorDatasetOptions& options = {});
ActuatorDatasetDescription load_actuator_dataset_description(
    const std::filesystem::path& path, const ActuatorDatasetOptions& options = {});

/// Reads one signal from its MAT file, converted to SI (InputError as above).
RecordedSignal read_signal(const SignalDescription& signal);
/// Reads a test's signals and resamples them onto the time base.
ActuatorTest read_actuator_test(const ActuatorTestDescription& test, TimeBase time_base);
/// The description and every test.
ActuatorDataset load_actuator_dataset(const std::filesystem::path& path,
                                      const ActuatorDatasetOptions& options = {});

/// Values of (time, values) at `at`: linear or previous-sample
/// interpolation. Preconditions: time strictly increasing, every `at`
/// within [time.front(), time.back()].
std::vector<double> resample(const std::vector<double>& time, const std::vector<double>& values,
                             const std::vector<double>& at, Interpolation interpolation);

}  // namespace smasim::io
