#include "controllers/sampled_controller.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "controllers/option_checks.h"

namespace smasim::controllers {

SampledController::SampledController(const SamplingOptions& sampling) : sampling_(sampling) {
  if (!(sampling_.period_s > 0) || !std::isfinite(sampling_.period_s))
    throw std::invalid_argument("controller period must be positive and finite, got " +
                                detail::format_number(sampling_.period_s));
  if (!(sampling_.u_min <= sampling_.u_max))
    throw std::invalid_argument("controller output limits need u_min <= u_max, got [" +
                                detail::format_number(sampling_.u_min) + ", " +
                                detail::format_number(sampling_.u_max) + "]");
}

double SampledController::update(double measured_deg, double reference_deg) {
  ControllerState& s = state_;
  if (!s.started) {
    // MODEL.md §3: x_{−1} = x_{−2} = x_0 and u_{−1} = 0, so the first
    // sample sees zero rate and zero acceleration (no derivative kick).
    s.started = true;
    s.first_measured_deg = measured_deg;
    s.previous_measured_deg = measured_deg;
    s.second_previous_measured_deg = measured_deg;
    s.previous_error_deg = reference_deg - measured_deg;
    s.previous_command = 0.0;
  }
  const double period = sampling_.period_s;
  const double rate = (measured_deg - s.previous_measured_deg) / period;
  const Sample sample{
      .measured_deg = measured_deg,
      .reference_deg = reference_deg,
      .error_deg = reference_deg - measured_deg,
      .rate_deg_per_s = rate,
      .error_rate_deg_per_s = -rate,
      .delayed_acceleration_deg_per_s2 =
          (measured_deg - 2.0 * s.previous_measured_deg + s.second_previous_measured_deg) /
          (period * period),
  };
  const double unclamped = law(sample, s);
  const double command = std::clamp(unclamped, sampling_.u_min, sampling_.u_max);
  s.clamped = command != unclamped;
  s.second_previous_measured_deg = s.previous_measured_deg;
  s.previous_measured_deg = measured_deg;
  s.previous_error_deg = sample.error_deg;
  s.previous_command = command;  // the clamped value is u(t − L) next time (MODEL.md §2)
  ++s.samples;
  return command;
}

}  // namespace smasim::controllers
