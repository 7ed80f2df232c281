/// Regression on actuator tests, stage fit (regression_actuator_fit.h).

#include "validation/regression_actuator_fit.h"

#include <chrono>
#include <cmath>
#include <iomanip>

#include "io/hdf5_file.h"
#include "io/output_file.h"
#include "simulation/parallel_for.h"
#include "simulation/parameter_file.h"
#include "simulation/simulation.h"
#include "validation/regression_fit_core.h"
#include "validation/regression_import.h"
#include "validation/regression_support.h"

namespace smasim::validation {

namespace fs = std::filesystem;
using namespace detail;

namespace {

/// The residuals of one actuator test: y_model(x) + c − y_data at every
/// sample; central differences in x through IDA, exact in c.
class ActuatorResidual final : public ceres::CostFunction {
 public:
  ActuatorResidual(const io::ActuatorTest& test, const Layout& layout, const FitSpecification& spec,
                   const ActuatorOptions& options, double fixed_offset, int threads)
      : test_(test), layout_(layout), spec_(spec), options_(options), fixed_offset_(fixed_offset),
        threads_(threads) {
    set_num_residuals(static_cast<int>(test.output_on_time_base.size()));
    mutable_parameter_block_sizes()->push_back(static_cast<int>(layout.size()));
    if (spec.fit_offsets) mutable_parameter_block_sizes()->push_back(1);
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const double* x = parameters[0];
    const double c = spec_.fit_offsets ? parameters[1][0] : fixed_offset_;
    const std::vector<double>& data = test_.output_on_time_base;
    const std::size_t n = data.size();
    std::vector<double> model;
    if (!output(x, model)) return false;
    for (std::size_t i = 0; i < n; ++i) residuals[i] = model[i] + c - data[i];
    if (!jacobians) return true;
    if (jacobians[0] &&
        !central_difference_jacobian(
            layout_, x, model, [this](const double* xp, std::vector<double>& out) { return output(xp, out); },
            threads_, jacobians[0]))
      return false;
    if (spec_.fit_offsets && jacobians[1])
      for (std::size_t i = 0; i < n; ++i) jacobians[1][i] = 1.0;
    return true;
  }

  /// The model output at x; false when x is infeasible or the run failed.
  bool output(const double* x, std::vector<double>& out) const {
    if (!layout_.feasible(x)) return false;
    const ActuatorSimulation s = simulate_actuator_test(test_, layout_.parameters(x), options_);
    if (!s.completed()) return false;
    out = s.output_model;
    return std::all_of(out.begin(), out.end(), [](double v) { return std::isfinite(v); });
  }

