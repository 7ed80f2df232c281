/// smasim's benchmarks (Google Benchmark; bench/README.md, scripts/bench.sh).
///
///   actuator/residual_jacobian      one residual and one analytic Jacobian of
///                                   the rotary actuator's DAE (MODEL.md §1)
///   ida/step                        one IDA step on the heating major loop
///   major_loop/<solver>/rtol=…      the heating/cooling major loop (open loop)
///   step_tdc/<solver>/rtol=…        the 100 s closed-loop TDC step (20 Hz),
///   step_tdc_stiff/<solver>/rtol=…  … on data/params/stiff.toml
///   paper/no_plots                  run_paper_study without plots (`smasim paper --no-plots`)
///   streamed/step_tdc/t_end=…/every=…  `smasim run` of the closed-loop TDC
///                                   step (dopri5, rtol 1e-6) at 1e3 and 1e4 s,
///                                   rows streamed to a file, all or every
///                                   20th kept (issue 13 §5: time linear in
///                                   t_end); counters rows and file_bytes
///   fit/…                           the fits of issue 12 (bench_fits.cpp,
///                                   registered statically)
///
/// Every integrator of the registry (solver::integrator_labels) at rtol 1e-6
/// and 1e-8 (atol = rtol/100, validation::sweep_settings); the fixed-step
/// rk4 at h = 1e-3 s. The closed-loop benchmarks carry, as counters, the
/// accuracy against a tight IDA reference (bench_cases.h): max_dtheta_deg
/// and command_differences (quantized samples that differ), and the
/// solver's steps, so a faster run that became less accurate shows it.

#include <benchmark/benchmark.h>

#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "bench/bench_cases.h"
#include "models/wire_actuator.h"
#include "solver/hybrid_system.h"
#include "solver/ida_integrator.h"
#include "solver/integrator_registry.h"
#include "io/hdf5_file.h"
#include "simulation/scenario_run.h"
#include "validation/paper_study.h"

