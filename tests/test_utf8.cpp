/// Tests of io/utf8: the UTF-8 check that io::parse_toml runs before toml11
/// (which reads past its buffer on some malformed UTF-8, io/utf8.h). The
/// check is compared with Unicode's table of well-formed byte sequences
/// (Unicode 15, Table 3-7), written here independently, over every string
/// of up to 3 bytes and a sample of 4-byte ones; then each malformed class,
/// the place and bytes reported, and the known toml11 crash inputs.

#include "io/utf8.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "io/input_error.h"
#include "simulation/parameter_file.h"
#include "io/toml_support.h"
#include "simulation/scenario.h"

#ifndef SMASIM_SOURCE_DIR
#error "SMASIM_SOURCE_DIR must name the repository root (tests/CMakeLists.txt defines it)"
#endif

namespace smasim::io {
namespace {

namespace fs = std::filesystem;

const fs::path kKnownCrashes = fs::path(SMASIM_SOURCE_DIR) / "tests" / "fuzz" / "known_crashes";

/// Bytes → string without the compiler's help (no "\xCF" escapes that run on).
std::string bytes(std::initializer_list<unsigned> list) {
  std::string s;
  for (unsigned b : list) s += static_cast<char>(b);
  return s;
}

/// Unicode Table 3-7: the well-formed byte sequences, row by row.
bool well_formed_by_table(std::string_view text) {
  struct Row {
    unsigned lo[4], hi[4];
    std::size_t length;
  };
  static constexpr Row kRows[] = {
      {{0x00}, {0x7F}, 1},
      {{0xC2, 0x80}, {0xDF, 0xBF}, 2},
      {{0xE0, 0xA0, 0x80}, {0xE0, 0xBF, 0xBF}, 3},
      {{0xE1, 0x80, 0x80}, {0xEC, 0xBF, 0xBF}, 3},
      {{0xED, 0x80, 0x80}, {0xED, 0x9F, 0xBF}, 3},
      {{0xEE, 0x80, 0x80}, {0xEF, 0xBF, 0xBF}, 3},
      {{0xF0, 0x90, 0x80, 0x80}, {0xF0, 0xBF, 0xBF, 0xBF}, 4},
      {{0xF1, 0x80, 0x80, 0x80}, {0xF3, 0xBF, 0xBF, 0xBF}, 4},
      {{0xF4, 0x80, 0x80, 0x80}, {0xF4, 0x8F, 0xBF, 0xBF}, 4},
  };
  std::size_t i = 0;
  while (i < text.size()) {
    bool matched = false;
    for (const Row& r : kRows) {
      if (i + r.length > text.size()) continue;
      bool all = true;
      for (std::size_t k = 0; k < r.length; ++k) {
        const auto b = static_cast<unsigned char>(text[i + k]);
        all = all && b >= r.lo[k] && b <= r.hi[k];
      }
      if (all) {
        i += r.length;
        matched = true;
        break;
      }
    }
    if (!matched) return false;
  }
  return true;
}

TEST(Utf8, AgreesWithUnicodeTableOnEveryStringOfUpToThreeBytes) {
  long disagreements = 0;
  std::string first;
  std::string s;
  for (unsigned a = 0; a < 256; ++a) {
    s = bytes({a});
    if (valid_utf8(s) != well_formed_by_table(s) && disagreements++ == 0) first = s;
    for (unsigned b = 0; b < 256; ++b) {
      s = bytes({a, b});
      if (valid_utf8(s) != well_formed_by_table(s) && disagreements++ == 0) first = s;
      for (unsigned c = 0; c < 256; ++c) {
        s = bytes({a, b, c});
        if (valid_utf8(s) != well_formed_by_table(s) && disagreements++ == 0) first = s;
      }
    }
  }
  EXPECT_EQ(disagreements, 0) << "first: " << utf8_problem_bytes(first, {0, first.size(), ""});
}

TEST(Utf8, AgreesWithUnicodeTableOnFourByteStringsAroundEveryBoundary) {
  // Lead bytes F0–F7 (and two others), every second byte, and for the last
  // two the values on each side of the continuation range.
  const unsigned tails[] = {0x00, 0x41, 0x7F, 0x80, 0x9F, 0xA0, 0xBF, 0xC0, 0xFF};
  long checked = 0;
  for (unsigned a : {0xEFu, 0xF0u, 0xF1u, 0xF3u, 0xF4u, 0xF5u, 0xF7u, 0xF8u})
    for (unsigned b = 0; b < 256; ++b)
      for (unsigned c : tails)
        for (unsigned d : tails) {
          const std::string s = bytes({a, b, c, d});
          ASSERT_EQ(valid_utf8(s), well_formed_by_table(s)) << utf8_problem_bytes(s, {0, 4, ""});
          ++checked;
        }
  EXPECT_EQ(checked, 8 * 256 * 9 * 9);
}

TEST(Utf8, AcceptsMultiByteTextAndTheLimitsOfEachForm) {
  EXPECT_TRUE(valid_utf8(""));
  EXPECT_TRUE(valid_utf8("A_f = 49.0  # °C, ξ ∈ [0, 1], σ – stress, 𝜉 (U+1D709)"));
  EXPECT_TRUE(valid_utf8(std::string("nul \0 inside", 12)));  // U+0000 is well-formed
  for (const std::string& s : {bytes({0x7F}), bytes({0xC2, 0x80}), bytes({0xDF, 0xBF}),
                               bytes({0xE0, 0xA0, 0x80}), bytes({0xED, 0x9F, 0xBF}),
                               bytes({0xEE, 0x80, 0x80}), bytes({0xEF, 0xBF, 0xBF}),
                               bytes({0xF0, 0x90, 0x80, 0x80}), bytes({0xF4, 0x8F, 0xBF, 0xBF})})
    EXPECT_TRUE(valid_utf8(s)) << utf8_problem_bytes(s, {0, s.size(), ""});
}

struct Malformed {
  std::string name;
  std::string text;
  std::size_t offset, length;
  std::string reason;
};

TEST(Utf8, ReportsEachMalformedClassAtItsLeadByte) {
  const std::vector<Malformed> cases = {
      {"lone_continuation", "ab" + bytes({0x80}), 2, 1, "continuation byte without a lead byte"},
      {"truncated_2_by_quote", "'" + bytes({0xCF}) + "'", 1, 2, "truncated 2-byte sequence"},
      {"truncated_3_at_end", "x" + bytes({0xE2, 0x80}), 1, 2, "truncated 3-byte sequence at the end of the text"},
      {"truncated_4_by_ascii", bytes({0xF0, 0x9D, 0x9C, 0x41}), 0, 4, "truncated 4-byte sequence"},
      {"overlong_2_C0", bytes({0xC0, 0x80}), 0, 2, "overlong form (a shorter encoding exists)"},
      {"overlong_2_C1", bytes({0xC1, 0xBF}), 0, 2, "overlong form (a shorter encoding exists)"},
      {"overlong_3", bytes({0xE0, 0x9F, 0xBF}), 0, 3, "overlong form (a shorter encoding exists)"},
      {"overlong_4", bytes({0xF0, 0x8F, 0xBF, 0xBF}), 0, 4, "overlong form (a shorter encoding exists)"},
      {"surrogate_high", bytes({0xED, 0xA0, 0x80}), 0, 3, "UTF-16 surrogate U+D800-U+DFFF"},
      {"surrogate_low", bytes({0xED, 0xBF, 0xBF}), 0, 3, "UTF-16 surrogate U+D800-U+DFFF"},
      {"above_10FFFF_F4", bytes({0xF4, 0x90, 0x80, 0x80}), 0, 4, "code point above U+10FFFF"},
      {"above_10FFFF_F5", bytes({0xF5, 0x80, 0x80, 0x80}), 0, 4, "code point above U+10FFFF"},
      {"byte_F8", bytes({0xF8, 0x88, 0x80, 0x80, 0x80}), 0, 1, "byte F8-FF, which never occurs in UTF-8"},
      {"byte_FF", "ok" + bytes({0xFF}), 2, 1, "byte F8-FF, which never occurs in UTF-8"},
  };
  for (const Malformed& c : cases) {
    const auto problem = find_invalid_utf8(c.text);
    ASSERT_TRUE(problem.has_value()) << c.name;
    EXPECT_EQ(problem->offset, c.offset) << c.name;
    EXPECT_EQ(problem->length, c.length) << c.name;
    EXPECT_EQ(problem->reason, c.reason) << c.name;
  }
}

TEST(Utf8, PlaceCountsLinesAndCodePointsAndBytesAreHex) {
  // Line 3; "σ = " is 4 code points (5 bytes), so the bad byte is column 5.
  const std::string text = "a = 1\n# °C\n" + std::string("σ = ") + bytes({0xCF, 0x27});
  const auto problem = find_invalid_utf8(text);
  ASSERT_TRUE(problem.has_value());
  EXPECT_EQ(utf8_problem_place(text, *problem), "line 3, column 5");
  EXPECT_EQ(utf8_problem_bytes(text, *problem), "CF 27");
}

TEST(Utf8, ParseTomlRejectsMalformedTextWithFileLineAndColumn) {
  const std::string text = "name = \"x\"\nlabel = '" + bytes({0xCF}) + "'\n";
  try {
    parse_toml(text, "input.toml");
    FAIL() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "input.toml: line 2, column 10: not valid UTF-8 (truncated 2-byte sequence); "
              "TOML files must be UTF-8, got the bytes CF 27");
  }
}

TEST(Utf8, EveryShippedTomlFileIsValid) {
  // The check must cost a real file nothing; several use °, ξ, σ and dashes.
  int files = 0;
  for (const auto& entry : fs::recursive_directory_iterator(fs::path(SMASIM_SOURCE_DIR) / "data")) {
    if (entry.path().extension() != ".toml") continue;
    const std::string text = read_input_file(entry.path());
    EXPECT_TRUE(valid_utf8(text)) << entry.path();
    EXPECT_NO_THROW(parse_toml(text, entry.path().string())) << entry.path();
    ++files;
  }
  EXPECT_GE(files, 10);
}

class KnownCrash : public testing::TestWithParam<std::string> {};

TEST_P(KnownCrash, IsRejectedCleanlyByBothParsers) {
  const fs::path path = kKnownCrashes / GetParam();
  const std::string text = read_input_file(path);
  ASSERT_FALSE(valid_utf8(text)) << "the reproducer no longer holds malformed UTF-8";
  const std::string source = path.string();
  auto expect_utf8_error = [&](auto&& parse) {
    try {
      parse();
      ADD_FAILURE() << "no InputError for " << source;
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.rfind(source + ": line ", 0), 0u) << what;
      EXPECT_NE(what.find(": not valid UTF-8 ("), std::string::npos) << what;
    }
  };
  expect_utf8_error([&] { simulation::parse_parameters(text, source); });
  expect_utf8_error([&] { simulation::parse_scenario(text, source, kKnownCrashes); });
}

INSTANTIATE_TEST_SUITE_P(Files, KnownCrash,
                         testing::Values("toml11_literal_key_truncated_utf8.toml",
                                         "toml11_literal_value_truncated_utf8.toml",
                                         "scenario_found_by_fuzzer.toml"),
                         [](const testing::TestParamInfo<std::string>& info) {
                           return info.param.substr(0, info.param.find('.'));
                         });

}  // namespace
}  // namespace smasim::io
