#include "solver/cvode_integrator.h"

#include <cvode/cvode.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#include "solver/event_location.h"
#include "solver/reduced_ode.h"
#include "solver/sundials_support.h"

namespace smasim::solver {

struct CvodeIntegrator::Impl {
  ReducedOde ode;
  CvodeOptions options;
  std::size_t m;
  std::size_t n_roots;
  /// The indicators' declared directions (hybrid_system.h): a crossing the
  /// other way is passed over, as CVodeSetRootDirection would.
  std::vector<int> directions;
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
  long double_crossings = 0;

  // Event search (event_location.h) on the interpolant of the last step.
  N_Vector x_work = nullptr, x_event = nullptr;  ///< interpolated x; x at a located event
  StepSearchCursor events;         ///< t_lo, the indicators there, their slopes
  bool stepped = false;            ///< a step since the last (re)initialisation
  std::string deferred_failure;    ///< from reinitialize, returned by the next advance

  Impl(const DaeView& s, const CvodeOptions& o)
      : ode(s), options(o), m(ode.size()), n_roots(ode.indicator_count()),
        directions(indicator_directions(s)),
        y(ode.full_size(), 0.0), yp(ode.full_size(), 0.0),
        y_root(ode.full_size(), 0.0), yp_root(ode.full_size(), 0.0), events(n_roots) {}

  static int rhs(realtype t, N_Vector xx, N_Vector xdot, void* data) {
    auto* self = static_cast<Impl*>(data);
    return self->ode.rhs(t, as_span(xx), as_span(xdot));
  }

  /// The indicators on the completed state at (t, x) (what CVODE's root
  /// function was given). Returns the first non-zero code; ode.indicators
  /// turns a non-finite indicator into −1.
  int indicators(double t, N_Vector xx, std::span<double> g) {
    if (const int code = ode.complete(t, as_span(xx), y_root, yp_root)) return code;
    return ode.indicators(t, y_root, yp_root, g);
  }

