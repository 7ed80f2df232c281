#pragma once
/// SUNDIALS IDA (variable-order BDF for F(t, y, y') = 0) with a dense direct
/// linear solver; events located on IDA's interpolant.
///
/// Events: IDA returns after every internal step (one-step mode for the
/// first step of a segment, normal mode with t_out just past t_n after
/// that, so that IDA's step size is not yet cut towards t_stop), and the
/// part of it not yet searched, [t_lo, min(t_n, t_out)], is searched by
/// `locate_event` (event_location.h) on IDA's interpolating polynomial
/// (IDAGetSolution, what IDASolve itself returns at t_out and feeds its
/// own root finder): the indicators' sign changes, refined by SUNDIALS'
/// own modified secant (Illinois) to SUNDIALS' bracket 100 u (|t_n| + |h|),
/// and, unless double_crossings is `off`, an indicator that changes sign
/// and back inside the step (hidden_crossing.h; slopes by difference
/// quotients on the interpolant: one indicator evaluation per step, the
/// start's reused from the previous step's end). The search intervals,
/// the bracket and the iteration are IDARootfind's, so the events IDA's
/// root finder found are found at the same times; IDA's own root finding
/// is not used (it cannot see a pair inside one step). The indicators'
/// declared directions (hybrid_system.h, DeclaresIndicatorDirections) are
/// passed to the search, as IDASetRootDirection would be: a crossing the
/// other way is passed over without a stop.
///
/// When the system offers its reduced ODE (HybridOde), the indicators are
/// evaluated on the completed interpolant: the differential components
/// from IDA's polynomial, the algebraic ones and y' by complete_state, as
/// CVODE and ARKODE see them. Between mesh points IDA's polynomial meets
/// the algebraic equations only to its interpolation error (about rtol),
/// and the state at a located event is the driver's x⁻, recorded and
/// re-evaluated: on the completed interpolant a continuous mode change
/// shows no jump in the algebraic components between the x⁻ and x⁺ rows
/// (MODEL.md §1.5), and the located state itself shows the crossing (had
/// the event state been completed only after the search, a fired
/// indicator could fall back to its old side by the completion's shift and
/// fire once more after the restart). Mesh-point returns and outputs stay
/// IDA's own.
///
/// The Jacobian is the system's analytic one when it provides it, IDA's
/// difference quotients otherwise. Counters are accumulated across
/// re-initialisations (IDAReInit resets IDA's own).
///
/// Segment starts (`resume`, the driver's call at control samples where
/// the discrete state did not change, hybrid_driver.h):
/// a restart costs IDA its history (order 1 again, IDA's tiny first step
/// 0.001 (t_out − t), ~10 step doublings to reach the segment's scale, a
/// Jacobian at every one of them), and a sampled loop has one at every
/// sample: 21 steps per 0.05 s sample on the closed-loop step. Across such
/// a start only the input moved: y is continuous and y' jumps (the held
/// voltage changes T'). So `resume` keeps IDA's history and repairs it:
/// the backward-difference history (IDA's phi) is shifted to the new
/// branch to third order: the correction polynomial Δy + Δy' s + Δy'' s²/2
/// + Δy''' s³/6 (s = t − t_n) is added to phi through its divided
/// differences over IDA's nodes (see resume(); Δy'' and Δy''' from central
/// differences of the system's reduced ODE along the new y',
/// DaeView::complete_state, at ±h/10 of IDA's last step h, when it has
/// one, else first order only; the old branch's from IDA's interpolant),
/// so that the next step's predictor already follows the new branch. What
/// is left of the kink (Δy'''' and the higher Taylor terms of the new
/// branch minus the old) is seen
/// by IDA's error test as local error, and controlled like any. A state
/// that jumped by more than the error weights (‖Δy‖ > 1 WRMS), an
/// indicator exactly at 0, or no step yet, restart instead; so does an
/// advance that fails right after a resume (and is then tried again). IDA's memory
/// layout is SUNDIALS' ida_impl.h, which Debian installs with
/// libsundials-dev (6.4.1); that layout is private to SUNDIALS, so the
/// repair is compiled for 6.4 only and any other version restarts at
/// every segment start, as before the repair (correct, slower).

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "solver/hidden_crossing.h"
#include "solver/hybrid_system.h"
#include "solver/integrator_statistics.h"
#include "solver/setup_error.h"
#include "solver/step_result.h"

namespace smasim::solver {

struct IdaOptions {
  double relative_tolerance = 1e-8;
  /// One absolute tolerance per component, or a single value for all.
  std::vector<double> absolute_tolerances = {1e-10};
  long max_steps_per_call = 50000;  ///< IDA's mxstep between two outputs
  double max_step = 0.0;            ///< 0: no limit [s]
  int max_order = 5;
  /// A pair of sign changes of one indicator inside one step (hidden_crossing.h).
  DoubleCrossingCheck double_crossings = DoubleCrossingCheck::locate;
};

class IdaIntegrator {
 public:
  IdaIntegrator(const DaeView& system, const IdaOptions& options);
  ~IdaIntegrator();
  IdaIntegrator(const IdaIntegrator&) = delete;
  IdaIntegrator& operator=(const IdaIntegrator&) = delete;

  static constexpr const char* name() { return "ida"; }

  /// Starts (or restarts, after a discrete change) at t from a consistent
  /// (y, y'). The first call initialises IDA, later ones re-initialise it.
  void reinitialize(double t, std::span<const double> y, std::span<const double> yp);
  /// At a segment start where the system's discrete state did not change
  /// (only its input may have): steps on or restarts warm (see above).
  void resume(double t, std::span<const double> y, std::span<const double> yp);
  /// Integrates towards t_out without passing t_stop (≥ t_out), stopping
  /// early at the first located event (reported at the far end of its
  /// final bracket, where the fired indicators have changed sign).
  StepResult advance(double t_out, double t_stop);
  /// The state at the time of the last return.
  std::span<const double> y() const;
  std::span<const double> yp() const;
  double t() const { return t_; }
  /// Where IDA's steps have reached (its t_n, ≥ t() between returns
  /// inside a step; t() before the first step of a segment). advance to
  /// just past it takes exactly one step (bench/, ida/step).
  double t_reached() const;

  /// Totals over all segments so far, including the current one.
  IntegratorStatistics statistics() const;

  struct Impl;

 private:
  void accumulate_segment();
  void start(double t, std::span<const double> y, std::span<const double> yp);
  StepResult advance_once(double t_out, double t_stop);
  bool search_events(double t_hi, StepResult& result);
  std::unique_ptr<Impl> impl_;
  double t_ = 0.0;
};

}  // namespace smasim::solver
