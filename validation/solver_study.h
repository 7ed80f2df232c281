#pragma once
/// The work–precision study of issue 3 (`smasim solvers`): every integrator
/// of the registry (solver/integrator_registry.h; one label per method:
/// ida, cvode, dopri5, rk4, rosenbrock4, arkode-dirk, arkode-erk,
/// arkode-imex) on the same plant scenarios, against a tight
/// IDA reference, and (`--problems`) on standard stiff test problems with
/// published reference solutions (validation/stiff_problems.h).
///
/// Plant study, for each case (scenario × kinetics variant):
///
///   reference ← simulate(case, ida, rtol 1e-13, atol 1e-15)
///   check     ← simulate(case, cvode, same tolerances): their difference u
///               is the reference's uncertainty; a threshold τ ≤ 3u is
///               reported as "below reference accuracy", never as reached
///
/// Why 1e-13 and not the 1e-10: at 1e-10, IDA and CVODE differ by
/// 3.8e-9 … 4.1e-8° (and IDA at 1e-10 is 3.8e-9 … 1.6e-8° from IDA at 1e-13),
/// so the 1e-9° column could not be measured against it. IDA at 1e-13 and
/// CVODE at 1e-13 agree to ≤ 2e-10° on every case. The 1e-10
/// reference is still measured: it is the ida sweep's rtol 1e-10 point.
/// `reference_rtol = 1e-10` gives the set-up (the ida point at the
/// reference tolerance is then the reference itself and is excluded).
///   for every adaptive label:  for rtol in 1e-3 … 1e-10 (atol = rtol/100)
///   for a fixed-step one (rk4):  for h in 0.05 … 1e-4 s
///     run `repeats` times (wall time = median), compare with the reference:
///       angle error  max |θ − θ_ref| [deg] over the common output grid
///                    (rows of kind `output`, the scenario's output interval);
///                    for the material point, which has no θ, the strain
///                    error as the pulley angle it would make on the default
///                    rig: max |ε − ε_ref| · L_w/R [deg] (MODEL.md §1.1,
///                    ε = ε_0 − Rθ/L_w); max |ξ − ξ_ref| is stored beside it
///       events       the process-change sequence (from, to, cause) must be
///                    the reference's; then max |t_k − t_ref,k| [s]; else
///                    "different event sequence" with the number of missing
///                    and extra changes (longest common subsequence), and
///                    no event-time error is averaged in
///       work         steps, residual/RHS evaluations (incl. difference-
///                    quotient Jacobians and bisection trials), Jacobian
///                    evaluations, wall time of the whole simulate() call
///   table: per case and solver, the least work (evaluations, and wall time)
///   among completed runs with the reference's event sequence that reach
///   max angle error ≤ 1e-3°, 1e-6°, 1e-9°, or "not reached".
///
/// The closed-loop case (step_tdc/modified: the 80° step under TDC at 20 Hz,
/// default gains, data/scenarios/step_tdc.toml with t_end shortened from
/// 100 s to 20 s to keep the study's run time reasonable) runs through
/// simulate_closed_loop with the sweep's integrator (integrator_choice.h).
/// Its output rows are the samples t_k = kL, so the angle error is
/// max |θ(t_k) − θ_ref(t_k)| over the sample grid, and the events are
/// compared as for every case. In addition the sampled loop is compared
/// sample by sample: the loop re-initialises at every sample and the
/// controller sees the quantized measurement (0.088°), so a solver error
/// that moves θ(t_k) across a quantization edge changes the measured value,
/// and from there on the command u: the run then follows another command
/// sequence, a genuine property of a sampled, quantized loop, not an
/// integration error. It is reported (command_differences, the first
/// sample where the measurement differs, max |Δmeasured|, max |Δu|), never
/// hidden; the angle error is still measured as it is. The check "every
/// adaptive solver reproduces the reference's events at rtol ≤ 1e-6" is
/// applied to closed-loop runs whose command sequence is the reference's
/// (with another command sequence the plant had another input).
///
/// A run that fails (rk4 at 0.05 s on the stiff variant diverges) is kept
/// with its message: printed, stored (completed = 0, the message as a group
/// attribute), and its errors are +∞, never left out.
///
/// Output DIR/solvers.h5 (io::Hdf5Writer), one group per (case, solver):
///   /<scenario>/<variant>/<solver>   channels rtol_or_h, max_angle_error,
///       max_xi_error, max_event_time_error, same_events, missing_events,
///       extra_events, completed, steps, evaluations, jacobians,
///       (closed loop: same_commands, command_differences,
///       first_command_difference, max_measured_difference,
///       max_u_difference, max_voltage_difference),
///       indicator_evaluations, rejected_steps, wall_time (median),
///       wall_time_min, wall_time_max, repeats; metrics least_evaluations_*,
///       least_wall_time_*, rtol_or_h_at_* for each threshold (NaN: not
///       reached); attributes solver, sweep ("rtol" | "h"), failures.
///   /<scenario>/<variant>/reference  the reference run (io::RunRecord of
///       simulate, or of simulate_closed_loop with its sample channels),
///       metrics cvode_max_angle_difference,
///       cvode_max_event_time_difference, cvode_same_events (closed loop:
///       cvode_command_differences).
/// and PNGs by validation/plots/solvers.py.
///
/// `--problems`: DIR/problems.h5 with /<problem>/<solver> groups (channels
/// rtol_or_h, scd, steps, evaluations, jacobians, wall_time, completed; for
/// roberts_dae also root_time_1, root_time_2, root_time_digits) and
/// problems.png.

