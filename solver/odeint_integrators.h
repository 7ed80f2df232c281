#pragma once
/// Boost.Odeint integrators of the reduced ODE (hybrid_system.h, HybridOde):
/// `rk4`, the paper's fixed-step classical Runge–Kutta with events located
/// by bisection on the step size, and `dopri5`, adaptive Dormand–Prince 5(4)
/// with events located on its dense output. Both satisfy the `Integrator`
/// concept of hybrid_driver.h exactly as IdaIntegrator does, and both
/// integrate x = the components of y whose differential id is 1; at every
/// evaluation the full (y, y') comes from `DaeView::complete_state`, and the
/// indicators are evaluated on that completed (y, y').
///
/// Indicator sign changes follow SUNDIALS' rule, so that every integrator
/// reports the same events: indicator i fires over a step when g_i at the
/// step start is non-zero and at the step end is 0 or of the other sign
/// (an indicator exactly 0 at the step start is inactive for that step).
/// The reported time is the far end of the final bracket, where the
/// indicator has already changed sign (as IDA and CVODE do), so the event
/// handler never sees an indicator on the old side.
///
/// `rosenbrock4` (Odeint's stiff Rosenbrock method) is left out: it needs
/// `boost::numeric::ublas` vector and matrix types (not Eigen, not the
/// vector_space_algebra the others share) and an analytic Jacobian of the
/// reduced right-hand side, df/dx and df/dt, which `DaeView` does not
/// offer (its `jacobian` is the DAE's dF/dy + cj dF/dy'); difference
/// quotients through the algebraic solve would work but would make it a
/// second, weaker copy of CVODE's BDF with a difference-quotient Jacobian.
/// Odeint's dense `rosenbrock4_dense_output` would also need its own
/// restart logic. CVODE covers the stiff case.

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "solver/hidden_crossing.h"
#include "solver/hybrid_system.h"
#include "solver/ida_integrator.h"  // SolverSetupError
#include "solver/integrator_statistics.h"
#include "solver/reduced_ode.h"
#include "solver/step_result.h"

namespace smasim::solver {

// ---------------------------------------------------------------------------

struct Rk4Options {
  double step = 0.05;                   ///< the fixed step h (the paper's 0.05 s) [s]
  double event_time_tolerance = 1e-10;  ///< width of the final bisection bracket [s]
  /// A pair of sign changes inside one step (hidden_crossing.h): `warn`
  /// (the default) keeps the paper's method, which misses the pair, and
  /// says so; `locate` finds the first of the two; `off` does not look
  /// (the paper's method at the paper's cost).
  DoubleCrossingCheck double_crossings = DoubleCrossingCheck::warn;
};

/// Boost.Odeint `runge_kutta4` (vector_space_algebra on Eigen::VectorXd) at
/// a fixed step h with the paper's prediction–correction for events:
///
///   from (t_k, x_k):  s ← h, or less to land exactly on t_out (≤ t_stop)
///     x̃ ← RK4 step of size s;  g̃ ← indicators at (t_k + s, x̃)
///     event search (event_location.h, `locate_event`, bisection) on the
///     interpolant "one RK4 step of size u from (t_k, x_k)", u ∈ (0, s]:
///     no sign change in g:  accept, t_{k+1} = t_k + s
///     else: bisect u over (lo, hi] = (0, s], re-integrating ONE RK4 step
///           of size u_mid from (t_k, x_k) and testing the indicators at
///           its end, until hi − lo ≤ event_time_tolerance; accept the step
///           of size hi and return a root at t_k + hi, with the direction
///           of every indicator that changed sign over it.
///
/// The root is thus located on the RK4 solution of one step of variable
/// size (a polynomial in s), not on the exact trajectory: the event-time
/// error is the RK4 error at the root plus the tolerance. The fixed grid
/// restarts at every root and every t_out. The paper's method sees only
/// the step ends, so an indicator that changes sign twice inside one step
/// (a boundary touched and left within h) goes unnoticed. Unless
/// double_crossings is `off`, every step is also checked for a hidden pair
/// (hidden_crossing.h), whether another indicator changed sign over it or
/// not: the indicators' slopes at both ends (one difference quotient along
/// x' into the step per step end: one completion per step, +28 % on the
/// major loop), and for an indicator that moves towards 0 at the start and
/// away at the end, its closest approach to 0 on the RK4 step polynomial
/// (Brent; each trial re-integrates one step from t_k). If it crossed
/// there, `locate` bisects (0, that offset] as above (the state kept from
/// the trial that crossed), `warn` (the default: the paper's trajectory)
/// adds a warning to the result. A recoverable failure
/// inside the check skips it for that step, with a warning. With several
/// indicators crossing inside one step the bisection finds the earliest.
/// k1 of each step is the y' completed at its start (no extra evaluation).
///
/// Statistics: steps are accepted steps (shortened ones included);
/// rejected steps, Jacobians and nonlinear iterations are 0 (none exist);
/// the bisection's trial steps appear in the right-hand-side evaluations
/// (3 per trial plus one completion at its end).
class Rk4Integrator {
 public:
  Rk4Integrator(const DaeView& system, const Rk4Options& options);
  ~Rk4Integrator();
  Rk4Integrator(const Rk4Integrator&) = delete;
  Rk4Integrator& operator=(const Rk4Integrator&) = delete;

