#pragma once
/// The angle sensor of the closed loop on the rotary load (MODEL.md §2
/// "Angle sensor"), sampled by the caller at t_k = kL: the quantizing
/// sensor (controllers/quantizing_sensor.h) in degrees, default resolution
/// 360°/4096 (a 12-bit encoder).

#include <cstdint>

#include "controllers/quantizing_sensor.h"

namespace smasim::controllers {

struct AngleSensorOptions {
  double resolution_deg = 360.0 / 4096.0;  ///< q [deg], ≥ 0; 0 means no quantization
  double noise_std_deg = 0.0;              ///< σ [deg], ≥ 0; 0 means no noise
  std::uint64_t seed = 1;                  ///< seed of the noise generator (record it with the run)
};

/// measure(true angle [deg]) → sample [deg].
class AngleSensor : public QuantizingSensor {
 public:
  /// Throws std::invalid_argument for a negative or non-finite q or σ.
  explicit AngleSensor(const AngleSensorOptions& options = {})
      : QuantizingSensor(options.resolution_deg, options.noise_std_deg, options.seed, "sensor resolution_deg",
                         "sensor noise_std_deg"),
        options_(options) {}

  const AngleSensorOptions& options() const { return options_; }

 private:
  AngleSensorOptions options_;
};

}  // namespace smasim::controllers
