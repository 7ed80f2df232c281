/// Tests of io/parameter_file: the shipped parameter files, the round trip
/// through to_toml, and that every kind of bad input is reported with the
/// file and the key.

#include "simulation/parameter_file.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#ifndef SMASIM_SOURCE_DIR
#error "SMASIM_SOURCE_DIR must name the repository root (tests/CMakeLists.txt defines it)"
#endif

namespace smasim::simulation {
using namespace smasim::io;
namespace {

const std::filesystem::path kParamsDir = std::filesystem::path(SMASIM_SOURCE_DIR) / "data" / "params";

/// Compares every field; the struct has no operator== on purpose (doubles).
void expect_same(const models::PlantParameters& a, const models::PlantParameters& b) {
#define SMASIM_EXPECT_FIELD(f) EXPECT_EQ(a.f, b.f) << #f
  SMASIM_EXPECT_FIELD(material.youngs_modulus_mpa);
  SMASIM_EXPECT_FIELD(material.max_recoverable_strain);
  SMASIM_EXPECT_FIELD(material.thermal_coefficient_mpa_per_c);
  SMASIM_EXPECT_FIELD(material.martensite_finish_c);
  SMASIM_EXPECT_FIELD(material.martensite_start_c);
  SMASIM_EXPECT_FIELD(material.austenite_start_c);
  SMASIM_EXPECT_FIELD(material.austenite_finish_c);
  SMASIM_EXPECT_FIELD(material.stress_influence_m_mpa_per_c);
  SMASIM_EXPECT_FIELD(material.stress_influence_a_mpa_per_c);
  SMASIM_EXPECT_FIELD(wire.diameter);
  SMASIM_EXPECT_FIELD(wire.length);
  SMASIM_EXPECT_FIELD(wire.density);
  SMASIM_EXPECT_FIELD(wire.specific_heat);
  SMASIM_EXPECT_FIELD(wire.resistance_per_length);
  SMASIM_EXPECT_FIELD(wire.heat_transfer_coefficient);
  SMASIM_EXPECT_FIELD(wire.latent_heat);
  SMASIM_EXPECT_FIELD(rig.pulley_radius);
  SMASIM_EXPECT_FIELD(rig.spring_stiffness);
  SMASIM_EXPECT_FIELD(rig.preload_stress_mpa);
  SMASIM_EXPECT_FIELD(rig.inertia);
  SMASIM_EXPECT_FIELD(rig.damping);
  SMASIM_EXPECT_FIELD(rig.ambient_temperature_c);
  SMASIM_EXPECT_FIELD(rig.max_voltage);
#undef SMASIM_EXPECT_FIELD
}

/// The message of the InputError that `parse_parameters(text, source)`
/// throws; fails the test when nothing or something else is thrown.
std::string error_of(const std::string& text, const std::string& source) {
  try {
    parse_parameters(text, source);
  } catch (const InputError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "threw something other than InputError: " << e.what();
    return {};
  }
  ADD_FAILURE() << "no InputError for:\n" << text;
  return {};
}

/// A file under the test's own temporary directory, removed at the end.
class TempFile {
 public:
  TempFile(const std::string& name, const std::string& text)
      : path_(std::filesystem::temp_directory_path() /
              ("smasim_test_parameter_file_" + std::to_string(::getpid()) + "_" + name)) {
    std::ofstream(path_) << text;
  }
  ~TempFile() {
    std::error_code ec;
    std::filesystem::remove(path_, ec);
  }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

TEST(ParameterFile, DefaultFileIsTheStructDefault) {
  expect_same(load_parameters(kParamsDir / "default.toml"), models::PlantParameters{});
}

TEST(ParameterFile, StiffFileIsTheDefaultWithSmallInertia) {
  models::PlantParameters expected;
  expected.rig.inertia = 1e-6;
  expect_same(load_parameters(kParamsDir / "stiff.toml"), expected);
}

TEST(ParameterFile, EmptyTextGivesDefaults) {
  expect_same(parse_parameters("", "empty.toml"), models::PlantParameters{});
}

TEST(ParameterFile, MissingKeysKeepDefaultsAndIntegersAreNumbers) {
  const auto p = parse_parameters(
      "name = \"partial\"\n[rig]\nK = 60\nV_max = 5\n[wire]\nH = 24.2e3\n", "partial.toml");
  models::PlantParameters expected;
  expected.rig.spring_stiffness = 60.0;
  expected.rig.max_voltage = 5.0;
  expected.wire.latent_heat = 24.2e3;
  expect_same(p, expected);
}

TEST(ParameterFile, InlineTablesAndDottedKeysAreTOML) {
  const auto p = parse_parameters("rig = { J = 2e-4 }\nwire.length = 0.5\n", "inline.toml");
  models::PlantParameters expected;
  expected.rig.inertia = 2e-4;
  expected.wire.length = 0.5;
  expect_same(p, expected);
}

TEST(ParameterFile, RoundTripOfDefaultsIsExact) {
  const models::PlantParameters p;
  expect_same(parse_parameters(to_toml(p), "defaults-written"), p);
}

TEST(ParameterFile, RoundTripOfAwkwardValuesIsExact) {
  models::PlantParameters p;
  // Values without a short decimal form, extreme exponents, integers.
  p.material.youngs_modulus_mpa = 26300.000000000004;
  p.material.max_recoverable_strain = 1.0 / 30.0;
  p.material.thermal_coefficient_mpa_per_c = 0.1 + 0.2;
  // (Inside the physical ranges of models::validate, at their edges.)
  p.material.martensite_finish_c = std::nextafter(-273.15, 0.0);
  p.material.martensite_start_c = std::nextafter(18.4, 100.0);
  p.material.austenite_finish_c = 1000.0;
  p.material.stress_influence_a_mpa_per_c = std::nextafter(1000.0, 0.0);
  p.wire.diameter = 1.2345678901234567e-4;
  p.wire.density = 6450.5;
  p.wire.latent_heat = std::numeric_limits<double>::min();
  p.rig.spring_stiffness = 0.0;
  p.rig.damping = 0.0;
  p.rig.inertia = 1.0000000000000002e-15;
  p.rig.ambient_temperature_c = -5.0;
  p.rig.max_voltage = 3.0;
  ASSERT_TRUE(models::validate(p).empty());
  const std::string text = to_toml(p, "fit \"run 7\"", "fitted\\to data\nline two, µ");
  expect_same(parse_parameters(text, "written.toml"), p);
}

TEST(ParameterFile, WrittenFileHasEveryKeyWithItsUnit) {
  const std::string text = to_toml(models::PlantParameters{});
  for (const char* line : {"[material]", "[wire]", "[rig]", "E = 26300.0", "eps_L = 0.067",
                           "diameter = 0.00015", "J = 5e-04", "H = 0.0", "T_amb = 20.0"}) {
    EXPECT_NE(text.find(line), std::string::npos) << line << "\n" << text;
  }
  for (const char* unit : {"[MPa]", "[MPa/°C]", "[°C]", "[m]", "[kg/m³]", "[J/(kg K)]", "[Ω/m]",
                           "[W/(m² K)]", "[J/kg]", "[N/m]", "[kg m²]", "[N m s/rad]", "[V]"}) {
    EXPECT_NE(text.find(unit), std::string::npos) << unit;
  }
}

/// One row: a bad file, and what its error message must contain besides the
/// file name.
struct BadInput {
  std::string name;
  std::string text;
  std::vector<std::string> expected;  ///< substrings of the message
};

// gtest prints a parameter as its row name, not as a byte dump.
void PrintTo(const BadInput& row, std::ostream* out) { *out << row.name; }

class BadParameterFile : public ::testing::TestWithParam<BadInput> {};

TEST_P(BadParameterFile, ThrowsInputErrorNamingFileAndKey) {
  const std::string source = "bad_" + GetParam().name + ".toml";
  const std::string message = error_of(GetParam().text, source);
  EXPECT_EQ(message.rfind(source + ": ", 0), 0u) << "message must start with the file:\n" << message;
  for (const std::string& part : GetParam().expected) {
    EXPECT_NE(message.find(part), std::string::npos) << "missing \"" << part << "\" in:\n" << message;
  }
}

// clang-format off
const BadInput kBadInputs[] = {
    {"unknown_key",       "[material]\nE = 1\nYoung = 2\n",
                          {"material.Young: unknown key", "E, eps_L, Theta, M_f, M_s, A_s, A_f, C_M, C_A"}},
    {"wrong_case_key",    "[rig]\nj = 1e-6\n", {"rig.j: unknown key", "R, K, sigma_0, J, rho, T_amb, V_max"}},
    {"unknown_table",     "[materials]\nE = 1\n", {"materials: unknown table", "[material], [wire], [rig]"}},
    {"unknown_subtable",  "[wire.extra]\nx = 1\n", {"wire.extra: unknown table", "diameter, length"}},
    {"unknown_top_key",   "base = \"default\"\n", {"base: unknown key", "name, description"}},
    {"string_for_number", "[material]\nE = \"26.3e3\"\n", {"material.E: must be a number (MPa), got a string \"26.3e3\""}},
    {"bool_for_number",   "[rig]\nK = true\n", {"rig.K: must be a number (N/m), got a boolean true"}},
    {"array_for_number",  "[wire]\nh = [1, 2]\n", {"wire.h: must be a number", "got an array"}},
    {"table_not_table",   "material = 5\n", {"material: must be a table, got an integer 5"}},
    {"name_not_string",   "name = 5\n", {"name: must be a string, got an integer 5"}},
    {"nan",               "[material]\nTheta = nan\n", {"material.Theta: must be a finite number (MPa/°C), got nan"}},
    {"inf",               "[wire]\ndiameter = inf\n", {"wire.diameter: must be a finite number (m), got inf"}},
    {"minus_inf",         "[rig]\nT_amb = -inf\n", {"rig.T_amb: must be a finite number", "got -inf"}},
    {"ordering_A",        "[material]\nA_s = 50\n", {"material.A_f: must be greater than material.A_s (50 °C), got 49"}},
    {"ordering_M",        "[material]\nM_f = 20.0\n", {"material.M_s: must be greater than material.M_f (20 °C), got 18.4"}},
    {"CA_below_Theta",    "[material]\nC_A = 0.5\n", {"material.C_A: must be greater than material.Theta (0.55 MPa/°C), got 0.5"}},
    {"negative_J",        "[rig]\nJ = -1e-6\n", {"rig.J: must be greater than 0", "got -1e-06"}},
    {"syntax_error",      "[material]\nE = 26.3e3 x\n", {"not valid TOML", "E = 26.3e3 x", " 2 |"}},
    {"duplicate_key",     "[rig]\nJ = 1\nJ = 2\n", {"not valid TOML", "J = 2"}},
};
// clang-format on

INSTANTIATE_TEST_SUITE_P(Cases, BadParameterFile, ::testing::ValuesIn(kBadInputs),
                         [](const auto& info) { return info.param.name; });

TEST(ParameterFile, EveryFileProblemIsReportedOnePerLine) {
  const std::string message =
      error_of("colour = 1\n[material]\nE = \"x\"\nTheta = nan\n[rig]\nfoo = 2\n", "many.toml");
  EXPECT_NE(message.find("many.toml: colour: unknown key"), std::string::npos) << message;
  EXPECT_NE(message.find("\nmany.toml: material.E: must be a number"), std::string::npos) << message;
  EXPECT_NE(message.find("\nmany.toml: material.Theta: must be a finite number"), std::string::npos) << message;
  EXPECT_NE(message.find("\nmany.toml: rig.foo: unknown key"), std::string::npos) << message;
}

TEST(ParameterFile, EveryConstraintViolationIsReportedOnePerLine) {
  const std::string message =
      error_of("[material]\nA_s = 60\nC_M = 0.5\n[wire]\nlength = 0\n[rig]\nV_max = -4\n", "phys.toml");
  const std::vector<std::string> expected = {
      "phys.toml: material.A_f: must be greater than material.A_s (60 °C), got 49",
      "phys.toml: material.C_M: must be greater than material.Theta (0.55 MPa/°C), got 0.5",
      "phys.toml: wire.length: must be greater than 0 m, got 0",
      "phys.toml: rig.V_max: must be greater than 0 V, got -4",
  };
  std::string joined;
  for (const auto& line : expected) joined += (joined.empty() ? "" : "\n") + line;
  EXPECT_EQ(message, joined);
}

TEST(ParameterFile, EveryKeyValidateNamesIsAFileKey) {
  // validate (models/) and the parser (io/) spell the keys separately; a key
  // set to nan in a file must come back as a finiteness problem of that same
  // key, never as "unknown key".
  models::PlantParameters all_nan;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  all_nan.material = {nan, nan, nan, nan, nan, nan, nan, nan, nan};
  all_nan.wire = {nan, nan, nan, nan, nan, nan, nan};
  all_nan.rig = {nan, nan, nan, nan, nan, nan, nan};
  const auto violations = models::validate(all_nan);
  ASSERT_EQ(violations.size(), 23u);
  for (const auto& v : violations) {
    const auto dot = v.key.find('.');
    ASSERT_NE(dot, std::string::npos) << v.key;
    const std::string text = "[" + v.key.substr(0, dot) + "]\n" + v.key.substr(dot + 1) + " = nan\n";
    EXPECT_NE(error_of(text, "k.toml").find("k.toml: " + v.key + ": must be a finite number"),
              std::string::npos)
        << v.key;
  }
}

TEST(ParameterFile, MissingFileNamesTheFile) {
  const auto path = kParamsDir / "does_not_exist.toml";
  try {
    load_parameters(path);
    FAIL() << "no InputError";
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(path.string()), std::string::npos) << message;
    EXPECT_NE(message.find("cannot be read"), std::string::npos) << message;
  }
}

TEST(ParameterFile, DirectoryIsNotAFile) {
  EXPECT_THROW(load_parameters(kParamsDir), InputError);
}

TEST(ParameterFile, LoadedFileErrorsNameThePath) {
  const TempFile file("bad.toml", "[rig]\nsigma_0 = 0\n");
  try {
    load_parameters(file.path());
    FAIL() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), file.path().string() + ": rig.sigma_0: must be greater than 0 MPa, got 0");
  }
}

