#pragma once
/// Event location over one step's interpolant, shared by every integrator
/// (STYLE.md §13; Boost.Odeint's find_crossing, DiffEqBase's event
/// detection, SUNDIALS' IDARootfind/cvRootfind): the integrator has taken a
/// step [t0, t1] and offers the indicators anywhere on it through
/// its dense output; `locate_event` finds the earliest sign change of any
/// indicator inside it, without re-integrating (except where the
/// interpolant *is* a re-integration, as for the paper's rk4).
///
///   detect:  ordinary: indicator i with crossing(g0_i, g1_i) ≠ 0 (SUNDIALS'
///            rule: g0_i ≠ 0 and g1_i at 0 or past it; g0_i = 0: inactive);
///            hidden pairs (hidden_crossing.h), unless `off`: i with both
///            ends on one side, moving towards 0 at t0 and away at t1
///            (slopes given, or one difference quotient on the interpolant
///            into the step at each end), searched for its closest approach
///            to 0 (Brent); if it reached 0 there, `locate` makes that point
///            a bracket end, `warn` only reports the pair.
///   bracket: (lo, hi] = (t0, the earliest point at which an evaluation
///            found any indicator changed, t1 if only g1 did]
///   refine:  bisection (the paper's: midpoints until hi − lo ≤ tolerance),
///            or Illinois (SUNDIALS' modified secant on the indicator whose
///            secant root is earliest, Hiebert & Shampine, kept ½ tolerance
///            from the ends); every evaluation with an indicator changed
///            moves hi, every other one lo.
///   result:  hi, the far end of the final bracket, where the fired
///            indicators have already changed sign (as IDA and CVODE
///            report), and their directions crossings(g0, g(hi)).
///
/// The located point is always one the interpolant was evaluated at (or
/// t1): `keep` tells the integrator which, so that it can keep the full
/// state there instead of recomputing it.
///
/// Pure: no state, no library; every number comes from the interpolant.
/// Limitations: an extremum pair (a maximum and a minimum inside one
/// step, g' of one sign at both ends) is not suspected (hidden_crossing.h);
/// two sign changes of one indicator are resolved only if its slopes at
/// the ends give them away.

#include <cstddef>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "solver/hidden_crossing.h"

