// Tests of the isobaric protocols compare and fit accept (validation/
// regression.h, "Branches" and "Initial state"): the branches of any number
// of cycles starting hot or cold; the initial phase from the first
// temperature change, the same rule as `smasim run`'s [initial] (closed
// forms of the cooling branch), overridable in the dataset description;
// the hot-start synthetic dataset is what its generator writes, compares at
// its true parameters to the noise put in, branch by branch, and is
// recovered by `fit` from a start read off the data; a headerless Kelvin
// file with a BOM gives the same comparison as its Celsius twin.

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

#include "simulation/parameter_file.h"
#include "io/toml_support.h"
#include "validation/regression.h"

using namespace smasim;
using io::Quantity;
namespace fs = std::filesystem;

namespace {

const fs::path kHotStart = fs::path(SMASIM_SOURCE_DIR) / "data/measured/synthetic_hot_start";
const fs::path kDefaultParams = fs::path(SMASIM_SOURCE_DIR) / "data/params/default.toml";
const fs::path kDefaultFit = fs::path(SMASIM_SOURCE_DIR) / "data/fit/default.toml";
const fs::path kFromDataFit = fs::path(SMASIM_SOURCE_DIR) / "data/fit/from_data.toml";

class RegressionProtocols : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("smasim_test_protocols_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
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

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<io::MeasuredTest> hot_start_tests() { return io::load_measured_data(kHotStart / "dataset.toml"); }

/// A triangle wave through `corners` with `rows_per_leg` rows per leg.
std::vector<double> triangle(const std::vector<double>& corners, std::size_t rows_per_leg) {
  std::vector<double> t{corners.front()};
  for (std::size_t leg = 0; leg + 1 < corners.size(); ++leg)
    for (std::size_t i = 1; i <= rows_per_leg; ++i)
      t.push_back(corners[leg] + (corners[leg + 1] - corners[leg]) * static_cast<double>(i) / rows_per_leg);
  return t;
}

/// An isobaric test of the temperatures `t` at `stress` (strain zero).
io::MeasuredTest test_of(const std::vector<double>& t, double stress,
                         io::InitialPhaseChoice phase = io::InitialPhaseChoice::from_data) {
  io::MeasuredTest m;
  m.name = "t";
  m.source = "memory";
  m.nominal_stress_mpa = stress;
  m.initial_phase = phase;
  m.columns[Quantity::temperature] = t;
  m.columns[Quantity::strain] = std::vector<double>(t.size(), 0.0);
  m.line.resize(t.size());
  return m;
}

}  // namespace

// ----------------------------------------------------------- branches ---

TEST(ThermalBranches, SplitsAnyNumberOfCyclesStartingHotOrCold) {
  // Cold start, one cycle: heating to the peak, cooling after it (the peak
  // row in both), as peak_row splits it.
  const auto cold = triangle({30, 140, 30}, 50);
  auto b = validation::thermal_branches(cold);
  ASSERT_EQ(b.size(), 2u);
  EXPECT_TRUE(b[0].heating);
  EXPECT_EQ(b[0].first, 0u);
  EXPECT_EQ(b[0].last, validation::peak_row(cold));
  EXPECT_FALSE(b[1].heating);
  EXPECT_EQ(b[1].first, 50u);
  EXPECT_EQ(b[1].last, 100u);

  // Hot start, two cycles, with ±1 °C noise (1 % of the range, below the
  // 5 % turn threshold): four branches turning exactly at the corners.
  auto hot = triangle({340, 140, 340, 140, 340}, 40);
  for (std::size_t i = 0; i < hot.size(); ++i) hot[i] += (i % 3 == 0 ? 1.0 : -1.0) * (i % 40 == 0 ? 0.0 : 1.0);
  b = validation::thermal_branches(hot);
  ASSERT_EQ(b.size(), 4u);
  const char* labels[] = {"cooling 1", "heating 1", "cooling 2", "heating 2"};
  for (std::size_t j = 0; j < 4; ++j) {
    EXPECT_EQ(validation::branch_label(b[j]), labels[j]);
    EXPECT_EQ(b[j].first, 40 * j) << j;
    EXPECT_EQ(b[j].last, 40 * (j + 1)) << j;
  }
  // A start that wobbles before it cools still starts the first branch at
  // row 0, and a tail smaller than the threshold is no branch.
  std::vector<double> wobble{100, 101, 99.5, 100.5};
  for (const double v : triangle({100, 20}, 40)) wobble.push_back(v);
  wobble.push_back(22.0);  // 2 °C back up: 2.5 % of the range
  b = validation::thermal_branches(wobble);
  ASSERT_EQ(b.size(), 1u);
  EXPECT_FALSE(b[0].heating);
  EXPECT_EQ(b[0].first, 0u);
  EXPECT_EQ(b[0].last, wobble.size() - 1);
  // Constant temperature: one (heating) branch; no rows: none.
  b = validation::thermal_branches(std::vector<double>(5, 20.0));
  ASSERT_EQ(b.size(), 1u);
  EXPECT_TRUE(b[0].heating);
  EXPECT_TRUE(validation::thermal_branches(std::vector<double>{}).empty());
}

// ------------------------------------------------------ initial phase ---

TEST(InitialPhase, FollowsTheFirstTemperatureChangeWithTheSimulatorsRule) {
  const models::PlantParameters p = validation::synthetic_hot_start_parameters();
  const auto& m = p.material;
  const double sigma = 100.0;
  const validation::RegressionOptions options;
  // Between the bands at 100 MPa (tau_M > M_s and tau_A < A_s: 238.3 < T <
  // 247.1 degC): the history decides. Cooling first: cooled from fully
  // austenitic, xi = 0; heating first: heated from fully martensitic, xi = 1.
  const double gap = 243.0;
  ASSERT_GT(gap - sigma / m.stress_influence_m_mpa_per_c, m.martensite_start_c);
  ASSERT_LT(gap - sigma / m.stress_influence_a_mpa_per_c, m.austenite_start_c);
  const auto cools = test_of(triangle({gap, 140, 340}, 40), sigma);
  const auto heats = test_of(triangle({gap, 340, 140}, 40), sigma);
  EXPECT_EQ(validation::initial_phase_of(cools).rule, models::InitialPhaseRule::from_hot);
  EXPECT_EQ(validation::initial_phase_of(heats).rule, models::InitialPhaseRule::from_cold);
  auto s = validation::simulate_isobaric(cools, p, options);
  ASSERT_TRUE(s.completed()) << s.driver.message;
  EXPECT_EQ(s.initial_xi, 0.0);
  EXPECT_EQ(s.xi[0], 0.0);
  EXPECT_EQ(s.initial_state_attributes.at("initial_phase_rule"), "from_hot");
  EXPECT_NE(s.initial_phase_source.find("cools"), std::string::npos) << s.initial_phase_source;
  s = validation::simulate_isobaric(heats, p, options);
  EXPECT_EQ(s.initial_xi, 1.0);
  EXPECT_EQ(s.initial_state_attributes.at("initial_phase_rule"), "from_cold");
  // The description overrides it: the cooling test started from_cold.
  s = validation::simulate_isobaric(test_of(cools.column(Quantity::temperature), sigma,
                                            io::InitialPhaseChoice::from_cold), p, options);
  EXPECT_EQ(s.initial_xi, 1.0);
  EXPECT_NE(s.initial_phase_source.find("dataset description"), std::string::npos);

  // Inside the M band while cooling: the from_hot cooling branch with
  // xi_A = 0 (MODEL.md 1.5), xi = (1 + cos(pi (tau_M - M_f)/(M_s - M_f)))/2,
  // here tau_M = 210 degC: xi = 1/2.
  const double inside = 210.0 + sigma / m.stress_influence_m_mpa_per_c;
  s = validation::simulate_isobaric(test_of(triangle({inside, 140, 340}, 40), sigma), p, options);
  ASSERT_TRUE(s.completed()) << s.driver.message;
  const double tau = inside - sigma / m.stress_influence_m_mpa_per_c;
  const double expected = 0.5 * (1 + std::cos(std::numbers::pi * (tau - m.martensite_finish_c) /
                                                (m.martensite_start_c - m.martensite_finish_c)));
  EXPECT_NEAR(s.initial_xi, expected, 1e-12);
  EXPECT_NEAR(s.initial_xi, 0.5, 1e-12);
  EXPECT_NE(s.start_note.find("inside the M band"), std::string::npos) << s.start_note;
}

TEST_F(RegressionProtocols, DatasetDescriptionSetsTheInitialPhasePerTestAndRejectsOthers) {
  write("a.txt", "Temperature Strain Stress\n300 0 100\n250 0.01 100\n200 0.02 100\n");
  const fs::path d = write("d.toml",
                           "initial_phase = \"from_cold\"\n[columns]\n"
                           "temperature = { column = \"Temperature\", unit = \"degC\" }\n"
                           "strain = { column = \"Strain\", unit = \"1\" }\n"
                           "stress = { column = \"Stress\", unit = \"MPa\" }\n"
                           "[[tests]]\nname = \"a\"\nfile = \"a.txt\"\n"
                           "[[tests]]\nname = \"b\"\nfile = \"a.txt\"\ninitial_phase = \"from_data\"\n");
  const auto tests = io::load_measured_data(d);
  ASSERT_EQ(tests.size(), 2u);
  EXPECT_EQ(tests[0].initial_phase, io::InitialPhaseChoice::from_cold);
  EXPECT_EQ(tests[1].initial_phase, io::InitialPhaseChoice::from_data);
  EXPECT_EQ(validation::initial_phase_of(tests[0]).rule, models::InitialPhaseRule::from_cold);
  EXPECT_EQ(validation::initial_phase_of(tests[1]).rule, models::InitialPhaseRule::from_hot);
  const fs::path bad = write("bad.toml",
                             "[columns]\ntemperature = { column = 1, unit = \"degC\" }\n"
                             "strain = { column = 2, unit = \"1\" }\n"
                             "[[tests]]\nfile = \"a.txt\"\nnominal_stress_mpa = 100\ninitial_phase = \"hot\"\n");
  try {
    (void)io::load_measured_data(bad);
    FAIL() << "accepted initial_phase = \"hot\"";
  } catch (const io::InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("bad.toml"), std::string::npos) << what;
    EXPECT_NE(what.find("tests[0].initial_phase"), std::string::npos) << what;
    EXPECT_NE(what.find("from_hot"), std::string::npos) << what;
  }
}

