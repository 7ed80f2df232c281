#include "io/toml_support.h"

#include <charconv>
#include <fstream>
#include <sstream>
#include <system_error>

#include "io/utf8.h"

namespace smasim::io {

std::string read_input_file(const std::filesystem::path& path) {
  const std::string source = path.string();
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (!std::filesystem::exists(status))
    throw InputError(input_problem(source, "", "cannot be read: no such file"));
  if (std::filesystem::is_directory(status))
    throw InputError(input_problem(source, "", "cannot be read: is a directory"));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(input_problem(source, "", "cannot be opened for reading"));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw InputError(input_problem(source, "", "read error"));
  return text.str();
}

TomlValue parse_toml(const std::string& text, const std::string& source_name) {
  // Before toml11, which reads past its buffer on some malformed UTF-8 (io/utf8.h).
  if (const auto bad = find_invalid_utf8(text))
    throw InputError(input_problem(source_name, utf8_problem_place(text, *bad),
                                   "not valid UTF-8 (" + std::string(bad->reason) +
                                       "); TOML files must be UTF-8, got the bytes " +
                                       utf8_problem_bytes(text, *bad)));
  try {
    std::istringstream in(text);
    return toml::parse<toml::discard_comments, std::map, std::vector>(in, source_name);
  } catch (const std::exception& e) {
    // toml11's message already names the file and shows the offending line.
    throw InputError(input_problem(source_name, "", std::string("not valid TOML: ") + e.what()));
  }
}

std::string describe(const TomlValue& v) {
  std::string what;
  switch (v.type()) {
    case toml::value_t::boolean: what = "a boolean"; break;
    case toml::value_t::integer: what = "an integer"; break;
    case toml::value_t::floating: what = "a float"; break;
    case toml::value_t::string: what = "a string"; break;
    case toml::value_t::offset_datetime:
    case toml::value_t::local_datetime:
    case toml::value_t::local_date:
    case toml::value_t::local_time: what = "a date/time"; break;
    case toml::value_t::array: return "an array";
    case toml::value_t::table: return "a table";
    case toml::value_t::empty: return "nothing";
  }
  std::ostringstream text;
  text << v;
  return what + " " + text.str();
}

std::string format_float(double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  std::string text(buffer, result.ptr);
  if (text.find_first_of(".eni") == std::string::npos) text += ".0";  // "150" would be an integer
  return text;
}

std::string join(const std::vector<std::string>& lines) {
  std::string out;
  for (const std::string& line : lines) {
    if (!out.empty()) out += '\n';
    out += line;
  }
  return out;
}

}  // namespace smasim::io
