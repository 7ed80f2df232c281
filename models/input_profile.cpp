#include "models/input_profile.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace smasim::models {

double minimum_breakpoint_spacing(double t) { return 1e-9 * std::max(1.0, std::abs(t)); }

InputProfile InputProfile::constant(double value) {
  return InputProfile({0.0}, {value}, Interpolation::constant);
}

InputProfile::InputProfile(std::vector<double> times, std::vector<double> values,
                           Interpolation kind)
    : times_(std::move(times)), values_(std::move(values)), kind_(kind) {
  if (times_.empty()) throw std::invalid_argument("profile needs at least one point");
  if (times_.size() != values_.size())
    throw std::invalid_argument("profile has " + std::to_string(times_.size()) + " times but " +
                                std::to_string(values_.size()) + " values");
  for (std::size_t k = 0; k < times_.size(); ++k) {
    if (!std::isfinite(times_[k]) || !std::isfinite(values_[k]))
      throw std::invalid_argument("profile point " + std::to_string(k) + " is not finite");
    if (k > 0 && !(times_[k] > times_[k - 1]))
      throw std::invalid_argument("profile times must increase strictly: point " +
                                  std::to_string(k) + " (t = " + std::to_string(times_[k]) +
                                  ") is not after point " + std::to_string(k - 1));
    if (k > 0 && times_[k] - times_[k - 1] < minimum_breakpoint_spacing(times_[k - 1]))
      throw std::invalid_argument("profile point " + std::to_string(k) +
                                  " is closer to point " + std::to_string(k - 1) +
                                  " than the least breakpoint spacing (1e-9 max(1 s, |t_(k-1)|)): an "
                                  "input step no integrator resolves");
  }
}

InputPiece InputProfile::piece_at(double t) const {
  // Index of the last point with t_k ≤ t (the segment starting there).
  const auto it = std::upper_bound(times_.begin(), times_.end(), t);
  if (it == times_.begin()) return {t, values_.front(), 0.0};
  const std::size_t k = static_cast<std::size_t>(it - times_.begin()) - 1;
  if (k + 1 == times_.size() || kind_ == Interpolation::constant)
    return {times_[k], values_[k], 0.0};
  const double slope = (values_[k + 1] - values_[k]) / (times_[k + 1] - times_[k]);
  return {times_[k], values_[k], slope};
}

double InputProfile::next_breakpoint(double t) const {
  const auto it = std::upper_bound(times_.begin(), times_.end(), t);
  return it == times_.end() ? std::numeric_limits<double>::infinity() : *it;
}

double ElectricalInput::voltage(double u, double resistance) const {
  switch (quantity) {
    case ElectricalQuantity::current: return u * resistance;
    case ElectricalQuantity::duty_cycle: return std::sqrt(std::max(u, 0.0)) * supply_voltage;
    case ElectricalQuantity::voltage: break;
  }
  return u;
}

InputProfile switched_pwm(const InputProfile& duty, double supply_voltage, double frequency_hz,
                          double t_end) {
  const double period = 1.0 / frequency_hz;
  std::vector<double> times, values;
  // Appends (t, v) unless v continues the value already held; an edge that
  // would come closer than the least spacing to the previous one replaces it
  // (the pulse or gap between them is too short to resolve).
  auto add = [&](double t, double v) {
    if (!values.empty() && values.back() == v) return;
    if (!times.empty() && t - times.back() < minimum_breakpoint_spacing(times.back())) {
      times.pop_back();
      values.pop_back();
      if (!values.empty() && values.back() == v) return;
    }
    times.push_back(t);
    values.push_back(v);
  };
  for (double k = 0.0;; k += 1.0) {
    const double start = k * period;  // k/f exactly, no accumulated sum
    if (start > t_end && !times.empty()) break;
    const double d = std::clamp(duty.value(start), 0.0, 1.0);
    add(start, d > 0.0 ? supply_voltage : 0.0);
    if (d > 0.0 && d < 1.0) add(start + d * period, 0.0);
  }
  return InputProfile(std::move(times), std::move(values), Interpolation::constant);
}

}  // namespace smasim::models
