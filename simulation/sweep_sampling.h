#pragma once
/// The draws of a Monte-Carlo sweep design (simulation/sweep_design.h):
/// stateless, a function of (design seed, case index, axis, draw), so that
/// any case can be drawn alone, on any thread or rank, and case k is the
/// same whatever the number of samples.

#include <cstddef>
#include <cstdint>
#include <optional>

#include "simulation/sweep_design.h"

namespace smasim::simulation {

/// Box–Muller draws of a truncated normal tried before giving up.
inline constexpr int kMaxNormalDraws = 1000;

/// 64 random bits: SplitMix64's finaliser (Steele, Lea & Flood 2014)
/// chained over the four words. The finaliser is a bijection whose output
/// passes BigCrush when fed a counter, so a hash of the counters is as good
/// as a sequential generator here.
std::uint64_t sweep_draw_bits(std::uint64_t seed, std::uint64_t index, std::uint64_t axis, std::uint64_t draw);

/// Uniform on the open interval (0, 1): the top 53 bits, offset by half a unit.
double open_unit(std::uint64_t bits);

/// Axis `axis`'s value in case `index`: uniform on [low, high]; log_uniform
/// (log uniform on [log low, log high]); normal (mean, std_dev) by
/// Box–Muller, redrawn until in [low, high] (nullopt after kMaxNormalDraws
/// tries); nullopt for `seed` axes (integers: sweep_design.cpp).
std::optional<double> sweep_draw(const SweepAxis& a, std::uint64_t seed, std::size_t index, std::size_t axis);

}  // namespace smasim::simulation
