#pragma once
/// Regression, stage fit: what the isobaric fit (regression_fit.cpp) and the
/// actuator fit (regression_actuator_fit.cpp) share: the table of fittable
/// parameters, the map from Ceres' scaled unknowns to them (Layout), the
/// bounded Levenberg-Marquardt solve with its covariance (solve_fit), the
/// progress lines. Not part of the interface.
#include <ceres/ceres.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <functional>
#include <iomanip>
#include <ostream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <optional>
#include <vector>

#include "io/input_error.h"
#include "io/run_record.h"
#include "io/toml_support.h"
#include "models/parameters.h"
#include "validation/regression_fit.h"
#include "validation/regression_support.h"

namespace smasim::validation::detail {

/// What a fitted parameter belongs to: the material (MODEL.md 1.2-1.4, what
/// an isobaric test identifies) or the wire's heating and the rig (MODEL.md
/// 1.1, 1.3, the load; only an actuator test depends on them).
enum class ParameterGroup { material, thermal, rig };

/// A parameter that can be fitted, with its place in models::PlantParameters.
struct ParameterInfo {
  std::string_view name;   ///< the fit specification's key
  std::string_view units;
  double& (*ref)(models::PlantParameters&);
  double step_scale;    ///< numeric-derivative step floor: h = rel · max(|x|, scale)
  double default_lower;
  double default_upper;
  ParameterGroup group = ParameterGroup::material;
  /// Only for this load (the rig's parameters differ between the rotary
  /// pulley and the linear slider); unset: any load.
  std::optional<models::LoadKind> load;
  double get(models::PlantParameters p) const { return ref(p); }
};

/// Every fittable parameter: the nine material constants, then h, c_p,
/// r_e, T_amb, and the load's stiffness, preload and damping (linear:
/// stiffness, preload, damping; rotary: K, sigma_0, rho).
const std::vector<ParameterInfo>& parameter_table();
const ParameterInfo* find_parameter(std::string_view name);
/// "E, eps_L, …" (every name of the table).
std::string parameter_names();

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
          lower = std::max(lower, find_parameter(pr.low)->get(start) + spec.min_band_width_c);
        if (f.name == pr.low && !fitted(pr.high))
          upper = std::min(upper, find_parameter(pr.high)->get(start) - spec.min_band_width_c);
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
    for (std::size_t j = 0; j < unknowns_.size(); ++j) unknowns_[j].info->ref(p) = physical(x, j);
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


/// The model's values at the scaled unknowns x, one per residual of a test
/// (strain, position, ...); false when x is infeasible or the run failed.
using ModelRun = std::function<bool(const double* x, std::vector<double>& out)>;

/// The central-difference Jacobian of one test's model values, n × m
/// row-major into `jacobian` (n = model.size(), m = layout.size()):
/// ∂model_i/∂x_j = (run(x + h_j e_j)_i − run(x − h_j e_j)_i) / (2 h_j), h_j =
/// layout.step(x, j); the 2m runs on `threads` threads (a run that throws
/// counts as failed). Where one of the two runs fails (a step across a bound
/// or out of the feasible set) the difference is one-sided against `model`,
/// the run at x. False when both fail for some j. Shared by the IDA paths
/// of the isobaric and the actuator fits (bitwise the arithmetic both had).
bool central_difference_jacobian(const Layout& layout, const double* x, const std::vector<double>& model,
                                 const ModelRun& run, int threads, double* jacobian);

/// One residual block of a fit: a test's cost function (owned by the
/// problem once given) and its offset's start.
struct FitBlock {
  std::string name;
  ceres::CostFunction* cost = nullptr;  ///< residuals model(x) + c − data; parameter blocks x (and c)
  double initial_offset = 0.0;
  std::size_t rows = 0;
};

/// The bounded Levenberg-Marquardt solve (Ceres) from layout.initial() over
/// `blocks`, its covariance (dense SVD, scaled by σ² = 2 cost/(N − p)) mapped
/// to the physical parameters, and the fitted values (FitResult without
/// comparisons and wall_time_s). `offset_units` names the offsets' unit;
/// `method` is printed before the first iteration; `costly_jacobian` (the
/// IDA paths' central differences) makes Ceres' bound line search use no
/// gradient. `x` and `offsets` return the optimum (scaled unknowns; one
/// offset per block when spec.fit_offsets).
///
/// Active set: when Ceres stops with unknowns on a bound whose cost
/// gradient points out of the box, they are held there (a SubsetManifold)
/// and the rest solved again, until the set no longer changes (at most 4
/// solves; FitResult::held_at_bound). Ceres alone projects its
/// unconstrained step onto the box and stalls there (the .cpp says how).
FitResult solve_fit(const FitSpecification& spec, const Layout& layout, std::vector<FitBlock> blocks,
                    const std::string& offset_units, const std::string& method, bool costly_jacobian,
                    std::ostream* progress, std::vector<double>& x, std::vector<double>& offsets);

/// The /fit group of a fit's output: values, standard errors, correlation,
/// cost history, the solver's summary, `parameters_out` (= `text`, the
/// fitted parameter file), the specification; failed unless converged.
io::RunRecord fit_record(const FitResult& r, const FitSpecification& spec, const std::string& text,
                         const std::string& model_path, const std::string& derivatives);

}  // namespace smasim::validation::detail
