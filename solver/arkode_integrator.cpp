#include "solver/arkode_integrator.h"

#include <arkode/arkode_arkstep.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <sstream>

#include "solver/event_location.h"
#include "solver/reduced_jacobian.h"
#include "solver/reduced_ode.h"
#include "solver/sundials_support.h"

namespace smasim::solver {

std::string_view to_string(ArkodeMethod method) {
  switch (method) {
    case ArkodeMethod::erk: return "erk";
    case ArkodeMethod::dirk: return "dirk";
    case ArkodeMethod::imex: return "imex";
  }
  return "?";
}

namespace {

/// ARKStep as a SundialsPackage (static: it outlives every workspace).
const SundialsPackage& arkstep_package() {
  static constexpr SundialsPackage arkstep{.name = "ARKODE",
                                           .return_flag_name = &ARKStepGetReturnFlagName,
                                           .linear_flag_name = &ARKStepGetLinReturnFlagName,
                                           .free_memory = &ARKStepFree,
                                           .set_error_handler = &ARKStepSetErrHandlerFn,
                                           .set_error_handler_call = "ARKStepSetErrHandlerFn"};
  return arkstep;
}

}  // namespace

struct ArkodeIntegrator::Impl {
  ReducedOde ode;
  ReducedJacobian jacobian;
  ArkodeOptions options;
  std::size_t m;
  std::size_t n_roots;
  /// The indicators' declared directions (hybrid_system.h), passed over
  /// the other way as by CVODE and IDA.
  std::vector<int> directions;
  /// implicit[k]: component k of x belongs to f_I (imex; all for dirk, none for erk).
  std::vector<bool> implicit;
  SundialsWorkspace sundials{arkstep_package()};
  void* arkode = nullptr;
  N_Vector x = nullptr, abstol = nullptr;
  bool initialised = false;
  bool fresh_segment = true;  ///< as CvodeIntegrator's: nothing counted since the last (re)init
  std::vector<double> y, yp;            ///< completed at the last return
  std::vector<double> y_root, yp_root;  ///< the root function's completion
  std::vector<double> y_jac, yp_jac, jac_buffer;
  // The last f(t, x), shared by f_E and f_I of one stage.
  bool cache_valid = false;
  double cache_t = 0.0;
  std::vector<double> cache_x, cache_f;
  IntegratorStatistics finished_segments;
  double wall_time_s = 0.0;
  long reinitializations = 0;
  long root_stops = 0;
  long double_crossings = 0;

  // Event search (event_location.h) on ARKODE's interpolant of the last
  // step, as CvodeIntegrator's: ARKODE's own root finder (ARKStepRootInit)
  // would see only the step ends' signs, with no check for a pair of
  // crossings inside one step.
  N_Vector x_work = nullptr, x_event = nullptr;  ///< interpolated x; x at a located event
  StepSearchCursor events;         ///< t_lo, the indicators there, their slopes
  bool stepped = false;            ///< a step since the last (re)initialisation
  std::string deferred_failure;    ///< from reinitialize, returned by the next advance

  Impl(const DaeView& s, const ArkodeOptions& o)
      : ode(s), jacobian(ode), options(o), m(ode.size()), n_roots(ode.indicator_count()),
        directions(indicator_directions(s)),
        implicit(m, o.method == ArkodeMethod::dirk), y(ode.full_size(), 0.0), yp(ode.full_size(), 0.0),
        y_root(ode.full_size(), 0.0), yp_root(ode.full_size(), 0.0), y_jac(ode.full_size(), 0.0),
        yp_jac(ode.full_size(), 0.0), jac_buffer(m * m, 0.0), cache_x(m, 0.0), cache_f(m, 0.0),
        events(n_roots) {}

