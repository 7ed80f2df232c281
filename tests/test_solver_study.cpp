// The solver study (validation/solver_study.h) on the plant scenarios:
//  - at moderate tolerance (rtol 1e-8, rk4 at h = 0.01) every integrator
//    reproduces the reference's process-change sequence, with event times
//    within tolerance, on the major loop and the minor loops;
//  - along each sweep the error falls (monotone within a factor, down to the
//    floor set by the reference and by round-off);
//  - rk4's convergence with events on the major loop: with the paper's
//    bisection the error ratio per halving of h stays near 16 (order 4, no
//    drop), without it (event at the end of the step that crossed) the event
//    times converge at order 1 and θ at order 2 (ratio ≈ 4);
//  - on the stiff variant rk4 at 0.05 s is reported as diverged, not hidden;
//  - on the closed loop (the 80° TDC step, 10 s) every integrator at
//    moderate tolerance gives the reference's events and its command
//    sequence, θ on the sample grid within 1e-4 deg;
//  - the pieces (event-sequence comparison, work table, reference-accuracy
//    rule) and the HDF5 layout.
// The measured numbers are printed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <cstdlib>
#include <set>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>

#include <unistd.h>

#include "io/hdf5_file.h"
#include "models/wire_actuator.h"
#include "solver/hybrid_driver.h"
#include "solver/odeint_integrators.h"
#include "simulation/integrator_choice.h"
#include "validation/plot_command.h"
#include "validation/solver_study.h"

using namespace smasim;
using namespace smasim::validation;

namespace {

const std::vector<StudyCase>& all_cases() {
  static const std::vector<StudyCase> cases = solver_study_cases();
  return cases;
}

const StudyCase& study_case(const std::string& label) {
  for (const StudyCase& c : all_cases())
    if (c.label == label) return c;
  throw std::invalid_argument(label);
}

/// The study's default reference (ida at rtol 1e-13) and its uncertainty
/// (ida vs cvode at that tolerance), computed once per case.
struct Reference {
  simulation::SimulationResult run;
  double uncertainty_deg;
};
const Reference& reference(const std::string& label) {
  static std::map<std::string, Reference> cache;
  auto it = cache.find(label);
  if (it != cache.end()) return it->second;
  const StudyCase& c = study_case(label);
  const SolverStudyOptions defaults;
  const simulation::Scenario ref = reference_scenario(c, defaults.reference_rtol, defaults.reference_atol);
  Reference r{simulation::simulate(ref, c.variant), 0.0};
  EXPECT_TRUE(r.run.driver.completed) << label << ": " << r.run.driver.message;
  simulation::Scenario check = ref;
  check.solver.name = "cvode";
  const RunComparison cc = compare_runs(simulation::simulate(check, c.variant), r.run, c.scenario.parameters);
  EXPECT_TRUE(cc.same_events) << label;
  r.uncertainty_deg = cc.max_angle_error_deg;
  return cache.emplace(label, std::move(r)).first->second;
}

const std::vector<std::string> kLoops = {"major_loop/modified", "minor_isobaric/modified",
                                         "minor_isobaric/original", "minor_actuator/modified",
                                         "minor_actuator/original"};

}  // namespace

