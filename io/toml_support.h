#pragma once
/// Shared pieces of smasim's TOML readers (parameter and scenario files):
/// reading a file with clear errors, parsing, and describing values in
/// messages. Every reader reports problems as `<file>: <key>: <allowed>, got <value>`.

#include <toml.hpp>

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "io/input_error.h"

namespace smasim::io {

/// toml11 value with ordered tables, so that problems are reported in a
/// reproducible (alphabetical) order.
using TomlValue = toml::basic_value<toml::discard_comments, std::map, std::vector>;

/// The whole text of an input file; InputError naming the file when it is
/// missing, a directory or unreadable.
std::string read_input_file(const std::filesystem::path& path);

/// Parses TOML text. InputError `<source>: line L, column C: not valid UTF-8
/// (...)` when the text is not well-formed UTF-8 (checked first, io/utf8.h;
/// toml11 reads past its buffer on some malformed UTF-8), else with toml11's
/// line information when it is not valid TOML.
TomlValue parse_toml(const std::string& text, const std::string& source_name);

/// What a value is, for "got ..." in messages ("a string \"abc\"", "a table").
std::string describe(const TomlValue& v);

/// Shortest text that reads back as the same double, always a TOML float.
std::string format_float(double value);

/// Lines joined with '\n'.
std::string join(const std::vector<std::string>& lines);

}  // namespace smasim::io
