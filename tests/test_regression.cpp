// Tests of validation/regression.h: the synthetic dataset is what
// write_synthetic_isobaric_dataset writes; a measured isobaric test is
// simulated row by row from a fully martensitic start; the tangent method;
// compare (offsets, metrics, HDF5 layout, plots); the fit recovers the
// synthetic dataset's known parameters within a few of its reported standard
// errors and converges on the measured Flexinol tests from the default
// parameter file; compare and fit reject every bad-file case naming file,
// line and column.

#include "validation/regression.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "io/hdf5_file.h"
#include "simulation/parameter_file.h"
#include "io/toml_support.h"
#include "tests/shared_data.h"

using namespace smasim;
using io::Quantity;
using validation::RegressionOptions;
namespace fs = std::filesystem;

namespace {

const fs::path kSynthetic = fs::path(SMASIM_SOURCE_DIR) / "data/measured/synthetic_isobaric";
const fs::path kDefaultParams = fs::path(SMASIM_SOURCE_DIR) / "data/params/default.toml";
const fs::path kDefaultFit = fs::path(SMASIM_SOURCE_DIR) / "data/fit/default.toml";

class RegressionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("smasim_test_regression_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path write(const std::string& name, const std::string& text) const {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << text;
    return p;
  }
  fs::path dir_;
};

std::vector<io::MeasuredTest> synthetic_tests() {
  return io::load_measured_data(kSynthetic / "dataset.toml");
}

std::map<std::string, double> true_offsets() {
  std::map<std::string, double> out;
  // Written by the generator into each test's description ("true strain offset X").
  for (const io::MeasuredTest& t : synthetic_tests())
    out[t.name] = std::stod(t.description.substr(t.description.rfind(' ') + 1));
  return out;
}

std::vector<std::vector<double>> read_table(const fs::path& p) {
  std::ifstream in(p);
  std::string line;
  std::getline(in, line);  // header
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::vector<double> row;
    for (double v; s >> v;) row.push_back(v);
    rows.push_back(row);
  }
  return rows;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

bool python_plots_available() {
  return std::system("/usr/bin/python3 -c 'import matplotlib, h5py' >/dev/null 2>&1") == 0;
}

double metric(const io::RunRecord& r, const std::string& name) {
  for (const io::Scalar& s : r.metrics)
    if (s.name == name) return s.value;
  ADD_FAILURE() << "no metric " << name << " in " << r.path;
  return std::nan("");
}

}  // namespace

// ------------------------------------------------------------ dataset ---

TEST_F(RegressionTest, SyntheticDatasetMatchesTheCommittedFiles) {
  const bool regenerate = std::getenv("SMASIM_REGENERATE_SYNTHETIC") != nullptr;
  const fs::path out = regenerate ? kSynthetic : dir_ / "synthetic";
  const auto tests = validation::write_synthetic_isobaric_dataset(out, validation::kSyntheticSeed);
  ASSERT_EQ(tests.size(), 3u);
  if (regenerate) GTEST_SKIP() << "regenerated " << out.string();
  for (const validation::SyntheticTest& t : tests) {
    const auto fresh = read_table(out / t.file), committed = read_table(kSynthetic / t.file);
    ASSERT_EQ(fresh.size(), committed.size()) << t.file;
    ASSERT_EQ(fresh.size(), 499u);
    for (std::size_t i = 0; i < fresh.size(); ++i)
      for (std::size_t k = 0; k < 3; ++k)
        ASSERT_NEAR(fresh[i][k], committed[i][k], 1e-9 * std::max(1.0, std::abs(committed[i][k])))
            << t.file << " row " << i << " column " << k;
  }
  for (const char* f : {"dataset.toml", "true_parameters.toml", "README.md"})
    EXPECT_EQ(slurp(out / f), slurp(kSynthetic / f)) << f;
  // The truth file is a parameter file every command accepts.
  const models::PlantParameters truth = simulation::load_parameters(kSynthetic / "true_parameters.toml");
  EXPECT_EQ(truth.material.austenite_start_c, validation::synthetic_isobaric_parameters().material.austenite_start_c);
}

