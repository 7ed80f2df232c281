#pragma once
/// The hybrid driver: runs any `HybridDae` with any `Integrator` from
/// t_start to t_end, stopping at samples, input breakpoints and located
/// indicator roots, and letting the system update its discrete state there.
///
/// (x⁻, x⁺: the state before and after, y, y' and the discrete state d.
/// With an explicit d (hybrid_system.h,
/// HybridDaeWithExplicitState) it is context.x, the HybridContext the
/// caller gave both run_hybrid and the integrator's DaeAdapter: the
/// re-evaluations are system.start(t, y, y'), system.begin_segment(d, t, y, y'),
/// system.handle_event(d, t, y, y', fired), and the driver stores the state
/// each returns in context.x before the integrator sees the system again. A
/// system that holds its state: initial_state, begin_segment(t, …),
/// handle_event(t, …) change it in place, and the context is empty.)
///
///   x⁺ ← system.start(t_start)  (or initial_state);  log(its event)    (not counted)
///   sampled: on_sample(t_start, y⁺); x⁺ ← system.begin_segment(x⁺, t_start); log(its event)
///   admissible(y⁺)?; integrator.reinitialize(t_start, y⁺)
///   record(t_start, output)
///   while t < t_end:
///     t_stop ← min(next sample, system.next_breakpoint(t), t_end)
///     two breakpoints closer than same_time → failed (the input between them
///                                              cannot be integrated)
///     repeat:                                    (one segment: input held smooth)
///       t_out ← min(next output time, t_stop)
///       result ← integrator.advance(t_out, t_stop)
///       failure → record(t, y); return failed(t, state, message)   (what was recorded is kept)
///       y not admissible → record(t, y); return failed("diverged: …")
///       work > max_evaluations → return failed("too much work: …")
///       root at t → update, x⁺ ← system.handle_event(x⁻, t, fired) (fired counts as crossed)
///                   update failed → record(t, x⁻); failed
///                   log(update.event)
///                   x⁺ not admissible → record(t, x⁻); failed
///                   integrator.reinitialize(t, x⁺)             (after every root)
///                   if the mode changed: record(t, x⁻, before_event), record(t, x⁺,
///                                        after_event); count it; chattering guard
///       reached t_out → record(t_out, output) when it is an output time
///     until t = t_stop
///     if t < t_end: on_sample(t, y) at samples;  update, x⁺ ← system.begin_segment(x⁻, t)
///                   update failed → record(t, x⁻); failed
///                   log(update.event)
///                   x⁺ not admissible → record(t, x⁻); failed
///                   at a sample where the discrete state did not change:
///                        integrator.resume(t, x⁺)   (only the input may have
///                        changed: the integrator restarts when it must, see
///                        Resumable; one without resume re-initialises)
///                   else integrator.reinitialize(t, x⁺)
///                   if the mode changed: record(t, x⁻, before); record(t, x⁺, after);
///                                        count it; chattering guard
///   record(t_end, output)
///
/// The event log is the driver's (HybridResult::events): log(e) appends the
/// system's record e of a mode change (hybrid_system.h, ModeChangeRecord;
/// a ModeChange {t, cause} for a system that names none), except when e
/// undoes the last record at the same instant (e.undoes(last), a mode that
/// lasted no time): then it removes that one, and the count takes the
/// previous change back. The system keeps no log.
///
/// Any exception from the system, the integrator (a SolverSetupError from a
/// re-initialisation mid-run), the sample hook or the observer ends the run
/// as failed too, with what was recorded kept: a failed run is a result
/// with a message, never an escape that loses the record.
///
/// Admissible: every component of y and y' finite and, when the system
/// declares its admissible region (hybrid_system.h, DeclaresStateBounds),
/// y inside it. A state outside is a run that diverged (an explicit method
/// past its stability limit, say), not an answer.
///
/// Work: the integrator's residual/right-hand-side plus root-function
/// evaluations, plus one for every root stop that changed no mode (so a
/// run that stops at roots for ever without doing anything ends too),
/// checked after every advance against `max_evaluations`.
///
/// The chattering guard stops a run whose events pile up: more than
/// `max_events` mode changes inside `window_s` of simulated time, which a
/// physical system does not do (Zeno behaviour or an indicator that sits at
/// zero). Changes at roots and at segment starts both count. The message
/// names the indicators that fired ("breakpoint"/"sample" for the latter).
/// A change that undoes the previous one at the same instant (see the
/// event log above: a zero-length mode) takes that one back from the
/// count; the before/after rows of both stay in the trajectory (they are
/// states the run passed through, at one t), their records leave the log.
/// (The messages keep the words "process changes" of the SMA runs that
/// the output files already hold.)