TEST(SolverStudy, AllSolversGiveTheReferencesEventsAtModerateTolerance) {
  for (const std::string& label : kLoops) {
    const StudyCase& c = study_case(label);
    const Reference& ref = reference(label);
    std::printf("  %s: %zu changes, reference uncertainty %.1e deg\n", label.c_str(),
                ref.run.changes.size(), ref.uncertainty_deg);
    ASSERT_GE(ref.run.changes.size(), 4u);
    for (const auto& [solver, value] : {std::pair<std::string, double>{"ida", 1e-8}, {"cvode", 1e-8},
                                        {"dopri5", 1e-8}, {"rk4", 0.01}}) {
      const SweepPoint p = measure_point(c, ref.run, solver, value, 1);
      const RunComparison& k = p.comparison;
      std::printf("    %-6s %-6g: events %s, max |dt| %.2e s, max |dtheta| %.2e deg\n", solver.c_str(),
                  value, k.same_events ? "same" : "DIFFERENT", k.max_event_time_error_s,
                  k.max_angle_error_deg);
      ASSERT_TRUE(k.completed) << label << " " << solver << ": " << k.message;
      EXPECT_TRUE(k.same_events) << label << " " << solver;
      EXPECT_EQ(k.missing_events, 0);
      EXPECT_EQ(k.extra_events, 0);
      // Adaptive at rtol 1e-8: within 1e-6 s; rk4 at h = 0.01: within 1e-3 h.
      EXPECT_LE(k.max_event_time_error_s, solver == "rk4" ? 1e-5 : 1e-6) << label << " " << solver;
    }
  }
}

TEST(SolverStudy, ErrorFallsAlongEachSweep) {
  for (const std::string& label : kLoops) {
    const StudyCase& c = study_case(label);
    const Reference& ref = reference(label);
    const bool material_point = c.scenario.kind == simulation::ScenarioKind::material_point;
    // Below this nothing can be told apart: the reference's uncertainty, and
    // rk4's round-off after up to 2e6 steps (≈ 1e-9 deg).
    const double floor = std::max(3.0 * ref.uncertainty_deg, 2e-9);
    for (const std::string& solver : study_solvers()) {
      std::vector<double> errors;
      for (const double v : sweep_values(solver)) {
        const SweepPoint p = measure_point(c, ref.run, solver, v, 1);
        ASSERT_TRUE(p.comparison.completed) << label << " " << solver << " " << v << ": "
                                            << p.comparison.message;
        errors.push_back(p.comparison.max_angle_error_deg);
      }
      std::string line;
      for (const double e : errors) {
        char cell[16];
        std::snprintf(cell, sizeof cell, " %.1e", e);
        line += cell;
      }
      std::printf("  %-24s %-6s%s\n", label.c_str(), solver.c_str(), line.c_str());
      if (material_point && solver != "ida") {
        // T and σ are prescribed linear ramps, integrated exactly by every
        // ODE method: their errors sit at round-off, whatever the tolerance.
        for (double e : errors) EXPECT_LT(e, 1e-7) << label << " " << solver;
        continue;
      }
      for (std::size_t k = 1; k < errors.size(); ++k)
        EXPECT_LE(errors[k], 3.0 * std::max(errors[k - 1], floor))
            << label << " " << solver << " point " << k;
      EXPECT_LT(errors.back(), std::max(1e-4 * errors.front(), floor)) << label << " " << solver;
    }
  }
}