#include <filesystem>
#include <limits>
#include <ostream>
#include <string>
#include <vector>

#include "io/run_record.h"
#include "models/liang_kinetics.h"
#include "simulation/closed_loop.h"
#include "simulation/scenario.h"
#include "simulation/simulation.h"
#include "validation/stiff_problems.h"

namespace smasim::validation {

struct SolverStudyOptions {
  std::filesystem::path output_directory;
  bool plots = true;
  /// The standard stiff problems (DIR/problems.h5) instead of the plant study.
  bool problems = false;
  /// Wall time is the median of this many runs of each point (≥ 1).
  int repeats = 3;
  double reference_rtol = 1e-13;
  double reference_atol = 1e-15;
  /// Case labels to run ("major_loop/modified", …); empty: all of
  /// solver_study_cases().
  std::vector<std::string> cases;
  /// Runs at once (validation/parallel_runs.h); 0: the machine's cores.
  /// Every result but the wall times and `repeats` (a point stops repeating
  /// once a run exceeds a wall-time budget) is the same for any number; the
  /// wall times on several threads are measured beside the other runs,
  /// hence the default 1: each run has the machine to itself.
  unsigned threads = 1;
  bool progress = true;  ///< a progress line on stderr when it is a terminal
};

/// Runs the plant study (or, with `problems`, the problem study), prints
/// its tables on `log`, writes the HDF5 file and the plots. Returns 0 when
/// the study checked out (reference and CVODE agree on the event sequence;
/// every adaptive solver reproduces the reference's events at rtol ≤ 1e-6;
/// for the problems: ida and cvode reach ≥ 8 scd at the tightest
/// tolerance), 1 otherwise. Throws io::Hdf5Error when the file cannot be
/// written.
int run_solver_study(const SolverStudyOptions& options, std::ostream& log);

/// As run_solver_study with `problems` set.
int run_problem_study(const SolverStudyOptions& options, std::ostream& log);

// ---------------------------------------------------------------------------
// The pieces, for tests and other studies

/// One scenario with one kinetics variant.
struct StudyCase {
  std::string label;  ///< "<scenario>/<variant>", the HDF5 group path
  simulation::Scenario scenario;
  models::KineticsVariant variant = models::KineticsVariant::modified;
};

/// major_loop/modified, minor_isobaric/{modified,original},
/// minor_actuator/{modified,original}, major_loop_stiff/modified (the major
/// loop with data/params/stiff.toml: J = 1e-6 kg m²), step_tdc/modified
/// (closed loop, t_end = kClosedLoopStudyEnd_s).
std::vector<StudyCase> solver_study_cases();

/// t_end of the study's closed-loop case (step_tdc.toml has 100 s) [s].
inline constexpr double kClosedLoopStudyEnd_s = 20.0;

/// Runs a case's scenario with one variant: open loop through simulate()
/// (only `trajectory` is set), closed loop (scenario.controller set)
/// through simulate_closed_loop with closed_loop_settings(s) (gains
/// "default": default_gains()). Never throws: a throwing set-up comes back
/// as a failed run with the exception's message. pid_zn (which needs its
/// ultimate-gain search) is not supported here.
simulation::ClosedLoopResult run_case(const simulation::Scenario& s, models::KineticsVariant variant);

/// The solvers in study order (solver::integrator_labels: "arkode-dirk" is
/// arkode with method dirk), and the sweep of each: rtol 1e-3 … 1e-10 (one
/// per decade) for the adaptive ones; h = 0.05 … 1e-4 s for a fixed-step
/// one (rk4). An unknown label throws std::invalid_argument.
std::vector<std::string> study_solvers();
std::vector<double> sweep_values(const std::string& solver);

/// The scenario's solver settings for one sweep point: name and method from
/// the label, rtol = value and atol = value/100, or a fixed-step method's
/// h = value with double_crossings = off (rk4: the paper's method and cost;
/// dopri5 and rosenbrock4 keep their default, locate).
simulation::SolverSettings sweep_settings(const simulation::Scenario& scenario, const std::string& solver, double value);

/// How a run compares with the reference.
struct RunComparison {
  bool completed = false;
  std::string message;           ///< the driver's, when not completed
  double max_angle_error_deg = std::numeric_limits<double>::infinity();
  double max_xi_error = std::numeric_limits<double>::infinity();
  bool same_events = false;      ///< (from, to, cause) sequence equals the reference's
  int missing_events = 0;        ///< reference changes the run lacks (LCS)
  int extra_events = 0;          ///< run changes the reference lacks (LCS)
  /// max |t_k − t_ref,k| when same_events, else NaN [s]
  double max_event_time_error_s = std::numeric_limits<double>::quiet_NaN();
  std::size_t rows_compared = 0;
  /// Failed with a state no physical run reaches (|θ| > 1e3 rad, or the
  /// material point's |ε| > 1): the integrator went unstable.
  bool diverged = false;
  double peak_magnitude = 0.0;  ///< max |θ| [rad] (material point: max |ε|) over the rows

