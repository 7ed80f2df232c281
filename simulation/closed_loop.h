#pragma once
/// The sampled-data closed loop of paper Fig. 5 (MODEL.md §2–3): every
/// L seconds the sensor samples the load's output (the rotary load's angle
/// θ in degrees, as the paper; a linear load's displacement x in metres,
/// models/load.h), the main controller computes the
/// temperature increment u, the inner loop turns T_cmd = T_i + u into a
/// voltage held until the next sample, and the plant (any integrator, with events) runs
/// on. The plant, the controllers and the integrator meet only here.

#include <functional>
#include <initializer_list>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "controllers/angle_sensor.h"
#include "controllers/inner_temperature_loop.h"
#include "controllers/pid.h"
#include "controllers/position_sensor.h"
#include "controllers/sampled_controller.h"
#include "models/liang_kinetics.h"
#include "models/parameters.h"
#include "simulation/metrics.h"
#include "simulation/scenario.h"
#include "simulation/simulation.h"

namespace smasim::simulation {

/// The six laws of MODEL.md §3, and the proportional law of the
/// Ziegler–Nichols ultimate-gain search.
enum class ControlLaw { tdc, smcte, smcte_bl, relay, pid_zn, pid_tdc, proportional };
std::string_view to_string(ControlLaw law);
/// "tdc", … as spelled in MODEL.md §3; std::invalid_argument otherwise.
ControlLaw control_law_from_string(std::string_view name);
/// The laws a scenario's `[controller] law` may name, each to_string of its
/// ControlLaw (MODEL.md §3; `proportional` is the ultimate-gain search's
/// own). Adding a law: its enum value, its to_string, this list and a case
/// in make_controller.
inline const std::initializer_list<std::string_view> scenario_control_law_names = {
    "tdc", "smcte", "smcte_bl", "relay", "pid_zn", "pid_tdc"};

/// What the loop measures and controls, and so the unit of the measured
/// output, the reference, the sensor and the gains: the rotary load's angle
/// in degrees (the paper's), or a linear load's (linear, dead_weight)
/// displacement x in metres.
enum class LoopOutput { angle_deg, displacement_m };
// Inline: the scenario parser uses it, and scripts/fuzz.sh links that
// parser without this file's .cpp.
inline LoopOutput loop_output(models::LoadKind load) {
  return load == models::LoadKind::rotary ? LoopOutput::angle_deg : LoopOutput::displacement_m;
}
/// "deg" or "m": the units attribute of the loop's output channels.
inline const char* output_unit(LoopOutput output) { return output == LoopOutput::angle_deg ? "deg" : "m"; }

/// The gains every law is built from (data/gains/default.toml). SMCTE and
/// relay gains follow from TDC's by Eq. 17 with the boundary layer Φ.
/// Their unit follows `output`: per degree (below) for the rotary load,
/// per metre (b̂ [m/s² per °C], Φ [m/s], K [°C/m]) for a linear load.
struct ControllerGains {
  LoopOutput output = LoopOutput::angle_deg;  ///< the unit the gains are in
  double b_hat = 350.0;    ///< b̂ [deg/s² per °C]
  double zeta = 1.0;       ///< ζ [-]
  double omega_n = 2.75;   ///< ω_n [rad/s]
  double phi = 10.0;       ///< Φ [deg/s], boundary layer of smcte_bl (and k = Φ·k/Φ for smcte, relay)
  controllers::PidGains ziegler_nichols{};  ///< filled by the ultimate-gain search
  double proportional_gain = 1.0;           ///< K [°C/deg] of the `proportional` law
};

/// Builds a main controller from the loop's sampling options (L and the
/// clamp [0, u_max]).
using ControllerFactory =
    std::function<std::unique_ptr<controllers::SampledController>(const controllers::SamplingOptions&)>;

struct ClosedLoopSettings {
  ControlLaw law = ControlLaw::tdc;
  /// When set, builds the main controller instead of `law` (a law written
  /// outside the library: the Python package's callables, python/); the
  /// sensor, inner loop and clamp are the loop's as for every law.
  ControllerFactory custom_controller;
  double reference_deg = 80.0;  ///< rotary load: the step at t = 0 [deg]
  double reference_m = 0.0;     ///< linear load: the step in displacement x at t = 0 [m], ≠ 0 (a scenario file allows (0, 1], scenario.cpp)
  double t_end_s = 100.0;
  double period_s = 0.05;       ///< L
  ControllerGains gains;
  controllers::PidForm pid_form = controllers::PidForm::parallel;
  controllers::AngleSensorOptions sensor;             ///< rotary load
  controllers::PositionSensorOptions position_sensor; ///< linear load
  bool anti_windup = true;      ///< inner loop back-calculation
  SolverSettings solver{.relative_tolerance = 1e-8, .absolute_tolerance = 1e-10};
  solver::ChatteringGuard chattering;
  /// The initial phase at (T_amb, σ_0) (scenario [initial]); the plant starts there.
  models::InitialPhase initial_phase;
  /// Scenario `[output] every`: the rows kept (DecimatingSink, simulation.h);
  /// the metrics always see every sample.
  std::size_t output_every = 1;
};

/// The reference the loop runs on: reference_deg or reference_m.
double loop_reference(const ClosedLoopSettings& s, LoopOutput output);

/// Per-sample record (t_k = kL) beside the solver's rows. On a linear load
/// (trajectory.load) the output samples are the displacement in metres, as
/// TrajectoryRow's θ holds x.
struct ClosedLoopResult {
  SimulationResult trajectory;        ///< rows at every sample and event
  std::vector<double> t_sample;       ///< [s]
  std::vector<double> theta_true_deg; ///< θ(t_k) [deg]; a linear load's x(t_k) [m]
  std::vector<double> measured_deg;   ///< sensor output [deg]; a linear load's [m]
  std::vector<double> u;              ///< clamped command [°C]
  std::vector<double> voltage;        ///< held voltage [V]
  std::vector<double> temperature_c;  ///< T(t_k) [°C]
  StepMetrics measured_metrics;       ///< MODEL.md §4 on the measured angle
  StepMetrics true_metrics;           ///< … and on the true angle
  double u_max = 0;                   ///< clamp T_max − T_i [°C]
};

/// The law as a controller, with the output clamp [0, u_max].
std::unique_ptr<controllers::SampledController> make_controller(const ClosedLoopSettings& s,
                                                                double u_max);

/// The sampled-data parts of the loop around the plant (MODEL.md §2):
/// the law, the sensor (the angle's or the displacement's, by the load) and
/// the inner temperature loop, with the command clamp u_max = T_max − T_i [°C].
struct ClosedLoopParts {
  std::unique_ptr<controllers::SampledController> controller;
  controllers::AngleSensor sensor;
  controllers::PositionSensor position_sensor;
  controllers::InnerTemperatureLoop inner;
  double u_max;
};

/// Builds them from the plant's numbers; each constructor checks its
/// options (std::invalid_argument), so calling this before a run refuses
/// settings no run could use; so are gains in the wrong unit for the load
/// (per degree on a linear load, or per metre on the rotary one), a zero
/// reference_m on a linear load and pid_zn on a linear load (its
/// ultimate-gain search is set up in degrees, simulation/ziegler_nichols.h).
ClosedLoopParts make_closed_loop_parts(const models::PlantParameters& p, const ClosedLoopSettings& s);

/// The loop, its rows kept in the result (decimated by settings.output_every).
ClosedLoopResult simulate_closed_loop(const models::PlantParameters& p,
                                      models::KineticsVariant variant,
                                      const ClosedLoopSettings& settings);
/// The loop, its trajectory rows and samples given to `rows` as they are
/// produced (undecimated: the caller decimates); the result holds
/// everything but the rows, the metrics included (computed as the samples
/// arrive, StepMetricsAccumulator, in memory bounded by the window).
ClosedLoopResult simulate_closed_loop(const models::PlantParameters& p,
                                      models::KineticsVariant variant,
                                      const ClosedLoopSettings& settings, RowSink& rows);

/// The trajectory channels of a closed loop (θ, ω, V; x, x_dot, V on a
/// linear load; and xi_S when the kinetics has two fractions, Brinson).
TrajectoryChannels closed_loop_channels(models::LoadKind load = models::LoadKind::rotary,
                                        bool stress_induced_fraction = false);
/// The sample-grid channels of to_record, in its order (all kept when
/// empty); a linear load's are x_sample, measured and reference in m.
std::vector<ChannelLayout> sample_layout(models::LoadKind load = models::LoadKind::rotary);
/// `row`'s values in sample_layout's order (`out` is cleared first).
void sample_values(const SampleRow& row, double reference_deg, std::vector<double>& out);
/// What to_record adds to the trajectory's record besides the sample
/// channels: the metrics and the controller's attributes.
void add_closed_loop_details(const ClosedLoopResult& r, const ClosedLoopSettings& s, io::RunRecord& rec);

/// The run as an HDF5 group: the trajectory's channels, the sample-grid
/// channels (t_sample, theta_sample_deg, measured, u, V_sample, T_sample,
/// reference; x_sample instead of theta_sample_deg and metres instead of
/// degrees on a linear load) and the §4 metrics (on the measured output, and
/// `true_*` on the true output) as metrics/attributes.
io::RunRecord to_record(const ClosedLoopResult& r, const ClosedLoopSettings& s,
                        const std::string& group_path);

}  // namespace smasim::simulation