TEST(SolverStudy, Rk4OrderWithEventsOnTheMajorLoop) {
  // The major loop has four process changes, all located by rk4's bisection
  // (MODEL.md §6). Errors against the rtol-1e-13 reference, θ on the output
  // grid and the four event times, for h halved from 0.05 s.
  const StudyCase& c = study_case("major_loop/modified");
  const Reference& ref = reference(c.label);
  const std::vector<double> steps = {0.05, 0.025, 0.0125, 0.00625};
  std::printf("  with bisection (the paper's prediction-correction, bracket 1e-10 s):\n");
  double previous = 0.0, previous_dt = 0.0, log_ratio_sum = 0.0;
  for (const double h : steps) {
    const SweepPoint p = measure_point(c, ref.run, "rk4", h, 1);
    ASSERT_TRUE(p.comparison.completed && p.comparison.same_events) << h;
    const double e = p.comparison.max_angle_error_deg, dt = p.comparison.max_event_time_error_s;
    if (previous > 0.0) {
      std::printf("    h = %-8g max |dtheta| %.3e deg (ratio %5.2f), max |dt| %.3e s (ratio %5.2f)\n", h, e,
                  previous / e, dt, previous_dt / dt);
      EXPECT_GE(previous / e, 2.0) << "h = " << h;
      EXPECT_LE(previous / e, 20.0) << "h = " << h;
      log_ratio_sum += std::log2(previous / e);
    } else {
      std::printf("    h = %-8g max |dtheta| %.3e deg, max |dt| %.3e s\n", h, e, dt);
    }
    previous = e, previous_dt = dt;
  }
  const double order = log_ratio_sum / static_cast<double>(steps.size() - 1);
  std::printf("    observed order %.2f\n", order);
  EXPECT_NEAR(order, 4.0, 0.4) << "bisection keeps RK4's order through the events";

  // Contrast: the same rk4 without bisection (a bracket as wide as the step:
  // the event is taken at the end of the step that crossed).
  std::printf("  without bisection (event at the step end):\n");
  const models::WireActuator plant(c.scenario.parameters, c.variant);
  auto run = [&](double h) {
    models::ActuatorDae system(plant, models::ThermalDrive::voltage, c.scenario.voltage);
    solver::HybridContext<models::ActuatorDae> context;
    solver::DaeAdapter<models::ActuatorDae> view(system, context);
    solver::Rk4Integrator rk4(view, {.step = h, .event_time_tolerance = h});
    std::vector<double> theta;
    const auto d = solver::run_hybrid(
        system, context, rk4,
        {.t_start = 0.0, .t_end = c.scenario.t_end_s, .output_interval = c.scenario.output_interval_s,
         .chattering = c.scenario.chattering},
        [&](double, std::span<const double> y, std::span<const double>, const models::KineticsState&,
            solver::RowKind kind) {
          if (kind == solver::RowKind::output) theta.push_back(y[models::actuator_index::theta]);
        });
    EXPECT_TRUE(d.completed) << d.message;
    std::vector<double> ref_theta;
    for (std::size_t i = 0; i < ref.run.t.size(); ++i)
      if (ref.run.row_kind[i] == static_cast<int>(solver::RowKind::output)) ref_theta.push_back(ref.run.theta[i]);
    EXPECT_EQ(theta.size(), ref_theta.size());
    double e = 0.0, dt = 0.0;
    for (std::size_t i = 0; i < std::min(theta.size(), ref_theta.size()); ++i)
      e = std::max(e, std::abs(theta[i] - ref_theta[i]));
    EXPECT_EQ(d.events.size(), ref.run.changes.size());
    for (std::size_t k = 0; k < std::min(d.events.size(), ref.run.changes.size()); ++k)
      dt = std::max(dt, std::abs(d.events[k].t - ref.run.changes[k].t));
    return std::pair{e * 180.0 / std::numbers::pi, dt};
  };
  previous = previous_dt = 0.0;
  double theta_order = 0.0, time_order = 0.0;
  for (const double h : steps) {
    const auto [e, dt] = run(h);
    if (previous > 0.0) {
      std::printf("    h = %-8g max |dtheta| %.3e deg (ratio %5.2f), max |dt| %.3e s (ratio %5.2f)\n", h, e,
                  previous / e, dt, previous_dt / dt);
      EXPECT_GE(previous / e, 2.0) << "h = " << h;
      EXPECT_LE(previous / e, 20.0) << "h = " << h;
      theta_order += std::log2(previous / e);
      time_order += std::log2(previous_dt / dt);
    } else {
      std::printf("    h = %-8g max |dtheta| %.3e deg, max |dt| %.3e s\n", h, e, dt);
    }
    previous = e, previous_dt = dt;
  }
  theta_order /= static_cast<double>(steps.size() - 1);
  time_order /= static_cast<double>(steps.size() - 1);
  std::printf("    observed order: theta %.2f, event times %.2f\n", theta_order, time_order);
  // The event time is late by up to h (order 1); θ only by O(h²), because
  // ξ(τ) leaves and enters its bands with zero slope (MODEL.md §1.4: the
  // cosine branches are flat at A_s, A_f, M_s, M_f), so a late switch
  // changes θ' only by O(δt).
  EXPECT_NEAR(time_order, 1.0, 0.3);
  EXPECT_NEAR(theta_order, 2.0, 0.4);
}