  /// f(t, x) into cache_f, reusing the last evaluation at the same (t, x).
  int evaluate(realtype t, N_Vector xx) {
    const auto xs = as_span(xx);
    if (cache_valid && t == cache_t && std::equal(xs.begin(), xs.end(), cache_x.begin())) return 0;
    cache_valid = false;
    const int code = ode.rhs(t, xs, cache_f);
    if (code != 0) return code;
    std::copy(xs.begin(), xs.end(), cache_x.begin());
    cache_t = t;
    cache_valid = true;
    return 0;
  }
  /// The part of f in components where implicit[k] == want.
  int part(realtype t, N_Vector xx, N_Vector out, bool want) {
    if (const int code = evaluate(t, xx)) return code;
    auto o = as_span(out);
    for (std::size_t k = 0; k < m; ++k) o[k] = implicit[k] == want ? cache_f[k] : 0.0;
    return 0;
  }
  static int explicit_rhs(realtype t, N_Vector xx, N_Vector f, void* data) {
    return static_cast<Impl*>(data)->part(t, xx, f, false);
  }
  static int implicit_rhs(realtype t, N_Vector xx, N_Vector f, void* data) {
    return static_cast<Impl*>(data)->part(t, xx, f, true);
  }

  /// d f_I/dx: the reduced Jacobian's rows of the implicit components.
  static int jacobian_fn(realtype t, N_Vector xx, N_Vector, SUNMatrix J, void* data, N_Vector, N_Vector,
                         N_Vector) {
    auto* self = static_cast<Impl*>(data);
    std::copy(self->y.begin(), self->y.end(), self->y_jac.begin());  // algebraic starting guess
    if (const int code = self->ode.complete(t, as_span(xx), self->y_jac, self->yp_jac)) return code;
    if (const int code = self->jacobian.evaluate(t, self->y_jac, self->yp_jac, self->jac_buffer)) return code;
    const std::size_t m = self->m;
    for (std::size_t i = 0; i < m; ++i)
      for (std::size_t j = 0; j < m; ++j)
        SM_ELEMENT_D(J, static_cast<sunindextype>(i), static_cast<sunindextype>(j)) =
            self->implicit[i] ? self->jac_buffer[i * m + j] : 0.0;
    return 0;
  }

  /// The indicators on the completed state at (t, x). Returns the first
  /// non-zero code; ode.indicators turns a non-finite indicator into −1.
  int indicators(double t, N_Vector xx, std::span<double> g) {
    if (const int code = ode.complete(t, as_span(xx), y_root, yp_root)) return code;
    return ode.indicators(t, y_root, yp_root, g);
  }

  /// The indicators on ARKODE's interpolant at t (x into x_work).
  int indicators_on_interpolant(double t, std::span<double> g) {
    if (ARKStepGetDky(arkode, t, 0, x_work) != ARK_SUCCESS) return -1;
    return indicators(t, x_work, g);
  }

  IntegratorStatistics current_segment() const {
    IntegratorStatistics s;
    if (!initialised || fresh_segment) return s;
    long v = 0;
    if (ARKStepGetNumSteps(arkode, &v) == ARK_SUCCESS) s.steps = v;
    if (ARKStepGetNumErrTestFails(arkode, &v) == ARK_SUCCESS) s.rejected_steps = v;
    if (options.method != ArkodeMethod::erk) {
      if (ARKStepGetNumJacEvals(arkode, &v) == ARK_SUCCESS) s.jacobian_evaluations = v;
      if (ARKStepGetNumNonlinSolvIters(arkode, &v) == ARK_SUCCESS) s.nonlinear_iterations = v;
      if (ARKStepGetNumNonlinSolvConvFails(arkode, &v) == ARK_SUCCESS) s.nonlinear_convergence_failures = v;
    }
    return s;
  }

