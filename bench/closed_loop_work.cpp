/// closed_loop_work: the work and accuracy of the 100 s closed-loop TDC
/// step (data/scenarios/step_tdc.toml) per solver and tolerance, against a
/// tight IDA reference (bench_cases.h): max |Δθ|, quantized samples that
/// differ, the solver's counters and the wall time (median of repeats).
/// The measurement behind issue 13 §2 ("IDA within 3× of dopri5 at equal
/// accuracy"); not a Google Benchmark, because the question is accuracy
/// and work together.
///
///   closed_loop_work [--stiff] [--repeats N] [--scenario NAME] [--runs-only] SOLVER:RTOL ...
///   closed_loop_work ida:1e-8 dopri5:1e-8 cvode:1e-8
///
/// --runs-only skips the reference and the comparison and only runs each
/// point `repeats` times, printing the work and the CPU time per run: the
/// target for a profiler (perf record -g … closed_loop_work --runs-only
/// --repeats 50 ida:1e-8), whose samples are then the run's alone.

#include <cstdio>
#include <ctime>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

#include "bench/bench_cases.h"

int main(int argc, char** argv) {
  using namespace smasim;
  bool stiff = false;
  bool runs_only = false;
  int repeats = 5;
  std::string scenario = "step_tdc";
  std::vector<std::pair<std::string, double>> points;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--stiff") {
      stiff = true;
    } else if (a == "--repeats" && i + 1 < argc) {
      repeats = std::atoi(argv[++i]);
    } else if (a == "--runs-only") {
      runs_only = true;
    } else if (a == "--scenario" && i + 1 < argc) {
      scenario = argv[++i];
    } else if (const auto colon = a.find(':'); colon != std::string::npos) {
      points.emplace_back(a.substr(0, colon), std::stod(a.substr(colon + 1)));
    } else {
      std::fprintf(stderr, "usage: closed_loop_work [--stiff] [--repeats N] [--scenario NAME] [--runs-only] SOLVER:RTOL ...\n");
      return 2;
    }
  }
  const validation::StudyCase base = bench::bench_case(scenario, stiff);
  if (runs_only) {
    std::printf("%-10s %7s %8s %8s %8s %8s %8s %12s\n", "solver", "rtol", "steps", "rejects", "res", "jac", "reinit",
                "cpu_ms/run");
    for (const auto& [solver, rtol] : points) {
      const validation::StudyCase c = bench::with_solver(base, solver, rtol);
      simulation::ClosedLoopResult r;
      const std::clock_t cpu_start = std::clock();
      for (int k = 0; k < std::max(1, repeats); ++k) r = validation::run_case(c.scenario, c.variant);
      const double cpu_ms = 1e3 * static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC / std::max(1, repeats);
      const auto& s = r.trajectory.driver.statistics;
      std::printf("%-10s %7.0e %8ld %8ld %8ld %8ld %8ld %12.2f%s\n", solver.c_str(), rtol, s.steps, s.rejected_steps,
                  s.residual_evaluations, s.jacobian_evaluations, s.reinitializations, cpu_ms,
                  r.trajectory.driver.completed ? "" : "  FAILED");
    }
    return 0;
  }
  const simulation::ClosedLoopResult reference = bench::reference_run(base);
  if (!reference.trajectory.driver.completed) {
    std::fprintf(stderr, "the reference failed: %s\n", reference.trajectory.driver.message.c_str());
    return 1;
  }
  std::printf("%s%s, reference ida rtol 1e-12: %zu samples\n", scenario.c_str(), stiff ? " (stiff plant)" : "",
              reference.t_sample.size());
  std::printf("%-10s %7s %11s %6s %8s %8s %8s %8s %8s %8s %10s %9s\n", "solver", "rtol", "max|dth|deg", "cmdDif",
              "steps", "rejects", "res", "jac", "newton", "reinit", "wall_ms", "1st_dif_s");
  for (const auto& [solver, rtol] : points) {
    const validation::SweepPoint p =
        validation::measure_point(base, reference, solver, rtol, repeats, /*repeat_budget_s=*/60.0);
    const auto& s = p.statistics;
    std::printf("%-10s %7.0e %11.3e %6d %8ld %8ld %8ld %8ld %8ld %8ld %10.2f %9.2f%s\n", solver.c_str(), rtol,
                p.comparison.max_angle_error_deg, p.comparison.command_differences, s.steps, s.rejected_steps,
                s.residual_evaluations, s.jacobian_evaluations, s.nonlinear_iterations, s.reinitializations,
                1e3 * p.wall_time_s, p.comparison.first_command_difference_s, p.comparison.completed ? "" : "  FAILED");
  }
  return 0;
}
