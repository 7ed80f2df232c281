#include "controllers/quantizing_sensor.h"

#include <cmath>

#include "controllers/option_checks.h"

namespace smasim::controllers {

QuantizingSensor::QuantizingSensor(double resolution, double noise_std, std::uint64_t seed,
                                   const char* resolution_key, const char* noise_key)
    : resolution_(resolution), noise_std_(noise_std), seed_(seed), engine_(seed), noise_(0.0, 1.0) {
  detail::require_non_negative(resolution_, resolution_key);
  detail::require_non_negative(noise_std_, noise_key);
}

double QuantizingSensor::measure(double true_value) {
  double value = true_value;
  if (noise_std_ > 0) {
    value += noise_std_ * noise_(engine_);
    ++draws_;
  }
  const double q = resolution_;
  return q > 0 ? q * std::round(value / q) : value;
}

void QuantizingSensor::reset() {
  engine_.seed(seed_);
  noise_.reset();  // drop the cached second variate of the polar method
  draws_ = 0;
}

}  // namespace smasim::controllers
