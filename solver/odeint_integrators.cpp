#include "solver/odeint_integrators.h"

#include "solver/hidden_crossing.h"

#include <Eigen/Core>
#include <boost/math/tools/toms748_solve.hpp>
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

/// SUNDIALS' sign-change rule: +1 rising, −1 falling, 0 none. An indicator
/// exactly 0 at the start is inactive; reaching exactly 0 counts.
int crossing(double g0, double g1) {
  if (g0 < 0.0) return g1 >= 0.0 ? 1 : 0;
  if (g0 > 0.0) return g1 <= 0.0 ? -1 : 0;
  return 0;
}

bool any_crossing(std::span<const double> g0, std::span<const double> g1) {
  for (std::size_t i = 0; i < g0.size(); ++i)
    if (crossing(g0[i], g1[i]) != 0) return true;
  return false;
}

std::vector<int> crossings(std::span<const double> g0, std::span<const double> g1) {
  std::vector<int> d(g0.size(), 0);
  for (std::size_t i = 0; i < g0.size(); ++i) d[i] = crossing(g0[i], g1[i]);
  return d;
}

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

/// Scratch space for evaluations off the accepted points.
struct Probe {
  State x, dxdt;
  std::vector<double> y, yp, g;
  explicit Probe(const ReducedOde& ode)
      : x(State::Zero(static_cast<Eigen::Index>(ode.size()))), dxdt(x),
        y(ode.full_size(), 0.0), yp(ode.full_size(), 0.0), g(ode.indicator_count(), 0.0) {}
};

/// dg/dt at a completed point (t, y, y', g) of the solution, by one
/// difference quotient along the flow, g(t + δ, x + δ x'), with δ pointing
/// into the step (`into_step` = +span at its start, −span at its end) so
/// that nothing is evaluated outside it: |δ| = √ε max(1, |t|), at most a
/// quarter of the step. Returns the first non-zero evaluation code.
int indicator_slopes(ReducedOde& ode, double t, std::span<const double> y,
                     std::span<const double> yp, std::span<const double> g, double into_step,
                     Probe& probe, std::vector<double>& slopes) {
  const double size = std::min(std::sqrt(kEps) * std::max(1.0, std::abs(t)), 0.25 * std::abs(into_step));
  const double t_probe = t + std::copysign(size, into_step);
  const double delta = t_probe - t;  // exactly representable step
  if (delta == 0.0) {
    std::fill(slopes.begin(), slopes.end(), 0.0);
    return 0;
  }
  ode.gather(y, view(probe.x));
  ode.gather(yp, view(probe.dxdt));
  probe.x += delta * probe.dxdt;
  std::copy(y.begin(), y.end(), probe.y.begin());  // algebraic starting guess
  if (const int code = ode.complete(t_probe, view(probe.x), probe.y, probe.yp)) return code;
  if (const int code = ode.indicators(t_probe, probe.y, probe.yp, probe.g)) return code;
  for (std::size_t i = 0; i < slopes.size(); ++i) slopes[i] = (probe.g[i] - g[i]) / delta;
  return 0;
}

std::string hidden_pair_warning(const char* integrator, const std::string& indicator, double t_a,
                                double t_b, const ClosestApproach& a) {
  std::ostringstream value;
  value.precision(12);
  value << a.value;
  return std::string(integrator) + ": indicator " + indicator + " changed sign and back inside the step [" +
         format_time(t_a) + ", " + format_time(t_b) + "] s (" + value.str() + " at t = " +
         format_time(t_a + a.offset) + " s): a pair of events was not located (double_crossings = warn)";
}

