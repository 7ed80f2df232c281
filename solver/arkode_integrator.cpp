#include "solver/arkode_integrator.h"

#include <arkode/arkode_arkstep.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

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

  Impl(const DaeView& s, const ArkodeOptions& o)
      : ode(s), jacobian(ode), options(o), m(ode.size()), n_roots(ode.indicator_count()),
        implicit(m, o.method == ArkodeMethod::dirk), y(ode.full_size(), 0.0), yp(ode.full_size(), 0.0),
        y_root(ode.full_size(), 0.0), yp_root(ode.full_size(), 0.0), y_jac(ode.full_size(), 0.0),
        yp_jac(ode.full_size(), 0.0), jac_buffer(m * m, 0.0), cache_x(m, 0.0), cache_f(m, 0.0) {}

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

  /// Any failure is fatal for ARKODE (ARK_RTFUNC_FAIL): a NaN indicator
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
    if (m.n_roots > 0)
      sundials.check(ARKStepRootInit(m.arkode, static_cast<int>(m.n_roots), &Impl::roots), "ARKStepRootInit");
    m.initialised = true;
    m.fresh_segment = true;
    return;
  }
  m.finished_segments += m.current_segment();
  m.fresh_segment = true;
  sundials.check(ARKStepReInit(m.arkode, m.fe(), m.fi(), t, m.x), "ARKStepReInit");
  ++m.reinitializations;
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
  if (t_out <= t_ + 4.0 * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(t_))) return result;
  const auto start = std::chrono::steady_clock::now();
  m.sundials.clear_last_error();
  m.ode.clear_problem();
  m.fresh_segment = false;
  int flag = ARKStepSetStopTime(m.arkode, t_stop);
  realtype t_return = t_;
  if (flag == ARK_SUCCESS) flag = ARKStepEvolve(m.arkode, std::min(t_out, t_stop), m.x, &t_return, ARK_NORMAL);
  t_ = t_return;
  result.t = t_return;
  result.return_code = flag;
  std::string problem;
  auto fail = [&](const std::string& code, const std::string& detail) {
    result.outcome = StepOutcome::failure;
    std::ostringstream msg;
    msg << "ARKODE failed at t = " << t_return << " s with " << code;
    if (!detail.empty()) msg << " (" << detail << ")";
    if (problem.empty()) problem = m.ode.last_problem();
    if (!problem.empty()) msg << "; " << problem;
    result.message = msg.str();
  };
  if (flag == ARK_ROOT_RETURN || flag == ARK_SUCCESS || flag == ARK_TSTOP_RETURN) {
    if (m.ode.complete(t_return, as_span(m.x), m.y, m.yp) != 0) {
      fail("ARK_SUCCESS", "but the returned state could not be completed");
    } else if (flag == ARK_ROOT_RETURN) {
      result.outcome = StepOutcome::root;
      result.root_directions.assign(m.n_roots, 0);
      const int info = ARKStepGetRootInfo(m.arkode, result.root_directions.data());
      if (info != ARK_SUCCESS)
        fail(m.sundials.flag_name(info), "ARKStepGetRootInfo after a root return");
      else
        ++m.root_stops;
    } else {
      result.outcome = StepOutcome::reached;
    }
  } else {
    problem = m.ode.last_problem();
    realtype t_current = t_return;
    if (ARKStepGetCurrentTime(m.arkode, &t_current) == ARK_SUCCESS &&
        ARKStepGetDky(m.arkode, t_current, 0, m.x) == ARK_SUCCESS) {
      t_ = t_return = t_current;
      result.t = t_current;
    }
    m.ode.complete(t_return, as_span(m.x), m.y, m.yp);
    fail(m.sundials.flag_name(flag), m.sundials.last_error());
  }
  m.wall_time_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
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
  return s;
}

}  // namespace smasim::solver