// ---------------------------------------------------- hot-start dataset ---

TEST_F(RegressionProtocols, HotStartDatasetMatchesTheCommittedFiles) {
  const bool regenerate = std::getenv("SMASIM_REGENERATE_SYNTHETIC") != nullptr;
  const fs::path out = regenerate ? kHotStart : dir_ / "hot";
  const auto tests = validation::write_synthetic_hot_start_dataset(out, validation::kSyntheticSeed);
  ASSERT_EQ(tests.size(), 3u);
  if (regenerate) GTEST_SKIP() << "regenerated " << out.string();
  for (const validation::SyntheticTest& t : tests) EXPECT_EQ(slurp(out / t.file), slurp(kHotStart / t.file)) << t.file;
  for (const char* f : {"dataset.toml", "true_parameters.toml", "README.md"})
    EXPECT_EQ(slurp(out / f), slurp(kHotStart / f)) << f;
  const models::PlantParameters truth = simulation::load_parameters(kHotStart / "true_parameters.toml");
  EXPECT_EQ(truth.material.austenite_finish_c, validation::synthetic_hot_start_parameters().material.austenite_finish_c);
}

TEST_F(RegressionProtocols, HotStartCompareAtTheTrueParametersFindsTheNoiseBranchByBranch) {
  const models::PlantParameters p = simulation::load_parameters(kHotStart / "true_parameters.toml");
  const validation::RegressionOptions options;
  for (const io::MeasuredTest& t : hot_start_tests()) {
    const validation::TestComparison c = validation::compare_test(t, p, options);
    ASSERT_TRUE(c.simulation.completed()) << c.simulation.driver.message;
    EXPECT_EQ(c.simulation.initial_phase_rule, models::InitialPhaseRule::from_hot) << t.name;
    EXPECT_EQ(c.simulation.initial_xi, 0.0) << t.name;  // 340 degC: above every band
    EXPECT_NEAR(c.all.rmse, 1e-4, 2e-5) << t.name;     // the noise put in
    ASSERT_EQ(c.branches.size(), 4u) << t.name;
    for (std::size_t j = 0; j < 4; ++j) {
      const validation::BranchResult& r = c.branches[j];
      EXPECT_EQ(r.branch.heating, j % 2 == 1);
      EXPECT_EQ(r.branch.first, 40 * j);
      EXPECT_EQ(r.branch.last, 40 * (j + 1));
      EXPECT_NEAR(r.comparison.error.rmse, 1e-4, 3e-5) << t.name << " branch " << j;
      // The data's and the model's tangent temperatures agree on every
      // branch, and the second cycle repeats the first (rate-independent
      // kinetics, same extremes).
      for (const auto& [d, mdl] : {std::pair{r.comparison.data.start_c, r.comparison.model.start_c},
                                   std::pair{r.comparison.data.finish_c, r.comparison.model.finish_c}}) {
        ASSERT_TRUE(std::isfinite(d) && std::isfinite(mdl)) << t.name << " branch " << j;
        EXPECT_NEAR(d, mdl, 1.5) << t.name << " branch " << j;
      }
      if (j >= 2) {
        EXPECT_NEAR(r.comparison.model.start_c, c.branches[j - 2].comparison.model.start_c, 0.5);
        EXPECT_NEAR(r.comparison.model.finish_c, c.branches[j - 2].comparison.model.finish_c, 0.5);
      }
    }
    // The record carries the branches and where the initial phase came from.
    const io::RunRecord rec = validation::to_record(c, "tests/" + t.name);
    EXPECT_NE(rec.attributes.at("initial_phase_source").find("from_hot"), std::string::npos);
    EXPECT_EQ(rec.attributes.at("branches"),
              "cooling 1: rows 0-40; heating 1: rows 40-80; cooling 2: rows 80-120; heating 2: rows 120-160");
  }
}

