#include "solver/ida_integrator.h"

#include <ida/ida.h>
#include <sundials/sundials_config.h>
// IDAMem, for the history repair of resume(): SUNDIALS' private layout,
// read for the version it was written against only (ida_integrator.h).
#if SUNDIALS_VERSION_MAJOR == 6 && SUNDIALS_VERSION_MINOR == 4
#include <ida/ida_impl.h>
#define SMASIM_IDA_HISTORY_REPAIR 1
#else
#define SMASIM_IDA_HISTORY_REPAIR 0
#endif
#include <nvector/nvector_serial.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <utility>

#include "solver/event_location.h"
#include "solver/reduced_ode.h"  // format_time
#include "solver/sundials_support.h"

/// y(t) and y'(t) on IDA's interpolating polynomial, as IDASolve returns
/// them at t_out and evaluates them for its root finder (bit for bit what
/// IDA's own event location saw; IDAGetDky's sums round differently).
/// Exported by libsundials_ida (ida.c, not static) but declared in no
/// installed header.
extern "C" int IDAGetSolution(void* ida_mem, realtype t, N_Vector yret, N_Vector ypret);

namespace smasim::solver {

struct IdaIntegrator::Impl {
  const DaeView& system;
  IdaOptions options;
  std::size_t n;
  std::size_t n_roots;
  /// The indicators' declared directions (hybrid_system.h): a crossing the
  /// other way is passed over, as IDASetRootDirection would.
  std::vector<int> directions;
  /// The system offers its reduced ODE: event searches run on the
  /// completed interpolant (indicators_on_interpolant).
  bool completes;
  /// Owns the context, the vectors, the matrix, the linear solver and
  /// IDA's memory; the handles below are borrowed from it.
  SundialsWorkspace sundials{ida_package()};
  void* ida = nullptr;
  N_Vector y = nullptr, yp = nullptr, ids = nullptr, abstol = nullptr;
  bool initialised = false;
  /// False between a re-initialisation and the next IDASolve: IDAReInit
  /// resets the step counters at once but the linear solver's only at the
  /// next step, so until then the segment's counts are the previous ones.
  bool segment_started = false;
  IntegratorStatistics finished_segments;
  double wall_time_s = 0.0;
  long reinitializations = 0;
  long root_stops = 0;
  long indicator_evaluations = 0;
  long double_crossings = 0;

  // Event search (event_location.h) on the interpolant of the last step.
  N_Vector y_work = nullptr, yp_work = nullptr;    ///< the interpolant's evaluations
  N_Vector y_event = nullptr, yp_event = nullptr;  ///< the state at a located event
  StepSearchCursor events;         ///< t_lo, the indicators there, their slopes
  bool stepped = false;            ///< a step since the last (re)initialisation
  /// Set by resume() until the next advance returns: IDA failing on the
  /// repaired history restarts from the segment start (y_resume, yp_resume).
  bool resumed = false;
  double t_resume = 0.0;
  std::vector<double> y_resume, yp_resume;
  bool zero_at_start = false;      ///< an indicator exactly 0 at the (re)initialisation
  N_Vector y_start = nullptr, yp_start = nullptr;  ///< the (re)initialisation's state
  std::string deferred_failure;    ///< from reinitialize, returned by the next advance
  std::string problem;             ///< why the last indicator evaluation failed

  /// IDARcheck1's look just past a start where an indicator is exactly 0:
  /// g at t0 + max(ttol/|h0|, 0.1) h0 on y0 + δ y0', and such an indicator
  /// that moved there takes that value as its reference (one that did not
  /// stays inactive until it moves). Needs h0, so runs after the first step.
  int look_past_zero_start() {
    zero_at_start = false;
    realtype h0 = 0.0;
    if (IDAGetActualInitStep(ida, &h0) != IDA_SUCCESS || h0 == 0.0) return 0;
    const double ttol = (std::abs(events.t_lo) + std::abs(h0)) * std::numeric_limits<double>::epsilon() * 100.0;
    const double small_h = std::max(ttol / std::abs(h0), 0.1) * h0;
    N_VLinearSum(1.0, y_start, small_h, yp_start, y_work);
    std::vector<double> g_plus(n_roots, 0.0);
    if (const int code = indicators(events.t_lo + small_h, y_work, yp_start, g_plus)) return code;
    for (std::size_t i = 0; i < n_roots; ++i)
      if (events.g_lo[i] == 0.0 && g_plus[i] != 0.0) events.g_lo[i] = g_plus[i];
    return 0;
  }