/// A recoverable evaluation failure inside the double-crossing check skips
/// it for that step (the check is an addition to the step, which succeeded).
std::string check_skipped_warning(const char* integrator, double t_a, double t_b,
                                  const std::string& problem) {
  return std::string(integrator) + ": double-crossing check skipped for the step [" + format_time(t_a) +
         ", " + format_time(t_b) + "] s: " + problem;
}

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
  Probe probe;   ///< the slopes' difference quotients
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

  /// The double-crossing check of the step of size s from `now` to
  /// `trial` (no indicator changed sign over it): `earliest` becomes the
  /// smallest offset at which a hidden pair's indicator has crossed (left
  /// as is when none did, or when the check only warns). Returns the first
  /// non-zero evaluation code.
  int find_hidden_pair(double s, double t_end, double& earliest, std::vector<std::string>& warnings) {
    if (!now.slope_valid) {
      if (const int code = indicator_slopes(ode, t, now.y, now.yp, now.g, s, probe, now.slope))
        return code;
      now.slope_valid = true;
    }
    if (const int code = indicator_slopes(ode, t_end, trial.y, trial.yp, trial.g, -s, probe, trial.slope))
      return code;
    trial.slope_valid = true;
    for (std::size_t i = 0; i < now.g.size(); ++i) {
      if (!may_hide_crossing(now.g[i], now.slope[i], trial.g[i], trial.slope[i])) continue;
      ClosestApproach a;
      try {
        a = closest_approach(
            [&](double offset) {
              if (const int code = step_to(offset, t + offset, search)) throw EvaluationFailure{code};
              return search.g[i];
            },
            s, now.g[i] > 0.0 ? 1 : -1);
      } catch (const EvaluationFailure& f) {
        return f.code;
      }
      if (!a.crossed) continue;
      ++double_crossings;
      if (options.double_crossings == DoubleCrossingCheck::warn)
        warnings.push_back(hidden_pair_warning(Rk4Integrator::name(), ode.system().indicator_name(i), t, t_end, a));
      else
        earliest = std::min(earliest, a.offset);
    }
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
    double hi = s, t_hi = t_end;
    const bool crossed = any_crossing(m.now.g, m.trial.g);
    // The double-crossing check runs on steps with an ordinary crossing
    // too: a hidden pair may lie before it, and the bisection below, which
    // tests the step ends only, could step over the pair.
    if (m.options.double_crossings != DoubleCrossingCheck::off && m.ode.indicator_count() > 0) {
      double hidden = s;  // where a hidden pair's indicator has crossed, s if nowhere
      const int code = m.find_hidden_pair(s, t_end, hidden, result.warnings);
      if (code < 0) return fail(code, m.ode.last_problem() + " (while checking for a double crossing)");
      if (code > 0) {
        // The check is an addition to the paper's method: a recoverable
        // failure off the solution skips it for this step, and says so.
        result.warnings.push_back(check_skipped_warning(name(), m.t, t_end, m.ode.last_problem()));
        hidden = s;
      }
      if (hidden < s) {
        // The step of size `hidden` ends with the indicator crossed, the
        // bracket's far end. Repeated here, it must still cross (the
        // algebraic solve's warm start may differ in the last bit from
        // the search's); if it does not, the pair was a graze at round-off.
        if (const int c = m.step_to(hidden, m.t + hidden, m.search))
          return fail(c, m.ode.last_problem() + " (while locating an event by bisection)");
        if (any_crossing(m.now.g, m.search.g)) {
          hi = hidden;
          t_hi = m.t + hidden;
          std::swap(m.trial, m.search);
        }
      }
    }
    if (!crossed && hi == s) {
      m.accept(m.trial, t_end);
      continue;
    }
    // Prediction–correction: bisect the step size over (lo, hi], where a
    // step of size hi ends with an indicator changed and one of size lo
    // does not, re-integrating one RK4 step from (t, x) each time.
    double lo = 0.0;
    std::swap(m.bracket, m.trial);
    while (hi - lo > tolerance) {
      const double mid = 0.5 * (lo + hi);
      if (!(mid > lo && mid < hi)) break;  // the bracket is at round-off
      if (const int code = m.step_to(mid, m.t + mid, m.trial))
        return fail(code, m.ode.last_problem() + " (while locating an event by bisection)");
      if (any_crossing(m.now.g, m.trial.g)) {
        hi = mid;
        t_hi = m.t + mid;
        std::swap(m.bracket, m.trial);
      } else {
        lo = mid;
      }
    }
    result.root_directions = crossings(m.now.g, m.bracket.g);
    m.accept(m.bracket, t_hi);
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
  std::vector<double> slope_ref, slope_end;  ///< dg/dt there and at the step end
  bool slope_ref_valid = false;
  std::vector<double> y_start, yp_start;  ///< the completed state where the step started
  Probe probe;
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
        probe(ode) {
    const std::size_t n = ode.full_size(), roots = ode.indicator_count();
    for (auto* v : {&y, &yp, &y_end, &yp_end, &y_work, &yp_work, &pending.y, &pending.yp, &y_start,
                    &yp_start})
      v->assign(n, 0.0);
    for (auto* v : {&g_end, &g_ref, &g_work, &pending.g, &slope_ref, &slope_end}) v->assign(roots, 0.0);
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

  /// Indicator i at t inside the last step (the function toms748 solves).
  double indicator_at(double t_at, std::size_t i) {
    state_at(t_at, y_work, yp_work);
    if (const int code = ode.indicators(t_at, y_work, yp_work, g_work)) throw EvaluationFailure{code};
    return g_work[i];
  }
};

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
  m.slope_ref_valid = false;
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
      m.slope_ref_valid = false;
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
    // Never step past t_stop: a step that would end past it (or within
    // 1 % of it) is cut (stretched) to end exactly there.
    double room = t_stop - t_a;
    if (t_a + room > t_stop) room = std::nextafter(room, 0.0);
    const double dt = m.dense.current_time_step();
    if (dt * 1.01 >= room && dt != room) {
      const State x = m.dense.current_state();
      m.restart(x, t_a, room);
    }
    const bool check_pairs = m.options.double_crossings != DoubleCrossingCheck::off;
    if (check_pairs && !m.slope_ref_valid) {
      m.y_start = m.y_end;  // the completed state at t_a
      m.yp_start = m.yp_end;
    }
    const long before = m.ode.completions();
    const bool derivative_first = m.derivative_pending;
    try {
      m.dense.do_step(OdeintSystem{&m.ode});
    } catch (const EvaluationFailure& f) {
      const long tries = (m.ode.completions() - before - (derivative_first ? 1 : 0)) / kEvaluationsPerTry;
      m.rejected += tries + 1;
      const double dt_failed = m.dense.current_time_step();
      m.t = t_a;
      m.y = m.y_end;
      m.yp = m.yp_end;
      if (f.code < 0) return fail(f.code, m.ode.last_problem());
      if (++recoverable_failures > kMaxRecoverableFailures)
        return fail(f.code, m.ode.last_problem() + "; " + std::to_string(kMaxRecoverableFailures) +
                                " recoverable failures in a row");
      const double dt_retry = 0.25 * dt_failed;
      if (dt_retry < 16.0 * same_time(t_a))
        return fail(f.code, m.ode.last_problem() + "; the step size fell to " +
                                format_time(dt_retry) + " s");
      const State x = m.dense.current_state();
      m.restart(x, t_a, dt_retry);
      continue;
    } catch (const std::exception& e) {  // odeint::step_adjustment_error and the like
      m.t = t_a;
      m.y = m.y_end;
      m.yp = m.yp_end;
      return fail(-1, std::string("Odeint: ") + e.what());
    }
    recoverable_failures = 0;
    const long tries = (m.ode.completions() - before - (derivative_first ? 1 : 0)) / kEvaluationsPerTry;
    m.rejected += tries - 1;
    m.derivative_pending = false;
    m.have_step = true;
    ++m.steps;
    ++steps_here;
    m.dt_proposal = m.dense.current_time_step();
    const double t_b = m.dense.current_time();

    // Indicators at the step end, on the completed state there.
    const int code_end = m.ode.complete(t_b, view(m.dense.current_state()), m.y_end, m.yp_end);
    const int code = code_end != 0 ? code_end : m.ode.indicators(t_b, m.y_end, m.yp_end, m.g_end);
    if (code != 0) {
      m.t = t_b;
      m.y = m.y_end;
      m.yp = m.yp_end;
      return fail(code, m.ode.last_problem());
    }
    // Every indicator's bracket [t_a, t_far]: the step, for one that
    // changed sign over it, or up to where a hidden pair's indicator has
    // crossed (the double-crossing check).
    struct Bracket {
      std::size_t indicator;
      double t_far, g_far;
    };
    std::vector<Bracket> brackets;
    for (std::size_t i = 0; i < m.g_end.size(); ++i)
      if (crossing(m.g_ref[i], m.g_end[i]) != 0 && m.g_end[i] != 0.0) brackets.push_back({i, t_b, m.g_end[i]});
    if (check_pairs && m.ode.indicator_count() > 0) {
      try {
        if (!m.slope_ref_valid) {
          const int c = indicator_slopes(m.ode, t_a, m.y_start, m.yp_start, m.g_ref, t_b - t_a,
                                         m.probe, m.slope_ref);
          if (c != 0) throw EvaluationFailure{c};
        }
        const int c = indicator_slopes(m.ode, t_b, m.y_end, m.yp_end, m.g_end, t_a - t_b, m.probe,
                                       m.slope_end);
        if (c != 0) throw EvaluationFailure{c};
        for (std::size_t i = 0; i < m.g_end.size(); ++i) {
          if (!may_hide_crossing(m.g_ref[i], m.slope_ref[i], m.g_end[i], m.slope_end[i])) continue;
          const ClosestApproach a = closest_approach(
              [&](double offset) { return m.indicator_at(t_a + offset, i); }, t_b - t_a,
              m.g_ref[i] > 0.0 ? 1 : -1);
          if (!a.crossed) continue;
          ++m.double_crossings;
          if (m.options.double_crossings == DoubleCrossingCheck::warn)
            result.warnings.push_back(
                hidden_pair_warning(name(), m.ode.system().indicator_name(i), t_a, t_b, a));
          else
            brackets.push_back({i, t_a + a.offset, a.value});
        }
        m.slope_ref = m.slope_end;
        m.slope_ref_valid = true;
      } catch (const EvaluationFailure& f) {
        if (f.code < 0) {
          m.t = t_b;
          m.y = m.y_end;
          m.yp = m.yp_end;
          return fail(f.code, m.ode.last_problem() + " (while checking for a double crossing)");
        }
        // The step itself succeeded: a recoverable failure off the
        // solution skips the check for this step (the brackets found so
        // far stand), and says so.
        result.warnings.push_back(check_skipped_warning(name(), t_a, t_b, m.ode.last_problem()));
        m.slope_ref_valid = false;
      }
    }
    if (brackets.empty() && !any_crossing(m.g_ref, m.g_end)) {
      m.g_ref = m.g_end;
      continue;
    }
    // Locate each sign change on the dense output and keep the earliest.
    // toms748 keeps f(a) of the start's sign and f(b) of the end's, so b
    // is the far end of the bracket, where the indicator has changed.
    double t_root = t_b;
    try {
      for (const Bracket& b : brackets) {
        if (b.g_far == 0.0) {  // a hidden pair's indicator found exactly at 0
          t_root = std::min(t_root, b.t_far);
          continue;
        }
        std::uintmax_t max_iterations = 200;
        const auto bracket = boost::math::tools::toms748_solve(
            [&](double s) { return m.indicator_at(s, b.indicator); }, t_a, b.t_far, m.g_ref[b.indicator],
            b.g_far,
            [](double a, double b) { return std::abs(b - a) <= 4.0 * kEps * std::max(std::abs(a), std::abs(b)); },
            max_iterations);
        t_root = std::min(t_root, bracket.second);
      }
      Impl::PendingRoot& r = m.pending;
      r.t = t_root;
      if (t_root < t_b) {
        m.state_at(t_root, r.y, r.yp);
        r.x = m.x_work;
        if (const int c = m.ode.indicators(t_root, r.y, r.yp, r.g)) throw EvaluationFailure{c};
        r.directions = crossings(m.g_ref, r.g);
      }
      if (t_root >= t_b || !any_crossing(m.g_ref, r.g)) {  // at the step end
        r.t = t_b;
        r.x = m.dense.current_state();
        r.y = m.y_end;
        r.yp = m.yp_end;
        r.g = m.g_end;
        r.directions = crossings(m.g_ref, m.g_end);
      }
      r.active = true;
    } catch (const EvaluationFailure& f) {
      m.t = t_b;  // the accepted step's end, where y_end is
      m.y = m.y_end;
      m.yp = m.yp_end;
      return fail(f.code, m.ode.last_problem() + " (while locating an event)");
    } catch (const std::exception& e) {
      return fail(-1, std::string("Boost.Math toms748_solve: ") + e.what());
    }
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