// ----------------------------------------------------------- simulate ---

TEST_F(RegressionTest, SimulationFollowsTheRowsFromAMartensiticStart) {
  const auto tests = synthetic_tests();
  const io::MeasuredTest& t = tests[1];  // 150 MPa
  const models::PlantParameters truth = validation::synthetic_isobaric_parameters();
  const validation::IsobaricSimulation s = validation::simulate_isobaric(t, truth, {});
  ASSERT_TRUE(s.completed()) << s.driver.message;
  ASSERT_EQ(s.strain_model.size(), t.rows());
  const auto& T = t.column(Quantity::temperature);
  for (std::size_t k = 0; k < t.rows(); ++k) {
    EXPECT_EQ(s.pseudo_time_s[k], static_cast<double>(k));
    EXPECT_NEAR(s.temperature_c[k], T[k], 1e-9) << k;  // the driving temperature at every row
    EXPECT_EQ(s.sigma_mpa[k], 150.0);
  }
  EXPECT_EQ(s.xi.front(), 1.0);  // fully martensitic start
  EXPECT_TRUE(s.start_note.empty()) << s.start_note;
  const std::size_t peak = validation::peak_row(T);
  EXPECT_LT(s.xi[peak], 1e-12);  // austenite at the hottest row
  EXPECT_NEAR(s.xi.back(), 1.0, 1e-9);  // back to martensite at 30 °C
  EXPECT_GE(s.process_changes, 4u);
  EXPECT_EQ(s.stress_note, "nominal 150 MPa (nominal_stress_mpa)");

  // The data are this simulation plus the true offset plus N(0, 1e-4).
  const double offset = true_offsets().at(t.name);
  double sum = 0;
  for (std::size_t k = 0; k < t.rows(); ++k) {
    const double r = s.strain_model[k] + offset - t.column(Quantity::strain)[k];
    sum += r * r;
  }
  EXPECT_NEAR(std::sqrt(sum / static_cast<double>(t.rows())), 1e-4, 1e-5);

  // Measured stress: the column row by row.
  RegressionOptions measured;
  measured.stress = validation::StressInput::measured;
  const validation::IsobaricSimulation m = validation::simulate_isobaric(t, truth, measured);
  ASSERT_TRUE(m.completed()) << m.driver.message;
  for (std::size_t k = 0; k < t.rows(); ++k)
    EXPECT_NEAR(m.sigma_mpa[k], t.column(Quantity::stress)[k], 1e-9);
  EXPECT_NE(m.strain_model[200], s.strain_model[200]);

  // Parameters that put the start inside the A band are reported.
  models::PlantParameters hot = truth;
  hot.material.austenite_start_c = -10.0;
  EXPECT_FALSE(validation::simulate_isobaric(t, hot, {}).start_note.empty());
}