TEST_F(RegressionProtocols, StartFromDataIsInsideTheBoundsAndNearTheDataOnTheHotStartSet) {
  const models::PlantParameters start = simulation::load_parameters(kDefaultParams);
  validation::FitSpecification spec = validation::load_fit_specification(kFromDataFit, start);
  ASSERT_TRUE(spec.start_from_data);
  const auto changed = validation::estimate_start_from_data(hot_start_tests(), spec, start);
  EXPECT_EQ(changed.size(), 7u);
  const auto& m = validation::synthetic_hot_start_parameters().material;
  const std::map<std::string, double> truth{{"M_f", m.martensite_finish_c}, {"M_s", m.martensite_start_c},
                                            {"A_s", m.austenite_start_c},   {"A_f", m.austenite_finish_c},
                                            {"C_M", m.stress_influence_m_mpa_per_c},
                                            {"C_A", m.stress_influence_a_mpa_per_c}};
  for (const validation::FitParameter& f : spec.parameters) {
    EXPECT_GT(f.initial, f.lower) << f.name;  // inside, not clamped to a bound
    EXPECT_LT(f.initial, f.upper) << f.name;
    if (truth.count(f.name)) {
      EXPECT_NEAR(f.initial, truth.at(f.name), f.name[0] == 'C' ? 1.5 : 3.0) << f.name;
    }
  }
  // The shipped bounds hold high-temperature alloys (transformation
  // temperatures to 400 degC and beyond).
  for (const validation::FitParameter& f : spec.parameters)
    if (f.name.size() == 3 && (f.name[0] == 'A' || f.name[0] == 'M') && f.name[1] == '_') {
      EXPECT_GE(f.upper, 400.0) << f.name;
    }
}

