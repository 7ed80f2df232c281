#include "solver/odeint_integrators.h"

#include "solver/dense_output_events.h"
#include "solver/event_location.h"

#include <Eigen/Core>
#include <boost/numeric/odeint.hpp>
#include <boost/numeric/odeint/external/eigen/eigen.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <sstream>

namespace smasim::solver {

namespace {

namespace odeint = boost::numeric::odeint;
using State = Eigen::VectorXd;

constexpr double kEps = std::numeric_limits<double>::epsilon();

/// Times closer than this count as the same instant.
double same_time(double t) { return 4.0 * kEps * std::max(1.0, std::abs(t)); }

std::span<const double> view(const State& x) {
  return {x.data(), static_cast<std::size_t>(x.size())};
}
std::span<double> view(State& x) { return {x.data(), static_cast<std::size_t>(x.size())}; }

/// A failed evaluation inside an Odeint step; Odeint has no error codes,
/// so it leaves the step by an exception and the integrator catches it.
struct EvaluationFailure {
  int code;
};

/// The reduced right-hand side as an Odeint system.
struct OdeintSystem {
  ReducedOde* ode;
  void operator()(const State& x, State& dxdt, double t) const {
    const int code = ode->rhs(t, view(x), view(dxdt));
    if (code != 0) throw EvaluationFailure{code};
  }
};

/// "<integrator> failed at t = … s with code … (<what>)": every failure
/// message of the Odeint integrators.
std::string failure_text(const char* integrator, double t, int code, const std::string& what) {
  return std::string(integrator) + " failed at t = " + format_time(t) + " s with code " +
         describe_code(code) + " (" + what + ")";
}

/// The failure an `advance` must return before it integrates anything:
/// none yet initialised, or one `reinitialize` found (an indicator it could
/// not evaluate) and kept for the next call; nullopt when it may go on.
std::optional<StepResult> failure_before_stepping(const char* integrator, bool initialised,
                                                  double t, const std::string& deferred_failure) {
  if (initialised && deferred_failure.empty()) return std::nullopt;
  StepResult result;
  result.outcome = StepOutcome::failure;
  result.t = t;
  result.return_code = -1;
  result.message = initialised ? deferred_failure
                               : failure_text(integrator, t, -1, "advance called before reinitialize");
  return result;
}

class Stopwatch {
 public:
  explicit Stopwatch(double& total) : total_(total), start_(std::chrono::steady_clock::now()) {}
  ~Stopwatch() {
    total_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }
  Stopwatch(const Stopwatch&) = delete;
  Stopwatch& operator=(const Stopwatch&) = delete;

 private:
  double& total_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace

// ---------------------------------------------------------------------------
// ReducedOde


// ---------------------------------------------------------------------------
// Rk4Integrator

struct Rk4Integrator::Impl {
  /// A point of the discrete solution: x, f(t, x), the completed (y, y')
  /// and the indicators there.
  struct Point {
    State x, dxdt;
    std::vector<double> y, yp, g;
    std::vector<double> slope;  ///< dg/dt, when slope_valid
    bool slope_valid = false;
  };

  ReducedOde ode;
  Rk4Options options;
  odeint::runge_kutta4<State, double, State, double, odeint::vector_space_algebra> stepper;
  bool initialised = false;
  double t = 0.0;
  Point now;     ///< at t
  Point trial;   ///< the latest trial step's end
  Point bracket; ///< the bisection's best end (indicators already crossed)
  Point search;  ///< the double-crossing search's trial steps
  SlopeProbe probe;  ///< the slopes' difference quotients
  std::string deferred_failure;  ///< found in reinitialize, returned by the next advance
  long steps = 0;
  long root_stops = 0;
  long reinitializations = 0;
  long double_crossings = 0;
  double wall_time_s = 0.0;

