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

}  // namespace smasim::models
