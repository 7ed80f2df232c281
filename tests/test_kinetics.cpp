// Every kinetics law through the Kinetics interface (models/kinetics.h):
// one table of names that refuses unknown ones (also through a scenario
// file, a fit description and compare's option: exit 2 naming the key and
// the allowed names), and the analytic Jacobian of each law and of both
// DAEs built on it against difference quotients.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "models/kinetics.h"
#include "models/material_point.h"
#include "models/wire_actuator.h"

namespace fs = std::filesystem;
using namespace smasim::models;

namespace {

std::vector<KineticsVariant> all_laws() {
  std::vector<KineticsVariant> laws;
  for (const std::string_view name : kinetics_names) laws.push_back(kinetics_from_string(name));
  return laws;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class KineticsCli : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("smasim_test_kinetics_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  /// Runs `smasim ARGS`; returns the exit status, stderr in `err`.
  int smasim(const std::string& args, std::string& err) {
    const fs::path log = dir_ / "stderr.log";
    const std::string command =
        std::string(SMASIM_BINARY) + " " + args + " > /dev/null 2> '" + log.string() + "'";
    const int rc = std::system(command.c_str());
    err = slurp(log);
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  }
  void expect_names_allowed(const std::string& err) {
    for (const std::string_view name : kinetics_names)
      EXPECT_NE(err.find("\"" + std::string(name) + "\""), std::string::npos)
          << "allowed name " << name << " missing in:\n" << err;
  }
  fs::path dir_;
};

}  // namespace

TEST(KineticsNames, RoundTripAndUnknownNamesAreRefused) {
  const std::vector<KineticsVariant> laws = all_laws();
  ASSERT_EQ(laws.size(), kinetics_names.size());
  for (const KineticsVariant v : laws) {
    EXPECT_EQ(kinetics_from_string(to_string(v)), v);
    EXPECT_EQ(make_kinetics(MaterialParameters{}, v)->variant(), v);
  }
  for (const char* bad : {"", "Modified", "liang", "original ", "brinson1993"}) {
    try {
      (void)kinetics_from_string(bad);
      ADD_FAILURE() << "accepted \"" << bad << "\"";
    } catch (const UnknownKinetics& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("\"" + std::string(bad) + "\""), std::string::npos) << m;
      for (const std::string_view name : kinetics_names)
        EXPECT_NE(m.find("\"" + std::string(name) + "\""), std::string::npos) << m;
    }
  }
}

