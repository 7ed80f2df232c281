#pragma once
/// Boost.Odeint's `rosenbrock4` (Kaps–Rentrop/Shampine 4(3), L-stable,
/// linearly implicit: one LU of (I/γh − J) per step, no Newton iteration)
/// on the reduced ODE x' = f(t, x) of a HybridOde, through
/// `rosenbrock4_dense_output<rosenbrock4_controller<…>>` on ublas vectors.
///
/// Jacobian: df/dx from the DAE's analytic Jacobian by the implicit-function
/// theorem, or difference quotients where that is impossible
/// (reduced_jacobian.h); df/dt by one difference quotient in t into the step.
///
/// Events as dopri5's (odeint_integrators.h), by the same search
/// (dense_output_events.h: `locate_event` of event_location.h) on the
/// step's dense output, g(complete(calc_state(t))) on Odeint's third-order
/// Rosenbrock interpolant: the earliest sign change of any indicator,
/// refined by the Illinois modified secant to 4 ulp in t; unless
/// double_crossings is `off`, the double-crossing check (hidden_crossing.h)
/// with the slopes along the flow at both step ends. The located point's
/// full state is the one the search evaluated there.
/// Never steps past t_stop (a step that would is cut to end there).
///
/// Statistics: steps (accepted), rejected steps (tries − 1 per step: each
/// try costs one Jacobian), right-hand-side evaluations (every completion,
/// the Jacobian's and df/dt's included), Jacobian evaluations, indicator
/// evaluations, root stops, re-initialisations, double crossings.

#include <memory>
#include <span>

#include "solver/hidden_crossing.h"
#include "solver/hybrid_system.h"
#include "solver/integrator_statistics.h"
#include "solver/setup_error.h"
#include "solver/step_result.h"

namespace smasim::solver {

struct Rosenbrock4Options {
  double relative_tolerance = 1e-8;
  double absolute_tolerance = 1e-10;  ///< one value for all components of x
  double initial_step = 1e-4;         ///< the first step (and after a restart, at most this) [s]
  long max_steps_per_call = 50000;    ///< accepted steps within one `advance`
  DoubleCrossingCheck double_crossings = DoubleCrossingCheck::locate;
};

class Rosenbrock4Integrator {
 public:
  /// Throws SolverSetupError on bad options.
  Rosenbrock4Integrator(const DaeView& system, const Rosenbrock4Options& options);
  ~Rosenbrock4Integrator();
  Rosenbrock4Integrator(const Rosenbrock4Integrator&) = delete;
  Rosenbrock4Integrator& operator=(const Rosenbrock4Integrator&) = delete;

  static constexpr const char* name() { return "rosenbrock4"; }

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