#include <algorithm>
#include <cmath>
#include <concepts>
#include <deque>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "solver/hybrid_system.h"
#include "solver/integrator_statistics.h"
#include "solver/step_result.h"

namespace smasim::solver {

template <class I>
concept Integrator = requires(I& i, const I& ci, double t, std::span<const double> y) {
  i.reinitialize(t, y, y);
  { i.advance(t, t) } -> std::same_as<StepResult>;
  { ci.y() } -> std::convertible_to<std::span<const double>>;
  { ci.yp() } -> std::convertible_to<std::span<const double>>;
  { ci.statistics() } -> std::convertible_to<IntegratorStatistics>;
};

/// Optional: an integrator that can step on across a segment start where
/// the system's discrete state did not change (the driver calls it at
/// control samples only; input breakpoints and events restart):
/// `resume(t, y, y')` restarts when y differs from its own state beyond
/// what its tolerances allow (y' may jump: the new input), and keeps
/// its history (order, step size, Jacobian) otherwise (ida_integrator.h).
template <class I>
concept Resumable = Integrator<I> && requires(I& i, double t, std::span<const double> y) { i.resume(t, y, y); };

struct ChatteringGuard {
  int max_events = 25;     ///< more mode changes than this …
  double window_s = 1e-6;  ///< … inside this much simulated time stop the run [s]
};

/// The default work bound of a run (DriverOptions::max_evaluations): ten
/// times the most any shipped scenario or study makes (measured: rk4 on
/// Van der Pol in `smasim solvers --problems`, 8e7; the plant's studies at
/// most 2.2e7, rk4 on the stiff major loop), and about a minute of work.
inline constexpr long kDefaultMaxEvaluations = 1'000'000'000;

struct DriverOptions {
  double t_start = 0.0;          ///< [s]
  double t_end = 1.0;            ///< [s]
  double output_interval = 0.1;  ///< spacing of the regular output rows [s]
  double sample_period = 0.0;    ///< control period L; 0 for an open loop [s]
  ChatteringGuard chattering;
  /// The run fails ("too much work") once the integrator has made more
  /// residual/right-hand-side plus root-function evaluations (plus root
  /// stops that changed no mode) than this.
  long max_evaluations = kDefaultMaxEvaluations;
};

/// Times closer than this count as the same instant in run_hybrid (sample
/// vs. output grid, reaching a stop) [s]. Two input breakpoints closer than
/// this cannot both be integrated to: the run fails.
inline double time_resolution(const DriverOptions& options) {
  return 1e-12 * std::max(1.0, std::abs(options.t_end));
}

enum class RowKind : int { output = 0, before_event = 1, after_event = 2 };

struct DriverResult {
  bool completed = false;
  double t_reached = 0.0;
  std::string message;  ///< empty when completed
  /// What the integrator reported while going on (StepResult::warnings),
  /// at most kMaxWarnings of them, then one line counting the rest.
  std::vector<std::string> warnings;
  IntegratorStatistics statistics;
  static constexpr std::size_t kMaxWarnings = 100;
};

/// A run's result with its event log: one record per mode change, in the
/// order they happened (hybrid_system.h, ModeChangeRecord), the system's
/// own type (S::EventRecord) or ModeChange. It starts with the change of
/// `initial_state` (if it returned one), then every change at segment
/// starts and roots; a change that undoes the previous one at the same
/// instant removes that one instead of being added. A failed run keeps
/// what was logged up to its failure (the change that failed is not in).
template <class Record>
struct HybridResult : DriverResult {
  std::vector<Record> events;
};

/// Callbacks: observe(t, y, y', discrete state, RowKind) records a row
/// (the discrete state is the one that held for that row: with an explicit
/// one, system.discrete_state(context.x) when the system names that part
/// (NamesRecordedState), context.x otherwise); on_sample(t, y) runs a
/// sampled controller (it may change the system's held input). `context`
/// must be the one the integrator's DaeAdapter reads.
template <HybridDae S, Integrator I, class Observer, class OnSample>
HybridResult<event_record_t<S>> run_hybrid(S& system, HybridContext<S>& context, I& integrator,
                                           const DriverOptions& options, Observer&& observe,
                                           OnSample&& on_sample) {
  using Record = event_record_t<S>;
  static_assert(ModeChangeRecord<Record>, "S::EventRecord: see ModeChangeRecord (hybrid_system.h)");
  const std::size_t n = system.size();
  double t = options.t_start;
  std::vector<double> y(n), yp(n);
  HybridResult<Record> result;
  long mode_changes = 0;
  std::deque<std::pair<double, std::string>> recent_events;

  auto fired_names = [&](const std::vector<int>& directions) {
    std::string names;
    for (std::size_t i = 0; i < directions.size(); ++i)
      if (directions[i] != 0) names += (names.empty() ? "" : "+") + system.indicator_name(i);
    return names;
  };
  long warnings_dropped = 0;
  auto collect_warnings = [&](const StepResult& step) {
    for (const std::string& w : step.warnings) {
      if (result.warnings.size() < DriverResult::kMaxWarnings)
        result.warnings.push_back(w);
      else
        ++warnings_dropped;
    }
  };
  auto finish_warnings = [&] {
    if (warnings_dropped > 0)
      result.warnings.push_back("… and " + std::to_string(warnings_dropped) + " more warnings");
  };
  auto fail_with_state = [&](double t_fail, const std::vector<double>& y_fail, const std::string& why) {
    std::ostringstream msg;
    msg.precision(12);
    msg << why << "; state at t = " << t_fail << " s: y = [";
    for (std::size_t i = 0; i < n; ++i) msg << (i ? ", " : "") << y_fail[i];
    msg << "]";
    finish_warnings();
    result.completed = false;
    result.t_reached = t_fail;
    result.message = msg.str();
    result.statistics = integrator.statistics();
    result.statistics.events = mode_changes;
    return result;
  };
  auto fail = [&](double t_fail, const std::string& why) { return fail_with_state(t_fail, y, why); };
  // The first bound (y, y') leaves, in words; empty when admissible.
  auto inadmissible = [&](const std::vector<double>& ys, const std::vector<double>& yps) -> std::string {
    for (std::size_t i = 0; i < n; ++i)
      if (!std::isfinite(ys[i]) || !std::isfinite(yps[i]))
        return "component " + std::to_string(i) + " of the state is not finite";
    if constexpr (DeclaresStateBounds<S>) {
      if (auto why = system.violated_bound(t, std::span<const double>(ys))) return *why;
    }
    return {};
  };
  auto diverged = [&](const std::string& why) { return "diverged: " + why; };
  long quiet_root_stops = 0;  // root stops that changed no mode
  auto work_done = [&] {
    const IntegratorStatistics s = integrator.statistics();
    return s.residual_evaluations + s.indicator_evaluations + quiet_root_stops;
  };
  auto too_much_work = [&] {
    const IntegratorStatistics s = integrator.statistics();
    std::ostringstream why;
    why << "too much work: " << s.residual_evaluations << " residual/right-hand-side and "
        << s.indicator_evaluations << " root-function evaluations and " << quiet_root_stops
        << " root stops that changed no process exceed the bound of " << options.max_evaluations
        << " (solver.max_evaluations)";
    return why.str();
  };
  // A failure a system reports from a re-evaluation (hybrid_system.h,
  // ReportsUpdateFailure); empty when it went well.
  auto update_failure = [&](const auto& update) -> std::string {
    if constexpr (requires { update.failure; }) return std::string(update.failure);
    return {};
  };
  auto load = [&] {
    std::copy(integrator.y().begin(), integrator.y().end(), y.begin());
    std::copy(integrator.yp().begin(), integrator.yp().end(), yp.begin());
  };

  // Logs the mode change of `update` (none: nothing) at t: the system's
  // record (`update.event`), or a ModeChange naming `cause`. A change that
  // undoes the last logged one at the same instant (Record::undoes)
  // removes that one instead; returns whether it did.
  auto log_event = [&](const auto& update, const std::string& cause) {
    if (!update.mode_changed) return false;
    std::optional<Record> record;
    if constexpr (requires { update.event; })
      record = update.event;
    else
      record = Record{t, cause};
    if (!record) return false;
    if (!result.events.empty() && result.events.back().t == record->t &&
        record->undoes(result.events.back())) {
      result.events.pop_back();
      return true;
    }
    result.events.push_back(std::move(*record));
    return false;
  };
  // Counts a mode change at t and applies the chattering guard, to
  // changes at roots and at segment starts (breakpoints, samples) alike.
  // A change that undid the previous one at the same instant (log_event
  // returned true) takes that one back from the count instead. Returns
  // false when the guard trips.
  auto count_mode_change = [&](bool undid_previous, std::string cause) {
    if (undid_previous) {
      // The start's and the first sample's changes are logged but not
      // counted, and they come before any counted one: undoing one of them
      // leaves the count at 0.
      if (mode_changes > 0) --mode_changes;
      if (!recent_events.empty()) recent_events.pop_back();
      return true;
    }
    ++mode_changes;
    recent_events.emplace_back(t, std::move(cause));
    while (!recent_events.empty() && t - recent_events.front().first > options.chattering.window_s)
      recent_events.pop_front();
    return static_cast<int>(recent_events.size()) <= options.chattering.max_events;
  };
  auto chattering_message = [&] {
    std::string names;
    for (const auto& [time, name] : recent_events)
      if (names.find(name) == std::string::npos) names += (names.empty() ? "" : ", ") + name;
    std::ostringstream why;
    why << "chattering: " << recent_events.size() << " process changes within "
        << options.chattering.window_s << " s (guard: at most " << options.chattering.max_events
        << "), indicators " << names;
    return why.str();
  };
  // The discrete state: the context's (HybridDaeWithExplicitState), which
  // the re-evaluations below replace with the one they return, or the one
  // the system holds.
  auto recorded_state = [&] {
    if constexpr (NamesRecordedState<S>)
      return system.discrete_state(std::as_const(context.x));
    else if constexpr (HybridDaeWithExplicitState<S>)
      return context.x;
    else
      return system.discrete_state();
  };
  auto begin_segment = [&] {
    if constexpr (HybridDaeWithExplicitState<S>) {
      auto transition = system.begin_segment(std::as_const(context.x), t, std::span<double>(y),
                                             std::span<double>(yp));
      context.x = std::move(transition.state);
      return std::move(transition.update);
    } else {
      return system.begin_segment(t, y, yp);
    }
  };
  auto handle_event = [&](std::span<const int> fired) {
    if constexpr (HybridDaeWithExplicitState<S>) {
      auto transition = system.handle_event(std::as_const(context.x), t, std::span<double>(y),
                                            std::span<double>(yp), fired);
      context.x = std::move(transition.state);
      return std::move(transition.update);
    } else {
      return system.handle_event(t, y, yp, fired);
    }
  };
  auto record = [&](const std::vector<double>& ys, const std::vector<double>& yps,
                    const auto& discrete, RowKind kind) {
    observe(t, std::span<const double>(ys), std::span<const double>(yps), discrete, kind);
  };
  try {
  if constexpr (HybridDaeWithExplicitState<S>) {
    auto transition = system.start(t, std::span<double>(y), std::span<double>(yp));
    context.x = std::move(transition.state);
    log_event(transition.update, "start");  // logged, not counted
  } else if constexpr (std::is_void_v<decltype(system.initial_state(t, y, yp))>) {
    system.initial_state(t, y, yp);
  } else {
    // The start's change is logged, not counted (it is no event of the run).
    log_event(system.initial_state(t, y, yp), "start");
  }
  if (options.sample_period > 0.0) {
    // The first sample is at t_start: the controller acts before anything moves.
    on_sample(t, std::span<const double>(y));
    const auto update = begin_segment();
    if (const std::string why = update_failure(update); !why.empty()) return fail(t, why);
    log_event(update, "sample");  // logged, not counted, as the start's
  }
  if (const std::string why = inadmissible(y, yp); !why.empty()) {
    record(y, yp, recorded_state(), RowKind::output);
    return fail(t, "the initial state is outside the region the model allows: " + why);
  }
  integrator.reinitialize(t, y, yp);
  record(y, yp, recorded_state(), RowKind::output);

  const double dt_out = options.output_interval;
  long output_index = 1;
  auto next_output = [&] { return options.t_start + static_cast<double>(output_index) * dt_out; };
  auto next_sample = [&](double now) {
    if (options.sample_period <= 0.0) return std::numeric_limits<double>::infinity();
    const double k = std::floor((now - options.t_start) / options.sample_period + 1e-9) + 1.0;
    return options.t_start + k * options.sample_period;
  };
  // Times closer than this count as the same instant (sample vs. output grid).
  const double same_time = time_resolution(options);
  // The last stop that was an input breakpoint (NaN before the first).
  double last_breakpoint = std::numeric_limits<double>::quiet_NaN();

  while (t < options.t_end - same_time) {
    const double sample_time = next_sample(t);
    const double breakpoint = system.next_breakpoint(t);
    if (t == last_breakpoint && breakpoint - t <= same_time && breakpoint < options.t_end - same_time) {
      std::ostringstream why;
      why.precision(17);
      why << "input breakpoints at t = " << t << " s and " << breakpoint
          << " s are closer than the driver resolves (" << same_time
          << " s): the input between them cannot be integrated";
      return fail(t, why.str());
    }
    const double t_stop = std::min({sample_time, breakpoint, options.t_end});
    while (t < t_stop - same_time) {
      const double t_out = std::min(next_output(), t_stop);
      const StepResult step = integrator.advance(t_out, t_stop);
      load();
      t = step.t;
      collect_warnings(step);
      if (step.outcome == StepOutcome::failure) {
        // The state where the integrator gave up is the last row kept.
        record(y, yp, recorded_state(), RowKind::output);
        return fail(t, step.message);
      }
      if (const std::string why = inadmissible(y, yp); !why.empty()) {
        record(y, yp, recorded_state(), RowKind::output);
        return fail(t, diverged(why));
      }
      if (step.outcome == StepOutcome::root) {
        const std::vector<double> y_before = y, yp_before = yp;
        const auto discrete_before = recorded_state();
        const auto update = handle_event(step.root_directions);
        if (std::string why = update_failure(update); !why.empty()) {
          record(y_before, yp_before, discrete_before, RowKind::output);
          return fail_with_state(t, y_before, "the event (" + fired_names(step.root_directions) +
                                                  ") could not be handled: " + why);
        }
        const std::string cause = fired_names(step.root_directions);
        const bool undid_previous = log_event(update, cause);
        if (const std::string why = inadmissible(y, yp); !why.empty()) {
          record(y_before, yp_before, discrete_before, RowKind::output);
          return fail(t, diverged(why) + " (after the event handler)");
        }
        // Re-initialise after every root, not only when the discrete state
        // changed: SUNDIALS' root finder treats a component that sits at
        // exactly 0 at the start of an integration as inactive until it moves
        // away, but one that is still 0 just after a root it reported is
        // "Root found at and very near t" (IDA_ILL_INPUT / CV_ILL_INPUT).
        // An indicator whose resolution is coarser than the time it moves
        // within the root tolerance (a run starting on a band edge,
        // data/scenarios/adversarial/start_on_band_edge_actuator.toml) does
        // exactly that. The restart costs a few small steps per root.
        integrator.reinitialize(t, y, yp);
        if (update.mode_changed) {
          record(y_before, yp_before, discrete_before, RowKind::before_event);
          record(y, yp, recorded_state(), RowKind::after_event);
          if (!count_mode_change(undid_previous, cause)) return fail(t, chattering_message());
        } else {
          ++quiet_root_stops;
        }
      }
      while (next_output() <= t + same_time && next_output() <= options.t_end + same_time) {
        if (step.outcome == StepOutcome::reached || std::abs(next_output() - t) <= same_time)
          record(y, yp, recorded_state(), RowKind::output);
        ++output_index;
      }
      if (work_done() > options.max_evaluations) return fail(t, too_much_work());
    }
    t = t_stop;
    if (t >= options.t_end - same_time) break;
    if (t == breakpoint) last_breakpoint = t;
    const bool at_sample = std::abs(t - sample_time) <= same_time;  // never when open-loop (∞)
    if (at_sample) on_sample(t, std::span<const double>(y));
    const std::vector<double> y_before = y, yp_before = yp;
    const auto discrete_before = recorded_state();
    const auto update = begin_segment();
    if (std::string why = update_failure(update); !why.empty()) {
      record(y_before, yp_before, discrete_before, RowKind::output);
      return fail_with_state(t, y_before, std::string("the segment start (") +
                                              (at_sample ? "sample" : "breakpoint") +
                                              ") could not be handled: " + why);
    }
    const std::string cause = at_sample ? "sample" : "breakpoint";
    const bool undid_previous = log_event(update, cause);
    if (const std::string why = inadmissible(y, yp); !why.empty()) {
      record(y_before, yp_before, discrete_before, RowKind::output);
      return fail(t, diverged(why) + " (at the segment start)");
    }
    bool resumed = false;
    if constexpr (Resumable<I>) {
      // Only at samples: an open-loop input breakpoint is rare, and its
      // restart keeps open-loop results exactly what they were.
      if (at_sample && !update.discrete_changed) {
        integrator.resume(t, y, yp);
        resumed = true;
      }
    }
    if (!resumed) integrator.reinitialize(t, y, yp);
    if (update.mode_changed) {
      record(y_before, yp_before, discrete_before, RowKind::before_event);
      record(y, yp, recorded_state(), RowKind::after_event);
      if (!count_mode_change(undid_previous, cause)) return fail(t, chattering_message());
    }
  }
  // The last row is always at t_end, on the output grid or not.
  if (options.t_start + static_cast<double>(output_index - 1) * dt_out < t - same_time)
    record(y, yp, recorded_state(), RowKind::output);
  } catch (const std::exception& e) {
    // Whatever was recorded stays; the state is the last one the driver held.
    return fail(t, std::string("the run stopped on an error: ") + e.what());
  }
  finish_warnings();
  result.completed = true;
  result.t_reached = t;
  result.statistics = integrator.statistics();
  result.statistics.events = mode_changes;
  return result;
}

/// Without a sampled controller.
template <HybridDae S, Integrator I, class Observer>
HybridResult<event_record_t<S>> run_hybrid(S& system, HybridContext<S>& context, I& integrator,
                                           const DriverOptions& options, Observer&& observe) {
  return run_hybrid(system, context, integrator, options, std::forward<Observer>(observe),
                    [](double, std::span<const double>) {});
}

/// A system that holds its own discrete state needs no context.
template <HybridDae S, Integrator I, class Observer, class OnSample>
  requires(!HybridDaeWithExplicitState<S>)
HybridResult<event_record_t<S>> run_hybrid(S& system, I& integrator, const DriverOptions& options,
                                           Observer&& observe, OnSample&& on_sample) {
  HybridContext<S> none;
  return run_hybrid(system, none, integrator, options, std::forward<Observer>(observe),
                    std::forward<OnSample>(on_sample));
}
template <HybridDae S, Integrator I, class Observer>
  requires(!HybridDaeWithExplicitState<S>)
HybridResult<event_record_t<S>> run_hybrid(S& system, I& integrator, const DriverOptions& options,
                                           Observer&& observe) {
  HybridContext<S> none;
  return run_hybrid(system, none, integrator, options, std::forward<Observer>(observe),
                    [](double, std::span<const double>) {});
}

}  // namespace smasim::solver