  Impl(const DaeView& s, const Rk4Options& o) : ode(s), options(o), probe(ode) {
    for (Point* p : {&now, &trial, &bracket, &search}) {
      p->x = State::Zero(static_cast<Eigen::Index>(ode.size()));
      p->dxdt = p->x;
      p->y.assign(ode.full_size(), 0.0);
      p->yp.assign(ode.full_size(), 0.0);
      p->g.assign(ode.indicator_count(), 0.0);
      p->slope.assign(ode.indicator_count(), 0.0);
    }
  }

  /// One RK4 step of size s from `now` to t_end (= t + s, or a target hit
  /// exactly), completed and with its indicators. Returns the first
  /// non-zero code of an evaluation.
  int step_to(double s, double t_end, Point& p) {
    p.slope_valid = false;
    try {
      stepper.do_step(OdeintSystem{&ode}, now.x, now.dxdt, t, p.x, s);
    } catch (const EvaluationFailure& f) {
      return f.code;
    }
    std::copy(now.y.begin(), now.y.end(), p.y.begin());  // algebraic starting guess
    if (const int code = ode.complete(t_end, view(p.x), p.y, p.yp)) return code;
    ode.gather(p.yp, view(p.dxdt));
    return ode.indicators(t_end, p.y, p.yp, p.g);
  }

  void accept(Point& p, double t_end) {
    std::swap(now, p);
    t = t_end;
    ++steps;
  }

