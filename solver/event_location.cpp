#include "solver/event_location.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "solver/reduced_ode.h"  // format_time

namespace smasim::solver {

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

std::string hidden_pair_warning(const char* integrator, const std::string& indicator, double t_a,
                                double t_b, const ClosestApproach& a) {
  std::ostringstream value;
  value.precision(12);
  value << a.value;
  return std::string(integrator) + ": indicator " + indicator + " changed sign and back inside the step [" +
         format_time(t_a) + ", " + format_time(t_b) + "] s (" + value.str() + " at t = " +
         format_time(t_a + a.offset) + " s): a pair of events was not located (double_crossings = warn)";
}

std::string check_skipped_warning(const char* integrator, double t_a, double t_b,
                                  const std::string& problem) {
  return std::string(integrator) + ": double-crossing check skipped for the step [" + format_time(t_a) +
         ", " + format_time(t_b) + "] s: " + problem;
}

StepSearchResult search_step(StepSearchCursor& c, double t_hi, const InterpolantSearch& how,
                             std::vector<std::string>& warnings) {
  StepSearchResult r;
  if (c.g_lo.empty()) {
    c.t_lo = t_hi;
    return r;
  }
  auto failed = [&](int code, StepSearchFailure where) {
    r.outcome = StepSearchOutcome::failed;
    r.code = code;
    r.failure = where;
    return r;
  };
  if (const int code = how.indicators_at(t_hi, c.g_hi)) return failed(code, StepSearchFailure::at_end);
  const EventLocationOptions location{.refinement = RootRefinement::illinois,
                                      .time_tolerance = how.time_tolerance,
                                      .double_crossings = how.double_crossings,
                                      .root_directions = how.root_directions};
  const EventSearch search = locate_event(
      how.indicators_at,
      StepEnds{.t0 = c.t_lo, .t1 = t_hi, .g0 = c.g_lo, .g1 = c.g_hi,
               .slope0 = c.slope_lo_valid ? std::span<const double>(c.slope_lo) : std::span<const double>()},
      location,
      [&] {
        how.keep();
        r.kept = true;
      });
  for (const HiddenPair& pair : search.hidden_pairs) {
    ++r.hidden_pairs;
    if (location.double_crossings == DoubleCrossingCheck::warn)
      warnings.push_back(
          hidden_pair_warning(how.integrator, how.indicator_name(pair.indicator), c.t_lo, t_hi, pair.approach));
  }
  if (search.check_skipped_code != 0)
    warnings.push_back(check_skipped_warning(how.integrator, c.t_lo, t_hi, how.problem()));
  if (search.code != 0)
    return failed(search.code, search.failed_in_check ? StepSearchFailure::checking : StepSearchFailure::locating);
  c.slope_lo = search.slope1;
  c.slope_lo_valid = !search.slope1.empty();
  if (!search.found) {
    c.t_lo = t_hi;
    c.g_lo = c.g_hi;
    return r;
  }
  // The next search starts at the event with the indicators there: a
  // caller that steps on without re-initialising (the idaRoberts_dns
  // replay) would otherwise find the same crossing again from the old
  // g_lo, forever.
  c.t_lo = search.t;
  c.g_lo = search.g;
  c.slope_lo_valid = false;
  r.outcome = StepSearchOutcome::event;
  r.t = search.t;
  r.directions = search.directions;
  return r;
}

namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();
/// Illinois iterations at most; each shrinks the bracket, so this is a
/// guard against a pathological interpolant, not a limit ever reached.
constexpr int kMaxRefinements = 200;

/// Leaves a nested search at a failed evaluation.
struct Failed {
  int code;
};

/// One search's state: the bracket (lo, hi] with the indicators at both ends.
class Search {
 public:
  Search(const IndicatorInterpolant& f, const StepEnds& ends, std::span<const int> directions,
         const KeepLastEvaluation& keep, EventSearch& out)
      : f_(f), ends_(ends), directions_(directions), keep_(keep), out_(out), g0_(ends.g0), g_lo_(ends.g0.begin(), ends.g0.end()),
        g_hi_(ends.g1.begin(), ends.g1.end()), work_(ends.g0.size(), 0.0), hi_(ends.t1) {}

  /// g at t into work_; throws Failed. With `may_move_hi`, an evaluation
  /// before hi with an indicator changed becomes hi.
  const std::vector<double>& evaluate(double t, bool may_move_hi) {
    ++out_.evaluations;
    if (const int code = f_(t, work_)) throw Failed{code};
    if (may_move_hi && t < hi_ && any_fires(work_)) move_hi(t);
    return work_;
  }