TEST(SolverStudy, StiffVariantShowsRk4Diverging) {
  const StudyCase& c = study_case("major_loop_stiff/modified");
  const Reference& ref = reference(c.label);
  const SweepPoint big = measure_point(c, ref.run, "rk4", 0.05, 1);
  std::printf("  rk4 h = 0.05 on the stiff plant: %s (peak |theta| %.1e rad): %s\n",
              big.comparison.diverged ? "DIVERGED" : "?", big.comparison.peak_magnitude,
              big.comparison.message.substr(0, 120).c_str());
  EXPECT_FALSE(big.comparison.completed);
  EXPECT_TRUE(big.comparison.diverged);
  EXPECT_FALSE(big.comparison.message.empty());
  EXPECT_TRUE(std::isinf(big.comparison.max_angle_error_deg));
  EXPECT_FALSE(big.comparison.same_events);
  EXPECT_GT(big.comparison.missing_events, 0);
  // Inside the stability bound (h < 2.78/4970 ≈ 5.6e-4 s) rk4 is fine again.
  const SweepPoint small = measure_point(c, ref.run, "rk4", 5e-4, 1);
  ASSERT_TRUE(small.comparison.completed) << small.comparison.message;
  EXPECT_TRUE(small.comparison.same_events);
  EXPECT_LT(small.comparison.max_angle_error_deg, 1e-6);
  // The work table never counts the diverged run.
  const LeastWork w = least_work({big}, 1e-3);
  EXPECT_FALSE(w.reached);
}

TEST(SolverStudy, EventSequenceComparisonCountsMissingAndExtra) {
  using models::ProcessChange;
  using models::TransformationProcess;
  const TransformationProcess none = TransformationProcess::none,
                              ma = TransformationProcess::martensite_to_austenite;
  simulation::SimulationResult ref, run;
  ref.kind = run.kind = simulation::ScenarioKind::material_point;
  ref.changes = {{1.0, "a", none, ma, 1, 1, 1}, {2.0, "b", ma, none, 0, 0, 0}, {3.0, "a", none, ma, 0, 0, 0},
                 {4.0, "b", ma, none, 0, 0, 0}};
  run.changes = {ref.changes[0], ref.changes[3], {5.0, "c", none, ma, 0, 0, 0}};
  run.driver.completed = ref.driver.completed = true;
  const RunComparison c = compare_runs(run, ref, models::PlantParameters{});
  EXPECT_FALSE(c.same_events);
  EXPECT_EQ(c.missing_events, 2);
  EXPECT_EQ(c.extra_events, 1);
  EXPECT_TRUE(std::isnan(c.max_event_time_error_s));
  simulation::SimulationResult same = ref;
  same.changes[1].t += 1e-3;
  const RunComparison s = compare_runs(same, ref, models::PlantParameters{});
  EXPECT_TRUE(s.same_events);
  EXPECT_NEAR(s.max_event_time_error_s, 1e-3, 1e-12);
}

TEST(SolverStudy, LeastWorkTakesTheCheapestQualifyingRun) {
  auto point = [](double v, double err, long evals, double wall, bool same = true, bool ok = true) {
    SweepPoint p;
    p.solver = "ida";
    p.rtol_or_h = v;
    p.comparison.completed = ok;
    p.comparison.same_events = same;
    p.comparison.max_angle_error_deg = err;
    p.statistics.residual_evaluations = evals;
    p.wall_time_s = wall;
    return p;
  };
  const std::vector<SweepPoint> sweep = {point(1e-3, 1e-2, 100, 1.0), point(1e-4, 5e-4, 300, 0.5),
                                         point(1e-5, 1e-7, 200, 2.0, /*same=*/false),
                                         point(1e-6, 1e-7, 900, 3.0), point(1e-7, 1e-10, 1200, 2.5)};
  const LeastWork a = least_work(sweep, 1e-3);
  EXPECT_TRUE(a.reached);
  EXPECT_EQ(a.evaluations, 300);
  EXPECT_DOUBLE_EQ(a.rtol_or_h, 1e-4);
  EXPECT_DOUBLE_EQ(a.wall_time_s, 0.5);
  const LeastWork b = least_work(sweep, 1e-6);  // the different-sequence run does not count
  EXPECT_EQ(b.evaluations, 900);
  EXPECT_DOUBLE_EQ(b.wall_time_s, 2.5);  // fastest qualifying, from another point
  EXPECT_DOUBLE_EQ(b.rtol_or_h_fastest, 1e-7);
  EXPECT_FALSE(least_work(sweep, 1e-11).reached);
  // A threshold within 3x the reference's uncertainty is never claimed.
  const LeastWork c = least_work(sweep, 1e-9, 5e-10);
  EXPECT_FALSE(c.reached);
  EXPECT_TRUE(c.below_reference_accuracy);
}

