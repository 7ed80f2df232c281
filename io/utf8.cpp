#include "io/utf8.h"

#include <array>
#include <cstdio>

namespace smasim::io {

namespace {

bool is_continuation(unsigned char c) { return (c & 0xC0u) == 0x80u; }

}  // namespace

std::optional<Utf8Problem> find_invalid_utf8(std::string_view text) {
  // RFC 3629 §4: the lead byte gives the sequence length; each form has a
  // smallest code point, below which a shorter form exists (overlong).
  static constexpr std::array<std::string_view, 5> kTruncated{
      "", "", "truncated 2-byte sequence", "truncated 3-byte sequence", "truncated 4-byte sequence"};
  static constexpr std::array<std::string_view, 5> kTruncatedAtEnd{
      "", "", "truncated 2-byte sequence at the end of the text",
      "truncated 3-byte sequence at the end of the text",
      "truncated 4-byte sequence at the end of the text"};
  const std::size_t n = text.size();
  std::size_t i = 0;
  while (i < n) {
    const auto lead = static_cast<unsigned char>(text[i]);
    if (lead < 0x80u) {
      ++i;
      continue;
    }
    std::size_t length = 0;
    char32_t smallest = 0;
    char32_t code = 0;
    if (is_continuation(lead)) {
      return Utf8Problem{i, 1, "continuation byte without a lead byte"};
    } else if ((lead & 0xE0u) == 0xC0u) {
      length = 2, smallest = 0x80, code = lead & 0x1Fu;
    } else if ((lead & 0xF0u) == 0xE0u) {
      length = 3, smallest = 0x800, code = lead & 0x0Fu;
    } else if ((lead & 0xF8u) == 0xF0u) {
      length = 4, smallest = 0x10000, code = lead & 0x07u;
    } else {
      return Utf8Problem{i, 1, "byte F8-FF, which never occurs in UTF-8"};
    }
    for (std::size_t k = 1; k < length; ++k) {
      if (i + k == n) return Utf8Problem{i, k, kTruncatedAtEnd[length]};
      const auto c = static_cast<unsigned char>(text[i + k]);
      if (!is_continuation(c)) return Utf8Problem{i, k + 1, kTruncated[length]};
      code = (code << 6) | (c & 0x3Fu);
    }
    if (code < smallest) return Utf8Problem{i, length, "overlong form (a shorter encoding exists)"};
    if (code >= 0xD800 && code <= 0xDFFF) return Utf8Problem{i, length, "UTF-16 surrogate U+D800-U+DFFF"};
    if (code > 0x10FFFF) return Utf8Problem{i, length, "code point above U+10FFFF"};
    i += length;
  }
  return std::nullopt;
}

std::string utf8_problem_place(std::string_view text, const Utf8Problem& problem) {
  std::size_t line = 1;
  std::size_t column = 1;
  for (std::size_t i = 0; i < problem.offset && i < text.size(); ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c == '\n') {
      ++line;
      column = 1;
    } else if (!is_continuation(c)) {
      ++column;
    }
  }
  return "line " + std::to_string(line) + ", column " + std::to_string(column);
}

std::string utf8_problem_bytes(std::string_view text, const Utf8Problem& problem) {
  std::string out;
  for (std::size_t i = problem.offset; i < problem.offset + problem.length && i < text.size(); ++i) {
    char hex[4];
    std::snprintf(hex, sizeof hex, "%02X", static_cast<unsigned char>(text[i]));
    out += (out.empty() ? "" : " ") + std::string(hex);
  }
  return out;
}

}  // namespace smasim::io
