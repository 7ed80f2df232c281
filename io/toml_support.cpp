#include "io/toml_support.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cfloat>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <limits>
#include <optional>
#include <string_view>
#include <sstream>
#include <system_error>

#include "io/toml_prescan.h"
#include "io/utf8.h"

namespace smasim::io {

namespace {

/// What a file that is not a regular one is, for "not a regular file (...)".
std::string file_type(mode_t mode) {
  if (S_ISCHR(mode)) return "character device";
  if (S_ISBLK(mode)) return "block device";
  if (S_ISFIFO(mode)) return "FIFO";
  if (S_ISSOCK(mode)) return "socket";
  return "not a plain file";
}

/// "4194304 bytes (4 MiB)", "16384 bytes (16 KiB)", "10 bytes".
std::string bytes_limit(std::size_t max_bytes) {
  std::string text = std::to_string(max_bytes) + " bytes";
  if (max_bytes >= (1u << 20) && max_bytes % (1u << 20) == 0)
    text += " (" + std::to_string(max_bytes >> 20) + " MiB)";
  else if (max_bytes >= (1u << 10) && max_bytes % (1u << 10) == 0)
    text += " (" + std::to_string(max_bytes >> 10) + " KiB)";
  return text;
}

/// Closes a POSIX descriptor on every way out.
struct Descriptor {
  int fd = -1;
  ~Descriptor() {
    if (fd >= 0) ::close(fd);
  }
};

/// The power of ten of the leading digit of a decimal float written
/// `digits[.digits][e[+-]digits]` (no sign, no '_'): 2 for "123.4", -4 for
/// "0.00012", 8 for "1.5e8"; saturates far beyond any double's range.
long decimal_exponent(std::string_view text) {
  const std::size_t e = text.find_first_of("eE");
  const std::string_view mantissa = text.substr(0, e);
  long exponent = 0;
  if (e != std::string_view::npos) {
    std::string_view power = text.substr(e + 1);
    const bool negative = !power.empty() && power.front() == '-';
    if (!power.empty() && (power.front() == '-' || power.front() == '+')) power.remove_prefix(1);
    for (const char c : power) exponent = std::min(exponent * 10 + (c - '0'), 1L << 40);
    if (negative) exponent = -exponent;
  }
  const std::size_t point = std::min(mantissa.find('.'), mantissa.size());
  const std::size_t first = mantissa.find_first_not_of("0.");
  if (first == std::string_view::npos) return exponent;  // zero: no leading digit
  const long leading = first < point ? static_cast<long>(point - first) - 1 : -static_cast<long>(first - point);
  return leading + exponent;
}

/// What is wrong with a number whose token, as written, its type cannot
/// hold (toml11 has stored DBL_MAX, 0 or INT64_MAX/MIN instead); nullopt
/// for every other value, `inf` and `nan` included.
std::optional<std::string> number_out_of_range(const TomlValue& v) {
  if (!v.is_integer() && !v.is_floating()) return std::nullopt;
  std::string token;
  for (const char c : written_text(v))
    if (c != '_') token += c;  // TOML's digit separator
  if (token.empty()) return std::nullopt;  // not from a file (a value made in code)
  if (v.is_integer()) {
    int base = 10;
    std::string_view digits = token;
    if (digits.front() == '+') digits.remove_prefix(1);
    if (digits.size() > 2 && digits[0] == '0' && (digits[1] == 'x' || digits[1] == 'o' || digits[1] == 'b')) {
      base = digits[1] == 'x' ? 16 : digits[1] == 'o' ? 8 : 2;
      digits.remove_prefix(2);
    }
    std::int64_t x = 0;
    const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), x, base);
    if (ec != std::errc::result_out_of_range) return std::nullopt;
    return "must be an integer from " + std::to_string(INT64_MIN) + " to " + std::to_string(INT64_MAX) +
           " (TOML integers are 64-bit; a float such as 1e20 is a number too where one is meant), got " +
           written_text(v);
  }
  std::string_view digits = token;
  if (digits.front() == '+' || digits.front() == '-') digits.remove_prefix(1);
  if (digits == "inf" || digits == "nan") return std::nullopt;  // what a reader's range allows
  double x = 0.0;
  const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), x);
  if (ec != std::errc::result_out_of_range) return std::nullopt;
  // Out of range either way: too large when its magnitude is at least 1.
  if (decimal_exponent(digits) >= 0)
    return "must be a number a double can hold (magnitude at most " + format_float(DBL_MAX) + "), got " +
           written_text(v);
  return "must be 0 or a number a double can hold (magnitude at least " +
         format_float(std::numeric_limits<double>::denorm_min()) + "), got " + written_text(v) +
         ", which would become 0";
}

/// Appends a problem for every number of `v` (and of its arrays and tables)
/// that toml11 read out of range; counts those beyond kMaxNumberProblems.
void check_numbers(const TomlValue& v, const std::string& key, const std::string& source,
                   std::vector<std::string>& problems, std::size_t& more) {
  constexpr std::size_t kMaxNumberProblems = 20;
  if (v.is_array()) {
    const auto& array = v.as_array();
    for (std::size_t i = 0; i < array.size(); ++i)
      check_numbers(array[i], key + "[" + std::to_string(i) + "]", source, problems, more);
  } else if (v.is_table()) {
    // Recursion is bounded: prescan_toml limits the nesting depth.
    for (const auto& [name, value] : v.as_table())
      check_numbers(value, key.empty() ? name : key + "." + name, source, problems, more);
  } else if (const auto problem = number_out_of_range(v)) {
    if (problems.size() < kMaxNumberProblems)
      problems.push_back(input_problem(source, key, *problem + " (line " + std::to_string(v.location().line()) + ")"));
    else
      ++more;
  }
}

}  // namespace

