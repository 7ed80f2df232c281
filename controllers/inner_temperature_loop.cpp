#include "controllers/inner_temperature_loop.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "controllers/option_checks.h"

namespace smasim::controllers {

InnerLoopOptions default_inner_loop(double heat_capacity_J_per_K, double conductance_W_per_K,
                                    double ambient_c, double resistance_ohm, double max_voltage,
                                    double period_s) {
  detail::require_positive(heat_capacity_J_per_K, "inner loop heat capacity");
  detail::require_positive(period_s, "inner loop period");
  return {
      .proportional_gain_w_per_k = 0.5 * heat_capacity_J_per_K / period_s,
      .integral_time_s = 1.0,
      // MODEL.md §2's 0.1 s at the paper's 20 Hz; never below L, because the
      // back-calculation diverges for T_t ≤ L/2 (so every period the
      // scenario allows, up to 1 s, gets a working anti-windup).
      .tracking_time_s = std::max(0.1, period_s),
      .period_s = period_s,
      .conductance_w_per_k = conductance_W_per_K,
      .ambient_c = ambient_c,
      .resistance_ohm = resistance_ohm,
      .max_voltage = max_voltage,
      .anti_windup = true,
  };
}

InnerTemperatureLoop::InnerTemperatureLoop(const InnerLoopOptions& options)
    : options_(options),
      max_power_w_(options.max_voltage * options.max_voltage / options.resistance_ohm) {
  const auto& o = options_;
  detail::require_non_negative(o.proportional_gain_w_per_k, "inner loop proportional gain");
  detail::require_positive(o.integral_time_s, "inner loop integral time");
  detail::require_positive(o.period_s, "inner loop period");
  detail::require_non_negative(o.conductance_w_per_k, "inner loop conductance");
  detail::require_finite(o.ambient_c, "inner loop ambient temperature");
  detail::require_positive(o.resistance_ohm, "inner loop resistance");
  detail::require_positive(o.max_voltage, "inner loop max voltage");
  detail::require_positive(o.tracking_time_s, "inner loop tracking time");
  // The discrete back-calculation contracts the saturation excess by
  // (1 − L/T_t) per sample: it diverges for L/T_t ≥ 2.
  if (o.anti_windup && !(o.tracking_time_s > 0.5 * o.period_s))
    throw std::invalid_argument("inner loop tracking time must exceed half the period (" +
                                detail::format_number(0.5 * o.period_s) + " s), got " +
                                detail::format_number(o.tracking_time_s));
}

double InnerTemperatureLoop::voltage(double temperature_command_c, double measured_temperature_c) {
  const auto& o = options_;
  const double error = temperature_command_c - measured_temperature_c;
  const double feed_forward = o.conductance_w_per_k * (measured_temperature_c - o.ambient_c);
  unsaturated_w_ = feed_forward + o.proportional_gain_w_per_k * error + integrator_w_;
  power_w_ = std::clamp(unsaturated_w_, 0.0, max_power_w_);
  double rate = o.proportional_gain_w_per_k / o.integral_time_s * error;
  if (o.anti_windup) rate += (power_w_ - unsaturated_w_) / o.tracking_time_s;
  integrator_w_ += o.period_s * rate;
  // P ≥ 0 after the clamp, so the root is real; min() guards V_max against
  // the last-bit round-off of sqrt(V_max²/R_e · R_e).
  return std::min(std::sqrt(power_w_ * o.resistance_ohm), o.max_voltage);
}

void InnerTemperatureLoop::reset() {
  integrator_w_ = 0.0;
  power_w_ = 0.0;
  unsaturated_w_ = 0.0;
}

}  // namespace smasim::controllers
