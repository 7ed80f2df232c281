/// Regression, stage synthetic data (regression_synthetic.h).

#include "validation/regression_synthetic.h"

#include <cmath>
#include <cstdio>
#include <random>
#include <sstream>
#include <stdexcept>

#include "io/output_file.h"
#include "simulation/parameter_file.h"
#include "io/toml_support.h"
#include "validation/regression_compare.h"
#include "validation/regression_simulate.h"
#include "validation/regression_support.h"

namespace smasim::validation {

namespace fs = std::filesystem;
using io::Quantity;
using namespace detail;

// =========================================================== synthetic ===

models::PlantParameters synthetic_isobaric_parameters() {
  models::PlantParameters p;  // MODEL.md §5 for wire and rig (σ_0 = 150 MPa, T_amb = 20 °C)
  auto& m = p.material;
  m.youngs_modulus_mpa = 12.0e3;
  m.max_recoverable_strain = 0.042;
  m.thermal_coefficient_mpa_per_c = 0.55;
  m.martensite_finish_c = 45.0;
  m.martensite_start_c = 62.0;
  m.austenite_start_c = 68.0;
  m.austenite_finish_c = 88.0;
  m.stress_influence_m_mpa_per_c = 7.5;
  m.stress_influence_a_mpa_per_c = 9.0;
  return p;
}

namespace {

/// N(0, 1) by Box–Muller on std::mt19937_64 (both fully specified by the
/// standard, unlike std::normal_distribution), one number per two draws.
class Gaussian {
 public:
  explicit Gaussian(std::uint64_t seed) : engine_(seed) {}
  double operator()() {
    const double u1 = (static_cast<double>(engine_() >> 11) + 1.0) * 0x1.0p-53;  // (0, 1]
    const double u2 = static_cast<double>(engine_() >> 11) * 0x1.0p-53;          // [0, 1)
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * 3.14159265358979323846 * u2);
  }

 private:
  std::mt19937_64 engine_;
};

constexpr std::size_t kHeatingRows = 166, kCoolingRows = 333;
constexpr double kLowC = 30.0, kHighC = 140.0;
constexpr double kTemperatureNoiseC = 0.05, kStrainNoise = 1e-4, kStressNoiseMpa = 3.0;

std::string value18(double v) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.18f", v);
  return buffer;
}

/// One synthetic test file at `stress` (regression_synthetic.h): the
/// temperatures `clean` plus jitter, the model's strain at the nominal
/// stress plus noise, the stress column with a load cell's noise; drawn
/// from `noise` in that order.
SyntheticTest write_synthetic_test(const fs::path& dir, const std::string& file_prefix,
                                   const models::PlantParameters& p, double stress,
                                   std::vector<double> temperature, Gaussian& noise,
                                   const RegressionOptions& options) {
  SyntheticTest st;
  const std::string tag = std::to_string(static_cast<int>(stress)) + "MPa";
  st.name = "sigma_" + tag;
  st.file = file_prefix + tag + ".txt";
  st.nominal_stress_mpa = stress;
  io::MeasuredTest t;
  t.name = st.name;
  t.source = (dir / st.file).string();
  t.nominal_stress_mpa = stress;
  for (double& v : temperature) v += kTemperatureNoiseC * noise();
  t.columns[Quantity::temperature] = temperature;
  t.columns[Quantity::strain] = std::vector<double>(temperature.size(), 0.0);
  t.line.resize(temperature.size());
  const IsobaricSimulation s = simulate_isobaric(t, p, options);
  if (!s.completed())
    throw std::runtime_error("synthetic dataset: the simulation at " + tag + " failed: " + s.driver.message);
  const std::size_t peak = peak_row(temperature);
  st.true_offset = -s.strain_model[peak];
  std::vector<double> strain(temperature.size()), sigma(temperature.size());
  for (std::size_t i = 0; i < strain.size(); ++i) strain[i] = s.strain_model[i] + st.true_offset + kStrainNoise * noise();
  for (std::size_t i = 0; i < sigma.size(); ++i) sigma[i] = stress + kStressNoiseMpa * noise();
  std::string rows = "Temperature Strain Stress\n";
  for (std::size_t i = 0; i < strain.size(); ++i)
    rows += value18(temperature[i]) + ' ' + value18(strain[i]) + ' ' + value18(sigma[i]) + '\n';
  io::write_text_file(dir / st.file, rows);
  return st;
}

constexpr double kHotStartHighC = 340.0, kHotStartLowC = 140.0;

