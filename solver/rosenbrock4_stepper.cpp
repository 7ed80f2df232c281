// Compiled as C++17: see rosenbrock4_stepper.h.
#include "solver/rosenbrock4_stepper.h"

#include <boost/numeric/odeint.hpp>

#include <vector>

namespace smasim::solver {

namespace {
namespace odeint = boost::numeric::odeint;
namespace ublas = boost::numeric::ublas;
using Vec = ublas::vector<double>;
using Mat = ublas::matrix<double>;
/// Odeint's RODAS4 coefficients (Hairer & Wanner's rodas.f, METH = 1) with
/// d4 = γ_4 = Σ_j γ_4j corrected: Boost (1.74 at least) has +0.0362 where
/// rodas.f has −0.0362. d_i multiply h·df/dt in the stages, so only a
/// non-autonomous f sees it, and there the wrong sign makes the method
/// order 1 (x' = t is wrong by 7 % in one step) while the embedded error
/// estimate, built from the same stages, does not notice (the test
/// Rosenbrock4Stepper.NonAutonomousOrder pins it). The member hides the
/// base's d4 for rosenbrock4's `m_coef.d4`; the dense output's d21…d35 do
/// not involve d_i.
struct CorrectedRodasCoefficients : odeint::default_rosenbrock_coefficients<double> {
  const double d4 = -0.3620000000000023e-01;
};
using Dense = odeint::rosenbrock4_dense_output<
    odeint::rosenbrock4_controller<odeint::rosenbrock4<double, CorrectedRodasCoefficients>>>;
}  // namespace

struct Rosenbrock4Stepper::Impl {
  Dense dense;
  mutable Vec x_out;
  std::vector<double> jac_buffer;
  Impl(std::size_t m, double atol, double rtol)
      : dense(odeint::make_dense_output(atol, rtol, odeint::rosenbrock4<double, CorrectedRodasCoefficients>())), x_out(m),
        jac_buffer(m * m, 0.0) {}
};

Rosenbrock4Stepper::Rosenbrock4Stepper(std::size_t m, double absolute_tolerance, double relative_tolerance)
    : m_(m), impl_(std::make_unique<Impl>(m, absolute_tolerance, relative_tolerance)) {}

Rosenbrock4Stepper::~Rosenbrock4Stepper() = default;

void Rosenbrock4Stepper::initialize(const double* x0, double t0, double dt0) {
  Vec x(m_);
  for (std::size_t i = 0; i < m_; ++i) x[i] = x0[i];
  impl_->dense.initialize(x, t0, dt0);
}

std::pair<double, double> Rosenbrock4Stepper::do_step(const Rhs& rhs, const Jacobian& jacobian) {
  const std::size_t m = m_;
  std::vector<double>& buffer = impl_->jac_buffer;
  auto f = [&](const Vec& x, Vec& dxdt, double t) { rhs(&x.data()[0], &dxdt.data()[0], t); };
  auto j = [&](const Vec& x, Mat& jac, double t, Vec& dfdt) {
    jacobian(&x.data()[0], buffer.data(), t, &dfdt.data()[0]);
    for (std::size_t r = 0; r < m; ++r)
      for (std::size_t c = 0; c < m; ++c) jac(r, c) = buffer[r * m + c];
  };
  return impl_->dense.do_step(std::make_pair(f, j));
}

void Rosenbrock4Stepper::calc_state(double t, double* x) const {
  impl_->dense.calc_state(t, impl_->x_out);
  for (std::size_t i = 0; i < m_; ++i) x[i] = impl_->x_out[i];
}

const double* Rosenbrock4Stepper::current_state() const { return &impl_->dense.current_state().data()[0]; }
double Rosenbrock4Stepper::current_time() const { return impl_->dense.current_time(); }
double Rosenbrock4Stepper::current_time_step() const { return impl_->dense.current_time_step(); }

}  // namespace smasim::solver