TEST(ParameterFile, LoadedFileSyntaxErrorShowsTheLine) {
  const TempFile file("syntax.toml", "# comment\n[wire]\nh = = 100\n");
  try {
    load_parameters(file.path());
    FAIL() << "no InputError";
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_EQ(message.rfind(file.path().string() + ": not valid TOML", 0), 0u) << message;
    EXPECT_NE(message.find(" 3 | h = = 100"), std::string::npos) << message;
  }
}

TEST(ParameterFile, WrittenFileLoads) {
  models::PlantParameters p;
  p.rig.inertia = 1.0000000000000002e-15;
  const TempFile file("written.toml", to_toml(p, "stiff", "written by the test"));
  expect_same(load_parameters(file.path()), p);
}

}  // namespace
// ---------------------------------------------------------------------------
// [load] (models/load.h): the kind by name, its keys, and the keys of the
// other loads refused.

void expect_same_load(const models::PlantParameters& a, const models::PlantParameters& b) {
  expect_same(a, b);
  EXPECT_EQ(a.load.kind, b.load.kind);
  EXPECT_EQ(a.load.mass, b.load.mass);
  EXPECT_EQ(a.load.stiffness, b.load.stiffness);
  EXPECT_EQ(a.load.preload, b.load.preload);
  EXPECT_EQ(a.load.damping, b.load.damping);
}

