#pragma once
/// SUNDIALS ARKODE (ARKStep, additive Runge–Kutta) on the reduced ODE
/// x' = f(t, x) of a HybridOde (hybrid_system.h), with one of three methods:
///
///   erk    adaptive explicit RK (ARKStep's default ERK table, order 4), f explicit
///   dirk   adaptive diagonally implicit RK (default DIRK table, order 4),
///          f implicit: Newton with the dense direct linear solver and the
///          reduced ODE's Jacobian (reduced_jacobian.h: the DAE's analytic
///          one by the implicit-function theorem, else difference quotients)
///   imex   ARK IMEX (default ARK table, order 4): x' = f_E(t, x) + f_I(t, x)
///          with f_I = f on the components named in `implicit_components`
///          (positions in y) and 0 elsewhere, f_E = f − f_I; Newton on f_I
///          with the rows of df/dx that belong to it. The split is the
///          caller's (simulation/integrator_choice.h declares the plant's:
///          the mechanics implicit, the heat balance explicit).
///
/// Newton's matrix I − γJ is rebuilt at every step (ARKStepSetLSetupFrequency
/// 1; the Jacobian is reused as ARKODE decides): with ARKODE's default (a
/// rebuild once γ drifts 20 %) its convergence test, which trusts the last
/// solve's rate, accepted stale-γ iterates (arkode_integrator.cpp).
///
/// f_E and f_I of one stage are one completion: the last (t, x, f) is
/// cached, so an IMEX stage costs what an ERK or DIRK stage does.
///
/// Roots: ARKODE steps one step at a time (ARK_ONE_STEP) and every step is
/// searched by `locate_event` (event_location.h) on ARKODE's interpolant
/// (ARKStepGetDky), completed, exactly as CVODE's: Illinois to ARKODE's
/// round-off, the declared root directions, and the check for a pair of
/// crossings inside one step (double_crossings). A non-finite indicator is
/// an error (never a loop). The stop time is set on every call
/// (ARKStepSetStopTime). Counters are accumulated
/// across re-initialisations (ARKStepReInit resets them); right-hand-side
/// evaluations are counted as completions (the Jacobian's difference
/// quotients, the root finder's and one per returned state included).
/// Every SUNDIALS call is checked (SundialsWorkspace, sundials_support.h).

#include <cstddef>
#include <memory>
#include <span>
#include <string_view>
#include <vector>

#include "solver/hidden_crossing.h"
#include "solver/hybrid_system.h"
#include "solver/integrator_statistics.h"
#include "solver/setup_error.h"
#include "solver/step_result.h"

namespace smasim::solver {

enum class ArkodeMethod { erk, dirk, imex };

std::string_view to_string(ArkodeMethod method);

struct ArkodeOptions {
  ArkodeMethod method = ArkodeMethod::dirk;
  double relative_tolerance = 1e-8;
  /// One value for all, or one per component of y (of which the
  /// differential components' are used), or one per component of x.
  std::vector<double> absolute_tolerances = {1e-10};
  long max_steps_per_call = 50000;  ///< ARKODE's mxstep between two outputs
  double max_step = 0.0;            ///< 0: no limit [s]
  /// imex: the positions in y of the differential components integrated
  /// implicitly (required, at least one); ignored otherwise.
  std::vector<std::size_t> implicit_components;
  /// A pair of sign changes of one indicator inside one step (hidden_crossing.h).
  DoubleCrossingCheck double_crossings = DoubleCrossingCheck::locate;
};

class ArkodeIntegrator {
 public:
  /// Throws SolverSetupError on bad options or a failed SUNDIALS call.
  ArkodeIntegrator(const DaeView& system, const ArkodeOptions& options);
  ~ArkodeIntegrator();
  ArkodeIntegrator(const ArkodeIntegrator&) = delete;
  ArkodeIntegrator& operator=(const ArkodeIntegrator&) = delete;

  static constexpr const char* name() { return "arkode"; }

  /// Starts (or restarts, after a discrete change) at t from a consistent
  /// (y, y'). The first call creates ARKStep, later ones ARKStepReInit.
  void reinitialize(double t, std::span<const double> y, std::span<const double> yp);
  /// Integrates towards t_out without passing t_stop (≥ t_out), stopping
  /// early at the first root.
  StepResult advance(double t_out, double t_stop);
  std::span<const double> y() const;
  std::span<const double> yp() const;
  double t() const { return t_; }
  IntegratorStatistics statistics() const;

  struct Impl;

 private:
  bool search_events(double t_hi, StepResult& result);
  std::unique_ptr<Impl> impl_;
  double t_ = 0.0;
};

}  // namespace smasim::solver