TEST(SolverStudy, StudyWritesOneGroupPerCaseAndSolver) {
  const auto dir = std::filesystem::temp_directory_path() / ("smasim_test_solver_study_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::ostringstream log;
  const int status = run_solver_study(
      {.output_directory = dir, .plots = false, .repeats = 1, .cases = {"minor_isobaric/original"}}, log);
  std::printf("%s", log.str().c_str());
  EXPECT_EQ(status, 0);
  const auto file = dir / "solvers.h5";
  ASSERT_TRUE(std::filesystem::exists(file));
  EXPECT_EQ(io::read_file_status(file), "complete");
  for (const std::string& solver : study_solvers()) {
    const io::RunRecord r = io::read_run(file, "minor_isobaric/original/" + solver);
    std::map<std::string, const io::Channel*> channels;
    for (const io::Channel& c : r.channels) channels[c.name] = &c;
    for (const char* want : {"rtol_or_h", "max_angle_error", "max_event_time_error", "same_events",
                             "steps", "evaluations", "jacobians", "wall_time"}) {
      ASSERT_TRUE(channels.count(want)) << solver << ": " << want;
      EXPECT_EQ(channels[want]->values.size(), sweep_values(solver).size());
      EXPECT_FALSE(channels[want]->units.empty());
    }
    EXPECT_EQ(channels["rtol_or_h"]->values, sweep_values(solver));
    EXPECT_TRUE(std::any_of(r.metrics.begin(), r.metrics.end(),
                            [](const io::Scalar& m) { return m.name == "least_evaluations_1e-03deg"; }));
    // The rows are the runs: the coarsest point of the sweep, measured
    // afresh against the same reference, gives the file's numbers.
    const StudyCase& c = study_case("minor_isobaric/original");
    const SweepPoint p = measure_point(c, reference(c.label).run, solver, sweep_values(solver).front(), 1);
    ASSERT_TRUE(p.comparison.completed) << solver << ": " << p.comparison.message;
    EXPECT_EQ(channels["steps"]->values.front(), static_cast<double>(p.statistics.steps)) << solver;
    EXPECT_EQ(channels["evaluations"]->values.front(), static_cast<double>(p.statistics.residual_evaluations)) << solver;
    EXPECT_EQ(channels["same_events"]->values.front(), p.comparison.same_events ? 1.0 : 0.0) << solver;
    EXPECT_NEAR(channels["max_angle_error"]->values.front(), p.comparison.max_angle_error_deg,
                1e-12 + 1e-9 * p.comparison.max_angle_error_deg) << solver;
  }
  const io::RunRecord ref = io::read_run(file, "minor_isobaric/original/reference");
  EXPECT_FALSE(ref.events.empty());
  // `smasim plot` re-draws the study's own figures from its file (the study
  // command draws through the same path); every solver's sweep is a line.
  if (std::system("/usr/bin/python3 -c 'import matplotlib, h5py' >/dev/null 2>&1") == 0) {
    std::ostringstream plot_log;
    const std::filesystem::path figures = dir / "figures";
    const int drawn = validation::run_plot_command(
        {.files = {file}, .output_directory = figures, .report = dir / "report.tsv"}, plot_log, plot_log);
    ASSERT_EQ(drawn, 0) << plot_log.str();
    for (const char* name : {"work_precision_evaluations.png", "work_precision_wall_time.png"})
      EXPECT_GT(std::filesystem::file_size(figures / name), 1000u) << name;
    std::ifstream report(dir / "report.tsv");
    std::set<std::string> labels;
    for (std::string row; std::getline(report, row);) {
      std::vector<std::string> cells;
      std::istringstream in(row);
      for (std::string c; std::getline(in, c, '\t');) cells.push_back(c);
      if (cells.size() == 9 && std::filesystem::path(cells[0]).filename() == "work_precision_evaluations.png")
        labels.insert(cells[3]);
    }
    for (const std::string& solver : study_solvers()) EXPECT_TRUE(labels.count(solver)) << solver;
  }
  std::filesystem::remove_all(dir);
}

// ---------------------------------------------------------------------------
// The closed loop (issue 3: "the 80° TDC step"), shortened to 10 s.

namespace {

StudyCase tdc_step_case() {
  StudyCase c = study_case("step_tdc/modified");
  c.scenario.t_end_s = 10.0;
  return c;
}

const simulation::ClosedLoopResult& tdc_reference() {
  static const simulation::ClosedLoopResult r = [] {
    const SolverStudyOptions defaults;
    return run_case(reference_scenario(tdc_step_case(), defaults.reference_rtol, defaults.reference_atol),
                    models::KineticsVariant::modified);
  }();
  return r;
}

}  // namespace

TEST(SolverStudy, TdcStepAllSolversFollowTheReference) {
  const StudyCase c = tdc_step_case();
  const simulation::ClosedLoopResult& ref = tdc_reference();
  ASSERT_TRUE(ref.trajectory.driver.completed) << ref.trajectory.driver.message;
  std::printf("  reference (ida rtol 1e-13): %zu samples, %zu changes: %s\n", ref.t_sample.size(),
              ref.trajectory.changes.size(), event_sequence(ref.trajectory).c_str());
  // The reference's own uncertainty: cvode at the same tolerances.
  const SolverStudyOptions defaults;
  simulation::Scenario check = reference_scenario(c, defaults.reference_rtol, defaults.reference_atol);
  check.solver.name = "cvode";
  const RunComparison cc = compare_runs(run_case(check, c.variant), ref, c.scenario.parameters);
  std::printf("  cvode rtol 1e-13 vs reference: max |dtheta| %.2e deg, events %s, commands %s\n",
              cc.max_angle_error_deg, cc.same_events ? "same" : "DIFFERENT",
              cc.same_commands() ? "same" : "DIFFERENT");
  EXPECT_TRUE(cc.closed_loop);
  EXPECT_TRUE(cc.same_events);
  EXPECT_TRUE(cc.same_commands());
  for (const auto& [solver, value] : {std::pair<std::string, double>{"ida", 1e-8}, {"cvode", 1e-8},
                                      {"dopri5", 1e-8}, {"rk4", 0.01}}) {
    const SweepPoint p = measure_point(c, ref, solver, value, 1);
    const RunComparison& k = p.comparison;
    std::printf("    %-6s %-6g: events %s, max |dt| %.2e s, max |dtheta| %.2e deg, commands %s "
                "(%d of %zu samples differ), max |dV| %.1e V, steps %ld, evals %ld\n",
                solver.c_str(), value, k.same_events ? "same" : "DIFFERENT", k.max_event_time_error_s,
                k.max_angle_error_deg, k.same_commands() ? "same" : "DIFFERENT", k.command_differences,
                k.samples_compared, k.max_voltage_difference_v, p.statistics.steps,
                p.statistics.residual_evaluations);
    ASSERT_TRUE(k.completed) << solver << ": " << k.message;
    EXPECT_TRUE(k.closed_loop);
    EXPECT_EQ(k.samples_compared, ref.t_sample.size());
    EXPECT_TRUE(k.same_events) << solver;
    EXPECT_EQ(k.missing_events + k.extra_events, 0) << solver;
    // The same quantized measurement, hence the same u, at all 200 samples:
    // θ(t_k) errors of ~1e-5 deg are 1e-4 of the sensor's 0.088 deg step, so
    // no sample lands closer than that to a quantization edge here. (At
    // rtol 1e-3 … 1e-5 ida and cvode do cross one: the study reports it.)
    EXPECT_TRUE(k.same_commands()) << solver << ": first at " << k.first_command_difference_s << " s";
    // Measured (10 s, 200 samples, against ida at rtol 1e-13, whose
    // uncertainty is 1e-10 deg): max |dθ| ida 9.5e-6, cvode 1.4e-5,
    // dopri5 1.7e-8, rk4 (h = 0.01) 8.6e-6 deg; event times ida 2.2e-7,
    // cvode 1.4e-6, dopri5 2.7e-10, rk4 2.9e-7 s. The bounds are 7x the
    // worst of them: room for other compilers/BLAS (BDF step sequences
    // change with round-off) while still 1e-3 of a sensor step, far below
    // anything the loop could see.
    EXPECT_LE(k.max_angle_error_deg, 1e-4) << solver;
    EXPECT_LE(k.max_event_time_error_s, 1e-5) << solver;
  }
}

TEST(SolverStudy, Rk4StepAndTheSampleStops) {
  // Every sample is a stop (t_stop) and a re-initialisation, and rk4's fixed
  // grid restarts there: with h dividing L = 0.05 s the grid is uniform
  // between samples (10 s / 0.01 = 1000 steps, plus one per root located
  // inside a step, which splits it); with h = 0.02 each period is
  // 0.02 + 0.02 + 0.01 (3 steps, 600, and a non-uniform grid: the nominal
  // h is not the step taken).
  const StudyCase c = tdc_step_case();
  const simulation::ClosedLoopResult& ref = tdc_reference();
  for (const auto& [h, per_period] : {std::pair{0.01, 5L}, {0.02, 3L}, {0.05, 1L}}) {
    const SweepPoint p = measure_point(c, ref, "rk4", h, 1);
    ASSERT_TRUE(p.comparison.completed) << h;
    const long periods = 200;
    std::printf("  rk4 h = %-5g: %ld steps (%ld periods x %ld, %ld root stops), max |dtheta| %.2e deg, "
                "commands %s\n",
                h, p.statistics.steps, periods, per_period, p.statistics.root_stops,
                p.comparison.max_angle_error_deg, p.comparison.same_commands() ? "same" : "DIFFERENT");
    EXPECT_GE(p.statistics.steps, periods * per_period) << h;
    EXPECT_LE(p.statistics.steps, periods * per_period + p.statistics.root_stops) << h;
  }
}

TEST(SolverStudy, UnknownSolverNameIsRejectedOpenAndClosedLoop) {
  StudyCase c = tdc_step_case();
  c.scenario.solver.name = "euler";
  const simulation::ClosedLoopResult r = run_case(c.scenario, c.variant);
  EXPECT_FALSE(r.trajectory.driver.completed);
  EXPECT_NE(r.trajectory.driver.message.find("integrator \"euler\" is not known (known: \"ida\""), std::string::npos)
      << r.trajectory.driver.message;
  const models::WireActuator plant(c.scenario.parameters, c.variant);
  models::ActuatorDae system(plant, models::ThermalDrive::voltage, models::InputProfile::constant(0.0));
  const solver::HybridContext<models::ActuatorDae> context;
  EXPECT_THROW(simulation::with_integrator(system, context, c.scenario.solver, [](auto&) { return 0; }), std::invalid_argument);
  c.scenario.solver.name = "rk4";
  EXPECT_EQ(simulation::with_integrator(system, context, c.scenario.solver,
                            [](auto& integrator) { return std::string(integrator.name()); }),
            "rk4");
}
