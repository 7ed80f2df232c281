/// Regression, stage fit (regression_fit.h; the method in its comments).

#include "validation/regression_fit.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <tuple>

#include "io/hdf5_file.h"
#include "io/output_file.h"
#include "io/parameter_file.h"
#include "io/toml_support.h"
#include "io/toml_table_reader.h"
#include "models/kinetics.h"
#include "simulation/provenance.h"
#include "simulation/simulation.h"
#include "validation/isobaric_fast.h"
#include "validation/regression_import.h"
#include "validation/regression_support.h"

namespace smasim::validation {

namespace fs = std::filesystem;
using io::Quantity;
using namespace detail;

namespace {

/// Runs f(0) … f(count − 1) on up to `threads` threads (the caller's one included).
template <class F>
void parallel_for(std::size_t count, int threads, F&& f) {
  if (threads <= 1 || count <= 1) {
    for (std::size_t i = 0; i < count; ++i) f(i);
    return;
  }
  std::atomic<std::size_t> next{0};
  auto worker = [&] {
    for (std::size_t i; (i = next.fetch_add(1)) < count;) f(i);
  };
  std::vector<std::thread> pool;
  const auto extra = std::min<std::size_t>(static_cast<std::size_t>(threads), count) - 1;
  for (std::size_t k = 0; k < extra; ++k) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
}

}  // namespace

// ================================================================= fit ===

namespace {

/// A material parameter that can be fitted.
struct ParameterInfo {
  std::string_view name;
  std::string_view units;
  double models::MaterialParameters::*field;
  double step_scale;    ///< numeric-derivative step floor: h = rel · max(|x|, scale)
  double default_lower;
  double default_upper;
};

constexpr double kDefaultCUpper = 100.0;

const std::array<ParameterInfo, 9>& parameter_table() {
  using M = models::MaterialParameters;
  static const std::array<ParameterInfo, 9> table{{
      {"E", "MPa", &M::youngs_modulus_mpa, 1e3, 100.0, 1e6},
      {"eps_L", "1", &M::max_recoverable_strain, 1e-2, 1e-3, 0.2},
      {"Theta", "MPa/degC", &M::thermal_coefficient_mpa_per_c, 0.1, 0.0, 10.0},
      {"M_f", "degC", &M::martensite_finish_c, 10.0, -150.0, 600.0},
      {"M_s", "degC", &M::martensite_start_c, 10.0, -150.0, 600.0},
      {"A_s", "degC", &M::austenite_start_c, 10.0, -150.0, 600.0},
      {"A_f", "degC", &M::austenite_finish_c, 10.0, -150.0, 600.0},
      {"C_M", "MPa/degC", &M::stress_influence_m_mpa_per_c, 1.0, 0.0, kDefaultCUpper},
      {"C_A", "MPa/degC", &M::stress_influence_a_mpa_per_c, 1.0, 0.0, kDefaultCUpper},
  }};
  return table;
}

const ParameterInfo* find_parameter(std::string_view name) {
  for (const ParameterInfo& p : parameter_table())
    if (p.name == name) return &p;
  return nullptr;
}

/// The unknowns Ceres sees, mapped to physical parameters (regression.h,
/// fit_isobaric: start + width for a fitted pair).
class Layout {
 public:
  struct Unknown {
    std::string label;          ///< "A_s" or "A_f - A_s"
    const ParameterInfo* info;  ///< the physical parameter it sets (a width: the finish one)
    int base = -1;              ///< a width: index of the unknown holding the start
    double initial, lower, upper;  ///< of the unscaled value y (°C, MPa, …)
    double scale = 1.0;         ///< Ceres sees z = y / scale (set below), so that
                                ///< every column of the Jacobian has a similar size
  };

