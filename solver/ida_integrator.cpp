#include "solver/ida_integrator.h"

#include <ida/ida.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <chrono>
#include <cmath>
#include <sstream>

#include "solver/sundials_support.h"

namespace smasim::solver {

struct IdaIntegrator::Impl {
  const DaeView& system;
  IdaOptions options;
  std::size_t n;
  std::size_t n_roots;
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

  Impl(const DaeView& s, const IdaOptions& o)
      : system(s), options(o), n(s.size()), n_roots(s.indicator_count()) {}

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

  static int roots(realtype t, N_Vector yy, N_Vector yyp, realtype* gout, void* data) {
    auto* self = static_cast<Impl*>(data);
    return self->system.indicators(t, as_span(yy), as_span(yyp), {gout, self->n_roots});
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
    if (n_roots > 0 && IDAGetNumGEvals(ida, &v) == IDA_SUCCESS) s.indicator_evaluations = v;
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
  m.ida = m.sundials.adopt_memory(IDACreate(m.sundials.context()), "IDACreate");
}

IdaIntegrator::~IdaIntegrator() = default;

void IdaIntegrator::accumulate_segment() {
  Impl& m = *impl_;
  m.finished_segments += m.current_segment();
}

void IdaIntegrator::reinitialize(double t, std::span<const double> y, std::span<const double> yp) {
  Impl& m = *impl_;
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
    if (m.n_roots > 0)
      sundials.check(IDARootInit(m.ida, static_cast<int>(m.n_roots), &Impl::roots), "IDARootInit");
    m.initialised = true;
    return;
  }
  accumulate_segment();
  m.segment_started = false;
  sundials.check(IDAReInit(m.ida, t, m.y, m.yp), "IDAReInit");
  ++m.reinitializations;
}

StepResult IdaIntegrator::advance(double t_out, double t_stop) {
  Impl& m = *impl_;
  StepResult result;
  const auto start = std::chrono::steady_clock::now();
  m.sundials.clear_last_error();
  int flag = IDASetStopTime(m.ida, t_stop);
  realtype t_return = t_;
  if (flag == IDA_SUCCESS) {
    m.segment_started = true;
    flag = IDASolve(m.ida, t_out, &t_return, m.y, m.yp, IDA_NORMAL);
  }
  m.wall_time_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  t_ = t_return;
  result.t = t_return;
  result.return_code = flag;
  if (flag == IDA_ROOT_RETURN) {
    result.outcome = StepOutcome::root;
    result.root_directions.assign(m.n_roots, 0);
    IDAGetRootInfo(m.ida, result.root_directions.data());
    ++m.root_stops;
  } else if (flag == IDA_SUCCESS || flag == IDA_TSTOP_RETURN) {
    result.outcome = StepOutcome::reached;
  } else {
    result.outcome = StepOutcome::failure;
    std::ostringstream msg;
    msg << "IDA failed at t = " << t_return << " s with " << m.sundials.flag_name(flag);
    if (!m.sundials.last_error().empty()) msg << " (" << m.sundials.last_error() << ")";
    result.message = msg.str();
  }
  return result;
}

std::span<const double> IdaIntegrator::y() const { return as_span(impl_->y); }
std::span<const double> IdaIntegrator::yp() const { return as_span(impl_->yp); }

IntegratorStatistics IdaIntegrator::statistics() const {
  IntegratorStatistics s = impl_->finished_segments;
  s += impl_->current_segment();
  s.wall_time_s = impl_->wall_time_s;
  s.reinitializations = impl_->reinitializations;
  s.root_stops = impl_->root_stops;
  return s;
}

}  // namespace smasim::solver