TEST(TangentIntersection, CosineBranchGivesTheDerivedTemperatures) {
  // A noise-free heating/cooling cycle of the model on a fine grid.
  const models::PlantParameters p = validation::synthetic_isobaric_parameters();
  const auto& m = p.material;
  io::MeasuredTest t;
  t.name = "fine";
  t.nominal_stress_mpa = 100.0;
  std::vector<double> T;
  for (double x = 30; x <= 140 + 1e-9; x += 0.1) T.push_back(x);
  for (double x = 139.9; x >= 30 - 1e-9; x -= 0.1) T.push_back(x);
  t.columns[Quantity::temperature] = T;
  t.columns[Quantity::strain] = std::vector<double>(T.size(), 0.0);
  t.line.resize(T.size());
  const validation::IsobaricSimulation s = validation::simulate_isobaric(t, p, {});
  ASSERT_TRUE(s.completed());
  const std::size_t k = validation::peak_row(T);
  const std::span<const double> ts(T), es(s.strain_model);
  const auto h = validation::tangent_intersection(ts.subspan(0, k + 1), es.subspan(0, k + 1), true);
  const auto c = validation::tangent_intersection(ts.subspan(k), es.subspan(k), false);
  // Midpoint tangent of a cosine branch: 1/2 ∓ 1/π of the band, shifted by σ/C.
  const double wa = m.austenite_finish_c - m.austenite_start_c, wm = m.martensite_start_c - m.martensite_finish_c;
  const double u = 0.5 - 1.0 / std::numbers::pi;
  EXPECT_NEAR(h.start_c, m.austenite_start_c + 100 / m.stress_influence_a_mpa_per_c + u * wa, 0.5);
  EXPECT_NEAR(h.finish_c, m.austenite_start_c + 100 / m.stress_influence_a_mpa_per_c + (1 - u) * wa, 0.5);
  EXPECT_NEAR(c.start_c, m.martensite_finish_c + 100 / m.stress_influence_m_mpa_per_c + (1 - u) * wm, 0.5);
  EXPECT_NEAR(c.finish_c, m.martensite_finish_c + 100 / m.stress_influence_m_mpa_per_c + u * wm, 0.5);
  // No transformation (a thermal slope only): NaN, not a made-up number.
  std::vector<double> line(T.size());
  for (std::size_t i = 0; i < T.size(); ++i) line[i] = 0.04 - 2e-5 * T[i];
  const auto none = validation::tangent_intersection(ts.subspan(k), std::span<const double>(line).subspan(k), false);
  EXPECT_TRUE(std::isnan(none.start_c) && std::isnan(none.finish_c));
}

// ------------------------------------------------------------ compare ---

TEST_F(RegressionTest, CompareAtTheTrueParametersFindsTheNoiseAndTheOffsets) {
  const models::PlantParameters truth = validation::synthetic_isobaric_parameters();
  const auto offsets = true_offsets();
  for (const io::MeasuredTest& t : synthetic_tests()) {
    const validation::TestComparison c = validation::compare_test(t, truth, {});
    ASSERT_TRUE(c.simulation.completed());
    EXPECT_NEAR(c.offset, offsets.at(t.name), 3e-5) << t.name;  // closed form, ~σ/√N
    EXPECT_NEAR(c.offset_reference, offsets.at(t.name), 1e-15) << t.name;
    EXPECT_NEAR(c.all.rmse, 1e-4, 1.2e-5) << t.name;
    EXPECT_NEAR(c.heating.error.rmse, 1e-4, 2e-5) << t.name;
    EXPECT_NEAR(c.cooling.error.rmse, 1e-4, 2e-5) << t.name;
    EXPECT_LT(c.all.max_error, 5e-4);
    EXPECT_NEAR(c.all.nrmse, c.all.rmse / c.strain_range, 1e-15);
    for (auto [d, s] : {std::pair{c.heating.data.start_c, c.heating.model.start_c},
                        {c.heating.data.finish_c, c.heating.model.finish_c},
                        {c.cooling.data.start_c, c.cooling.model.start_c},
                        {c.cooling.data.finish_c, c.cooling.model.finish_c}})
      EXPECT_NEAR(d, s, 0.3) << t.name;
    EXPECT_LT(c.heating.data.start_c, c.heating.data.finish_c);
    EXPECT_GT(c.cooling.data.start_c, c.cooling.data.finish_c);
  }
}