  Impl(const DaeView& s, const IdaOptions& o)
      : system(s), options(o), n(s.size()), n_roots(s.indicator_count()),
        directions(indicator_directions(s)), completes(s.has_reduced_ode()), events(n_roots) {}

  /// The indicators at (t, y, y'); a non-finite one is a fatal failure (a
  /// NaN must never reach a root finder). Returns the first non-zero code.
  int indicators(double t, N_Vector yy, N_Vector yyp, std::span<double> g) {
    ++indicator_evaluations;
    const int code = system.indicators(t, as_span(yy), as_span(yyp), g);
    if (code != 0) {
      problem = "the indicators returned " + describe_code(code) + " at t = " + format_time(t) + " s";
      return code;
    }
    for (std::size_t i = 0; i < g.size(); ++i)
      if (!std::isfinite(g[i])) {
        problem = "indicator " + system.indicator_name(i) + " is " + std::to_string(g[i]) + " at t = " +
                  format_time(t) + " s";
        return -1;
      }
    return 0;
  }

  /// y(t) and y'(t) on IDA's interpolating polynomial, into yy and yyp;
  /// false for a t before IDA's last step. With IDA's memory layout at
  /// hand (6.4), evaluated here from phi and psi with IDAGetSolution's
  /// coefficients and its order of summation (y = phi[0] + c_1 phi[1] +
  /// …, y' = d_1 phi[1] + d_2 phi[2] + …, term by term as its
  /// N_VLinearCombination adds them), so the values are IDAGetSolution's
  /// bit for bit at a fraction of its cost on a small system (two
  /// generic vector combinations of kused + 1 vectors per call, the event
  /// search's largest cost after IDA's own steps); else IDAGetSolution.
  bool interpolate(double t, N_Vector yy, N_Vector yyp) {
#if SMASIM_IDA_HISTORY_REPAIR
    const auto* mem = static_cast<const IDAMemRec*>(ida);
    const double tn = mem->ida_tn, hh = mem->ida_hh;
    double tfuzz = 100.0 * mem->ida_uround * (std::abs(tn) + std::abs(hh));
    if (hh < 0.0) tfuzz = -tfuzz;
    if ((t - (tn - mem->ida_hused - tfuzz)) * hh < 0.0) return false;
    const int order = mem->ida_kused == 0 ? 1 : mem->ida_kused;
    std::array<double, 6> cvals{}, dvals{};
    const double delt = t - tn;
    double c = 1.0, d = 0.0, gam = delt / mem->ida_psi[0];
    cvals[0] = c;
    for (int j = 1; j <= order; ++j) {
      d = d * gam + c / mem->ida_psi[j - 1];
      c = c * gam;
      gam = (delt + mem->ida_psi[j - 1]) / mem->ida_psi[j];
      cvals[j] = c;
      dvals[j - 1] = d;
    }
    double* out_y = NV_DATA_S(yy);
    double* out_yp = NV_DATA_S(yyp);
    for (std::size_t i = 0; i < n; ++i) {
      double sum_y = NV_Ith_S(mem->ida_phi[0], i);
      double sum_yp = dvals[0] * NV_Ith_S(mem->ida_phi[1], i);
      for (int j = 1; j <= order; ++j) sum_y = cvals[j] * NV_Ith_S(mem->ida_phi[j], i) + sum_y;
      for (int j = 2; j <= order; ++j) sum_yp = dvals[j - 1] * NV_Ith_S(mem->ida_phi[j], i) + sum_yp;
      out_y[i] = sum_y;
      out_yp[i] = sum_yp;
    }
    return true;
#else
    return IDAGetSolution(ida, t, yy, yyp) == IDA_SUCCESS;
#endif
  }

  /// The indicators on IDA's interpolant at t (into y_work, yp_work),
  /// completed when the system offers its reduced ODE (ida_integrator.h):
  /// the differential components from the interpolant, the algebraic ones
  /// and y' from them, so that the state at a located event meets the
  /// algebraic equations and shows the crossing the search found.
  int indicators_on_interpolant(double t, std::span<double> g) {
    if (!interpolate(t, y_work, yp_work)) {
      problem = "t = " + format_time(t) + " s lies outside IDA's last step";
      return -1;
    }
    if (completes) {
      if (const int code = system.complete_state(t, as_span(y_work), as_span(yp_work))) {
        problem = "the state on IDA's interpolant at t = " + format_time(t) + " s could not be completed (" +
                  describe_code(code) + ")";
        return code;
      }
    }
    return indicators(t, y_work, yp_work, g);
  }

