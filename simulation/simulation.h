#pragma once
/// One scenario run with one kinetics variant: the plant, the solver and
/// the hybrid driver brought together (the only place they meet), and the
/// conversion of the result to the physics-free io::RunRecord.

#include <cstddef>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "io/run_record.h"
#include "models/liang_kinetics.h"
#include "models/process_change.h"
#include "solver/hybrid_driver.h"
#include "simulation/scenario.h"

namespace smasim::simulation {

/// One row of a run's trajectory as it is produced: the values of
/// SimulationResult's channels at one t (those the run's kind has no
/// channel for are not used).
struct TrajectoryRow {
  double t = 0.0;            ///< [s]
  double theta = 0.0;        ///< [rad]; a linear load's x [m]
  double omega = 0.0;        ///< [rad/s]; a linear load's x' [m/s]
  double temperature = 0.0;  ///< [°C]
  double sigma = 0.0;        ///< [MPa]
  double xi = 0.0;           ///< [-]
  double xi_s = 0.0;         ///< ξ_S [-], two-fraction kinetics (Brinson) only
  double voltage = 0.0;      ///< [V]
  double input = 0.0;        ///< the drive's own input (I or d)
  double strain = 0.0;       ///< [-], material point
  int process = 0;           ///< 0 none, 1 MA, 2 AM
  double memory = 0.0;       ///< [-]
  solver::RowKind kind = solver::RowKind::output;
};

/// One control sample of a closed loop (t_k = kL).
struct SampleRow {
  double t = 0.0;              ///< [s]
  double theta_true_deg = 0.0; ///< θ(t_k) [deg]
  double measured_deg = 0.0;   ///< sensor output [deg]
  double u = 0.0;              ///< clamped command [°C]
  double voltage = 0.0;        ///< held voltage [V]
  double temperature_c = 0.0;  ///< T(t_k) [°C]
};

/// Which channels a run's trajectory has besides those every run has
/// (t, T, sigma, xi, process, memory, row_kind).
struct TrajectoryChannels {
  bool mechanics = false;  ///< θ, ω (x, x_dot for a linear load)
  bool voltage = false;    ///< V
  bool input = false;      ///< the drive's own input, named input_name
  bool strain = false;     ///< material point
  bool xi_s = false;       ///< ξ_S, when the kinetics has two fractions (Brinson)
  models::LoadKind load = models::LoadKind::rotary;  ///< names θ, ω (x, x_dot if linear)
  std::string input_name, input_unit;                ///< "I" [A] or "duty" [1]
};

/// Where a run's rows go as the driver produces them: kept in memory
/// (SimulationResult, ClosedLoopResult) or written as they come
/// (simulation/scenario_run.h, stream_scenario).
class RowSink {
 public:
  virtual ~RowSink() = default;
  virtual void trajectory_row(const TrajectoryRow& row) = 0;
  virtual void sample_row(const SampleRow& row) = 0;
  /// The run is over: no more rows (a decimating sink writes the last row
  /// it held back).
  virtual void close() {}
};

/// Keeps every `every`-th output row of the trajectory (those with
/// RowKind::output, counted from the first, which is kept), every event row
/// (before_event, after_event) and the last row, and likewise every
/// `every`-th sample and the last; passes them on to `next`. The last row
/// is known only at close(): the latest dropped row is held until a kept
/// one follows. `every` = 1 passes everything on unchanged.
class DecimatingSink final : public RowSink {
 public:
  DecimatingSink(RowSink& next, std::size_t every);
  void trajectory_row(const TrajectoryRow& row) override;
  void sample_row(const SampleRow& row) override;
  void close() override;

 private:
  RowSink& next_;
  std::size_t every_;
  std::size_t output_rows_ = 0, samples_ = 0;
  std::optional<TrajectoryRow> held_row_;
  std::optional<SampleRow> held_sample_;
};

/// Rows at the output grid and, at every process change, two rows at the
/// same t (before and after). Channels that do not apply to the scenario's
/// kind stay empty (θ, ω, V for a material point; strain for the actuator).
struct SimulationResult {
  models::KineticsVariant variant = models::KineticsVariant::modified;
  ScenarioKind kind = ScenarioKind::actuator;
  models::ThermalDrive drive = models::ThermalDrive::voltage;
  models::LoadKind load = models::LoadKind::rotary;  ///< names θ, ω in the record (x, x_dot if linear)
  std::vector<double> t;            ///< [s]
  std::vector<double> theta;        ///< [rad]; a linear load's x [m]
  std::vector<double> omega;        ///< [rad/s]; a linear load's x' [m/s]
  std::vector<double> temperature;  ///< [°C]
  std::vector<double> sigma;        ///< [MPa]
  std::vector<double> xi;           ///< [-]
  std::vector<double> xi_s;         ///< ξ_S [-], "xi_S" in the record; two-fraction kinetics only
  std::vector<double> voltage;      ///< [V] across the wire (RMS for a PWM duty at mean power)
  /// A [current] or [pwm] drive's own input (I [A] or d [-]), named
  /// `input_name` with `input_unit` in the record; empty for a voltage.
  std::vector<double> input;
  std::string input_name, input_unit;
  std::vector<double> strain;       ///< [-], material point: relative to (σ_0, T_amb, ξ = 1) whatever the initial phase
  std::vector<int> process;         ///< 0 none, 1 MA, 2 AM
  std::vector<double> memory;       ///< the running branch's memory: ξ_M, ξ_A or ξ_hold [-]
  std::vector<int> row_kind;        ///< solver::RowKind
  std::vector<models::ProcessChange> changes;
  solver::DriverResult driver;
  /// The scenario's [initial] rule and what it gave at (T(0), σ(0)); the
  /// process and memory selected at t = 0 are those of the last row at t = 0.
  models::InitialPhase initial_phase;
  models::InitialKinetics initial;
  /// `[output] every`: the rows kept are every this-many-th output row, the
  /// event rows and the last (DecimatingSink); recorded as the group's
  /// `output_every` attribute when > 1.
  std::size_t output_every = 1;

