#include "solver/hidden_crossing.h"

#include <boost/math/tools/minima.hpp>

#include <cstdint>

namespace smasim::solver {

std::string_view to_string(DoubleCrossingCheck check) {
  switch (check) {
    case DoubleCrossingCheck::locate: return "locate";
    case DoubleCrossingCheck::warn: return "warn";
    case DoubleCrossingCheck::off: return "off";
  }
  return "?";
}

bool may_hide_crossing(double g_a, double dg_a, double g_b, double dg_b) {
  if (g_a == 0.0 || g_b == 0.0 || (g_a > 0.0) != (g_b > 0.0)) return false;
  return g_a * dg_a < 0.0 && g_b * dg_b > 0.0;
}

namespace {
/// Leaves Brent's iteration at the first evaluation that crossed.
struct Crossed {
  double offset, value;
};
}  // namespace

ClosestApproach closest_approach(const std::function<double(double)>& g_at_offset, double span,
                                 int side) {
  ClosestApproach result;
  auto distance = [&](double offset) {
    const double g = g_at_offset(offset);
    ++result.evaluations;
    if (side * g <= 0.0) throw Crossed{offset, g};
    return side * g;
  };
  // 2^-24 of the offset: the extremum's abscissa to about √ε, the best a
  // minimiser can do (the function is flat there), and 40 evaluations at
  // most — the search runs only on the rare steps that pass
  // may_hide_crossing.
  constexpr int kBits = 24;
  std::uintmax_t max_iterations = 40;
  try {
    const auto [offset, d] =
        boost::math::tools::brent_find_minima(distance, 0.0, span, kBits, max_iterations);
    result.offset = offset;
    result.value = side * d;
  } catch (const Crossed& c) {
    result.crossed = true;
    result.offset = c.offset;
    result.value = c.value;
  }
  return result;
}

}  // namespace smasim::solver