  // Closed loop only (both runs have sample records): the sampled loop,
  // sample by sample over the samples both runs hold.
  bool closed_loop = false;
  std::size_t samples_compared = 0;
  /// Samples where the quantized measurement differs from the reference's
  /// (from the first such sample on, u differs too: another command sequence).
  int command_differences = 0;
  double first_command_difference_s = std::numeric_limits<double>::quiet_NaN();  ///< NaN: none [s]
  double max_measured_difference_deg = 0.0;  ///< max |measured − measured_ref| [deg]
  double max_u_difference = 0.0;             ///< max |u − u_ref| [°C]
  double max_voltage_difference_v = 0.0;     ///< max |V − V_ref| at the samples [V]
  /// Open loop, or the same measured (hence u) sequence at every sample.
  bool same_commands() const { return command_differences == 0; }
};

/// Compares on the output rows both runs hold (a failed run holds fewer;
/// its errors are then +∞). Material point: strain as pulley angle (above).
RunComparison compare_runs(const simulation::SimulationResult& run, const simulation::SimulationResult& reference,
                           const models::PlantParameters& parameters);
/// As above on the trajectories, plus (when the reference has a sample
/// record) the sampled loop's comparison: closed_loop … max_voltage_difference_v.
RunComparison compare_runs(const simulation::ClosedLoopResult& run, const simulation::ClosedLoopResult& reference,
                           const models::PlantParameters& parameters);

/// "none>MA (tau_A-A_s) MA>none (tau_A-A_f) …"
std::string event_sequence(const simulation::SimulationResult& r);

/// One point of a sweep.
struct SweepPoint {
  std::string solver;
  double rtol_or_h = 0.0;
  RunComparison comparison;
  solver::IntegratorStatistics statistics;  ///< of the first run
  double wall_time_s = 0.0;                 ///< median over the repeats
  double wall_time_min_s = 0.0, wall_time_max_s = 0.0;
  int repeats = 0;
  /// The reference's own set-up (ida at the reference tolerances): its
  /// error is 0 by construction, so it is left out of the work table.
  bool is_reference = false;
};

/// Runs one sweep point `repeats` times. The repeats after the first are
/// skipped when the first took longer than `repeat_budget_s` (their count
/// is in `repeats`).
SweepPoint measure_point(const StudyCase& c, const simulation::ClosedLoopResult& reference,
                         const std::string& solver, double value, int repeats,
                         double repeat_budget_s = 1.5);
/// With an open-loop reference (no sample record: no command comparison).
SweepPoint measure_point(const StudyCase& c, const simulation::SimulationResult& reference,
                         const std::string& solver, double value, int repeats,
                         double repeat_budget_s = 1.5);

/// The reference's scenario: the case's, with ida at the given tolerances.
simulation::Scenario reference_scenario(const StudyCase& c, double rtol, double atol);

/// The thresholds of the work table [deg].
inline constexpr double kAngleThresholdsDeg[] = {1e-3, 1e-6, 1e-9};

/// The least work reaching one threshold, among completed points with the
/// reference's event sequence (and not the reference itself); `reached`
/// false otherwise. When threshold ≤ 3 × `reference_uncertainty_deg`,
/// nothing is claimed: `below_reference_accuracy` is set, `reached` false.
struct LeastWork {
  bool reached = false;
  bool below_reference_accuracy = false;
  double rtol_or_h = std::numeric_limits<double>::quiet_NaN();
  long evaluations = 0;
  double wall_time_s = std::numeric_limits<double>::quiet_NaN();
  /// Least wall time may come from another point than least evaluations.
  double rtol_or_h_fastest = std::numeric_limits<double>::quiet_NaN();
};
LeastWork least_work(const std::vector<SweepPoint>& sweep, double threshold_deg,
                     double reference_uncertainty_deg = 0.0);


}  // namespace smasim::validation
