/// The pre-scan of TOML text before toml11 (see the header for why).

#include "io/toml_prescan.h"

#include <cstdint>
#include <vector>

namespace smasim::io {

namespace {

/// What made a level of nesting, for messages.
enum class Construct { array, inline_table, dotted_key, table_header };

std::string_view name(Construct c) {
  switch (c) {
    case Construct::array: return "an array";
    case Construct::inline_table: return "an inline table";
    case Construct::dotted_key: return "a dotted key";
    case Construct::table_header: return "a table header";
  }
  return "?";
}

/// One open bracket: the depth of the container it opened, and whether it
/// is an inline table (else an array).
struct Frame {
  std::uint32_t depth;
  bool table;
};

/// Walks the text once. Depth counts containers from the top-level table
/// (0): a key `a.b = ...` in a table at depth D nests `a` at D + 1 and puts
/// its value at D + 2; an array value at depth D holds its elements at D + 1.
class Scanner {
 public:
  Scanner(std::string_view text, std::size_t max_depth) : text_(text), max_depth_(max_depth) {}

  std::optional<TomlPrescanProblem> run() {
    while (i_ < text_.size()) {
      const char c = text_[i_];
      if (c == '\n') {
        newline(i_ + 1);
        if (stack_.empty()) start_line();
        ++i_;
        continue;
      }
      if (c == ' ' || c == '\t' || c == '\r') {
        ++i_;
        continue;
      }
      if (c == '#') {  // a comment, to the end of the line
        while (i_ < text_.size() && text_[i_] != '\n') ++i_;
        continue;
      }
      const bool first_on_line = line_start_;
      line_start_ = false;
      if (c == '"' || c == '\'') {
        skip_string();
        continue;
      }
      if (first_on_line && stack_.empty() && c == '[') {
        table_header();
        continue;
      }
      if (in_key_) {
        key_character(c);
      } else {
        value_character(c);
      }
      if (binary_problem_) break;
      ++i_;
    }
    if (binary_problem_) return binary_problem_;
    if (!deepest_place_) return std::nullopt;
    TomlPrescanProblem p = *deepest_place_;
    p.message = "at most " + std::to_string(max_depth_) +
                " levels of nesting allowed (arrays, inline tables, dotted keys and table headers "
                "count together; smasim's files need at most 4), got " +
                std::string(name(first_construct_)) + " at level " + std::to_string(first_depth_) +
                " here, and " + std::to_string(max_depth_seen_) + " levels at the deepest";
    return p;
  }

 private:
  void newline(std::size_t next) {
    ++line_;
    line_begin_ = next;
  }

  /// A new line at the top level: a key (or a table header) comes next.
  void start_line() {
    line_start_ = true;
    in_key_ = true;
    key_base_ = table_depth_;
    key_dots_ = 0;
  }

  TomlPrescanProblem here(std::size_t at) const {
    TomlPrescanProblem p;
    p.line = line_;
    // Columns in code points: count the bytes that start one.
    p.column = 1;
    for (std::size_t k = line_begin_; k < at && k < text_.size(); ++k)
      if ((static_cast<unsigned char>(text_[k]) & 0xC0) != 0x80) ++p.column;
    return p;
  }

  /// Records that a container of kind `c` sits at `depth` (position i_).
  void reach(std::size_t depth, Construct c) {
    if (depth > max_depth_seen_) max_depth_seen_ = depth;
    if (depth > max_depth_ && !deepest_place_) {
      deepest_place_ = here(i_);
      first_construct_ = c;
      first_depth_ = depth;
    }
  }

  /// `[a.b]` or `[[a.b]]` at the start of a top-level line: sets the depth
  /// of the table that the following keys go into. Leaves i_ after the
  /// first ']' (a second one, of `]]`, closes nothing), or at the end of
  /// the line when there is none (not TOML; toml11 stops there).
  void table_header() {
    const std::size_t open = i_;
    ++i_;
    const bool array_of_tables = i_ < text_.size() && text_[i_] == '[';
    if (array_of_tables) ++i_;
    std::size_t dots = 0;
    while (i_ < text_.size() && text_[i_] != '\n' && text_[i_] != ']') {
      const char c = text_[i_];
      if (c == '"' || c == '\'') {
        skip_string();
        continue;
      }
      if (c == '#') break;  // not TOML inside a header; the comment ends the line
      if (c == '.') ++dots;
      ++i_;
    }
    if (i_ < text_.size() && text_[i_] == ']') ++i_;
    table_depth_ = dots + 1 + (array_of_tables ? 1 : 0);
    const std::size_t at = i_;
    i_ = open;
    reach(table_depth_, Construct::table_header);
    i_ = at;
    // Anything else on the line is not TOML; count its brackets all the same.
    in_key_ = false;
    value_depth_ = table_depth_ + 1;
  }

  void key_character(char c) {
    switch (c) {
      case '.':
        ++key_dots_;
        reach(key_base_ + key_dots_, Construct::dotted_key);
        break;
      case '=':
        in_key_ = false;
        value_depth_ = key_base_ + key_dots_ + 1;
        break;
      case '[':
      case '{':  // not TOML in a key: counted as if a value began here
        value_depth_ = key_base_ + key_dots_ + 1;
        open(c == '{');
        break;
      case ']':
      case '}': close(); break;  // `{}` or `{ a = 1, }`
      case ',': key_dots_ = 0; break;
      default: break;
    }
  }