  /// The end slopes of the step from `now` to `trial` for the
  /// double-crossing check: one difference quotient along x' into the step
  /// at each end (the start's is kept from the previous step's end).
  /// Returns the first non-zero evaluation code.
  int step_slopes(double s, double t_end) {
    if (!now.slope_valid) {
      if (const int code = indicator_slopes(ode, t, now.y, now.yp, now.g, s, probe, now.slope))
        return code;
      now.slope_valid = true;
    }
    if (const int code = indicator_slopes(ode, t_end, trial.y, trial.yp, trial.g, -s, probe, trial.slope))
      return code;
    trial.slope_valid = true;
    return 0;
  }
};

Rk4Integrator::Rk4Integrator(const DaeView& system, const Rk4Options& options)
    : impl_(std::make_unique<Impl>(system, options)) {
  if (!(options.step > 0.0) || !std::isfinite(options.step))
    throw SolverSetupError("rk4 set-up: the step must be positive and finite");
  if (!(options.event_time_tolerance > 0.0) || !std::isfinite(options.event_time_tolerance))
    throw SolverSetupError("rk4 set-up: the event-time tolerance must be positive and finite");
}

Rk4Integrator::~Rk4Integrator() = default;

void Rk4Integrator::reinitialize(double t, std::span<const double> y, std::span<const double> yp) {
  Impl& m = *impl_;
  if (m.initialised) ++m.reinitializations;
  m.initialised = true;
  m.t = t;
  std::copy(y.begin(), y.end(), m.now.y.begin());
  std::copy(yp.begin(), yp.end(), m.now.yp.begin());
  m.ode.gather(y, view(m.now.x));
  m.ode.gather(yp, view(m.now.dxdt));  // k1 of the next step
  m.now.slope_valid = false;           // the input (and so g') may have jumped here
  m.ode.clear_problem();
  m.deferred_failure.clear();
  if (const int code = m.ode.indicators(t, m.now.y, m.now.yp, m.now.g))
    m.deferred_failure = failure_text(name(), t, code, m.ode.last_problem());
}

StepResult Rk4Integrator::advance(double t_out, double t_stop) {
  Impl& m = *impl_;
  const Stopwatch stopwatch(m.wall_time_s);
  StepResult result;
  result.t = m.t;
  auto fail = [&](int code, const std::string& what) {
    result.outcome = StepOutcome::failure;
    result.t = m.t;
    result.return_code = code;
    result.message = failure_text(name(), m.t, code, what);
    return result;
  };
  if (auto early = failure_before_stepping(name(), m.initialised, m.t, m.deferred_failure)) return *early;
  t_out = std::min(t_out, t_stop);
  const double h = m.options.step;
  const double tolerance = m.options.event_time_tolerance;
  while (t_out - m.t > same_time(t_out)) {
    m.ode.clear_problem();
    // The fixed step, or the rest of the way when that is at most one
    // step: the last step lands exactly on t_out.
    const bool last = t_out - m.t <= h * (1.0 + 1e-9);
    const double s = last ? t_out - m.t : h;
    const double t_end = last ? t_out : m.t + h;
    if (const int code = m.step_to(s, t_end, m.trial))
      return fail(code, m.ode.last_problem() +
                            (code > 0 ? "; a fixed-step method cannot retry with a smaller step" : ""));
    // The event search on the step, the interpolant being one RK4 step
    // of variable size from (t, x) (the paper's prediction–correction).
    // The double-crossing check runs on steps with an ordinary crossing
    // too: a hidden pair may lie before it, and the bisection, which tests
    // the step ends only, could step over the pair.
    EventLocationOptions location{.refinement = RootRefinement::bisection,
                                  .time_tolerance = tolerance,
                                  .double_crossings = m.options.double_crossings};
    if (location.double_crossings != DoubleCrossingCheck::off && m.ode.indicator_count() > 0) {
      const int code = m.step_slopes(s, t_end);
      if (code < 0) return fail(code, m.ode.last_problem() + " (while checking for a double crossing)");
      if (code > 0) {
        // The check is an addition to the paper's method: a recoverable
        // failure off the solution skips it for this step, and says so.
        result.warnings.push_back(check_skipped_warning(name(), m.t, t_end, m.ode.last_problem()));
        location.double_crossings = DoubleCrossingCheck::off;
      }
    }
    const bool checked = location.double_crossings != DoubleCrossingCheck::off;
    bool kept = false;  // m.bracket holds the located evaluation
    const EventSearch search = locate_event(
        [&](double offset, std::span<double> g) {
          const int code = m.step_to(offset, m.t + offset, m.search);
          if (code == 0) std::copy(m.search.g.begin(), m.search.g.end(), g.begin());
          return code;
        },
        StepEnds{.t0 = 0.0, .t1 = s, .g0 = m.now.g, .g1 = m.trial.g,
                 .slope0 = checked ? std::span<const double>(m.now.slope) : std::span<const double>(),
                 .slope1 = checked ? std::span<const double>(m.trial.slope) : std::span<const double>()},
        location,
        [&] {
          std::swap(m.bracket, m.search);
          kept = true;
        });
    for (const HiddenPair& pair : search.hidden_pairs) {
      ++m.double_crossings;
      if (location.double_crossings == DoubleCrossingCheck::warn)
        result.warnings.push_back(hidden_pair_warning(name(), m.ode.system().indicator_name(pair.indicator),
                                                      m.t, t_end, pair.approach));
    }
    if (search.code != 0)
      return fail(search.code, m.ode.last_problem() + (search.failed_in_check
                                                           ? " (while checking for a double crossing)"
                                                           : " (while locating an event by bisection)"));
    if (search.check_skipped_code != 0)
      result.warnings.push_back(check_skipped_warning(name(), m.t, t_end, m.ode.last_problem()));
    if (!search.found) {
      m.accept(m.trial, t_end);
      continue;
    }
    result.root_directions = search.directions;
    if (kept) m.accept(m.bracket, m.t + search.t);
    else m.accept(m.trial, t_end);
    ++m.root_stops;
    result.outcome = StepOutcome::root;
    result.t = m.t;
    return result;
  }
  m.t = std::max(m.t, t_out);
  result.outcome = StepOutcome::reached;
  result.t = m.t;
  return result;
}

std::span<const double> Rk4Integrator::y() const { return impl_->now.y; }
std::span<const double> Rk4Integrator::yp() const { return impl_->now.yp; }
double Rk4Integrator::t() const { return impl_->t; }

IntegratorStatistics Rk4Integrator::statistics() const {
  const Impl& m = *impl_;
  IntegratorStatistics s;
  s.steps = m.steps;
  s.residual_evaluations = m.ode.completions();
  s.indicator_evaluations = m.ode.indicator_evaluations();
  s.root_stops = m.root_stops;
  s.reinitializations = m.reinitializations;
  s.double_crossings = m.double_crossings;
  s.wall_time_s = m.wall_time_s;
  return s;
}

// ---------------------------------------------------------------------------
// Dopri5Integrator

namespace {
using Dopri5Stepper =
    odeint::runge_kutta_dopri5<State, double, State, double, odeint::vector_space_algebra>;
using Dopri5Dense = odeint::result_of::make_dense_output<Dopri5Stepper>::type;
/// Right-hand sides per try of the FSAL Dormand–Prince pair (stages 2–7).
constexpr long kEvaluationsPerTry = 6;
/// Recoverable right-hand-side failures in a row before giving up.
constexpr int kMaxRecoverableFailures = 10;
}  // namespace

struct Dopri5Integrator::Impl {
  ReducedOde ode;
  Dopri5Options options;
  Dopri5Dense dense;
  bool initialised = false;
  bool derivative_pending = true;  ///< the next do_step evaluates f at its start first
  bool have_step = false;          ///< a step since the last initialize: calc_state is valid
  double t = 0.0;                  ///< the time of y, yp (the last return)
  double dt_proposal = 0.0;        ///< the step size to restart with
  std::vector<double> y, yp;       ///< completed at t
  std::vector<double> y_end, yp_end, g_end;  ///< at the dense stepper's current time
  std::vector<double> g_ref;       ///< indicators where the current step started
  FlowSlopes slopes;               ///< the double-crossing check's, at the step's ends
  State x_work;
  std::vector<double> y_work, yp_work, g_work;
  struct PendingRoot {
    bool active = false;
    double t = 0.0;
    std::vector<int> directions;
    State x;
    std::vector<double> y, yp, g;
  } pending;
  std::string deferred_failure;
  long steps = 0;
  long rejected = 0;
  long root_stops = 0;
  long reinitializations = 0;
  long double_crossings = 0;
  double wall_time_s = 0.0;

