#pragma once
// A hybrid system that is not an SMA (solver/ knows nothing of them), for
// the solver-layer tests: a bouncing ball as an index-1 DAE with a reduced
// ODE, so it is both a HybridDae (IDA) and a HybridOde (CVODE, Odeint).
// Its bounce times are known in closed form and its bounces accumulate
// (Zeno), which the chattering guard must stop.

#include <algorithm>
#include <cmath>
#include <limits>
#include <span>
#include <string>

namespace smasim::test {

/// y = (h, v, a): h' = v, v' = a, 0 = a + g (a algebraic). One indicator, h.
/// At a bounce v ← −e v. From h0 = 1 m at rest the first bounce is at
/// t_1 = sqrt(2 h0/g), then each flight lasts e times the one before:
/// t_k = t_1 + 2 t_1 (e + e² + … + e^{k−1}), accumulating at
/// t* = t_1 (1 + e)/(1 − e).
///
/// For failure tests: after `nan_after` the residual and the right-hand
/// side are NaN (reported as recoverable), after `nan_indicator_after` the
/// indicator is NaN (reported as ok: the integrator must notice).
class BouncingBall {
 public:
  explicit BouncingBall(double restitution,
                        double nan_after = std::numeric_limits<double>::infinity(),
                        double nan_indicator_after = std::numeric_limits<double>::infinity())
      : e_(restitution), nan_after_(nan_after), nan_indicator_after_(nan_indicator_after) {}
  struct Update {
    bool discrete_changed;
    bool mode_changed;
  };
  std::size_t size() const { return 3; }
  void differential_ids(std::span<double> ids) const { ids[0] = ids[1] = 1, ids[2] = 0; }
  int residual(double t, std::span<const double> y, std::span<const double> yp,
               std::span<double> r) const {
    r[0] = yp[0] - y[1];
    r[1] = yp[1] - y[2];
    r[2] = y[2] + kGravity;
    if (t > nan_after_) r[2] = std::nan("");
    return std::isfinite(r[2]) ? 0 : 1;
  }
  bool provides_jacobian() const { return true; }
  int jacobian(double, double cj, std::span<const double>, std::span<const double>,
               std::span<double> j) const {
    std::fill(j.begin(), j.end(), 0.0);
    j[0] = cj;          // (0,0)
    j[3 + 0] = -1.0;    // (0,1)
    j[3 + 1] = cj;      // (1,1)
    j[6 + 1] = -1.0;    // (1,2)
    j[6 + 2] = 1.0;     // (2,2)
    return 0;
  }
  /// The reduced ODE x = (h, v): a = −g, y' = (v, a, 0).
  int complete_state(double t, std::span<double> y, std::span<double> yp) const {
    y[2] = t > nan_after_ ? std::nan("") : -kGravity;
    yp[0] = y[1];
    yp[1] = y[2];
    yp[2] = 0.0;
    return std::isfinite(y[2]) ? 0 : 1;
  }
  std::size_t indicator_count() const { return 1; }
  std::string indicator_name(std::size_t) const { return "height"; }
  int indicators(double t, std::span<const double> y, std::span<const double>,
                 std::span<double> g) const {
    g[0] = t > nan_indicator_after_ ? std::nan("") : y[0];
    return 0;
  }
  void initial_state(double, std::span<double> y, std::span<double> yp) {
    y[0] = 1.0, y[1] = 0.0, y[2] = -kGravity;
    yp[0] = 0.0, yp[1] = -kGravity, yp[2] = 0.0;
  }
  Update begin_segment(double, std::span<double>, std::span<double>) { return {false, false}; }
  Update handle_event(double, std::span<double> y, std::span<double> yp, std::span<const int> dir) {
    if (dir[0] >= 0 || y[1] >= 0) return {false, false};  // only a fall through h = 0 bounces
    y[1] = -e_ * y[1];
    yp[0] = y[1];
    ++bounces_;
    return {true, true};
  }
  double next_breakpoint(double) const { return std::numeric_limits<double>::infinity(); }
  int discrete_state() const { return bounces_; }

  static constexpr double kGravity = 9.81;

  /// The k-th bounce time (k = 1, 2, …) from h0 = 1 m at rest.
  double bounce_time(int k) const {
    const double first = std::sqrt(2.0 / kGravity);
    double t = first, flight = 2.0 * first;
    for (int i = 1; i < k; ++i) {
      flight *= e_;
      t += flight;
    }
    return t;
  }
  /// Where the bounces accumulate.
  double zeno_time() const { return std::sqrt(2.0 / kGravity) * (1.0 + e_) / (1.0 - e_); }

 private:
  double e_;
  double nan_after_;
  double nan_indicator_after_;
  int bounces_ = 0;
};

}  // namespace smasim::test