TEST_F(KineticsCli, ScenarioVariantsRefuseUnknownNames) {
  const fs::path scenario = dir_ / "s.toml", out = dir_ / "out.h5";
  std::ofstream(scenario) << "name = \"k\"\nvariants = [\"modified\", \"modifed\"]\nt_end = 0.1\n"
                             "[voltage]\ntimes = [0]\nvalues = [1.0]\n";
  std::string err;
  EXPECT_EQ(smasim("run '" + scenario.string() + "' -o '" + out.string() + "'", err), 2) << err;
  EXPECT_NE(err.find(scenario.string() + ": variants:"), std::string::npos) << err;
  EXPECT_NE(err.find("\"modifed\""), std::string::npos) << err;
  expect_names_allowed(err);
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(KineticsCli, FitDescriptionAndCompareRefuseUnknownNames) {
  const fs::path data = fs::path(SMASIM_SOURCE_DIR) / "data/measured/synthetic_isobaric/dataset.toml";
  const fs::path spec = dir_ / "fit.toml", out = dir_ / "fit.h5", params_out = dir_ / "p.toml";
  std::ofstream(spec) << "[parameters]\nA_s = {}\n[simulation]\nkinetics = \"cosine\"\n";
  std::string err;
  EXPECT_EQ(smasim("fit '" + data.string() + "' --fit '" + spec.string() + "' -o '" + out.string() +
                       "' --params-out '" + params_out.string() + "' --no-plots",
                   err),
            2)
      << err;
  EXPECT_NE(err.find(spec.string() + ": simulation.kinetics:"), std::string::npos) << err;
  EXPECT_NE(err.find("\"cosine\""), std::string::npos) << err;
  expect_names_allowed(err);
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(params_out));

  EXPECT_EQ(smasim("compare '" + data.string() + "' -o '" + out.string() +
                       "' --kinetics cosine --no-plots",
                   err),
            2)
      << err;
  EXPECT_NE(err.find("--kinetics"), std::string::npos) << err;
  EXPECT_NE(err.find("cosine"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(out));
}

// ∂ξ/∂T and ∂ξ/∂σ of every law's branch, in every mode, inside and outside
// the bands and with memories away from 0 and 1, against central
// differences of the branch itself.
TEST(KineticsJacobian, BranchPartialsMatchDifferenceQuotients) {
  const MaterialParameters m;
  for (const KineticsVariant v : all_laws()) {
    const auto k = make_kinetics(m, v);
    for (const auto mode : {TransformationProcess::none, TransformationProcess::martensite_to_austenite,
                            TransformationProcess::austenite_to_martensite}) {
      KineticsState s;
      s.process = mode;
      s.xi_m = 0.83;
      s.xi_a = 0.27;
      s.xi_hold = 0.55;
      int checked_slopes = 0;
      for (double sigma = 60.0; sigma <= 260.0; sigma += 50.0) {
        for (double temperature = 5.0; temperature <= 90.0; temperature += 1.7) {
          const BranchPartials p = k->partial_derivatives(s, temperature, sigma);
          const double h = 1e-6;
          const double dT = (k->branch(s, temperature + h, sigma).xi -
                             k->branch(s, temperature - h, sigma).xi) / (2 * h);
          const double ds = (k->branch(s, temperature, sigma + h).xi -
                             k->branch(s, temperature, sigma - h).xi) / (2 * h);
          // Away from the kinks at the band edges (the branch is clamped there).
          const double tau = mode == TransformationProcess::austenite_to_martensite
                                 ? k->tau_martensite(temperature, sigma)
                                 : k->tau_austenite(temperature, sigma);
          const double kink_distance =
              std::min({std::abs(tau - m.austenite_start_c), std::abs(tau - m.austenite_finish_c),
                        std::abs(tau - m.martensite_start_c), std::abs(tau - m.martensite_finish_c)});
          if (kink_distance < 1e-3) continue;
          EXPECT_NEAR(p.dxi_dtemperature, dT, 1e-7) << to_string(v) << " " << to_string(mode) << " T "
                                                    << temperature << " sigma " << sigma;
          EXPECT_NEAR(p.dxi_dsigma, ds, 1e-7) << to_string(v) << " " << to_string(mode) << " T "
                                              << temperature << " sigma " << sigma;
          if (p.dxi_dtemperature != 0.0) ++checked_slopes;
        }
      }
      if (mode != TransformationProcess::none) {
        EXPECT_GT(checked_slopes, 10) << to_string(v) << " " << to_string(mode);
      }
    }
  }
}

namespace {

/// dF/dy + cj dF/dy' of `system` at its consistent state (y, y') against
/// forward differences along (δy, cj δy).
template <class System>
void expect_jacobian_matches(const System& system, std::vector<double> y, std::vector<double> yp,
                             const std::string& what) {
  const std::size_t n = system.size();
  std::vector<double> r0(n), r1(n), jac(n * n);
  const double cj = 37.0, t = 0.5;
  ASSERT_EQ(static_cast<int>(system.jacobian(t, cj, y, yp, jac)), 0) << what;
  ASSERT_EQ(static_cast<int>(system.residual(t, y, yp, r0)), 0) << what;
  for (std::size_t j = 0; j < n; ++j) {
    const double h = 1e-7 * std::max(1.0, std::abs(y[j]));
    std::vector<double> y1 = y, yp1 = yp;
    y1[j] += h;
    yp1[j] += cj * h;
    system.residual(t, y1, yp1, r1);
    for (std::size_t i = 0; i < n; ++i) {
      const double fd = (r1[i] - r0[i]) / h;
      EXPECT_NEAR(jac[j * n + i], fd, 1e-5 * std::max(1.0, std::abs(fd)))
          << what << " entry (" << i << ", " << j << ")";
    }
  }
}

}  // namespace

// Both DAEs, written once against the interface, with each law running a
// transformation (ξ_br' ≠ 0): a heating ramp inside the A band and a
// cooling ramp inside the M band, at 150 MPa.
TEST(KineticsJacobian, DaeJacobiansMatchDifferenceQuotientsForEveryLaw) {
  const PlantParameters p;
  struct Ramp {
    double from_c, to_c;
    InitialPhaseRule rule;
    TransformationProcess expected;
  };
  const Ramp ramps[] = {{52.0, 60.0, InitialPhaseRule::from_cold, TransformationProcess::martensite_to_austenite},
                        {32.0, 25.0, InitialPhaseRule::from_hot, TransformationProcess::austenite_to_martensite}};
  for (const KineticsVariant v : all_laws()) {
    for (Ramp ramp : ramps) {
      // Brinson's A→M above M_s starts where σ_eff = σ − C_M(T − M_s)
      // reaches σ_s^cr (24.6 °C at 150 MPa), not at τ_M = M_s.
      if (v == KineticsVariant::brinson && ramp.rule == InitialPhaseRule::from_hot) ramp = {24.0, 19.0, ramp.rule, ramp.expected};
      const std::string what = std::string(to_string(v)) + " " + std::to_string(ramp.from_c);
      InitialPhase phase;
      phase.rule = ramp.rule;
      const InputProfile temperature({0.0, 1.0}, {ramp.from_c, ramp.to_c},
                                     Interpolation::linear);
      MaterialPointDae point(p, v, temperature, InputProfile::constant(150.0), phase);
      std::vector<double> y(point.size()), yp(point.size());
      point.initial_state(0.0, y, yp);
      ASSERT_EQ(point.kinetics_state().process, ramp.expected) << what << " (material point)";
      expect_jacobian_matches(point, y, yp, what + " material point");

      const WireActuator plant(p, v, ActuatorStart{ramp.from_c, phase});
      ActuatorDae actuator(plant, ThermalDrive::prescribed_temperature, temperature);
      std::vector<double> ya(actuator.size()), ypa(actuator.size());
      actuator.initial_state(0.0, ya, ypa);
      ASSERT_EQ(actuator.kinetics_state().process, ramp.expected) << what << " (actuator)";
      expect_jacobian_matches(actuator, ya, ypa, what + " actuator");
    }
  }
}
