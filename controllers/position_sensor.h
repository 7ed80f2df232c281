#pragma once
/// The displacement sensor of a closed loop on a linear load (slider or
/// dead weight, models/load.h), sampled by the caller at t_k = kL: the
/// angle sensor's rule (controllers/angle_sensor.h) on the displacement x,
///
///     measured = q · round((x_true + n) / q),   n ~ N(0, σ²) when σ > 0, else n = 0
///
/// with q in metres (default 10 µm, a linear encoder or a potentiometer
/// read by a 12-bit ADC over about 40 mm). The noise is drawn as the angle
/// sensor draws it (std::mt19937_64 seeded with `seed`, only when σ > 0).

#include <cstdint>
#include <random>

namespace smasim::controllers {

struct PositionSensorOptions {
  double resolution_m = 1e-5;  ///< q [m], ≥ 0; 0 means no quantization
  double noise_std_m = 0.0;    ///< σ [m], ≥ 0; 0 means no noise
  std::uint64_t seed = 1;      ///< seed of the noise generator (record it with the run)
};

class PositionSensor {
 public:
  /// Throws std::invalid_argument for a negative or non-finite q or σ.
  explicit PositionSensor(const PositionSensorOptions& options = {});

  /// One sample [m] of the true displacement [m]. Each call with σ > 0
  /// draws one normal variate.
  double measure(double true_displacement_m);

  const PositionSensorOptions& options() const { return options_; }
  /// Normal variates drawn since construction (0 for a noise-free sensor).
  std::uint64_t noise_draws() const { return draws_; }

 private:
  PositionSensorOptions options_;
  std::mt19937_64 engine_;
  std::normal_distribution<double> noise_;
  std::uint64_t draws_ = 0;
};

}  // namespace smasim::controllers
