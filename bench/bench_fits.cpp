/// The fit benchmarks of issue 12 §3 (bench/README.md), registered into
/// bench_smasim statically:
///
///   fit/flexinol_joint        the joint fit of the three Flexinol isobaric
///                             tests (data/measured/flexinol_isobaric.toml,
///                             data/fit/default.toml from data/params/default.toml,
///                             as README's `smasim fit` runs it); target ≤ 2 s
///   fit/isobaric_15000_rows   three hot-start isobaric tests of 5001 rows each
///                             (write_synthetic_hot_start_dataset with 1250 rows
///                             per leg, written into a temporary folder at set-up),
///                             data/fit/from_data.toml; target ≤ 5 s
///   fit/actuator_linear_pwm   the actuator fit of the three PWM tests
///                             (data/measured/actuator_linear_pwm/dataset.toml,
///                             data/fit/linear_pwm.toml from data/params/linear_pwm.toml);
///                             target ≤ 60 s; one iteration, one repetition
///
/// The result is read after the loop (the counters), so it needs no
/// benchmark::DoNotOptimize, which in libbenchmark 1.7.1 corrupts a double
/// it is handed (measured: final_cost read back as 0).
///
/// Each iteration is the whole fit as the library call (fit_isobaric,
/// fit_actuator) runs it: loading the data is set-up, the final comparison
/// at the optimum is timed (it is part of every `smasim fit`). Counters:
/// wall_s (the fit's own wall time), final_cost, initial_cost, iterations
/// and converged, so a faster fit that ends elsewhere shows it. The
/// measured datasets live in ../shared/data (or $SMASIM_SHARED_DATA): without
/// them the benchmark reports an error instead of a time.

#include <benchmark/benchmark.h>

#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "io/actuator_dataset.h"
#include "io/measured_data.h"
#include "simulation/parameter_file.h"
#include "validation/regression_actuator_fit.h"
#include "validation/regression_fit.h"
#include "validation/regression_synthetic.h"

namespace {

namespace fs = std::filesystem;
using namespace smasim;

const fs::path kSource = SMASIM_SOURCE_DIR;

void set_counters(benchmark::State& state, const validation::FitResult& r) {
  state.counters["wall_s"] = r.wall_time_s;
  state.counters["final_cost"] = r.final_cost;
  state.counters["initial_cost"] = r.initial_cost;
  state.counters["iterations"] = r.iterations;
  state.counters["converged"] = r.converged ? 1.0 : 0.0;
}

/// One isobaric fit per iteration of `tests` with `fit_file` from `params_file`.
void isobaric_fit(benchmark::State& state, const std::vector<io::MeasuredTest>& tests, const fs::path& fit_file,
                  const fs::path& params_file) {
  const models::PlantParameters start = simulation::load_parameters(params_file);
  const validation::FitSpecification spec = validation::load_fit_specification(fit_file, start);
  validation::FitResult r;
  for (auto _ : state) {
    r = validation::fit_isobaric(tests, spec, start);
  }
  if (!r.converged) state.SkipWithError(("the fit did not converge: " + r.termination).c_str());
  set_counters(state, r);
}

void flexinol_joint(benchmark::State& state) {
  std::vector<io::MeasuredTest> tests;
  try {
    tests = io::load_measured_data(kSource / "data/measured/flexinol_isobaric.toml");
  } catch (const std::exception& e) {
    state.SkipWithError((std::string("the Flexinol data (../shared/data/flexinol-isobaric): ") + e.what()).c_str());
    return;
  }
  isobaric_fit(state, tests, kSource / "data/fit/default.toml", kSource / "data/params/default.toml");
}

/// The three 5001-row hot-start tests, written (IDA, a few seconds) and
/// read back once per process.
const std::vector<io::MeasuredTest>& large_hot_start_tests() {
  static const std::vector<io::MeasuredTest> tests = [] {
    const fs::path dir = fs::temp_directory_path() / ("smasim-bench-fit-" + std::to_string(::getpid()));
    constexpr std::size_t kLegRows = 1250;  // 4 legs + 1 = 5001 rows per test, 15,003 in all
    (void)validation::write_synthetic_hot_start_dataset(dir, validation::kSyntheticSeed, kLegRows);
    std::vector<io::MeasuredTest> t = io::load_measured_data(dir / "dataset.toml");
    fs::remove_all(dir);
    return t;
  }();
  return tests;
}

void isobaric_15000_rows(benchmark::State& state) {
  const std::vector<io::MeasuredTest>& tests = large_hot_start_tests();
  std::size_t rows = 0;
  for (const io::MeasuredTest& t : tests) rows += t.rows();
  state.counters["rows"] = static_cast<double>(rows);
  isobaric_fit(state, tests, kSource / "data/fit/from_data.toml", kSource / "data/params/default.toml");
}

void actuator_linear_pwm(benchmark::State& state) {
  io::ActuatorDataset data;
  try {
    data = io::load_actuator_dataset(kSource / "data/measured/actuator_linear_pwm/dataset.toml",
                                     io::actuator_dataset_options_from_environment());
  } catch (const std::exception& e) {
    state.SkipWithError((std::string("the PWM data (../shared/data/actuator-linear-pwm): ") + e.what()).c_str());
    return;
  }
  const models::PlantParameters start = simulation::load_parameters(kSource / "data/params/linear_pwm.toml");
  const validation::FitSpecification spec =
      validation::load_fit_specification(kSource / "data/fit/linear_pwm.toml", start);
  validation::ActuatorFitResult r;
  for (auto _ : state) {
    r = validation::fit_actuator(data, spec, start);
  }
  if (!r.fit.converged) state.SkipWithError(("the fit did not converge: " + r.fit.termination).c_str());
  set_counters(state, r.fit);
}

BENCHMARK(flexinol_joint)->Name("fit/flexinol_joint")->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();
BENCHMARK(isobaric_15000_rows)
    ->Name("fit/isobaric_15000_rows")
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();
// A minute per run: one repetition whatever --benchmark_repetitions says.
BENCHMARK(actuator_linear_pwm)
    ->Name("fit/actuator_linear_pwm")
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->Repetitions(1)
    ->UseRealTime();

}  // namespace
