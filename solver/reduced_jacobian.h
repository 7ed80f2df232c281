#pragma once
/// The Jacobian df/dx of a reduced ODE x' = f(t, x) (reduced_ode.h), for
/// the integrators that need one (rosenbrock4, arkode's DIRK and IMEX).
///
/// From the DAE's own Jacobian when the system offers one, by the implicit
/// function theorem: with y = (x, z) and F(t, y, y') = 0 not depending on
/// z' (a semi-explicit index-1 DAE, which `jacobian(cj)` shows: dF/dz' = 0),
/// differentiating F(t, x, z(x), x'(x)) = 0 along x gives
///
///     [ dF/dx' | dF/dz ] [ dx'/dx ; dz/dx ] = −dF/dx,
///
/// one n×n LU and m right-hand sides. dF/dy = jacobian(cj = 0) and
/// dF/dy' = jacobian(cj = 1) − jacobian(cj = 0) (the DAE Jacobian is
/// affine in cj). Otherwise (no analytic Jacobian, F depends on z', or the
/// matrix is singular) by forward difference quotients of f, one
/// completion per column (and `analytic()` says which was used last).
///
/// df/dt (Rosenbrock methods need it) is always a forward difference in t,
/// into the step: DaeView has no dF/dt.

#include <span>
#include <vector>

#include "solver/reduced_ode.h"

namespace smasim::solver {

class ReducedJacobian {
 public:
  explicit ReducedJacobian(ReducedOde& ode);

  /// df/dx at (t, x), row-major m×m (jac[i·m + j] = ∂f_i/∂x_j), where (y, y')
  /// is the completed state at (t, x) and f = the differential part of y'.
  /// Returns 0, or the first non-zero code of an evaluation.
  int evaluate(double t, std::span<const double> y, std::span<const double> yp, std::span<double> jac);
  /// df/dt at the completed (t, x) by one completion at t + δ, δ > 0 but
  /// at most half the way to `t_limit` (backwards when there is no room).
  int time_derivative(double t, std::span<const double> y, std::span<const double> yp, double t_limit,
                      std::span<double> dfdt);

  /// Whether the last `evaluate` used the implicit-function theorem.
  bool analytic() const { return analytic_; }
  long evaluations() const { return evaluations_; }

 private:
  int difference_quotients(double t, std::span<const double> y, std::span<const double> yp,
                           std::span<double> jac);

  ReducedOde& ode_;
  std::size_t n_, m_;
  std::vector<double> dfdy_, dfdyp_;  ///< column-major n×n
  std::vector<double> x_, y_work_, yp_work_;
  bool analytic_ = false;
  long evaluations_ = 0;
};

}  // namespace smasim::solver