TEST_F(RegressionProtocols, FitRecoversTheHotStartParametersWithinTheirStandardErrors) {
  const models::PlantParameters start = simulation::load_parameters(kDefaultParams);
  const validation::FitSpecification spec = validation::load_fit_specification(kFromDataFit, start);
  const auto tests = hot_start_tests();
  const validation::FitResult r = validation::fit_isobaric(tests, spec, start);
  validation::print_fit(std::cout, r);
  ASSERT_TRUE(r.converged) << r.termination;
  EXPECT_NEAR(std::sqrt(r.sigma2), 1e-4, 1e-5);  // the noise put in
  const auto& m = validation::synthetic_hot_start_parameters().material;
  std::map<std::string, double> truth{{"E", m.youngs_modulus_mpa},          {"eps_L", m.max_recoverable_strain},
                                      {"M_f", m.martensite_finish_c},       {"M_s", m.martensite_start_c},
                                      {"A_s", m.austenite_start_c},         {"A_f", m.austenite_finish_c},
                                      {"C_M", m.stress_influence_m_mpa_per_c}, {"C_A", m.stress_influence_a_mpa_per_c}};
  for (const io::MeasuredTest& t : tests)
    truth["offset." + t.name] = std::stod(t.description.substr(t.description.rfind(' ') + 1));
  std::printf("hot-start recovery (fit wall time %.2f s, %d iterations):\n"
              "  parameter            true         fitted       std.err   (fitted-true)/se\n",
              r.wall_time_s, r.iterations);
  std::size_t checked = 0;
  for (const validation::FittedValue& v : r.values) {
    ASSERT_TRUE(truth.count(v.name)) << v.name;
    const double t = truth.at(v.name), se = v.standard_error;
    std::printf("  %-20s %12.6g %12.6g %10.3g %8.2f\n", v.name.c_str(), t, v.value, se, (v.value - t) / se);
    ASSERT_TRUE(std::isfinite(se) && se > 0) << v.name;
    EXPECT_FALSE(v.at_bound) << v.name;
    EXPECT_LE(std::abs(v.value - t), 4 * se) << v.name << ": fitted " << v.value << ", true " << t << ", se " << se;
    EXPECT_LE(se, 0.02 * std::max(std::abs(t), 0.05)) << v.name << ": standard error too large to mean anything";
    ++checked;
  }
  EXPECT_EQ(checked, truth.size());
}