TEST_F(RegressionTest, RunCompareWritesOneGroupPerTestWithUnitsMetricsAndPlots) {
  std::ostringstream log;
  const fs::path out = dir_ / "compare.h5";
  ASSERT_EQ(validation::run_compare({kSynthetic / "dataset.toml"}, kSynthetic / "true_parameters.toml", out, log), 0)
      << log.str();
  EXPECT_EQ(io::read_file_status(out), "complete");
  const auto runs = io::list_runs(out);
  EXPECT_EQ(runs, (std::vector<std::string>{"tests/sigma_150MPa", "tests/sigma_200MPa", "tests/sigma_50MPa"}));
  const io::RunRecord r = io::read_run(out, "tests/sigma_150MPa");
  std::map<std::string, std::string> units;
  for (const io::Channel& c : r.channels) {
    units[c.name] = c.units;
    EXPECT_EQ(c.values.size(), 499u) << c.name;
  }
  for (const char* c : {"row", "pseudo_time", "T", "sigma", "strain_measured", "strain_simulated",
                        "strain_model", "residual", "xi", "branch", "stress_measured"})
    EXPECT_TRUE(units.count(c)) << c;
  EXPECT_EQ(units["T"], "degC");
  EXPECT_EQ(units["strain_measured"], "1");
  for (const char* m : {"offset", "offset_reference", "rmse", "max_error", "nrmse", "heating_rmse",
                        "cooling_rmse", "heating_nrmse", "cooling_max_error", "data_A_s", "data_A_f",
                        "data_M_s", "data_M_f", "model_A_s", "model_A_f", "model_M_s", "model_M_f"})
    EXPECT_TRUE(std::isfinite(metric(r, m))) << m;
  EXPECT_NE(r.attributes.at("offset_method").find("closed-form least squares"), std::string::npos);
  EXPECT_NE(io::read_header(out).scenario_text.find("synthetic_isobaric"), std::string::npos);
  EXPECT_NE(log.str().find("sigma_200MPa"), std::string::npos);
  if (python_plots_available()) {
    EXPECT_TRUE(fs::exists(dir_ / "compare_overlay.png")) << log.str();
    EXPECT_TRUE(fs::exists(dir_ / "compare_residuals.png")) << log.str();
  }
  // The measured-stress option, and the default parameters (far from this wire).
  validation::CompareOptions o{.regression = {.stress = validation::StressInput::measured}, .plots = false};
  EXPECT_EQ(validation::run_compare({kSynthetic / "dataset.toml"}, {}, dir_ / "m.h5", o, log), 0);
  EXPECT_NE(io::read_run(dir_ / "m.h5", "tests/sigma_50MPa").attributes.at("stress_input").find("measured"),
            std::string::npos);
}

// ---------------------------------------------------------------- fit ---

