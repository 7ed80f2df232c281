#pragma once
/// SUNDIALS CVODE on the reduced ODE x' = f(t, x) of a HybridOde
/// (hybrid_system.h): x = the components of y whose differential id is 1,
/// and at every evaluation the full (y, y') comes from
/// `DaeView::complete_state`. Variable-order BDF (orders 1…max_order) with
/// Newton iteration (CVODE's default SUNNonlinSol_Newton) and the dense
/// direct linear solver SUNLinSol_Dense; the Jacobian df/dx is CVODE's
/// difference-quotient approximation (DaeView offers the DAE's Jacobian,
/// not the reduced one), so each Jacobian costs m extra right-hand sides.
///
/// Events: CVODE steps in one-step mode, and after every internal step the
/// part of it not yet searched, [t_lo, min(t_n, t_out)], is searched by
/// `locate_event` (event_location.h) on CVODE's interpolant (CVodeGetDky,
/// x completed to (y, y')), exactly as ida_integrator.h describes for IDA:
/// CVODE's own schedule, bracket (100 u (|t_n| + |h_last|)) and modified
/// secant, so the events CVODE's root finder found are found at the same
/// times, plus the double-crossing check (one completion and indicator
/// evaluation per step for the end slope). An event is reported at the far
/// end of its final bracket. A non-finite indicator is a failure
/// (CV_RTFUNC_FAIL), never a loop. The stop time is set on every call
/// (CVodeSetStopTime), so CVODE never steps past t_stop. Counters are accumulated across re-initialisations
/// (CVodeReInit resets CVODE's own); right-hand-side and indicator
/// evaluations are counted as complete_state and indicator calls, which
/// include the difference-quotient Jacobian's, the root finder's and the
/// one completion per returned state.

#include <memory>
#include <span>
#include <vector>

#include "solver/hidden_crossing.h"
#include "solver/hybrid_system.h"
#include "solver/integrator_statistics.h"
#include "solver/setup_error.h"
#include "solver/step_result.h"

namespace smasim::solver {

struct CvodeOptions {
  double relative_tolerance = 1e-8;
  /// One value for all, or one per component of y (size() values, of which
  /// the differential components' are used), or one per component of x.
  std::vector<double> absolute_tolerances = {1e-10};
  long max_steps_per_call = 50000;  ///< CVODE's mxstep between two outputs
  double max_step = 0.0;            ///< 0: no limit [s]
  int max_order = 5;                ///< BDF order limit, 1…5
  /// A pair of sign changes of one indicator inside one step (hidden_crossing.h).
  DoubleCrossingCheck double_crossings = DoubleCrossingCheck::locate;
};

class CvodeIntegrator {
 public:
  /// Throws SolverSetupError on bad options or a failed SUNDIALS set-up call.
  CvodeIntegrator(const DaeView& system, const CvodeOptions& options);
  ~CvodeIntegrator();
  CvodeIntegrator(const CvodeIntegrator&) = delete;
  CvodeIntegrator& operator=(const CvodeIntegrator&) = delete;

  static constexpr const char* name() { return "cvode"; }

  /// Starts (or restarts, after a discrete change) at t from a consistent
  /// (y, y'): only y's differential components reach CVODE. The first call
  /// initialises CVODE, later ones re-initialise it (CVodeReInit).
  void reinitialize(double t, std::span<const double> y, std::span<const double> yp);
  /// Integrates towards t_out without passing t_stop (≥ t_out), stopping
  /// early at the first root. Failures come back as StepResult with
  /// "CVODE failed at t = … s with CV_… (module/function: message)".
  StepResult advance(double t_out, double t_stop);
  /// The full, completed state at t().
  std::span<const double> y() const;
  std::span<const double> yp() const;
  double t() const { return t_; }

  /// Totals over all segments so far, including the current one.
  IntegratorStatistics statistics() const;

  struct Impl;

 private:
  bool search_events(double t_hi, StepResult& result);
  std::unique_ptr<Impl> impl_;
  double t_ = 0.0;
};

}  // namespace smasim::solver
