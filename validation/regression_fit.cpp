/// Regression, stage fit (regression_fit.h; the method in its comments).

#include "simulation/parallel_for.h"
#include "validation/regression_fit.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include "io/hdf5_file.h"
#include "io/output_file.h"
#include "simulation/parameter_file.h"
#include "io/toml_support.h"
#include "io/toml_table_reader.h"
#include "models/kinetics.h"
#include "simulation/provenance.h"
#include "simulation/simulation.h"
#include "validation/isobaric_fast.h"
#include "validation/regression_fit_core.h"
#include "validation/regression_import.h"
#include "validation/regression_support.h"

namespace smasim::validation {

namespace fs = std::filesystem;
using io::Quantity;
using namespace detail;

// ================================================================= fit ===

namespace {

/// The residuals of one test: ε_model(x) + c − ε_data at every row, with
/// central-difference derivatives in x and exact ones in c.
class TestResidual final : public ceres::CostFunction {
 public:
  TestResidual(const io::MeasuredTest& test, const Layout& layout, const FitSpecification& spec,
               int threads)
      : test_(test), layout_(layout), spec_(spec), data_(test.column(Quantity::strain)), threads_(threads) {
    set_num_residuals(static_cast<int>(test.rows()));
    // ∂(material constant k)/∂(unknown j) for the closed-form Jacobian:
    // Layout::jacobian() is in the specification's parameter order, the
    // path's derivatives in MaterialConstant order.
    const std::size_t m = layout.size();
    const std::vector<double> a = layout.jacobian();
    chain_.assign(models::kMaterialConstantCount * m, 0.0);
    for (std::size_t q = 0; q < spec.parameters.size(); ++q)
      for (std::size_t k = 0; k < models::kMaterialConstantCount; ++k)
        if (models::material_constant_names[k] == spec.parameters[q].name)
          for (std::size_t j = 0; j < m; ++j) chain_[k * m + j] = a[q * m + j];
    mutable_parameter_block_sizes()->push_back(static_cast<int>(layout.size()));
    if (spec.fit_offsets) mutable_parameter_block_sizes()->push_back(1);
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const double* x = parameters[0];
    const double c = spec_.fit_offsets ? parameters[1][0] : 0.0;
    const std::size_t n = test_.rows(), m = layout_.size();
    if (closed_form() && jacobians && jacobians[0]) {
      // Exact Jacobian: forward-mode differentiation through the closed-form
      // path, chained with the map from Ceres' unknowns to the constants,
      // written straight into Ceres' arrays (no 2m simulations).
      if (!layout_.feasible(x)) return false;
      try {
        isobaric_strain_and_jacobian(test_, layout_.parameters(x), spec_.regression, chain_, m,
                                     std::span<double>(residuals, n), std::span<double>(jacobians[0], n * m));
      } catch (const std::exception&) {
        return false;
      }
      for (std::size_t i = 0; i < n; ++i) residuals[i] += c - data_[i];
      if (!std::all_of(residuals, residuals + n, [](double v) { return std::isfinite(v); })) return false;
      if (spec_.fit_offsets && jacobians[1])
        for (std::size_t i = 0; i < n; ++i) jacobians[1][i] = 1.0;
      return true;
    }
    std::vector<double> model;
    if (!strain(x, model)) return false;
    for (std::size_t i = 0; i < n; ++i) residuals[i] = model[i] + c - data_[i];
    if (!jacobians) return true;
    if (jacobians[0] &&
        !central_difference_jacobian(
            layout_, x, model, [this](const double* xp, std::vector<double>& out) { return strain(xp, out); },
            threads_, jacobians[0]))
      return false;
    if (spec_.fit_offsets && jacobians[1])
      for (std::size_t i = 0; i < n; ++i) jacobians[1][i] = 1.0;
    return true;
  }

  /// The model strain at x; false when x is infeasible or the run failed.
  bool strain(const double* x, std::vector<double>& out) const {
    if (!layout_.feasible(x)) return false;
    const IsobaricSimulation s = closed_form() ? simulate_isobaric_fast(test_, layout_.parameters(x), spec_.regression)
                                               : simulate_isobaric(test_, layout_.parameters(x), spec_.regression);
    if (!s.completed()) return false;
    out = s.strain_model;
    return std::all_of(out.begin(), out.end(), [](double v) { return std::isfinite(v); });
  }