  Layout(const FitSpecification& spec, const models::PlantParameters& start,
         std::vector<std::string>& problems)
      : spec_(spec), start_(start) {
    auto fitted = [&](std::string_view name) -> const FitParameter* {
      for (const FitParameter& f : spec.parameters)
        if (f.name == name) return &f;
      return nullptr;
    };
    const double theta = fitted("Theta") ? kNaN : start.material.thermal_coefficient_mpa_per_c;
    struct Pair {
      std::string_view low, high;
    };
    const std::array<Pair, 2> pairs{{{"A_s", "A_f"}, {"M_f", "M_s"}}};
    auto source = [&](const std::string& key, const std::string& what) {
      problems.push_back(io::input_problem(spec.source, "parameters." + key, what));
    };
    // Pass 1: every parameter except the upper end of a fully fitted pair.
    std::vector<const FitParameter*> widths;
    for (const FitParameter& f : spec.parameters) {
      const ParameterInfo* info = find_parameter(f.name);
      bool is_width = false;
      double lower = f.lower, upper = f.upper;
      for (const Pair& pr : pairs) {
        if (f.name == pr.high && fitted(pr.low)) is_width = true;
        if (f.name == pr.high && !fitted(pr.low))
          lower = std::max(lower, start.material.*find_parameter(pr.low)->field + spec.min_band_width_c);
        if (f.name == pr.low && !fitted(pr.high))
          upper = std::min(upper, start.material.*find_parameter(pr.high)->field - spec.min_band_width_c);
      }
      if ((f.name == "C_A" || f.name == "C_M") && std::isfinite(theta))
        lower = std::max(lower, theta + spec.min_stress_influence_margin);
      if (is_width) {
        widths.push_back(&f);
        continue;
      }
      if (!(lower < upper) || f.initial < lower || f.initial > upper) {
        source(f.name, "initial value " + io::format_float(f.initial) +
                           " must lie in the feasible range [" + io::format_float(lower) + ", " +
                           io::format_float(upper) + "] (its bounds, A_s < A_f, M_f < M_s with "
                           "min_band_width, C > Theta + margin)");
        continue;
      }
      unknowns_.push_back({f.name, info, -1, f.initial, lower, upper});
    }
    // Pass 2: widths of fully fitted pairs.
    for (const FitParameter* f : widths) {
      const Pair& pr = f->name == "A_f" ? pairs[0] : pairs[1];
      const FitParameter* low = fitted(pr.low);
      int base = -1;
      for (std::size_t j = 0; j < unknowns_.size(); ++j)
        if (unknowns_[j].label == pr.low) base = static_cast<int>(j);
      if (base < 0) continue;  // the start was already reported
      const double initial = f->initial - low->initial;
      const double lower = std::max(spec.min_band_width_c, f->lower - low->upper);
      const double upper = f->upper - low->lower;
      if (!(initial >= lower && initial <= upper)) {
        source(f->name, "initial band width " + std::string(pr.high) + " - " + std::string(pr.low) +
                            " = " + io::format_float(initial) + " must lie in [" +
                            io::format_float(lower) + ", " + io::format_float(upper) +
                            "] (min_band_width and the bounds)");
        continue;
      }
      unknowns_.push_back({std::string(pr.high) + " - " + std::string(pr.low),
                           find_parameter(pr.high), base, initial, lower, upper});
    }
    // Scale: the start's magnitude (at least the parameter's step scale),
    // rounded to a power of two so that z·scale is exact.
    for (Unknown& u : unknowns_)
      u.scale = std::exp2(std::round(std::log2(std::max(std::abs(u.initial), u.info->step_scale))));
  }

  std::size_t size() const { return unknowns_.size(); }
  const std::vector<Unknown>& unknowns() const { return unknowns_; }
  /// The scaled start z₀ = y₀ / scale.
  std::vector<double> initial() const {
    std::vector<double> z;
    for (const Unknown& u : unknowns_) z.push_back(u.initial / u.scale);
    return z;
  }
  /// Unscaled value y_j of unknown j (a parameter, or a band width).
  double value(const double* z, std::size_t j) const { return z[j] * unknowns_[j].scale; }
  double lower(std::size_t j) const { return unknowns_[j].lower / unknowns_[j].scale; }
  double upper(std::size_t j) const { return unknowns_[j].upper / unknowns_[j].scale; }

  /// Physical value of unknown j's parameter.
  double physical(const double* z, std::size_t j) const {
    const Unknown& u = unknowns_[j];
    return u.base < 0 ? value(z, j) : value(z, static_cast<std::size_t>(u.base)) + value(z, j);
  }