namespace {

using namespace smasim;

models::ActuatorDae heated_actuator(const models::WireActuator& plant) {
  models::ActuatorDae system = models::ActuatorDae::with_held_voltage(plant);
  system.hold_input({0.0, 6.0, 0.0});  // a heating voltage [V]
  return system;
}

void residual_jacobian(benchmark::State& state) {
  const models::PlantParameters p{};
  const models::WireActuator plant(p, models::KineticsVariant::modified);
  models::ActuatorDae system = heated_actuator(plant);
  const std::size_t n = system.size();
  std::vector<double> y(n), yp(n), r(n), jac(n * n);
  system.initial_state(0.0, y, yp);
  for (auto _ : state) {
    benchmark::DoNotOptimize(system.residual(0.0, y, yp, r));
    benchmark::DoNotOptimize(system.jacobian(0.0, 1e3, y, yp, jac));
    benchmark::ClobberMemory();
  }
}

void ida_step(benchmark::State& state) {
  const models::PlantParameters p{};
  const models::WireActuator plant(p, models::KineticsVariant::modified);
  models::ActuatorDae system = heated_actuator(plant);
  solver::HybridContext<models::ActuatorDae> context;
  const solver::DaeAdapter<models::ActuatorDae> view(system, context);
  solver::IdaIntegrator ida(view, {.relative_tolerance = 1e-8, .absolute_tolerances = {1e-10}});
  std::vector<double> y(system.size()), yp(system.size());
  const double t_end = 5.0;
  // A segment's start, untimed: IDA's first step comes from t_out (and an
  // advance to just past t = 0 is refused as too close to the start), so
  // every segment begins with an advance to 1 µs.
  long untimed_steps = 0, restarts = 0;
  auto start_segment = [&] {
    const long before = ida.statistics().steps;
    context.x = system.start(0.0, y, yp).state;
    ida.reinitialize(0.0, y, yp);
    ida.advance(1e-6, t_end);
    untimed_steps += ida.statistics().steps - before;
  };
  start_segment();
  for (auto _ : state) {
    // Just past where IDA's steps reached (not past the last return, which
    // lies inside IDA's last step and would only interpolate): advance
    // takes exactly one step, with its event search and output.
    const solver::StepResult step =
        ida.advance(std::nextafter(ida.t_reached(), std::numeric_limits<double>::infinity()), t_end);
    if (step.outcome != solver::StepOutcome::reached || ida.t() >= t_end) {
      state.PauseTiming();
      start_segment();
      ++restarts;
      state.ResumeTiming();
    }
  }
  // One step per iteration: steps_per_iteration = 1 shows it.
  state.counters["steps_per_iteration"] = benchmark::Counter(
      static_cast<double>(ida.statistics().steps - untimed_steps), benchmark::Counter::kAvgIterations);
  state.counters["restarts"] = static_cast<double>(restarts);
}

/// One run of a case per iteration; the accuracy counters from the first.
void run_case(benchmark::State& state, const validation::StudyCase& c,
              const simulation::ClosedLoopResult* reference) {
  simulation::ClosedLoopResult r;
  for (auto _ : state) {
    r = validation::run_case(c.scenario, c.variant);
    benchmark::DoNotOptimize(r.trajectory.theta.data());
  }
  const auto& s = r.trajectory.driver.statistics;
  state.counters["completed"] = r.trajectory.driver.completed ? 1.0 : 0.0;
  state.counters["steps"] = static_cast<double>(s.steps);
  state.counters["evaluations"] = static_cast<double>(s.residual_evaluations);
  state.counters["reinitializations"] = static_cast<double>(s.reinitializations);
  if (reference) {
    const validation::RunComparison cmp = validation::compare_runs(r, *reference, c.scenario.parameters);
    state.counters["max_dtheta_deg"] = cmp.max_angle_error_deg;
    state.counters["command_differences"] = cmp.command_differences;
  }
}

void paper_no_plots(benchmark::State& state) {
  const auto dir = std::filesystem::temp_directory_path() / ("smasim-bench-paper-" + std::to_string(::getpid()));
  for (auto _ : state) {
    std::ostringstream log;
    const int status = validation::run_paper_study({.output_directory = dir, .plots = false}, log);
    if (status != 0) state.SkipWithError("the paper study failed");
  }
  std::filesystem::remove_all(dir);
}

/// `smasim run`'s streamed write of `scenario` into a temporary file.
void streamed_run(benchmark::State& state, const simulation::Scenario& scenario) {
  const auto file = std::filesystem::temp_directory_path() / ("smasim-bench-stream-" + std::to_string(::getpid()) + ".h5");
  std::size_t rows = 0;
  for (auto _ : state) {
    io::Hdf5Writer writer = io::Hdf5Writer::create(file, simulation::file_header(scenario.text, scenario.solver));
    std::ostringstream log;
    const simulation::ScenarioRunResult r =
        simulation::stream_scenario(writer, scenario, scenario.variants.front(), "r", log);
    writer.finish();
    if (!r.completed) state.SkipWithError("the run failed");
    rows = r.rows;
  }
  state.counters["rows"] = static_cast<double>(rows);
  state.counters["file_bytes"] = static_cast<double>(std::filesystem::file_size(file));
  std::filesystem::remove(file);
}

std::string tolerance_name(const std::string& solver, double value) {
  std::ostringstream s;
  s << (solver == "rk4" ? "h=" : "rtol=") << value;
  return s.str();
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;

  benchmark::RegisterBenchmark("actuator/residual_jacobian", residual_jacobian);
  benchmark::RegisterBenchmark("ida/step", ida_step);

  // The cases and their references live until the benchmarks have run.
  struct Case {
    std::string name;
    validation::StudyCase study;
    std::unique_ptr<simulation::ClosedLoopResult> reference;  ///< closed loop only
  };
  std::vector<Case> cases;
  cases.push_back({"major_loop", bench::bench_case("major_loop", false), nullptr});
  for (const bool stiff : {false, true}) {
    Case c{stiff ? "step_tdc_stiff" : "step_tdc", bench::bench_case("step_tdc", stiff), nullptr};
    c.reference = std::make_unique<simulation::ClosedLoopResult>(bench::reference_run(c.study));
    cases.push_back(std::move(c));
  }
  // The study cases are copied into the lambdas; the references are shared.
  for (const Case& c : cases) {
    for (const std::string& solver : solver::integrator_labels()) {
      const std::vector<double> values = solver == "rk4" ? std::vector<double>{1e-3} : std::vector<double>{1e-6, 1e-8};
      for (const double value : values) {
        const validation::StudyCase study = bench::with_solver(c.study, solver, value);
        const simulation::ClosedLoopResult* reference = c.reference.get();
        benchmark::RegisterBenchmark((c.name + "/" + solver + "/" + tolerance_name(solver, value)).c_str(),
                                     [study, reference](benchmark::State& st) { run_case(st, study, reference); })
            ->Unit(benchmark::kMillisecond)
            ->MeasureProcessCPUTime()
            ->UseRealTime();
      }
    }
  }
  for (const double t_end : {1e3, 1e4}) {
    for (const std::size_t every : {std::size_t{1}, std::size_t{20}}) {
      simulation::Scenario s = bench::with_solver(bench::bench_case("step_tdc", false), "dopri5", 1e-6).scenario;
      s.t_end_s = t_end;
      s.output_every = every;
      std::ostringstream name;
      name << "streamed/step_tdc/t_end=" << t_end << "/every=" << every;
      benchmark::RegisterBenchmark(name.str().c_str(), [s](benchmark::State& st) { streamed_run(st, s); })
          ->Unit(benchmark::kMillisecond)
          ->MeasureProcessCPUTime()
          ->UseRealTime();
    }
  }
  benchmark::RegisterBenchmark("paper/no_plots", paper_no_plots)
      ->Unit(benchmark::kMillisecond)
      ->Iterations(1)
      ->UseRealTime();

  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