  void move_hi(double t) {
    hi_ = t;
    g_hi_ = work_;
    if (keep_) keep_();
  }

  /// crossing(g0_i, g_i) if that direction may fire, else 0.
  int fires(std::size_t i, double g) const {
    const int c = crossing(g0_[i], g);
    if (c == 0 || directions_.empty() || directions_[i] == 0 || directions_[i] == c) return c;
    return 0;
  }
  bool any_fires(std::span<const double> g) const {
    for (std::size_t i = 0; i < g.size(); ++i)
      if (fires(i, g[i]) != 0) return true;
    return false;
  }
  std::vector<int> directions_fired(std::span<const double> g) const {
    std::vector<int> d(g.size(), 0);
    for (std::size_t i = 0; i < g.size(); ++i) d[i] = fires(i, g[i]);
    return d;
  }

  /// Whether anything fired over (lo, hi].
  bool bracketed() const { return any_fires(g_hi_); }

  /// The double-crossing check (hidden_crossing.h). Throws Failed.
  void check_pairs(DoubleCrossingCheck mode) {
    const std::size_t n = g0_.size();
    const bool locate = mode == DoubleCrossingCheck::locate;
    std::vector<double> slope0(ends_.slope0.begin(), ends_.slope0.end());
    std::vector<double> slope1(ends_.slope1.begin(), ends_.slope1.end());
    const double t0 = ends_.t0, t1 = ends_.t1, span = t1 - t0;
    // Difference quotients into the step; the probe's distance is the
    // representable difference, so the quotient has no rounding of its own.
    if (slope0.size() != n) {
      slope0.assign(n, 0.0);
      const double probe = t0 + std::min(std::sqrt(kEps) * std::max(1.0, std::abs(t0)), 0.25 * span);
      const double d = probe - t0;
      const auto& g = evaluate(probe, false);
      for (std::size_t i = 0; i < n; ++i) slope0[i] = d > 0.0 ? (g[i] - g0_[i]) / d : 0.0;
    }
    if (slope1.size() != n) {
      slope1.assign(n, 0.0);
      const double probe = t1 - std::min(std::sqrt(kEps) * std::max(1.0, std::abs(t1)), 0.25 * span);
      const double d = t1 - probe;
      const auto& g = evaluate(probe, false);
      for (std::size_t i = 0; i < n; ++i) slope1[i] = d > 0.0 ? (ends_.g1[i] - g[i]) / d : 0.0;
    }
    out_.slope1 = slope1;
    for (std::size_t i = 0; i < n; ++i) {
      if (!may_hide_crossing(g0_[i], slope0[i], ends_.g1[i], slope1[i])) continue;
      const int first = g0_[i] > 0.0 ? -1 : 1;  // the pair's first crossing
      if (!directions_.empty() && directions_[i] != 0 && directions_[i] != first) continue;
      const ClosestApproach a = closest_approach(
          [&](double offset) { return evaluate(t0 + offset, false)[i]; }, span, g0_[i] > 0.0 ? 1 : -1);
      if (!a.crossed) continue;
      out_.hidden_pairs.push_back({i, a});
      // The search stopped at its first evaluation that crossed (the last
      // one, still in work_): with `locate`, a bracket end when earlier.
      if (locate && t0 + a.offset < hi_) move_hi(t0 + a.offset);
    }
  }

  /// The paper's bisection: midpoints until hi − lo ≤ tolerance.
  void bisect(double tolerance) {
    double lo = ends_.t0;
    while (hi_ - lo > tolerance) {
      const double mid = 0.5 * (lo + hi_);
      if (!(mid > lo && mid < hi_)) break;  // the bracket is at round-off
      evaluate(mid, true);
      if (hi_ != mid) lo = mid;
    }
  }

