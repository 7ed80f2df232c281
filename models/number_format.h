#pragma once
/// Numbers in error messages: the shortest text that reads back as the
/// same double ("45.4", "1e-07"), not std::to_string's fixed six decimals
/// ("0.000000" for 1e-7).

#include <charconv>
#include <string>

namespace smasim::models {

inline std::string format_number(double x) {
  char buffer[32];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, x);
  return ec == std::errc() ? std::string(buffer, end) : std::string("?");
}

}  // namespace smasim::models
