#include "solver/reduced_ode.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

#include "solver/ida_integrator.h"  // SolverSetupError

namespace smasim::solver {

std::string format_time(double t) {
  std::ostringstream s;
  s.precision(12);
  s << t;
  return s.str();
}

std::string describe_code(int code) {
  return std::to_string(code) + (code > 0 ? " (recoverable)" : code < 0 ? " (fatal)" : "");
}

ReducedOde::ReducedOde(const DaeView& system)
    : system_(system), n_(system.size()), n_roots_(system.indicator_count()),
      y_scratch_(n_, 0.0), yp_scratch_(n_, 0.0) {
  std::vector<double> ids(n_, 0.0);
  system.differential_ids(ids);
  for (std::size_t i = 0; i < n_; ++i)
    if (ids[i] != 0.0) index_.push_back(i);
  if (index_.empty())
    throw SolverSetupError("reduced ODE: the system has no differential component");
}

void ReducedOde::gather(std::span<const double> full, std::span<double> x) const {
  for (std::size_t k = 0; k < index_.size(); ++k) x[k] = full[index_[k]];
}

void ReducedOde::set_guess(std::span<const double> y) {
  std::copy(y.begin(), y.end(), y_scratch_.begin());
}

int ReducedOde::complete(double t, std::span<const double> x, std::span<double> y,
                         std::span<double> yp) {
  ++completions_;
  for (std::size_t k = 0; k < index_.size(); ++k) y[index_[k]] = x[k];
  const int code = system_.complete_state(t, y, yp);
  if (code != 0) {
    last_problem_ = "complete_state returned " + describe_code(code) + " at t = " + format_time(t) +
                    " s" + (code == -1 ? " (a system that is not a HybridOde returns -1)" : "");
    return code;
  }
  const bool finite = std::all_of(y.begin(), y.end(), [](double v) { return std::isfinite(v); }) &&
                      std::all_of(yp.begin(), yp.end(), [](double v) { return std::isfinite(v); });
  if (!finite) {
    last_problem_ = "complete_state gave a non-finite state at t = " + format_time(t) + " s";
    return 1;
  }
  return 0;
}

int ReducedOde::rhs(double t, std::span<const double> x, std::span<double> xdot) {
  const int code = complete(t, x, y_scratch_, yp_scratch_);
  if (code != 0) return code;
  gather(yp_scratch_, xdot);
  return 0;
}

int ReducedOde::indicators(double t, std::span<const double> y, std::span<const double> yp,
                           std::span<double> g) {
  ++indicator_evaluations_;
  const int code = system_.indicators(t, y, yp, g);
  if (code != 0) {
    last_problem_ = "the indicators returned " + describe_code(code) + " at t = " + format_time(t) + " s";
    return code;
  }
  for (std::size_t i = 0; i < g.size(); ++i)
    if (!std::isfinite(g[i])) {
      last_problem_ = "indicator " + system_.indicator_name(i) + " is " + std::to_string(g[i]) +
                      " at t = " + format_time(t) + " s";
      return -1;
    }
  return 0;
}

void check_reduced_ode_tolerances(const char* package, double relative_tolerance,
                                  std::span<const double> absolute_tolerances, std::size_t full_size,
                                  std::size_t differential_size) {
  const std::string what = std::string(package) + " set-up: ";
  if (!(relative_tolerance > 0.0) || !std::isfinite(relative_tolerance))
    throw SolverSetupError(what + "relative tolerance must be positive and finite");
  const std::size_t count = absolute_tolerances.size();
  if (count != 1 && count != full_size && count != differential_size)
    throw SolverSetupError(what + "give 1, " + std::to_string(full_size) + " (per component of y) or " +
                           std::to_string(differential_size) +
                           " (per differential component) absolute tolerances, got " + std::to_string(count));
  for (double a : absolute_tolerances)
    if (!(a > 0.0) || !std::isfinite(a)) throw SolverSetupError(what + "absolute tolerances must be positive and finite");
}

}  // namespace smasim::solver