TEST(ParameterFile, LinearRigFileReadsItsLoadAndRoundTrips) {
  const models::PlantParameters p = load_parameters(kParamsDir / "linear_pwm.toml");
  EXPECT_EQ(p.load.kind, models::LoadKind::linear);
  EXPECT_EQ(p.load.mass, 0.020);
  EXPECT_EQ(p.load.stiffness, 61.5);
  EXPECT_EQ(p.load.preload, 19.6);
  EXPECT_EQ(p.load.damping, 2.66);
  EXPECT_EQ(p.wire.diameter, 0.5e-3);
  const std::string text = to_toml(p);
  EXPECT_NE(text.find("[load]\ntype = \"linear\""), std::string::npos) << text;
  EXPECT_EQ(text.find("\nR = "), std::string::npos) << text;  // the pulley's keys are not written
  expect_same_load(parse_parameters(text, "linear-written"), p);

  models::PlantParameters weight;
  weight.load.kind = models::LoadKind::dead_weight;
  weight.load.mass = 0.125;
  weight.load.damping = 0.0;
  const std::string weight_text = to_toml(weight);
  EXPECT_EQ(weight_text.find("stiffness"), std::string::npos) << weight_text;
  expect_same_load(parse_parameters(weight_text, "weight-written"), weight);
}