 private:
  const io::ActuatorTest& test_;
  const Layout& layout_;
  const FitSpecification& spec_;
  ActuatorOptions options_;
  double fixed_offset_;
  int threads_;
};

/// io::InputError unless the specification's layout and start are feasible
/// and the tests suit the load (nothing simulated yet).
void check_actuator_fit_start(const io::ActuatorDataset& data, const FitSpecification& spec,
                              const models::PlantParameters& start) {
  require_actuator_tests(data, start);
  if (spec.start_from_data)
    throw io::InputError(io::input_problem(spec.source, "start.from_data",
                                           "estimates the initial values from isobaric tests' "
                                           "tangent temperatures; an actuator fit starts from the "
                                           "parameter file and the `initial` entries (set it false)"));
  std::vector<std::string> problems;
  // T_amb acts on a run only as its start temperature, which is also its
  // ambient (regression_actuator.h, "The start"). A test whose start
  // temperature is given (start.temperature_c, or its first measured
  // temperature) runs at that ambient whatever T_amb is: when every test
  // does, T_amb changes no residual, its Jacobian column is zero and the
  // fit could only return it where it started with a NaN standard error.
  const bool fits_ambient = std::any_of(spec.parameters.begin(), spec.parameters.end(),
                                        [](const FitParameter& f) { return f.name == "T_amb"; });
  if (fits_ambient && !data.tests.empty() &&
      std::none_of(data.tests.begin(), data.tests.end(), [&](const io::ActuatorTest& t) {
        return actuator_start(t, start).temperature_source == kStartFromAmbient;
      }))
    problems.push_back(io::input_problem(
        spec.source, "parameters.T_amb",
        "has no effect on these tests: every test's start temperature, which is also its run's ambient, is "
        "given (" + data.description.source + ": start.temperature_c, or the test's first measured "
        "temperature), so T_amb cannot be identified; remove it from [parameters] (or drop the start "
        "temperature of the tests that should start at T_amb)"));
  // A measured power drives the plant whatever the wire's resistance is
  // (regression_actuator.cpp, the power input: d V_s²/R_e = P for any R_e),
  // so on tests that are all power-driven r_e moves no residual either.
  const bool fits_resistance = std::any_of(spec.parameters.begin(), spec.parameters.end(),
                                           [](const FitParameter& f) { return f.name == "r_e"; });
  if (fits_resistance && !data.tests.empty() &&
      std::all_of(data.tests.begin(), data.tests.end(), [](const io::ActuatorTest& t) {
        return t.source.input.quantity == io::ActuatorQuantity::power;
      }))
    problems.push_back(io::input_problem(
        spec.source, "parameters.r_e",
        "has no effect on these tests: every test is driven by its measured power (" +
            data.description.source +
            "), which heats the wire whatever its resistance is, so r_e cannot be identified; remove it "
            "from [parameters] (or fit it on tests driven by voltage, current or PWM)"));
  const Layout layout(spec, start, problems);
  if (!problems.empty()) throw io::InputError(io::join(problems));
  const std::vector<double> x = layout.initial();
  if (!layout.feasible(x.data())) {
    std::string why;
    for (const models::ParameterViolation& v : models::validate(layout.parameters(x.data())))
      why += "; " + v.key + ": " + v.message;
    throw io::InputError(io::input_problem(spec.source, "parameters",
                                           "the initial values are not a feasible start (bounds, "
                                           "min_band_width, C > Theta + margin)" + why));
  }
}

}  // namespace

ActuatorOptions actuator_options(const FitSpecification& spec) {
  ActuatorOptions o;
  o.variant = spec.regression.variant;
  o.solver = spec.regression.solver;
  o.input_tolerance = spec.input_tolerance;
  return o;
}

ActuatorFitResult fit_actuator(const io::ActuatorDataset& data, const FitSpecification& spec,
                               const models::PlantParameters& start, std::ostream* progress) {
  const auto t0 = std::chrono::steady_clock::now();
  check_actuator_fit_start(data, spec, start);
  std::vector<std::string> problems;
  const Layout layout(spec, start, problems);
  ActuatorFitResult result;
  result.options = actuator_options(spec);
  const int threads = spec.threads > 0 ? spec.threads
                                       : static_cast<int>(simulation::hardware_threads());
  std::vector<FitBlock> blocks;
  std::vector<double> rest;
  for (const io::ActuatorTest& t : data.tests) {
    rest.push_back(rest_offset(t));
    blocks.push_back({t.name, new ActuatorResidual(t, layout, spec, result.options, rest.back(), threads),
                      std::clamp(rest.back(), spec.offset_lower, spec.offset_upper), t.output_on_time_base.size()});
  }
  std::vector<double> x, offsets;
  result.fit = solve_fit(spec, layout, std::move(blocks), data.tests.empty() ? "m" : io::si_unit(data.tests.front().source.output.quantity),
                         "full plant (IDA) driven by the measured inputs, central-difference Jacobian on " +
                             std::to_string(threads) + " threads",
                         true, progress, x, offsets);
  for (std::size_t k = 0; k < data.tests.size(); ++k)
    result.comparisons.push_back(compare_actuator_test(
        data.tests[k], result.fit.parameters, result.options, spec.fit_offsets ? offsets[k] : rest[k],
        spec.fit_offsets ? std::string("fitted jointly with the parameters")
                         : "the rest offset (mean measured output before the input first rises), fixed"));
  result.fit.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

void print_actuator_fit(std::ostream& log, const ActuatorFitResult& a) {
  const FitResult& r = a.fit;
  log << "fit: " << r.termination << "\n"
      << "  " << r.iterations << " iterations (" << r.successful_steps << " successful), cost "
      << general(r.initial_cost) << " -> " << general(r.final_cost) << ", N = " << r.residual_count
      << " residuals, p = " << r.parameter_count << ", residual sd sqrt(2 cost/(N-p)) = "
      << general(std::sqrt(r.sigma2), 4) << "\n"
      << "  wall time: solve " << fixed(r.solve_time_s, 2) << " s, covariance "
      << fixed(r.covariance_time_s, 2) << " s, total " << fixed(r.wall_time_s, 2) << " s\n";
  if (!r.covariance_message.empty()) log << "  " << r.covariance_message << "\n";
  log << "  parameter                    initial          fitted      std. error   units\n";
  for (const FittedValue& v : r.values)
    log << "  " << std::left << std::setw(26) << v.name << std::right << std::setw(14)
        << general(v.initial, 6) << "  " << std::setw(14) << general(v.value, 7) << "  "
        << std::setw(12) << general(v.standard_error, 3) << "   " << v.units
        << (v.at_bound ? "   (at a bound)" : "") << "\n";
  log << "  at the optimum:\n";
  print_actuator_table(log, a.comparisons);
}

int run_fit_actuator(const fs::path& dataset, const fs::path& fit_spec, const fs::path& params,
                     const fs::path& out, const fs::path& params_out, bool plots, std::ostream& log) {
  const StartParameters start_file = read_start_parameters(params);
  const models::PlantParameters& start = start_file.values;
  const FitSpecification spec = load_fit_specification(fit_spec, start);
  const io::ActuatorDataset data =
      io::load_actuator_dataset(dataset, io::actuator_dataset_options_from_environment());
  check_actuator_fit_start(data, spec, start);  // bad input refused before any output exists
  RegressionOptions ro = spec.regression;
  io::FileHeader header = regression_header(
      "fit",
      "# ---- parameters " + (params.empty() ? std::string("(embedded defaults, MODEL.md 5)") : params.string()) +
          "\n" + start_file.text + "\n# ---- fit specification " + fit_spec.string() + "\n" + spec.text +
          "\n# ---- actuator dataset " + dataset.string() + "\n" + data.description.text,
      ro);
  header.attributes["dataset_kind"] = "actuator";
  header.attributes["input_tolerance"] = general(spec.input_tolerance, 6);
  header.inputs = actuator_regression_inputs(data, start_file, fit_spec, spec.text);
  io::Hdf5Writer writer = io::Hdf5Writer::create(out, header);

  log << "fit: " << data.tests.size() << " actuator tests of " << dataset.string() << ", start "
      << (params.empty() ? std::string("(embedded defaults)") : params.string()) << ", specification "
      << fit_spec.string() << "\n";
  const ActuatorFitResult r = fit_actuator(data, spec, start, &log);
  print_actuator_fit(log, r);

  std::string names;
  for (const ActuatorComparison& c : r.comparisons) names += (names.empty() ? "" : ", ") + c.name;
  const std::string description = "fitted by smasim fit (" + simulation::version_string() + ") to " + names +
                                  " of " + dataset.string() + " with " + fit_spec.string() + "; final cost " +
                                  general(r.fit.final_cost) + ", " +
                                  r.fit.termination.substr(0, r.fit.termination.find(':'));
  const std::string text = simulation::to_toml(r.fit.parameters, "fit", description);
  try {
    (void)simulation::parse_parameters(text, params_out.string());
  } catch (const io::InputError& e) {
    throw std::logic_error(std::string("fit: the fitted parameter file does not read back: ") + e.what());
  }
  io::RunRecord fit = fit_record(r.fit, spec, text, "actuator (IDA)",
                                 "central differences through IDA, h = " + general(spec.relative_step) +
                                     " * max(|x|, scale) in the scaled unknowns, one-sided at a bound; exact "
                                     "for the offsets");
  int status = r.fit.converged ? 0 : 1;
  for (const ActuatorComparison& c : r.comparisons) {
    if (!c.simulation.completed()) status = 1;
    writer.write_run(to_record(c, "tests/" + c.name));
  }
  writer.write_run(fit);
  writer.finish();
  if (r.fit.converged) {
    io::write_text_file(params_out, text);
    log << "wrote " << out.string() << (status ? " (marked failed)" : "") << " and " << params_out.string() << "\n";
  } else {
    log << "wrote " << out.string() << " (marked failed); " << params_out.string()
        << " NOT written: the fit did not converge (its values are in " << out.string()
        << ", /fit attribute parameters_out)\n";
  }
  if (plots) detail::plot(out, log);  // validation/plots/regression.py, the actuator figures
  return status;
}

}  // namespace smasim::validation
