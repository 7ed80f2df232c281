#pragma once
/// A light scan of TOML text for what toml11 3.7 (Debian 12's
/// libtoml11-dev) cannot survive, run by io::parse_toml before toml11 sees
/// the text (after the UTF-8 check of io/utf8.h).
///
/// Why: toml11 parses nested values by recursion. Measured, the deepest
/// nesting that still parses (arrays / inline tables): a release build
/// (g++ -O2) 182 / 105 levels with `ulimit -s 256`, about 6000 / 3500 with
/// the usual 8 MiB; scripts/fuzz.sh's build (clang 16, -O2, ASan + UBSan)
/// 68 / 43 at 256 KiB, 140 / 90 at 512 KiB, 1213 / 705 at 8 MiB. Dotted keys
/// and table headers nest tables too (8000 of them overflow as well). A file
/// nested a few thousand levels deep (on one line or over many) ended smasim
/// with SIGSEGV. toml11 also multiplies with signed
/// overflow (undefined behaviour) when it reads a binary integer of 63 or
/// more digits.
///
/// The scan follows TOML's lexical structure just enough to be exact about
/// what counts: strings (basic and literal, single- and multi-line, with
/// escapes) and comments are skipped, so brackets and dots inside them do
/// not count; dots count only in keys (not in floats). Where the text is not
/// valid TOML it errs on the side of counting: toml11 stops at the first
/// syntax error, so what follows it is never parsed.

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace smasim::io {

/// Deepest nesting of TOML containers parse_toml accepts: tables and
/// arrays, whether made by a table header (`[a.b]` is 2 levels, `[[a]]` 2:
/// the array and its table), a dotted key (`a.b.c = 1` nests 2 tables) or
/// an inline table or array value, counted together from the top-level
/// table (depth 0). smasim's own files need at most 4 (a dataset
/// description's `[[tests]] columns = { temperature = { ... } }`); 16 leaves
/// room and stays well below where toml11 overflows a 256 KiB stack: 105
/// levels in a release build, 43 in the sanitizer build that scripts/fuzz.sh
/// runs with that stack.
inline constexpr std::size_t kMaxTomlNestingDepth = 16;

/// Binary integers (`0b...`) with more digits than this are refused:
/// toml11 3.7 overflows a signed 64-bit integer (undefined behaviour) at the
/// 63rd digit, leading zeros included. 62 binary digits hold every value
/// below 2^62; larger values can be written in decimal or hexadecimal.
inline constexpr std::size_t kMaxTomlBinaryDigits = 62;

/// What the scan found wrong, at the first place it went wrong.
struct TomlPrescanProblem {
  std::size_t line = 1;    ///< 1-based
  std::size_t column = 1;  ///< 1-based, in code points
  std::string message;     ///< "at most 16 levels of nesting allowed ..., got ..."
};

/// The first problem of `text` (which must be well-formed UTF-8 for the
/// column to be right): nesting deeper than `max_depth` (the message names
/// the construct that went too deep there, the limit, and the deepest
/// nesting of the whole text), or a binary integer longer than
/// kMaxTomlBinaryDigits digits. nullopt when there is none.
std::optional<TomlPrescanProblem> prescan_toml(std::string_view text,
                                               std::size_t max_depth = kMaxTomlNestingDepth);

}  // namespace smasim::io