  /// The indicators on CVODE's interpolant at t (x into x_work).
  int indicators_on_interpolant(double t, std::span<double> g) {
    if (CVodeGetDky(cvode, t, 0, x_work) != CV_SUCCESS) return -1;
    return indicators(t, x_work, g);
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
  check_reduced_ode_tolerances("CVODE", options.relative_tolerance, options.absolute_tolerances, n, m.m);
  const std::size_t count = options.absolute_tolerances.size();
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
  m.x_work = m.sundials.new_vector(m.m);
  m.x_event = m.sundials.new_vector(m.m);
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
    m.initialised = true;
    m.fresh_segment = true;
  } else {
    m.finished_segments += m.current_segment();
    m.fresh_segment = true;
    sundials.check(CVodeReInit(m.cvode, t, m.x), "CVodeReInit");
    ++m.reinitializations;
  }
  // The indicators at the start, on x completed (cvRcheck1's evaluation):
  // the reference of the first search; a failure is returned by advance.
  m.events.restart(t);
  m.stepped = false;
  m.deferred_failure.clear();
  m.ode.clear_problem();
  if (m.n_roots > 0 && m.indicators(t, m.x, m.events.g_lo) != 0)
    m.deferred_failure = "CVODE failed at t = " + format_time(t) + " s with CV_RTFUNC_FAIL; " +
                         m.ode.last_problem();
}

namespace {
/// CVODE's round-off scale at its current point, 100 u (|t_n| + |h|): the
/// bracket width of its root finder and its "same time" for returns.
double cvode_roundoff(void* cvode) {
  realtype tn = 0.0, h = 0.0;
  CVodeGetCurrentTime(cvode, &tn);
  CVodeGetLastStep(cvode, &h);
  return (std::abs(tn) + std::abs(h)) * std::numeric_limits<double>::epsilon() * 100.0;  // CVODE's order
}
}  // namespace

/// Searches [t_lo, t_hi] of the last step for the earliest event; a found
/// one is returned in `result` (outcome root, the completed state there).
/// Returns false on a failure (result says which).
bool CvodeIntegrator::search_events(double t_hi, StepResult& result) {
  Impl& m = *impl_;
  auto fail = [&](int code, const std::string& what) {
    // Report the farthest point CVODE reached: x(t_n), completed.
    const std::string problem = m.ode.last_problem();
    realtype tn = t_;
    if (CVodeGetCurrentTime(m.cvode, &tn) == CV_SUCCESS && CVodeGetDky(m.cvode, tn, 0, m.x) == CV_SUCCESS) {
      t_ = tn;
      m.ode.complete(t_, as_span(m.x), m.y, m.yp);
    }
    result.outcome = StepOutcome::failure;
    result.t = t_;
    result.return_code = CV_RTFUNC_FAIL;
    result.message = "CVODE failed at t = " + format_time(t_) + " s with CV_RTFUNC_FAIL (" +
                     describe_code(code) + what + "); " + problem;
    return false;
  };
  const StepSearchResult search = search_step(
      m.events, t_hi,
      InterpolantSearch{.integrator = name(),
                        .time_tolerance = cvode_roundoff(m.cvode),
                        .double_crossings = m.options.double_crossings,
                        .root_directions = m.directions,
                        .indicators_at = [&](double t, std::span<double> g) { return m.indicators_on_interpolant(t, g); },
                        .keep = [&] { N_VScale(1.0, m.x_work, m.x_event); },
                        .indicator_name = [&](std::size_t i) { return m.ode.system().indicator_name(i); },
                        .problem = [&] { return m.ode.last_problem(); }},
      result.warnings);
  m.double_crossings += search.hidden_pairs;
  if (search.outcome == StepSearchOutcome::failed)
    return fail(search.code, search.failure == StepSearchFailure::at_end
                                 ? std::string()
                                 : std::string(", ") + failure_context(search.failure));
  if (search.outcome == StepSearchOutcome::no_event) return true;
  if (search.kept) N_VScale(1.0, m.x_event, m.x);
  else if (const int code = CVodeGetDky(m.cvode, t_hi, 0, m.x); code != CV_SUCCESS)
    return fail(code, ", while interpolating at the end of the searched span");
  t_ = search.t;
  // The returned state, completed (one complete_state call, as for every return).
  if (m.ode.complete(t_, as_span(m.x), m.y, m.yp) != 0) {
    result.outcome = StepOutcome::failure;
    result.return_code = CV_ROOT_RETURN;
    result.message = "CVODE failed at t = " + format_time(t_) +
                     " s with CV_ROOT_RETURN (but the returned state could not be completed); " +
                     m.ode.last_problem();
    return false;
  }
  result.outcome = StepOutcome::root;
  result.return_code = CV_ROOT_RETURN;
  result.t = search.t;
  result.root_directions = search.directions;
  ++m.root_stops;
  return true;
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
  if (!m.deferred_failure.empty()) {
    result.outcome = StepOutcome::failure;
    result.return_code = CV_RTFUNC_FAIL;
    result.message = m.deferred_failure;
    return result;
  }
  // Nothing to do (CVODE would reject a t_out this close to its start).
  if (t_out <= t_ + 4.0 * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(t_)))
    return result;
  const auto start = std::chrono::steady_clock::now();
  struct Clock {  // adds this call's wall time on every return
    Impl& m;
    std::chrono::steady_clock::time_point start;
    ~Clock() { m.wall_time_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); }
  } clock{m, start};
  m.sundials.clear_last_error();
  m.ode.clear_problem();
  m.fresh_segment = false;
  t_out = std::min(t_out, t_stop);
  int flag = CVodeSetStopTime(m.cvode, t_stop);
  bool at_stop = false;  // CVODE returned x(t_stop)
  long steps_here = 0;
  realtype t_return = t_;
  while (flag == CV_SUCCESS || flag == CV_TSTOP_RETURN) {
    if (m.stepped) {
      // The part of the last step not yet searched, up to t_out (CVODE's
      // own schedule in normal mode); a sliver within round-off is not.
      realtype tn = t_;
      CVodeGetCurrentTime(m.cvode, &tn);
      const double t_hi = std::min(tn, t_out);
      if (t_hi - m.events.t_lo > cvode_roundoff(m.cvode)) {
        if (!search_events(t_hi, result)) return result;
        if (result.outcome == StepOutcome::root) return result;
      }
      if (tn >= t_out || at_stop) {
        if (!(at_stop && t_out == t_stop)) {
          const int code = CVodeGetDky(m.cvode, t_out, 0, m.x);
          if (code != CV_SUCCESS) {
            result.outcome = StepOutcome::failure;
            result.t = t_;
            result.return_code = code;
            result.message = "CVODE failed at t = " + format_time(t_) + " s: CVodeGetDky at t_out = " +
                             format_time(t_out) + " s returned " + m.sundials.flag_name(code);
            return result;
          }
        }
        t_ = t_out;
        result.t = t_out;
        result.return_code = at_stop ? CV_TSTOP_RETURN : CV_SUCCESS;
        // The returned state, completed (one complete_state call).
        if (m.ode.complete(t_out, as_span(m.x), m.y, m.yp) != 0) {
          result.outcome = StepOutcome::failure;
          result.message = "CVODE failed at t = " + format_time(t_out) +
                           " s with CV_SUCCESS (but the returned state could not be completed); " +
                           m.ode.last_problem();
          return result;
        }
        result.outcome = StepOutcome::reached;
        return result;
      }
    }
    if (steps_here >= m.options.max_steps_per_call) {
      flag = CV_TOO_MUCH_WORK;
      break;
    }
    flag = CVode(m.cvode, t_out, m.x, &t_return, CV_ONE_STEP);
    ++steps_here;
    if (flag == CV_SUCCESS || flag == CV_TSTOP_RETURN) {
      m.stepped = true;
      at_stop = flag == CV_TSTOP_RETURN;
    }
  }
  // Report the farthest point CVODE reached: x(t_n) from its history.
  result.return_code = flag;
  result.outcome = StepOutcome::failure;
  const std::string problem = m.ode.last_problem();
  realtype t_current = t_return;
  if (CVodeGetCurrentTime(m.cvode, &t_current) == CV_SUCCESS &&
      CVodeGetDky(m.cvode, t_current, 0, m.x) == CV_SUCCESS)
    t_return = t_current;
  t_ = t_return;
  result.t = t_return;
  m.ode.complete(t_return, as_span(m.x), m.y, m.yp);
  std::ostringstream msg;
  msg << "CVODE failed at t = " << t_return << " s with " << m.sundials.flag_name(flag);
  if (flag == CV_TOO_MUCH_WORK)
    msg << " (" << m.options.max_steps_per_call << " steps without reaching t_out = " << format_time(t_out)
        << " s)";
  else if (!m.sundials.last_error().empty())
    msg << " (" << m.sundials.last_error() << ")";
  if (!problem.empty()) msg << "; " << problem;
  result.message = msg.str();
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
  s.double_crossings = impl_->double_crossings;
  return s;
}

}  // namespace smasim::solver