// From the parameter file (run_fit, its file and its parameter file), then
// from the data's own estimates (fit_isobaric): the same optimum, sooner.
// One test, because the fit from the file is the expensive part (about 30 s
// of CPU) and the comparison needs it.
TEST_F(RegressionTest, FitRecoversTheSyntheticParametersAndStartingFromTheDataIsSooner) {
  std::ostringstream log;
  const fs::path out = dir_ / "fit.h5", params_out = dir_ / "fitted.toml";
  const int status = validation::run_fit({kSynthetic / "dataset.toml"}, kDefaultFit, kDefaultParams, out,
                                         params_out, {.plots = false}, log);
  std::cout << log.str();
  ASSERT_EQ(status, 0);
  const io::RunRecord fit = io::read_run(out, "fit");
  EXPECT_EQ(metric(fit, "converged"), 1.0);
  EXPECT_NEAR(metric(fit, "sigma"), 1e-4, 1e-5);  // the noise put in
  const auto& m = validation::synthetic_isobaric_parameters().material;
  std::map<std::string, double> truth{{"E", m.youngs_modulus_mpa},          {"eps_L", m.max_recoverable_strain},
                                      {"M_f", m.martensite_finish_c},       {"M_s", m.martensite_start_c},
                                      {"A_s", m.austenite_start_c},         {"A_f", m.austenite_finish_c},
                                      {"C_M", m.stress_influence_m_mpa_per_c}, {"C_A", m.stress_influence_a_mpa_per_c}};
  for (const auto& [name, v] : true_offsets()) truth["offset." + name] = v;
  std::cout << "synthetic recovery:\n  parameter            true         fitted       std.err   (fitted-true)/se\n";
  for (const auto& [name, v] : truth) {
    const double value = metric(fit, name), se = metric(fit, name + "_stderr");
    std::cout << "  " << std::left << std::setw(20) << name << std::right << std::setw(12) << v << " "
              << std::setw(12) << value << "  " << std::setw(10) << se << "  " << std::setw(6)
              << std::setprecision(2) << (value - v) / se << std::setprecision(6) << "\n";
    ASSERT_TRUE(std::isfinite(se) && se > 0) << name;
    EXPECT_LE(std::abs(value - v), 4 * se) << name << ": fitted " << value << ", true " << v << ", se " << se;
    EXPECT_LE(se, 0.02 * std::max(std::abs(v), 0.05)) << name << ": standard error too large to mean anything";
  }
  // The search started at the parameter file's values (MODEL.md §5).
  const models::PlantParameters start = simulation::load_parameters(kDefaultParams);
  EXPECT_EQ(metric(fit, "A_s_initial"), start.material.austenite_start_c);
  EXPECT_EQ(metric(fit, "M_s_initial"), start.material.martensite_start_c);
  EXPECT_EQ(metric(fit, "E_initial"), start.material.youngs_modulus_mpa);
  // The fitted parameter file is accepted and holds the fitted values.
  const models::PlantParameters fitted = simulation::load_parameters(params_out);
  EXPECT_EQ(fitted.material.austenite_start_c, metric(fit, "A_s"));
  EXPECT_EQ(fitted.material.thermal_coefficient_mpa_per_c, m.thermal_coefficient_mpa_per_c);  // not fitted
  // The test groups hold the comparison at the optimum with the fitted offsets.
  const io::RunRecord t = io::read_run(out, "tests/sigma_150MPa");
  EXPECT_EQ(metric(t, "offset"), metric(fit, "offset.sigma_150MPa"));
  EXPECT_NE(t.attributes.at("offset_method").find("fitted jointly"), std::string::npos);

  // Starting from the data (fit specification from_data = true).
  std::string text = slurp(kDefaultFit);
  text.replace(text.rfind("from_data = false"), 17, "from_data = true");
  const validation::FitSpecification spec = validation::parse_fit_specification(text, "from_data.toml", start);
  ASSERT_TRUE(spec.start_from_data);
  const validation::FitResult r = validation::fit_isobaric(synthetic_tests(), spec, start);
  EXPECT_TRUE(r.converged) << r.termination;
  EXPECT_EQ(r.from_data.size(), 7u);  // A_s, A_f, M_s, M_f, C_A, C_M, eps_L
  for (const validation::FittedValue& v : r.values) {
    if (v.name == "A_s") {
      EXPECT_NEAR(v.initial, m.austenite_start_c, 1.0);  // the estimate is already close
    }
    if (v.name == "C_M") {
      EXPECT_NEAR(v.initial, m.stress_influence_m_mpa_per_c, 0.5);
    }
    EXPECT_TRUE(std::isfinite(v.standard_error)) << v.name;
  }
  // Sooner (measured: 6 iterations against 29) …
  std::printf("iterations: %d from the data, %g from the parameter file\n", r.iterations, metric(fit, "iterations"));
  EXPECT_LT(r.iterations, metric(fit, "iterations"));
  EXPECT_LT(r.iterations, 15);
  // … and the same optimum: every value within a tenth of a standard error
  // of the fit from the file.
  for (const validation::FittedValue& v : r.values)
    EXPECT_NEAR(v.value, metric(fit, v.name), 0.1 * metric(fit, v.name + "_stderr")) << v.name;
}