  void value_character(char c) {
    switch (c) {
      case '[': open(false); break;
      case '{': open(true); break;
      case ']':
      case '}': close(); break;
      case ',':
        if (!stack_.empty()) {
          if (stack_.back().table) {
            in_key_ = true;
            key_base_ = stack_.back().depth;
            key_dots_ = 0;
          } else {
            value_depth_ = stack_.back().depth + 1;
          }
        }
        break;
      case '0': binary_integer(); break;
      default: break;
    }
  }

  void open(bool table) {
    const std::size_t depth = value_depth_;
    reach(depth, table ? Construct::inline_table : Construct::array);
    stack_.push_back({static_cast<std::uint32_t>(depth), table});
    if (table) {
      in_key_ = true;
      key_base_ = depth;
      key_dots_ = 0;
    } else {
      value_depth_ = depth + 1;
    }
  }

  /// A closing bracket. A mismatched one is a syntax error where toml11
  /// stops, so which frame it pops does not matter.
  void close() {
    if (!stack_.empty()) stack_.pop_back();
    in_key_ = false;
    if (!stack_.empty() && !stack_.back().table) value_depth_ = stack_.back().depth + 1;
  }

  /// At a '0' in a value: a binary integer `0b...` whose digits (not
  /// counting '_') exceed kMaxTomlBinaryDigits is a problem.
  void binary_integer() {
    if (i_ > 0) {
      const char before = text_[i_ - 1];
      const bool part_of_token = (before >= '0' && before <= '9') || (before >= 'a' && before <= 'z') ||
                                 (before >= 'A' && before <= 'Z') || before == '_' || before == '.' ||
                                 before == '+' || before == '-' || before == ':';
      if (part_of_token) return;
    }
    if (i_ + 1 >= text_.size() || text_[i_ + 1] != 'b') return;
    std::size_t digits = 0;
    std::size_t k = i_ + 2;
    for (; k < text_.size() && (text_[k] == '0' || text_[k] == '1' || text_[k] == '_'); ++k)
      if (text_[k] != '_') ++digits;
    if (digits > kMaxTomlBinaryDigits) {
      TomlPrescanProblem p = here(i_);
      p.message = "binary integers of at most " + std::to_string(kMaxTomlBinaryDigits) +
                  " digits allowed (toml11 overflows on longer ones; write larger values in decimal "
                  "or hexadecimal), got " + std::to_string(digits) + " digits";
      binary_problem_ = p;
    }
  }

  /// Leaves i_ after the string that starts at i_ (its quote), or at the
  /// newline that ends an unterminated single-line string, or at the end.
  void skip_string() {
    const char quote = text_[i_];
    const bool basic = quote == '"';
    if (text_.compare(i_, 3, std::string(3, quote)) == 0) {
      i_ += 3;
      while (i_ < text_.size()) {
        const char c = text_[i_];
        if (basic && c == '\\') {
          if (i_ + 1 < text_.size() && text_[i_ + 1] == '\n') newline(i_ + 2);
          i_ += 2;
          continue;
        }
        if (c == '\n') newline(i_ + 1);
        if (c == quote && text_.compare(i_, 3, std::string(3, quote)) == 0) {
          // toml11 takes 3 to 5 quotes as the end: 1 or 2 belong to the string.
          i_ += 3;
          for (int extra = 0; extra < 2 && i_ < text_.size() && text_[i_] == quote; ++extra) ++i_;
          return;
        }
        ++i_;
      }
      return;
    }
    ++i_;
    while (i_ < text_.size() && text_[i_] != '\n') {
      const char c = text_[i_];
      if (basic && c == '\\') {
        // An escape takes the next character, unless that ends the line.
        i_ += (i_ + 1 < text_.size() && text_[i_ + 1] != '\n') ? 2 : 1;
        continue;
      }
      ++i_;
      if (c == quote) return;
    }
  }

  std::string_view text_;
  std::size_t max_depth_;
  std::size_t i_ = 0;
  std::size_t line_ = 1;
  std::size_t line_begin_ = 0;
  bool line_start_ = true;
  bool in_key_ = true;
  std::size_t table_depth_ = 0;  ///< of the table the last header opened
  std::size_t key_base_ = 0;     ///< depth of the table the current key is in
  std::size_t key_dots_ = 0;     ///< dots in the current key so far
  std::size_t value_depth_ = 0;  ///< depth the next value would have
  std::vector<Frame> stack_;
  std::size_t max_depth_seen_ = 0;
  std::optional<TomlPrescanProblem> deepest_place_;
  Construct first_construct_ = Construct::array;
  std::size_t first_depth_ = 0;
  std::optional<TomlPrescanProblem> binary_problem_;
};

}  // namespace

std::optional<TomlPrescanProblem> prescan_toml(std::string_view text, std::size_t max_depth) {
  return Scanner(text, max_depth).run();
}

}  // namespace smasim::io