/// The README's table of the true material constants and the list of the
/// true strain offsets, shared by both synthetic datasets.
void write_known_parameters(std::ostream& readme, const models::MaterialParameters& m,
                            const std::vector<SyntheticTest>& tests) {
  readme << "| E [MPa] | eps_L | Theta [MPa/°C] | M_f | M_s | A_s | A_f [°C] | C_M | C_A [MPa/°C] |\n"
            "|---|---|---|---|---|---|---|---|---|\n"
            "| " << general(m.youngs_modulus_mpa) << " | " << general(m.max_recoverable_strain)
         << " | " << general(m.thermal_coefficient_mpa_per_c) << " | " << general(m.martensite_finish_c)
         << " | " << general(m.martensite_start_c) << " | " << general(m.austenite_start_c) << " | "
         << general(m.austenite_finish_c) << " | " << general(m.stress_influence_m_mpa_per_c) << " | "
         << general(m.stress_influence_a_mpa_per_c) << " |\n\n"
            "True strain offsets (data strain = model strain + offset):\n\n";
  for (const SyntheticTest& t : tests)
    readme << "- " << t.name << " (`" << t.file << "`): " << io::format_float(t.true_offset) << "\n";
}

}  // namespace

std::vector<SyntheticTest> write_synthetic_isobaric_dataset(const fs::path& dir, std::uint64_t seed) {
  fs::create_directories(dir);
  const models::PlantParameters p = synthetic_isobaric_parameters();
  Gaussian noise(seed);
  std::vector<SyntheticTest> tests;
  const RegressionOptions options;  // nominal stress, modified, IDA
  std::vector<double> temperature;
  for (std::size_t i = 0; i < kHeatingRows; ++i)
    temperature.push_back(kLowC + (kHighC - kLowC) * static_cast<double>(i) / (kHeatingRows - 1));
  for (std::size_t i = 1; i <= kCoolingRows; ++i)
    temperature.push_back(kHighC - (kHighC - kLowC) * static_cast<double>(i) / kCoolingRows);
  for (double stress : {50.0, 150.0, 200.0})
    tests.push_back(write_synthetic_test(dir, "isobaric_", p, stress, temperature, noise, options));

  const auto& m = p.material;
  std::ostringstream toml;
  toml << "# Dataset description (io/measured_data.h) of a SYNTHETIC dataset: generated by\n"
          "# smasim itself, smasim::validation::write_synthetic_isobaric_dataset(dir, seed = "
       << seed << "); see README.md.\n"
          "name = \"synthetic_isobaric\"\n"
          "description = \"SYNTHETIC isobaric thermal cycles generated by smasim from "
          "true_parameters.toml with seeded Gaussian noise (seed "
       << seed << ")\"\n"
          "kind = \"isobaric\"\n"
          "format = \"text\"\n"
          "delimiter = \"whitespace\"\n\n"
          "[columns]\n"
          "temperature = { column = \"Temperature\", unit = \"degC\" }\n"
          "strain = { column = \"Strain\", unit = \"1\" }       # fraction, relative to the hot state\n"
          "stress = { column = \"Stress\", unit = \"MPa\" }     # nominal + N(0, 3 MPa) load-cell noise\n";
  for (const SyntheticTest& t : tests)
    toml << "\n[[tests]]\nname = \"" << t.name << "\"\nfile = \"" << t.file
         << "\"\nnominal_stress_mpa = " << io::format_float(t.nominal_stress_mpa)
         << "\ndescription = \"synthetic; true strain offset " << io::format_float(t.true_offset) << "\"\n";
  io::write_text_file(dir / "dataset.toml", toml.str());
  io::write_text_file(dir / "true_parameters.toml",
                      simulation::to_toml(p, "synthetic_isobaric_truth",
                                  "the known parameters data/measured/synthetic_isobaric was generated from "
                                  "(validation::synthetic_isobaric_parameters)"));

  std::ostringstream readme;
  readme << "# synthetic_isobaric: a SYNTHETIC dataset (not measured)\n\n"
            "Generated by smasim itself, so that `smasim compare` and `smasim fit` work on a\n"
            "fresh machine without `../shared/data`. Every file in this folder is written by\n\n"
            "    smasim::validation::write_synthetic_isobaric_dataset(\"data/measured/synthetic_isobaric\", "
         << seed << ")\n\n"
            "(validation/regression.h). To regenerate it in place, run\n\n"
            "    SMASIM_REGENERATE_SYNTHETIC=1 build/tests/test_regression "
            "--gtest_filter=RegressionTest.SyntheticDatasetMatchesTheCommittedFiles\n\n"
            "and the same test, without the variable, checks that the committed files are what\n"
            "the function writes.\n\n"
            "## What it is\n"
            "Three isobaric thermal cycles at 50, 150 and 200 MPa in the text format of\n"
            "`../shared/data/flexinol-isobaric/` (header `Temperature Strain Stress`, whitespace\n"
            "separated; °C, strain as a fraction relative to the hot austenitic state, MPa),\n"
            << kHeatingRows + kCoolingRows << " rows each: T from " << kLowC << " to " << kHighC
         << " °C in " << kHeatingRows << " rows and back in " << kCoolingRows
         << ",\nplus N(0, " << kTemperatureNoiseC << " °C) jitter (so the measured temperature reverses now and then).\n\n"
            "How each file is made:\n"
            "1. the model (material point, modified Liang kinetics, IDA, `simulate_isobaric`:\n"
            "   pseudo-time = row index, start fully martensitic) is driven by exactly the\n"
            "   jittered temperatures at the **nominal** stress, with `true_parameters.toml`;\n"
            "2. strain = model strain − model strain at the hottest row + N(0, "
         << kStrainNoise << ");\n"
            "3. stress column = nominal + N(0, " << kStressNoiseMpa
         << " MPa) (a load cell's noise; the model saw\n"
            "   the nominal stress, so fit and compare should use `stress = \"nominal\"`).\n"
            "Gaussian numbers: Box–Muller on `std::mt19937_64` seeded with " << seed
         << ", drawn per test\n(50, 150, 200 MPa) in the order: temperature jitter, strain noise, stress noise.\n\n"
            "## The known parameters (`true_parameters.toml`)\n"
            "MODEL.md §5 defaults for wire and rig (σ_0 = 150 MPa, T_amb = 20 °C), and\n\n";
  write_known_parameters(readme, m, tests);
  readme << "\n## Use\n\n"
            "    smasim compare data/measured/synthetic_isobaric/dataset.toml "
            "--params data/measured/synthetic_isobaric/true_parameters.toml -o compare.h5\n"
            "    smasim fit data/measured/synthetic_isobaric/dataset.toml --fit data/fit/default.toml "
            "-o fit.h5 --params-out fitted.toml\n";
  io::write_text_file(dir / "README.md", readme.str());
  return tests;
}

