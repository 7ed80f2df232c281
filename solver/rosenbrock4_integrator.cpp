#include "solver/rosenbrock4_integrator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "solver/dense_output_events.h"
#include "solver/reduced_jacobian.h"
#include "solver/reduced_ode.h"
#include "solver/rosenbrock4_stepper.h"

namespace smasim::solver {

namespace {

using Vec = std::vector<double>;

constexpr double kEps = std::numeric_limits<double>::epsilon();
constexpr int kMaxRecoverableFailures = 10;

double same_time(double t) { return 4.0 * kEps * std::max(1.0, std::abs(t)); }

struct EvaluationFailure {
  int code;
};

std::string failure_text(double t, int code, const std::string& what) {
  return std::string(Rosenbrock4Integrator::name()) + " failed at t = " + format_time(t) + " s with code " +
         describe_code(code) + " (" + what + ")";
}

}  // namespace

struct Rosenbrock4Integrator::Impl {
  ReducedOde ode;
  ReducedJacobian jacobian;
  Rosenbrock4Options options;
  std::size_t m, n, roots;
  Rosenbrock4Stepper dense;
  Rosenbrock4Stepper::Rhs rhs_function;
  Rosenbrock4Stepper::Jacobian jacobian_function;
  bool initialised = false;
  bool have_step = false;
  double t = 0.0;
  double t_limit = 0.0;      ///< no evaluation past this (the current t_stop)
  double dt_proposal = 0.0;  ///< the step the controller proposed last
  std::vector<double> y, yp;                  ///< completed at t
  std::vector<double> y_end, yp_end, g_end;   ///< at the dense stepper's current time
  std::vector<double> g_ref;                  ///< indicators where the current step started
  FlowSlopes slopes;                          ///< the double-crossing check's, at the step's ends
  std::vector<double> y_work, yp_work, g_work, y_jac, yp_jac;
  Vec x_work;
  struct PendingRoot {
    bool active = false;
    double t = 0.0;
    std::vector<int> directions;
    Vec x;
    std::vector<double> y, yp, g;
  } pending;
  std::string deferred_failure;
  long steps = 0, rejected = 0, root_stops = 0, reinitializations = 0, double_crossings = 0;
  long jacobian_calls = 0;
  double wall_time_s = 0.0;

  Impl(const DaeView& s, const Rosenbrock4Options& o)
      : ode(s), jacobian(ode), options(o), m(ode.size()), n(ode.full_size()), roots(ode.indicator_count()),
        dense(ode.size(), o.absolute_tolerance, o.relative_tolerance), slopes(ode), x_work(m) {
    rhs_function = [this](const double* x, double* dxdt, double t_at) {
      if (const int code = ode.rhs(t_at, {x, this->m}, {dxdt, this->m})) throw EvaluationFailure{code};
    };
    jacobian_function = [this](const double* x, double* jac, double t_at, double* dfdt) {
      jacobian_at(x, jac, t_at, dfdt);
    };
    for (auto* v : {&y, &yp, &y_end, &yp_end, &y_work, &yp_work, &y_jac, &yp_jac, &pending.y, &pending.yp})
      v->assign(n, 0.0);
    for (auto* v : {&g_end, &g_ref, &g_work, &pending.g}) v->assign(roots, 0.0);
    pending.x = Vec(m);
  }

  void jacobian_at(const double* x, double* jac, double t_at, double* dfdt) {
    ++jacobian_calls;
    std::copy(y_end.begin(), y_end.end(), y_jac.begin());  // algebraic starting guess
    if (const int code = ode.complete(t_at, {x, m}, y_jac, yp_jac)) throw EvaluationFailure{code};
    if (const int code = jacobian.evaluate(t_at, y_jac, yp_jac, {jac, m * m})) throw EvaluationFailure{code};
    if (const int code = jacobian.time_derivative(t_at, y_jac, yp_jac, t_limit, {dfdt, m}))
      throw EvaluationFailure{code};
  }

  Vec current_state() const { return Vec(dense.current_state(), dense.current_state() + m); }

  /// Hairer–Nørsett–Wanner's first guess from the x' at hand (as dopri5).
  double restart_step(const Vec& x, std::span<const double> yp_full) const {
    double d0 = 0.0, d1 = 0.0;
    const auto index = ode.differential_indices();
    for (std::size_t k = 0; k < m; ++k) {
      const double scale = options.absolute_tolerance + options.relative_tolerance * std::abs(x[k]);
      d0 += std::pow(x[k] / scale, 2);
      d1 += std::pow(yp_full[index[k]] / scale, 2);
    }
    const double guess = d0 > 1e-10 && d1 > 1e-10 ? 0.01 * std::sqrt(d0 / d1) : options.initial_step;
    if (!std::isfinite(guess) || !(guess > 0.0)) return options.initial_step;
    return dt_proposal > 0.0 ? std::min(dt_proposal, guess) : std::min(guess, options.initial_step);
  }

  void restart(const Vec& x, double t0, double dt) {
    dense.initialize(x.data(), t0, dt);
    have_step = false;
  }

