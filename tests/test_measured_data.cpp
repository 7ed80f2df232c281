// Tests of io/measured_data.h: dataset descriptions, text (whitespace and
// comma) and HDF5 import, unit conversion to smasim's units, the bare
// flexinol-isobaric format, and every bad-file case rejected with a message
// that names the file, the line and the column.

#include "io/measured_data.h"

#include <gtest/gtest.h>

#include "tests/shared_data.h"
#include <hdf5.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <numbers>
#include <string>
#include <vector>

#include "io/hdf5_file.h"
#include "io/toml_support.h"

namespace smasim::io {
namespace {

namespace fs = std::filesystem;

class MeasuredDataTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("smasim_test_measured_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    EXPECT_EQ(H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL), 0) << "HDF5 objects left open";
    fs::remove_all(dir_);
  }
  fs::path write(const std::string& name, const std::string& text) const {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }
  /// The message of the InputError that loading `path` throws ("" if none).
  static std::string error_of(const fs::path& path) {
    try {
      (void)load_measured_data(path);
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  }
  /// A description of one isobaric test in `data` with the usual columns.
  fs::path description_for(const std::string& data, const std::string& temperature_unit = "degC",
                           const std::string& extra = "") const {
    return write("dataset.toml",
                 "kind = \"isobaric\"\n" + extra +
                     "[columns]\n"
                     "temperature = { column = \"Temperature\", unit = \"" + temperature_unit + "\" }\n"
                     "strain = { column = \"Strain\", unit = \"1\" }\n"
                     "stress = { column = \"Stress\", unit = \"MPa\" }\n"
                     "[[tests]]\nname = \"t1\"\nfile = \"" + data + "\"\nnominal_stress_mpa = 150\n");
  }
  fs::path dir_;
};

const std::string kGood =
    "Temperature Strain Stress\n"
    "30.0 0.044 150.1\n"
    "31.0 0.044 149.9\n"
    "32.0 0.043 150.3\n"
    "31.5 0.043 150.0\n";

TEST_F(MeasuredDataTest, WhitespaceTextWithDescription) {
  write("a.txt", kGood);
  const auto tests = load_measured_data(description_for("a.txt"));
  ASSERT_EQ(tests.size(), 1u);
  const MeasuredTest& t = tests[0];
  EXPECT_EQ(t.name, "t1");
  EXPECT_EQ(t.kind, TestKind::isobaric);
  ASSERT_TRUE(t.nominal_stress_mpa);
  EXPECT_EQ(*t.nominal_stress_mpa, 150.0);
  ASSERT_EQ(t.rows(), 4u);
  EXPECT_EQ(t.line, (std::vector<std::size_t>{2, 3, 4, 5}));
  EXPECT_EQ(t.column(Quantity::temperature), (std::vector<double>{30.0, 31.0, 32.0, 31.5}));
  EXPECT_EQ(t.column(Quantity::stress)[2], 150.3);
  EXPECT_FALSE(t.has(Quantity::time));
  EXPECT_THROW((void)t.column(Quantity::time), std::out_of_range);
}

TEST_F(MeasuredDataTest, CommaSeparatedCrlfCommentsAndColumnNumbers) {
  write("b.csv",
        "# exported by a rig\r\n"
        "time,\"T\",eps,sigma\r\n"
        "\r\n"
        "0, 30.0, 4.4, 150\r\n"
        "# a comment inside\r\n"
        "500, 31.0, 4.3, 150\r\n");
  const fs::path d = write("b.toml",
                           "kind = \"time_series\"\n"
                           "[columns]\n"
                           "time = { column = 1, unit = \"ms\" }\n"
                           "temperature = { column = \"t\", unit = \"K\" }\n"  // case-insensitive: "T"
                           "strain = { column = \"EPS\", unit = \"%\" }\n"
                           "stress = { column = 4, unit = \"kPa\" }\n"
                           "[[tests]]\nfile = \"b.csv\"\n");
  const auto tests = load_measured_data(d);
  ASSERT_EQ(tests.size(), 1u);
  const MeasuredTest& t = tests[0];
  EXPECT_EQ(t.name, "b");  // default name: the file stem
  EXPECT_EQ(t.line, (std::vector<std::size_t>{4, 6}));
  EXPECT_DOUBLE_EQ(t.column(Quantity::time)[1], 0.5);
  EXPECT_DOUBLE_EQ(t.column(Quantity::temperature)[0], 30.0 - 273.15);
  EXPECT_DOUBLE_EQ(t.column(Quantity::strain)[0], 0.044);
  EXPECT_DOUBLE_EQ(t.column(Quantity::stress)[0], 0.15);
}

TEST_F(MeasuredDataTest, EveryAcceptedUnitConverts) {
  EXPECT_DOUBLE_EQ(*to_smasim_unit(Quantity::temperature, "°C", 25), 25);
  EXPECT_DOUBLE_EQ(*to_smasim_unit(Quantity::temperature, "degC", 25), 25);
  EXPECT_DOUBLE_EQ(*to_smasim_unit(Quantity::temperature, "K", 300), 300 - 273.15);
  EXPECT_DOUBLE_EQ(*to_smasim_unit(Quantity::stress, "Pa", 150e6), 150);
  EXPECT_DOUBLE_EQ(*to_smasim_unit(Quantity::stress, "MPa", 150), 150);
  EXPECT_DOUBLE_EQ(*to_smasim_unit(Quantity::strain, "%", 4.2), 0.042);
  EXPECT_DOUBLE_EQ(*to_smasim_unit(Quantity::strain, "-", 0.042), 0.042);
  EXPECT_DOUBLE_EQ(*to_smasim_unit(Quantity::strain, "1", 0.042), 0.042);
  EXPECT_DOUBLE_EQ(*to_smasim_unit(Quantity::time, "s", 2), 2);
  EXPECT_DOUBLE_EQ(*to_smasim_unit(Quantity::angle, "deg", 180), std::numbers::pi);
  EXPECT_DOUBLE_EQ(*to_smasim_unit(Quantity::angle, "rad", 1), 1);
  EXPECT_DOUBLE_EQ(*to_smasim_unit(Quantity::voltage, "mV", 500), 0.5);
  EXPECT_DOUBLE_EQ(*to_smasim_unit(Quantity::current, "mA", 250), 0.25);
  EXPECT_FALSE(to_smasim_unit(Quantity::temperature, "MPa", 1));
  EXPECT_FALSE(to_smasim_unit(Quantity::stress, "psi", 1));
  EXPECT_EQ(smasim_unit(Quantity::angle), "rad");
}

TEST_F(MeasuredDataTest, BareTextFileInTheFlexinolFormat) {
  const fs::path p = write("filtered_data_150MPa.txt", kGood);
  const DatasetDescription d = describe_bare_text_file(p);
  ASSERT_EQ(d.tests.size(), 1u);
  EXPECT_EQ(d.tests[0].name, "filtered_data_150MPa");
  ASSERT_TRUE(d.tests[0].nominal_stress_mpa);
  EXPECT_EQ(*d.tests[0].nominal_stress_mpa, 150.0);
  EXPECT_EQ(d.tests[0].columns.at(Quantity::strain).unit, "1");
  const auto tests = load_measured_data(p);
  ASSERT_EQ(tests.size(), 1u);
  EXPECT_EQ(tests[0].rows(), 4u);
  // No stress in the name: no nominal stress, the stress column is used.
  const fs::path q = write("cycle.txt", kGood);
  EXPECT_FALSE(describe_bare_text_file(q).tests[0].nominal_stress_mpa);
}

TEST_F(MeasuredDataTest, SyntheticDatasetShippedInData) {
  const fs::path d = fs::path(SMASIM_SOURCE_DIR) / "data/measured/synthetic_isobaric/dataset.toml";
  const auto tests = load_measured_data(d);
  ASSERT_EQ(tests.size(), 3u);
  const double stresses[] = {50, 150, 200};
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(tests[k].rows(), 499u);
    EXPECT_EQ(*tests[k].nominal_stress_mpa, stresses[k]);
    EXPECT_NEAR(tests[k].column(Quantity::temperature).front(), 30.0, 0.3);
  }
}

/// ../shared/data/flexinol-isobaric, read as bare files (skipped when absent,
/// except in CI: tests/shared_data.h).
TEST_F(MeasuredDataTest, FlexinolFilesAsBareTextFiles) {
  SMASIM_REQUIRE_SHARED_DATA(dir, "flexinol-isobaric", "filtered_data_50MPa.txt");
  for (const char* s : {"50", "150", "200"}) {
    const auto tests = load_measured_data(dir / (std::string("filtered_data_") + s + "MPa.txt"));
    ASSERT_EQ(tests.size(), 1u);
    EXPECT_EQ(tests[0].rows(), 499u);
    EXPECT_EQ(*tests[0].nominal_stress_mpa, std::stod(s));
    EXPECT_NEAR(tests[0].column(Quantity::temperature).front(), 30.0, 1.0);
  }
}

/// The description shipped in data/measured points at the same files, beside
/// the project (../shared/data, where CI has them too).
TEST_F(MeasuredDataTest, ShippedFlexinolDescriptionFindsTheSharedFiles) {
  SMASIM_REQUIRE_SHARED_DATA(beside, "flexinol-isobaric", "filtered_data_50MPa.txt");
  const auto tests = load_measured_data(fs::path(SMASIM_SOURCE_DIR) / "data/measured/flexinol_isobaric.toml");
  ASSERT_EQ(tests.size(), 3u);
  EXPECT_EQ(tests[2].name, "flexinol_200MPa");
}

TEST_F(MeasuredDataTest, Hdf5DatasetsWithUnitsAttributes) {
  const fs::path h5 = dir_ / "rig.h5";
  {
    FileHeader header;
    auto w = Hdf5Writer::create(h5, header);
    RunRecord run;
    run.path = "cycle1";
    run.channels = {{"T", "degC", {30, 31, 32}}, {"strain", "1", {0.04, 0.03, 0.02}},
                    {"sigma", "MPa", {150, 151, 149}}};
    w.write_run(run);
    RunRecord bad;
    bad.path = "cycle2";
    bad.channels = {{"T", "degC", {30, std::nan(""), 32}}, {"strain", "1", {0.04, 0.03, 0.02}}};
    w.write_run(bad);
    w.finish();
  }
  auto description = [&](const std::string& group, const std::string& strain_unit,
                         const std::string& temperature = "T") {
    return write("h5.toml",
                 "format = \"hdf5\"\n[columns]\n"
                 "temperature = { column = \"" + temperature + "\", unit = \"°C\" }\n"
                 "strain = { column = \"strain\", unit = \"" + strain_unit + "\" }\n"
                 "[[tests]]\nname = \"c\"\nfile = \"rig.h5\"\ngroup = \"" + group +
                 "\"\nnominal_stress_mpa = 150\n");
  };
  const auto tests = load_measured_data(description("/cycle1", "1"));
  ASSERT_EQ(tests.size(), 1u);
  EXPECT_EQ(tests[0].column(Quantity::strain), (std::vector<double>{0.04, 0.03, 0.02}));
  EXPECT_EQ(tests[0].line, (std::vector<std::size_t>{1, 2, 3}));

  // The dataset says "1", the description "%": wrong unit.
  std::string e = error_of(description("/cycle1", "%"));
  EXPECT_NE(e.find("rig.h5"), std::string::npos) << e;
  EXPECT_NE(e.find("dataset \"/cycle1/strain\""), std::string::npos) << e;
  EXPECT_NE(e.find("units"), std::string::npos) << e;
  // NaN: names the row and the dataset.
  e = error_of(description("/cycle2", "1"));
  EXPECT_NE(e.find("row 2, dataset \"/cycle2/T\""), std::string::npos) << e;
  EXPECT_NE(e.find("NaN"), std::string::npos) << e;
  // Missing dataset.
  e = error_of(description("/cycle1", "1", "temperature"));
  EXPECT_NE(e.find("dataset \"/cycle1/temperature\""), std::string::npos) << e;
  EXPECT_NE(e.find("no such dataset"), std::string::npos) << e;
  // An HDF5 file alone is refused: it needs a description.
  e = error_of(h5);
  EXPECT_NE(e.find("needs a dataset description"), std::string::npos) << e;
  // format = "hdf5" on a text file.
  write("not.h5", kGood);
  e = error_of(write("n.toml", "format = \"hdf5\"\n[columns]\ntemperature = { column = \"T\", unit = \"K\" }\n"
                               "strain = { column = \"e\", unit = \"1\" }\n"
                               "[[tests]]\nfile = \"not.h5\"\nnominal_stress_mpa = 1\n"));
  EXPECT_NE(e.find("not an HDF5 file"), std::string::npos) << e;
}

// ------------------------------------------------------- bad text files ---

struct BadCase {
  const char* name;
  std::string text;
  std::string expect_where;  ///< the line/column part of the message
  std::string expect_what;
};

std::vector<BadCase> bad_text_cases() {
  return {
      {"missing_column", "Temperature Strain\n30 0.04\n31 0.04\n32 0.04\n", "line 1 (header)",
       "missing column \"Stress\""},
      {"non_numeric", "Temperature Strain Stress\n30 0.04 150\n31 abc 150\n32 0.04 150\n",
       "line 3, column 2 (\"Strain\")", "not a number, got \"abc\""},
      {"nan", "Temperature Strain Stress\n30 0.04 150\nnan 0.04 150\n32 0.04 150\n",
       "line 3, column 1 (\"Temperature\")", "NaN"},
      {"infinite", "Temperature Strain Stress\n30 0.04 150\n31 0.04 inf\n32 0.04 150\n",
       "line 3, column 3 (\"Stress\")", "infinite"},
      {"truncated_row", "Temperature Strain Stress\n30 0.04 150\n31 0.04 150\n32 0.04\n",
       "line 4, column 3 (\"Stress\")", "truncated row"},
      {"extra_cell", "Temperature Strain Stress\n30 0.04 150\n31 0.04 150 7\n32 0.04 150\n",
       "line 3, column 4", "extra cell \"7\""},
      {"empty_cell_csv", "Temperature,Strain,Stress\n30,0.04,150\n31,,150\n32,0.04,150\n",
       "line 3, column 2 (\"Strain\")", "empty cell"},
      {"empty_file", "", "line 1", "the file is empty"},
      {"only_comments", "# nothing here\n\n", "line 1", "the file is empty"},
      {"header_only", "Temperature Strain Stress\n", "line 2", "no data rows after the header"},
  };
}

TEST_F(MeasuredDataTest, EveryBadTextFileNamesFileLineAndColumn) {
  for (const BadCase& c : bad_text_cases()) {
    const std::string file = std::string(c.name) + ".txt";
    write(file, c.text);
    const std::string e = error_of(description_for(file));
    ASSERT_FALSE(e.empty()) << c.name << ": no error";
    EXPECT_NE(e.find((dir_ / file).string() + ": " + c.expect_where), std::string::npos)
        << c.name << ": " << e;
    EXPECT_NE(e.find(c.expect_what), std::string::npos) << c.name << ": " << e;
    // The same file given bare (default description) fails the same way.
    if (std::string(c.name) != "missing_column") {
      const std::string bare = error_of(dir_ / file);
      EXPECT_NE(bare.find(c.expect_what), std::string::npos) << c.name << " (bare): " << bare;
    }
  }
}

TEST_F(MeasuredDataTest, AUtf8ByteOrderMarkIsSkippedInDataFilesAndDescriptions) {
  // Excel's "CSV UTF-8" starts with EF BB BF; it was read as part of the
  // first header name ("needs a temperature column").
  const std::string bom = "\xEF\xBB\xBF";
  write("a.txt", bom + kGood);
  const auto described = load_measured_data(description_for("a.txt"));
  ASSERT_EQ(described.size(), 1u);
  EXPECT_EQ(described[0].column(Quantity::temperature), (std::vector<double>{30.0, 31.0, 32.0, 31.5}));
  const auto bare = load_measured_data(write("bare_150MPa.txt", bom + kGood));
  ASSERT_EQ(bare.size(), 1u);
  EXPECT_EQ(bare[0].column(Quantity::strain)[0], 0.044);
  // A dataset description with a BOM (toml11 skips it).
  const fs::path d = description_for("a.txt");
  std::ifstream in(d, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  in.close();
  write("dataset.toml", bom + text.str());
  EXPECT_EQ(load_measured_data(d).at(0).rows(), 4u);
  // Only at the start: elsewhere the bytes are part of a cell.
  write("mid.txt", "Temperature Strain Stress\n" + bom + "30.0 0.044 150.1\n31 0.04 150\n32 0.04 150\n");
  EXPECT_NE(error_of(description_for("mid.txt")).find("line 2, column 1 (\"Temperature\"): not a number"),
            std::string::npos);
}

TEST_F(MeasuredDataTest, HeaderlessFilesReadColumnsByNumber) {
  // MATLAB's save -ascii: no header, numbers in %.7e, whitespace-separated.
  write("m.txt",
        "   0.0000000e+00   3.0000000e+01   4.4000000e-02\n"
        "   1.0000000e+00   3.1000000e+01   4.3000000e-02\n"
        "   2.0000000e+00   3.2500000e+01   4.1000000e-02\n");
  // dlmwrite(',' ...): comma-separated, and header = false per test.
  write("m.csv", "0,30,0.044\n1,31,0.043\n2,32.5,0.041\n");
  const fs::path d = write("m.toml",
                           "kind = \"isobaric\"\nheader = false\n"
                           "[columns]\n"
                           "time = { column = 1, unit = \"s\" }\n"
                           "temperature = { column = 2, unit = \"degC\" }\n"
                           "strain = { column = 3, unit = \"1\" }\n"
                           "[[tests]]\nfile = \"m.txt\"\nnominal_stress_mpa = 150\n"
                           "[[tests]]\nname = \"dlmwrite\"\nfile = \"m.csv\"\nnominal_stress_mpa = 150\n");
  const auto tests = load_measured_data(d);
  ASSERT_EQ(tests.size(), 2u);
  for (const MeasuredTest& t : tests) {
    EXPECT_EQ(t.line, (std::vector<std::size_t>{1, 2, 3})) << t.name;  // the first line is data
    EXPECT_EQ(t.column(Quantity::time), (std::vector<double>{0.0, 1.0, 2.0})) << t.name;
    EXPECT_EQ(t.column(Quantity::temperature), (std::vector<double>{30.0, 31.0, 32.5})) << t.name;
    EXPECT_EQ(t.column(Quantity::strain)[2], 0.041) << t.name;
  }
  // Read with a header, the first row would be the header: one data row less.
  const fs::path with_header = write("h.toml",
                                     "[columns]\ntemperature = { column = 2, unit = \"degC\" }\n"
                                     "strain = { column = 3, unit = \"1\" }\n"
                                     "[[tests]]\nfile = \"m.txt\"\nnominal_stress_mpa = 150\n");
  EXPECT_NE(error_of(with_header).find("an isobaric test needs at least 3 data rows, got 2"), std::string::npos);
}

TEST_F(MeasuredDataTest, HeaderlessFilesRefuseNamesShortRowsAndTimesOutOfOrder) {
  const fs::path names = write("n.toml",
                               "header = false\n[columns]\ntemperature = { column = \"T\", unit = \"degC\" }\n"
                               "strain = { column = 2, unit = \"1\" }\n"
                               "[[tests]]\nfile = \"m.txt\"\nnominal_stress_mpa = 150\n");
  EXPECT_NE(error_of(names).find(names.string() +
                                 ": tests[0].columns: header = false: columns must be given by number "
                                 "(1-based), got \"T\" for temperature"),
            std::string::npos) << error_of(names);
  const std::string columns =
      "kind = \"time_series\"\nheader = false\n[columns]\ntime = { column = 1, unit = \"s\" }\n"
      "temperature = { column = 2, unit = \"degC\" }\n";
  write("short.txt", "0 30\n1\n2 32\n");
  const std::string shorter = error_of(write("s.toml", columns + "[[tests]]\nfile = \"short.txt\"\n"));
  EXPECT_NE(shorter.find((dir_ / "short.txt").string() +
                         ": line 2, column 2 (\"column 2\"): missing: the row has 1 cells, the first row 2"),
            std::string::npos) << shorter;
  // Rows out of time order, a repeated time, a NaN time: refused with the line, never reordered.
  write("order.txt", "0 30\n2 31\n1 32\n1 33\nnan 34\n");
  const std::string order = error_of(write("o.toml", columns + "[[tests]]\nfile = \"order.txt\"\n"));
  const std::string f = (dir_ / "order.txt").string();
  EXPECT_NE(order.find(f + ": line 5, column 1 (\"column 1\"): NaN, a measured value must be a finite number"),
            std::string::npos) << order;
  write("order2.txt", "0 30\n2 31\n1 32\n1 33\n");
  const std::string order2 = error_of(write("o2.toml", columns + "[[tests]]\nfile = \"order2.txt\"\n"));
  const std::string f2 = (dir_ / "order2.txt").string();
  EXPECT_NE(order2.find(f2 + ": line 3, column 1 (\"column 1\"): time must increase strictly from row to row, "
                             "got 1.0 s after 2.0 s (line 2)"),
            std::string::npos) << order2;
  EXPECT_NE(order2.find(f2 + ": line 4, column 1 (\"column 1\"): time must increase strictly from row to row, "
                             "got 1.0 s after 1.0 s (line 3)"),
            std::string::npos) << order2;
}

TEST_F(MeasuredDataTest, NonMonotonicTimeNamesTheRow) {
  write("t.txt", "time Temperature Strain\n0 30 0.04\n1 31 0.04\n1 32 0.04\n3 33 0.04\n2 34 0.04\n");
  const fs::path d = write("t.toml",
                           "kind = \"time_series\"\n[columns]\n"
                           "time = { column = \"time\", unit = \"s\" }\n"
                           "temperature = { column = \"Temperature\", unit = \"degC\" }\n"
                           "strain = { column = \"Strain\", unit = \"1\" }\n"
                           "[[tests]]\nfile = \"t.txt\"\n");
  const std::string e = error_of(d);
  const std::string f = (dir_ / "t.txt").string();
  EXPECT_NE(e.find(f + ": line 4, column 1 (\"time\"): time must increase strictly"), std::string::npos) << e;
  EXPECT_NE(e.find(f + ": line 6, column 1 (\"time\")"), std::string::npos) << e;
  // A time_series needs its time column.
  const std::string e2 = error_of(write("u.toml",
                                        "kind = \"time_series\"\n[columns]\n"
                                        "temperature = { column = \"Temperature\", unit = \"degC\" }\n"
                                        "[[tests]]\nfile = \"t.txt\"\n"));
  EXPECT_NE(e2.find("needs a time column"), std::string::npos) << e2;
}

TEST_F(MeasuredDataTest, WrongAndUnknownUnitsNameTheDescriptionLine) {
  write("a.txt", kGood);
  std::string e = error_of(description_for("a.txt", "MPa"));
  const std::string d = (dir_ / "dataset.toml").string();
  EXPECT_NE(e.find(d + ": line 3, columns.temperature.unit"), std::string::npos) << e;
  EXPECT_NE(e.find("a temperature unit"), std::string::npos) << e;
  EXPECT_NE(e.find("(a stress unit)"), std::string::npos) << e;
  e = error_of(description_for("a.txt", "furlongs"));
  EXPECT_NE(e.find("(unknown unit)"), std::string::npos) << e;
  EXPECT_NE(e.find("°C, degC, C, K"), std::string::npos) << e;
}

TEST_F(MeasuredDataTest, ManyBadCellsAreCountedNotAllListed) {
  std::string text = "Temperature Strain Stress\n";
  for (int i = 0; i < 100; ++i) text += "x 0.04 150\n";
  write("many.txt", text);
  const std::string e = error_of(description_for("many.txt"));
  EXPECT_NE(e.find("line 2, column 1"), std::string::npos) << e;
  EXPECT_NE(e.find("... and 80 more problems"), std::string::npos) << e;
}

TEST_F(MeasuredDataTest, BadDescriptionsListEveryProblem) {
  write("a.txt", kGood);
  const std::string e = error_of(write("bad.toml",
                                       "colour = \"red\"\n"
                                       "[columns]\n"
                                       "temperature = { column = \"Temperature\" }\n"
                                       "pressure = { column = \"P\", unit = \"Pa\" }\n"
                                       "strain = { column = \"Strain\", unit = \"1\", scale = 2 }\n"
                                       "[[tests]]\nname = \"x y\"\nfile = \"a.txt\"\n"
                                       "[[tests]]\nname = \"x y\"\nfile = \"a.txt\"\nnominal_stress_mpa = \"high\"\n"));
  for (const char* what : {"colour: unknown key", "columns.temperature.unit: is required",
                           "columns.pressure: unknown quantity", "columns.strain.scale: unknown key",
                           "tests[0].name: must be letters", "tests[1].name: \"x y\" is used twice",
                           "tests[1].nominal_stress_mpa: must be a number"})
    EXPECT_NE(e.find(what), std::string::npos) << what << "\n" << e;
  // Isobaric needs stress or a nominal stress; tests are required.
  const std::string e2 = error_of(write("s.toml",
                                        "[columns]\ntemperature = { column = \"Temperature\", unit = \"K\" }\n"
                                        "strain = { column = \"Strain\", unit = \"1\" }\n"
                                        "[[tests]]\nfile = \"a.txt\"\n"));
  EXPECT_NE(e2.find("needs a stress column or nominal_stress_mpa"), std::string::npos) << e2;
  EXPECT_NE(error_of(write("n.toml", "name = \"x\"\n")).find("tests: is required"), std::string::npos);
  EXPECT_NE(error_of(write("syntax.toml", "[columns\n")).find("not valid TOML"), std::string::npos);
  EXPECT_NE(error_of(dir_ / "absent.toml").find("no such file"), std::string::npos);
}

TEST_F(MeasuredDataTest, DevicesFifosAndOversizedFilesAreRefused) {
  // A FIFO nobody writes to: opening it (text or HDF5) would block.
  const fs::path fifo = dir_ / "data.fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_EQ(error_of(fifo), fifo.string() + ": cannot be read: not a regular file (FIFO)");
  EXPECT_EQ(error_of(description_for("data.fifo")), fifo.string() + ": cannot be read: not a regular file (FIFO)");
  EXPECT_EQ(error_of(description_for("data.fifo", "degC", "format = \"hdf5\"\n")),
            fifo.string() + ": cannot be read: not a regular file (FIFO)");
  EXPECT_EQ(error_of(description_for("/dev/zero")), "/dev/zero: cannot be read: not a regular file (character device)");

  // Text data may be larger than a TOML file (kMaxTextDataBytes, not
  // kMaxTomlFileBytes); sparse files, refused or read from their size.
  ASSERT_GT(kMaxTextDataBytes, kMaxTomlFileBytes);
  const fs::path huge = write("huge.txt", "#");
  fs::resize_file(huge, kMaxTextDataBytes + 1);
  EXPECT_EQ(error_of(huge), huge.string() + ": cannot be read: at most 268435456 bytes (256 MiB) allowed, got 268435457 bytes");
  const fs::path big = write("big.txt", kGood);
  fs::resize_file(big, kMaxTomlFileBytes + 1);  // kGood, then NUL bytes: read, then rejected as data
  const std::string message = error_of(description_for("big.txt"));
  EXPECT_EQ(message.find("cannot be read"), std::string::npos) << message.substr(0, 300);
  EXPECT_EQ(message.rfind(big.string() + ": line 6", 0), 0u) << message.substr(0, 300);
}

// Both found with fuzz_measured_data's contract (tests/fuzz/known_crashes/measured_data_*).
TEST_F(MeasuredDataTest, ColumnNumberTooLargeForAnIntegerIsNoColumn) {
  // A string column of 20 digits made std::stoul throw std::out_of_range.
  write("a.txt", kGood);
  const std::string e = error_of(write(
      "d.toml", "[columns]\ntemperature = { column = \"99999999999999999999\", unit = \"degC\" }\n"
                "strain = { column = \"2\", unit = \"1\" }\n"
                "[[tests]]\nfile = \"a.txt\"\nnominal_stress_mpa = 150\n"));
  EXPECT_EQ(e, (dir_ / "a.txt").string() +
                   ": line 1 (header): no column 99999999999999999999 for temperature: the header has 3 "
                   "columns (\"Temperature\", \"Strain\", \"Stress\")");
}

TEST_F(MeasuredDataTest, ValuesThatOverflowInSmasimsUnitAreRejected) {
  // 1e308 GPa is no finite number of MPa: it was returned as inf.
  write("gpa.txt", "T e s\n30 0.04 0.15\n31 0.04 1e308\n32 0.04 0.15\n");
  const std::string columns = "[columns]\ntemperature = { column = \"T\", unit = \"degC\" }\n"
                              "strain = { column = \"e\", unit = \"1\" }\n"
                              "stress = { column = \"s\", unit = \"GPa\" }\n";
  EXPECT_EQ(error_of(write("t.toml", columns + "[[tests]]\nfile = \"gpa.txt\"\n")),
            (dir_ / "gpa.txt").string() +
                ": line 3, column 3 (\"s\"): must be a finite number in MPa after conversion from GPa, got 1e+308 GPa");
  // The same through HDF5, and time in minutes.
  const fs::path h5 = dir_ / "big.h5";
  {
    auto w = Hdf5Writer::create(h5, FileHeader{});
    RunRecord run;
    run.path = "r";
    run.channels = {{"T", "degC", {30, 31, 32}}, {"e", "1", {0.04, 0.04, 0.04}}, {"s", "GPa", {0.15, -1e308, 0.15}}};
    w.write_run(run);
    w.finish();
  }
  const std::string e = error_of(write("h.toml", "format = \"hdf5\"\n" + columns +
                                                     "[[tests]]\nfile = \"big.h5\"\ngroup = \"/r\"\n"));
  EXPECT_NE(e.find(h5.string() + ": row 2, dataset \"/r/s\" (stress): must be a finite number in MPa after "
                                 "conversion from GPa, got -1e+308 GPa"),
            std::string::npos)
      << e;
  write("min.txt", "t T\n0 20\n1e307 21\n");
  EXPECT_NE(error_of(write("m.toml", "kind = \"time_series\"\n[columns]\ntime = { column = \"t\", unit = \"min\" }\n"
                                     "[[tests]]\nfile = \"min.txt\"\n"))
                .find("line 3, column 1 (\"t\"): must be a finite number in s after conversion from min"),
            std::string::npos);
}

TEST_F(MeasuredDataTest, DuplicateTestNamesAcrossPathsAreRefused) {
  write("a.txt", kGood);
  const fs::path d = description_for("a.txt");
  try {
    (void)load_measured_data(std::vector<fs::path>{d, d});
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("test name \"t1\" is also used"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace smasim::io