 private:
  const io::MeasuredTest& test_;
  const Layout& layout_;
  const FitSpecification& spec_;
  const std::vector<double>& data_;
  int threads_;
  std::vector<double> chain_;  ///< kMaterialConstantCount × m, row-major
  bool closed_form() const { return spec_.regression.fit_path == FitModelPath::closed_form; }
};

}  // namespace

FitSpecification parse_fit_specification(const std::string& text, const std::string& source_name,
                                         const models::PlantParameters& start) {
  const io::TomlValue root = io::parse_toml(text, source_name);
  std::vector<std::string> problems;
  io::TableReader top(root, "", source_name, problems);
  top.reject_unknown({"description", "parameters", "offsets", "start", "simulation", "solver", "constraints"});
  FitSpecification spec;
  spec.source = source_name;
  spec.text = text;
  spec.description = top.text("description", false).value_or("");
  const auto& table = root.as_table();
  auto sub = [&](const std::string& key) -> const io::TomlValue* {
    const auto it = table.find(key);
    if (it == table.end()) return nullptr;
    if (!it->second.is_table()) {
      problems.push_back(io::input_problem(source_name, key, "must be a table, got " + io::describe(it->second)));
      return nullptr;
    }
    return &it->second;
  };

  if (const io::TomlValue* c = sub("constraints")) {
    io::TableReader r(*c, "constraints", source_name, problems);
    r.reject_unknown({"min_band_width", "min_stress_influence_margin"});
    spec.min_band_width_c = r.number("min_band_width", "degC", 0.0, 100.0, false, true).value_or(spec.min_band_width_c);
    spec.min_stress_influence_margin =
        r.number("min_stress_influence_margin", "MPa/degC", 0.0, 100.0, false, true).value_or(spec.min_stress_influence_margin);
  }
  if (const io::TomlValue* s = sub("simulation")) {
    io::TableReader r(*s, "simulation", source_name, problems);
    r.reject_unknown({"stress", "kinetics", "variant", "rtol", "atol", "path", "input_tolerance"});
    spec.input_tolerance = r.number("input_tolerance", "1", 0.0, 1.0, false).value_or(spec.input_tolerance);
    if (const auto v = r.choice("path", {"closed_form", "ida"}, false))
      spec.regression.fit_path = *v == "ida" ? FitModelPath::ida : FitModelPath::closed_form;
    spec.regression.solver.relative_tolerance =
        r.number("rtol", "1", 0.0, 1e-2, false, true).value_or(spec.regression.solver.relative_tolerance);
    spec.regression.solver.absolute_tolerance =
        r.number("atol", "1", 0.0, 1e-2, false, true).value_or(spec.regression.solver.absolute_tolerance);
    if (const auto v = r.choice("stress", {"nominal", "measured"}, false))
      spec.regression.stress = *v == "measured" ? StressInput::measured : StressInput::nominal;
    // `kinetics` names the law (models/kinetics.h); `variant` is its older
    // spelling, still read so that existing descriptions keep working.
    if (r.has("kinetics") && r.has("variant"))
      r.problem("variant", "is the older spelling of `kinetics`: give one of them, not both");
    else if (const auto v = r.choice(r.has("variant") ? "variant" : "kinetics", models::kinetics_names, false))
      spec.regression.variant = models::kinetics_from_string(*v);
    if (spec.regression.variant == models::KineticsVariant::brinson &&
        spec.regression.fit_path == FitModelPath::closed_form)
      r.problem("path", std::string(models::kIsobaricPathRefusesBrinson));
  }
  if (const io::TomlValue* s = sub("solver")) {
    io::TableReader r(*s, "solver", source_name, problems);
    r.reject_unknown({"max_iterations", "function_tolerance", "gradient_tolerance",
                      "parameter_tolerance", "relative_step", "threads"});
    spec.max_iterations = static_cast<int>(r.integer("max_iterations", 1, 100000, false).value_or(spec.max_iterations));
    spec.function_tolerance = r.number("function_tolerance", "1", 0.0, 1.0, false).value_or(spec.function_tolerance);
    spec.gradient_tolerance = r.number("gradient_tolerance", "1", 0.0, 1.0, false).value_or(spec.gradient_tolerance);
    spec.parameter_tolerance = r.number("parameter_tolerance", "1", 0.0, 1.0, false).value_or(spec.parameter_tolerance);
    spec.relative_step = r.number("relative_step", "1", 1e-10, 0.1, false).value_or(spec.relative_step);
    spec.threads = static_cast<int>(r.integer("threads", 0, 256, false).value_or(spec.threads));
  }
  if (const io::TomlValue* st = sub("start")) {
    io::TableReader r(*st, "start", source_name, problems);
    r.reject_unknown({"from_data"});
    const auto it = st->as_table().find("from_data");
    if (it != st->as_table().end()) {
      if (it->second.is_boolean())
        spec.start_from_data = it->second.as_boolean();
      else
        r.problem("from_data", "must be true or false, got " + io::describe(it->second));
    }
  }
  if (const io::TomlValue* o = sub("offsets")) {
    io::TableReader r(*o, "offsets", source_name, problems);
    r.reject_unknown({"fit", "lower", "upper"});
    const auto it = o->as_table().find("fit");
    if (it != o->as_table().end()) {
      if (it->second.is_boolean())
        spec.fit_offsets = it->second.as_boolean();
      else
        r.problem("fit", "must be true or false, got " + io::describe(it->second));
    }
    spec.offset_lower = r.number("lower", "1", -10.0, 10.0, false).value_or(spec.offset_lower);
    spec.offset_upper = r.number("upper", "1", -10.0, 10.0, false).value_or(spec.offset_upper);
    if (!(spec.offset_lower < spec.offset_upper))
      r.problem("lower", "must be below offsets.upper, got " + io::format_float(spec.offset_lower) +
                             " >= " + io::format_float(spec.offset_upper));
  }
  const io::TomlValue* params = sub("parameters");
  if (!params) {
    if (table.find("parameters") == table.end())
      problems.push_back(io::input_problem(source_name, "parameters",
                                           "is required: a table naming the parameters to fit"));
  } else {
    const std::string allowed = parameter_names();
    for (const auto& [key, value] : params->as_table()) {
      const ParameterInfo* info = find_parameter(key);
      const std::string where = "parameters." + key;
      if (!info) {
        problems.push_back(io::input_problem(source_name, where, "unknown parameter; allowed: " + allowed));
        continue;
      }
      if (info->load && *info->load != start.load.kind) {
        problems.push_back(io::input_problem(
            source_name, where,
            "is a parameter of the " + std::string(models::to_string(*info->load)) +
                " load, and the parameter file's load is " + models::to_string(start.load.kind) +
                " (linear: stiffness, preload, damping; rotary: K, sigma_0, rho)"));
        continue;
      }
      // Brinson's moduli are E_A and E_M ([material.brinson]); E is not used.
      if (key == "E" && spec.regression.variant == models::KineticsVariant::brinson) {
        problems.push_back(io::input_problem(source_name, where,
                                             "has no effect under simulation.kinetics = \"brinson\" (its moduli "
                                             "are [material.brinson] E_A and E_M): fit E with another kinetics"));
        continue;
      }
      if (!value.is_table()) {
        problems.push_back(io::input_problem(source_name, where,
                                             "must be a table { initial, lower, upper } (each optional), got " +
                                                 io::describe(value)));
        continue;
      }
      io::TableReader r(value, where, source_name, problems);
      r.reject_unknown({"initial", "lower", "upper"});
      FitParameter f;
      f.name = key;
      const double big = 1e9;
      const auto given = r.number("initial", info->units, -big, big, false);
      f.initial_given = given.has_value();
      f.initial = given.value_or(info->get(start));
      f.lower = r.number("lower", info->units, -big, big, false).value_or(info->default_lower);
      f.upper = r.number("upper", info->units, -big, big, false).value_or(info->default_upper);
      if (!(f.lower < f.upper)) {
        r.problem("lower", "must be below " + where + ".upper, got " + io::format_float(f.lower) +
                               " >= " + io::format_float(f.upper));
        continue;
      }
      if (f.initial < f.lower || f.initial > f.upper) {
        r.problem("initial", "must lie in [lower, upper] = [" + io::format_float(f.lower) + ", " +
                                 io::format_float(f.upper) + "], got " + io::format_float(f.initial));
        continue;
      }
      spec.parameters.push_back(f);
    }
    if (params->as_table().empty())
      problems.push_back(io::input_problem(source_name, "parameters", "names no parameter to fit"));
  }
  if (problems.empty()) {
    // The initial point must be a valid parameter set and inside the
    // feasible region of the parametrisation.
    models::PlantParameters p = start;
    for (const FitParameter& f : spec.parameters) find_parameter(f.name)->ref(p) = f.initial;
    for (const models::ParameterViolation& v : models::validate(p))
      problems.push_back(io::input_problem(source_name, "parameters (initial values)", v.key + ": " + v.message));
    const Layout layout(spec, start, problems);
  }
  if (!problems.empty()) throw io::InputError(io::join(problems));
  return spec;
}

FitSpecification load_fit_specification(const fs::path& path, const models::PlantParameters& start) {
  return parse_fit_specification(io::read_input_file(path), path.string(), start);
}

std::vector<std::pair<std::string, double>> estimate_start_from_data(
    const std::vector<io::MeasuredTest>& tests, FitSpecification& spec,
    const models::PlantParameters& start) {
  auto fitted = [&](std::string_view name) -> FitParameter* {
    for (FitParameter& f : spec.parameters)
      if (f.name == name && !f.initial_given) return &f;
    return nullptr;
  };
  auto current = [&](std::string_view name) {
    for (const FitParameter& f : spec.parameters)
      if (f.name == name) return f.initial;
    return find_parameter(name)->get(start);
  };
  struct Sample {
    double sigma, mid, width;
  };
  std::vector<Sample> heating, cooling;
  double range_sum = 0, thermal_sum = 0;
  for (const io::MeasuredTest& t : tests) {
    const std::vector<double>& T = t.column(Quantity::temperature);
    const std::vector<double>& e = t.column(Quantity::strain);
    const double sigma = spec.regression.stress == StressInput::nominal && t.nominal_stress_mpa
                             ? *t.nominal_stress_mpa
                             : mean(t.column(Quantity::stress));
    // Every branch of every cycle is one sample, whichever way the test starts.
    const std::span<const double> ts(T), es(e);
    for (const ThermalBranch& b : thermal_branches(T)) {
      const TransformationTemperatures x =
          tangent_intersection(ts.subspan(b.first, b.rows()), es.subspan(b.first, b.rows()), b.heating);
      if (!std::isfinite(x.start_c)) continue;
      if (b.heating)
        heating.push_back({sigma, 0.5 * (x.start_c + x.finish_c), x.finish_c - x.start_c});
      else
        cooling.push_back({sigma, 0.5 * (x.start_c + x.finish_c), x.start_c - x.finish_c});
    }
    const auto [lo, hi] = std::minmax_element(e.begin(), e.end());
    const auto [tlo, thi] = std::minmax_element(T.begin(), T.end());
    range_sum += *hi - *lo;
    thermal_sum += *thi - *tlo;
  }
  const double theta = current("Theta");
  const double c_low = theta + spec.min_stress_influence_margin;
  std::vector<std::pair<std::string, double>> changed;
  auto set = [&](std::string_view name, double v) {
    FitParameter* f = fitted(name);
    if (!f || !std::isfinite(v)) return;
    f->initial = std::clamp(v, f->lower, f->upper);
    changed.emplace_back(f->name, f->initial);
  };
  // One band: (start, finish) of the ordered pair, C, from the samples.
  auto band = [&](const std::vector<Sample>& samples, std::string_view low, std::string_view high,
                  std::string_view c_name) {
    if (samples.empty()) return;
    double c = current(c_name);
    double ms = 0, mm = 0, w = 0;
    for (const Sample& x : samples) {
      ms += x.sigma;
      mm += x.mid;
      w += x.width;
    }
    const double count = static_cast<double>(samples.size());
    ms /= count;
    mm /= count;
    w = std::max(spec.min_band_width_c, 0.5 * std::numbers::pi * w / count);
    double sxx = 0, sxy = 0;
    for (const Sample& x : samples) {
      sxx += (x.sigma - ms) * (x.sigma - ms);
      sxy += (x.sigma - ms) * (x.mid - mm);
    }
    if (samples.size() >= 2 && sxx > 0 && sxy > 0) {
      c = std::max(c_low, sxx / sxy);
      if (FitParameter* f = fitted(c_name)) c = std::clamp(c, std::max(f->lower, c_low), f->upper);
      set(c_name, c);
    }
    const double start_value = mm - ms / c - 0.5 * w;
    set(low, start_value);
    set(high, start_value + w);
  };
  band(heating, "A_s", "A_f", "C_A");
  band(cooling, "M_f", "M_s", "C_M");
  if (!tests.empty()) {
    const double count = static_cast<double>(tests.size());
    set("eps_L", range_sum / count - theta * (thermal_sum / count) / current("E"));
  }
  return changed;
}

namespace {

/// Where a fit starts: the specification with the initial values estimated
/// from the data when it asks for that ([start] from_data), and those
/// estimates.
struct FitStart {
  FitSpecification spec;
  std::vector<std::pair<std::string, double>> from_data;
};

/// The start of a fit, checked without simulating anything: io::InputError
/// when the tests are not isobaric, the fitted parameters do not form a
/// layout, or the initial values are not a feasible start. Cheap, so that
/// run_fit refuses bad input before it creates any output (exit 2, nothing
/// written), and fit_isobaric again for its direct callers.
FitStart checked_fit_start(const std::vector<io::MeasuredTest>& tests, const FitSpecification& spec_in,
                           const models::PlantParameters& start) {
  require_isobaric(tests, spec_in.regression);
  std::vector<std::string> rig_only;
  for (const FitParameter& f : spec_in.parameters)
    if (find_parameter(f.name)->group != ParameterGroup::material)
      rig_only.push_back(io::input_problem(
          spec_in.source, "parameters." + f.name,
          "is a thermal or rig parameter: an isobaric material-point test does not depend on it "
          "(fit it on an actuator dataset, kind = \"actuator\"); an isobaric fit takes E, eps_L, Theta, "
          "M_f, M_s, A_s, A_f, C_M, C_A"));
  if (!rig_only.empty()) throw io::InputError(io::join(rig_only));
  FitStart s{spec_in, {}};
  if (s.spec.start_from_data) s.from_data = estimate_start_from_data(tests, s.spec, start);
  std::vector<std::string> problems;
  const Layout layout(s.spec, start, problems);
  if (!problems.empty()) throw io::InputError(io::join(problems));
  const std::vector<double> x = layout.initial();
  if (!layout.feasible(x.data())) {
    std::string why;
    for (const models::ParameterViolation& v : models::validate(layout.parameters(x.data())))
      why += "; " + v.key + ": " + v.message;
    throw io::InputError(io::input_problem(s.spec.source, "parameters",
                                           "the initial values are not a feasible start (bounds, "
                                           "min_band_width, C > Theta + margin)" + why));
  }
  return s;
}

}  // namespace

FitResult fit_isobaric(const std::vector<io::MeasuredTest>& tests, const FitSpecification& spec_in,
                       const models::PlantParameters& start, std::ostream* progress) {
  const auto t0 = std::chrono::steady_clock::now();
  const FitStart fit_start = checked_fit_start(tests, spec_in, start);
  const FitSpecification& spec = fit_start.spec;
  const std::vector<std::pair<std::string, double>>& from_data = fit_start.from_data;
  if (spec.start_from_data && progress) {
    *progress << "fit: initial values from the data (tangent-intersection temperatures):";
    for (const auto& [name, v] : from_data) *progress << " " << name << " = " << general(v, 5);
    *progress << "\n";
  }
  std::vector<std::string> problems;
  const Layout layout(spec, start, problems);  // checked by checked_fit_start: no problems

  std::vector<double> x = layout.initial();
  const models::PlantParameters initial_parameters = layout.parameters(x.data());
  // Offsets start at their closed-form least-squares values.
  std::vector<double> offsets(tests.size(), 0.0);
  for (std::size_t k = 0; k < tests.size(); ++k) {
    if (!spec.fit_offsets) break;
    const TestComparison c = compare_test(tests[k], initial_parameters, spec.regression);
    if (!c.simulation.completed())
      throw std::runtime_error("fit: the simulation of " + tests[k].name +
                               " fails at the initial parameters: " + c.simulation.driver.message);
    offsets[k] = std::clamp(c.offset, spec.offset_lower, spec.offset_upper);
  }

  const int threads = spec.threads > 0
                          ? spec.threads
                          : static_cast<int>(simulation::hardware_threads());
  std::vector<FitBlock> blocks;
  for (std::size_t k = 0; k < tests.size(); ++k)
    blocks.push_back({tests[k].name, new TestResidual(tests[k], layout, spec, threads), offsets[k], tests[k].rows()});
  const std::string method =
      spec.regression.fit_path == FitModelPath::closed_form
          ? std::string("closed-form path with its exact Jacobian (validation/isobaric_fast.h)")
          : "IDA with a central-difference Jacobian on " + std::to_string(threads) + " threads";
  FitResult result = solve_fit(spec, layout, std::move(blocks), "1", method,
                               spec.regression.fit_path == FitModelPath::ida, progress, x, offsets);
  result.from_data = from_data;
  for (std::size_t k = 0; k < tests.size(); ++k)
    result.comparisons.push_back(compare_test(tests[k], result.parameters, spec.regression,
                                              spec.fit_offsets ? std::optional(offsets[k]) : std::optional(0.0),
                                              spec.fit_offsets ? "fitted jointly with the parameters"
                                                               : "fixed at 0 (offsets.fit = false)"));
  result.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

void print_fit(std::ostream& log, const FitResult& r) {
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
  log << "  strain RMSE per test (at the optimum):\n";
  for (const TestComparison& c : r.comparisons)
    log << "    " << std::left << std::setw(24) << c.name << std::right << std::scientific
        << std::setprecision(3) << c.all.rmse << "  (heating " << c.heating.error.rmse
        << ", cooling " << c.cooling.error.rmse << ")" << std::defaultfloat << "  NRMSE "
        << fixed(100 * c.all.nrmse, 2) << " %\n";
}

int run_fit(const std::vector<fs::path>& data, const fs::path& fit_spec, const fs::path& params,
            const fs::path& out, const fs::path& params_out, std::ostream& log) {
  return run_fit(data, fit_spec, params, out, params_out, FitOptions{}, log);
}

int run_fit(const std::vector<fs::path>& data, const fs::path& fit_spec, const fs::path& params,
            const fs::path& out, const fs::path& params_out, const FitOptions& fit_options,
            std::ostream& log) {
  const StartParameters start_file = read_start_parameters(params);
  const models::PlantParameters& start = start_file.values;
  const FitSpecification spec = load_fit_specification(fit_spec, start);
  const io::MeasuredData measured = io::read_measured_data(data);
  const std::vector<io::MeasuredTest>& tests = measured.tests;
  // Bad input is refused before any output exists; then the output is
  // created first, so that a failure to write it comes before the work.
  (void)checked_fit_start(tests, spec, start);
  io::FileHeader header = regression_header(
      "fit", input_texts(measured, start_file, "# ---- fit specification " + fit_spec.string() + "\n" + spec.text),
      spec.regression);
  header.inputs = regression_inputs(measured, start_file, fit_spec, spec.text);
  io::Hdf5Writer writer = io::Hdf5Writer::create(out, header);

  log << "fit: " << tests.size() << " tests, start "
      << (params.empty() ? std::string("(embedded defaults)") : params.string()) << ", specification "
      << fit_spec.string() << "\n";
  const FitResult r = fit_isobaric(tests, spec, start, &log);
  print_fit(log, r);

  std::string names;
  for (const TestComparison& c : r.comparisons) names += (names.empty() ? "" : ", ") + c.name;
  const std::string description = "fitted by smasim fit (" + simulation::version_string() + ") to " + names +
                                  " with " + fit_spec.string() + "; final cost " +
                                  general(r.final_cost) + ", " + r.termination.substr(0, r.termination.find(':'));
  const std::string text = simulation::to_toml(r.parameters, "fit", description);
  try {
    (void)simulation::parse_parameters(text, params_out.string());  // every command must accept it
  } catch (const io::InputError& e) {
    // smasim's own output, not the user's input: a failure at run time
    // (exit 1; `out` exists by now), never exit 2.
    throw std::logic_error(std::string("fit: the fitted parameter file does not read back: ") + e.what());
  }

  io::RunRecord fit = fit_record(
      r, spec, text,
      spec.regression.fit_path == FitModelPath::closed_form ? "closed_form" : "ida",
      spec.regression.fit_path == FitModelPath::closed_form
          ? std::string("exact: forward-mode automatic differentiation (ceres::Jet) through the closed-form "
                        "path, event times included; exact for the offsets")
          : "central differences on the material parameters, h = " + general(spec.relative_step) +
                " * max(|x|, scale), one-sided at a bound; exact for the offsets");
  int status = r.converged ? 0 : 1;
  for (const TestComparison& c : r.comparisons) {
    if (!c.simulation.completed()) status = 1;
    writer.write_run(to_record(c, "tests/" + c.name));
  }
  writer.write_run(fit);
  writer.finish();
  // Only a converged fit becomes a parameter file: a file another command
  // would read as if it were a result. Otherwise the values are kept in
  // `out` (/fit, attribute parameters_out) and an existing file is untouched.
  if (r.converged) {
    io::write_text_file(params_out, text);
    log << "wrote " << out.string() << (status ? " (marked failed)" : "") << " and " << params_out.string() << "\n";
  } else {
    log << "wrote " << out.string() << " (marked failed); " << params_out.string()
        << " NOT written: the fit did not converge (its values are in " << out.string()
        << ", /fit attribute parameters_out)\n";
  }
  if (fit_options.plots) plot(out, log);
  return status;
}

}  // namespace smasim::validation
