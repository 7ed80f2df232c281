/// Tests of what io::parse_toml refuses before and after toml11 reads a file
/// (issue 10, sections 2 and 3), for every kind of TOML input:
/// - nesting deeper than kMaxTomlNestingDepth (io/toml_prescan.h), which
///   overflowed the stack inside toml11 3.7 (SIGSEGV at 8000 levels), counted
///   exactly: brackets and dots in strings and comments do not count, dots in
///   floats neither; binary integers toml11 overflows on;
/// - numbers toml11 silently clamps (1e400 to DBL_MAX, a 20-digit integer to
///   INT64_MAX, 1e-400 to 0): refused, reported as written, in scenarios,
///   parameter files, gain files, fit specifications and dataset descriptions;
///   `inf` and `nan` where ranges are finite;
/// - the same through the smasim binary: exit 2, the message, no output file.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "io/input_error.h"
#include "io/measured_data.h"
#include "simulation/parameter_file.h"
#include "io/toml_prescan.h"
#include "io/toml_support.h"
#include "simulation/gains_file.h"
#include "validation/regression.h"
#include "simulation/scenario.h"

namespace smasim {
namespace {

namespace fs = std::filesystem;

std::string repeat(const std::string& s, std::size_t n) {
  std::string out;
  out.reserve(s.size() * n);
  for (std::size_t i = 0; i < n; ++i) out += s;
  return out;
}

/// The message of the InputError `f` throws ("" if none; anything else fails).
template <class F>
std::string refusal(F&& f) {
  try {
    f();
  } catch (const io::InputError& e) {
    return e.what();
  }
  return "";
}

std::string toml_refusal(const std::string& text) {
  return refusal([&] { io::parse_toml(text, "in.toml"); });
}

/// `x = [[...]]`, `depth` arrays deep, on one line.
std::string nested_arrays(std::size_t depth) {
  return "x = " + std::string(depth, '[') + std::string(depth, ']') + "\n";
}

// ------------------------------------------------------------ nesting ---

TEST(TomlNesting, EightThousandNestedArraysOnOneLineAreRefusedNotACrash) {
  // Crashed with SIGSEGV inside toml11 before the bound.
  EXPECT_EQ(toml_refusal(nested_arrays(8000)),
            "in.toml: line 1, column 21: at most 16 levels of nesting allowed (arrays, inline tables, dotted "
            "keys and table headers count together; smasim's files need at most 4), got an array at level 17 "
            "here, and 8000 levels at the deepest");
}

TEST(TomlNesting, EightThousandNestedArraysOverManyLinesAreRefused) {
  const std::string text = "a = 1\nx = " + repeat("[\n", 8000) + repeat("]\n", 8000);
  EXPECT_EQ(toml_refusal(text),
            "in.toml: line 18, column 1: at most 16 levels of nesting allowed (arrays, inline tables, dotted "
            "keys and table headers count together; smasim's files need at most 4), got an array at level 17 "
            "here, and 8000 levels at the deepest");
}

TEST(TomlNesting, InlineTablesDottedKeysAndTableHeadersAreRefusedTooAndNameWhatWentTooDeep) {
  const std::string inline_tables = toml_refusal("x = " + repeat("{a=", 4000) + "1" + std::string(4000, '}') + "\n");
  EXPECT_NE(inline_tables.find("in.toml: line 1, column 53: "), std::string::npos) << inline_tables;
  EXPECT_NE(inline_tables.find("got an inline table at level 17 here, and 4000 levels at the deepest"),
            std::string::npos) << inline_tables;
  // a.a.....a = 1 with 8000 parts: 7999 nested tables.
  const std::string dotted = toml_refusal("a" + repeat(".a", 7999) + " = 1\n");
  EXPECT_NE(dotted.find("in.toml: line 1, column 34: "), std::string::npos) << dotted;
  EXPECT_NE(dotted.find("got a dotted key at level 17 here, and 7999 levels at the deepest"), std::string::npos)
      << dotted;
  const std::string header = toml_refusal("x = 1\n[a" + repeat(".a", 7999) + "]\ny = 2\n");
  EXPECT_NE(header.find("in.toml: line 2, column 1: "), std::string::npos) << header;
  EXPECT_NE(header.find("got a table header at level 8000 here, and 8000 levels at the deepest"), std::string::npos)
      << header;
  // An array of tables is one level more than its dotted path.
  EXPECT_NE(toml_refusal("[[a" + repeat(".a", 15) + "]]\n").find("a table header at level 17"), std::string::npos);
  EXPECT_EQ(toml_refusal("[[a" + repeat(".a", 14) + "]]\n"), "");
}

TEST(TomlNesting, SixteenLevelsAreAcceptedSeventeenRefusedForEachConstruct) {
  EXPECT_EQ(toml_refusal(nested_arrays(16)), "");
  EXPECT_NE(toml_refusal(nested_arrays(17)), "");
  EXPECT_EQ(toml_refusal("x = " + repeat("{a=", 16) + "1" + std::string(16, '}') + "\n"), "");
  EXPECT_NE(toml_refusal("x = " + repeat("{a=", 17) + "1" + std::string(17, '}') + "\n"), "");
  // 17 key parts: 16 tables, then the value (no container).
  EXPECT_EQ(toml_refusal("a" + repeat(".a", 16) + " = 1\n"), "");
  EXPECT_NE(toml_refusal("a" + repeat(".a", 17) + " = 1\n"), "");
  EXPECT_EQ(toml_refusal("[a" + repeat(".a", 15) + "]\nx = 1\n"), "");
  EXPECT_NE(toml_refusal("[a" + repeat(".a", 16) + "]\nx = 1\n"), "");
}

TEST(TomlNesting, TableHeadersDottedKeysInlineTablesAndArraysAddUp) {
  // [a.b.c] 3 + d.e 1 table + the inline table 1 + f.g 1 table + 10 arrays = 16.
  const std::string head = "[a.b.c]\nd.e = { f.g = ";
  EXPECT_EQ(toml_refusal(head + std::string(10, '[') + std::string(10, ']') + " }\n"), "");
  const std::string one_more = toml_refusal(head + std::string(11, '[') + std::string(11, ']') + " }\n");
  EXPECT_NE(one_more.find("in.toml: line 2, column 25: "), std::string::npos) << one_more;
  EXPECT_NE(one_more.find("an array at level 17"), std::string::npos) << one_more;
  // A later, shallower table header starts again from its own depth.
  EXPECT_EQ(toml_refusal(head + std::string(10, '[') + std::string(10, ']') + " }\n[z]\ny = " +
                         std::string(15, '[') + std::string(15, ']') + "\n"),
            "");
  // Arrays of inline tables with arrays: each container counts.
  EXPECT_EQ(toml_refusal("x = [" + repeat("{a = [", 7) + "1" + repeat("]}", 7) + "]\n"), "");
  EXPECT_NE(toml_refusal("x = [" + repeat("{a = [", 8) + "1" + repeat("]}", 8) + "]\n"), "");
}

TEST(TomlNesting, BracketsAndDotsInStringsAndCommentsDoNotCount) {
  const std::string many(100, '[');
  const std::string dots = repeat(".", 100);
  // Basic, literal, multi-line basic and literal strings; escaped quotes; quoted keys.
  EXPECT_EQ(toml_refusal("s = \"" + many + "\"\n"), "");
  EXPECT_EQ(toml_refusal("s = \"\\\"" + many + "\\\\\"\n"), "");
  EXPECT_EQ(toml_refusal("s = '" + many + "\\'\n"), "");
  EXPECT_EQ(toml_refusal("s = \"\"\"\n" + many + "\n\\\"\"\"" + many + "\n\"\"\"\n"), "");
  EXPECT_EQ(toml_refusal("s = '''\n" + many + "\n''" + many + "'''\n"), "");
  EXPECT_EQ(toml_refusal("\"a" + dots + "b\" = 1\n'c" + dots + "' = 2\n[\"t" + dots + "\"]\nx = 1\n"), "");
  EXPECT_EQ(toml_refusal("# " + many + "\nx = [ # " + many + "\n 1, # ]]]]\n]\n"), "");
  // Dots in floats are no keys.
  std::string floats = "x = [";
  for (int i = 0; i < 200; ++i) floats += "1.5, ";
  EXPECT_EQ(toml_refusal(floats + "2.5]\n[t]\ny = { z = 1.25e-3 }\n"), "");
  // A multi-line string may end in up to 5 quotes; what follows counts again.
  EXPECT_EQ(toml_refusal("s = \"\"\"a\"\"\"\"\"\n" + nested_arrays(16)), "");
  EXPECT_NE(toml_refusal("s = \"\"\"a\"\"\"\"\"\n" + nested_arrays(17)), "");
  EXPECT_NE(toml_refusal("s = '''a'''''\n" + nested_arrays(17)), "");
  // An unterminated single-line string ends at its line: the next line counts.
  EXPECT_NE(io::prescan_toml("s = \"abc\n" + nested_arrays(17)), std::nullopt);
}

TEST(TomlNesting, ShippedFilesNestFarLessThanTheLimit) {
  std::size_t files = 0;
  for (const auto& entry : fs::recursive_directory_iterator(fs::path(SMASIM_SOURCE_DIR) / "data")) {
    if (entry.path().extension() != ".toml") continue;
    std::ifstream in(entry.path(), std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    // The claim of kMaxTomlNestingDepth's documentation: at most 4 levels.
    EXPECT_EQ(io::prescan_toml(text.str(), 4), std::nullopt) << entry.path();
    ++files;
  }
  EXPECT_GE(files, 10u);
}

TEST(TomlBinaryIntegers, SixtyTwoDigitsAreReadSixtyThreeRefusedBeforeToml11Overflows) {
  // toml11 3.7 multiplies a signed 64-bit integer past its range at the
  // 63rd binary digit (UBSan: signed integer overflow), leading zeros too.
  const io::TomlValue ok = io::parse_toml("x = 0b" + std::string(62, '1') + "\n", "in.toml");
  EXPECT_EQ(ok.as_table().at("x").as_integer(), (std::int64_t{1} << 62) - 1);
  EXPECT_EQ(toml_refusal("x = 0b1" + std::string(62, '0') + "\n"),
            "in.toml: line 1, column 5: binary integers of at most 62 digits allowed (toml11 overflows on "
            "longer ones; write larger values in decimal or hexadecimal), got 63 digits");
  EXPECT_NE(toml_refusal("x = [1, 0b" + std::string(63, '0') + "]\n"), "");
  // Separators are no digits; a key or a string that looks binary is none.
  EXPECT_EQ(toml_refusal("x = 0b" + repeat("1_", 61) + "1\n"), "");
  EXPECT_EQ(toml_refusal("0b" + std::string(70, '1') + " = 1\ns = \"0b" + std::string(70, '1') + "\"\n"), "");
}

// ------------------------------------------------------------ numbers ---

TEST(TomlNumbers, OverflowingNumbersAreRefusedAsWrittenWithKeyAndLine) {
  EXPECT_EQ(toml_refusal("a = 1\nV_max = 1e400\n"),
            "in.toml: V_max: must be a number a double can hold (magnitude at most 1.7976931348623157e+308), "
            "got 1e400 (line 2)");
  EXPECT_EQ(toml_refusal("x = -1_000.5e3_07\n"),
            "in.toml: x: must be a number a double can hold (magnitude at most 1.7976931348623157e+308), "
            "got -1_000.5e3_07 (line 1)");
  EXPECT_EQ(toml_refusal("d = 1e-400\n"),
            "in.toml: d: must be 0 or a number a double can hold (magnitude at least 5e-324), got 1e-400, which "
            "would become 0 (line 1)");
  EXPECT_EQ(toml_refusal("n = 12345678901234567890\n"),
            "in.toml: n: must be an integer from -9223372036854775808 to 9223372036854775807 (TOML integers are "
            "64-bit; a float such as 1e20 is a number too where one is meant), got 12345678901234567890 (line 1)");
  EXPECT_NE(toml_refusal("n = -9223372036854775809\n").find("got -9223372036854775809 (line 1)"), std::string::npos);
  EXPECT_NE(toml_refusal("n = 0x1_0000_0000_0000_0000\n").find("got 0x1_0000_0000_0000_0000"), std::string::npos);
  EXPECT_NE(toml_refusal("n = 0o1777777777777777777777\n").find("got 0o1777777777777777777777"), std::string::npos);
}

TEST(TomlNumbers, NumbersInArraysInlineTablesAndTablesAreNamedByTheirPath) {
  EXPECT_EQ(toml_refusal("[a.b]\nv = [1.0,\n  2e999]\nt = { x = { y = -3e500 } }\n"),
            "in.toml: a.b.t.x.y: must be a number a double can hold (magnitude at most 1.7976931348623157e+308), "
            "got -3e500 (line 4)\n"
            "in.toml: a.b.v[1]: must be a number a double can hold (magnitude at most 1.7976931348623157e+308), "
            "got 2e999 (line 3)");
  // Beyond 20 problems, a count.
  std::string text = "v = [\n";
  for (int i = 0; i < 25; ++i) text += "1e400,\n";
  const std::string message = toml_refusal(text + "]\n");
  EXPECT_NE(message.find("in.toml: v[19]: "), std::string::npos) << message;
  EXPECT_EQ(message.find("in.toml: v[20]: "), std::string::npos) << message;
  EXPECT_NE(message.find("in.toml: ... and 5 more numbers out of range"), std::string::npos) << message;
}

TEST(TomlNumbers, TheLimitsThemselvesAndSubnormalsAreRead) {
  const io::TomlValue v = io::parse_toml(
      "big = 1.7976931348623157e308\nsmall = -4.9e-324\nsub = 1e-310\nzero = 0e999\nz2 = 0.000e-9999\n"
      "max = 9223372036854775807\nmin = -9223372036854775808\nhex = 0x7FFF_FFFF_FFFF_FFFF\n"
      "i = inf\nn = -nan\n",
      "in.toml");
  const auto& t = v.as_table();
  EXPECT_EQ(t.at("big").as_floating(), 1.7976931348623157e308);
  EXPECT_EQ(t.at("small").as_floating(), -4.9e-324);
  EXPECT_EQ(t.at("sub").as_floating(), 1e-310);
  EXPECT_EQ(t.at("zero").as_floating(), 0.0);
  EXPECT_EQ(t.at("z2").as_floating(), 0.0);
  EXPECT_EQ(t.at("max").as_integer(), INT64_MAX);
  EXPECT_EQ(t.at("min").as_integer(), INT64_MIN);
  EXPECT_EQ(t.at("hex").as_integer(), INT64_MAX);
  // inf and nan are TOML floats; the readers' ranges refuse them (below).
  EXPECT_TRUE(std::isinf(t.at("i").as_floating()));
  EXPECT_TRUE(std::isnan(t.at("n").as_floating()));
  EXPECT_EQ(io::written_text(t.at("min")), "-9223372036854775808");
  EXPECT_EQ(io::written_text(io::TomlValue(1.0)), "");
}

// Every kind of TOML input, through its own parser.

TEST(TomlNumbersByFile, ScenarioRefusesOverflowAndInfinity) {
  const std::string head = "name = \"n\"\n[voltage]\ntimes = [0]\nvalues = [1.0]\n";
  auto scenario = [&](const std::string& extra) {
    return refusal([&] { simulation::parse_scenario(head + extra, "s.toml", fs::temp_directory_path()); });
  };
  EXPECT_EQ(scenario("[output]\ninterval = 1e400\n"),
            "s.toml: output.interval: must be a number a double can hold (magnitude at most "
            "1.7976931348623157e+308), got 1e400 (line 6)");
  const std::string t_end = refusal([&] {
    simulation::parse_scenario("t_end = inf\n" + head, "s.toml", fs::temp_directory_path());
  });
  EXPECT_NE(t_end.find("s.toml: t_end: must be in "), std::string::npos) << t_end;
  EXPECT_NE(t_end.find(", got inf"), std::string::npos) << t_end;
}

TEST(TomlNumbersByFile, ParameterFileRefusesOverflowIntegerOverflowAndNonFinite) {
  auto params = [](const std::string& text) { return refusal([&] { simulation::parse_parameters(text, "p.toml"); }); };
  // V_max = 1e400 used to run, with V_max = DBL_MAX.
  EXPECT_EQ(params("[rig]\nV_max = 1e400\n"),
            "p.toml: rig.V_max: must be a number a double can hold (magnitude at most 1.7976931348623157e+308), "
            "got 1e400 (line 2)");
  EXPECT_NE(params("[rig]\nK = 123456789012345678901\n").find("p.toml: rig.K: must be an integer from "),
            std::string::npos);
  EXPECT_NE(params("[rig]\nK = 123456789012345678901\n").find("got 123456789012345678901 (line 2)"),
            std::string::npos);
  EXPECT_EQ(params("[rig]\nV_max = inf\n"), "p.toml: rig.V_max: must be a finite number (V), got inf");
  EXPECT_EQ(params("[wire]\nh = -nan\n"), "p.toml: wire.h: must be a finite number (W/(m² K)), got -nan");
}

TEST(TomlNumbersByFile, GainsFileRefusesOverflowAndInfinity) {
  const std::string good = "[tdc]\nb_hat = 1.0\nzeta = 1.0\nomega_n = 1.0\n[smcte]\nphi = 1.0\n";
  auto gains = [](const std::string& text) { return refusal([&] { simulation::parse_gains(text, "g.toml"); }); };
  ASSERT_EQ(gains(good), "");
  EXPECT_EQ(gains("[tdc]\nb_hat = 1e400\nzeta = 1.0\nomega_n = 1.0\n[smcte]\nphi = 1.0\n"),
            "g.toml: tdc.b_hat: must be a number a double can hold (magnitude at most 1.7976931348623157e+308), "
            "got 1e400 (line 2)");
  const std::string inf = gains("[tdc]\nb_hat = 1.0\nzeta = 1.0\nomega_n = 1.0\n[smcte]\nphi = inf\n");
  EXPECT_NE(inf.find("g.toml: smcte.phi: must be in (0.0, 1e+09] deg/s, got inf"), std::string::npos) << inf;
}

TEST(TomlNumbersByFile, FitSpecificationRefusesIntegerOverflowAndNaN) {
  const models::PlantParameters start;
  auto fit = [&](const std::string& text) {
    return refusal([&] { validation::parse_fit_specification(text, "f.toml", start); });
  };
  const std::string parameters = "[parameters]\nE = { lower = 1.0e3, upper = 2.0e5 }\n";
  ASSERT_EQ(fit(parameters), "");
  // Reported as written, not as INT64_MAX.
  EXPECT_EQ(fit(parameters + "[solver]\nmax_iterations = 99999999999999999999\n"),
            "f.toml: solver.max_iterations: must be an integer from -9223372036854775808 to 9223372036854775807 "
            "(TOML integers are 64-bit; a float such as 1e20 is a number too where one is meant), got "
            "99999999999999999999 (line 4)");
  EXPECT_NE(fit("[parameters]\nE = { lower = 1.0e3, upper = 2.0e400 }\n").find("parameters.E.upper: "),
            std::string::npos);
  const std::string nan = fit(parameters + "[solver]\nfunction_tolerance = nan\n");
  EXPECT_NE(nan.find("f.toml: solver.function_tolerance: must be in [0.0, 1.0] 1, got nan"), std::string::npos) << nan;
}

TEST(TomlNumbersByFile, DatasetDescriptionRefusesOverflowInColumnsAndStress) {
  auto description = [](const std::string& text) {
    return refusal([&] { io::parse_dataset_description(text, "d.toml", fs::temp_directory_path()); });
  };
  const std::string columns =
      "[columns]\ntemperature = { column = 1, unit = \"degC\" }\nstrain = { column = 2, unit = \"1\" }\n";
  ASSERT_EQ(description(columns + "[[tests]]\nfile = \"a.txt\"\nnominal_stress_mpa = 150.0\n"), "");
  EXPECT_EQ(description(columns + "[[tests]]\nfile = \"a.txt\"\nnominal_stress_mpa = 1.5e400\n"),
            "d.toml: tests[0].nominal_stress_mpa: must be a number a double can hold (magnitude at most "
            "1.7976931348623157e+308), got 1.5e400 (line 6)");
  // A column number that overflows was INT64_MAX, i.e. "no column 9223372036854775807" when read.
  EXPECT_NE(description("[columns]\ntemperature = { column = 100000000000000000000, unit = \"degC\" }\n"
                        "[[tests]]\nfile = \"a.txt\"\n")
                .find("d.toml: columns.temperature.column: must be an integer from"),
            std::string::npos);
  const std::string inf = description(columns + "[[tests]]\nfile = \"a.txt\"\nnominal_stress_mpa = -inf\n");
  EXPECT_NE(inf.find("d.toml: tests[0].nominal_stress_mpa: must be in [-1e+05, 1e+05] MPa, got -inf"),
            std::string::npos) << inf;
}

// ------------------------------------------------- through the binary ---

/// A fresh directory, removed with everything in it.
class BinaryInputLimits : public testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("smasim_input_limits_" + std::to_string(::getpid()) + "_" +
                                        testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path write(const std::string& name, const std::string& text) const {
    std::ofstream(dir_ / name, std::ios::binary) << text;
    return dir_ / name;
  }

  /// Runs `smasim ARGS`; the exit status (-1 if it did not exit, e.g. SIGSEGV), stderr in `err`.
  int smasim(const std::string& args, std::string& err) const {
    const fs::path log = dir_ / "stderr.log";
    const std::string command = std::string(SMASIM_BINARY) + " " + args + " > /dev/null 2> '" + log.string() + "'";
    const int rc = std::system(command.c_str());
    std::ifstream in(log);
    std::ostringstream s;
    s << in.rdbuf();
    err = s.str();
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  }

  fs::path dir_;
};

const std::string kScenarioHead = "name = \"limits\"\nt_end = 0.2\n[voltage]\ntimes = [0]\nvalues = [1.0]\n";

TEST_F(BinaryInputLimits, RunWithADeepScenarioExitsTwoWithTheMessage) {
  const fs::path scenario = write("s.toml", kScenarioHead + "[output]\nx = " + std::string(8000, '[') +
                                                std::string(8000, ']') + "\n");
  std::string err;
  EXPECT_EQ(smasim("run '" + scenario.string() + "' -o '" + (dir_ / "out.h5").string() + "'", err), 2) << err;
  EXPECT_NE(err.find(scenario.string() + ": line 7, column 20: at most 16 levels of nesting allowed"),
            std::string::npos) << err;
  // [output] is level 1: its key's arrays go from 2 to 8001.
  EXPECT_NE(err.find("got an array at level 17 here, and 8001 levels at the deepest"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir_ / "out.h5"));
}

TEST_F(BinaryInputLimits, RunWithADeepParameterFileExitsTwoNamingBothFiles) {
  const fs::path params = write("p.toml", "[rig]\nK = " + repeat("[\n", 8000) + repeat("]\n", 8000));
  const fs::path scenario = write("s.toml", "parameters = \"" + params.string() + "\"\n" + kScenarioHead);
  std::string err;
  EXPECT_EQ(smasim("run '" + scenario.string() + "' -o '" + (dir_ / "out.h5").string() + "'", err), 2) << err;
  EXPECT_NE(err.find(scenario.string() + ": parameters: "), std::string::npos) << err;
  EXPECT_NE(err.find(params.string() + ": line 17, column 1: at most 16 levels of nesting allowed"),
            std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir_ / "out.h5"));
}

TEST_F(BinaryInputLimits, CompareWithADeepDatasetDescriptionExitsTwo) {
  write("a.txt", "Temperature Strain Stress\n30 0.04 150\n40 0.03 150\n50 0.01 150\n");
  const fs::path description =
      write("d.toml", "[[tests]]\nfile = \"a.txt\"\ncolumns = " + repeat("{temperature = ", 1000) + "1" +
                          std::string(1000, '}') + "\n");
  std::string err;
  EXPECT_EQ(smasim("compare '" + description.string() + "' -o '" + (dir_ / "out.h5").string() + "' --no-plots", err),
            2) << err;
  EXPECT_NE(err.find(description.string() + ": line 3, column "), std::string::npos) << err;
  EXPECT_NE(err.find("got an inline table at level 17 here, and 1002 levels at the deepest"), std::string::npos)
      << err;
  EXPECT_FALSE(fs::exists(dir_ / "out.h5"));
}

TEST_F(BinaryInputLimits, RunWithVMaxOf1e400ExitsTwoReportingItAsWritten) {
  // Ran to completion before, with V_max = DBL_MAX.
  const fs::path params = write("p.toml", "[rig]\nV_max = 1e400\n");
  const fs::path scenario = write("s.toml", "parameters = \"" + params.string() + "\"\n" + kScenarioHead);
  std::string err;
  EXPECT_EQ(smasim("run '" + scenario.string() + "' -o '" + (dir_ / "out.h5").string() + "'", err), 2) << err;
  EXPECT_NE(err.find(params.string() + ": rig.V_max: must be a number a double can hold (magnitude at most "
                                       "1.7976931348623157e+308), got 1e400 (line 2)"),
            std::string::npos) << err;
  EXPECT_EQ(err.find("1.7976931348623157e+308 V"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir_ / "out.h5"));
}

}  // namespace
}  // namespace smasim
