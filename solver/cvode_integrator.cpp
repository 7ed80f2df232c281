#include "solver/cvode_integrator.h"

#include <cvode/cvode.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#include "solver/reduced_ode.h"
#include "solver/sundials_support.h"

namespace smasim::solver {

struct CvodeIntegrator::Impl {
  ReducedOde ode;
  CvodeOptions options;
  std::size_t m;
  std::size_t n_roots;
  /// Owns the context, the vectors, the matrix, the linear solver and
  /// CVODE's memory; the handles below are borrowed from it.
  SundialsWorkspace sundials{cvode_package()};
  void* cvode = nullptr;
  N_Vector x = nullptr, abstol = nullptr;
  bool initialised = false;
  /// No CVode call since the last (re)initialisation: CVodeReInit resets
  /// the integrator's counters at once but the linear solver's (Jacobian
  /// evaluations) only at the next step, so the segment counts nothing yet.
  bool fresh_segment = true;
  std::vector<double> y, yp;             ///< completed at the time of the last return
  std::vector<double> y_root, yp_root;   ///< the root function's completion
  IntegratorStatistics finished_segments;
  double wall_time_s = 0.0;
  long reinitializations = 0;
  long root_stops = 0;

  Impl(const DaeView& s, const CvodeOptions& o)
      : ode(s), options(o), m(ode.size()), n_roots(ode.indicator_count()),
        y(ode.full_size(), 0.0), yp(ode.full_size(), 0.0),
        y_root(ode.full_size(), 0.0), yp_root(ode.full_size(), 0.0) {}

  static int rhs(realtype t, N_Vector xx, N_Vector xdot, void* data) {
    auto* self = static_cast<Impl*>(data);
    return self->ode.rhs(t, as_span(xx), as_span(xdot));
  }

  /// Any failure here is fatal for CVODE (CV_RTFUNC_FAIL): a NaN indicator
  /// would otherwise send the root finder round for ever.
  static int roots(realtype t, N_Vector xx, realtype* gout, void* data) {
    auto* self = static_cast<Impl*>(data);
    if (self->ode.complete(t, as_span(xx), self->y_root, self->yp_root) != 0) return -1;
    return self->ode.indicators(t, self->y_root, self->yp_root, {gout, self->n_roots}) == 0 ? 0 : -1;
  }

