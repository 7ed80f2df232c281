#pragma once
/// The sampled sensor of a closed loop, whatever it measures (MODEL.md §2
/// "Angle sensor"; the same rule on a linear load's displacement):
///
///     measured = q · round((y_true + n) / q),   n ~ N(0, σ²) when σ > 0, else n = 0
///
/// with round-half-away-from-zero (std::round), q the resolution (0: no
/// quantization) and σ the noise's standard deviation, both in the unit of
/// y. The noise comes from a std::mt19937_64 seeded with `seed` and
/// std::normal_distribution; it is drawn only when σ > 0, so a noise-free
/// sensor is deterministic and consumes no random numbers. The same seed
/// gives the same sequence with the same standard library (the
/// distribution's algorithm is implementation-defined, the engine is not).
/// AngleSensor (deg) and PositionSensor (m) give it units.

#include <cstdint>
#include <random>

namespace smasim::controllers {

class QuantizingSensor {
 public:
  /// Throws std::invalid_argument for a negative or non-finite q or σ,
  /// naming the option by `resolution_key` / `noise_key`.
  QuantizingSensor(double resolution, double noise_std, std::uint64_t seed, const char* resolution_key,
                   const char* noise_key);

  /// One sample of the true value. Each call with σ > 0 draws one normal variate.
  double measure(double true_value);

  /// Restart the noise sequence from the seed.
  void reset();

  std::uint64_t seed() const { return seed_; }
  /// Normal variates drawn since construction or reset (0 for a noise-free sensor).
  std::uint64_t noise_draws() const { return draws_; }

 private:
  double resolution_;
  double noise_std_;
  std::uint64_t seed_;
  std::mt19937_64 engine_;
  std::normal_distribution<double> noise_;
  std::uint64_t draws_ = 0;
};

}  // namespace smasim::controllers