TEST_F(RegressionTest, FlexinolJointFitConvergesFromTheDefaultParameterFile) {
  // ../shared/data/flexinol-isobaric: skipped on a developer's machine
  // without it, a failure in CI (tests/shared_data.h).
  SMASIM_REQUIRE_SHARED_DATA(dir, "flexinol-isobaric", "filtered_data_50MPa.txt");
  std::string description = "kind = \"isobaric\"\n[columns]\n"
                            "temperature = { column = \"Temperature\", unit = \"degC\" }\n"
                            "strain = { column = \"Strain\", unit = \"1\" }\n"
                            "stress = { column = \"Stress\", unit = \"MPa\" }\n";
  for (const char* s : {"50", "150", "200"})
    description += std::string("[[tests]]\nname = \"flexinol_") + s + "MPa\"\nfile = \"" +
                   (dir / (std::string("filtered_data_") + s + "MPa.txt")).string() +
                   "\"\nnominal_stress_mpa = " + s + "\n";
  const fs::path d = write("flexinol.toml", description);
  std::ostringstream log;
  const fs::path out = dir_ / "flexinol_fit.h5", params_out = dir_ / "flexinol_fitted.toml";
  const auto t0 = std::chrono::steady_clock::now();
  const int status = validation::run_fit({d}, kDefaultFit, kDefaultParams, out, params_out, {.plots = false}, log);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << log.str() << "joint Flexinol fit, wall time of run_fit: " << wall << " s\n";
  ASSERT_EQ(status, 0);
  const io::RunRecord fit = io::read_run(out, "fit");
  EXPECT_EQ(metric(fit, "converged"), 1.0);
  EXPECT_LT(metric(fit, "final_cost"), 0.5 * metric(fit, "initial_cost"));
  const models::PlantParameters start = simulation::load_parameters(kDefaultParams);
  // It started at data/params/default.toml (MODEL.md §5) …
  EXPECT_EQ(metric(fit, "A_s_initial"), start.material.austenite_start_c);
  EXPECT_EQ(metric(fit, "A_f_initial"), start.material.austenite_finish_c);
  EXPECT_EQ(metric(fit, "M_s_initial"), start.material.martensite_start_c);
  EXPECT_EQ(metric(fit, "M_f_initial"), start.material.martensite_finish_c);
  // … and the wire's bands are far above the defaults: the fit moved them.
  EXPECT_GT(metric(fit, "A_s") - start.material.austenite_start_c, 20.0);
  EXPECT_GT(metric(fit, "M_s") - start.material.martensite_start_c, 30.0);
  for (const char* p : {"M_f", "M_s", "A_s", "A_f", "C_M", "C_A", "eps_L", "E"}) {
    EXPECT_TRUE(std::isfinite(metric(fit, std::string(p) + "_stderr"))) << p;
    EXPECT_GT(metric(fit, std::string(p) + "_stderr"), 0.0) << p;
  }
  for (const char* s : {"50", "150", "200"}) {
    const io::RunRecord t = io::read_run(out, std::string("tests/flexinol_") + s + "MPa");
    EXPECT_LT(metric(t, "rmse"), 3e-3) << s;  // measured: 1.2-1.5e-3 (see the note of issue 5)
  }
  (void)simulation::load_parameters(params_out);
}

// ---------------------------------------------------- bad input files ---

