// Tests of io/mat_file.h: MATLAB .mat files written here with libmatio in
// v5 (plain and compressed) and v7.3 (HDF5), in Simulink's "Structure with
// time" layout (one signal, multi-signal struct arrays, k-wide signals)
// and as plain arrays, read back bit for bit; and every bad case refused
// with a message naming the file, the MATLAB path and what was found.

#include "io/mat_file.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <numbers>
#include <string>
#include <vector>

#include "tests/mat_writer.h"

namespace smasim::io {
namespace {

namespace fs = std::filesystem;
using test::MatFormat;

/// Values that survive only an exact round trip: irrational, of all
/// magnitudes and signs, a subnormal and a negative zero.
std::vector<double> awkward_values(std::size_t n) {
  std::vector<double> v;
  for (std::size_t k = 0; k < n; ++k)
    v.push_back(std::sin(0.37 * static_cast<double>(k)) * std::pow(10.0, static_cast<double>(k % 7) - 3.0) /
                std::numbers::pi);
  if (n > 2) {
    v[1] = 4.9e-324;
    v[2] = -0.0;
  }
  return v;
}

std::vector<double> sample_times(std::size_t n, double dt) {
  std::vector<double> t;
  for (std::size_t k = 0; k < n; ++k) t.push_back(static_cast<double>(k) * dt);
  return t;
}

/// Bitwise equality (so that -0.0 and subnormals count).
void expect_bitwise_equal(const std::vector<double>& a, const std::vector<double>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    EXPECT_EQ(std::memcmp(&a[i], &b[i], sizeof(double)), 0) << "element " << i << ": " << a[i] << " vs " << b[i];
}

/// The message of the InputError `f` throws; fails the test if none.
std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError";
  return "";
}

class MatFileTest : public ::testing::TestWithParam<MatFormat> {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string(info->name());
    for (char& c : name)
      if (c == '/') c = '_';
    dir_ = fs::temp_directory_path() / ("smasim_test_mat_" + name + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path file(const std::string& name) const { return dir_ / name; }
  /// Writes `values` to dir/name.mat in the test's format.
  fs::path write(const std::string& name, std::vector<test::MatValue> values) const {
    const fs::path p = file(name);
    test::write_mat_file(p, GetParam(), std::move(values));
    return p;
  }
  /// Whether struct arrays can carry char members (see test::simulink_multi_signal).
  static bool labels() { return GetParam().compression == MAT_COMPRESSION_NONE; }
  fs::path dir_;
};

TEST_P(MatFileTest, SimulinkStructureWithTimeReadsBackExactly) {
  const auto t = sample_times(101, 0.01);
  const auto v = awkward_values(101);
  std::vector<test::MatValue> values;
  values.push_back(test::simulink_structure_with_time("SensorVoltage", t, v));
  const fs::path p = write("log.mat", std::move(values));

  const MatFile f(p);
  EXPECT_EQ(f.version(), GetParam().version == MAT_FT_MAT73 ? MatVersion::v73 : MatVersion::v5);
  EXPECT_EQ(f.variables(), std::vector<std::string>{"SensorVoltage"});
  const MatSignal s = f.signal("SensorVoltage", "time", "SensorVoltage", "signals.values");
  expect_bitwise_equal(s.time, t);
  expect_bitwise_equal(s.values, v);
  expect_bitwise_equal(f.vector("SensorVoltage", "signals.dimensions"), {1.0});
  EXPECT_EQ(f.entry("SensorVoltage", "signals.values").describe(), "double 101×1");
}

TEST_P(MatFileTest, MultiSignalLogReadsEachSignal) {
  const auto t = sample_times(40, 0.001);
  const std::vector<std::vector<double>> each{awkward_values(40), sample_times(40, -2.5),
                                              std::vector<double>(40, 7.0)};
  std::vector<test::MatValue> values;
  values.push_back(test::simulink_multi_signal("logsout", t, each, labels()));
  const MatFile f(write("multi.mat", std::move(values)));
  for (std::size_t k = 0; k < each.size(); ++k) {
    const std::string field = "signals(" + std::to_string(k + 1) + ").values";
    expect_bitwise_equal(f.signal("logsout", "time", "logsout", field).values, each[k]);
  }
  EXPECT_EQ(f.entry("logsout", "signals").describe(), "struct 1×3");

  const std::string no_index = error_of([&] { (void)f.vector("logsout", "signals.values"); });
  EXPECT_NE(no_index.find(f.path().string() + ": logsout.signals.values: "), std::string::npos) << no_index;
  EXPECT_NE(no_index.find("logsout.signals is a struct 1×3 array; name one element, e.g. logsout.signals(1).values"),
            std::string::npos) << no_index;
  const std::string on_numeric = error_of([&] { (void)f.vector("logsout", "time(2)"); });
  EXPECT_NE(on_numeric.find("logsout.time(2): index (2) asked of logsout.time, which is not a struct array, got "
                            "double 40×1 (a matrix column is picked with `column`)"), std::string::npos) << on_numeric;
  const std::string element = error_of([&] { (void)f.vector("logsout", "signals(2)"); });
  EXPECT_NE(element.find("logsout.signals(2): must be a numeric array, got element 2 of the struct array "
                         "logsout.signals (name one of its fields)"), std::string::npos) << element;
  const std::string past = error_of([&] { (void)f.vector("logsout", "signals(4).values"); });
  EXPECT_NE(past.find("logsout.signals(4).values: index 4 out of range: logsout.signals is a struct 1×3 "
                      "array with 3 elements"), std::string::npos) << past;
}

TEST_P(MatFileTest, WideSignalColumnsAndMatrixRefusedAsVector) {
  const auto t = sample_times(5, 0.1);
  const std::vector<double> m{1, 2, 3, 4, 5, 10, 20, 30, 40, 50, -1, -2, -3, -4, -5};  // 5×3, column-major
  std::vector<test::MatValue> values;
  values.push_back(test::simulink_structure_with_time("wide", t, m, 3));
  const MatFile f(write("wide.mat", std::move(values)));
  expect_bitwise_equal(f.column("wide", "signals.values", 2), {10, 20, 30, 40, 50});
  expect_bitwise_equal(f.signal("wide", "time", "wide", "signals.values", 3).values, {-1, -2, -3, -4, -5});
  expect_bitwise_equal(f.column("wide", "time", 1), t);  // a vector is one column

  const std::string matrix = error_of([&] { (void)f.vector("wide", "signals.values"); });
  EXPECT_NE(matrix.find(f.path().string() + ": wide.signals.values: must be a vector (n×1 or 1×n), got a "
                                            "double 5×3 matrix (pick one column)"),
            std::string::npos) << matrix;
  const std::string col = error_of([&] { (void)f.column("wide", "signals.values", 4); });
  EXPECT_NE(col.find("column 4 out of range: a double 5×3 matrix has 3 columns"), std::string::npos) << col;
  const std::string vcol = error_of([&] { (void)f.column("wide", "time", 2); });
  EXPECT_NE(vcol.find("column 2 out of range: a double 5×1 vector has 1 column"), std::string::npos) << vcol;
}

TEST_P(MatFileTest, PlainArraysOfEveryNumericClass) {
  const std::vector<double> t{0.0, 0.5, 1.0, 1.5};
  std::vector<test::MatValue> values;
  values.push_back(test::mat_double("t", 1, 4, t));  // a row vector
  values.push_back(test::mat_column("v", {3.25, -1.0, 1e300, 2.0}));
  values.push_back(test::mat_single_column("s", {0.1f, -2.5f, 3.0f, 1e-30f}));
  values.push_back(test::mat_int16_column("counts", {-32768, 0, 17, 32767}));
  values.push_back(test::mat_double("scalar", 1, 1, {42.0}));
  const MatFile f(write("plain.mat", std::move(values)));
  const MatSignal s = f.signal("t", "", "v", "");
  expect_bitwise_equal(s.time, t);
  expect_bitwise_equal(s.values, {3.25, -1.0, 1e300, 2.0});
  // single → double is exact: the same float values, widened.
  expect_bitwise_equal(f.vector("s", ""), {double(0.1f), double(-2.5f), 3.0, double(1e-30f)});
  expect_bitwise_equal(f.vector("counts", ""), {-32768.0, 0.0, 17.0, 32767.0});
  expect_bitwise_equal(f.vector("scalar", ""), {42.0});
  EXPECT_EQ(f.entry("counts", "").describe(), "int16 4×1");
}

TEST_P(MatFileTest, StructArrayVariableElementsByLeadingIndex) {
  test::MatStruct runs("runs", {"force"}, 2);
  runs.set("force", test::mat_column("force", {1.5, 2.5}), 0).set("force", test::mat_column("force", {-3.0}), 1);
  std::vector<test::MatValue> values;
  values.push_back(runs.value());
  const MatFile f(write("runs.mat", std::move(values)));
  expect_bitwise_equal(f.vector("runs", "(1).force"), {1.5, 2.5});
  expect_bitwise_equal(f.vector("runs", "(2).force"), {-3.0});
  EXPECT_EQ(error_of([&] { (void)f.vector("runs", "force"); }),
            f.path().string() + ": runs.force: runs is a struct 1×2 array; name one element, e.g. runs(1).force");
  EXPECT_EQ(error_of([&] { (void)f.vector("runs", "(3).force"); }),
            f.path().string() + ": runs(3).force: index 3 out of range: runs is a struct 1×2 array with 2 elements");
  std::vector<std::string> listed;
  for (const MatEntry& e : f.list_contents()) listed.push_back(e.path);
  EXPECT_EQ(listed, (std::vector<std::string>{"runs", "runs(1).force", "runs(2).force"}));
}

TEST_P(MatFileTest, ListsEveryVariableAndField) {
  std::vector<test::MatValue> values;
  values.push_back(test::simulink_multi_signal("logsout", {0.0, 1.0}, {{1.0, 2.0}, {3.0, 4.0}}, labels()));
  values.push_back(test::mat_column("x", {1.0, 2.0, 3.0}));
  const MatFile f(write("list.mat", std::move(values)));
  std::vector<std::string> listed;
  for (const MatEntry& e : f.list_contents()) listed.push_back(e.path + " " + e.describe());
  std::vector<std::string> expected{
      "logsout struct 1×1",
      "logsout.time double 2×1",
      "logsout.signals struct 1×2",
      "logsout.signals(1).values double 2×1",
      "logsout.signals(1).dimensions double 1×1",
      "logsout.signals(1).label char 1×7",
      "logsout.signals(2).values double 2×1",
      "logsout.signals(2).dimensions double 1×1",
      "logsout.signals(2).label char 1×7",
      "logsout.blockName char 1×13",
      "x double 3×1"};
  if (!labels())
    std::erase_if(expected, [](const std::string& e) { return e.find(".label") != std::string::npos; });
  EXPECT_EQ(listed, expected);
}

TEST_P(MatFileTest, MissingVariableListsTheFilesVariables) {
  std::vector<test::MatValue> values;
  values.push_back(test::mat_column("alpha", {1.0}));
  values.push_back(test::mat_column("beta", {2.0}));
  const MatFile f(write("vars.mat", std::move(values)));
  const std::string msg = error_of([&] { (void)f.vector("gamma", ""); });
  EXPECT_EQ(msg, f.path().string() + ": gamma: no such variable; the file holds: alpha, beta");
}

TEST_P(MatFileTest, MissingFieldListsTheStructsFields) {
  std::vector<test::MatValue> values;
  values.push_back(test::simulink_structure_with_time("SensorPosition", {0.0, 0.01}, {1.0, 2.0}));
  const MatFile f(write("fields.mat", std::move(values)));
  const std::string top = error_of([&] { (void)f.vector("SensorPosition", "signal.values"); });
  EXPECT_EQ(top, f.path().string() + ": SensorPosition.signal.values: no field \"signal\" in SensorPosition; "
                                     "its fields: time, signals, blockName");
  const std::string nested = error_of([&] { (void)f.vector("SensorPosition", "signals.value"); });
  EXPECT_EQ(nested, f.path().string() + ": SensorPosition.signals.value: no field \"value\" in "
                                        "SensorPosition.signals; its fields: values, dimensions, label");
  const std::string through = error_of([&] { (void)f.vector("SensorPosition", "time.values"); });
  EXPECT_EQ(through, f.path().string() + ": SensorPosition.time.values: field \"values\" asked of "
                                         "SensorPosition.time, which is not a struct, got double 2×1");
  const std::string syntax = error_of([&] { (void)f.vector("SensorPosition", "signals..values"); });
  EXPECT_NE(syntax.find("SensorPosition.signals..values: bad field path \"signals..values\": a field name "
                        "must start with a letter at character 9"), std::string::npos) << syntax;
  const std::string zero = error_of([&] { (void)f.vector("SensorPosition", "signals(0).values"); });
  EXPECT_NE(zero.find("an index must be a positive integer in parentheses"), std::string::npos) << zero;
}

TEST_P(MatFileTest, NonNumericComplexAndEmptyValuesAreRefused) {
  std::vector<test::MatValue> values;
  values.push_back(test::mat_char("label", "volts"));
  values.push_back(test::mat_cell("c", {1.0, 2.0}));
  values.push_back(test::mat_complex_column("z", {1.0, 2.0}, {0.5, -0.5}));
  values.push_back(test::mat_empty("nothing"));
  values.push_back(test::simulink_structure_with_time("log", {0.0}, {1.0}));
  const MatFile f(write("bad.mat", std::move(values)));
  const std::string src = f.path().string();
  EXPECT_EQ(error_of([&] { (void)f.vector("label", ""); }),
            src + ": label: must be a real numeric array (double, single, integer or logical), got char 1×5");
  EXPECT_EQ(error_of([&] { (void)f.vector("c", ""); }),
            src + ": c: must be a real numeric array (double, single, integer or logical), got cell 1×2");
  EXPECT_EQ(error_of([&] { (void)f.vector("z", ""); }), src + ": z: must be real, got complex double 2×1");
  EXPECT_EQ(error_of([&] { (void)f.vector("nothing", ""); }),
            src + ": nothing: must hold at least one value, got an empty double 0×0 array");
  EXPECT_EQ(error_of([&] { (void)f.vector("log", "signals"); }),
            src + ": log.signals: must be a real numeric array (double, single, integer or logical), got "
                  "struct 1×1 (name one of its fields)");
  EXPECT_EQ(error_of([&] { (void)f.vector("log", "blockName"); }),
            src + ": log.blockName: must be a real numeric array (double, single, integer or logical), got "
                  "char 1×9");
}

TEST_P(MatFileTest, MismatchedTimeAndValueLengthsNameBoth) {
  std::vector<test::MatValue> values;
  values.push_back(test::mat_column("t", {0.0, 1.0, 2.0}));
  values.push_back(test::mat_column("v", {5.0, 6.0}));
  const MatFile f(write("lengths.mat", std::move(values)));
  EXPECT_EQ(error_of([&] { (void)f.signal("t", "", "v", ""); }),
            f.path().string() + ": v: has 2 values but its time t has 3 (they must have one time per value)");
}

INSTANTIATE_TEST_SUITE_P(Formats, MatFileTest, ::testing::ValuesIn(test::mat_formats()),
                         [](const auto& info) { return std::string(info.param.name); });

class MatFileOpenTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("smasim_test_mat_open_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(MatFileOpenTest, MissingFileIsNamed) {
  const fs::path p = dir_ / "absent.mat";
  EXPECT_EQ(error_of([&] { MatFile f(p); }), p.string() + ": cannot open MAT file: no such file");
  EXPECT_EQ(error_of([&] { MatFile f(dir_); }), dir_.string() + ": cannot open MAT file: not a regular file");
}

TEST_F(MatFileOpenTest, TextAndEmptyFilesAreNotMatFiles) {
  const fs::path text = dir_ / "data.mat";
  std::ofstream(text) << "Temperature Strain Stress\n30.0 0.04 50.0\n";
  EXPECT_EQ(error_of([&] { MatFile f(text); }),
            text.string() + ": not a MATLAB .mat file (v4, v5 or v7.3), got a file of 41 bytes starting with "
                            "\"Temperature Strain Stress.30.0 0.04 50.0\"");
  const fs::path empty = dir_ / "empty.mat";
  std::ofstream(empty).flush();
  EXPECT_EQ(error_of([&] { MatFile f(empty); }),
            empty.string() + ": not a MATLAB .mat file (v4, v5 or v7.3), got a file of 0 bytes starting with \"\"");
}

TEST_P(MatFileTest, TruncatedFileIsRefusedNotReadAsZeros) {
  // libmatio alone returns zeros for data cut off a level-5 file; the
  // reader checks the file's structure first.
  std::vector<test::MatValue> values;
  values.push_back(test::mat_column("v", awkward_values(2000)));
  const fs::path whole = write("whole.mat", std::move(values));
  std::ifstream in(whole, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const fs::path cut = file("cut.mat");
  std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() * 2 / 3);
  const std::string msg = error_of([&] {
    const MatFile f(cut);
    (void)f.vector("v", "");
  });
  if (GetParam().version == MAT_FT_MAT73) {
    EXPECT_EQ(msg, cut.string() + ": damaged MAT file (v7.3): HDF5 cannot open the v7.3 file's data "
                                  "(truncated or damaged?)");
  } else {
    EXPECT_EQ(msg.rfind(cut.string() + ": damaged MAT file (v5): element 1 at byte 128 declares ", 0), 0u) << msg;
    EXPECT_NE(msg.find("bytes, but the file ends at byte " + std::to_string(bytes.size() * 2 / 3) + " (truncated?)"),
              std::string::npos) << msg;
  }
}

TEST_F(MatFileOpenTest, Version4PlainArraysAndTheirTruncation) {
  // MATLAB 4 files hold plain matrices only (no structs).
  const fs::path p = dir_ / "v4.mat";
  std::vector<test::MatValue> values;
  values.push_back(test::mat_column("t", {0.0, 0.25, 0.5}));
  values.push_back(test::mat_column("x", awkward_values(3)));
  test::write_mat_file(p, {MAT_FT_MAT4, MAT_COMPRESSION_NONE, "v4"}, std::move(values));
  {
    const MatFile f(p);
    EXPECT_EQ(f.version(), MatVersion::v4);
    EXPECT_EQ(f.variables(), (std::vector<std::string>{"t", "x"}));
    const MatSignal s = f.signal("t", "", "x", "");
    expect_bitwise_equal(s.time, {0.0, 0.25, 0.5});
    expect_bitwise_equal(s.values, awkward_values(3));
  }
  // Cut in the last value: a v4 file has no header to tell it from other
  // bytes, so a damaged one is "not a MAT file".
  const auto size = fs::file_size(p);
  fs::resize_file(p, size - 4);
  EXPECT_NE(error_of([&] { MatFile f(p); }).find(p.string() + ": not a MATLAB .mat file (v4, v5 or v7.3), got a file of " +
                                                   std::to_string(size - 4) + " bytes"),
            std::string::npos);
}

TEST_F(MatFileOpenTest, HugeDeclaredSizeIsRefusedBeforeAllocation) {
  // A valid uncompressed v5 file with one 1×1 double, its dimensions then
  // overwritten with 100000×100000: libmatio would allocate 80 GB first.
  const fs::path p = dir_ / "huge.mat";
  std::vector<test::MatValue> values;
  values.push_back(test::mat_column("v", {1.0}));
  test::write_mat_file(p, test::mat_formats()[0], std::move(values));
  std::fstream f(p, std::ios::binary | std::ios::in | std::ios::out);
  // Header 128 bytes, miMATRIX tag 8, array flags 16, dimensions tag 8.
  f.seekg(152);
  std::int32_t dims_tag[2] = {};
  f.read(reinterpret_cast<char*>(dims_tag), 8);
  ASSERT_EQ(dims_tag[0], 5);  // miINT32
  ASSERT_EQ(dims_tag[1], 8);  // two dimensions
  const std::int32_t huge[2] = {100000, 100000};
  f.seekp(160);
  f.write(reinterpret_cast<const char*>(huge), 8);
  f.close();
  const std::string msg = error_of([&] {
    const MatFile m(p);
    (void)m.vector("v", "");
  });
  EXPECT_EQ(msg, p.string() + ": v: declares double 100000×100000 with 80000000000 bytes of data, more than a "
                              "file of " + std::to_string(fs::file_size(p)) + " bytes can hold (damaged file?)");
}

TEST(MatFieldPath, Syntax) {
  EXPECT_EQ(check_field_path(""), std::nullopt);
  EXPECT_EQ(check_field_path("signals.values"), std::nullopt);
  EXPECT_EQ(check_field_path("signals(12).values"), std::nullopt);
  EXPECT_EQ(check_field_path("a_1.b2(3)"), std::nullopt);
  EXPECT_EQ(check_field_path("(2).values"), std::nullopt);
  EXPECT_EQ(check_field_path("(2)"), std::nullopt);
  EXPECT_NE(check_field_path("a.(2)"), std::nullopt);
  EXPECT_NE(check_field_path(".values"), std::nullopt);
  EXPECT_NE(check_field_path("signals."), std::nullopt);
  EXPECT_NE(check_field_path("signals()"), std::nullopt);
  EXPECT_NE(check_field_path("signals(1"), std::nullopt);
  EXPECT_NE(check_field_path("signals(-1)"), std::nullopt);
  EXPECT_NE(check_field_path("signals values"), std::nullopt);
  EXPECT_NE(check_field_path("1signals"), std::nullopt);
}

}  // namespace
}  // namespace smasim::io