TEST_F(RegressionProtocols, HeaderlessKelvinFileWithABomComparesAsItsCelsiusTwin) {
  const io::MeasuredTest celsius = hot_start_tests().front();
  std::ostringstream rows;
  rows << "\xEF\xBB\xBF" << std::setprecision(17);
  const auto& T = celsius.column(Quantity::temperature);
  const auto& e = celsius.column(Quantity::strain);
  for (std::size_t i = 0; i < celsius.rows(); ++i) rows << T[i] + 273.15 << "," << e[i] << "\n";
  write("kelvin.csv", rows.str());
  const fs::path d = write("kelvin.toml",
                           "header = false\ndelimiter = \"comma\"\n[columns]\n"
                           "temperature = { column = 1, unit = \"K\" }\nstrain = { column = 2, unit = \"1\" }\n"
                           "[[tests]]\nname = \"kelvin\"\nfile = \"kelvin.csv\"\nnominal_stress_mpa = " +
                               io::format_float(*celsius.nominal_stress_mpa) + "\n");
  const io::MeasuredTest kelvin = io::load_measured_data(d).front();
  ASSERT_EQ(kelvin.rows(), celsius.rows());
  const models::PlantParameters p = simulation::load_parameters(kHotStart / "true_parameters.toml");
  const validation::RegressionOptions options;
  const auto a = validation::compare_test(celsius, p, options), b = validation::compare_test(kelvin, p, options);
  EXPECT_EQ(b.simulation.initial_phase_rule, models::InitialPhaseRule::from_hot);
  ASSERT_EQ(b.branches.size(), a.branches.size());
  // The same temperatures to the rounding of +273.15 and back (1e-13 degC).
  EXPECT_NEAR(b.all.rmse, a.all.rmse, 1e-9);
  EXPECT_NEAR(b.offset, a.offset, 1e-9);
  for (std::size_t j = 0; j < a.branches.size(); ++j) {
    EXPECT_NEAR(b.branches[j].comparison.data.start_c, a.branches[j].comparison.data.start_c, 1e-6);
    EXPECT_NEAR(b.branches[j].comparison.model.finish_c, a.branches[j].comparison.model.finish_c, 1e-6);
  }
}