void require_regular_file(const std::filesystem::path& path) {
  const std::string source = path.string();
  struct stat st {};
  if (::stat(source.c_str(), &st) != 0) {
    const int error = errno;
    throw InputError(input_problem(
        source, "", error == ENOENT || error == ENOTDIR ? "cannot be read: no such file"
                                                        : "cannot be read: " + std::string(std::strerror(error))));
  }
  if (S_ISDIR(st.st_mode)) throw InputError(input_problem(source, "", "cannot be read: is a directory"));
  if (!S_ISREG(st.st_mode))
    throw InputError(input_problem(source, "", "cannot be read: not a regular file (" + file_type(st.st_mode) + ")"));
}

std::string read_input_file(const std::filesystem::path& path, std::size_t max_bytes) {
  const std::string source = path.string();
  auto refuse = [&](const std::string& why) { return InputError(input_problem(source, "", why)); };
  // Checked before opening: opening a device can have effects of its own
  // (a tape rewinds) and opening a FIFO waits for a writer.
  require_regular_file(path);
  // Checked again on the open descriptor, in case the name now points
  // elsewhere; O_NONBLOCK so that a FIFO put there meanwhile does not block.
  Descriptor file{::open(source.c_str(), O_RDONLY | O_CLOEXEC | O_NOCTTY | O_NONBLOCK)};
  if (file.fd < 0) throw refuse("cannot be opened for reading: " + std::string(std::strerror(errno)));
  struct stat st {};
  if (::fstat(file.fd, &st) != 0) throw refuse("read error: " + std::string(std::strerror(errno)));
  if (!S_ISREG(st.st_mode))
    throw refuse("cannot be read: not a regular file (" + file_type(st.st_mode) + ")");
  if (static_cast<std::uintmax_t>(st.st_size) > max_bytes)
    throw refuse("cannot be read: at most " + bytes_limit(max_bytes) + " allowed, got " +
                 std::to_string(st.st_size) + " bytes");
  // Read to the end, not to st_size: files in /proc report size 0, and a
  // file can grow while it is read; the limit holds either way.
  std::string text;
  text.reserve(static_cast<std::size_t>(st.st_size));
  std::array<char, 1 << 16> buffer;
  for (;;) {
    const ssize_t n = ::read(file.fd, buffer.data(), buffer.size());
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw refuse("read error: " + std::string(std::strerror(errno)));
    if (n == 0) break;
    if (text.size() + static_cast<std::size_t>(n) > max_bytes)
      throw refuse("cannot be read: at most " + bytes_limit(max_bytes) + " allowed, got more");
    text.append(buffer.data(), static_cast<std::size_t>(n));
  }
  return text;
}

TomlValue parse_toml(const std::string& text, const std::string& source_name) {
  // Before toml11, which reads past its buffer on some malformed UTF-8
  // (io/utf8.h), and whose time and memory grow with the size of the text
  // and with the square of the length of a line (toml_support.h).
  if (text.size() > kMaxTomlFileBytes)
    throw InputError(input_problem(source_name, "", "at most " + bytes_limit(kMaxTomlFileBytes) +
                                                        " of TOML allowed, got " + std::to_string(text.size()) +
                                                        " bytes"));
  if (const auto bad = find_invalid_utf8(text))
    throw InputError(input_problem(source_name, utf8_problem_place(text, *bad),
                                   "not valid UTF-8 (" + std::string(bad->reason) +
                                       "); TOML files must be UTF-8, got the bytes " +
                                       utf8_problem_bytes(text, *bad)));
  std::size_t line = 1;
  for (std::size_t begin = 0; begin < text.size(); ++line) {
    const std::size_t end = std::min(text.find('\n', begin), text.size());
    if (end - begin > kMaxTomlLineBytes)
      throw InputError(input_problem(
          source_name, "line " + std::to_string(line),
          "at most " + bytes_limit(kMaxTomlLineBytes) +
              " a line allowed (toml11 is slow on long lines; write long arrays over several lines), got " +
              std::to_string(end - begin) + " bytes"));
    begin = end + 1;
  }
  // toml11 overflows the stack on deep nesting (io/toml_prescan.h).
  if (const auto problem = prescan_toml(text))
    throw InputError(input_problem(
        source_name, "line " + std::to_string(problem->line) + ", column " + std::to_string(problem->column),
        problem->message));
  TomlValue root;
  try {
    std::istringstream in(text);
    root = toml::parse<toml::discard_comments, std::map, std::vector>(in, source_name);
  } catch (const std::exception& e) {
    // toml11's message already names the file and shows the offending line.
    throw InputError(input_problem(source_name, "", std::string("not valid TOML: ") + e.what()));
  }
  // toml11 clamps numbers out of range (1e400 to DBL_MAX, a 20-digit
  // integer to INT64_MAX) without a word; every reader would then take them.
  std::vector<std::string> problems;
  std::size_t more = 0;
  check_numbers(root, "", source_name, problems, more);
  if (more > 0)
    problems.push_back(input_problem(source_name, "", "... and " + std::to_string(more) +
                                                          " more numbers out of range"));
  if (!problems.empty()) throw InputError(join(problems));
  return root;
}

std::string written_text(const TomlValue& v) {
  // toml11's region of the value, not value::location(): that copies the
  // whole line, at every number of a long array.
  const auto* region = toml::detail::get_region(v);
  if (!region || !region->is_ok()) return "";
  std::string text = region->str();
  return text.substr(0, text.find('\n'));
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
  // The shortest text that reads back as the same double (std::to_chars
  // without a format: "0.55", "1e-06"), as models::format_number quotes
  // values; written out here because io/ uses no model code.
  char buffer[32];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
  std::string text = ec == std::errc() ? std::string(buffer, end) : std::string("?");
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