  /// One row of the channels every kind has.
  void append_row(double time, double temperature_c, double sigma_mpa, double martensite_fraction,
                  const models::KineticsState& k, solver::RowKind kind);
  /// One row of an actuator run from its DAE state y (models::actuator_index),
  /// all channels but V.
  void append_actuator_row(double time, std::span<const double> y, const models::KineticsState& k,
                           solver::RowKind kind);
  /// `row`'s values of the channels every run has and of those `channels` names.
  void append(const TrajectoryRow& row, const TrajectoryChannels& channels);
};

/// The optional channels a run of `scenario` with kinetics `variant` has (open loop).
TrajectoryChannels trajectory_channels(const Scenario& scenario, models::KineticsVariant variant);
/// Whether `variant`'s kinetics has two fractions (ξ and ξ_S: Brinson), so
/// that its runs write an xi_S channel.
bool has_stress_induced_fraction(const models::PlantParameters& p, models::KineticsVariant variant);

/// The stored rows (samples of a closed loop) a run kept in memory may
/// have: each costs about 180 bytes there (13 channels of a closed loop's
/// trajectory and samples, with vector growth), so 1e7 rows are about
/// 2 GB. `smasim run` and `rerun` stream their rows to the file instead
/// (simulation/scenario_run.h, stream_scenario) and have only the file
/// limit kMaxOutputRows (simulation/scenario.h).
inline constexpr double kMaxRowsInMemory = 1e7;

/// The rows a run of `s` stores: the output grid (or one row per control
/// sample) from 0 to t_end, every `[output] every`-th of them, plus the
/// last; event rows come on top (two per process change).
double stored_grid_rows(const Scenario& s);

/// Refuses (io::InputError naming the scenario file, the key that sets the
/// row count, the limit and the two ways around it: `smasim run`, which
/// streams, or `[output] every`) a scenario whose stored rows would exceed
/// `max_rows` in a run kept in memory; `where` names that path in the
/// message (e.g. "smasim.run (the Python package)"). Checked before the
/// run starts, on stored_grid_rows: the event rows a run adds are not
/// known in advance and are not counted.
void require_rows_fit_in_memory(const Scenario& s, const std::string& where,
                                double max_rows = kMaxRowsInMemory);

/// The run, its rows kept in the result (every `[output] every`-th, with
/// every event row and the last). Refuses (require_rows_fit_in_memory) a
/// scenario whose rows exceed kMaxRowsInMemory.
SimulationResult simulate(const Scenario& scenario, models::KineticsVariant variant);
/// The run, its rows given to `rows` as they are produced (undecimated; the
/// caller decimates); the result holds everything but the rows.
SimulationResult simulate(const Scenario& scenario, models::KineticsVariant variant, RowSink& rows);

/// The trajectory's channels of to_record, in its order: name, units and
/// whether write_run would have written them for a run with no row.
struct ChannelLayout {
  std::string name, units;
  bool kept_when_empty = false;
};
std::vector<ChannelLayout> trajectory_layout(const TrajectoryChannels& channels);
/// `row`'s values in trajectory_layout's order (`out` is cleared first).
void trajectory_values(const TrajectoryRow& row, const TrajectoryChannels& channels, std::vector<double>& out);

/// Everything of the run's record but its channels: events, stats,
/// attributes, status (to_record is its channels and this).
void add_run_details(const SimulationResult& r, io::RunRecord& rec);

/// The run as an HDF5 group at `group_path`, with units on every channel.
io::RunRecord to_record(const SimulationResult& r, const std::string& group_path);

/// The run group's record of its initial state: `initial_phase_rule`
/// (from_cold, from_hot, given), `initial_history` (rest, heating,
/// cooling), `initial_xi`, and the `initial_process` and `initial_memory`
/// selected at t = 0 (data/scenarios/README.md, [initial]).
std::map<std::string, std::string> initial_state_attributes(const SimulationResult& r);

/// File-level attributes for a study or run file.
io::FileHeader file_header(const std::string& scenario_text, const SolverSettings& solver);

std::string version_string();  ///< "smasim 0.1.0 (git abc123)"

}  // namespace smasim::simulation
