// The studies of validation/ for the Python package: the file-writing ones
// (hysteresis, paper, solvers) run exactly as their commands do and return
// their status and log (smasim/__init__.py reads the file they wrote); the
// regression ones (compare, fit) return their results in memory. All run
// with the GIL released.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <filesystem>
#include <sstream>

#include "io/measured_data.h"
#include "models/kinetics.h"
#include "records.h"
#include "validation/hysteresis_study.h"
#include "validation/paper_study.h"
#include "validation/regression.h"
#include "validation/solver_study.h"

namespace py = pybind11;
namespace fs = std::filesystem;

namespace smasim::python {

namespace {

validation::RegressionOptions regression_options(const std::string& kinetics, const std::string& stress) {
  validation::RegressionOptions o;
  o.variant = models::kinetics_from_string(kinetics);
  if (stress != "nominal" && stress != "measured")
    throw py::value_error("stress must be \"nominal\" or \"measured\", got \"" + stress + "\"");
  o.stress = stress == "measured" ? validation::StressInput::measured : validation::StressInput::nominal;
  return o;
}

Run comparison_run(const validation::TestComparison& c) {
  Run r;
  r.record = validation::to_record(c, "tests/" + c.name);
  r.completed = c.simulation.completed();
  r.message = c.simulation.driver.message;
  r.warnings = c.simulation.driver.warnings;
  return r;
}

std::vector<Run> compare(const std::vector<fs::path>& data, const models::PlantParameters& p,
                         const std::string& kinetics, const std::string& stress) {
  const validation::RegressionOptions options = regression_options(kinetics, stress);
  py::gil_scoped_release release;
  const std::vector<io::MeasuredTest> tests = io::load_measured_data(data);
  std::vector<Run> out;
  for (const io::MeasuredTest& t : tests) out.push_back(comparison_run(validation::compare_test(t, p, options)));
  return out;
}

py::dict fit(const std::vector<fs::path>& data, const fs::path& specification, const models::PlantParameters& start) {
  validation::FitResult r;
  std::ostringstream log;
  {
    py::gil_scoped_release release;
    const validation::FitSpecification spec = validation::load_fit_specification(specification, start);
    const std::vector<io::MeasuredTest> tests = io::load_measured_data(data);
    r = validation::fit_isobaric(tests, spec, start, &log);
    validation::print_fit(log, r);
  }
  py::list values;
  for (const validation::FittedValue& v : r.values)
    values.append(py::make_tuple(v.name, v.units, v.initial, v.value, v.standard_error, v.at_bound));
  std::vector<Run> tests;
  for (const validation::TestComparison& c : r.comparisons) tests.push_back(comparison_run(c));
  py::dict d;
  d["parameters"] = r.parameters;
  d["values"] = values;
  d["correlation"] = r.correlation;
  d["cost_history"] = r.cost_history;
  d["initial_cost"] = r.initial_cost;
  d["final_cost"] = r.final_cost;
  d["sigma2"] = r.sigma2;
  d["residual_count"] = r.residual_count;
  d["iterations"] = r.iterations;
  d["converged"] = r.converged;
  d["termination"] = r.termination;
  d["covariance_message"] = r.covariance_message;
  d["wall_time"] = r.wall_time_s;
  d["from_data"] = r.from_data;
  d["tests"] = tests;
  d["log"] = log.str();
  return d;
}

template <class F>
py::tuple run_study(F&& study) {
  std::ostringstream log;
  int status;
  {
    py::gil_scoped_release release;
    status = study(log);
  }
  return py::make_tuple(status, log.str());
}

}  // namespace

void bind_studies(py::module_& m) {
  m.def("_hysteresis_study", [](const fs::path& dir, bool plots) {
    return run_study([&](std::ostream& log) {
      return validation::run_hysteresis_study({.output_directory = dir, .plots = plots}, log);
    });
  });
  m.def("_paper_study", [](const fs::path& dir, bool plots) {
    return run_study([&](std::ostream& log) {
      return validation::run_paper_study({.output_directory = dir, .plots = plots}, log);
    });
  });
  m.def("_solver_study", [](const fs::path& dir, bool plots, bool problems, int repeats,
                            const std::vector<std::string>& cases) {
    if (repeats < 1) throw py::value_error("repeats must be at least 1, got " + std::to_string(repeats));
    const validation::SolverStudyOptions o{.output_directory = dir, .plots = plots, .problems = problems,
                                           .repeats = repeats, .cases = cases};
    return run_study([&](std::ostream& log) {
      return problems ? validation::run_problem_study(o, log) : validation::run_solver_study(o, log);
    });
  });
  m.def("_solver_study_cases", [] {
    std::vector<std::string> v;
    for (const auto& c : validation::solver_study_cases()) v.push_back(c.label);
    return v;
  });
  m.def("_compare", &compare);
  m.def("_fit", &fit);
  m.def("_synthetic_parameters", &validation::synthetic_isobaric_parameters);
}

}  // namespace smasim::python
