#pragma once
/// Option validation shared by the controllers' constructors (internal).
/// Options are checked once, when a controller is built from a scenario,
/// so a bad value fails with its name instead of producing NaN later.

#include <charconv>
#include <cmath>
#include <stdexcept>
#include <string>

namespace smasim::controllers::detail {

/// The shortest text that reads back as `value` (std::to_string's "%f"
/// prints 1e-8 as "0.000000"). A copy of models::format_number
/// (models/number_format.h), kept on purpose: controllers/ may use nothing but
/// the standard library (ARCHITECTURE.md), so it cannot include models/.
inline std::string format_number(double value) {
  char text[32];
  const auto [end, ec] = std::to_chars(text, text + sizeof text, value);
  return ec == std::errc() ? std::string(text, end) : std::string("?");
}

inline void require_positive(double value, const char* what) {
  if (!(value > 0) || !std::isfinite(value))
    throw std::invalid_argument(std::string(what) + " must be positive and finite, got " +
                                format_number(value));
}

inline void require_non_negative(double value, const char* what) {
  if (!(value >= 0) || !std::isfinite(value))
    throw std::invalid_argument(std::string(what) + " must be non-negative and finite, got " +
                                format_number(value));
}

inline void require_finite(double value, const char* what) {
  if (!std::isfinite(value))
    throw std::invalid_argument(std::string(what) + " must be finite, got " +
                                format_number(value));
}

}  // namespace smasim::controllers::detail
