#pragma once
/// The sampled-data closed loop of paper Fig. 5 (MODEL.md §2–3): every
/// L seconds the sensor samples the angle, the main controller computes the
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

/// The gains every law is built from (data/gains/default.toml). SMCTE and
/// relay gains follow from TDC's by Eq. 17 with the boundary layer Φ.
struct ControllerGains {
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
  double reference_deg = 80.0;  ///< step at t = 0 [deg]
  double t_end_s = 100.0;
  double period_s = 0.05;       ///< L
  ControllerGains gains;
  controllers::PidForm pid_form = controllers::PidForm::parallel;
  controllers::AngleSensorOptions sensor;
  bool anti_windup = true;      ///< inner loop back-calculation
  SolverSettings solver{.relative_tolerance = 1e-8, .absolute_tolerance = 1e-10};
  solver::ChatteringGuard chattering;
  /// The initial phase at (T_amb, σ_0) (scenario [initial]); the plant starts there.
  models::InitialPhase initial_phase;
  /// Scenario `[output] every`: the rows kept (DecimatingSink, simulation.h);
  /// the metrics always see every sample.
  std::size_t output_every = 1;
};

/// Per-sample record (t_k = kL) beside the solver's rows.
struct ClosedLoopResult {
  SimulationResult trajectory;        ///< rows at every sample and event
  std::vector<double> t_sample;       ///< [s]
  std::vector<double> theta_true_deg; ///< θ(t_k) [deg]
  std::vector<double> measured_deg;   ///< sensor output [deg]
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
/// the law, the sensor and the inner temperature loop, with the command
/// clamp u_max = T_max − T_i [°C].
struct ClosedLoopParts {
  std::unique_ptr<controllers::SampledController> controller;
  controllers::AngleSensor sensor;
  controllers::InnerTemperatureLoop inner;
  double u_max;
};

/// Builds them from the plant's numbers; each constructor checks its
/// options (std::invalid_argument), so calling this before a run refuses
/// settings no run could use.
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

/// The trajectory channels of a closed loop (θ, ω, V).
TrajectoryChannels closed_loop_channels();
/// The sample-grid channels of to_record, in its order (all kept when empty).
std::vector<ChannelLayout> sample_layout();
/// `row`'s values in sample_layout's order (`out` is cleared first).
void sample_values(const SampleRow& row, double reference_deg, std::vector<double>& out);
/// What to_record adds to the trajectory's record besides the sample
/// channels: the metrics and the controller's attributes.
void add_closed_loop_details(const ClosedLoopResult& r, const ClosedLoopSettings& s, io::RunRecord& rec);

/// The run as an HDF5 group: the trajectory's channels, the sample-grid
/// channels (t_sample, theta_sample_deg, measured, u, V_sample, T_sample,
/// reference) and the §4 metrics (on the measured angle, and `true_*` on the
/// true angle) as metrics/attributes.
io::RunRecord to_record(const ClosedLoopResult& r, const ClosedLoopSettings& s,
                        const std::string& group_path);

}  // namespace smasim::simulation