  /// The completed state at t_at inside the last step. Throws EvaluationFailure.
  void state_at(double t_at, std::vector<double>& y_out, std::vector<double>& yp_out) {
    dense.calc_state(t_at, x_work.data());
    std::copy(y_end.begin(), y_end.end(), y_out.begin());
    if (const int code = ode.complete(t_at, std::span<const double>(x_work), y_out, yp_out)) throw EvaluationFailure{code};
  }

  /// The completed state and the indicators at t_at inside the last step
  /// into the work vectors (the event search's interpolant). Returns the
  /// first non-zero evaluation code.
  int work_at(double t_at) {
    try {
      state_at(t_at, y_work, yp_work);
    } catch (const EvaluationFailure& f) {
      return f.code;
    }
    return ode.indicators(t_at, y_work, yp_work, g_work);
  }

  /// The event search on the step [t_a, t_b] just taken (g_ref at t_a,
  /// g_end at t_b): a located event becomes the pending root, its full
  /// state the one the search evaluated there. Returns 0, or the code of a
  /// failure whose message `what` describes.
  int search_step(double t_a, double t_b, StepResult& result, std::string& what) {
    PendingRoot& r = pending;
    bool kept = false;
    const EventSearch search = search_dense_step(
        ode,
        DenseStep{.integrator = name(), .check = options.double_crossings, .t_a = t_a, .t_b = t_b,
                  .g_ref = g_ref, .y_end = y_end, .yp_end = yp_end, .g_end = g_end,
                  .indicators_at =
                      [&](double t_at, std::span<double> g) {
                        const int code = work_at(t_at);
                        if (code == 0) std::copy(g_work.begin(), g_work.end(), g.begin());
                        return code;
                      },
                  .keep =
                      [&] {
                        r.x = x_work;
                        std::swap(r.y, y_work);
                        std::swap(r.yp, yp_work);
                        kept = true;
                      }},
        slopes, result.warnings);
    double_crossings += static_cast<long>(search.hidden_pairs.size());
    if (search.code != 0) {
      t = t_b;
      y = y_end;
      yp = yp_end;
      what = ode.last_problem() + (search.failed_in_check ? " (while checking for a double crossing)"
                                                          : " (while locating an event)");
      return search.code;
    }
    if (!search.found) {
      g_ref = g_end;
      return 0;
    }
    if (kept) {
      r.t = search.t;
    } else {  // at the step end
      r.t = t_b;
      r.x = current_state();
      r.y = y_end;
      r.yp = yp_end;
    }
    r.g = search.g;
    r.directions = search.directions;
    r.active = true;
    return 0;
  }
};

Rosenbrock4Integrator::Rosenbrock4Integrator(const DaeView& system, const Rosenbrock4Options& options)
    : impl_(std::make_unique<Impl>(system, options)) {
  auto positive = [](double v) { return v > 0.0 && std::isfinite(v); };
  if (!positive(options.relative_tolerance) || !positive(options.absolute_tolerance))
    throw SolverSetupError("rosenbrock4 set-up: tolerances must be positive and finite");
  if (!positive(options.initial_step))
    throw SolverSetupError("rosenbrock4 set-up: the initial step must be positive and finite");
  if (options.max_steps_per_call <= 0)
    throw SolverSetupError("rosenbrock4 set-up: max_steps_per_call must be positive");
}

Rosenbrock4Integrator::~Rosenbrock4Integrator() = default;

void Rosenbrock4Integrator::reinitialize(double t, std::span<const double> y, std::span<const double> yp) {
  Impl& m = *impl_;
  if (m.initialised) ++m.reinitializations;
  Vec x(m.m);
  m.ode.gather(y, x);
  const double dt = m.initialised ? m.restart_step(x, yp) : m.options.initial_step;
  m.initialised = true;
  m.t = t;
  std::copy(y.begin(), y.end(), m.y.begin());
  std::copy(yp.begin(), yp.end(), m.yp.begin());
  m.y_end = m.y;
  m.yp_end = m.yp;
  m.ode.set_guess(y);
  m.restart(x, t, dt);
  m.pending.active = false;
  m.slopes.start_valid = false;
  m.ode.clear_problem();
  m.deferred_failure.clear();
  if (const int code = m.ode.indicators(t, m.y, m.yp, m.g_ref))
    m.deferred_failure = failure_text(t, code, m.ode.last_problem());
}

StepResult Rosenbrock4Integrator::advance(double t_out, double t_stop) {
  Impl& m = *impl_;
  const auto start = std::chrono::steady_clock::now();
  struct Clock {
    Impl& m;
    std::chrono::steady_clock::time_point start;
    ~Clock() { m.wall_time_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); }
  } clock{m, start};
  StepResult result;
  result.t = m.t;
  auto fail = [&](int code, const std::string& what) {
    result.outcome = StepOutcome::failure;
    result.t = m.t;
    result.return_code = code;
    result.message = failure_text(m.t, code, what);
    return result;
  };
  if (!m.initialised) return fail(-1, "advance called before reinitialize");
  if (!m.deferred_failure.empty()) {
    result.outcome = StepOutcome::failure;
    result.return_code = -1;
    result.message = m.deferred_failure;
    return result;
  }
  t_out = std::min(t_out, t_stop);
  m.t_limit = t_stop;
  auto reached = [&]() {
    if (std::abs(m.dense.current_time() - t_out) <= same_time(t_out) || !m.have_step) {
      m.y = m.y_end;
      m.yp = m.yp_end;
    } else {
      try {
        m.state_at(t_out, m.y, m.yp);
      } catch (const EvaluationFailure& f) {
        return fail(f.code, m.ode.last_problem() + " (state at the output time)");
      }
    }
    m.t = t_out;
    result.outcome = StepOutcome::reached;
    result.t = t_out;
    return result;
  };
  if (t_out - m.t <= same_time(t_out)) return result;

