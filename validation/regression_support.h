#pragma once
/// Small helpers shared by the regression stages (regression_*.cpp); not
/// part of the interface.

#include <cmath>
#include <iomanip>
#include <limits>
#include <numeric>
#include <span>
#include <sstream>
#include <string>

namespace smasim::validation::detail {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

inline std::string fixed(double v, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

inline std::string general(double v, int digits = 6) {
  std::ostringstream s;
  s << std::setprecision(digits) << v;
  return s.str();
}

inline double mean(std::span<const double> v) {
  return v.empty() ? kNaN : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

}  // namespace smasim::validation::detail