  Impl(const DaeView& s, const Dopri5Options& o)
      : ode(s), options(o),
        dense(odeint::make_dense_output(o.absolute_tolerance, o.relative_tolerance, Dopri5Stepper())),
        slopes(ode) {
    const std::size_t n = ode.full_size(), roots = ode.indicator_count();
    for (auto* v : {&y, &yp, &y_end, &yp_end, &y_work, &yp_work, &pending.y, &pending.yp}) v->assign(n, 0.0);
    for (auto* v : {&g_end, &g_ref, &g_work, &pending.g}) v->assign(roots, 0.0);
    x_work = State::Zero(static_cast<Eigen::Index>(ode.size()));
  }

  /// The first step after a restart at (x, x'): at most the last step and
  /// at most 0.01 ‖x‖/‖x'‖ in the tolerance-weighted RMS norm (the first
  /// guess of Hairer, Nørsett & Wanner, I, II.4, from the x' at hand: no
  /// extra evaluation). At a root (and after the discrete change there) an
  /// indicator sits a hair past 0; a first step long against the state's
  /// own time scale could carry it back across and out again unseen (two
  /// sign changes in one step: a bouncing ball's short flights).
  double restart_step(const State& x, std::span<const double> yp_full) const {
    double d0 = 0.0, d1 = 0.0;
    const auto index = ode.differential_indices();
    for (std::size_t k = 0; k < index.size(); ++k) {
      const double scale = options.absolute_tolerance + options.relative_tolerance * std::abs(x[k]);
      d0 += std::pow(x[k] / scale, 2);
      d1 += std::pow(yp_full[index[k]] / scale, 2);
    }
    const double guess =
        d0 > 1e-10 && d1 > 1e-10 ? 0.01 * std::sqrt(d0 / d1) : options.initial_step;
    if (!std::isfinite(guess) || !(guess > 0.0)) return options.initial_step;
    return dt_proposal > 0.0 ? std::min(dt_proposal, guess) : guess;
  }