TEST_F(RegressionTest, CompareAndFitRejectEveryBadFileNamingFileLineAndColumn) {
  struct Case {
    const char* name;
    std::string data;          ///< the data file's text
    std::string time_column;   ///< extra column mapping, e.g. a time column
    std::string temperature_unit;
    bool where_is_description;  ///< the error is in the description (units)
    std::string where;          ///< "line …, column …" part
    std::string what;
  };
  const std::string good = "Temperature Strain Stress\n30 0.04 150\n31 0.04 150\n32 0.03 150\n";
  const std::vector<Case> cases{
      {"missing_column", "Temperature Strain\n30 0.04\n31 0.04\n32 0.04\n", "", "degC", false,
       "line 1 (header)", "missing column \"Stress\""},
      {"non_numeric", "Temperature Strain Stress\n30 0.04 150\n31 0.0x4 150\n32 0.04 150\n", "", "degC", false,
       "line 3, column 2 (\"Strain\")", "not a number"},
      {"nan", "Temperature Strain Stress\n30 0.04 150\n31 NaN 150\n32 0.04 150\n", "", "degC", false,
       "line 3, column 2 (\"Strain\")", "NaN"},
      {"non_monotonic_time", "time Temperature Strain Stress\n0 30 0.04 150\n2 31 0.04 150\n1 32 0.04 150\n",
       "time = { column = \"time\", unit = \"s\" }\n", "degC", false, "line 4, column 1 (\"time\")",
       "time must increase strictly"},
      {"wrong_unit", good, "", "MPa", true, "line 3, columns.temperature.unit", "(a stress unit)"},
      {"unknown_unit", good, "", "Fahrenheit", true, "line 3, columns.temperature.unit", "(unknown unit)"},
      {"empty_file", "", "", "degC", false, "line 1", "the file is empty"},
      {"truncated_row", "Temperature Strain Stress\n30 0.04 150\n31 0.04 150\n32 0.04", "", "degC", false,
       "line 4, column 3 (\"Stress\")", "truncated row"},
  };
  for (const Case& c : cases) {
    const fs::path data = write(std::string(c.name) + ".txt", c.data);
    const fs::path description = write(std::string(c.name) + ".toml",
                                       "kind = \"isobaric\"\n[columns]\n" + c.time_column +
                                           "temperature = { column = \"Temperature\", unit = \"" +
                                           c.temperature_unit + "\" }\n"
                                           "strain = { column = \"Strain\", unit = \"1\" }\n"
                                           "stress = { column = \"Stress\", unit = \"MPa\" }\n"
                                           "[[tests]]\nname = \"bad\"\nfile = \"" +
                                           data.filename().string() + "\"\nnominal_stress_mpa = 150\n");
    const std::string where = (c.where_is_description ? description : data).string() + ": " + c.where;
    for (const bool fit : {false, true}) {
      std::ostringstream log;
      try {
        if (fit)
          (void)validation::run_fit({description}, kDefaultFit, kDefaultParams, dir_ / "f.h5", dir_ / "f.toml",
                                    {.plots = false}, log);
        else
          (void)validation::run_compare({description}, kDefaultParams, dir_ / "c.h5", {.plots = false}, log);
        ADD_FAILURE() << c.name << (fit ? " (fit)" : " (compare)") << ": accepted";
      } catch (const io::InputError& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find(where), std::string::npos) << c.name << (fit ? " (fit)" : " (compare)") << ":\n" << m;
        EXPECT_NE(m.find(c.what), std::string::npos) << c.name << ":\n" << m;
      }
      EXPECT_FALSE(fs::exists(dir_ / "c.h5") || fs::exists(dir_ / "f.h5")) << c.name << ": output written";
    }
  }
}

