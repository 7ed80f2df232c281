#include "controllers/smcte.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "controllers/option_checks.h"

namespace smasim::controllers {

Smcte::Smcte(const SmcteOptions& options) : SampledController(options.sampling), options_(options) {
  detail::require_positive(options_.b_hat, "smcte b_hat");
  detail::require_positive(options_.lambda, "smcte lambda");
  detail::require_non_negative(options_.k, "smcte k");
  if (options_.boundary_layer) detail::require_positive(options_.phi, "smcte_bl phi");
}

double Smcte::law(const Sample& x, ControllerState& state) const {
  const auto& o = options_;
  const double s = x.error_rate_deg_per_s + o.lambda * x.error_deg;
  state.sliding_variable = s;
  const double switching = o.boundary_layer ? sat(s / o.phi) : sgn(s);
  // Eq. 10 (p = 0) / Eq. 9, for e = x_d − x and ẍ_d = 0.
  const double bracket =
      -x.delayed_acceleration_deg_per_s2 + o.lambda * x.error_rate_deg_per_s + o.k * switching;
  return state.previous_command + bracket / o.b_hat;
}

SmcteGains smcte_gains_from_tdc(double zeta, double omega_n, double phi) {
  if (!(zeta >= 1.0) || !std::isfinite(zeta))
    throw std::invalid_argument(
        "Eq. 17 (k/Phi + lambda = 2 zeta omega_n, k lambda/Phi = omega_n^2) has real gains only "
        "for zeta >= 1, got zeta = " +
        detail::format_number(zeta));
  detail::require_positive(omega_n, "Eq. 17 omega_n");
  detail::require_positive(phi, "Eq. 17 phi");
  const double root = std::sqrt(zeta * zeta - 1.0);
  const double fast = omega_n * (zeta + root);  // k/Φ
  // The slow root ω_n (ζ − √(ζ² − 1)) written as ω_n / (ζ + √(ζ² − 1)): the
  // same number without the cancellation for large ζ, so λ·k/Φ = ω_n² holds
  // to round-off.
  const double lambda = omega_n / (zeta + root);
  return {.lambda = lambda, .k = fast * phi, .phi = phi};
}

}  // namespace smasim::controllers
