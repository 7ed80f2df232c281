#pragma once
/// Regression on actuator tests (issue 12 §2): the full plant (thermal
/// model, kinetics and load, MODEL.md §1) driven by a test's measured input
/// history (io/actuator_dataset.h), its output (displacement of a linear
/// load, angle of a rotary one) compared with the measured one.
///
/// The input. The measured samples (a PWM duty cycle at 1 kHz, a voltage,
/// a current, an electrical power) are held between samples (interpolation "previous") or
/// joined linearly ("linear"). IDA restarts at every breakpoint of its
/// input, so the history is first reduced to as few pieces as the
/// tolerance allows (piecewise_input): consecutive samples are merged into
/// one piece while they differ by at most `input_tolerance` × the test's
/// largest input, and a held piece takes the value that keeps its Joule
/// energy exact (the mean duty or power, the RMS voltage or current). With tolerance
/// 0 a breakpoint sits exactly where the sampled value changes. A PWM duty
/// heats with its mean power d V_s²/R_e (the 1 kHz switching is far faster
/// than the wire's thermal time constant, seconds). A measured power P
/// heats with P itself (the thermal model sees only the power, MODEL.md
/// §1.3): the plant is driven by the duty d = P/(1 W) of a supply
/// sqrt(R_e · 1 W), whose mean power d V_s²/R_e is P.
///
/// The start. Every test starts at rest (x = 0 or θ = 0, the initial
/// equilibrium at the preload) at its start temperature, which is also the
/// ambient temperature of that run: the test's `start.temperature_c` when
/// the dataset description gives one, else the first sample of its
/// measured temperature when it has one, else the parameter file's (or the
/// fit's) T_amb. The initial phase follows the test's `start.phase`
/// (default from_cold, fully martensitic below M_f; `given` with `xi`),
/// applied at that temperature and the preload stress as `smasim run`
/// applies [initial].
///
/// The output. The model's coordinate is 0 at the start; the measured
/// output's zero is the sensor's. The offset c (model + c = data) is the
/// mean of the measured output over the rest before the input first
/// rises (the samples with t < the first nonzero input, at most the first
/// 10 % of the test, at least the first sample), or fitted jointly when the
/// fit specification says `[offsets] fit = true`. Metrics: RMSE, max
/// error (SI: m or rad) and NRMSE (RMSE / the measured output's range).
#include <cstddef>
#include <filesystem>
#include <map>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "io/actuator_dataset.h"
#include "io/run_record.h"
#include "models/input_profile.h"
#include "models/kinetics.h"
#include "models/parameters.h"
#include "simulation/scenario.h"
#include "solver/hybrid_driver.h"