  static int residual(realtype t, N_Vector yy, N_Vector yyp, N_Vector rr, void* data) {
    auto* self = static_cast<Impl*>(data);
    return self->system.residual(t, as_span(yy), as_span(yyp), as_span(rr));
  }

  static int jacobian(realtype t, realtype cj, N_Vector yy, N_Vector yyp, N_Vector, SUNMatrix jac,
                      void* data, N_Vector, N_Vector, N_Vector) {
    auto* self = static_cast<Impl*>(data);
    // SUNDIALS' dense matrix stores columns contiguously: column-major.
    std::span<double> entries(SUNDenseMatrix_Data(jac),
                              static_cast<std::size_t>(SUNDenseMatrix_LData(jac)));
    return self->system.jacobian(t, cj, as_span(yy), as_span(yyp), entries);
  }

  IntegratorStatistics current_segment() const {
    IntegratorStatistics s;
    if (!initialised || !segment_started) return s;
    long v = 0;
    if (IDAGetNumSteps(ida, &v) == IDA_SUCCESS) s.steps = v;
    if (IDAGetNumErrTestFails(ida, &v) == IDA_SUCCESS) s.rejected_steps = v;
    long res = 0, lin_res = 0;
    IDAGetNumResEvals(ida, &res);
    IDAGetNumLinResEvals(ida, &lin_res);
    s.residual_evaluations = res + lin_res;
    if (IDAGetNumJacEvals(ida, &v) == IDA_SUCCESS) s.jacobian_evaluations = v;
    if (IDAGetNumNonlinSolvIters(ida, &v) == IDA_SUCCESS) s.nonlinear_iterations = v;
    if (IDAGetNumNonlinSolvConvFails(ida, &v) == IDA_SUCCESS) s.nonlinear_convergence_failures = v;
    return s;
  }
};

IdaIntegrator::IdaIntegrator(const DaeView& system, const IdaOptions& options)
    : impl_(std::make_unique<Impl>(system, options)) {
  Impl& m = *impl_;
  if (!(options.relative_tolerance > 0.0) || !std::isfinite(options.relative_tolerance))
    throw SolverSetupError("IDA set-up: relative tolerance must be positive and finite");
  if (options.absolute_tolerances.size() != 1 && options.absolute_tolerances.size() != m.n)
    throw SolverSetupError("IDA set-up: give 1 or " + std::to_string(m.n) +
                           " absolute tolerances, got " +
                           std::to_string(options.absolute_tolerances.size()));
  for (double a : options.absolute_tolerances)
    if (!(a > 0.0) || !std::isfinite(a))
      throw SolverSetupError("IDA set-up: absolute tolerances must be positive and finite");

  m.y = m.sundials.new_vector(m.n);
  m.yp = m.sundials.new_vector(m.n);
  m.ids = m.sundials.new_vector(m.n);
  m.abstol = m.sundials.new_vector(m.n);
  system.differential_ids(as_span(m.ids));
  auto abstol = as_span(m.abstol);
  for (std::size_t i = 0; i < m.n; ++i)
    abstol[i] = options.absolute_tolerances.size() == 1 ? options.absolute_tolerances[0]
                                                        : options.absolute_tolerances[i];
  m.y_work = m.sundials.new_vector(m.n);
  m.yp_work = m.sundials.new_vector(m.n);
  m.y_event = m.sundials.new_vector(m.n);
  m.yp_event = m.sundials.new_vector(m.n);
  m.y_start = m.sundials.new_vector(m.n);
  m.yp_start = m.sundials.new_vector(m.n);
  m.ida = m.sundials.adopt_memory(IDACreate(m.sundials.context()), "IDACreate");
}

IdaIntegrator::~IdaIntegrator() = default;

void IdaIntegrator::accumulate_segment() {
  Impl& m = *impl_;
  m.finished_segments += m.current_segment();
}

void IdaIntegrator::reinitialize(double t, std::span<const double> y, std::span<const double> yp) {
  start(t, y, yp);
}

namespace {
/// A state that differs from IDA's own by more than its error weights
/// (‖Δy‖ > 1, WRMS) jumped: that is a restart, not a kink.
constexpr double kResumeJump = 1.0;
/// The central differences' offset, as a fraction of IDA's last step h:
/// on the solution's own time scale (not the clock's: √ε max(1 s, |t|)
/// grows with t and would reach h on a long run). The differences then
/// give the new branch's y'' and y''' as seen over the next step, the
/// span the repaired history must match; far smaller offsets (ε^(1/4) h
/// and below) see the noise of the state completion's own Newton solve in
/// the second difference (measured on the closed-loop step at rtol 1e-8:
/// 12 534 steps with h/10, 12 906 and a larger error with h/30, 29 648
/// with ε^(1/4) h, measured with the second-order repair; 12 301 with h/10
/// and the third-order one).
constexpr double kResumeProbe = 0.1;
/// The correction polynomial's degree: a cubic (ida_integrator.h).
constexpr int kResumeDegree = 3;
}  // namespace

void IdaIntegrator::resume(double t, std::span<const double> y, std::span<const double> yp) {
#if !SMASIM_IDA_HISTORY_REPAIR
  start(t, y, yp);
#else
  Impl& m = *impl_;
  // t may differ from where IDA returned by the driver's same-instant
  // resolution (an output time a hair before the stop); IDA's round-off
  // scale is far tighter, so such a start is resumed from IDA's t.
  if (!m.initialised || !m.stepped || !m.deferred_failure.empty() ||
      !(std::abs(t - t_) <= 1e-12 * std::max(1.0, std::abs(t)))) {
    start(t, y, yp);
    return;
  }
  // IDA's error weights 1/(rtol |y_i| + atol_i) at its current point.
  m.sundials.check(IDAGetErrWeights(m.ida, m.y_work), "IDAGetErrWeights");
  const auto w = as_span(m.y_work);
  const auto own_y = as_span(m.y), own_yp = as_span(m.yp);
  double jump = 0.0;
  for (std::size_t i = 0; i < m.n; ++i) jump += std::pow((y[i] - own_y[i]) * w[i], 2);
  if (!(std::sqrt(jump / static_cast<double>(m.n)) <= kResumeJump)) {
    start(t, y, yp);
    return;
  }
  // The indicators' reference under the system's current input; one
  // exactly at 0 needs a start's look past it (IDARcheck1): restart.
  std::vector<double> g(m.n_roots, 0.0);
  if (m.n_roots > 0) {
    std::copy(y.begin(), y.end(), as_span(m.y_event).begin());
    std::copy(yp.begin(), yp.end(), as_span(m.yp_event).begin());
    if (m.indicators(t, m.y_event, m.yp_event, g) != 0 || std::find(g.begin(), g.end(), 0.0) != g.end()) {
      start(t, y, yp);
      return;
    }
  }
  // The history repair (ida_integrator.h): phi[0] = y_n, phi[1] = y_n −
  // y_{n−1} = psi[0] · [y_n, y_{n−1}] with psi[0] = t_n − t_{n−1}, the
  // higher phi[j] = psi[0]…psi[j−1] [y_n, …, y_{n−j}] the higher modified
  // divided differences. The new branch continued backwards is the old
  // one plus a correction polynomial: to first order Δy + Δy' s (Δy adds
  // to phi[0], psi[0] Δy' to phi[1]); the higher-order terms when IDA's
  // history holds them (order ≥ 2, ≥ 3) and the system offers its reduced
  // ODE. In all, the correction is the polynomial p(s) = Δy + Δy' s + Δy'' s²/2 + Δy''' s³/6
  // (s = t − t_n), and phi[j] grows by psi[0]…psi[j−1] times p's divided
  // difference over the nodes 0, −psi[0], …, −psi[j−1] (for j = 1 that is
  // psi[0] Δy' − psi[0]² Δy''/2 + …). y'' and y''' of the new branch by
  // central differences of its rates around t (complete_state at
  // y ± δ y' + δ²/2 y''), of the old one on IDA's interpolant.
  auto* ida = static_cast<IDAMem>(m.ida);
  const int order = ida->ida_kused;
  const int degree = std::min(order, kResumeDegree);
  // c[i][k]: the correction's Taylor coefficient of s^k, Δy^(k)/k!.
  std::vector<std::array<double, kResumeDegree + 1>> c(m.n, std::array<double, kResumeDegree + 1>{});
  for (std::size_t i = 0; i < m.n; ++i) {
    c[i][0] = y[i] - own_y[i];
    c[i][1] = yp[i] - own_yp[i];
  }
  if (degree >= 2 && m.completes) {
    const double h_scale = ida->ida_hused > 0.0 ? ida->ida_hused : std::abs(ida->ida_hh);
    const double delta = kResumeProbe * h_scale;
    // der[k][i]: y^(k) of the new branch, k = 2, 3, from the rates f = y'
    // at t ± δ (y'' = (f₊ − f₋)/2δ, y''' = (f₊ − 2f + f₋)/δ²); the states
    // there follow the Taylor polynomial of the previous pass, one more
    // derivative per pass (the symmetric stencil cancels the odd errors).
    // A quartic term by a five-point stencil was tried and measured worse
    // (10 998 steps, 1453 error-test failures and 1.2e-6° at rtol 1e-8
    // against 12 301, 554 and 3.1e-7°): y'''' of the new branch minus
    // that of IDA's order-4 polynomial is mostly the latter's error.
    std::array<std::vector<double>, kResumeDegree + 1> der;
    for (auto& d : der) d.assign(m.n, 0.0);
    std::vector<double> y_at(m.n), f_minus(m.n), f_plus(m.n);
    bool ok = true;
    for (int pass = 0; pass < degree - 1 && ok; ++pass) {
      for (const double s : {-delta, delta}) {
        for (std::size_t i = 0; i < m.n; ++i) {
          double taylor = 0.0;  // s²/2 y'' + s³/6 y''' over s, by Horner
          for (int k = kResumeDegree; k >= 2; --k) taylor = s / k * (der[k][i] + taylor);
          y_at[i] = y[i] + s * (yp[i] + taylor);
        }
        ok = ok && m.system.complete_state(t + s, y_at, s < 0.0 ? f_minus : f_plus) == 0;
      }
      for (std::size_t i = 0; i < m.n && ok; ++i) {
        der[2][i] = (f_plus[i] - f_minus[i]) / (2.0 * delta);
        der[3][i] = (f_plus[i] - 2.0 * yp[i] + f_minus[i]) / (delta * delta);
      }
    }
    double factorial = 1.0;
    for (int k = 2; k <= degree && ok; ++k) {
      factorial *= k;
      if (IDAGetDky(m.ida, t_, k, m.yp_work) != IDA_SUCCESS) break;
      const auto old_k = as_span(m.yp_work);
      for (std::size_t i = 0; i < m.n; ++i) {
        const double v = (der[k][i] - old_k[i]) / factorial;
        c[i][k] = std::isfinite(v) ? v : 0.0;
      }
    }
  }
  {
    // The nodes of phi[0…top]: s_0 = 0, s_j = −psi[j−1]; the higher
    // differences of the correction polynomial are 0 (not added: only
    // their round-off).
    const int top = std::min(order, kResumeDegree);
    std::array<double, kResumeDegree + 1> nodes{};
    for (int j = 1; j <= top; ++j) nodes[j] = -ida->ida_psi[j - 1];
    for (std::size_t i = 0; i < m.n; ++i) {
      // Newton's divided differences of p over the nodes, in place.
      std::array<double, kResumeDegree + 1> dd{};
      for (int j = 0; j <= top; ++j) {
        const double s = nodes[j];
        double v = 0.0;
        for (int k = kResumeDegree; k >= 0; --k) v = v * s + c[i][k];
        dd[j] = v;
      }
      for (int level = 1; level <= top; ++level)
        for (int j = top; j >= level; --j) dd[j] = (dd[j] - dd[j - 1]) / (nodes[j] - nodes[j - level]);
      double scale = 1.0;
      for (int j = 0; j <= top; ++j) {
        NV_Ith_S(ida->ida_phi[j], i) += scale * dd[j];
        scale *= ida->ida_psi[j];
      }
    }
  }
  // IDA shortened its last step to land on t (IDASetStopTime), possibly
  // to a sliver, and would grow the next one from there by at most 2× a
  // step: after a sliver (< 1 % of the step before) the next step is
  // tried at a tenth of the step before instead (the error test cuts it if
  // it must). Larger shortened steps are left to IDA's own choice.
  long steps = 0;
  if (IDAGetNumSteps(m.ida, &steps) == IDA_SUCCESS && steps >= 2) {
    const double h_before = ida->ida_psi[1] - ida->ida_psi[0];
    if (ida->ida_hh < 0.01 * h_before) ida->ida_hh = 0.1 * h_before;
  }
  std::copy(y.begin(), y.end(), as_span(m.y).begin());
  std::copy(yp.begin(), yp.end(), as_span(m.yp).begin());
  m.events.g_lo = std::move(g);
  m.events.restart(t_);
  m.resumed = true;
  m.t_resume = t;
  m.y_resume.assign(y.begin(), y.end());
  m.yp_resume.assign(yp.begin(), yp.end());
#endif
}

void IdaIntegrator::start(double t, std::span<const double> y, std::span<const double> yp) {
  Impl& m = *impl_;
  m.resumed = false;
  SundialsWorkspace& sundials = m.sundials;
  std::copy(y.begin(), y.end(), as_span(m.y).begin());
  std::copy(yp.begin(), yp.end(), as_span(m.yp).begin());
  t_ = t;
  if (!m.initialised) {
    sundials.check(IDAInit(m.ida, &Impl::residual, t, m.y, m.yp), "IDAInit");
    sundials.check(IDASetUserData(m.ida, &m), "IDASetUserData");
    sundials.check(IDASVtolerances(m.ida, m.options.relative_tolerance, m.abstol), "IDASVtolerances");
    sundials.check(IDASetId(m.ida, m.ids), "IDASetId");
    sundials.check(IDASetMaxNumSteps(m.ida, m.options.max_steps_per_call), "IDASetMaxNumSteps");
    sundials.check(IDASetMaxOrd(m.ida, m.options.max_order), "IDASetMaxOrd");
    if (m.options.max_step > 0.0)
      sundials.check(IDASetMaxStep(m.ida, m.options.max_step), "IDASetMaxStep");
    sundials.create_dense_linear_solver(m.y);
    sundials.check_linear(IDASetLinearSolver(m.ida, sundials.linear_solver(), sundials.matrix()),
                   "IDASetLinearSolver");
    if (m.system.provides_jacobian())
      sundials.check_linear(IDASetJacFn(m.ida, &Impl::jacobian), "IDASetJacFn");
    m.initialised = true;
  } else {
    accumulate_segment();
    m.segment_started = false;
    sundials.check(IDAReInit(m.ida, t, m.y, m.yp), "IDAReInit");
    ++m.reinitializations;
  }
  // The indicators at the start (IDARcheck1's evaluation): the reference
  // of the first search; one IDA cannot evaluate is returned by advance.
  m.events.restart(t);
  m.stepped = false;
  m.deferred_failure.clear();
  if (m.n_roots > 0 && m.indicators(t, m.y, m.yp, m.events.g_lo) != 0)
    m.deferred_failure = "IDA failed at t = " + format_time(t) + " s with IDA_RTFUNC_FAIL (" + m.problem + ")";
  m.zero_at_start = std::find(m.events.g_lo.begin(), m.events.g_lo.end(), 0.0) != m.events.g_lo.end();
  if (m.zero_at_start) {
    N_VScale(1.0, m.y, m.y_start);
    N_VScale(1.0, m.yp, m.yp_start);
  }
}

namespace {
/// IDA's round-off scale at its current point, 100 u (|t_n| + |h|): the
/// bracket width of its root finder and its "same time" for returns.
double ida_roundoff(void* ida) {
  realtype tn = 0.0, hh = 0.0;
  IDAGetCurrentTime(ida, &tn);
  IDAGetCurrentStep(ida, &hh);
  return (std::abs(tn) + std::abs(hh)) * std::numeric_limits<double>::epsilon() * 100.0;  // IDA's order
}
}  // namespace

/// Searches [t_lo, t_hi] of the last step for the earliest event; a found
/// one is returned in `result` (outcome root, y at the event in y_event).
/// Returns false on a failure (result says which).
bool IdaIntegrator::search_events(double t_hi, StepResult& result) {
  Impl& m = *impl_;
  auto fail = [&](int code, const std::string& what) {
    // Report the farthest point IDA reached: y(t_n).
    realtype tn = t_;
    if (IDAGetCurrentTime(m.ida, &tn) == IDA_SUCCESS && IDAGetSolution(m.ida, tn, m.y, m.yp) == IDA_SUCCESS)
      t_ = tn;
    result.outcome = StepOutcome::failure;
    result.t = t_;
    result.return_code = code;
    result.message = "IDA failed at t = " + format_time(t_) + " s with IDA_RTFUNC_FAIL (" + what + ")";
    return false;
  };
  const StepSearchResult search = search_step(
      m.events, t_hi,
      InterpolantSearch{.integrator = name(),
                        .time_tolerance = ida_roundoff(m.ida),
                        .double_crossings = m.options.double_crossings,
                        .root_directions = m.directions,
                        .indicators_at = [&](double t, std::span<double> g) { return m.indicators_on_interpolant(t, g); },
                        .keep =
                            [&] {
                              N_VScale(1.0, m.y_work, m.y_event);
                              N_VScale(1.0, m.yp_work, m.yp_event);
                            },
                        .indicator_name = [&](std::size_t i) { return m.system.indicator_name(i); },
                        .problem = [&] { return m.problem; }},
      result.warnings);
  m.double_crossings += search.hidden_pairs;
  if (search.outcome == StepSearchOutcome::failed)
    return fail(search.code, search.failure == StepSearchFailure::at_end
                                 ? m.problem
                                 : m.problem + " (" + failure_context(search.failure) + ")");
  if (search.outcome == StepSearchOutcome::no_event) return true;
  if (!search.kept) {  // at the search's end, where g_hi was evaluated (completed as there)
    if (const int code = IDAGetSolution(m.ida, t_hi, m.y_event, m.yp_event); code != IDA_SUCCESS)
      return fail(code, m.problem + " (IDAGetSolution at the event search's end)");
    if (m.completes && m.system.complete_state(t_hi, as_span(m.y_event), as_span(m.yp_event)) != 0)
      return fail(IDA_RTFUNC_FAIL, m.problem + " (completing the state at the event search's end)");
  }
  N_VScale(1.0, m.y_event, m.y);
  N_VScale(1.0, m.yp_event, m.yp);
  t_ = search.t;
  result.outcome = StepOutcome::root;
  result.t = search.t;
  result.root_directions = search.directions;
  ++m.root_stops;
  return true;
}

StepResult IdaIntegrator::advance(double t_out, double t_stop) {
  Impl& m = *impl_;
  const bool resumed = std::exchange(m.resumed, false);
  StepResult result = advance_once(t_out, t_stop);
  if (resumed && result.outcome == StepOutcome::failure) {
    // The repaired history did not carry IDA across the kink (a failure
    // IDA's own restart might not have): restart from the segment start,
    // as the driver did before resume existed, and try once more.
    const std::vector<double> y0 = m.y_resume, yp0 = m.yp_resume;
    start(m.t_resume, y0, yp0);
    result = advance_once(t_out, t_stop);
  }
  return result;
}

StepResult IdaIntegrator::advance_once(double t_out, double t_stop) {
  Impl& m = *impl_;
  StepResult result;
  result.t = t_;
  const auto start = std::chrono::steady_clock::now();
  struct Clock {  // adds this call's wall time on every return
    Impl& m;
    std::chrono::steady_clock::time_point start;
    ~Clock() { m.wall_time_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); }
  } clock{m, start};
  if (!m.deferred_failure.empty()) {
    result.outcome = StepOutcome::failure;
    result.return_code = IDA_RTFUNC_FAIL;
    result.message = m.deferred_failure;
    return result;
  }
  t_out = std::min(t_out, t_stop);
  m.sundials.clear_last_error();
  int flag = IDASetStopTime(m.ida, t_stop);
  bool at_stop = false;  // IDA returned y(t_stop)
  long steps_here = 0;
  while (flag == IDA_SUCCESS || flag == IDA_TSTOP_RETURN) {
    if (m.stepped) {
      // The part of the last step not yet searched, up to t_out (IDA's
      // own schedule in normal mode: a root beyond t_out waits for the
      // next call); a sliver within IDA's round-off is not searched.
      realtype tn = t_;
      IDAGetCurrentTime(m.ida, &tn);
      const double t_hi = std::min(tn, t_out);
      if (t_hi - m.events.t_lo > ida_roundoff(m.ida)) {
        if (!search_events(t_hi, result)) return result;
        if (result.outcome == StepOutcome::root) return result;
      }
      if (tn >= t_out || at_stop) {
        if (!(at_stop && t_out == t_stop)) {
          const int code = IDAGetSolution(m.ida, t_out, m.y, m.yp);
          if (code != IDA_SUCCESS) {
            result.outcome = StepOutcome::failure;
            result.t = t_;
            result.return_code = code;
            result.message = "IDA failed at t = " + format_time(t_) + " s: IDAGetSolution at t_out = " +
                             format_time(t_out) + " s returned " + m.sundials.flag_name(code);
            return result;
          }
        }
        t_ = t_out;
        result.outcome = StepOutcome::reached;
        result.t = t_out;
        result.return_code = at_stop ? IDA_TSTOP_RETURN : IDA_SUCCESS;
        return result;
      }
    }
    if (steps_here >= m.options.max_steps_per_call) {
      flag = IDA_TOO_MUCH_WORK;
      break;
    }
    realtype t_return = t_;
    m.segment_started = true;
    if (!m.stepped) {
      // The first step after a (re)initialisation: IDA's initial step
      // size comes from t_out, as in its normal mode.
      flag = IDASolve(m.ida, t_out, &t_return, m.y, m.yp, IDA_ONE_STEP);
    } else {
      // Exactly one step, returned by normal mode's "t_n passed t_out"
      // test: one-step mode would shorten IDA's next step size towards
      // t_stop before returning, and the search's bracket (from that
      // step size, as IDARootfind's) would then differ from IDA's own.
      realtype tn = t_;
      IDAGetCurrentTime(m.ida, &tn);
      flag = IDASolve(m.ida, std::nextafter(tn, std::numeric_limits<double>::infinity()), &t_return, m.y,
                      m.yp, IDA_NORMAL);
    }
    ++steps_here;
    if (flag == IDA_SUCCESS || flag == IDA_TSTOP_RETURN) {
      m.stepped = true;
      at_stop = flag == IDA_TSTOP_RETURN;
      if (m.zero_at_start) {
        if (const int code = m.look_past_zero_start()) {
          result.outcome = StepOutcome::failure;
          result.return_code = IDA_RTFUNC_FAIL;
          result.message = "IDA failed at t = " + format_time(t_) + " s with IDA_RTFUNC_FAIL (" + m.problem +
                           ", code " + describe_code(code) + ")";
          return result;
        }
      }
    } else {
      t_ = t_return;
    }
  }
  // Report the farthest point IDA reached, y(t_n) (IDASolve's normal mode
  // returns that on every failure).
  realtype tn = t_;
  if (m.stepped && IDAGetCurrentTime(m.ida, &tn) == IDA_SUCCESS && std::isfinite(tn) &&
      IDAGetSolution(m.ida, tn, m.y, m.yp) == IDA_SUCCESS)
    t_ = tn;
  result.t = t_;
  result.return_code = flag;
  result.outcome = StepOutcome::failure;
  std::ostringstream msg;
  msg << "IDA failed at t = " << t_ << " s with " << m.sundials.flag_name(flag);
  if (flag == IDA_TOO_MUCH_WORK)
    msg << " (" << m.options.max_steps_per_call << " steps without reaching t_out = " << format_time(t_out)
        << " s)";
  else if (!m.sundials.last_error().empty())
    msg << " (" << m.sundials.last_error() << ")";
  result.message = msg.str();
  return result;
}

double IdaIntegrator::t_reached() const {
  realtype tn = t_;
  if (impl_->initialised && impl_->stepped && IDAGetCurrentTime(impl_->ida, &tn) == IDA_SUCCESS) return tn;
  return t_;
}

std::span<const double> IdaIntegrator::y() const { return as_span(impl_->y); }
std::span<const double> IdaIntegrator::yp() const { return as_span(impl_->yp); }

IntegratorStatistics IdaIntegrator::statistics() const {
  IntegratorStatistics s = impl_->finished_segments;
  s += impl_->current_segment();
  s.wall_time_s = impl_->wall_time_s;
  s.reinitializations = impl_->reinitializations;
  s.root_stops = impl_->root_stops;
  s.indicator_evaluations = impl_->indicator_evaluations;
  s.double_crossings = impl_->double_crossings;
  return s;
}

}  // namespace smasim::solver