  ARKRhsFn fe() const { return options.method == ArkodeMethod::dirk ? nullptr : &Impl::explicit_rhs; }
  ARKRhsFn fi() const { return options.method == ArkodeMethod::erk ? nullptr : &Impl::implicit_rhs; }
};

ArkodeIntegrator::ArkodeIntegrator(const DaeView& system, const ArkodeOptions& options)
    : impl_(std::make_unique<Impl>(system, options)) {
  Impl& m = *impl_;
  const std::size_t n = m.ode.full_size();
  check_reduced_ode_tolerances("ARKODE", options.relative_tolerance, options.absolute_tolerances, n, m.m);
  const std::size_t count = options.absolute_tolerances.size();
  if (options.max_steps_per_call <= 0)
    throw SolverSetupError("ARKODE set-up: max_steps_per_call must be positive");
  if (!(options.max_step >= 0.0)) throw SolverSetupError("ARKODE set-up: max_step must be ≥ 0 (0: no limit)");
  const auto index = m.ode.differential_indices();
  if (options.method == ArkodeMethod::imex) {
    if (options.implicit_components.empty())
      throw SolverSetupError("ARKODE set-up: method imex needs its split (implicit_components), none declared");
    for (const std::size_t c : options.implicit_components) {
      const auto it = std::find(index.begin(), index.end(), c);
      if (it == index.end())
        throw SolverSetupError("ARKODE set-up: implicit component " + std::to_string(c) +
                               " is not a differential component of the system");
      m.implicit[static_cast<std::size_t>(it - index.begin())] = true;
    }
  }
  m.x = m.sundials.new_vector(m.m);
  m.abstol = m.sundials.new_vector(m.m);
  m.x_work = m.sundials.new_vector(m.m);
  m.x_event = m.sundials.new_vector(m.m);
  auto abstol = as_span(m.abstol);
  for (std::size_t k = 0; k < m.m; ++k)
    abstol[k] = count == 1 ? options.absolute_tolerances[0]
                : count == n ? options.absolute_tolerances[index[k]]
                             : options.absolute_tolerances[k];
}

ArkodeIntegrator::~ArkodeIntegrator() = default;

void ArkodeIntegrator::reinitialize(double t, std::span<const double> y, std::span<const double> yp) {
  Impl& m = *impl_;
  SundialsWorkspace& sundials = m.sundials;
  std::copy(y.begin(), y.end(), m.y.begin());
  std::copy(yp.begin(), yp.end(), m.yp.begin());
  m.ode.set_guess(y);
  m.ode.gather(y, as_span(m.x));
  m.cache_valid = false;  // the system's discrete state may have changed: f with it
  t_ = t;
  if (!m.initialised) {
    m.arkode = sundials.adopt_memory(ARKStepCreate(m.fe(), m.fi(), t, m.x, sundials.context()), "ARKStepCreate");
    sundials.check(ARKStepSetUserData(m.arkode, &m), "ARKStepSetUserData");
    sundials.check(ARKStepSVtolerances(m.arkode, m.options.relative_tolerance, m.abstol), "ARKStepSVtolerances");
    sundials.check(ARKStepSetMaxNumSteps(m.arkode, m.options.max_steps_per_call), "ARKStepSetMaxNumSteps");
    if (m.options.max_step > 0.0)
      sundials.check(ARKStepSetMaxStep(m.arkode, m.options.max_step), "ARKStepSetMaxStep");
    if (m.options.method != ArkodeMethod::erk) {
      sundials.create_dense_linear_solver(m.x);
      sundials.check_linear(ARKStepSetLinearSolver(m.arkode, sundials.linear_solver(), sundials.matrix()),
                            "ARKStepSetLinearSolver");
      sundials.check_linear(ARKStepSetJacFn(m.arkode, &Impl::jacobian_fn), "ARKStepSetJacFn");
      // The stage's implicit derivative from the stage equation itself,
      // f_i = (z_i − a_i)/(h γ), not a new evaluation f(z_i): that one turns
      // the Newton residual δ left in z_i into J δ, and the embedded error
      // estimate h Σ (b_i − b̃_i) f_i then carries h|λ| δ. On ROBER
      // (|λ| ≈ 1e4 in y2) that kept the estimate above tolerance for any
      // h ≫ 1e-3 s and DIRK failed at every tolerance (t ≈ 340 s at rtol
      // 1e-6); deduced, it completes rtol 1e-4…1e-10 (5.65 digits at 1e-6,
      // 9.47 at 1e-10) and the Robertson DAE likewise.
      sundials.check(ARKStepSetDeduceImplicitRhs(m.arkode, SUNTRUE), "ARKStepSetDeduceImplicitRhs");
      // Rebuild I − γJ at the first stage of every step (the Jacobian itself
      // is still reused, ARKODE's default up to 51 steps). ARKODE's Newton
      // test accepts the first correction δ when rate·|δ| ≤ nlscoef, with
      // the rate carried over from the last solve and reset only at an
      // lsetup; by default lsetup waits until γ has drifted 20 % (or 20
      // steps). On the actuator that goes wrong: in `none` the stage
      // equations are linear, Newton solves them to round-off, the rate
      // estimate falls to ~1e-10, and later stages accept one iteration
      // made with a γ up to 20 % stale, an error of that fraction of δ
      // that no test sees. Measured: DIRK's error on the minor actuator
      // loops stalled at 1e-5…1e-4 deg for rtol 1e-5…1e-10 and now falls
      // to 2e-10 deg; the cost is a 3×3 LU per step.
      sundials.check(ARKStepSetLSetupFrequency(m.arkode, 1), "ARKStepSetLSetupFrequency");
    }
    m.initialised = true;
    m.fresh_segment = true;
  } else {
    m.finished_segments += m.current_segment();
    m.fresh_segment = true;
    sundials.check(ARKStepReInit(m.arkode, m.fe(), m.fi(), t, m.x), "ARKStepReInit");
    ++m.reinitializations;
  }
  // The indicators at the start, on x completed: the reference of the
  // first search (an indicator exactly 0 there is inactive until it moves,
  // SUNDIALS' rule); a failure is returned by advance.
  m.events.restart(t);
  m.stepped = false;
  m.deferred_failure.clear();
  m.ode.clear_problem();
  if (m.n_roots > 0 && m.indicators(t, m.x, m.events.g_lo) != 0)
    m.deferred_failure = "ARKODE failed at t = " + format_time(t) + " s with ARK_RTFUNC_FAIL; " +
                         m.ode.last_problem();
}

namespace {
/// ARKODE's round-off scale at its current point, 100 u (|t_n| + |h|), as
/// CVODE's and IDA's: the bracket width of the event search and the
/// "same time" for returns.
double arkode_roundoff(void* arkode) {
  realtype tn = 0.0, h = 0.0;
  // Both fail only without ARKODE memory; then no event search is sound.
  if (ARKStepGetCurrentTime(arkode, &tn) != ARK_SUCCESS || ARKStepGetLastStep(arkode, &h) != ARK_SUCCESS)
    throw std::logic_error("ARKStepGetCurrentTime/ARKStepGetLastStep failed: no ARKODE memory");
  return (std::abs(tn) + std::abs(h)) * std::numeric_limits<double>::epsilon() * 100.0;
}
}  // namespace

/// Searches [t_lo, t_hi] of the last step for the earliest event; a found
/// one is returned in `result` (outcome root, the completed state there).
/// Returns false on a failure (result says which).
bool ArkodeIntegrator::search_events(double t_hi, StepResult& result) {
  Impl& m = *impl_;
  auto fail = [&](int code, const std::string& what) {
    // Report the farthest point ARKODE reached: x(t_n), completed.
    const std::string problem = m.ode.last_problem();
    realtype tn = t_;
    if (ARKStepGetCurrentTime(m.arkode, &tn) == ARK_SUCCESS && ARKStepGetDky(m.arkode, tn, 0, m.x) == ARK_SUCCESS) {
      t_ = tn;
      m.ode.complete(t_, as_span(m.x), m.y, m.yp);
    }
    result.outcome = StepOutcome::failure;
    result.t = t_;
    result.return_code = ARK_RTFUNC_FAIL;
    result.message = "ARKODE failed at t = " + format_time(t_) + " s with ARK_RTFUNC_FAIL (" +
                     describe_code(code) + what + "); " + problem;
    return false;
  };
  const StepSearchResult search = search_step(
      m.events, t_hi,
      InterpolantSearch{.integrator = name(),
                        .time_tolerance = arkode_roundoff(m.arkode),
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
  else if (const int code = ARKStepGetDky(m.arkode, t_hi, 0, m.x); code != ARK_SUCCESS)
    return fail(code, ", ARKStepGetDky at the event search's end");
  t_ = search.t;
  if (m.ode.complete(t_, as_span(m.x), m.y, m.yp) != 0) {
    result.outcome = StepOutcome::failure;
    result.return_code = ARK_ROOT_RETURN;
    result.message = "ARKODE failed at t = " + format_time(t_) +
                     " s with ARK_ROOT_RETURN (but the returned state could not be completed); " +
                     m.ode.last_problem();
    return false;
  }
  result.outcome = StepOutcome::root;
  result.return_code = ARK_ROOT_RETURN;
  result.t = search.t;
  result.root_directions = search.directions;
  ++m.root_stops;
  return true;
}

StepResult ArkodeIntegrator::advance(double t_out, double t_stop) {
  Impl& m = *impl_;
  StepResult result;
  result.t = t_;
  if (!m.initialised) {
    result.outcome = StepOutcome::failure;
    result.return_code = ARK_MEM_NULL;
    result.message = "ARKODE failed: advance called before reinitialize";
    return result;
  }
  if (!m.deferred_failure.empty()) {
    result.outcome = StepOutcome::failure;
    result.return_code = ARK_RTFUNC_FAIL;
    result.message = m.deferred_failure;
    return result;
  }
  if (t_out <= t_ + 4.0 * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(t_))) return result;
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
  // One step at a time (ARK_ONE_STEP), each searched for events on the
  // interpolant up to t_out, as CvodeIntegrator::advance.
  int flag = ARKStepSetStopTime(m.arkode, t_stop);
  bool at_stop = false;  // ARKODE returned x(t_stop)
  long steps_here = 0;
  realtype t_return = t_;
  while (flag == ARK_SUCCESS || flag == ARK_TSTOP_RETURN) {
    if (m.stepped) {
      realtype tn = t_;
      if (ARKStepGetCurrentTime(m.arkode, &tn) != ARK_SUCCESS)
        throw std::logic_error("ARKStepGetCurrentTime failed: no ARKODE memory");
      const double t_hi = std::min(tn, t_out);
      if (t_hi - m.events.t_lo > arkode_roundoff(m.arkode)) {
        if (!search_events(t_hi, result)) return result;
        if (result.outcome == StepOutcome::root) return result;
      }
      if (tn >= t_out || at_stop) {
        if (!(at_stop && t_out == t_stop))
          if (const int code = ARKStepGetDky(m.arkode, t_out, 0, m.x); code != ARK_SUCCESS) {
            result.outcome = StepOutcome::failure;
            result.t = t_;
            result.return_code = code;
            result.message = "ARKODE failed at t = " + format_time(t_out) + " s: ARKStepGetDky to the output time returned " +
                             describe_code(code);
            return result;
          }
        t_ = t_out;
        result.t = t_out;
        result.return_code = at_stop ? ARK_TSTOP_RETURN : ARK_SUCCESS;
        if (m.ode.complete(t_out, as_span(m.x), m.y, m.yp) != 0) {
          result.outcome = StepOutcome::failure;
          result.message = "ARKODE failed at t = " + format_time(t_out) +
                           " s with ARK_SUCCESS (but the returned state could not be completed); " +
                           m.ode.last_problem();
          return result;
        }
        result.outcome = StepOutcome::reached;
        return result;
      }
    }
    if (steps_here >= m.options.max_steps_per_call) {
      flag = ARK_TOO_MUCH_WORK;
      break;
    }
    flag = ARKStepEvolve(m.arkode, t_out, m.x, &t_return, ARK_ONE_STEP);
    ++steps_here;
    if (flag == ARK_SUCCESS || flag == ARK_TSTOP_RETURN) {
      m.stepped = true;
      at_stop = flag == ARK_TSTOP_RETURN;
    }
  }
  // Report the farthest point ARKODE reached: x(t_n) from its history.
  result.return_code = flag;
  result.outcome = StepOutcome::failure;
  const std::string problem = m.ode.last_problem();
  realtype t_current = t_return;
  if (ARKStepGetCurrentTime(m.arkode, &t_current) == ARK_SUCCESS &&
      ARKStepGetDky(m.arkode, t_current, 0, m.x) == ARK_SUCCESS)
    t_return = t_current;
  t_ = t_return;
  result.t = t_return;
  m.ode.complete(t_return, as_span(m.x), m.y, m.yp);
  std::ostringstream msg;
  msg << "ARKODE failed at t = " << t_return << " s with " << m.sundials.flag_name(flag);
  if (flag == ARK_TOO_MUCH_WORK)
    msg << " (" << m.options.max_steps_per_call << " steps without reaching t_out = " << format_time(t_out)
        << " s)";
  else if (!m.sundials.last_error().empty())
    msg << " (" << m.sundials.last_error() << ")";
  if (!problem.empty()) msg << "; " << problem;
  result.message = msg.str();
  return result;
}

std::span<const double> ArkodeIntegrator::y() const { return impl_->y; }
std::span<const double> ArkodeIntegrator::yp() const { return impl_->yp; }

IntegratorStatistics ArkodeIntegrator::statistics() const {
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