// ------------------------------------------------- hot start, two cycles ---

models::PlantParameters synthetic_hot_start_parameters() {
  models::PlantParameters p;  // MODEL.md §5 for wire and rig (σ_0 = 150 MPa, T_amb = 20 °C)
  auto& m = p.material;
  m.youngs_modulus_mpa = 20.0e3;
  m.max_recoverable_strain = 0.025;
  m.thermal_coefficient_mpa_per_c = 0.55;
  m.martensite_finish_c = 190.0;
  m.martensite_start_c = 230.0;
  m.austenite_start_c = 240.0;
  m.austenite_finish_c = 280.0;
  m.stress_influence_m_mpa_per_c = 12.0;
  m.stress_influence_a_mpa_per_c = 14.0;
  return p;
}

std::vector<SyntheticTest> write_synthetic_hot_start_dataset(const fs::path& dir, std::uint64_t seed,
                                                             std::size_t leg_rows) {
  if (leg_rows == 0) throw std::invalid_argument("write_synthetic_hot_start_dataset: leg_rows must be at least 1");
  fs::create_directories(dir);
  const models::PlantParameters p = synthetic_hot_start_parameters();
  Gaussian noise(seed);
  const RegressionOptions options;  // nominal stress, modified, IDA
  // Hot → cold → hot → cold → hot, leg_rows rows per leg.
  std::vector<double> temperature{kHotStartHighC};
  for (int leg = 0; leg < 4; ++leg) {
    const double from = leg % 2 == 0 ? kHotStartHighC : kHotStartLowC, to = leg % 2 == 0 ? kHotStartLowC : kHotStartHighC;
    for (std::size_t i = 1; i <= leg_rows; ++i)
      temperature.push_back(from + (to - from) * static_cast<double>(i) / static_cast<double>(leg_rows));
  }
  std::vector<SyntheticTest> tests;
  for (double stress : {100.0, 200.0, 300.0})
    tests.push_back(write_synthetic_test(dir, "hot_start_", p, stress, temperature, noise, options));

  std::ostringstream toml;
  toml << "# Dataset description (io/measured_data.h) of a SYNTHETIC dataset: generated by\n"
          "# smasim itself, smasim::validation::write_synthetic_hot_start_dataset(dir, seed = "
       << seed << "); see README.md.\n"
          "name = \"synthetic_hot_start\"\n"
          "description = \"SYNTHETIC isobaric tests of a high-temperature alloy that start hot and cycle twice, "
          "generated by smasim from true_parameters.toml with seeded Gaussian noise (seed "
       << seed << ")\"\n"
          "kind = \"isobaric\"\n"
          "format = \"text\"\n"
          "delimiter = \"whitespace\"\n"
          "initial_phase = \"from_data\"   # the default: the first change cools, so from_hot\n\n"
          "[columns]\n"
          "temperature = { column = \"Temperature\", unit = \"degC\" }\n"
          "strain = { column = \"Strain\", unit = \"1\" }       # fraction, relative to the hot state\n"
          "stress = { column = \"Stress\", unit = \"MPa\" }     # nominal + N(0, 3 MPa) load-cell noise\n";
  for (const SyntheticTest& t : tests)
    toml << "\n[[tests]]\nname = \"" << t.name << "\"\nfile = \"" << t.file
         << "\"\nnominal_stress_mpa = " << io::format_float(t.nominal_stress_mpa)
         << "\ndescription = \"synthetic; true strain offset " << io::format_float(t.true_offset) << "\"\n";
  io::write_text_file(dir / "dataset.toml", toml.str());
  io::write_text_file(dir / "true_parameters.toml",
                      simulation::to_toml(p, "synthetic_hot_start_truth",
                                  "the known parameters data/measured/synthetic_hot_start was generated from "
                                  "(validation::synthetic_hot_start_parameters)"));
  const auto& m = p.material;
  std::ostringstream readme;
  readme << "# synthetic_hot_start: a SYNTHETIC dataset (not measured)\n\n"
            "Isobaric tests that start hot and cycle twice, the order of ASTM E3097 and of\n"
            "most high-temperature-alloy data, for `smasim compare` and `smasim fit` on a\n"
            "fresh machine. Every file in this folder is written by\n\n"
            "    smasim::validation::write_synthetic_hot_start_dataset(\"data/measured/synthetic_hot_start\", "
         << seed << ")\n\n"
            "(validation/regression_synthetic.h). To regenerate it in place, run\n\n"
            "    SMASIM_REGENERATE_SYNTHETIC=1 build/tests/test_regression_protocols "
            "--gtest_filter=RegressionProtocols.HotStartDatasetMatchesTheCommittedFiles\n\n"
            "## What it is\n"
            "Three tests at 100, 200 and 300 MPa (`hot_start_<stress>MPa.txt`, header\n"
            "`Temperature Strain Stress`; °C, strain as a fraction relative to the hot state, MPa),\n"
         << 4 * leg_rows + 1 << " rows each: T = " << kHotStartHighC << " → " << kHotStartLowC << " → "
         << kHotStartHighC << " → " << kHotStartLowC << " → " << kHotStartHighC << " °C, " << leg_rows
         << " rows per leg (" << general((kHotStartHighC - kHotStartLowC) / static_cast<double>(leg_rows))
         << " °C per row),\nplus N(0, " << kTemperatureNoiseC
         << " °C) jitter. The first temperature change cools, so compare and fit\n"
            "start each test with the rule `from_hot` (`initial_phase = \"from_data\"`, the default).\n\n"
            "How each file is made: as `../synthetic_isobaric/README.md` says (the model at the\n"
            "nominal stress, strain relative to the hottest row + N(0, "
         << kStrainNoise << "), stress column = nominal +\nN(0, " << kStressNoiseMpa
         << " MPa)), with the parameters below and seed " << seed << ".\n\n"
            "## The known parameters (`true_parameters.toml`)\n"
            "MODEL.md §5 defaults for wire and rig, and a high-temperature (NiTiHf-like) material:\n\n";
  write_known_parameters(readme, m, tests);
  readme << "\n## Use\n\n"
            "    smasim compare data/measured/synthetic_hot_start/dataset.toml "
            "--params data/measured/synthetic_hot_start/true_parameters.toml -o compare.h5\n"
            "    smasim fit data/measured/synthetic_hot_start/dataset.toml --fit data/fit/from_data.toml "
            "-o fit.h5 --params-out fitted.toml\n";
  io::write_text_file(dir / "README.md", readme.str());
  return tests;
}

}  // namespace smasim::validation
