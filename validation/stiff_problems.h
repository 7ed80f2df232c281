#pragma once
/// Standard stiff test problems with published reference solutions, as
/// hybrid systems (solver/hybrid_system.h) that every smasim integrator runs
/// through solver::run_hybrid: problems nobody here wrote, to validate the
/// solver layer (issue 3, item 3). They are studies' inputs, so they live in
/// validation/, not in solver/ (ARCHITECTURE.md: solver/ holds no problem).
///
///   problem         equations                          interval           reference
///   hires           8 ODEs (plant physiology)          [0, 321.8122]      y(321.8122), Bari test set
///   rober           3 ODEs (Robertson kinetics)        [0, 1e11]          y(1e11), Bari test set
///   vdpolm          Van der Pol, μ = 1000, unscaled    [0, 2000]          y(2000), Bari test set
///   roberts_dae     2 ODEs + 1 algebraic (idaRoberts)  [0, 4e10]          root times of idaRoberts_dns
///
/// Each ODE problem y' = f(t, y) is offered as the implicit system
/// F(t, y, y') = y' − f(t, y) = 0 with every component differential (IDA),
/// with its analytic Jacobian dF/dy + cj dF/dy' = cj I − ∂f/∂y, and as the
/// reduced ODE (`complete_state` fills y' = f(t, y); CVODE, rk4, dopri5).
/// They have no discrete state: begin_segment and handle_event change
/// nothing, next_breakpoint is +∞. Only roberts_dae has indicators.
///
/// Error measure (the Bari test set's "mixed error significant correct
/// digits", mescd, as its authors compute it, e.g. in R package deTestSet,
/// rforge/bvpsolve pkg/deTestSet/R/ex_vdpol.R):
///
///     scd = −log10( max_i |y_i − ref_i| / (atol/rtol + |ref_i|) )
///
/// i.e. relative error where |ref_i| ≫ atol/rtol and absolute error (scaled
/// by rtol/atol) where |ref_i| ≪ atol/rtol. The test set evaluates it with
/// the run's own atol/rtol; smasim runs each problem with atol = η·rtol for
/// a fixed per-problem η (`atol_over_rtol`), so that scd is the same
/// measure for every tolerance and every solver (rk4, which has no
/// tolerance, is measured with the same η). η is chosen below the smallest
/// |ref_i|, so every reference component is measured at least half
/// relatively; see each problem's comment.

#include <array>
#include <cstddef>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "solver/integrator_statistics.h"

namespace smasim::validation {

/// What begin_segment / handle_event return: the problems have no discrete
/// state, so nothing ever changes.
struct ProblemUpdate {
  bool discrete_changed = false;
  bool mode_changed = false;
};

/// The test set's mixed error significant correct digits (see above).
/// Preconditions: y.size() == ref.size() > 0, atol_over_rtol ≥ 0. Returns
/// +∞ for an exact match and NaN when a y_i is not finite.
double mixed_significant_digits(std::span<const double> y, std::span<const double> ref,
                                double atol_over_rtol);

/// The common part of the ODE problems: F = y' − f, cj I − ∂f/∂y, the
/// reduced ODE, no indicators, no discrete state. `Derived` provides
/// `static constexpr std::size_t n`, `rhs(t, y, f)` (returns false when f
/// is not finite), `rhs_jacobian(t, y, J)` (row-major n×n ∂f/∂y) and
/// `initial_values()`. One level deep (STYLE.md §3).
template <class Derived>
class OdeProblem {
 public:
  std::size_t size() const { return Derived::n; }
  void differential_ids(std::span<double> ids) const {
    for (double& id : ids) id = 1.0;
  }
  /// F = y' − f(t, y); 1 (recoverable) when f is not finite.
  int residual(double t, std::span<const double> y, std::span<const double> yp,
               std::span<double> r) const {
    std::array<double, Derived::n> f{};
    const bool finite = self().rhs(t, y, f);
    for (std::size_t i = 0; i < Derived::n; ++i) r[i] = yp[i] - f[i];
    return finite ? 0 : 1;
  }
  bool provides_jacobian() const { return true; }
  /// Column-major cj I − ∂f/∂y.
  int jacobian(double t, double cj, std::span<const double> y, std::span<const double>,
               std::span<double> jac) const {
    std::array<double, Derived::n * Derived::n> df{};  // row-major
    self().rhs_jacobian(t, y, df);
    for (std::size_t row = 0; row < Derived::n; ++row)
      for (std::size_t col = 0; col < Derived::n; ++col)
        jac[col * Derived::n + row] = (row == col ? cj : 0.0) - df[row * Derived::n + col];
    return 0;
  }
  /// y' = f(t, y); 1 (recoverable) when f is not finite (a diverging
  /// explicit method ends there, with a message, instead of running on NaN).
  int complete_state(double t, std::span<double> y, std::span<double> yp) const {
    std::array<double, Derived::n> f{};
    const bool finite = self().rhs(t, y, f);
    for (std::size_t i = 0; i < Derived::n; ++i) yp[i] = f[i];
    return finite ? 0 : 1;
  }
  std::size_t indicator_count() const { return 0; }
  std::string indicator_name(std::size_t) const { return {}; }
  int indicators(double, std::span<const double>, std::span<const double>, std::span<double>) const {
    return 0;
  }
  void initial_state(double t, std::span<double> y, std::span<double> yp) {
    const auto y0 = Derived::initial_values();
    for (std::size_t i = 0; i < Derived::n; ++i) y[i] = y0[i];
    complete_state(t, y, yp);
  }
  ProblemUpdate begin_segment(double, std::span<double>, std::span<double>) { return {}; }
  ProblemUpdate handle_event(double, std::span<double>, std::span<double>, std::span<const int>) {
    return {};
  }
  double next_breakpoint(double) const { return std::numeric_limits<double>::infinity(); }
  int discrete_state() const { return 0; }