  IntegratorStatistics current_segment() const {
    IntegratorStatistics s;
    if (!initialised || fresh_segment) return s;
    long v = 0;
    if (CVodeGetNumSteps(cvode, &v) == CV_SUCCESS) s.steps = v;
    if (CVodeGetNumErrTestFails(cvode, &v) == CV_SUCCESS) s.rejected_steps = v;
    if (CVodeGetNumJacEvals(cvode, &v) == CV_SUCCESS) s.jacobian_evaluations = v;
    if (CVodeGetNumNonlinSolvIters(cvode, &v) == CV_SUCCESS) s.nonlinear_iterations = v;
    if (CVodeGetNumNonlinSolvConvFails(cvode, &v) == CV_SUCCESS) s.nonlinear_convergence_failures = v;
    return s;
  }
};

CvodeIntegrator::CvodeIntegrator(const DaeView& system, const CvodeOptions& options)
    : impl_(std::make_unique<Impl>(system, options)) {
  Impl& m = *impl_;
  const std::size_t n = m.ode.full_size();
  if (!(options.relative_tolerance > 0.0) || !std::isfinite(options.relative_tolerance))
    throw SolverSetupError("CVODE set-up: relative tolerance must be positive and finite");
  const std::size_t count = options.absolute_tolerances.size();
  if (count != 1 && count != n && count != m.m)
    throw SolverSetupError("CVODE set-up: give 1, " + std::to_string(n) + " (per component of y) or " +
                           std::to_string(m.m) + " (per differential component) absolute tolerances, got " +
                           std::to_string(count));
  for (double a : options.absolute_tolerances)
    if (!(a > 0.0) || !std::isfinite(a))
      throw SolverSetupError("CVODE set-up: absolute tolerances must be positive and finite");
  if (options.max_order < 1 || options.max_order > 5)
    throw SolverSetupError("CVODE set-up: the BDF order limit must be 1…5, got " +
                           std::to_string(options.max_order));
  if (options.max_steps_per_call <= 0)
    throw SolverSetupError("CVODE set-up: max_steps_per_call must be positive");
  if (!(options.max_step >= 0.0))
    throw SolverSetupError("CVODE set-up: max_step must be ≥ 0 (0: no limit)");

  m.x = m.sundials.new_vector(m.m);
  m.abstol = m.sundials.new_vector(m.m);
  auto abstol = as_span(m.abstol);
  const auto index = m.ode.differential_indices();
  for (std::size_t k = 0; k < m.m; ++k)
    abstol[k] = count == 1 ? options.absolute_tolerances[0]
                : count == n ? options.absolute_tolerances[index[k]]
                             : options.absolute_tolerances[k];
  m.cvode = m.sundials.adopt_memory(CVodeCreate(CV_BDF, m.sundials.context()), "CVodeCreate");
}

CvodeIntegrator::~CvodeIntegrator() = default;

void CvodeIntegrator::reinitialize(double t, std::span<const double> y, std::span<const double> yp) {
  Impl& m = *impl_;
  SundialsWorkspace& sundials = m.sundials;
  std::copy(y.begin(), y.end(), m.y.begin());
  std::copy(yp.begin(), yp.end(), m.yp.begin());
  m.ode.set_guess(y);
  m.ode.gather(y, as_span(m.x));
  t_ = t;
  if (!m.initialised) {
    sundials.check(CVodeInit(m.cvode, &Impl::rhs, t, m.x), "CVodeInit");
    sundials.check(CVodeSetUserData(m.cvode, &m), "CVodeSetUserData");
    sundials.check(CVodeSVtolerances(m.cvode, m.options.relative_tolerance, m.abstol),
                   "CVodeSVtolerances");
    sundials.check(CVodeSetMaxNumSteps(m.cvode, m.options.max_steps_per_call), "CVodeSetMaxNumSteps");
    sundials.check(CVodeSetMaxOrd(m.cvode, m.options.max_order), "CVodeSetMaxOrd");
    if (m.options.max_step > 0.0)
      sundials.check(CVodeSetMaxStep(m.cvode, m.options.max_step), "CVodeSetMaxStep");
    sundials.create_dense_linear_solver(m.x);
    // No CVodeSetJacFn: difference-quotient Jacobian.
    sundials.check_linear(CVodeSetLinearSolver(m.cvode, sundials.linear_solver(), sundials.matrix()),
                   "CVodeSetLinearSolver");
    if (m.n_roots > 0)
      sundials.check(CVodeRootInit(m.cvode, static_cast<int>(m.n_roots), &Impl::roots), "CVodeRootInit");
    m.initialised = true;
    m.fresh_segment = true;
    return;
  }
  m.finished_segments += m.current_segment();
  m.fresh_segment = true;
  sundials.check(CVodeReInit(m.cvode, t, m.x), "CVodeReInit");
  ++m.reinitializations;
}

StepResult CvodeIntegrator::advance(double t_out, double t_stop) {
  Impl& m = *impl_;
  StepResult result;
  result.t = t_;
  if (!m.initialised) {
    result.outcome = StepOutcome::failure;
    result.return_code = CV_MEM_NULL;
    result.message = "CVODE failed: advance called before reinitialize";
    return result;
  }
  // Nothing to do (CVODE would reject a t_out this close to its start).
  if (t_out <= t_ + 4.0 * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(t_)))
    return result;
  const auto start = std::chrono::steady_clock::now();
  m.sundials.clear_last_error();
  m.ode.clear_problem();
  m.fresh_segment = false;
  int flag = CVodeSetStopTime(m.cvode, t_stop);
  realtype t_return = t_;
  if (flag == CV_SUCCESS) flag = CVode(m.cvode, std::min(t_out, t_stop), m.x, &t_return, CV_NORMAL);
  t_ = t_return;
  result.t = t_return;
  result.return_code = flag;
  std::string problem;  // what the model's functions said, if anything
  auto fail = [&](const std::string& code, const std::string& detail) {
    result.outcome = StepOutcome::failure;
    std::ostringstream msg;
    msg << "CVODE failed at t = " << t_return << " s with " << code;
    if (!detail.empty()) msg << " (" << detail << ")";
    if (problem.empty()) problem = m.ode.last_problem();
    if (!problem.empty()) msg << "; " << problem;
    result.message = msg.str();
  };
  if (flag == CV_ROOT_RETURN || flag == CV_SUCCESS || flag == CV_TSTOP_RETURN) {
    // The returned state, completed (one complete_state call).
    if (m.ode.complete(t_return, as_span(m.x), m.y, m.yp) != 0) {
      fail("CV_SUCCESS", "but the returned state could not be completed");
    } else if (flag == CV_ROOT_RETURN) {
      result.outcome = StepOutcome::root;
      result.root_directions.assign(m.n_roots, 0);
      const int info = CVodeGetRootInfo(m.cvode, result.root_directions.data());
      if (info != CV_SUCCESS)
        fail(m.sundials.flag_name(info), "CVodeGetRootInfo after a root return");
      else ++m.root_stops;
    } else {
      result.outcome = StepOutcome::reached;
    }
  } else {
    // Report the farthest point CVODE reached (its returned t and x need
    // not agree after a root-function failure): x(t_n) from its history.
    problem = m.ode.last_problem();
    realtype t_current = t_return;
    if (CVodeGetCurrentTime(m.cvode, &t_current) == CV_SUCCESS &&
        CVodeGetDky(m.cvode, t_current, 0, m.x) == CV_SUCCESS) {
      t_ = t_return = t_current;
      result.t = t_current;
    }
    m.ode.complete(t_return, as_span(m.x), m.y, m.yp);
    fail(m.sundials.flag_name(flag), m.sundials.last_error());
  }
  m.wall_time_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

std::span<const double> CvodeIntegrator::y() const { return impl_->y; }
std::span<const double> CvodeIntegrator::yp() const { return impl_->yp; }

IntegratorStatistics CvodeIntegrator::statistics() const {
  IntegratorStatistics s = impl_->finished_segments;
  s += impl_->current_segment();
  s.residual_evaluations = impl_->ode.completions();
  s.indicator_evaluations = impl_->ode.indicator_evaluations();
  s.wall_time_s = impl_->wall_time_s;
  s.reinitializations = impl_->reinitializations;
  s.root_stops = impl_->root_stops;
  return s;
}

}  // namespace smasim::solver