  models::PlantParameters parameters(const double* x) const {
    models::PlantParameters p = start_;
    for (std::size_t j = 0; j < unknowns_.size(); ++j) p.material.*(unknowns_[j].info->field) = physical(x, j);
    return p;
  }

  /// Inside the box and satisfying every constraint the box cannot express.
  bool feasible(const double* x) const {
    for (std::size_t j = 0; j < unknowns_.size(); ++j) {
      const Unknown& u = unknowns_[j];
      if (!(value(x, j) >= u.lower && value(x, j) <= u.upper)) return false;
      if (u.base >= 0) {
        const FitParameter& f = spec_parameter(u.info->name);
        const double v = physical(x, j);
        if (v < f.lower || v > f.upper) return false;
      }
    }
    const models::PlantParameters p = parameters(x);
    const auto& m = p.material;
    if (m.stress_influence_a_mpa_per_c - m.thermal_coefficient_mpa_per_c < spec_.min_stress_influence_margin ||
        m.stress_influence_m_mpa_per_c - m.thermal_coefficient_mpa_per_c < spec_.min_stress_influence_margin ||
        m.austenite_finish_c - m.austenite_start_c < spec_.min_band_width_c * (1 - 1e-12) ||
        m.martensite_start_c - m.martensite_finish_c < spec_.min_band_width_c * (1 - 1e-12))
      return false;
    return models::validate(p).empty();
  }

  /// d(physical parameter i, in spec order) / d(unknown j), row-major.
  std::vector<double> jacobian() const {
    const std::size_t n = spec_.parameters.size(), m = unknowns_.size();
    std::vector<double> a(n * m, 0.0);
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = 0; j < m; ++j) {
        if (unknowns_[j].info->name != spec_.parameters[i].name) continue;
        a[i * m + j] = unknowns_[j].scale;
        if (unknowns_[j].base >= 0) {
          const auto b = static_cast<std::size_t>(unknowns_[j].base);
          a[i * m + b] = unknowns_[b].scale;
        }
      }
    }
    return a;
  }

  double step(const double* x, std::size_t j) const {
    const Unknown& u = unknowns_[j];
    return spec_.relative_step * std::max(std::abs(x[j]), u.info->step_scale / u.scale);
  }

 private:
  const FitParameter& spec_parameter(std::string_view name) const {
    for (const FitParameter& f : spec_.parameters)
      if (f.name == name) return f;
    throw std::logic_error("no fit parameter " + std::string(name));
  }

  const FitSpecification& spec_;
  models::PlantParameters start_;
  std::vector<Unknown> unknowns_;
};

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
    if (jacobians[0]) {
      // 2m perturbed simulations (x ± h e_j), in parallel.
      std::vector<std::vector<double>> runs(2 * m);
      std::vector<char> ok(2 * m, 0);
      std::vector<double> steps(m);
      for (std::size_t j = 0; j < m; ++j) steps[j] = layout_.step(x, j);
      parallel_for(2 * m, threads_, [&](std::size_t task) {
        const std::size_t j = task / 2;
        std::vector<double> xp(x, x + m);
        xp[j] += task % 2 == 0 ? steps[j] : -steps[j];
        try {
          ok[task] = layout_.feasible(xp.data()) && strain(xp.data(), runs[task]);
        } catch (const std::exception&) {
          ok[task] = 0;
        }
      });
      for (std::size_t j = 0; j < m; ++j) {
        const bool up = ok[2 * j], down = ok[2 * j + 1];
        const std::vector<double>&plus = runs[2 * j], &minus = runs[2 * j + 1];
        const double h = steps[j];
        if (!up && !down) return false;
        for (std::size_t i = 0; i < n; ++i) {
          const double d = up && down ? (plus[i] - minus[i]) / (2 * h)
                           : up       ? (plus[i] - model[i]) / h
                                      : (model[i] - minus[i]) / h;
          jacobians[0][i * m + j] = d;
        }
      }
    }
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

