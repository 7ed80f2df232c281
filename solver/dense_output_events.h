#pragma once
/// The event search of the integrators that step the reduced ODE with a
/// dense output (dopri5: odeint_integrators.cpp; rosenbrock4:
/// rosenbrock4_integrator.cpp), and the indicator slopes along the flow that
/// its double-crossing check uses (rk4's check too). One place, so that the
/// two dense-output integrators locate events alike: `locate_event`
/// (event_location.h) with Illinois refinement to 4 ulp of t.

#include <span>
#include <string>
#include <vector>

#include "solver/event_location.h"
#include "solver/hidden_crossing.h"
#include "solver/reduced_ode.h"

namespace smasim::solver {

/// Scratch space for the slopes' evaluations off the accepted points.
struct SlopeProbe {
  std::vector<double> x, y, yp, g;
  explicit SlopeProbe(const ReducedOde& ode);
};

/// dg/dt at a completed point (t, y, y', g) of the solution, by one
/// difference quotient along the flow, g(t + δ, x + δ x'), with δ pointing
/// into the step (`into_step` = +span at its start, −span at its end) so
/// that nothing is evaluated outside it: |δ| = √ε max(1, |t|), at most a
/// quarter of the step. Returns the first non-zero evaluation code.
int indicator_slopes(ReducedOde& ode, double t, std::span<const double> y, std::span<const double> yp,
                     std::span<const double> g, double into_step, SlopeProbe& probe,
                     std::vector<double>& slopes);

/// The double-crossing check's slopes at the ends of the current step; the
/// start's is the previous step's end, computed afresh after a restart.
struct FlowSlopes {
  std::vector<double> start, end;         ///< dg/dt at the step's start and end [1/s]
  bool start_valid = false;               ///< false after a restart: the input (and g') may jump there
  std::vector<double> y_start, yp_start;  ///< the completed state at the start, for its quotient
  SlopeProbe probe;
  explicit FlowSlopes(const ReducedOde& ode);
  /// Before a step from the completed (y, y'): keeps it while the start's
  /// slope is still to be computed.
  void step_from(std::span<const double> y, std::span<const double> yp);
};

/// One accepted step [t_a, t_b] of a dense-output integrator, as the search sees it.
struct DenseStep {
  const char* integrator = "";  ///< for the warnings
  DoubleCrossingCheck check = DoubleCrossingCheck::locate;
  double t_a = 0.0, t_b = 0.0;
  std::span<const double> g_ref;           ///< indicators at t_a
  std::span<const double> y_end, yp_end, g_end;  ///< the completed state and indicators at t_b
  IndicatorInterpolant indicators_at;      ///< on the dense output, t in [t_a, t_b]
  KeepLastEvaluation keep;                 ///< see locate_event
};

/// `locate_event` on the step, Illinois to 4 ulp of t, with the check's
/// slopes along the flow at both ends (updating `slopes` for the next
/// step) unless the check is off. A recoverable failure of a slope
/// evaluation skips the check for this step; a fatal one ends the search
/// with its code (`failed_in_check`). Warnings (a pair seen with `warn`, a
/// check skipped) go to `warnings`; every pair seen is in `hidden_pairs`.
EventSearch search_dense_step(ReducedOde& ode, const DenseStep& step, FlowSlopes& slopes,
                              std::vector<std::string>& warnings);

}  // namespace smasim::solver
