#include "solver/reduced_jacobian.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>

namespace smasim::solver {

namespace {
constexpr double kEps = std::numeric_limits<double>::epsilon();
}

ReducedJacobian::ReducedJacobian(ReducedOde& ode)
    : ode_(ode), n_(ode.full_size()), m_(ode.size()), dfdy_(n_ * n_), dfdyp_(n_ * n_), x_(m_),
      y_work_(n_), yp_work_(n_) {}

int ReducedJacobian::evaluate(double t, std::span<const double> y, std::span<const double> yp,
                              std::span<double> jac) {
  ++evaluations_;
  const DaeView& system = ode_.system();
  analytic_ = false;
  if (!system.provides_jacobian()) return difference_quotients(t, y, yp, jac);
  if (system.jacobian(t, 0.0, y, yp, dfdy_) != 0 || system.jacobian(t, 1.0, y, yp, dfdyp_) != 0)
    return difference_quotients(t, y, yp, jac);
  for (std::size_t k = 0; k < n_ * n_; ++k) dfdyp_[k] -= dfdy_[k];
  std::vector<bool> differential(n_, false);
  for (const std::size_t i : ode_.differential_indices()) differential[i] = true;
  // dF/dz' must vanish (semi-explicit index 1), else the theorem above does not apply.
  for (std::size_t col = 0; col < n_; ++col)
    if (!differential[col])
      for (std::size_t row = 0; row < n_; ++row)
        if (dfdyp_[col * n_ + row] != 0.0) return difference_quotients(t, y, yp, jac);
  const Eigen::Index n = static_cast<Eigen::Index>(n_);
  Eigen::MatrixXd a(n, n), rhs(n, static_cast<Eigen::Index>(m_));
  const Eigen::Map<const Eigen::MatrixXd> dfdy(dfdy_.data(), n, n), dfdyp(dfdyp_.data(), n, n);
  for (Eigen::Index col = 0; col < n; ++col)
    a.col(col) = differential[static_cast<std::size_t>(col)] ? dfdyp.col(col) : dfdy.col(col);
  const auto index = ode_.differential_indices();
  for (std::size_t j = 0; j < m_; ++j) rhs.col(static_cast<Eigen::Index>(j)) = -dfdy.col(static_cast<Eigen::Index>(index[j]));
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(a);
  if (!lu.isInvertible()) return difference_quotients(t, y, yp, jac);
  const Eigen::MatrixXd w = lu.solve(rhs);
  if (!w.allFinite()) return difference_quotients(t, y, yp, jac);
  for (std::size_t i = 0; i < m_; ++i)
    for (std::size_t j = 0; j < m_; ++j)
      jac[i * m_ + j] = w(static_cast<Eigen::Index>(index[i]), static_cast<Eigen::Index>(j));
  analytic_ = true;
  return 0;
}

int ReducedJacobian::difference_quotients(double t, std::span<const double> y, std::span<const double> yp,
                                          std::span<double> jac) {
  ode_.gather(y, x_);
  const auto index = ode_.differential_indices();
  for (std::size_t j = 0; j < m_; ++j) {
    const double xj = x_[j];
    // CVODE's increment: √ε·max(|x_j|, a small floor) (CVODE's floor is
    // the weighted tolerance; here 1e-8 of the unit scale).
    const double delta = std::sqrt(kEps) * std::max(std::abs(xj), 1e-8);
    x_[j] = xj + delta;
    const double step = x_[j] - xj;
    std::copy(y.begin(), y.end(), y_work_.begin());
    const int code = ode_.complete(t, x_, y_work_, yp_work_);
    x_[j] = xj;
    if (code != 0) return code;
    for (std::size_t i = 0; i < m_; ++i) jac[i * m_ + j] = (yp_work_[index[i]] - yp[index[i]]) / step;
  }
  return 0;
}

int ReducedJacobian::time_derivative(double t, std::span<const double> y, std::span<const double> yp,
                                     double t_limit, std::span<double> dfdt) {
  double delta = std::sqrt(kEps) * std::max(1.0, std::abs(t));
  if (t_limit > t) delta = std::min(delta, 0.5 * (t_limit - t));
  else delta = -delta;
  const double t_probe = t + delta;
  const double step = t_probe - t;
  if (step == 0.0) {
    std::fill(dfdt.begin(), dfdt.end(), 0.0);
    return 0;
  }
  ode_.gather(y, x_);
  std::copy(y.begin(), y.end(), y_work_.begin());
  if (const int code = ode_.complete(t_probe, x_, y_work_, yp_work_)) return code;
  const auto index = ode_.differential_indices();
  for (std::size_t i = 0; i < m_; ++i) dfdt[i] = (yp_work_[index[i]] - yp[index[i]]) / step;
  return 0;
}

}  // namespace smasim::solver