TEST_F(RegressionTest, FitSpecificationErrorsNameTheKey) {
  const models::PlantParameters start;
  auto error = [&](const std::string& text) {
    try {
      (void)validation::parse_fit_specification(text, "spec.toml", start);
    } catch (const io::InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error("[parameters]\nA_x = {}\n").find("spec.toml: parameters.A_x: unknown parameter"), std::string::npos);
  EXPECT_NE(error("[parameters]\nA_s = { lower = 50.0, upper = 40.0 }\n").find("parameters.A_s.lower: must be below"),
            std::string::npos);
  EXPECT_NE(error("[parameters]\nA_s = { initial = 300.0, upper = 200.0 }\n").find("parameters.A_s.initial: must lie in"),
            std::string::npos);
  // A_s above the (fixed) A_f: outside the feasible range.
  EXPECT_NE(error("[parameters]\nA_s = { initial = 60.0 }\n").find("parameters.A_s: initial value 60.0 must lie"),
            std::string::npos);
  EXPECT_NE(error("[parameters]\nC_A = { initial = 0.5 }\n").find("parameters (initial values)"), std::string::npos);
  EXPECT_NE(error("description = \"x\"\n").find("parameters: is required"), std::string::npos);
  EXPECT_NE(error("[parameters]\nE = {}\n[offsets]\nfit = 1\n").find("offsets.fit: must be true or false"),
            std::string::npos);
  EXPECT_NE(error("[parameters]\nE = {}\n[simulation]\nstress = \"peak\"\n").find("simulation.stress: must be one of"),
            std::string::npos);
  // The shipped example is valid, and names what the issue asks for.
  const validation::FitSpecification spec = validation::load_fit_specification(kDefaultFit, start);
  std::vector<std::string> names;
  for (const validation::FitParameter& f : spec.parameters) names.push_back(f.name);
  for (const char* p : {"M_f", "M_s", "A_s", "A_f", "C_M", "C_A", "eps_L", "E"})
    EXPECT_NE(std::find(names.begin(), names.end(), p), names.end()) << p;
  EXPECT_TRUE(spec.fit_offsets);
  EXPECT_FALSE(spec.start_from_data);  // the search starts at the parameter file's values
}

// ------------------------------------------------------------ active set ---

// A bound the data push against (eps_L ≤ 0.035, the truth 0.042): the fit
// must end on the bound at the optimum of the others with eps_L held there
// (solve_fit's active set), which is the fit with eps_L fixed at 0.035 from
// the start: the same cost and the same values. Ceres alone projects its
// unconstrained step onto the box, which at such a bound creeps or stops
// short: measured before the active set, this fit stopped "converged" on
// its parameter tolerance at cost 3.77e-3 (start eps_L = 0.03) or 7.83e-3
// (start 0.035) against the optimum's 1.824e-3; the PWM actuator fit at
// 9.6e-4 against 3.07e-4 (issue 12).
TEST_F(RegressionTest, AParameterWhoseOptimumLiesBeyondItsBoundIsHeldThereAtTheOthersOptimum) {
  std::string text = slurp(kDefaultFit);
  const std::string line = "eps_L = { lower = 0.005, upper = 0.12 }";
  ASSERT_NE(text.find(line), std::string::npos);
  models::PlantParameters start = validation::synthetic_isobaric_parameters();
  start.material.max_recoverable_strain = 0.03;
  const validation::FitSpecification bounded = validation::parse_fit_specification(
      std::string(text).replace(text.find(line), line.size(), "eps_L = { lower = 0.005, upper = 0.035 }"),
      "bounded.toml", start);
  const validation::FitResult r = validation::fit_isobaric(synthetic_tests(), bounded, start);
  ASSERT_TRUE(r.converged) << r.termination;
  ASSERT_EQ(r.held_at_bound, std::vector<std::string>{"eps_L"}) << r.termination;
  // Fixed at the bound from the start (eps_L not fitted).
  models::PlantParameters at_bound = start;
  at_bound.material.max_recoverable_strain = 0.035;
  const validation::FitSpecification fixed =
      validation::parse_fit_specification(std::string(text).replace(text.find(line), line.size(), ""), "fixed.toml", at_bound);
  const validation::FitResult f = validation::fit_isobaric(synthetic_tests(), fixed, at_bound);
  ASSERT_TRUE(f.converged) << f.termination;
  EXPECT_TRUE(f.held_at_bound.empty());
  EXPECT_EQ(r.parameters.material.max_recoverable_strain, 0.035);
  EXPECT_NEAR(r.final_cost, f.final_cost, 1e-7 * f.final_cost);
  // The bound binds: without it the fit reaches the noise (cost ≈ N σ²/2).
  const validation::FitResult free =
      validation::fit_isobaric(synthetic_tests(), validation::parse_fit_specification(text, "free.toml", start), start);
  ASSERT_TRUE(free.converged) << free.termination;
  EXPECT_GT(r.final_cost, 2 * free.final_cost);
  for (const validation::FittedValue& v : f.values)
    for (const validation::FittedValue& w : r.values)
      if (v.name == w.name) {
        EXPECT_NEAR(w.value, v.value, 0.01 * v.standard_error) << v.name;
      }
}
