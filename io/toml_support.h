#pragma once
/// Shared pieces of smasim's TOML readers (parameter and scenario files):
/// reading a file with clear errors, parsing, and describing values in
/// messages. Every reader reports problems as `<file>: <key>: <allowed>, got <value>`.

#include <toml.hpp>

#include <cstddef>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "io/input_error.h"
#include "io/toml_prescan.h"

namespace smasim::io {

/// toml11 value with ordered tables, so that problems are reported in a
/// reproducible (alphabetical) order.
using TomlValue = toml::basic_value<toml::discard_comments, std::map, std::vector>;

/// TOML input (parameter, scenario, gain, fit and dataset-description
/// files) above this size is refused. toml11 3.7.1 needs about 40 bytes of
/// memory per byte of text (some 330 bytes a value) and about 8 µs a value
/// (measured: 4 MiB of numbers, one to a line: 160 MB, 2.3 s); 4 MiB still
/// holds a profile of some 200 000 points, and the shipped files are below
/// 10 kB. (64 MiB would be 2.6 GB and minutes of parsing.)
inline constexpr std::size_t kMaxTomlFileBytes = std::size_t{4} << 20;

/// Lines of TOML input longer than this are refused: toml11 3.7.1 scans the
/// rest of the line for comments at every value, so that its time grows with
/// the square of a line's length (measured: an array of 80 000 numbers on one
/// 1 MB line, 53 s). 4 MiB in lines of this length parse in about 13 s, and
/// a line of 16 KiB holds some 1500 numbers; longer arrays can be written
/// over several lines.
inline constexpr std::size_t kMaxTomlLineBytes = std::size_t{16} << 10;

/// InputError `<file>: cannot be read: ...` unless `path` names a regular
/// file (symbolic links followed): missing, a directory, or "not a regular
/// file (character device)", FIFO, block device or socket. Such files never
/// end (/dev/zero) or block the reader (a FIFO without a writer).
void require_regular_file(const std::filesystem::path& path);

/// The whole text of an input file. InputError naming the file when it is
/// not a regular file (see require_regular_file), cannot be opened or read,
/// or holds more than `max_bytes`.
std::string read_input_file(const std::filesystem::path& path, std::size_t max_bytes = kMaxTomlFileBytes);

/// Parses TOML text. Before toml11 sees it, the text must be at most
/// kMaxTomlFileBytes, well-formed UTF-8 (io/utf8.h; toml11 reads past its
/// buffer on some malformed UTF-8) and in lines of at most
/// kMaxTomlLineBytes, nested at most kMaxTomlNestingDepth levels deep and
/// free of binary integers toml11 overflows on (io/toml_prescan.h);
/// InputError `<source>: line L, column C: ...` or `<source>: line L: ...`
/// otherwise, and with toml11's line information when it is not valid TOML.
/// After toml11, every number must be one its type can hold as written:
/// toml11 reads `1e400` as DBL_MAX, a 20-digit integer as INT64_MAX and
/// `1e-400` as 0 without a word; InputError `<source>: <key>: must be ...,
/// got 1e400 (line L)` for each (`inf` and `nan` are left to the readers'
/// ranges, which are finite).
TomlValue parse_toml(const std::string& text, const std::string& source_name);

/// The text of a value as its file wrote it (`1e400`, `0x_FF`, `[1, 2]`
/// up to the end of its first line), for "got ..." in messages; "" for a
/// value not read from text.
std::string written_text(const TomlValue& v);

/// What a value is, for "got ..." in messages ("a string \"abc\"", "a table").
std::string describe(const TomlValue& v);

/// Shortest text that reads back as the same double, always a TOML float.
std::string format_float(double value);

/// Lines joined with '\n'.
std::string join(const std::vector<std::string>& lines);

}  // namespace smasim::io