  /// SUNDIALS' modified secant (IDARootfind, cvRootfind): the secant root
  /// of the indicator whose own secant root lies earliest, the value kept
  /// at the end that did not move scaled by ½ per repetition (Illinois),
  /// trials kept ½ tolerance inside the bracket; stops when hi − lo ≤
  /// tolerance or at an indicator exactly 0.
  void illinois(double tolerance) {
    const std::size_t n = g0_.size();
    double lo = ends_.t0;
    int side = 0, side_before = -1;
    double alpha = 1.0;
    // The indicator with the largest |g_hi / (g_hi − g_lo)| among those
    // that changed strictly over the bracket; chosen again when hi moves,
    // kept when lo does (as IDARootfind does).
    auto choose = [&] {
      std::size_t best = n;
      double max_fraction = 0.0;
      for (std::size_t i = 0; i < n; ++i) {
        if (g_hi_[i] == 0.0 || !(g_lo_[i] * g_hi_[i] < 0.0) || fires(i, g_hi_[i]) == 0) continue;
        const double fraction = std::abs(g_hi_[i] / (g_hi_[i] - g_lo_[i]));
        if (fraction > max_fraction) {
          max_fraction = fraction;
          best = i;
        }
      }
      return best;
    };
    std::size_t imax = choose();
    if (imax == n) return;  // only zeros at hi: it is the root
    for (int iteration = 0; iteration < kMaxRefinements && hi_ - lo > tolerance; ++iteration) {
      if (side_before == side) alpha = side == 2 ? 2.0 * alpha : 0.5 * alpha;
      else alpha = 1.0;
      double mid = hi_ - (hi_ - lo) * g_hi_[imax] / (g_hi_[imax] - alpha * g_lo_[imax]);
      if (std::abs(mid - lo) < 0.5 * tolerance) {
        const double fraction_of_bracket = std::abs(hi_ - lo) / tolerance;
        mid = lo + (fraction_of_bracket > 5.0 ? 0.1 : 0.5 / fraction_of_bracket) * (hi_ - lo);
      }
      if (std::abs(hi_ - mid) < 0.5 * tolerance) {
        const double fraction_of_bracket = std::abs(hi_ - lo) / tolerance;
        mid = hi_ - (fraction_of_bracket > 5.0 ? 0.1 : 0.5 / fraction_of_bracket) * (hi_ - lo);
      }
      if (!(mid > lo && mid < hi_)) return;  // the bracket is at round-off
      const auto& g = evaluate(mid, true);
      side_before = side;
      if (hi_ == mid) {
        // A strict change moves hi and goes on; a bare zero is the root.
        bool strict = false;
        for (std::size_t i = 0; i < n; ++i)
          if (g[i] != 0.0 && fires(i, g[i]) != 0) strict = true;
        if (!strict) return;
        side = 1;
        imax = choose();
      } else {
        lo = mid;
        g_lo_ = g;
        side = 2;
      }
    }
  }

  double hi() const { return hi_; }
  const std::vector<double>& g_hi() const { return g_hi_; }

 private:
  const IndicatorInterpolant& f_;
  const StepEnds& ends_;
  std::span<const int> directions_;
  const KeepLastEvaluation& keep_;
  EventSearch& out_;
  std::span<const double> g0_;
  std::vector<double> g_lo_, g_hi_, work_;
  double hi_;
};

}  // namespace

EventSearch locate_event(const IndicatorInterpolant& indicators_at, const StepEnds& ends,
                         const EventLocationOptions& options, const KeepLastEvaluation& keep) {
  EventSearch out;
  Search search(indicators_at, ends, options.root_directions, keep, out);
  if (options.double_crossings != DoubleCrossingCheck::off && !ends.g0.empty()) {
    try {
      search.check_pairs(options.double_crossings);
    } catch (const Failed& f) {
      if (f.code < 0) {
        out.code = f.code;
        out.failed_in_check = true;
        return out;
      }
      // The check is an addition to the step, which succeeded: a
      // recoverable failure off the solution skips it for this step (a
      // bracket end it found before stands: that evaluation succeeded).
      out.check_skipped_code = f.code;
      out.slope1.clear();
    }
  }
  if (!search.bracketed()) return out;
  try {
    if (options.refinement == RootRefinement::bisection) search.bisect(options.time_tolerance);
    else search.illinois(options.time_tolerance);
  } catch (const Failed& f) {
    out.code = f.code;
    return out;
  }
  out.found = true;
  out.t = search.hi();
  out.g = search.g_hi();
  out.directions = search.directions_fired(out.g);
  return out;
}

const char* failure_context(StepSearchFailure failure) {
  switch (failure) {
    case StepSearchFailure::checking: return "while checking for a double crossing";
    case StepSearchFailure::locating: return "while locating an event";
    case StepSearchFailure::at_end: break;
  }
  return "";
}

}  // namespace smasim::solver
