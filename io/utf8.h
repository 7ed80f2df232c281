#pragma once
/// Well-formed UTF-8 (RFC 3629 §3–4), checked before text reaches toml11.
///
/// Why smasim checks this itself: toml11 3.7.1 (Debian 12's libtoml11-dev)
/// reads past the end of its buffer when a literal ('…') string or key holds
/// a truncated UTF-8 sequence, e.g. the 3 bytes 27 CF 27 (upstream
/// ToruNiina/toml11#199; reproducers in tests/fuzz/known_crashes/). TOML
/// files must be UTF-8 anyway (TOML 1.0), so rejecting malformed text first
/// costs a valid file nothing and gives the user the line and column of the
/// bad byte instead of a meaningless toml11 message or a crash.

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace smasim::io {

/// Where and why a text stops being well-formed UTF-8.
struct Utf8Problem {
  std::size_t offset = 0;  ///< byte offset of the lead byte of the bad sequence
  std::size_t length = 1;  ///< bytes of the bad sequence, up to and including the byte that breaks it
  std::string_view reason;  ///< e.g. "truncated 2-byte sequence", "UTF-16 surrogate"
};

/// The first malformed sequence of `text`, or nullopt when `text` is
/// well-formed UTF-8: every code point in its shortest form (no overlong
/// encodings, hence no C0, C1 lead bytes), none in the surrogate range
/// U+D800–U+DFFF, none above U+10FFFF (no F5–FF lead bytes), no sequence cut
/// short by another byte or by the end of the text. U+0000 is well-formed.
std::optional<Utf8Problem> find_invalid_utf8(std::string_view text);

/// Whether `text` is well-formed UTF-8 (see find_invalid_utf8).
inline bool valid_utf8(std::string_view text) { return !find_invalid_utf8(text).has_value(); }

/// "line 3, column 7": where the problem starts, as 1-based line and
/// column, the column counted in code points (everything before the problem
/// is well-formed, so this is the column an editor shows).
std::string utf8_problem_place(std::string_view text, const Utf8Problem& problem);

/// The bad sequence's bytes in hex, "CF 27", for "got ..." in messages.
std::string utf8_problem_bytes(std::string_view text, const Utf8Problem& problem);

}  // namespace smasim::io
