#pragma once
/// One row of a run's event log (MODEL.md §1.7: time, indicator, process
/// before and after, ξ before and after, new memory), and what a
/// re-evaluation of the discrete state returns to the driver.
///
/// The log itself is the driver's (solver/hybrid_driver.h, the result's
/// `events`): the DAEs (ActuatorDae, MaterialPointDae) return the row of a
/// change in their DiscreteUpdate and keep none. The driver appends it,
/// except when it undoes the previous row at the same instant (`undoes`):
/// then it removes that row instead.

#include <cmath>
#include <optional>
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

  /// Whether this change takes `previous` back (p → q, then q → p with ξ
  /// unchanged); the driver asks it of the previous row at the same
  /// instant only. A process that lasts no time is no process, and whether
  /// it is logged would depend on the last bit of the integrated state: an
  /// indicator that reaches exactly 0 at an input breakpoint is a root by
  /// SUNDIALS' rule (reaching 0 counts) and the breakpoint's re-evaluation,
  /// with the next segment's direction, undoes what the root did — or, one
  /// ulp short, no root is reported and nothing is logged
  /// (data/scenarios/adversarial/grazing_touch, hold_at_band_edge).
  bool undoes(const ProcessChange& previous) const {
    return previous.to == from && to == previous.from &&
           std::abs(xi_after - previous.xi_before) <= 1e-12;
  }
};

/// The driver's rule (solver/hybrid_driver.h) for a log kept without the
/// driver (models/isobaric_path.h, the material point's fast path): appends
/// `change`, except when it undoes the last row at the same instant, which
/// it then removes; returns whether it did.
inline bool log_process_change(std::vector<ProcessChange>& log, ProcessChange change) {
  if (!log.empty() && log.back().t == change.t && change.undoes(log.back())) {
    log.pop_back();
    return true;
  }
  log.push_back(std::move(change));
  return false;
}

/// What a re-evaluation of the discrete state did (solver/hybrid_system.h).
struct DiscreteUpdate {
  bool discrete_changed = false;  ///< process or memory changed: the solver must re-initialise
  bool mode_changed = false;      ///< the process changed: `event` holds its row
  /// The row of the event log for a process change; the driver logs it.
  std::optional<ProcessChange> event;
  /// Non-empty: the re-evaluation could not restore a consistent state
  /// (an algebraic solve failed) and says why; the run must stop.
  std::string failure;
};

/// A re-evaluation as a const function of a discrete state (ActuatorDae,
/// MaterialPointDae: start, begin_segment, handle_event): what it did and
/// the discrete state after it (on a failure, the kinetics state before).
template <class State>
struct DiscreteTransition {
  DiscreteUpdate update;
  State state;
};

/// The update of a re-evaluation at t from `before` to `after`, with the
/// row of its process change (if any): ξ before and after the change, and
/// the new memory.
inline DiscreteUpdate note_reevaluation(double t, std::string cause, const KineticsState& before,
                                        const KineticsState& after, double xi_before,
                                        double xi_after, double memory_after) {
  DiscreteUpdate u;
  u.mode_changed = after.process != before.process;
  u.discrete_changed = after != before;
  if (u.mode_changed)
    u.event = ProcessChange{t, std::move(cause), before.process, after.process, xi_before, xi_after,
                            memory_after};
  return u;
}

}  // namespace smasim::models
