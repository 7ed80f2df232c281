#pragma once
/// One row of a run's event log (MODEL.md §1.7: time, indicator, process
/// before and after, ξ before and after, new memory).

#include <cmath>
#include <string>
#include <vector>

#include "models/kinetics.h"

namespace smasim::models {

struct ProcessChange {
  double t;
  std::string cause;  ///< the indicator(s) that fired, "start", or "breakpoint" (every segment start: input breakpoints and control samples)
  TransformationProcess from;
  TransformationProcess to;
  double xi_before;
  double xi_after;
  double memory_after;  ///< ξ_M (MA), ξ_A (AM) or ξ_hold (none) after the change
};

/// Appends `change` to a run's event log, except when it undoes the last
/// entry at the same instant with ξ unchanged (p → q, then q → p at the
/// same t): then it removes that entry and returns true. A process that
/// lasts no time is no process, and whether it is logged would depend on
/// the last bit of the integrated state: an indicator that reaches exactly
/// 0 at an input breakpoint is a root by SUNDIALS' rule (reaching 0
/// counts) and the breakpoint's re-evaluation, with the next segment's
/// direction, undoes what the root did — or, one ulp short, no root is
/// reported and nothing is logged (data/scenarios/adversarial/grazing_touch,
/// hold_at_band_edge).
inline bool log_process_change(std::vector<ProcessChange>& log, ProcessChange change) {
  if (!log.empty()) {
    const ProcessChange& last = log.back();
    if (last.t == change.t && last.to == change.from && change.to == last.from &&
        std::abs(change.xi_after - last.xi_before) <= 1e-12) {
      log.pop_back();
      return true;
    }
  }
  log.push_back(std::move(change));
  return false;
}

/// What a re-evaluation of the discrete state did.
struct DiscreteUpdate {
  bool discrete_changed = false;  ///< process or memory changed: the solver must re-initialise
  bool process_changed = false;   ///< the process changed (see log_process_change)
  /// The change undid the previous one at the same instant with ξ
  /// unchanged, and the log now holds neither (log_process_change).
  bool undid_previous_change = false;
  /// Non-empty: the re-evaluation could not restore a consistent state
  /// (an algebraic solve failed) and says why; the run must stop.
  std::string failure;
};

/// The update a re-evaluation at t from `before` to `after` made, with the
/// process change (if any) logged by log_process_change. ξ before and after
/// the change, and the new memory, go into the log row.
inline DiscreteUpdate note_reevaluation(std::vector<ProcessChange>& log, double t, std::string cause,
                                        const KineticsState& before, const KineticsState& after,
                                        double xi_before, double xi_after, double memory_after) {
  DiscreteUpdate u;
  u.process_changed = after.process != before.process;
  u.discrete_changed = after != before;
  if (u.process_changed)
    u.undid_previous_change = log_process_change(
        log, {t, std::move(cause), before.process, after.process, xi_before, xi_after, memory_after});
  return u;
}

}  // namespace smasim::models