namespace smasim::solver {

/// The indicators at t (t0 ≤ t ≤ t1) on the integrator's interpolant: fills
/// g (one value per indicator) and returns 0, or the evaluation's code (> 0
/// recoverable, < 0 fatal). The variable is the caller's: the time, or the
/// offset from the step's start (t0 = 0) when the interpolant is a step of
/// variable size, so that bisection midpoints are the step sizes'.
using IndicatorInterpolant = std::function<int(double t, std::span<double> g)>;

/// SUNDIALS' sign-change rule: +1 rising, −1 falling, 0 none. An indicator
/// exactly 0 at the start is inactive; reaching exactly 0 counts.
int crossing(double g0, double g1);
/// Whether any indicator changed sign between g0 and g1 (same rule).
bool any_crossing(std::span<const double> g0, std::span<const double> g1);
/// crossing(g0_i, g1_i) for every i.
std::vector<int> crossings(std::span<const double> g0, std::span<const double> g1);

enum class RootRefinement {
  bisection,  ///< halve the bracket: the paper's prediction–correction (rk4)
  illinois,   ///< SUNDIALS' modified secant (Illinois weighting), superlinear
};

struct EventLocationOptions {
  RootRefinement refinement = RootRefinement::illinois;
  /// Width of the final bracket (lo, hi] [s]; > 0.
  double time_tolerance = 1e-10;
  DoubleCrossingCheck double_crossings = DoubleCrossingCheck::locate;
  /// Per indicator: +1 fires only rising, −1 only falling, 0 both
  /// (IDASetRootDirection's convention); empty: all both. A crossing in the
  /// other direction is passed over. A hidden pair is looked for only when
  /// its first crossing may fire (its return is not located).
  std::span<const int> root_directions;
};

/// What the integrator knows at the step's ends.
struct StepEnds {
  double t0 = 0.0, t1 = 0.0;      ///< the step (t1 > t0), in the interpolant's variable [s]
  std::span<const double> g0, g1; ///< indicators at t0 and t1
  /// dg/dt at t0 and t1 for the double-crossing check [1/s]; empty: one
  /// difference quotient on the interpolant into the step at each end
  /// (√ε·max(1, |t|) from it, at most a quarter of the step).
  std::span<const double> slope0, slope1;
};

/// A pair of sign changes of one indicator inside the step, seen by the check.
struct HiddenPair {
  std::size_t indicator = 0;
  ClosestApproach approach;  ///< crossed: where it reached 0 or beyond (offset from t0)
};

struct EventSearch {
  bool found = false;            ///< an indicator fired in (t0, t1]
  double t = 0.0;                ///< where: the far end of the final bracket [s]
  std::vector<double> g;         ///< the indicators there
  std::vector<int> directions;   ///< per indicator: +1 rising, −1 falling, 0 not fired
  /// Pairs the check found (located with `locate`, only reported with
  /// `warn`); their approach offsets are from t0.
  std::vector<HiddenPair> hidden_pairs;
  /// dg/dt at t1 as used by the check (given or estimated), for the next
  /// step's slope0; empty when the check did not run.
  std::vector<double> slope1;
  /// Non-zero: an evaluation failed with this code and ended the search
  /// without a result (`found` false); `failed_in_check` says where.
  int code = 0;
  bool failed_in_check = false;
  /// > 0: a recoverable failure inside the check skipped it for this step
  /// (its code); the ordinary crossings were still located.
  int check_skipped_code = 0;
  int evaluations = 0;           ///< interpolant calls
};

/// Called right after the evaluation that became the bracket's far end
/// (hi); the last call marks the located point (no call: it is t1). An
/// integrator that needs the state at the event keeps that evaluation's.
using KeepLastEvaluation = std::function<void()>;

/// The earliest sign change of any indicator on one step (see above).
/// Preconditions: ends.t1 > ends.t0, g0 and g1 of equal size, slopes empty or
/// of that size, options.time_tolerance > 0.
EventSearch locate_event(const IndicatorInterpolant& indicators_at, const StepEnds& ends,
                         const EventLocationOptions& options, const KeepLastEvaluation& keep = {});

/// The event search of the SUNDIALS integrators (IDA, CVODE, ARKODE), one
/// step after another on the integrator's interpolant: what is carried from
/// one step's search to the next, as IDARootfind's tlo/glo.
struct StepSearchCursor {
  double t_lo = 0.0;               ///< events are searched up to here
  std::vector<double> g_lo, g_hi;  ///< indicators at t_lo and at the last search's end
  std::vector<double> slope_lo;    ///< dg/dt at t_lo, when slope_lo_valid
  bool slope_lo_valid = false;
  explicit StepSearchCursor(std::size_t indicator_count) : g_lo(indicator_count, 0.0), g_hi(indicator_count, 0.0) {}
  /// A (re)start at t (the caller evaluates g_lo there): no slope known,
  /// since the input and with it g' may jump at a start.
  void restart(double t) {
    t_lo = t;
    slope_lo_valid = false;
  }
};

/// How one integrator's interpolant is searched.
struct InterpolantSearch {
  const char* integrator = "";  ///< for the warnings
  /// The bracket width (the integrator's round-off scale, 100 u (|t_n| + |h|)).
  double time_tolerance = 0.0;
  DoubleCrossingCheck double_crossings = DoubleCrossingCheck::locate;
  std::span<const int> root_directions;  ///< the indicators' declared directions (hybrid_system.h)
  /// The indicators on the interpolant at t, on the state completed the
  /// way the integrator's returns are (the algebraic components and y'
  /// from the differential ones), kept in the integrator's work vectors.
  IndicatorInterpolant indicators_at;
  KeepLastEvaluation keep;  ///< copies the work vectors' state: the located point (locate_event)
  std::function<std::string(std::size_t)> indicator_name;
  std::function<std::string()> problem;  ///< why the last evaluation failed
};

enum class StepSearchOutcome { no_event, event, failed };
/// Where a failed search failed.
enum class StepSearchFailure { at_end, locating, checking };
/// The failure's place in words, for the integrators' messages: "while
/// locating an event", "while checking for a double crossing", or "" at the
/// search's end.
const char* failure_context(StepSearchFailure failure);

struct StepSearchResult {
  StepSearchOutcome outcome = StepSearchOutcome::no_event;
  double t = 0.0;               ///< event: where (the far end of the final bracket)
  std::vector<int> directions;  ///< event: per indicator +1, −1 or 0
  /// event: `keep` was called (else the event is at t_hi: the state there
  /// is the integrator's to evaluate).
  bool kept = false;
  int code = 0;                 ///< failed: the evaluation's code
  StepSearchFailure failure = StepSearchFailure::at_end;
  long hidden_pairs = 0;        ///< pairs the double-crossing check saw (located or warned)
};

/// Searches [cursor.t_lo, t_hi] of the integrator's last step for the
/// earliest event (locate_event, Illinois to the given tolerance, the
/// declared directions, the double-crossing check with the slopes carried
/// from the previous step's end) and moves the cursor on: to t_hi when
/// nothing fired, to the event (with the indicators there, the fired ones
/// already past 0, as IDARootfind's glo = ghi) when one did. Warnings (a
/// pair seen with `warn`, a check skipped) are appended to `warnings`.
/// Without indicators the cursor moves to t_hi and nothing is evaluated.
StepSearchResult search_step(StepSearchCursor& cursor, double t_hi, const InterpolantSearch& how,
                             std::vector<std::string>& warnings);

/// "<integrator>: indicator <name> changed sign and back inside the step
/// [t_a, t_b] s (<g> at t = … s): a pair of events was not located
/// (double_crossings = warn)".
std::string hidden_pair_warning(const char* integrator, const std::string& indicator, double t_a,
                                double t_b, const ClosestApproach& approach);
/// "<integrator>: double-crossing check skipped for the step [t_a, t_b] s: <problem>".
std::string check_skipped_warning(const char* integrator, double t_a, double t_b,
                                  const std::string& problem);

}  // namespace smasim::solver
