#pragma once
/// Regression against measured isobaric tests (issue 5): simulate each
/// test as a material point (MODEL.md §2), compare (`smasim compare`),
/// identify parameters by bounded nonlinear least squares with Ceres
/// (`smasim fit`), and the synthetic dataset shipped in data/measured/.
///
/// How a measured isobaric test is simulated (simulate_isobaric):
///  - Pseudo-time: row index, t_k = k seconds for data row k = 0 … n−1.
///    The Liang kinetics are rate-independent (ξ depends on the order of
///    the states, not on their timing), so any strictly increasing time
///    gives the same ξ at the rows; the row index puts every data row on
///    the driver's 1 s output grid exactly, and every row is an input
///    breakpoint (the process is re-evaluated there, MODEL.md §1.7). A
///    measured time column, if any, is not used for the simulation.
///  - Inputs: T(t) piecewise linear through the measured temperatures; σ(t)
///    constant at the nominal stress (StressInput::nominal: the test's
///    nominal_stress_mpa, else the mean of its stress column), or piecewise
///    linear through the measured stress row by row (StressInput::measured).
///  - Integration: models::MaterialPointDae through solver::run_hybrid with
///    IDA, i.e. simulation::simulate on a material-point Scenario, exactly
///    as `smasim run` does; the strain at row k is the output row at t = k.
///  - Initial state: the default initial-phase rule `from_cold` at the first
///    row's temperature and stress (models::LiangKinetics::initial_kinetics,
///    the same as `smasim run`): ξ = 1 below the A band, 0 above it, the
///    heating branch from ξ_M = 1 inside; re-evaluated at the first row.
///    Tests that start cold (the synthetic ones, ~30 °C below A_s) start
///    fully martensitic; tests that start hot start austenitic. A start
///    with ξ < 1 is reported in `start_note`; the rule and its result are
///    attributes of each test's group (initial_phase_rule, initial_xi, …).
///  - Strain offset: the model's strain is relative to its reference state
///    (σ_0, T_amb, ξ = 1, MODEL.md §1.2), the data's to the hot austenitic
///    state of each test. Each test gets an explicit additive offset c,
///    ε_sim = ε_model + c: `compare` fits it in closed form by least squares
///    (c = mean(ε_data − ε_model)), `fit` estimates it jointly with the
///    material parameters. Both report it beside c_ref = −ε_model at the
///    test's hottest row (the offset the data's definition implies).
///
/// Branches: heating = rows [0, k_max], cooling = rows [k_max, n), k_max
/// the (first) row of maximum temperature.
///
/// Transformation temperatures by tangent intersection (on data and model
/// alike, per branch; tangent_intersection):
///   normalised strain f = (ε − ε_min)/(ε_max − ε_min) over the branch;
///   the transformation tangent is the least-squares line through the rows
///   with 0.25 ≤ f ≤ 0.75 (the steep middle part), T_mid where it crosses
///   f = 0.5; the martensite (cold) baseline is the least-squares line through
///   the rows with f ≥ 0.9 and T < T_mid, the austenite (hot) baseline
///   through f ≤ 0.1 and T > T_mid (a horizontal line at the mean when the
///   rows span less than 1 °C or are fewer than 3). The start/finish
///   temperatures are the intersections of the tangent with the baselines:
///   heating A_s = tangent ∩ cold, A_f = tangent ∩ hot; cooling
///   M_s = tangent ∩ hot, M_f = tangent ∩ cold. NaN when a line cannot be
///   fitted or the intersections are not ordered. For the model's cosine
///   branch these are not the parameters A_s, A_f, … themselves: the
///   tangent at the midpoint meets the plateaus at 18.2 % and 81.8 % of the
///   band (1/2 ∓ 1/π), shifted by σ/C.
///
/// Error metrics (per test, and per branch): RMSE and max |ε_sim − ε_data|,
/// and NRMSE = RMSE / (max − min of the test's measured strain).

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <ostream>
#include <span>
#include <string>
#include <vector>

#include "io/measured_data.h"
#include "io/run_record.h"
#include "models/liang_kinetics.h"
#include "models/parameters.h"
#include "solver/hybrid_driver.h"
#include "simulation/scenario.h"

