#include "controllers/position_sensor.h"

#include <cmath>

#include "controllers/option_checks.h"

namespace smasim::controllers {

PositionSensor::PositionSensor(const PositionSensorOptions& options)
    : options_(options), engine_(options.seed), noise_(0.0, 1.0) {
  detail::require_non_negative(options_.resolution_m, "sensor resolution_m");
  detail::require_non_negative(options_.noise_std_m, "sensor noise_std_m");
}

double PositionSensor::measure(double true_displacement_m) {
  double x = true_displacement_m;
  if (options_.noise_std_m > 0) {
    x += options_.noise_std_m * noise_(engine_);
    ++draws_;
  }
  const double q = options_.resolution_m;
  return q > 0 ? q * std::round(x / q) : x;
}

}  // namespace smasim::controllers