 private:
  const Derived& self() const { return static_cast<const Derived&>(*this); }
};

/// HIRES (Schäfer 1975; Hairer & Wanner, Solving ODEs II, §IV.10): 8 ODEs,
/// high irradiance response of morphogenesis, t ∈ [0, 321.8122],
/// y(0) = (1, 0, 0, 0, 0, 0, 0, 0.0057).
class Hires : public OdeProblem<Hires> {
 public:
  static constexpr std::size_t n = 8;
  static constexpr const char* name() { return "hires"; }
  static constexpr double t_end = 321.8122;
  /// Smallest |ref_i| is 5.9e-5 (y3): η = 1e-6 makes the measure relative
  /// for every component.
  static constexpr double atol_over_rtol = 1e-6;
  /// y(321.8122), Bari test set (Mazzia & Magherini, Test Set for IVP
  /// Solvers, release 2.4, hires.f); as copied in R package deTestSet,
  /// rforge/bvpsolve pkg/deTestSet/R/ex_reference.R, `reference("hires")`,
  /// and in OpenModelica simulation/modelica/solver/testSolverPackage.mo.
  static constexpr std::array<double, n> reference = {
      0.7371312573325668e-3, 0.1442485726316185e-3, 0.5888729740967575e-4,
      0.1175651343283149e-2, 0.2386356198831331e-2, 0.6238968252742796e-2,
      0.2849998395185769e-2, 0.2850001604814231e-2};
  static std::array<double, n> initial_values() { return {1, 0, 0, 0, 0, 0, 0, 0.0057}; }
  bool rhs(double t, std::span<const double> y, std::span<double> f) const;
  void rhs_jacobian(double t, std::span<const double> y, std::span<double> df) const;
};

/// ROBER (Robertson 1966; Hairer & Wanner II §IV.10, Bari test set):
/// y1' = −0.04 y1 + 1e4 y2 y3, y2' = 0.04 y1 − 1e4 y2 y3 − 3e7 y2²,
/// y3' = 3e7 y2², y(0) = (1, 0, 0), t ∈ [0, 1e11].
class Rober : public OdeProblem<Rober> {
 public:
  static constexpr std::size_t n = 3;
  static constexpr const char* name() { return "rober"; }
  static constexpr double t_end = 1e11;
  /// Smallest |ref_i| is 8.3e-14 (y2): η = 1e-14 measures y2 at least half
  /// relatively (the solvers then run with atol = 1e-14·rtol).
  static constexpr double atol_over_rtol = 1e-14;
  /// y(1e11), Bari test set (rober.f); as copied in R package deTestSet,
  /// rforge/bvpsolve pkg/deTestSet/R/ex_reference.R, `reference("rober")`.
  static constexpr std::array<double, n> reference = {0.2083340149701255e-7,
                                                      0.8333360770334713e-13,
                                                      0.9999999791665050e0};
  static std::array<double, n> initial_values() { return {1, 0, 0}; }
  bool rhs(double t, std::span<const double> y, std::span<double> f) const;
  void rhs_jacobian(double t, std::span<const double> y, std::span<double> df) const;
};

/// Van der Pol with μ = 1000 in the unscaled form `vdpolm` of the Bari test
/// set: y1' = y2, y2' = μ (1 − y1²) y2 − y1, y(0) = (2, 0), t ∈ [0, 2000]
/// (rforge/bvpsolve pkg/deTestSet/R/ex_vdpol.R: problm 'vdpolm', t = [0, 2000]).
/// Relaxation oscillation: slow phases with ∂f2/∂y2 ≈ −3000 (stiff) and
/// jumps on a time scale of 1/μ.
class VanDerPol : public OdeProblem<VanDerPol> {
 public:
  static constexpr std::size_t n = 2;
  static constexpr const char* name() { return "vdpolm"; }
  static constexpr double mu = 1000.0;
  static constexpr double t_end = 2000.0;
  /// Smallest |ref_i| is 8.9e-4 (y2): η = 1e-6 makes the measure relative.
  static constexpr double atol_over_rtol = 1e-6;
  /// y(2000), Bari test set; as copied in R package deTestSet,
  /// rforge/bvpsolve pkg/deTestSet/R/ex_reference.R, `reference("vdpol")`
  /// (the scaled vdpol.f of the test set gives the same y1 and μ·y2 to 14
  /// digits: 0.1706167732170483e1, −0.8928097010247975e0 at t = 2).
  static constexpr std::array<double, n> reference = {0.1706167732170469e1,
                                                      -0.8928097010248125e-3};
  static std::array<double, n> initial_values() { return {2, 0}; }
  bool rhs(double t, std::span<const double> y, std::span<double> f) const;
  void rhs_jacobian(double t, std::span<const double> y, std::span<double> df) const;
};

/// A located root of RobertsonDae: time, indicator (0: y1 − 1e-4,
/// 1: y3 − 0.01) and direction (+1 rising, −1 falling).
struct ProblemRoot {
  double t = 0.0;
  int indicator = 0;
  int direction = 0;
};

/// The Robertson DAE of SUNDIALS' example idaRoberts_dns (IDA, serial):
///
///     y1' = −0.04 y1 + 1e4 y2 y3
///     y2' =  0.04 y1 − 1e4 y2 y3 − 3e7 y2²
///       0 = y1 + y2 + y3 − 1
///
/// y(0) = (1, 0, 0), y'(0) = (−0.04, 0.04, 0), t ∈ [0, 4e10], root
/// functions g1 = y1 − 1e-4 and g2 = y3 − 0.01. y3 is algebraic; the
/// reduced ODE (CVODE) integrates (y1, y2) with y3 = 1 − y1 − y2.
/// Every located root is logged (`roots()`); nothing changes at a root.
class RobertsonDae {
 public:
  static constexpr std::size_t n = 3;
  static constexpr const char* name() { return "roberts_dae"; }
  static constexpr double t_end = 4e10;
  /// The example's tolerances (its header: rtol = 1e-4, atol = 1e-8, 1e-6, 1e-6).
  static constexpr double example_rtol = 1e-4;
  static constexpr std::array<double, n> example_atol = {1e-8, 1e-6, 1e-6};
  /// Root times printed by idaRoberts_dns at those tolerances, 5 digits:
  /// y3 = 0.01 (rising) at 2.6402e-01, y1 = 1e-4 (falling) at 2.0788e+07.
  /// LLNL/sundials examples/ida/serial/idaRoberts_dns.out. (CVODE's
  /// cvRoberts_dns, rtol 1e-4 and atol 1e-8, 1e-14, 1e-6, prints 2.6391e-01
  /// and 2.0813e+07, examples/cvode/serial/cvRoberts_dns.out: at rtol 1e-4
  /// the late root is only good to about 1e-3 relative.)
  static constexpr std::array<double, 2> example_root_times = {2.6402e-01, 2.0788e+07};
  /// CVODE's twin example cvRoberts_dns (y3 differential there) at rtol 1e-4,
  /// atol (1e-8, 1e-14, 1e-6): root times it prints.
  static constexpr std::array<double, 3> cvode_example_atol = {1e-8, 1e-14, 1e-6};
  static constexpr std::array<double, 2> cvode_example_root_times = {2.6391e-01, 2.0813e+07};
  static constexpr std::array<int, 2> example_root_indicators = {1, 0};
  static constexpr std::array<int, 2> example_root_directions = {+1, -1};
  /// atol = rtol·(1e-14, 1e-14, 1e-2): y1, y2 (down to 5e-8 and 2e-13)
  /// measured relatively; y3 = 1 − y1 − y2 is algebraic and carries the
  /// round-off of that sum (~1e-16), so it keeps the example's atol/rtol
  /// ratio 1e-2 (a smaller one makes IDA's error test fail on round-off).
  static std::vector<double> absolute_tolerances(double rtol);
  /// The example's output times 0.4·10^k, k = 0…11, and the y it prints
  /// there (5 digits) and its step counts nst (same file).
  static std::vector<double> example_output_times();
  static const std::vector<std::array<double, n>>& example_outputs();
  static const std::vector<long>& example_steps();

