#include "validation/solver_study.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <optional>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "io/hdf5_file.h"
#include "simulation/parameter_file.h"
#include "io/toml_support.h"
#include "solver/integrator_registry.h"
#include "simulation/embedded_data.h"
#include "validation/hysteresis_study.h"
#include "simulation/parallel_for.h"
#include "simulation/progress.h"
#include "simulation/provenance.h"
#include "simulation/scenario_run.h"
#include "validation/parallel_runs.h"

namespace smasim::validation {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kRadToDeg = 180.0 / std::numbers::pi;

std::string format(const char* fmt, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}

/// The reference integrator of the plant study and of roberts_dae, and the
/// independent one that checks it (see solver_study.h).
constexpr const char* kReferenceSolver = "ida";
constexpr const char* kCheckSolver = "cvode";

/// Whether a study label (solver::integrator_labels) names a fixed-step method.
bool fixed_step(const std::string& label) {
  return solver::capabilities_of(solver::parse_integrator_label(label)).fixed_step;
}

/// "1e-04", "0.05"
std::string format_value(const std::string& solver, double v) {
  return fixed_step(solver) ? format("%g", v) : format("%.0e", v);
}

double median(std::vector<double> v) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

struct EventKey {
  models::TransformationProcess from, to;
  std::string cause;
  bool operator==(const EventKey&) const = default;
};

std::vector<EventKey> event_keys(const simulation::SimulationResult& r) {
  std::vector<EventKey> keys;
  for (const models::ProcessChange& c : r.changes) keys.push_back({c.from, c.to, c.cause});
  return keys;
}

/// Length of the longest common subsequence.
std::size_t lcs(const std::vector<EventKey>& a, const std::vector<EventKey>& b) {
  std::vector<std::size_t> prev(b.size() + 1, 0), cur(b.size() + 1, 0);
  for (std::size_t i = 1; i <= a.size(); ++i) {
    for (std::size_t j = 1; j <= b.size(); ++j)
      cur[j] = a[i - 1] == b[j - 1] ? prev[j - 1] + 1 : std::max(prev[j], cur[j - 1]);
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::vector<std::size_t> output_rows(const simulation::SimulationResult& r) {
  std::vector<std::size_t> rows;
  for (std::size_t i = 0; i < r.t.size(); ++i)
    if (r.row_kind[i] == static_cast<int>(solver::RowKind::output)) rows.push_back(i);
  return rows;
}

simulation::ClosedLoopResult failed_run(const simulation::Scenario& s, models::KineticsVariant variant,
                            const std::string& message) {
  simulation::ClosedLoopResult r;
  r.trajectory.variant = variant;
  r.trajectory.kind = s.kind;
  r.trajectory.driver.completed = false;
  r.trajectory.driver.message = message;
  return r;
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

std::string short_message(const std::string& m, std::size_t n = 110) {
  return m.size() <= n ? m : m.substr(0, n) + "…";
}

}  // namespace

// ---------------------------------------------------------------------------

std::vector<StudyCase> solver_study_cases() {
  using models::KineticsVariant;
  std::vector<StudyCase> cases;
  const simulation::Scenario major = simulation::embedded_scenario("major_loop");
  const simulation::Scenario isobaric = simulation::embedded_scenario("minor_isobaric");
  const simulation::Scenario actuator = simulation::embedded_scenario("minor_actuator");
  cases.push_back({"major_loop/modified", major, KineticsVariant::modified});
  for (const KineticsVariant v : {KineticsVariant::modified, KineticsVariant::original}) {
    cases.push_back({"minor_isobaric/" + std::string(models::to_string(v)), isobaric, v});
  }
  for (const KineticsVariant v : {KineticsVariant::modified, KineticsVariant::original}) {
    cases.push_back({"minor_actuator/" + std::string(models::to_string(v)), actuator, v});
  }
  simulation::Scenario stiff = major;
  const std::filesystem::path stiff_file =
      std::filesystem::path(SMASIM_SOURCE_DIR) / "data" / "params" / "stiff.toml";
  stiff.parameters_text = io::read_input_file(stiff_file);
  stiff.parameters = simulation::parse_parameters(stiff.parameters_text, stiff_file.string());
  stiff.parameters_source = stiff_file.string();
  stiff.name = "major_loop_stiff";
  stiff.description = major.description + ", stiff plant (J = 1e-6 kg m², data/params/stiff.toml)";
  stiff.text = major.text + "\n# solver study: parameters replaced by data/params/stiff.toml\n";
  cases.push_back({"major_loop_stiff/modified", stiff, KineticsVariant::modified});

  // The closed loop: the 80° TDC step at 20 Hz with the default gains,
  // shortened from 100 s to keep the study's run time reasonable (by 20 s
  // the step has long settled: t_settle of the true angle is 3.55 s).
  simulation::Scenario step = simulation::embedded_scenario("step_tdc");
  step.t_end_s = kClosedLoopStudyEnd_s;
  step.description += format(", t_end shortened to %g s for the solver study", kClosedLoopStudyEnd_s);
  step.text += format("\n# solver study: t_end = %g s\n", kClosedLoopStudyEnd_s);
  cases.push_back({"step_tdc/modified", step, KineticsVariant::modified});
  return cases;
}

simulation::ClosedLoopResult run_case(const simulation::Scenario& s, models::KineticsVariant variant) {
  try {
    if (!s.controller) {
      simulation::ClosedLoopResult r;
      r.trajectory = simulation::simulate(s, variant);
      return r;
    }
    const simulation::ClosedLoopSettings settings = simulation::closed_loop_settings(s);
    if (settings.law == simulation::ControlLaw::pid_zn)
      throw std::invalid_argument("pid_zn needs its ultimate-gain search, not run by the solver study");
    return simulation::simulate_closed_loop(s.parameters, variant, settings);
  } catch (const std::exception& e) {
    return failed_run(s, variant, std::string("exception: ") + e.what());
  }
}

std::vector<std::string> study_solvers() { return solver::integrator_labels(); }

std::vector<double> sweep_values(const std::string& solver) {
  // integrator_entry throws std::invalid_argument for a name nobody knows.
  if (fixed_step(solver)) return {0.05, 0.02, 0.01, 0.005, 0.002, 0.001, 5e-4, 2e-4, 1e-4};
  return {1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10};
}

simulation::SolverSettings sweep_settings(const simulation::Scenario& scenario, const std::string& solver, double value) {
  simulation::SolverSettings s = scenario.solver;
  const solver::IntegratorChoice choice = solver::parse_integrator_label(solver);
  s.name = choice.name;
  s.method = choice.method;
  if (fixed_step(solver)) {
    s.fixed_step_s = value;
    // The paper's method at the paper's cost: the double-crossing check
    // would add a completion per step, and a missed pair shows anyway as
    // a different event sequence against the reference.
    s.double_crossings = solver::DoubleCrossingCheck::off;
  } else {
    s.relative_tolerance = value;
    s.absolute_tolerance = value / 100.0;
  }
  return s;
}

std::string event_sequence(const simulation::SimulationResult& r) {
  std::string s;
  for (const models::ProcessChange& c : r.changes)
    s += (s.empty() ? "" : " ") + std::string(models::to_string(c.from)) + ">" +
         std::string(models::to_string(c.to)) + " (" + c.cause + ")";
  return s;
}

RunComparison compare_runs(const simulation::SimulationResult& run, const simulation::SimulationResult& reference,
                           const models::PlantParameters& parameters) {
  RunComparison c;
  c.completed = run.driver.completed;
  c.message = run.driver.message;

  const std::vector<EventKey> a = event_keys(run), b = event_keys(reference);
  const std::size_t common = lcs(a, b);
  c.missing_events = static_cast<int>(b.size() - common);
  c.extra_events = static_cast<int>(a.size() - common);
  c.same_events = a == b;
  if (c.same_events) {
    double worst = 0.0;
    for (std::size_t k = 0; k < run.changes.size(); ++k)
      worst = std::max(worst, std::abs(run.changes[k].t - reference.changes[k].t));
    c.max_event_time_error_s = worst;
  }

  const std::vector<std::size_t> ra = output_rows(run), rb = output_rows(reference);
  const std::size_t n = std::min(ra.size(), rb.size());
  const bool actuator = reference.kind == simulation::ScenarioKind::actuator;
  // Material point: strain as the angle it makes on the rig (ε = ε_0 − Rθ/L_w).
  const double strain_to_deg =
      parameters.wire.length / parameters.rig.pulley_radius * kRadToDeg;
  double angle = 0.0, xi = 0.0;
  bool finite = true;
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = ra[k], j = rb[k];
    if (std::abs(run.t[i] - reference.t[j]) > 1e-9 * std::max(1.0, std::abs(reference.t[j]))) {
      finite = false;  // not the same grid: no meaningful comparison
      break;
    }
    const double d = actuator ? std::abs(run.theta[i] - reference.theta[j]) * kRadToDeg
                              : std::abs(run.strain[i] - reference.strain[j]) * strain_to_deg;
    const double dx = std::abs(run.xi[i] - reference.xi[j]);
    if (!std::isfinite(d) || !std::isfinite(dx)) finite = false;
    angle = std::max(angle, d);
    xi = std::max(xi, dx);
  }
  c.rows_compared = n;
  for (std::size_t i = 0; i < run.t.size(); ++i) {
    const double m = actuator ? std::abs(i < run.theta.size() ? run.theta[i] : 0.0)
                              : std::abs(i < run.strain.size() ? run.strain[i] : 0.0);
    if (std::isfinite(m)) c.peak_magnitude = std::max(c.peak_magnitude, m);
  }
  // The driver stops a run whose state leaves the model's bounds as
  // "diverged: …" (models/state_bounds.h); a growth past 1e3 rad that ended
  // in another failure (an overflow) is the same instability.
  c.diverged = !c.completed && (c.message.find("diverged: ") != std::string::npos ||
                                c.peak_magnitude > (actuator ? 1e3 : 1.0));
  if (c.completed && finite && ra.size() == rb.size()) {
    c.max_angle_error_deg = angle;
    c.max_xi_error = xi;
  }
  return c;
}

RunComparison compare_runs(const simulation::ClosedLoopResult& run, const simulation::ClosedLoopResult& reference,
                           const models::PlantParameters& parameters) {
  RunComparison c = compare_runs(run.trajectory, reference.trajectory, parameters);
  if (reference.t_sample.empty()) return c;
  c.closed_loop = true;
  const std::size_t n = std::min({run.t_sample.size(), run.measured_deg.size(), run.u.size(),
                                  run.voltage.size(), reference.t_sample.size()});
  std::size_t k = 0;
  for (; k < n; ++k) {
    if (std::abs(run.t_sample[k] - reference.t_sample[k]) >
        1e-9 * std::max(1.0, std::abs(reference.t_sample[k])))
      break;  // not the same sample grid
    // The sensor's output is a multiple of its resolution (plus seeded
    // noise): equal or not, exactly.
    if (run.measured_deg[k] != reference.measured_deg[k]) {
      if (c.command_differences == 0) c.first_command_difference_s = reference.t_sample[k];
      ++c.command_differences;
    }
    c.max_measured_difference_deg =
        std::max(c.max_measured_difference_deg, std::abs(run.measured_deg[k] - reference.measured_deg[k]));
    c.max_u_difference = std::max(c.max_u_difference, std::abs(run.u[k] - reference.u[k]));
    c.max_voltage_difference_v =
        std::max(c.max_voltage_difference_v, std::abs(run.voltage[k] - reference.voltage[k]));
  }
  c.samples_compared = k;
  return c;
}

SweepPoint measure_point(const StudyCase& c, const simulation::SimulationResult& reference,
                         const std::string& solver, double value, int repeats,
                         double repeat_budget_s) {
  simulation::ClosedLoopResult r;
  r.trajectory = reference;
  return measure_point(c, r, solver, value, repeats, repeat_budget_s);
}

SweepPoint measure_point(const StudyCase& c, const simulation::ClosedLoopResult& reference,
                         const std::string& solver, double value, int repeats,
                         double repeat_budget_s) {
  SweepPoint p;
  p.solver = solver;
  p.rtol_or_h = value;
  simulation::Scenario s = c.scenario;
  s.solver = sweep_settings(c.scenario, solver, value);
  std::vector<double> times;
  for (int k = 0; k < std::max(1, repeats); ++k) {
    const auto start = std::chrono::steady_clock::now();
    const simulation::ClosedLoopResult r = run_case(s, c.variant);
    times.push_back(seconds_since(start));
    if (k == 0) {
      p.comparison = compare_runs(r, reference, s.parameters);
      p.statistics = r.trajectory.driver.statistics;
      if (times.front() > repeat_budget_s) break;
    }
  }
  p.repeats = static_cast<int>(times.size());
  p.wall_time_s = median(times);
  p.wall_time_min_s = *std::min_element(times.begin(), times.end());
  p.wall_time_max_s = *std::max_element(times.begin(), times.end());
  return p;
}

simulation::Scenario reference_scenario(const StudyCase& c, double rtol, double atol) {
  simulation::Scenario s = c.scenario;
  s.solver.name = kReferenceSolver;
  s.solver.method.clear();
  s.solver.relative_tolerance = rtol;
  s.solver.absolute_tolerance = atol;
  return s;
}

LeastWork least_work(const std::vector<SweepPoint>& sweep, double threshold_deg,
                     double reference_uncertainty_deg) {
  LeastWork w;
  if (threshold_deg <= 3.0 * reference_uncertainty_deg) {
    w.below_reference_accuracy = true;
    return w;
  }
  for (const SweepPoint& p : sweep) {
    const RunComparison& c = p.comparison;
    if (p.is_reference || !c.completed || !c.same_events || !(c.max_angle_error_deg <= threshold_deg))
      continue;
    const long evaluations = p.statistics.residual_evaluations;
    if (!w.reached || evaluations < w.evaluations) {
      w.evaluations = evaluations;
      w.rtol_or_h = p.rtol_or_h;
    }
    if (!w.reached || p.wall_time_s < w.wall_time_s) {
      w.wall_time_s = p.wall_time_s;
      w.rtol_or_h_fastest = p.rtol_or_h;
    }
    w.reached = true;
  }
  return w;
}

// ---------------------------------------------------------------------------
// The plant study

namespace {

struct CaseResult;
double reference_uncertainty(const CaseResult& cr);

struct CaseResult {
  StudyCase study_case;
  simulation::ClosedLoopResult reference;  ///< open loop: only `trajectory`
  RunComparison cvode_check;
  double reference_wall_s = 0.0;
  std::vector<std::vector<SweepPoint>> sweeps;  ///< per study_solvers()
};

/// ida vs cvode at the reference tolerances; +inf when the check failed.
double reference_uncertainty(const CaseResult& cr) {
  return cr.cvode_check.completed && cr.cvode_check.same_events ? cr.cvode_check.max_angle_error_deg
                                                                 : kInf;
}

std::string threshold_name(double t) { return format("%.0e", t); }

io::RunRecord sweep_record(const CaseResult& cr, const std::string& solver,
                           const std::vector<SweepPoint>& sweep) {
  io::RunRecord rec;
  rec.path = cr.study_case.label + "/" + solver;
  auto channel = [&](const std::string& name, const std::string& units, auto get) {
    std::vector<double> v;
    for (const SweepPoint& p : sweep) v.push_back(static_cast<double>(get(p)));
    rec.channels.push_back({name, units, std::move(v)});
  };
  const bool rk4 = fixed_step(solver);
  channel("rtol_or_h", rk4 ? "s (fixed step h)" : "1 (relative tolerance; atol = rtol/100)",
          [](const SweepPoint& p) { return p.rtol_or_h; });
  channel("max_angle_error",
          cr.reference.trajectory.kind == simulation::ScenarioKind::actuator
              ? "deg (max |theta - theta_ref| on the output grid; inf: failed)"
              : "deg (material point: max |strain - strain_ref| * L_w/R, as pulley angle; inf: failed)",
          [](const SweepPoint& p) { return p.comparison.max_angle_error_deg; });
  channel("max_xi_error", "1", [](const SweepPoint& p) { return p.comparison.max_xi_error; });
  channel("max_event_time_error", "s (NaN: different event sequence)",
          [](const SweepPoint& p) { return p.comparison.max_event_time_error_s; });
  channel("same_events", "1 (1: the reference's (from, to, cause) sequence)",
          [](const SweepPoint& p) { return p.comparison.same_events ? 1 : 0; });
  channel("missing_events", "1", [](const SweepPoint& p) { return p.comparison.missing_events; });
  channel("extra_events", "1", [](const SweepPoint& p) { return p.comparison.extra_events; });
  channel("completed", "1", [](const SweepPoint& p) { return p.comparison.completed ? 1 : 0; });
  channel("steps", "1", [](const SweepPoint& p) { return p.statistics.steps; });
  channel("evaluations", "1 (residual or RHS evaluations)",
          [](const SweepPoint& p) { return p.statistics.residual_evaluations; });
  channel("jacobians", "1", [](const SweepPoint& p) { return p.statistics.jacobian_evaluations; });
  channel("indicator_evaluations", "1",
          [](const SweepPoint& p) { return p.statistics.indicator_evaluations; });
  channel("rejected_steps", "1", [](const SweepPoint& p) { return p.statistics.rejected_steps; });
  channel("wall_time", "s (median over repeats, whole simulate call)",
          [](const SweepPoint& p) { return p.wall_time_s; });
  channel("wall_time_min", "s", [](const SweepPoint& p) { return p.wall_time_min_s; });
  channel("wall_time_max", "s", [](const SweepPoint& p) { return p.wall_time_max_s; });
  channel("repeats", "1", [](const SweepPoint& p) { return p.repeats; });
  channel("diverged", "1 (failed as diverged out of the model's bounds, or with |theta| > 1e3 rad: unstable)",
          [](const SweepPoint& p) { return p.comparison.diverged ? 1 : 0; });
  channel("is_reference", "1 (the reference's own set-up: error 0 by construction)",
          [](const SweepPoint& p) { return p.is_reference ? 1 : 0; });
  if (!cr.reference.t_sample.empty()) {
    channel("same_commands", "1 (1: the reference's measured (hence u) sequence at every sample)",
            [](const SweepPoint& p) { return p.comparison.same_commands() ? 1 : 0; });
    channel("command_differences", "1 (samples whose quantized measurement differs)",
            [](const SweepPoint& p) { return p.comparison.command_differences; });
    channel("first_command_difference", "s (NaN: none)",
            [](const SweepPoint& p) { return p.comparison.first_command_difference_s; });
    channel("max_measured_difference", "deg",
            [](const SweepPoint& p) { return p.comparison.max_measured_difference_deg; });
    channel("max_u_difference", "degC", [](const SweepPoint& p) { return p.comparison.max_u_difference; });
    channel("max_voltage_difference", "V",
            [](const SweepPoint& p) { return p.comparison.max_voltage_difference_v; });
  }
  for (const double threshold : kAngleThresholdsDeg) {
    const LeastWork w = least_work(sweep, threshold, reference_uncertainty(cr));
    const std::string t = threshold_name(threshold) + "deg";
    rec.metrics.push_back({"least_evaluations_" + t, w.reached ? double(w.evaluations) : kNaN, "1"});
    rec.metrics.push_back({"least_wall_time_" + t, w.reached ? w.wall_time_s : kNaN, "s"});
    rec.metrics.push_back({"rtol_or_h_at_" + t, w.rtol_or_h, rk4 ? "s" : "1"});
    rec.metrics.push_back({"rtol_or_h_fastest_" + t, w.rtol_or_h_fastest, rk4 ? "s" : "1"});
  }
  rec.attributes["solver"] = solver;
  rec.attributes["sweep"] = rk4 ? "h" : "rtol";
  rec.attributes["scenario"] = cr.study_case.scenario.name;
  rec.attributes["variant"] = std::string(models::to_string(cr.study_case.variant));
  std::string failures;
  for (const SweepPoint& p : sweep)
    if (!p.comparison.completed)
      failures += (failures.empty() ? "" : "\n") + format_value(solver, p.rtol_or_h) + ": " +
                  p.comparison.message;
  rec.attributes["failures"] = failures.empty() ? "none" : failures;
  rec.metrics.push_back({"reference_uncertainty", reference_uncertainty(cr), "deg"});
  return rec;
}

void print_sweep_header(std::ostream& log) {
  log << "  solver  rtol|h    max|dtheta| deg  events                 max|dt_event| s    steps"
         "     evals   jacs     wall ms\n";
}

void print_point(std::ostream& log, const SweepPoint& p) {
  const RunComparison& c = p.comparison;
  std::string events;
  if (!c.completed && c.rows_compared == 0) events = "-";
  else if (c.same_events) events = "same";
  else
    events = "DIFFERENT (-" + std::to_string(c.missing_events) + " +" +
             std::to_string(c.extra_events) + ")";
  char line[256];
  std::snprintf(line, sizeof line, "  %-7s %-8s  %-15s  %-22s %-15s %8ld %9ld %6ld %11.2f%s\n",
                p.solver.c_str(), format_value(p.solver, p.rtol_or_h).c_str(),
                c.completed ? format("%.3e", c.max_angle_error_deg).c_str()
                            : (c.diverged ? "DIVERGED" : "FAILED"),
                events.c_str(),
                c.same_events ? format("%.3e", c.max_event_time_error_s).c_str() : "-",
                p.statistics.steps, p.statistics.residual_evaluations,
                p.statistics.jacobian_evaluations, 1e3 * p.wall_time_s,
                p.is_reference ? " (= reference)" : (p.repeats > 1 ? "" : " (1 run)"));
  log << line;
  if (c.closed_loop && c.command_differences > 0)
    log << "          commands diverge: the quantized measurement differs at " << c.command_differences
        << " of " << c.samples_compared << " samples, first at t = "
        << format("%.2f", c.first_command_difference_s) << " s; max |dmeasured| "
        << format("%.4f", c.max_measured_difference_deg) << " deg, max |du| "
        << format("%.3g", c.max_u_difference) << " degC\n";
  if (c.diverged)
    log << "          DIVERGED (the state grew to " << format("%.1e", c.peak_magnitude)
        << " before the run stopped): " << short_message(c.message, 130) << "\n";
  else if (!c.completed)
    log << "          failed: " << short_message(c.message, 160) << "\n";
}

std::string least_work_cell(const LeastWork& w, const std::string& solver) {
  if (w.below_reference_accuracy) return "below reference accuracy";
  if (!w.reached) return "not reached";
  // Least evaluations and least wall time may come from different points.
  char cell[96];
  if (w.rtol_or_h_fastest == w.rtol_or_h)
    std::snprintf(cell, sizeof cell, "%ld @%s, %.2f ms", w.evaluations,
                  format_value(solver, w.rtol_or_h).c_str(), 1e3 * w.wall_time_s);
  else
    std::snprintf(cell, sizeof cell, "%ld @%s, %.2f ms @%s", w.evaluations,
                  format_value(solver, w.rtol_or_h).c_str(), 1e3 * w.wall_time_s,
                  format_value(solver, w.rtol_or_h_fastest).c_str());
  return cell;
}

}  // namespace

int run_solver_study(const SolverStudyOptions& options, std::ostream& log) {
  if (options.problems) return run_problem_study(options, log);
  const auto study_start = std::chrono::steady_clock::now();
  std::vector<StudyCase> cases = solver_study_cases();
  if (!options.cases.empty()) {
    std::vector<StudyCase> chosen;
    for (const std::string& label : options.cases) {
      auto it = std::find_if(cases.begin(), cases.end(),
                             [&](const StudyCase& c) { return c.label == label; });
      if (it == cases.end()) throw std::invalid_argument("solver study: no case \"" + label + "\"");
      chosen.push_back(*it);
    }
    cases = chosen;
  }
  int status = 0;
  const std::vector<std::string> solvers = study_solvers();
  const unsigned threads = study_threads(options.threads);
  // Every run is independent: the references and their CVODE checks, then
  // every sweep point, each into its own slot on `threads` threads; the log
  // and the file are written afterwards in the serial order, so both are
  // the same for any number of threads (but for wall times, which on
  // several threads are measured beside the other runs).
  std::vector<CaseResult> results;
  std::size_t points = 0;
  for (const StudyCase& c : cases) {
    results.push_back({.study_case = c});
    results.back().sweeps.resize(solvers.size());
    for (std::size_t k = 0; k < solvers.size(); ++k) {
      results.back().sweeps[k].resize(sweep_values(solvers[k]).size());
      points += results.back().sweeps[k].size();
    }
  }
  std::optional<simulation::ProgressLine> progress;
  if (options.progress && simulation::progress_on_terminal())
    progress.emplace(std::cerr, "solvers", 2 * cases.size() + points);
  std::vector<simulation::ClosedLoopResult> checks(cases.size());
  simulation::parallel_for(2 * cases.size(), threads, [&](std::size_t k) {
    const StudyCase& c = cases[k / 2];
    simulation::Scenario ref = reference_scenario(c, options.reference_rtol, options.reference_atol);
    if (k % 2 == 0) {
      const auto start = std::chrono::steady_clock::now();
      results[k / 2].reference = run_case(ref, c.variant);
      results[k / 2].reference_wall_s = seconds_since(start);
    } else {
      ref.solver.name = kCheckSolver;
      checks[k / 2] = run_case(ref, c.variant);
    }
    if (progress) progress->advance();
  });
  struct PointTask {
    std::size_t c, s, v;
  };
  std::vector<PointTask> tasks;
  for (std::size_t c = 0; c < cases.size(); ++c)
    for (std::size_t s = 0; s < solvers.size(); ++s)
      for (std::size_t v = 0; v < results[c].sweeps[s].size(); ++v) tasks.push_back({c, s, v});
  simulation::parallel_for(tasks.size(), threads, [&](std::size_t k) {
    const PointTask t = tasks[k];
    CaseResult& cr = results[t.c];
    if (cr.reference.trajectory.driver.completed) {
      const double v = sweep_values(solvers[t.s])[t.v];
      SweepPoint& p = cr.sweeps[t.s][t.v];
      p = measure_point(cases[t.c], cr.reference, solvers[t.s], v, options.repeats);
      p.is_reference = solvers[t.s] == kReferenceSolver && v == options.reference_rtol &&
                       v / 100.0 == options.reference_atol;
    }
    if (progress) progress->advance();
  });
  if (progress) progress->done();

  for (CaseResult& cr : results) {
    const StudyCase& c = cr.study_case;
    log << "\n== " << c.label << ": " << c.scenario.description << "\n";
    if (!cr.reference.trajectory.driver.completed) {
      log << "  reference FAILED: " << cr.reference.trajectory.driver.message << "\n";
      status = 1;
      cr.sweeps.clear();
      continue;
    }
    cr.cvode_check = compare_runs(checks[static_cast<std::size_t>(&cr - results.data())], cr.reference,
                                  c.scenario.parameters);
    log << "  reference: ida rtol " << format("%.0e", options.reference_rtol) << " atol "
        << format("%.0e", options.reference_atol) << ", " << cr.reference.trajectory.changes.size()
        << " process changes: " << event_sequence(cr.reference.trajectory) << "\n";
    if (!cr.reference.t_sample.empty())
      log << "  closed loop: " << cr.reference.t_sample.size()
          << " samples; errors on the sample grid; true-angle t_settle "
          << (cr.reference.true_metrics.settled ? format("%.2f s", cr.reference.true_metrics.t_settle_s)
                                                : std::string("not settled"))
          << "\n";
    log << "  check: cvode at the same tolerances vs the reference: "
        << (cr.cvode_check.completed ? "" : "FAILED ") << "max |dtheta| "
        << format("%.2e", cr.cvode_check.max_angle_error_deg) << " deg, events "
        << (cr.cvode_check.same_events
                ? "same, max |dt| " + format("%.2e", cr.cvode_check.max_event_time_error_s) + " s"
                : "DIFFERENT")
        << (cr.cvode_check.closed_loop
                ? ", commands " + (cr.cvode_check.same_commands()
                                       ? std::string("same at every sample")
                                       : "DIFFER at " + std::to_string(cr.cvode_check.command_differences) +
                                             " samples from t = " +
                                             format("%.2f", cr.cvode_check.first_command_difference_s) + " s")
                : std::string())
        << "\n";
    if (!cr.cvode_check.same_events) status = 1;
    print_sweep_header(log);
    for (std::size_t k = 0; k < solvers.size(); ++k) {
      const std::string& solver = solvers[k];
      for (const SweepPoint& p : cr.sweeps[k]) {
        print_point(log, p);
        if (!fixed_step(solver) && p.rtol_or_h <= 1e-6 && !(p.comparison.completed && p.comparison.same_events) &&
            p.comparison.same_commands()) {
          log << "  CHECK FAILED: " << solver << " at rtol " << format_value(solver, p.rtol_or_h)
              << " does not reproduce the reference's process changes\n";
          status = 1;
        }
      }
    }
    if (!cr.reference.t_sample.empty()) {
      // The sampled loop's finding: where each solver's command sequence
      // leaves the reference's.
      log << "  command sequences (quantized measurement at the " << cr.reference.t_sample.size()
          << " samples) vs the reference:\n";
      for (std::size_t k = 0; k < solvers.size(); ++k) {
        std::string same, differ;
        for (const SweepPoint& p : cr.sweeps[k]) {
          std::string& list = p.comparison.completed && p.comparison.same_commands() ? same : differ;
          list += (list.empty() ? "" : " ") + format_value(solvers[k], p.rtol_or_h);
          if (&list == &differ)
            list += p.comparison.completed
                        ? " (from t = " + format("%.2f", p.comparison.first_command_difference_s) + " s, " +
                              std::to_string(p.comparison.command_differences) + " samples)"
                        : " (failed)";
        }
        log << "    " << solvers[k] << ": same at " << (same.empty() ? "none" : same) << "; differ at "
            << (differ.empty() ? "none" : differ) << "\n";
      }
    }
  }

  // The table of the issue.
  log << "\nLeast work to reach max angle error <= 1e-3 / 1e-6 / 1e-9 deg: RHS/residual evaluations "
         "@ rtol|h, and the least median wall time (@ the rtol|h that gave it, when another);\n"
         "only completed runs with the reference's event sequence; material point: strain as pulley "
         "angle\n";
  char head[256];
  std::snprintf(head, sizeof head, "%-27s %-7s %-30s %-30s %-30s\n", "case", "solver", "1e-3 deg",
                "1e-6 deg", "1e-9 deg");
  log << head;
  for (const CaseResult& cr : results) {
    const double u = reference_uncertainty(cr);
    for (std::size_t s = 0; s < cr.sweeps.size(); ++s) {
      char line[256];
      std::snprintf(line, sizeof line, "%-27s %-7s %-30s %-30s %-30s\n",
                    cr.study_case.label.c_str(), solvers[s].c_str(),
                    least_work_cell(least_work(cr.sweeps[s], 1e-3, u), solvers[s]).c_str(),
                    least_work_cell(least_work(cr.sweeps[s], 1e-6, u), solvers[s]).c_str(),
                    least_work_cell(least_work(cr.sweeps[s], 1e-9, u), solvers[s]).c_str());
      log << line;
    }
    if (3.0 * u >= 1e-9)
      log << "  (" << cr.study_case.label << ": reference uncertainty, ida vs cvode at rtol "
          << format("%.0e", options.reference_rtol) << ", is " << format("%.1e", u)
          << " deg: thresholds <= 3x that are not claimed)\n";
  }

  // HDF5
  std::filesystem::create_directories(options.output_directory);
  const auto file = options.output_directory / "solvers.h5";
  std::vector<simulation::Scenario> scenarios;
  for (const StudyCase& c : cases)
    if (std::none_of(scenarios.begin(), scenarios.end(),
                     [&](const simulation::Scenario& s) { return s.name == c.scenario.name; }))
      scenarios.push_back(c.scenario);
  simulation::SolverSettings ref_settings;
  ref_settings.name = kReferenceSolver;
  ref_settings.relative_tolerance = options.reference_rtol;
  ref_settings.absolute_tolerance = options.reference_atol;
  io::FileHeader header = simulation::file_header(scenario_texts(scenarios), ref_settings);
  header.attributes["study"] = "solver work-precision (issue 3)";
  header.attributes["command"] = "solvers";
  simulation::InputList recorded;
  add_study_scenarios(recorded, scenarios);
  header.inputs = recorded.files();
  header.attributes["repeats"] = std::to_string(options.repeats);
  header.attributes["thresholds_deg"] = "1e-3 1e-6 1e-9";
  io::Hdf5Writer writer = io::Hdf5Writer::create(file, header);
  for (const CaseResult& cr : results) {
    const std::string ref_path = cr.study_case.label + "/reference";
    io::RunRecord ref =
        cr.reference.t_sample.empty()
            ? simulation::to_record(cr.reference.trajectory, ref_path)
            : simulation::to_record(cr.reference,
                        simulation::closed_loop_settings(reference_scenario(cr.study_case, options.reference_rtol,
                                                                options.reference_atol)),
                        ref_path);
    if (cr.cvode_check.closed_loop)
      ref.metrics.push_back(
          {"cvode_command_differences", static_cast<double>(cr.cvode_check.command_differences), "1"});
    ref.metrics.push_back({"cvode_max_angle_difference", cr.cvode_check.max_angle_error_deg, "deg"});
    ref.metrics.push_back(
        {"cvode_max_event_time_difference", cr.cvode_check.max_event_time_error_s, "s"});
    ref.metrics.push_back({"cvode_same_events", cr.cvode_check.same_events ? 1.0 : 0.0, "1"});
    ref.metrics.push_back({"wall_time", cr.reference_wall_s, "s"});
    writer.write_run(ref);
    for (std::size_t s = 0; s < cr.sweeps.size(); ++s)
      writer.write_run(sweep_record(cr, solvers[s], cr.sweeps[s]));
  }
  writer.finish();
  log << "wrote " << file.string() << "\n";
  if (options.plots &&
      draw_plots("plot_file.py", {file.string(), "-o", options.output_directory.string()}, log))
    log << "plots: work_precision_evaluations.png, work_precision_wall_time.png in "
        << options.output_directory.string() << "\n";
  log << "solver study: " << format("%.1f", seconds_since(study_start)) << " s\n";
  return status;
}

// ---------------------------------------------------------------------------
// The problem study

namespace {

std::vector<double> problem_sweep(const std::string& problem, const std::string& solver) {
  if (!fixed_step(solver)) return {1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12};
  if (problem == "hires") return {0.5, 0.2, 0.1, 0.05, 0.02, 0.01, 0.005, 0.002, 0.001};
  if (problem == "vdpolm") return {2e-3, 1e-3, 5e-4, 2e-4, 1e-4};
  return {};
}

struct ProblemSweep {
  std::string problem, solver;
  std::vector<ProblemResult> points;
  std::vector<double> wall_median;
  std::vector<int> repeats;
};

ProblemResult run_problem_point(const std::string& problem, const std::string& solver,
                                double value, std::span<const double> dae_reference) {
  const solver::IntegratorChoice choice = solver::parse_integrator_label(solver);
  const solver::IntegratorCapabilities can = solver::capabilities_of(choice);
  ProblemSolverSettings s{.name = choice.name, .method = choice.method};
  if (can.fixed_step) s.step_s = value;
  else s.relative_tolerance = value;
  // An explicit adaptive method takes ~1e6 steps on vdpolm's stiff stretches.
  if (!can.implicit && !can.fixed_step) s.max_steps_per_call = 10000000;
  return solve_problem(problem, s, dae_reference);
}

double root_digits(const std::vector<ProblemRoot>& roots, const std::vector<ProblemRoot>& ref) {
  if (roots.size() != ref.size() || ref.empty()) return kNaN;
  double worst = 0.0;
  for (std::size_t k = 0; k < ref.size(); ++k) {
    if (roots[k].indicator != ref[k].indicator || roots[k].direction != ref[k].direction) return kNaN;
    worst = std::max(worst, std::abs(roots[k].t - ref[k].t) / std::abs(ref[k].t));
  }
  return worst == 0.0 ? kInf : -std::log10(worst);
}

}  // namespace

int run_problem_study(const SolverStudyOptions& options, std::ostream& log) {
  const auto study_start = std::chrono::steady_clock::now();
  int status = 0;

  // idaRoberts_dns replayed: smasim's IDA must print the example's digits.
  const RobertsExampleReplay replay = replay_ida_roberts_example();
  log << "idaRoberts_dns replayed through smasim's IdaIntegrator (rtol 1e-4, atol 1e-8 1e-6 1e-6):\n";
  {
    const auto& expected = RobertsonDae::example_outputs();
    const auto& nst = RobertsonDae::example_steps();
    int mismatches = 0;
    for (std::size_t k = 0; k < replay.t.size(); ++k) {
      bool ok = replay.steps[k] == nst[k];
      for (int i = 0; i < 3; ++i)
        ok = ok && std::abs(replay.y[k][i] - expected[k][i]) <= 0.5e-4 * std::abs(expected[k][i]) + 1e-300;
      if (!ok) ++mismatches;
    }
    for (const ProblemRoot& r : replay.roots)
      log << "  root of " << (r.indicator == 0 ? "y1 - 1e-4" : "y3 - 0.01") << " ("
          << (r.direction > 0 ? "rising" : "falling") << ") at t = " << format("%.4e", r.t) << "\n";
    log << "  example prints 2.6402e-01 (y3 - 0.01, rising) and 2.0788e+07 (y1 - 1e-4, falling); "
        << replay.t.size() << " output rows, " << mismatches
        << " differ from the example's printed y (5 digits) or nst\n";
    if (!replay.completed || mismatches > 0) status = 1;
  }

  // Computed reference for roberts_dae: IDA at rtol 1e-13, checked with CVODE.
  const ProblemResult dae_ida = solve_problem("roberts_dae", {.name = kReferenceSolver, .relative_tolerance = 1e-13});
  // Every point, CVODE's check of the computed reference and dopri5 on
  // ROBER are independent runs, each into its own slot (see run_solver_study).
  std::vector<ProblemSweep> sweeps;
  struct PointTask {
    std::size_t sweep, point;
    double value;
  };
  std::vector<PointTask> tasks;
  for (const std::string& problem : problem_names()) {
    for (const std::string& solver : applicable_solvers(problem)) {
      ProblemSweep sw{.problem = problem, .solver = solver};
      for (const double v : problem_sweep(problem, solver)) {
        tasks.push_back({sweeps.size(), sw.points.size(), v});
        sw.points.emplace_back();
      }
      sw.wall_median.resize(sw.points.size());
      sw.repeats.resize(sw.points.size());
      sweeps.push_back(std::move(sw));
    }
  }
  ProblemResult dae_cvode, rober_dopri5;
  std::optional<simulation::ProgressLine> progress;
  if (options.progress && simulation::progress_on_terminal())
    progress.emplace(std::cerr, "solvers --problems", tasks.size() + 2);
  simulation::parallel_for(tasks.size() + 2, study_threads(options.threads), [&](std::size_t k) {
    if (k == tasks.size()) {
      dae_cvode = solve_problem("roberts_dae", {.name = kCheckSolver, .relative_tolerance = 1e-13}, dae_ida.y_end);
    } else if (k == tasks.size() + 1) {
      // The explicit methods on ROBER, to show what they do rather than omit them silently.
      rober_dopri5 =
          solve_problem("rober", {.name = "dopri5", .relative_tolerance = 1e-6, .max_steps_per_call = 200000});
    } else {
      const PointTask t = tasks[k];
      ProblemSweep& sw = sweeps[t.sweep];
      std::vector<double> times;
      for (int r = 0; r < std::max(1, options.repeats); ++r) {
        ProblemResult run = run_problem_point(sw.problem, sw.solver, t.value, dae_ida.y_end);
        times.push_back(run.wall_time_s);
        if (r == 0) sw.points[t.point] = std::move(run);
        if (times.front() > 1.5) break;
      }
      sw.wall_median[t.point] = median(times);
      sw.repeats[t.point] = static_cast<int>(times.size());
    }
    if (progress) progress->advance();
  });
  if (progress) progress->done();
  log << "roberts_dae computed reference (ida rtol 1e-13, atol 1e-27 1e-27 1e-15): roots";
  for (const ProblemRoot& r : dae_ida.roots) log << " " << format("%.10e", r.t);
  log << "; cvode at rtol 1e-13 agrees to " << format("%.1f", root_digits(dae_cvode.roots, dae_ida.roots))
      << " digits in the root times and " << format("%.1f", dae_cvode.scd) << " scd in y(4e10)\n";

  log << "\nStandard stiff problems: scd = -log10(max_i |y_i - ref_i| / (eta + |ref_i|)) at t_end, "
         "solvers run with atol = eta * rtol\n"
         "(eta: hires 1e-6, rober 1e-14, vdpolm 1e-6, roberts_dae 1e-14; roberts_dae against the "
         "computed reference above, 'roots' = digits of the root times)\n";
  char head[200];
  std::snprintf(head, sizeof head, "%-12s %-7s %-8s %7s %6s %9s %10s %6s %10s\n", "problem", "solver",
                "rtol|h", "scd", "roots", "steps", "evals", "jacs", "wall ms");
  log << head;
  for (const ProblemSweep& sw : sweeps) {
    for (std::size_t k = 0; k < sw.points.size(); ++k) {
      const ProblemResult& r = sw.points[k];
      const double v = fixed_step(sw.solver) ? r.settings.step_s : r.settings.relative_tolerance;
      const double rd = sw.problem == "roberts_dae" ? root_digits(r.roots, dae_ida.roots) : kNaN;
      char line[256];
      std::snprintf(line, sizeof line, "%-12s %-7s %-8s %7s %6s %9ld %10ld %6ld %10.2f\n",
                    sw.problem.c_str(), sw.solver.c_str(), format_value(sw.solver, v).c_str(),
                    r.completed ? format("%.2f", r.scd).c_str() : "FAILED",
                    std::isnan(rd) ? "" : format("%.1f", rd).c_str(), r.statistics.steps,
                    r.statistics.residual_evaluations, r.statistics.jacobian_evaluations,
                    1e3 * sw.wall_median[k]);
      log << line;
      if (!r.completed) log << "             failed: " << short_message(r.message, 160) << "\n";
    }
    // The claim of the issue: >= 8 digits at the tightest tolerance with ida and cvode.
    if ((sw.solver == kReferenceSolver || sw.solver == kCheckSolver) && sw.problem != "roberts_dae" &&
        !(sw.points.back().scd >= 8.0)) {
      log << "  CHECK FAILED: " << sw.problem << " with " << sw.solver << " at rtol 1e-12 reaches "
          << format("%.2f", sw.points.back().scd) << " < 8 scd\n";
      status = 1;
    }
  }
  log << "rober with dopri5 (explicit; not applicable, shown): "
      << (rober_dopri5.completed ? "completed" : "FAILED: " + short_message(rober_dopri5.message, 160))
      << "\n";

  std::filesystem::create_directories(options.output_directory);
  const auto file = options.output_directory / "problems.h5";
  io::FileHeader header;
  header.smasim_version = SMASIM_VERSION;
  header.git_revision = SMASIM_GIT_REVISION;
  header.scenario_text =
      "standard stiff problems: hires, rober, vdpolm (Bari test set references), roberts_dae "
      "(SUNDIALS idaRoberts_dns)";
  header.attributes["study"] = "solver study on standard stiff problems (issue 3, --problems)";
  header.attributes["command"] = "solvers --problems";
  header.attributes["build"] = simulation::build_description();
  header.attributes["scd"] = "-log10(max_i |y_i - ref_i| / (eta + |ref_i|)), atol = eta * rtol";
  io::Hdf5Writer writer = io::Hdf5Writer::create(file, header);
  for (const ProblemSweep& sw : sweeps) {
    io::RunRecord rec;
    rec.path = sw.problem + "/" + sw.solver;
    auto channel = [&](const std::string& name, const std::string& units, auto get) {
      std::vector<double> v;
      for (std::size_t k = 0; k < sw.points.size(); ++k) v.push_back(static_cast<double>(get(k)));
      rec.channels.push_back({name, units, std::move(v)});
    };
    const bool rk4 = fixed_step(sw.solver);
    channel("rtol_or_h", rk4 ? "s (fixed step h)" : "1 (relative tolerance; atol = eta * rtol)",
            [&](std::size_t k) {
              return rk4 ? sw.points[k].settings.step_s : sw.points[k].settings.relative_tolerance;
            });
    channel("scd", "digits (NaN: failed)", [&](std::size_t k) { return sw.points[k].scd; });
    channel("steps", "1", [&](std::size_t k) { return sw.points[k].statistics.steps; });
    channel("evaluations", "1 (residual or RHS evaluations)",
            [&](std::size_t k) { return sw.points[k].statistics.residual_evaluations; });
    channel("jacobians", "1", [&](std::size_t k) { return sw.points[k].statistics.jacobian_evaluations; });
    channel("wall_time", "s (median over repeats)", [&](std::size_t k) { return sw.wall_median[k]; });
    channel("repeats", "1", [&](std::size_t k) { return sw.repeats[k]; });
    channel("completed", "1", [&](std::size_t k) { return sw.points[k].completed ? 1 : 0; });
    if (sw.problem == "roberts_dae") {
      for (std::size_t j = 0; j < 2; ++j)
        channel("root_time_" + std::to_string(j + 1), "s", [&](std::size_t k) {
          return j < sw.points[k].roots.size() ? sw.points[k].roots[j].t : kNaN;
        });
      channel("root_time_digits", "digits (vs the computed reference)",
              [&](std::size_t k) { return root_digits(sw.points[k].roots, dae_ida.roots); });
    }
    std::string failures;
    for (const ProblemResult& r : sw.points)
      if (!r.completed)
        failures += (failures.empty() ? "" : "\n") +
                    format_value(sw.solver, rk4 ? r.settings.step_s : r.settings.relative_tolerance) +
                    ": " + r.message;
    rec.attributes["failures"] = failures.empty() ? "none" : failures;
    rec.attributes["solver"] = sw.solver;
    writer.write_run(rec);
  }
  {
    io::RunRecord rec;
    rec.path = "roberts_dae/reference";
    std::vector<double> t, ind, dir;
    for (const ProblemRoot& r : dae_ida.roots) {
      t.push_back(r.t);
      ind.push_back(r.indicator);
      dir.push_back(r.direction);
    }
    rec.channels = {{"root_time", "s", t},
                    {"root_indicator", "1 (0: y1 - 1e-4, 1: y3 - 0.01)", ind},
                    {"root_direction", "1", dir},
                    {"y_end", "1 (y at 4e10)", dae_ida.y_end}};
    rec.attributes["source"] =
        "computed: ida rtol 1e-13, atol 1e-27 1e-27 1e-15; checked against cvode rtol 1e-13";
    rec.metrics.push_back({"cvode_root_time_digits", root_digits(dae_cvode.roots, dae_ida.roots), "digits"});
    rec.metrics.push_back({"cvode_scd", dae_cvode.scd, "digits"});
    writer.write_run(rec);
  }
  writer.finish();
  log << "wrote " << file.string() << "\n";
  if (options.plots &&
      draw_plots("plot_file.py", {file.string(), "-o", options.output_directory.string()}, log))
    log << "plots: problems.png in " << options.output_directory.string() << "\n";
  log << "problem study: " << format("%.1f", seconds_since(study_start)) << " s\n";
  return status;
}

}  // namespace smasim::validation
