#pragma once
/// One scenario run with one kinetics variant: the plant, the solver and
/// the hybrid driver brought together (the only place they meet), and the
/// conversion of the result to the physics-free io::RunRecord.

#include <map>
#include <span>
#include <string>
#include <vector>

#include "io/run_record.h"
#include "models/liang_kinetics.h"
#include "models/process_change.h"
#include "solver/hybrid_driver.h"
#include "simulation/scenario.h"

namespace smasim::simulation {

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

  /// One row of the channels every kind has.
  void append_row(double time, double temperature_c, double sigma_mpa, double martensite_fraction,
                  const models::KineticsState& k, solver::RowKind kind);
  /// One row of an actuator run from its DAE state y (models::actuator_index),
  /// all channels but V.
  void append_actuator_row(double time, std::span<const double> y, const models::KineticsState& k,
                           solver::RowKind kind);
};

SimulationResult simulate(const Scenario& scenario, models::KineticsVariant variant);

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
