#pragma once
/// Boost.Odeint's `rosenbrock4_dense_output<rosenbrock4_controller<
/// rosenbrock4<double>>>` behind plain arrays, for rosenbrock4_integrator.cpp.
///
/// Why a wrapper: rosenbrock4 hard-codes boost::numeric::ublas vectors and
/// matrices, and Boost 1.74's ublas storage calls std::allocator::construct,
/// which C++20 removed; so this one translation unit is compiled as C++17
/// (solver/CMakeLists.txt) and this header stays C++17 (no project header).
/// Exceptions thrown by the callbacks pass through unchanged.

#include <cstddef>
#include <functional>
#include <memory>
#include <utility>

namespace smasim::solver {

class Rosenbrock4Stepper {
 public:
  /// dxdt ← f(t, x)
  using Rhs = std::function<void(const double* x, double* dxdt, double t)>;
  /// jac (row-major m×m) ← df/dx, dfdt ← df/dt at (t, x)
  using Jacobian = std::function<void(const double* x, double* jac, double t, double* dfdt)>;

  Rosenbrock4Stepper(std::size_t m, double absolute_tolerance, double relative_tolerance);
  ~Rosenbrock4Stepper();
  Rosenbrock4Stepper(const Rosenbrock4Stepper&) = delete;
  Rosenbrock4Stepper& operator=(const Rosenbrock4Stepper&) = delete;

  /// (Re)starts at (t0, x0) with the first trial step dt0.
  void initialize(const double* x0, double t0, double dt0);
  /// One accepted step (the controller retries rejected ones; each try
  /// calls `jacobian` once and `rhs` six times). Returns (t_old, t_new).
  std::pair<double, double> do_step(const Rhs& rhs, const Jacobian& jacobian);
  /// x(t) on the last step's dense output, t in [t_old, t_new].
  void calc_state(double t, double* x) const;
  const double* current_state() const;
  double current_time() const;
  double current_time_step() const;
  std::size_t size() const { return m_; }

 private:
  struct Impl;
  std::size_t m_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace smasim::solver