namespace smasim::validation {

/// How an actuator test is simulated.
struct ActuatorOptions {
  models::KineticsVariant variant = models::KineticsVariant::modified;
  /// IDA at rtol 1e-6, atol 1e-7 (one absolute tolerance for x [m], x'
  /// [m/s], T, σ, ξ). Measured on the PWM dataset against atol 1e-8: the
  /// position differs by < 1 µm (the potentiometer resolves 21 µm) at a
  /// tenth of the work; atol 1e-8 makes IDA resolve the slider's ringing
  /// velocity (a 100 Hz mode, damping ratio 0.1) to 1e-8 m/s, 10× the steps.
  simulation::SolverSettings solver{.name = "ida", .relative_tolerance = 1e-6, .absolute_tolerance = 1e-7};
  /// Merge samples that differ by at most this fraction of the test's
  /// largest input into one piece (see the header comment); 0: a breakpoint
  /// at every change of the sampled value.
  double input_tolerance = 0.005;
  /// The run's work bound (solver::DriverOptions::max_evaluations) per
  /// sample of the time base: a fit's trial step into a region where the
  /// plant chatters or rings fails fast instead of running for minutes (at
  /// linear_pwm.toml a run takes 0.3 to 4 evaluations per sample).
  double max_evaluations_per_sample = 50.0;
};

/// A measured input as the piecewise profile the plant is driven by.
struct PiecewiseInput {
  std::vector<double> times_s;   ///< piece starts (from 0, the test's first sample)
  std::vector<double> values;    ///< held value (constant) or point value (linear), SI
  models::Interpolation interpolation = models::Interpolation::constant;
  std::size_t samples = 0;       ///< measured samples it replaces
  double max_deviation = 0.0;    ///< largest |sample − piece value| (constant: over the held samples) [SI]
};

/// The input of `test` (its own samples, shifted so that the test's time
/// base starts at 0) reduced as the header says.
PiecewiseInput piecewise_input(const io::ActuatorTest& test, double tolerance);

/// ActuatorTestStart::temperature_source of a test that starts (and runs)
/// at the parameters' T_amb: neither a start.temperature_c nor a measured
/// temperature.
inline constexpr const char* kStartFromAmbient = "T_amb of the parameters";

/// Where a test starts, and why (the header's rules).
struct ActuatorTestStart {
  double temperature_c = 0.0;
  std::string temperature_source;
  models::InitialPhase phase;
  std::string phase_source;
};
ActuatorTestStart actuator_start(const io::ActuatorTest& test, const models::PlantParameters& p);

/// The model along one test, on the test's time base.
struct ActuatorSimulation {
  std::vector<double> time_s;        ///< the test's time base, from its first sample
  std::vector<double> output_model;  ///< x [m] or θ [rad], 0 at the start; NaN after a failure
  std::vector<double> temperature_c;
  std::vector<double> sigma_mpa;
  std::vector<double> xi;
  std::vector<double> input;         ///< the piecewise input on the time base (SI)
  PiecewiseInput input_profile;
  ActuatorTestStart start;
  std::map<std::string, std::string> initial_state_attributes;
  std::size_t process_changes = 0;
  solver::DriverResult driver;
  double wall_time_s = 0.0;
  bool completed() const { return driver.completed; }
};

/// Simulates one test with parameters `p` (precondition: models::validate(p)
/// is empty; the test's output quantity matches p's load: displacement for
/// a linear or dead-weight load, angle for the rotary one). Never throws
/// for a solver failure: `driver.completed` is false, the rest is NaN.
ActuatorSimulation simulate_actuator_test(const io::ActuatorTest& test, const models::PlantParameters& p,
                                          const ActuatorOptions& options);

/// io::InputError unless every test's output suits p's load.
void require_actuator_tests(const io::ActuatorDataset& data, const models::PlantParameters& p);

struct ActuatorErrorMetrics {
  double rmse = 0.0;       ///< [m] or [rad]
  double max_error = 0.0;  ///< max |y_sim − y_data| [m] or [rad]
  double nrmse = 0.0;      ///< rmse / measured range [-]
  std::size_t rows = 0;
};

struct ActuatorComparison {
  std::string name;
  std::string description;
  ActuatorSimulation simulation;
  std::string quantity;                 ///< "displacement" or "angle"
  std::string units;                    ///< "m" or "rad"
  std::vector<double> measured;         ///< on the time base [SI]
  std::vector<double> simulated;        ///< model + offset
  std::vector<double> residual;         ///< simulated − measured
  double offset = 0.0;
  std::string offset_method;
  double range = 0.0;                   ///< max − min of the measured output
  ActuatorErrorMetrics error;
  /// The data files read (input, output, temperature), their SHA-256.
  std::vector<std::pair<std::string, std::string>> file_hashes;
};

/// The rest-window offset of the header (data before the input first rises).
double rest_offset(const io::ActuatorTest& test, std::string* method = nullptr);

/// Simulates and compares one test; `offset` given: used as is (a fit's),
/// else rest_offset.
ActuatorComparison compare_actuator_test(const io::ActuatorTest& test, const models::PlantParameters& p,
                                         const ActuatorOptions& options, std::optional<double> offset = {},
                                         std::string offset_method = {});

/// RMSE, max error, NRMSE of a residual over a range.
ActuatorErrorMetrics actuator_error_metrics(const std::vector<double>& residual, double range);

/// The HDF5 group of a comparison: channels t, input, output_measured,
/// output_simulated, output_model, residual, T, sigma, xi; attributes
/// `rmse`, `max_error` (with `units`: m or rad), `nrmse`, the offset, the
/// start, the input reduction, the data files with their SHA-256; the
/// solver statistics. Metrics are also written as io::Scalar.
io::RunRecord to_record(const ActuatorComparison& c, const std::string& group_path);

/// One test's line(s) of the compare log (RMSE and max error in mm or deg).
void print_actuator_comparison(std::ostream& log, const ActuatorComparison& c);
/// The per-test table (name, rows, pieces, RMSE, max error, NRMSE, wall time).
void print_actuator_table(std::ostream& log, const std::vector<ActuatorComparison>& c);

/// Whether `path` is a dataset description with kind = "actuator".
bool is_actuator_dataset(const std::filesystem::path& path);
/// The same for a description's text (false for text that is no TOML table).
bool is_actuator_description_text(const std::string& text, const std::string& source_name);

/// `smasim compare` on an actuator dataset: every test of `dataset` with
/// the parameter file `params` (empty: the embedded defaults), groups
/// tests/<name> in `out`. Returns 0 when every simulation completed, else 1
/// (the file marked failed). io::InputError for bad input, before any output.
int run_compare_actuator(const std::filesystem::path& dataset, const std::filesystem::path& params,
                         const std::filesystem::path& out, const ActuatorOptions& options, bool plots,
                         std::ostream& log);

}  // namespace smasim::validation