class ProgressCallback final : public ceres::IterationCallback {
 public:
  ProgressCallback(std::vector<double>& history, std::ostream* out) : history_(history), out_(out) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    history_.push_back(s.cost);
    if (out_)
      *out_ << "  iteration " << std::setw(3) << s.iteration << "  cost " << std::scientific
            << std::setprecision(6) << s.cost << "  |step| " << std::setprecision(2)
            << s.step_norm << "  " << (s.step_is_successful ? "accepted" : "rejected")
            << std::defaultfloat << "  (" << fixed(s.cumulative_time_in_seconds, 1) << " s)\n"
            << std::flush;
    return ceres::SOLVER_CONTINUE;
  }

 private:
  std::vector<double>& history_;
  std::ostream* out_;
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
    r.reject_unknown({"stress", "kinetics", "variant", "rtol", "atol", "path"});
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
    std::string allowed;
    for (const ParameterInfo& p : parameter_table()) allowed += (allowed.empty() ? "" : ", ") + std::string(p.name);
    for (const auto& [key, value] : params->as_table()) {
      const ParameterInfo* info = find_parameter(key);
      const std::string where = "parameters." + key;
      if (!info) {
        problems.push_back(io::input_problem(source_name, where, "unknown parameter; allowed: " + allowed));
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
      f.initial = given.value_or(start.material.*info->field);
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
    for (const FitParameter& f : spec.parameters) p.material.*find_parameter(f.name)->field = f.initial;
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
    return start.material.*find_parameter(name)->field;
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
                          : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  ceres::Problem problem;
  problem.AddParameterBlock(x.data(), static_cast<int>(x.size()));
  for (std::size_t j = 0; j < layout.size(); ++j) {
    problem.SetParameterLowerBound(x.data(), static_cast<int>(j), layout.lower(j));
    problem.SetParameterUpperBound(x.data(), static_cast<int>(j), layout.upper(j));
  }
  for (std::size_t k = 0; k < tests.size(); ++k) {
    std::vector<double*> blocks{x.data()};
    if (spec.fit_offsets) {
      problem.AddParameterBlock(&offsets[k], 1);
      problem.SetParameterLowerBound(&offsets[k], 0, spec.offset_lower);
      problem.SetParameterUpperBound(&offsets[k], 0, spec.offset_upper);
      blocks.push_back(&offsets[k]);
    }
    problem.AddResidualBlock(new TestResidual(tests[k], layout, spec, threads), nullptr, blocks);
  }

  const std::vector<double> initial_offsets = offsets;
  FitResult result;
  result.from_data = from_data;
  ProgressCallback callback(result.cost_history, progress);
  ceres::Solver::Options options;
  options.minimizer_type = ceres::TRUST_REGION;
  options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = spec.max_iterations;
  options.function_tolerance = spec.function_tolerance;
  options.gradient_tolerance = spec.gradient_tolerance;
  options.parameter_tolerance = spec.parameter_tolerance;
  options.max_num_consecutive_invalid_steps = 20;
  // One thread: the closed-form path evaluates a test in milliseconds, and
  // Ceres' multi-threaded evaluation would sum the cost in a varying order
  // (a fit must give the same digits on every run). The IDA path runs its
  // 2m perturbed simulations in parallel inside each test's Jacobian.
  options.num_threads = 1;
  options.logging_type = ceres::SILENT;
  options.minimizer_progress_to_stdout = false;
  options.callbacks.push_back(&callback);
  ceres::Solver::Summary summary;
  if (progress)
    *progress << "fit: " << layout.size() << " material unknowns + "
              << (spec.fit_offsets ? tests.size() : 0) << " offsets over " << tests.size()
              << " tests, Levenberg-Marquardt (Ceres), "
              << (spec.regression.fit_path == FitModelPath::closed_form
                      ? std::string("closed-form path with its exact Jacobian (validation/isobaric_fast.h)")
                      : "IDA with a central-difference Jacobian on " + std::to_string(threads) + " threads")
              << "\n";
  const auto solve_start = std::chrono::steady_clock::now();
  ceres::Solve(options, &problem, &summary);
  result.solve_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - solve_start).count();

  result.initial_cost = summary.initial_cost;
  result.final_cost = summary.final_cost;
  result.iterations = summary.num_successful_steps + summary.num_unsuccessful_steps;
  result.successful_steps = summary.num_successful_steps;
  result.converged = summary.termination_type == ceres::CONVERGENCE;
  result.termination = std::string(ceres::TerminationTypeToString(summary.termination_type)) + ": " + summary.message;
  result.report = summary.BriefReport();
  for (const io::MeasuredTest& t : tests) result.residual_count += t.rows();
  const std::size_t n_spec = spec.parameters.size(), n_off = spec.fit_offsets ? tests.size() : 0;
  result.parameter_count = layout.size() + n_off;
  result.sigma2 = result.residual_count > result.parameter_count
                      ? 2.0 * result.final_cost / static_cast<double>(result.residual_count - result.parameter_count)
                      : kNaN;
  result.parameters = layout.parameters(x.data());

  // Covariance of the unknowns (x, offsets) at the optimum, mapped to the
  // physical parameters: Cov_phys = σ² A C Aᵀ.
  const std::size_t nz = layout.size() + n_off, nphys = n_spec + n_off;
  std::vector<double> cov_phys(nphys * nphys, kNaN);
  const auto cov_start = std::chrono::steady_clock::now();
  {
    ceres::Covariance::Options co;
    co.algorithm_type = ceres::DENSE_SVD;
    co.num_threads = options.num_threads;
    ceres::Covariance covariance(co);
    std::vector<const double*> blocks{x.data()};
    for (std::size_t k = 0; k < n_off; ++k) blocks.push_back(&offsets[k]);
    std::vector<std::pair<const double*, const double*>> pairs;
    for (std::size_t a = 0; a < blocks.size(); ++a)
      for (std::size_t b = a; b < blocks.size(); ++b) pairs.emplace_back(blocks[a], blocks[b]);
    std::vector<double> c(nz * nz, kNaN);
    if (covariance.Compute(pairs, &problem) && covariance.GetCovarianceMatrix(blocks, c.data())) {
      std::vector<double> a(nphys * nz, 0.0);
      const std::vector<double> ax = layout.jacobian();
      for (std::size_t i = 0; i < n_spec; ++i)
        for (std::size_t j = 0; j < layout.size(); ++j) a[i * nz + j] = ax[i * layout.size() + j];
      for (std::size_t k = 0; k < n_off; ++k) a[(n_spec + k) * nz + layout.size() + k] = 1.0;
      for (std::size_t i = 0; i < nphys; ++i)
        for (std::size_t j = 0; j < nphys; ++j) {
          double s = 0;
          for (std::size_t p = 0; p < nz; ++p)
            for (std::size_t q = 0; q < nz; ++q) s += a[i * nz + p] * c[p * nz + q] * a[j * nz + q];
          cov_phys[i * nphys + j] = result.sigma2 * s;
        }
    } else {
      result.covariance_message =
          "ceres::Covariance could not be computed (the Jacobian at the optimum is rank deficient: "
          "some parameter is not identified by these data); standard errors are NaN";
    }
  }
  result.covariance_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - cov_start).count();

  auto near_bound = [](double v, double lo, double hi) {
    const double tol = 1e-6 * (hi - lo);
    return v - lo <= tol || hi - v <= tol;
  };
  for (std::size_t i = 0; i < n_spec; ++i) {
    const FitParameter& f = spec.parameters[i];
    const ParameterInfo* info = find_parameter(f.name);
    const double value = result.parameters.material.*info->field;
    result.values.push_back({f.name, std::string(info->units), f.initial, value,
                             std::sqrt(cov_phys[i * nphys + i]), near_bound(value, f.lower, f.upper)});
  }
  // A width at its lower bound (min_band_width) is also "at a bound".
  for (std::size_t j = 0; j < layout.size(); ++j) {
    const auto& u = layout.unknowns()[j];
    if (u.base < 0 || !near_bound(layout.value(x.data(), j), u.lower, u.upper)) continue;
    for (FittedValue& v : result.values)
      if (v.name == u.info->name) v.at_bound = true;
  }
  for (std::size_t k = 0; k < n_off; ++k) {
    result.values.push_back({"offset." + tests[k].name, "1", initial_offsets[k], offsets[k],
                             std::sqrt(cov_phys[(n_spec + k) * nphys + n_spec + k]),
                             near_bound(offsets[k], spec.offset_lower, spec.offset_upper)});
  }
  result.correlation.assign(nphys * nphys, kNaN);
  for (std::size_t i = 0; i < nphys; ++i)
    for (std::size_t j = 0; j < nphys; ++j)
      result.correlation[i * nphys + j] =
          cov_phys[i * nphys + j] / std::sqrt(cov_phys[i * nphys + i] * cov_phys[j * nphys + j]);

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
  const std::string text = io::to_toml(r.parameters, "fit", description);
  try {
    (void)io::parse_parameters(text, params_out.string());  // every command must accept it
  } catch (const io::InputError& e) {
    // smasim's own output, not the user's input: a failure at run time
    // (exit 1; `out` exists by now), never exit 2.
    throw std::logic_error(std::string("fit: the fitted parameter file does not read back: ") + e.what());
  }

  io::RunRecord fit;
  fit.path = "fit";
  std::vector<double> initial, value, error;
  std::string order;
  for (const FittedValue& v : r.values) {
    fit.metrics.push_back({v.name, v.value, v.units});
    fit.metrics.push_back({v.name + "_stderr", v.standard_error, v.units});
    fit.metrics.push_back({v.name + "_initial", v.initial, v.units});
    initial.push_back(v.initial);
    value.push_back(v.value);
    error.push_back(v.standard_error);
    order += (order.empty() ? "" : ",") + v.name;
  }
  fit.channels = {{"initial", "(see attribute parameter_order)", initial},
                  {"value", "(see attribute parameter_order)", value},
                  {"standard_error", "(see attribute parameter_order)", error},
                  {"correlation", "1 (row-major, parameter_order x parameter_order)", r.correlation},
                  {"cost_history", "1 (Ceres cost 1/2 sum r^2 at each iteration)", r.cost_history}};
  for (auto [name, v, units] : std::initializer_list<std::tuple<const char*, double, const char*>>{
           {"initial_cost", r.initial_cost, "1"},
           {"final_cost", r.final_cost, "1"},
           {"sigma", std::sqrt(r.sigma2), "1"},
           {"residual_count", static_cast<double>(r.residual_count), "1"},
           {"parameter_count", static_cast<double>(r.parameter_count), "1"},
           {"iterations", static_cast<double>(r.iterations), "1"},
           {"successful_steps", static_cast<double>(r.successful_steps), "1"},
           {"converged", r.converged ? 1.0 : 0.0, "1"},
           {"solve_time", r.solve_time_s, "s"},
           {"covariance_time", r.covariance_time_s, "s"},
           {"wall_time", r.wall_time_s, "s"}})
    fit.metrics.push_back({name, v, units});
  fit.attributes["parameter_order"] = order;
  fit.attributes["termination"] = r.termination;
  fit.attributes["report"] = r.report;
  fit.attributes["covariance"] = r.covariance_message.empty()
                                     ? "ceres::Covariance (dense SVD) at the optimum, scaled by sigma^2 = 2 cost/(N-p)"
                                     : r.covariance_message;
  fit.attributes["model_path"] = spec.regression.fit_path == FitModelPath::closed_form ? "closed_form" : "ida";
  fit.attributes["derivatives"] =
      spec.regression.fit_path == FitModelPath::closed_form
          ? std::string("exact: forward-mode automatic differentiation (ceres::Jet) through the closed-form "
                        "path, event times included; exact for the offsets")
          : "central differences on the material parameters, h = " + general(spec.relative_step) +
                " * max(|x|, scale), one-sided at a bound; exact for the offsets";
  fit.attributes["parametrisation"] =
      "A_s and A_f - A_s, M_f and M_s - M_f when both ends of a band are fitted (width >= "
      "min_band_width); C_A, C_M >= Theta + margin; infeasible steps are failed evaluations";
  std::string from_data;
  for (const auto& [name, v] : r.from_data) from_data += (from_data.empty() ? "" : ", ") + name + " = " + general(v, 8);
  fit.attributes["initial_values"] =
      from_data.empty() ? "the parameter file's values and the specification's `initial` entries"
                        : "estimated from the data ([start] from_data, estimate_start_from_data): " + from_data +
                              "; every other value from the parameter file or `initial`";
  fit.attributes["parameters_out"] = text;
  fit.attributes["specification"] = spec.text;
  fit.failed = !r.converged;
  if (fit.failed) fit.failure_message = "Ceres did not converge: " + r.termination;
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