  void restart(const State& x, double t0, double dt) {
    dense.initialize(x, t0, dt);
    derivative_pending = true;
    have_step = false;
  }

  /// The completed state at t inside the last step, by calc_state, into
  /// (y_out, yp_out). Throws EvaluationFailure.
  void state_at(double t_at, std::vector<double>& y_out, std::vector<double>& yp_out) {
    dense.calc_state(t_at, x_work);
    std::copy(y_end.begin(), y_end.end(), y_out.begin());  // algebraic starting guess
    if (const int code = ode.complete(t_at, view(x_work), y_out, yp_out)) throw EvaluationFailure{code};
  }

  /// The completed state and the indicators at t inside the last step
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

  /// How a step attempt ended.
  enum class Stepped { ok, retry, failed };
  Stepped take_step(double t_a, double t_stop, int& recoverable_failures, int& code, std::string& what);
  /// The event search on the step [t_a, t_b] just taken: a located event
  /// becomes the pending root. Returns 0, or the code of a failure whose
  /// message `what` describes.
  int search_step(double t_a, double t_b, StepResult& result, std::string& what);
};

/// One accepted step of the dense stepper from t_a, never past t_stop, and
/// the completed state and indicators at its end (y_end, yp_end, g_end).
/// `retry`: a recoverable right-hand-side failure; the stepper restarts
/// from t_a with a quarter of the step.
Dopri5Integrator::Impl::Stepped Dopri5Integrator::Impl::take_step(double t_a, double t_stop,
                                                                  int& recoverable_failures, int& code,
                                                                  std::string& what) {
  // Never step past t_stop: a step that would end past it (or within
  // 1 % of it) is cut (stretched) to end exactly there.
  double room = t_stop - t_a;
  if (t_a + room > t_stop) room = std::nextafter(room, 0.0);
  const double dt = dense.current_time_step();
  if (dt * 1.01 >= room && dt != room) {
    const State x = dense.current_state();
    restart(x, t_a, room);
  }
  if (options.double_crossings != DoubleCrossingCheck::off) slopes.step_from(y_end, yp_end);
  const long before = ode.completions();
  const bool derivative_first = derivative_pending;
  try {
    dense.do_step(OdeintSystem{&ode});
  } catch (const EvaluationFailure& f) {
    const long tries = (ode.completions() - before - (derivative_first ? 1 : 0)) / kEvaluationsPerTry;
    rejected += tries + 1;
    const double dt_failed = dense.current_time_step();
    t = t_a;
    y = y_end;
    yp = yp_end;
    code = f.code;
    what = ode.last_problem();
    if (f.code < 0) return Stepped::failed;
    if (++recoverable_failures > kMaxRecoverableFailures) {
      what += "; " + std::to_string(kMaxRecoverableFailures) + " recoverable failures in a row";
      return Stepped::failed;
    }
    const double dt_retry = 0.25 * dt_failed;
    if (dt_retry < 16.0 * same_time(t_a)) {
      what += "; the step size fell to " + format_time(dt_retry) + " s";
      return Stepped::failed;
    }
    const State x = dense.current_state();
    restart(x, t_a, dt_retry);
    return Stepped::retry;
  } catch (const std::exception& e) {  // odeint::step_adjustment_error and the like
    t = t_a;
    y = y_end;
    yp = yp_end;
    code = -1;
    what = std::string("Odeint: ") + e.what();
    return Stepped::failed;
  }
  recoverable_failures = 0;
  const long tries = (ode.completions() - before - (derivative_first ? 1 : 0)) / kEvaluationsPerTry;
  rejected += tries - 1;
  derivative_pending = false;
  have_step = true;
  ++steps;
  dt_proposal = dense.current_time_step();
  const double t_b = dense.current_time();
  // Indicators at the step end, on the completed state there.
  const int code_end = ode.complete(t_b, view(dense.current_state()), y_end, yp_end);
  code = code_end != 0 ? code_end : ode.indicators(t_b, y_end, yp_end, g_end);
  if (code != 0) {
    t = t_b;
    y = y_end;
    yp = yp_end;
    what = ode.last_problem();
    return Stepped::failed;
  }
  return Stepped::ok;
}

int Dopri5Integrator::Impl::search_step(double t_a, double t_b, StepResult& result, std::string& what) {
  PendingRoot& r = pending;
  bool kept = false;
  const EventSearch search = search_dense_step(
      ode,
      DenseStep{.integrator = Dopri5Integrator::name(), .check = options.double_crossings, .t_a = t_a, .t_b = t_b,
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
    r.x = dense.current_state();
    r.y = y_end;
    r.yp = yp_end;
  }
  r.g = search.g;
  r.directions = search.directions;
  r.active = true;
  return 0;
}

Dopri5Integrator::Dopri5Integrator(const DaeView& system, const Dopri5Options& options)
    : impl_(std::make_unique<Impl>(system, options)) {
  auto positive = [](double v) { return v > 0.0 && std::isfinite(v); };
  if (!positive(options.relative_tolerance) || !positive(options.absolute_tolerance))
    throw SolverSetupError("dopri5 set-up: tolerances must be positive and finite");
  if (!positive(options.initial_step))
    throw SolverSetupError("dopri5 set-up: the initial step must be positive and finite");
  if (options.max_steps_per_call <= 0)
    throw SolverSetupError("dopri5 set-up: max_steps_per_call must be positive");
}

Dopri5Integrator::~Dopri5Integrator() = default;

void Dopri5Integrator::reinitialize(double t, std::span<const double> y, std::span<const double> yp) {
  Impl& m = *impl_;
  if (m.initialised) ++m.reinitializations;
  State x(static_cast<Eigen::Index>(m.ode.size()));
  m.ode.gather(y, view(x));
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
    m.deferred_failure = failure_text(name(), t, code, m.ode.last_problem());
}

StepResult Dopri5Integrator::advance(double t_out, double t_stop) {
  Impl& m = *impl_;
  const Stopwatch stopwatch(m.wall_time_s);
  StepResult result;
  result.t = m.t;
  auto fail = [&](int code, const std::string& what) {
    result.outcome = StepOutcome::failure;
    result.t = m.t;
    result.return_code = code;
    result.message = failure_text(name(), m.t, code, what);
    return result;
  };
  if (auto early = failure_before_stepping(name(), m.initialised, m.t, m.deferred_failure)) return *early;
  t_out = std::min(t_out, t_stop);
  // Returns the state at t_out, which lies inside the last step (or at its end).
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
  if (t_out - m.t <= same_time(t_out)) return result;  // already there

  long steps_here = 0;
  int recoverable_failures = 0;
  m.ode.clear_problem();
  for (;;) {
    if (m.pending.active) {
      if (m.pending.t > t_out) return reached();  // the root lies beyond: x(t_out) first
      // Return the root and restart the dense stepper there.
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
    int code = 0;
    std::string what;
    const Impl::Stepped stepped = m.take_step(t_a, t_stop, recoverable_failures, code, what);
    if (stepped == Impl::Stepped::retry) continue;
    if (stepped == Impl::Stepped::failed) return fail(code, what);
    ++steps_here;
    if (const int c = m.search_step(t_a, m.dense.current_time(), result, what)) return fail(c, what);
  }
}

std::span<const double> Dopri5Integrator::y() const { return impl_->y; }
std::span<const double> Dopri5Integrator::yp() const { return impl_->yp; }
double Dopri5Integrator::t() const { return impl_->t; }

IntegratorStatistics Dopri5Integrator::statistics() const {
  const Impl& m = *impl_;
  IntegratorStatistics s;
  s.steps = m.steps;
  s.rejected_steps = m.rejected;
  s.residual_evaluations = m.ode.completions();
  s.indicator_evaluations = m.ode.indicator_evaluations();
  s.root_stops = m.root_stops;
  s.reinitializations = m.reinitializations;
  s.double_crossings = m.double_crossings;
  s.wall_time_s = m.wall_time_s;
  return s;
}

}  // namespace smasim::solver