namespace smasim::validation {

// ------------------------------------------------------------ simulate ---

enum class StressInput {
  nominal,   ///< constant: nominal_stress_mpa, else the mean of the stress column
  measured,  ///< the stress column, piecewise linear row by row
};
std::string_view to_string(StressInput s);

struct RegressionOptions {
  StressInput stress = StressInput::nominal;
  models::KineticsVariant variant = models::KineticsVariant::modified;
  /// IDA at rtol 1e-6, atol 1e-8: ξ is algebraic and T, σ are linear on
  /// every segment, so the tolerance only sets how precisely band edges
  /// are located; measured on the synthetic dataset the strain at the rows
  /// differs from rtol 1e-8 by < 3e-10 (noise: 1e-4) at 60 % of the cost.
  simulation::SolverSettings solver{.name = "ida", .relative_tolerance = 1e-6, .absolute_tolerance = 1e-8};
};

/// The model along one measured test, one entry per data row.
struct IsobaricSimulation {
  std::vector<double> pseudo_time_s;  ///< t_k = k [s]
  std::vector<double> temperature_c;  ///< the driving temperature [°C]
  std::vector<double> sigma_mpa;      ///< the driving stress [MPa]
  std::vector<double> xi;             ///< martensite fraction [-]
  std::vector<double> strain_model;   ///< relative to (σ_0, T_amb, ξ = 1) [-]; NaN after a failure
  double stress_used_mpa = 0.0;       ///< the constant stress (nominal input), else the mean
  std::string stress_note;            ///< where the stress came from, in words
  std::string start_note;             ///< empty, or why the start is not on the M plateau
  double initial_xi = 1.0;            ///< ξ at the first row, from the initial-phase rule
  std::map<std::string, std::string> initial_state_attributes;  ///< simulation::initial_state_attributes
  std::size_t process_changes = 0;
  solver::DriverResult driver;
  bool completed() const { return driver.completed; }
};

/// Simulates one isobaric test (see the header comment). Never throws for
/// a solver failure: `driver.completed` is false and the rows not reached
/// hold NaN. Precondition: models::validate(p) is empty; the test is
/// isobaric (temperature, strain, stress column or nominal stress).
IsobaricSimulation simulate_isobaric(const io::MeasuredTest& test, const models::PlantParameters& p,
                                     const RegressionOptions& options);

// ------------------------------------------------------------- compare ---

/// The (first) row of maximum temperature: the end of the heating branch.
std::size_t peak_row(std::span<const double> temperature_c);

/// Start and finish of one branch's transformation by tangent
/// intersection [°C]: heating (A_s, A_f), cooling (M_s, M_f).
struct TransformationTemperatures {
  double start_c;
  double finish_c;
};
TransformationTemperatures tangent_intersection(std::span<const double> temperature_c,
                                                std::span<const double> strain, bool heating);

struct ErrorMetrics {
  double rmse = 0.0;       ///< [-] (strain)
  double max_error = 0.0;  ///< max |ε_sim − ε_data| [-]
  double nrmse = 0.0;      ///< rmse / measured strain range of the test [-]
  std::size_t rows = 0;
};

struct BranchComparison {
  ErrorMetrics error;
  TransformationTemperatures data;   ///< from the measured strain
  TransformationTemperatures model;  ///< from the simulated strain
};

struct TestComparison {
  std::string name;
  std::string source;
  IsobaricSimulation simulation;
  std::vector<std::size_t> line;          ///< source line of each row
  std::vector<double> strain_measured;    ///< [-]
  std::vector<double> strain_simulated;   ///< ε_model + offset [-]
  std::vector<double> residual;           ///< ε_sim − ε_data [-]
  std::vector<double> stress_measured;    ///< [MPa], empty without a stress column
  double offset = 0.0;                    ///< c [-]
  double offset_reference = 0.0;          ///< c_ref = −ε_model at the hottest row [-]
  std::string offset_method;              ///< "closed-form least squares" | "fitted jointly" | …
  double strain_range = 0.0;              ///< max − min of the measured strain [-]
  std::size_t peak = 0;                   ///< row of maximum temperature
  ErrorMetrics all;
  BranchComparison heating;  ///< temperatures: A_s, A_f
  BranchComparison cooling;  ///< temperatures: M_s, M_f
};

/// Simulates and compares one test. Without `offset` it is fitted in closed
/// form (least squares); with it, that value is used (e.g. from `fit`).
TestComparison compare_test(const io::MeasuredTest& test, const models::PlantParameters& p,
                            const RegressionOptions& options, std::optional<double> offset = {},
                            std::string offset_method = {});

/// A comparison as the HDF5 group `group_path`: channels row, pseudo_time,
/// T, sigma, stress_measured, strain_measured, strain_simulated,
/// strain_model, residual, xi, branch (0 heating, 1 cooling); metrics as
/// io::Scalar (offset, offset_reference, rmse, max_error, nrmse and the
/// heating_/cooling_ ones, data_/model_ A_s, A_f, M_s, M_f, strain_range,
/// stress_used, process_changes); the solver statistics.
io::RunRecord to_record(const TestComparison& c, const std::string& group_path);

/// Prints one test's comparison (offsets, errors, temperatures) to `log`.
void print_comparison(std::ostream& log, const TestComparison& c);

struct CompareOptions {
  RegressionOptions regression;
  bool plots = true;  ///< draw <out stem>_overlay.png, _residuals.png beside `out`
};

/// Every file `data` reads (for app/'s check that no output is an input):
/// each path, and for each dataset description (.toml) the data files its
/// tests name, resolved as io::load_dataset_description resolves them.
/// Throws io::InputError for a description that cannot be read.
std::vector<std::filesystem::path> measured_data_files(const std::vector<std::filesystem::path>& data);

/// `smasim compare DATA... --params P.toml -o OUT.h5`: every test of every
/// data path (dataset descriptions or bare text files, io::load_measured_data)
/// simulated with the parameter file `params` (an empty path: the embedded
/// defaults, MODEL.md §5), groups tests/<name> in `out`. Returns 0 when every
/// simulation completed, 1 otherwise (the file is then marked failed).
/// Throws io::InputError for bad data or parameter files (naming file,
/// line and column) and io::Hdf5Error when `out` cannot be written.
int run_compare(const std::vector<std::filesystem::path>& data, const std::filesystem::path& params,
                const std::filesystem::path& out, std::ostream& log);
int run_compare(const std::vector<std::filesystem::path>& data, const std::filesystem::path& params,
                const std::filesystem::path& out, const CompareOptions& options, std::ostream& log);

// ----------------------------------------------------------------- fit ---

/// One parameter to identify, in physical units (MODEL.md §0).
struct FitParameter {
  std::string name;  ///< "E", "eps_L", "Theta", "M_f", "M_s", "A_s", "A_f", "C_M", "C_A"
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
///                  rtol = 1e-6, atol = 1e-8 (IDA)
///     [solver]     max_iterations, function_tolerance, gradient_tolerance,
///                  parameter_tolerance, relative_step (numeric derivatives),
///                  threads (simulations in parallel for the Jacobian; 0: all hardware threads)
///     [constraints] min_band_width (°C), min_stress_influence_margin (MPa/°C)
///
/// Default bounds: temperatures [−100, 300] °C, C_M, C_A [Θ + margin, 100]
/// MPa/°C, eps_L [1e-3, 0.2], E [100, 1e6] MPa, Theta [0, 10] MPa/°C.
///
/// `[start] from_data = true` replaces the parameter file's value, for each
/// of A_s, A_f, M_s, M_f, C_A, C_M, eps_L that is fitted without an explicit
/// `initial`, by an estimate from the data (estimate_start_from_data).
/// Levenberg–Marquardt is a local method; with the scaled unknowns below it
/// converges from the MODEL.md defaults (bands 40–60 °C below the data's) on
/// both shipped datasets (measured: 29 and 35 iterations; from_data: 6 and
/// 24, same optimum). from_data is for wires whose bands are farther still.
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
};

/// Initial values from the data (`[start] from_data`), by the model's own
/// relations between its parameters and the tangent-intersection
/// temperatures of a cosine branch at stress σ (regression.h, top):
/// T_mid = A_s + W_A/2 + σ/C_A and A_f* − A_s* = (2/π) W_A on heating,
/// T_mid = M_f + W_M/2 + σ/C_M and M_s* − M_f* = (2/π) W_M on cooling. With
/// the data's T_mid = (A_s* + A_f*)/2 per test, a least-squares line of T_mid
/// against σ over the tests gives 1/C (slope, ≥ 2 distinct stresses; else C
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
  std::string termination;              ///< Ceres' termination type and message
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
/// `params_out` (io::to_toml, checked with io::parse_parameters), written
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

// ----------------------------------------------------------- synthetic ---

/// The known parameters of data/measured/synthetic_isobaric: MODEL.md §5
/// defaults with a Flexinol-like material (see the .cpp and the dataset's
/// README for the values).
models::PlantParameters synthetic_isobaric_parameters();

inline constexpr std::uint64_t kSyntheticSeed = 5;

struct SyntheticTest {
  std::string name;
  std::string file;              ///< file name inside the directory
  double nominal_stress_mpa = 0;
  double true_offset = 0;        ///< c = −ε_model at the hottest row [-]
};

/// Writes the synthetic isobaric dataset into `dir` (created if needed):
/// isobaric_{50,150,200}MPa.txt in the flexinol-isobaric text format
/// (header "Temperature Strain Stress", °C, fraction relative to the hot
/// state, MPa; 499 rows, 30 → 140 → 30 °C), dataset.toml, true_parameters.toml
/// and README.md. Each test: T_k on a 30 → 140 °C ramp (166 rows) and back
/// (333 rows) plus N(0, 0.05 °C) jitter; the model (simulate_isobaric, IDA,
/// nominal stress, modified kinetics) driven by exactly these T_k at the
/// nominal stress; strain = ε_model − ε_model(hottest row) + N(0, 1e-4);
/// stress column = nominal + N(0, 3 MPa) (a load cell's noise; the model
/// saw the nominal stress). Gaussian numbers: Box–Muller on std::mt19937_64
/// seeded with `seed` (both fully specified, so reproducible anywhere).
std::vector<SyntheticTest> write_synthetic_isobaric_dataset(const std::filesystem::path& dir,
                                                            std::uint64_t seed = kSyntheticSeed);

}  // namespace smasim::validation