  long steps_here = 0;
  int recoverable_failures = 0;
  m.ode.clear_problem();
  for (;;) {
    if (m.pending.active) {
      if (m.pending.t > t_out) return reached();
      Impl::PendingRoot& r = m.pending;
      r.active = false;
      m.t = r.t;
      m.y = r.y;
      m.yp = r.yp;
      m.y_end = r.y;
      m.yp_end = r.yp;
      m.g_ref = r.g;
      m.slopes.start_valid = false;
      m.restart(r.x, r.t, m.restart_step(r.x, r.yp));
      ++m.root_stops;
      result.outcome = StepOutcome::root;
      result.t = r.t;
      result.root_directions = r.directions;
      return result;
    }
    const double t_a = m.dense.current_time();
    if (t_a >= t_out - same_time(t_out)) return reached();
    if (steps_here >= m.options.max_steps_per_call) {
      m.t = t_a;
      m.y = m.y_end;
      m.yp = m.yp_end;
      return fail(-1, "too much work: " + std::to_string(m.options.max_steps_per_call) +
                          " steps without reaching t_out = " + format_time(t_out) + " s");
    }
    double room = t_stop - t_a;
    if (t_a + room > t_stop) room = std::nextafter(room, 0.0);
    const double dt = m.dense.current_time_step();
    if (dt * 1.01 >= room && dt != room) {
      const Vec x = m.current_state();
      m.restart(x, t_a, room);
    }
    if (m.options.double_crossings != DoubleCrossingCheck::off) m.slopes.step_from(m.y_end, m.yp_end);
    const long before = m.jacobian_calls;
    try {
      m.dense.do_step(m.rhs_function, m.jacobian_function);
    } catch (const EvaluationFailure& f) {
      m.rejected += m.jacobian_calls - before;
      m.t = t_a;
      m.y = m.y_end;
      m.yp = m.yp_end;
      if (f.code < 0) return fail(f.code, m.ode.last_problem());
      if (++recoverable_failures > kMaxRecoverableFailures)
        return fail(f.code, m.ode.last_problem() + "; " + std::to_string(kMaxRecoverableFailures) +
                                " recoverable failures in a row");
      const double dt_retry = 0.25 * m.dense.current_time_step();
      if (dt_retry < 16.0 * same_time(t_a))
        return fail(f.code, m.ode.last_problem() + "; the step size fell to " + format_time(dt_retry) + " s");
      const Vec x = m.current_state();
      m.restart(x, t_a, dt_retry);
      continue;
    } catch (const std::exception& e) {  // odeint's step_adjustment_error and the like
      m.t = t_a;
      m.y = m.y_end;
      m.yp = m.yp_end;
      return fail(-1, std::string("Odeint: ") + e.what());
    }
    recoverable_failures = 0;
    m.rejected += m.jacobian_calls - before - 1;
    m.have_step = true;
    ++m.steps;
    ++steps_here;
    m.dt_proposal = m.dense.current_time_step();
    const double t_b = m.dense.current_time();
    int code = m.ode.complete(t_b, {m.dense.current_state(), m.m}, m.y_end, m.yp_end);
    if (code == 0) code = m.ode.indicators(t_b, m.y_end, m.yp_end, m.g_end);
    if (code != 0) {
      m.t = t_b;
      m.y = m.y_end;
      m.yp = m.yp_end;
      return fail(code, m.ode.last_problem());
    }
    std::string what;
    if (const int c = m.search_step(t_a, t_b, result, what)) return fail(c, what);
  }
}

std::span<const double> Rosenbrock4Integrator::y() const { return impl_->y; }
std::span<const double> Rosenbrock4Integrator::yp() const { return impl_->yp; }
double Rosenbrock4Integrator::t() const { return impl_->t; }

IntegratorStatistics Rosenbrock4Integrator::statistics() const {
  const Impl& m = *impl_;
  IntegratorStatistics s;
  s.steps = m.steps;
  s.rejected_steps = m.rejected;
  s.residual_evaluations = m.ode.completions();
  s.jacobian_evaluations = m.jacobian_calls;
  s.indicator_evaluations = m.ode.indicator_evaluations();
  s.root_stops = m.root_stops;
  s.reinitializations = m.reinitializations;
  s.double_crossings = m.double_crossings;
  s.wall_time_s = m.wall_time_s;
  return s;
}

}  // namespace smasim::solver