  static constexpr const char* name() { return "rk4"; }

  /// Starts (or restarts, after a discrete change) at t from a consistent
  /// (y, y'); later calls count as re-initialisations.
  void reinitialize(double t, std::span<const double> y, std::span<const double> yp);
  /// Integrates towards t_out (≤ t_stop; nothing is evaluated past t_out),
  /// stopping early at the first located root.
  StepResult advance(double t_out, double t_stop);
  /// The full, completed state at t().
  std::span<const double> y() const;
  std::span<const double> yp() const;
  double t() const;
  IntegratorStatistics statistics() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

// ---------------------------------------------------------------------------

struct Dopri5Options {
  double relative_tolerance = 1e-8;
  double absolute_tolerance = 1e-10;  ///< one value for all components of x
  double initial_step = 1e-4;         ///< the very first step (and the fallback after a restart) [s]
  long max_steps_per_call = 50000;    ///< accepted steps within one `advance`
  /// A pair of sign changes inside one step (hidden_crossing.h).
  DoubleCrossingCheck double_crossings = DoubleCrossingCheck::locate;
};

/// Boost.Odeint `runge_kutta_dopri5` (vector_space_algebra on
/// Eigen::VectorXd) through `make_dense_output(atol, rtol, stepper)`:
///
///   pending root r ≤ t_out → return r (restart there, below);
///   t_out inside the last step [t_a, t_b] → x(t_out) by calc_state; return
///   else: limit the step to end at t_stop (re-initialising the dense
///         stepper with dt = t_stop − t_b, stretched by ≤ 1 % to avoid a
///         sliver); do_step → [t_a, t_b];  g ← indicators at t_b
///         event search (dense_output_events.h, `locate_event`) on the dense
///         output, g(complete(calc_state(t))), no re-integration: the
///         earliest sign change of any indicator, refined by the Illinois
///         modified secant to a bracket of 4 ulp in t; unless
///         double_crossings is `off`, the double-crossing check with the
///         slopes along the flow at both ends (one difference quotient
///         along x' into the step at each end, the start's kept from the
///         previous step): `locate` finds the first of a hidden pair,
///         `warn` only adds a warning to the result. A located event is
///         the pending root.
///   restart at a root r: initialize(x(r), r, dt) so the next step starts
///   there; the indicators at r (already crossed) are the new reference.
///   After a restart (root or reinitialize) the first step is
///   min(last step, 0.01 ‖x‖/‖x'‖) in the tolerance-weighted RMS norm
///   (Hairer–Nørsett–Wanner's first guess, from the x' at hand): an
///   indicator that just fired sits a hair past 0, and a first step long
///   against the state's time scale could carry it back and out again
///   unseen (a bouncing ball's short flights).
///
/// Nothing is evaluated past t_stop; t_out < t_stop may lie inside a step
/// (its state comes from calc_state). A right-hand side that fails
/// recoverably (> 0) is retried from the step start with dt/4 (10 tries in
/// a row at most), a fatal one (< 0) stops the run; Odeint's own
/// step-size failure (500 rejections in one step) is caught and returned.
///
/// Statistics: Odeint does not expose rejected steps; they are counted
/// exactly from the right-hand-side calls inside `do_step` (each try,
/// accepted or not, costs 6 for this FSAL pair, plus 1 for the first
/// derivative after an initialisation). Each t_stop limit and each restart
/// costs that one extra derivative. Jacobians and nonlinear iterations: 0.
class Dopri5Integrator {
 public:
  Dopri5Integrator(const DaeView& system, const Dopri5Options& options);
  ~Dopri5Integrator();
  Dopri5Integrator(const Dopri5Integrator&) = delete;
  Dopri5Integrator& operator=(const Dopri5Integrator&) = delete;

  static constexpr const char* name() { return "dopri5"; }

  /// Starts (or restarts, after a discrete change) at t from a consistent
  /// (y, y'); later calls count as re-initialisations (first step: see
  /// above).
  void reinitialize(double t, std::span<const double> y, std::span<const double> yp);
  /// Integrates towards t_out without evaluating past t_stop (≥ t_out),
  /// stopping early at the first located root.
  StepResult advance(double t_out, double t_stop);
  std::span<const double> y() const;
  std::span<const double> yp() const;
  double t() const;
  IntegratorStatistics statistics() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace smasim::solver