TEST(ParameterFile, RotaryFileIsWrittenWithoutALoadTable) {
  // Every output stores the resolved parameters as to_toml writes them: a
  // rotary plant's text is what it was before loads were a component.
  const std::string text = to_toml(models::PlantParameters{});
  EXPECT_EQ(text.find("[load]"), std::string::npos);
  EXPECT_EQ(parse_parameters("[load]\ntype = \"rotary\"\n", "r.toml").load.kind, models::LoadKind::rotary);
}

TEST(ParameterFile, LoadKeysOfAnotherLoadAreRefused) {
  struct Row {
    std::string text, expected;
  };
  const std::vector<Row> rows{
      {"[load]\ntype = \"spring\"\n",
       "l.toml: load.type: must be one of \"rotary\", \"linear\", \"dead_weight\", got a string \"spring\""},
      {"[load]\ntype = 3\n", "l.toml: load.type: must be one of"},
      {"[load]\nmass = 0.1\n", "l.toml: load.mass: is not used by load.type = \"rotary\""},
      {"[load]\ntype = \"linear\"\n[rig]\nK = 50\n",
       "l.toml: rig.K: describes the rotary load (pulley, spring, rotor) but load.type is \"linear\""},
      {"[load]\ntype = \"dead_weight\"\nstiffness = 10\n",
       "l.toml: load.stiffness: is not used by load.type = \"dead_weight\""},
      {"[load]\ntype = \"linear\"\nmass = -1\n", "l.toml: load.mass: must be greater than 0 kg, got -1"},
      {"[load]\ntype = \"linear\"\nfriction = 1\n", "l.toml: load.friction: unknown key; [load] allows type, mass"},
      // 1000 N on a 150 µm wire is 56.6 GPa.
      {"[load]\ntype = \"linear\"\npreload = 1000\n",
       "l.toml: load.preload: gives a wire preload stress F_0/A_w of 56588"},
  };
  for (const Row& r : rows) EXPECT_NE(error_of(r.text, "l.toml").find(r.expected), std::string::npos) << r.text;
  // Every [load] number is checked for finiteness on its own key.
  for (const char* key : {"mass", "stiffness", "preload", "damping"}) {
    const std::string text = std::string("[load]\ntype = \"linear\"\n") + key + " = nan\n";
    EXPECT_NE(error_of(text, "l.toml").find(std::string("l.toml: load.") + key + ": must be a finite number"),
              std::string::npos)
        << key;
  }
}

}  // namespace smasim::simulation