  std::size_t size() const { return n; }
  void differential_ids(std::span<double> ids) const;
  int residual(double t, std::span<const double> y, std::span<const double> yp,
               std::span<double> r) const;
  bool provides_jacobian() const { return true; }
  int jacobian(double t, double cj, std::span<const double> y, std::span<const double> yp,
               std::span<double> jac) const;
  std::size_t indicator_count() const { return 2; }
  std::string indicator_name(std::size_t i) const;
  int indicators(double t, std::span<const double> y, std::span<const double> yp,
                 std::span<double> g) const;
  void initial_state(double t, std::span<double> y, std::span<double> yp);
  ProblemUpdate begin_segment(double, std::span<double>, std::span<double>) { return {}; }
  ProblemUpdate handle_event(double t, std::span<double> y, std::span<double> yp,
                             std::span<const int> root_directions);
  double next_breakpoint(double) const { return std::numeric_limits<double>::infinity(); }
  int discrete_state() const { return static_cast<int>(roots_.size()); }
  int complete_state(double t, std::span<double> y, std::span<double> yp) const;

  const std::vector<ProblemRoot>& roots() const { return roots_; }

 private:
  std::vector<ProblemRoot> roots_;
};

// ---------------------------------------------------------------------------
// Running a problem with one solver

/// One solver set-up for a problem run: `name` is an integrator of the
/// registry (solver/integrator_registry.h) and `method` one of its methods
/// (empty: its default); a fixed-step method uses `step_s`, the others
/// `relative_tolerance` with atol = problem's η · rtol (see above) unless
/// `absolute_tolerances` is given (one value, or one per component).
struct ProblemSolverSettings {
  std::string name = "ida";
  std::string method;
  double relative_tolerance = 1e-8;
  std::vector<double> absolute_tolerances;  ///< empty: η · rtol
  double step_s = 1e-3;                     ///< rk4's h
  long max_steps_per_call = 1000000;        ///< between two outputs (ida, cvode, dopri5)
};

/// The outcome of one run: the state at t_end (or where it stopped), the
/// roots located, the solver statistics and the wall time of the whole run.
struct ProblemResult {
  std::string problem;
  ProblemSolverSettings settings;
  bool completed = false;
  std::string message;  ///< why it stopped, when not completed
  double t_reached = 0.0;
  std::vector<double> y_end;
  std::vector<ProblemRoot> roots;
  solver::IntegratorStatistics statistics;
  double wall_time_s = 0.0;  ///< the whole run_hybrid call [s]
  double scd = 0.0;          ///< vs the published reference (ODE problems); NaN if failed
};

/// Runs `problem` ("hires", "rober", "vdpolm", "roberts_dae") from 0 to its
/// t_end through solver::run_hybrid with one output at t_end, and measures
/// scd against the published reference (ODE problems) or, for roberts_dae,
/// against `roberts_reference_final` when given (else scd is NaN).
/// Throws std::invalid_argument for an unknown problem or solver.
ProblemResult solve_problem(const std::string& problem, const ProblemSolverSettings& settings,
                            std::span<const double> roberts_reference_final = {});

/// The problems' names in study order.
std::vector<std::string> problem_names();
/// The solvers (integrator labels, solver::integrator_labels) that apply to
/// a problem: all for hires and vdpolm; the implicit ones for rober and
/// roberts_dae (explicit methods would need ~1e14 steps: their stability
/// bound is h ≲ 3/|λ| with |λ| ≈ 1e4 over 1e11 s); never an IMEX method
/// (arkode-imex), which needs a split the problems do not declare.
std::vector<std::string> applicable_solvers(const std::string& problem);

/// idaRoberts_dns replayed through smasim's IdaIntegrator: the example's
/// tolerances, outputs at 0.4·10^k (IDA_NORMAL towards each, stop time
/// 4e10), roots logged as they come. Not through run_hybrid, whose output
/// grid is uniform: the first output time sets IDA's initial step, so only
/// this replay can reproduce the example's printed digits.
struct RobertsExampleReplay {
  std::vector<double> t;                  ///< output times reached
  std::vector<std::array<double, 3>> y;   ///< y at those times
  std::vector<long> steps;                ///< cumulative steps there
  std::vector<ProblemRoot> roots;
  bool completed = false;
  std::string message;
};
RobertsExampleReplay replay_ida_roberts_example();

}  // namespace smasim::validation
