#include "simulation/sweep_sampling.h"

#include <cmath>
#include <numbers>

namespace smasim::simulation {

namespace {
std::uint64_t mix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}
}  // namespace

std::uint64_t sweep_draw_bits(std::uint64_t seed, std::uint64_t index, std::uint64_t axis, std::uint64_t draw) {
  return mix64(mix64(mix64(seed) ^ index) ^ (axis << 32 | draw));
}

double open_unit(std::uint64_t bits) { return (static_cast<double>(bits >> 11) + 0.5) * 0x1p-53; }

std::optional<double> sweep_draw(const SweepAxis& a, std::uint64_t seed, std::size_t index, std::size_t axis) {
  const auto u = [&](std::uint64_t draw) { return open_unit(sweep_draw_bits(seed, index, axis, draw)); };
  switch (a.distribution) {
    case SweepDistribution::uniform: return a.low + (a.high - a.low) * u(0);
    case SweepDistribution::log_uniform:
      return std::exp(std::log(a.low) + (std::log(a.high) - std::log(a.low)) * u(0));
    case SweepDistribution::normal:
      for (int j = 0; j < kMaxNormalDraws; ++j) {
        const double z = std::sqrt(-2.0 * std::log(u(2 * j))) * std::cos(2.0 * std::numbers::pi * u(2 * j + 1));
        const double x = a.mean + a.std_dev * z;
        if (x >= a.low && x <= a.high) return x;
      }
      return std::nullopt;
    case SweepDistribution::seed: return std::nullopt;
  }
  return std::nullopt;
}

}  // namespace smasim::simulation
