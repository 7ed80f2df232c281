#pragma once
/// Regression, stage fit: bounded least squares with Ceres, standard
/// errors, `smasim fit`. Definitions: validation/regression.h.
#include <filesystem>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "io/measured_data.h"
#include "models/parameters.h"
#include "validation/regression_compare.h"
#include "validation/regression_simulate.h"

namespace smasim::validation {

/// One parameter to identify, in physical units (MODEL.md §0).
struct FitParameter {
  /// "E", "eps_L", "Theta", "M_f", "M_s", "A_s", "A_f", "C_M", "C_A"; for
  /// actuator datasets also "h", "c_p", "r_e", "T_amb" and the load's
  /// "stiffness", "preload", "damping" (linear) or "K", "sigma_0", "rho" (rotary)
  std::string name;
  double initial = 0.0;
  bool initial_given = false;  ///< `initial` was in the file (else: the parameter file's value)
  double lower = 0.0;
  double upper = 0.0;
};

/// A fit specification (TOML, see data/fit/default.toml):
///
///     description = "..."
///     [parameters]                    # which, in physical units
///     A_s = { initial = 60.0, lower = -50.0, upper = 200.0 }   # initial: default
///     ...                                                       #   the parameter file's value
///     [offsets]    fit = true, lower = -0.5, upper = 0.5        # per-test strain offsets
///     [start]      from_data = false                            # see below
///     [simulation] stress = "nominal" | "measured", kinetics = one of models::kinetics_names
///                  (older spelling: variant),
///                  rtol = 1e-6, atol = 1e-8 (IDA),
///                  input_tolerance = 0.005 (actuator datasets: regression_actuator.h),
///                  path = "closed_form" (default: the closed-form path and its
///                  exact Jacobian, validation/isobaric_fast.h) | "ida" (IDA with
///                  central differences, the reference); the comparison a fit
///                  ends with runs IDA either way
///     [solver]     max_iterations, function_tolerance, gradient_tolerance,
///                  parameter_tolerance, relative_step (numeric derivatives, path "ida"),
///                  threads (path "ida": simulations in parallel for the Jacobian; 0: all hardware threads)
///     [constraints] min_band_width (°C), min_stress_influence_margin (MPa/°C)
///
/// Default bounds: temperatures [−150, 600] °C (cryogenic to high-temperature alloys), C_M, C_A [Θ + margin, 100]
/// MPa/°C, eps_L [1e-3, 0.2], E [100, 1e6] MPa, Theta [0, 10] MPa/°C.
///
/// `[start] from_data = true` replaces the parameter file's value, for each
/// of A_s, A_f, M_s, M_f, C_A, C_M, eps_L that is fitted without an explicit
/// `initial`, by an estimate from the data (estimate_start_from_data).
/// Levenberg–Marquardt is a local method; with the scaled unknowns below it
/// converges from the MODEL.md defaults (bands 40–60 °C below the data's) on
/// both shipped datasets (measured: 37 and 37 iterations; from_data: 6 and
/// 24, same optimum). from_data is for wires whose bands are farther still
/// (data/fit/from_data.toml; data/measured/synthetic_hot_start, bands near
/// 250 °C: 5 iterations).
struct FitSpecification {
  std::string source;
  std::string text;
  std::string description;
  std::vector<FitParameter> parameters;
  bool fit_offsets = true;
  bool start_from_data = false;
  double offset_lower = -0.5;
  double offset_upper = 0.5;
  RegressionOptions regression;
  int max_iterations = 100;
  double function_tolerance = 1e-10;
  double gradient_tolerance = 1e-12;
  double parameter_tolerance = 1e-10;
  double relative_step = 1e-4;  ///< central differences, h = step · max(|x|, scale)
  int threads = 0;  ///< simulations in parallel for the numeric Jacobian; 0: hardware threads
  double min_band_width_c = 0.5;          ///< A_f − A_s and M_s − M_f at least this [°C]
  double min_stress_influence_margin = 0.05;  ///< C_A − Θ, C_M − Θ at least this [MPa/°C]
  /// Actuator datasets only: the input reduction's tolerance
  /// (`[simulation] input_tolerance`, ActuatorOptions::input_tolerance).
  double input_tolerance = 0.005;
};

/// Initial values from the data (`[start] from_data`), by the model's own
/// relations between its parameters and the tangent-intersection
/// temperatures of a cosine branch at stress σ (regression.h, top):
/// T_mid = A_s + W_A/2 + σ/C_A and A_f* − A_s* = (2/π) W_A on heating,
/// T_mid = M_f + W_M/2 + σ/C_M and M_s* − M_f* = (2/π) W_M on cooling. With
/// the data's T_mid = (A_s* + A_f*)/2 per branch (every heating and cooling
/// branch of every test, thermal_branches: any number of cycles, starting
/// hot or cold), a least-squares line of T_mid against σ over the branches
/// gives 1/C (slope, ≥ 2 distinct stresses; else C
/// keeps its value) and the intercept; W is the mean width. eps_L = mean
/// measured strain range − Θ·(T_max − T_min)/E. Each value is clamped to its
/// bounds (and the constraints). Returns the changed parameters' names and
/// values, in `spec` order; `spec.parameters[*].initial` is updated.
std::vector<std::pair<std::string, double>> estimate_start_from_data(
    const std::vector<io::MeasuredTest>& tests, FitSpecification& spec,
    const models::PlantParameters& start);

/// Reads a fit specification; initial values default to `start`'s. Throws
/// io::InputError listing every problem (unknown names, bounds not ordered,
/// initial value outside its bounds or violating models::validate).
FitSpecification load_fit_specification(const std::filesystem::path& path,
                                        const models::PlantParameters& start);
FitSpecification parse_fit_specification(const std::string& text, const std::string& source_name,
                                         const models::PlantParameters& start);

struct FittedValue {
  std::string name;   ///< a parameter name, or "offset.<test>"
  std::string units;
  double initial = 0.0;
  double value = 0.0;
  double standard_error = 0.0;  ///< NaN when the covariance could not be computed
  bool at_bound = false;        ///< within 1e-6 of the range of a bound
};

struct FitResult {
  models::PlantParameters parameters;   ///< the start with the fitted values
  std::vector<std::pair<std::string, double>> from_data;  ///< initial values estimated from the data
  std::vector<FittedValue> values;      ///< material parameters, then one offset per test
  std::vector<double> correlation;      ///< row-major, values.size()², NaN if not computed
  std::vector<double> cost_history;     ///< Ceres cost at each iteration
  double initial_cost = 0.0;            ///< ½ Σ r² at the start
  double final_cost = 0.0;              ///< ½ Σ r² at the optimum
  double sigma2 = 0.0;                  ///< 2·cost/(N − p), the residual variance
  std::size_t residual_count = 0;       ///< N
  std::size_t parameter_count = 0;      ///< p (material parameters + offsets)
  int iterations = 0;                   ///< Ceres iterations (successful + unsuccessful)
  int successful_steps = 0;
  double solve_time_s = 0.0;            ///< wall time of ceres::Solve
  double covariance_time_s = 0.0;
  double wall_time_s = 0.0;             ///< whole fit incl. covariance and final comparison
  bool converged = false;               ///< Ceres reported CONVERGENCE
  std::string termination;              ///< Ceres' termination type and message (of the last solve)
  /// Unknowns held at a bound by the active set (solve_fit: their cost
  /// gradient points out of the box), by label; empty when none was.
  std::vector<std::string> held_at_bound;
  std::string covariance_message;       ///< empty when the covariance was computed
  std::string report;                   ///< Ceres' BriefReport
  std::vector<TestComparison> comparisons;  ///< each test at the optimum
};

/// Identifies spec.parameters (and per-test offsets) jointly over `tests`
/// by Levenberg–Marquardt (Ceres, trust region with box bounds).
/// Residuals: ε_model + c_test − ε_data at every data row. Derivatives:
/// central differences on the material parameters (one-sided at a bound),
/// exact for the offsets. Parametrisation: when both ends of a band are
/// fitted, the start and the width (A_s, A_f − A_s; M_f, M_s − M_f) are the
/// unknowns, the width bounded below by min_band_width_c, so A_s < A_f and
/// M_f < M_s hold by construction; C_A, C_M are bounded below by
/// Θ + margin (when Θ is also fitted, a step that violates C > Θ or any
/// other models::validate constraint is returned as a failed evaluation and
/// the trust region shrinks). Ceres sees every unknown divided by a power of
/// two near its starting magnitude (E ~ 1e4 MPa and eps_L ~ 0.04 alike
/// become O(1)), which keeps J^T J well conditioned for the covariance and
/// the search. Offsets start at their closed-form least-
/// squares values at the initial parameters. Standard errors from
/// ceres::Covariance (dense SVD) at the optimum, scaled by σ² = 2·cost/(N−p),
/// mapped to the physical parameters. `progress`, when given, gets one line
/// per iteration.
FitResult fit_isobaric(const std::vector<io::MeasuredTest>& tests, const FitSpecification& spec,
                       const models::PlantParameters& start, std::ostream* progress = nullptr);

/// Prints the fitted table (initial, value, standard error) and per-test RMSE.
void print_fit(std::ostream& log, const FitResult& r);

struct FitOptions {
  bool plots = true;
};

/// `smasim fit DATA... --fit F.toml [--params P.toml] -o OUT.h5 --params-out P_OUT.toml`:
/// fit_isobaric over every test of `data` from the parameter file `params`
/// (empty: embedded defaults) with the specification `fit_spec`; writes
/// `out` (group fit: values, standard errors, correlation, cost history;
/// groups tests/<name> at the optimum) and the fitted parameter file
/// `params_out` (io::to_toml, checked with simulation::parse_parameters), written
/// (io::write_text_file, atomically, after `out`) only when Ceres converged:
/// a non-converged fit leaves `params_out` as it was (its values are in
/// `out`, /fit attribute parameters_out). Returns 0 when Ceres converged and
/// every simulation completed, 1 otherwise (`out` still written, marked
/// failed). Throws io::InputError for bad inputs.
int run_fit(const std::vector<std::filesystem::path>& data, const std::filesystem::path& fit_spec,
            const std::filesystem::path& params, const std::filesystem::path& out,
            const std::filesystem::path& params_out, std::ostream& log);
int run_fit(const std::vector<std::filesystem::path>& data, const std::filesystem::path& fit_spec,
            const std::filesystem::path& params, const std::filesystem::path& out,
            const std::filesystem::path& params_out, const FitOptions& options, std::ostream& log);

}  // namespace smasim::validation
