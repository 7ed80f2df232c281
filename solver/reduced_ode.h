#pragma once
/// The reduced ODE of a hybrid DAE whose algebraic part is in closed form
/// (HybridOde): what CVODE and the Boost.Odeint integrators integrate.

#include <span>
#include <string>
#include <vector>

#include "solver/hybrid_system.h"

namespace smasim::solver {

/// A time for messages, to 12 significant digits.
std::string format_time(double t);
/// A user-function code in words: "1 (recoverable)", "-1 (fatal)".
std::string describe_code(int code);

/// The reduced ODE x' = f(t, x) of a system that offers `complete_state`,
/// shared by every integrator of the reduced form (CVODE too). It counts
/// every `complete_state` call (the right-hand-side evaluations of the
/// statistics) and every indicator evaluation.
class ReducedOde {
 public:
  /// Takes the differential components from `system.differential_ids`.
  /// Throws SolverSetupError if the system has no differential component.
  explicit ReducedOde(const DaeView& system);

  const DaeView& system() const { return system_; }
  /// m, the number of differential components (the ODE's dimension).
  std::size_t size() const { return index_.size(); }
  /// n, the DAE's dimension.
  std::size_t full_size() const { return n_; }
  std::size_t indicator_count() const { return n_roots_; }
  /// Positions of x's components in y.
  std::span<const std::size_t> differential_indices() const { return index_; }

  /// x ← the differential components of a full vector.
  void gather(std::span<const double> full, std::span<double> x) const;
  /// Writes x into the differential components of y (whose algebraic
  /// components are kept as a starting guess) and completes (y, y') at t.
  /// Returns complete_state's code (0 ok, > 0 recoverable, < 0 fatal), or 1
  /// when it returned 0 with a non-finite y'.
  int complete(double t, std::span<const double> x, std::span<double> y, std::span<double> yp);
  /// x' = f(t, x): completes on an internal copy of the last full state.
  int rhs(double t, std::span<const double> x, std::span<double> xdot);
  /// Indicators at a completed (y, y'). Returns the system's code, or −1
  /// (with `last_problem()` naming it) when an indicator is not finite: a
  /// NaN must stop the run, never reach a root finder.
  int indicators(double t, std::span<const double> y, std::span<const double> yp,
                 std::span<double> g);

  /// Why the last non-zero code came back, in words ("" if none yet).
  const std::string& last_problem() const { return last_problem_; }
  void clear_problem() { last_problem_.clear(); }
  long completions() const { return completions_; }
  long indicator_evaluations() const { return indicator_evaluations_; }
  /// Seeds the internal full state used by `rhs` (its algebraic
  /// components are complete_state's starting guess).
  void set_guess(std::span<const double> y);

 private:
  const DaeView& system_;
  std::size_t n_;
  std::size_t n_roots_;
  std::vector<std::size_t> index_;
  std::vector<double> y_scratch_, yp_scratch_;
  std::string last_problem_;
  long completions_ = 0;
  long indicator_evaluations_ = 0;
};

/// The tolerance check of the integrators of the reduced ODE (CVODE, ARKODE):
/// rtol positive and finite; 1, `full_size` (per component of y) or
/// `differential_size` (per differential component) absolute tolerances,
/// each positive and finite. Throws SolverSetupError("<package> set-up: …").
void check_reduced_ode_tolerances(const char* package, double relative_tolerance,
                                  std::span<const double> absolute_tolerances, std::size_t full_size,
                                  std::size_t differential_size);

}  // namespace smasim::solver
