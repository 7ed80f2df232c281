#pragma once
/// The shortest-round-trip number formatting of models/ and the libraries
/// above it: messages quote values with it. io::format_float (TOML floats)
/// and controllers/option_checks.h write the same two lines out, since
/// io/ uses no model code and controllers/ nothing but the standard library
/// (ARCHITECTURE.md).

#include <charconv>
#include <string>
#include <system_error>

namespace smasim::models {

/// The shortest text that reads back as the same double: "0.55", "1e-06",
/// "150", "inf", "nan" (std::to_chars without a format; std::to_string's
/// "%f" would print 1e-8 as "0.000000").
inline std::string format_number(double x) {
  char buffer[32];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, x);
  return ec == std::errc() ? std::string(buffer, end) : std::string("?");
}

}  // namespace smasim::models
