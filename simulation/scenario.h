#pragma once
/// A scenario file: one simulation set-up (plant parameters, model
/// variants, input histories, solver, output), read from TOML with every
/// key checked. The keys, units, ranges and defaults are documented in
/// data/scenarios/README.md.

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "models/input_profile.h"
#include "models/liang_kinetics.h"
#include "models/parameters.h"
#include "models/wire_actuator.h"
#include "solver/hidden_crossing.h"
#include "solver/hybrid_driver.h"

namespace smasim::simulation {

enum class ScenarioKind {
  actuator,        ///< the actuator of MODEL.md §1 with its load, electrical drive or prescribed temperature
  material_point,  ///< prescribed temperature and stress, no mechanics (MODEL.md §2)
};

/// Limits on the work a scenario may ask for, so that a tiny interval, period
/// or step (1e-300) is refused instead of starting a run that never ends.
/// Output rows (samples of a closed loop): `smasim run` streams them to its
/// file as they are produced (simulation/scenario_run.h, stream_scenario),
/// so they cost file space, not memory; 1e8 rows are a file of a few GB
/// (data/scenarios/README.md, "Work limits"). Paths that keep a run in
/// memory (the Python package, a sweep's trajectories) hold about 180
/// bytes per stored row: `[output] every` divides that.
inline constexpr double kMaxOutputRows = 1e8;
/// Integrator steps forced by a step size (rk4's `step`, ida's and cvode's
/// `max_step`): rk4 takes about 0.25 µs a step on this model (measured), so
/// 1e9 steps is a few minutes; an adaptive step is dearer, but then
/// `max_steps` per output interval stops the run first.
inline constexpr double kMaxForcedSteps = 1e9;

struct SolverSettings {
  std::string name = "ida";
  double relative_tolerance = 1e-8;
  double absolute_tolerance = 1e-10;
  long max_steps = 50000;  ///< per output interval
  double max_step_s = 0.0; ///< 0: no limit
  double fixed_step_s = 0.05;  ///< rk4's step h (the paper's 0.05 s)
  /// The integrator's method (arkode: "erk", "dirk", "imex"); empty: its
  /// default (solver/integrator_registry.h).
  std::string method;
  /// rk4 and dopri5: a pair of sign changes inside one step
  /// (solver/hidden_crossing.h); unset: the integrator's default (rk4
  /// `warn`: the paper's method, which says when it missed a pair; dopri5
  /// `locate`).
  std::optional<solver::DoubleCrossingCheck> double_crossings;
  /// The run's work bound (solver::DriverOptions::max_evaluations): residual
  /// or right-hand-side plus root-function evaluations, any integrator.
  long max_evaluations = solver::kDefaultMaxEvaluations;
};

/// A closed-loop drive (MODEL.md §2–3): the [controller] table with its
/// [controller.sensor] sub-table. The gains come from a gain file
/// (data/gains/; "default" is the embedded data/gains/default.toml).
/// The rotary load's loop is in degrees (reference, resolution, noise_std);
/// a linear load's (linear, dead_weight) in metres (reference_m,
/// resolution_m, noise_std_m, a gain file per metre); the keys of the other
/// load are refused.
struct ControllerSpec {
  std::string law = "tdc";   ///< tdc, smcte, smcte_bl, relay, pid_zn, pid_tdc
  double reference_deg = 80.0;  ///< (0, 180]: MODEL.md §4's metrics are relative to it
  double reference_m = 0.0;     ///< linear load, (0, 1] [m]: the step in slider displacement
  double period_s = 0.05;
  std::string gains = "default";  ///< "default" or a gain-file path (resolved)
  /// The gain file's full text, read and checked when the scenario is read
  /// (so that a bad gain file is refused before any output exists): what
  /// the run uses and its output stores. Empty for "default" read from disk
  /// (the binary's embedded data/gains/default.toml is used) and for a spec
  /// built in code (then `gains` is read when the run starts).
  std::string gains_text;
  std::string gains_source;  ///< where gains_text came from (a path or "embedded:data/...")
  std::string pid_form = "parallel";  ///< pid_tdc: "parallel" or "i_pd"
  bool anti_windup = true;
  double sensor_resolution_deg = 360.0 / 4096.0;
  double sensor_noise_std_deg = 0.0;
  double sensor_resolution_m = 1e-5;  ///< linear load [m]
  double sensor_noise_std_m = 0.0;    ///< linear load [m]
  long sensor_seed = 1;
};

struct Scenario {
  std::string name;          ///< HDF5 group name: letters, digits, '_'
  std::string description;
  std::string source;        ///< where it was read from
  std::string text;          ///< the full file text, stored in every output
  models::PlantParameters parameters;
  std::string parameters_source;  ///< "default" (embedded, MODEL.md §5) or the file read
  std::string parameters_text;    ///< that file's full text ("" for "default")
  std::vector<models::KineticsVariant> variants{models::KineticsVariant::modified};
  ScenarioKind kind = ScenarioKind::actuator;
  models::ThermalDrive drive = models::ThermalDrive::voltage;  ///< actuator only
  std::optional<ControllerSpec> controller;  ///< set: a closed-loop actuator scenario
  /// The electrical drive's profile: V [V], I [A] ([current]) or d [-]
  /// ([pwm], mean power); a switched [pwm] is converted here to the
  /// piecewise-constant wire voltage 0 / V_s (models::switched_pwm), so
  /// `electrical` says voltage.
  models::InputProfile voltage = models::InputProfile::constant(0.0);
  models::ElectricalInput electrical;  ///< what `voltage` prescribes
  std::string drive_table = "voltage";  ///< the table it came from: voltage, current or pwm
  models::InputProfile temperature_c = models::InputProfile::constant(20.0); ///< [°C]
  models::InputProfile sigma_mpa = models::InputProfile::constant(150.0);    ///< [MPa]
  double t_end_s = 1.0;
  double output_interval_s = 0.05;
  /// [output] every: keep every this-many-th regular row (and every event
  /// row, the first and the last); 1 keeps all (simulation::DecimatingSink).
  std::size_t output_every = 1;
  SolverSettings solver;
  solver::ChatteringGuard chattering;
  /// [initial]: how ξ and the kinetics history at t = 0 follow from the
  /// initial temperature and stress (default: from_cold).
  models::InitialPhase initial;
};

/// The temperature a run of the scenario starts from: T_p(0) for a
/// material point or a prescribed-temperature actuator, else T_amb [°C].
double initial_temperature_c(const Scenario& s);
/// The stress a run starts from: σ_p(0) for a material point, σ_0 for the
/// actuator (its initial equilibrium, models::ActuatorStart; the load's
/// preload, models::preload_stress_mpa) [MPa].
double initial_stress_mpa(const Scenario& s);

/// Supplies the text of a file a scenario names (its parameter file or gain
/// file), given the resolved path, or "embedded:data/gains/default.toml" for
/// gains = "default". Throws io::InputError when it cannot. The default
/// (an empty function) reads the file from disk and is not asked for the
/// embedded default gains.
using ScenarioFileReader = std::function<std::string(const std::string& source)>;

/// Reads and checks a scenario file; relative parameter and gain paths are
/// resolved against the scenario's folder, and the files they name are read
/// (through `read_file`) and checked now. Throws io::InputError listing
/// every problem (file, key, what is allowed, what was found).
Scenario load_scenario(const std::filesystem::path& path);
Scenario parse_scenario(const std::string& text, const std::string& source_name,
                        const std::filesystem::path& base_directory,
                        const ScenarioFileReader& read_file = {});

}  // namespace smasim::simulation
