#pragma once
/// The displacement sensor of a closed loop on a linear load (slider or
/// dead weight, models/load.h), sampled by the caller at t_k = kL: the
/// quantizing sensor (controllers/quantizing_sensor.h) in metres, default
/// resolution 10 µm (a linear encoder, or a potentiometer read by a 12-bit
/// ADC over about 40 mm).

#include <cstdint>

#include "controllers/quantizing_sensor.h"

namespace smasim::controllers {

struct PositionSensorOptions {
  double resolution_m = 1e-5;  ///< q [m], ≥ 0; 0 means no quantization
  double noise_std_m = 0.0;    ///< σ [m], ≥ 0; 0 means no noise
  std::uint64_t seed = 1;      ///< seed of the noise generator (record it with the run)
};

/// measure(true displacement [m]) → sample [m].
class PositionSensor : public QuantizingSensor {
 public:
  /// Throws std::invalid_argument for a negative or non-finite q or σ.
  explicit PositionSensor(const PositionSensorOptions& options = {})
      : QuantizingSensor(options.resolution_m, options.noise_std_m, options.seed, "sensor resolution_m",
                         "sensor noise_std_m"),
        options_(options) {}

  const PositionSensorOptions& options() const { return options_; }

 private:
  PositionSensorOptions options_;
};

}  // namespace smasim::controllers
