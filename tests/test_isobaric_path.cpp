// Tests of models/isobaric_path.h and validation/isobaric_fast.h: the
// closed-form material-point path against the IDA path (simulate_isobaric,
// i.e. simulation::simulate on a material-point scenario) on every shipped
// dataset (data/measured/synthetic_isobaric and the Flexinol tests of
// ../shared/data) and on the MODEL.md §6 minor-loop history, for every
// kinetics law and both stress inputs: the same ξ at every row to 1e-9, the
// same events (count, processes, causes, times to the root finder's
// tolerance); and the automatic-differentiation Jacobian against central
// differences of the double path.

#include "validation/isobaric_fast.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <ctime>
#include <cstdio>
#include <cmath>
#include <filesystem>
#include <limits>
#include <numeric>
#include <string>
#include <vector>

#include "models/isobaric_path.h"
#include "simulation/simulation.h"
#include "tests/shared_data.h"
#include "validation/regression.h"

using namespace smasim;
using io::Quantity;
using models::KineticsVariant;
using validation::RegressionOptions;
using validation::StressInput;
namespace fs = std::filesystem;

namespace {

const fs::path kSynthetic = fs::path(SMASIM_SOURCE_DIR) / "data/measured/synthetic_isobaric";

/// Every law smasim has (a new one is covered, and fails until
/// models/isobaric_path_impl.h has its branches).
const std::vector<KineticsVariant> kVariants = [] {
  std::vector<KineticsVariant> v;
  for (const std::string_view name : models::kinetics_names) v.push_back(models::kinetics_from_string(name));
  // Brinson has no closed form there; the path refuses it
  // (tests/test_brinson_kinetics.cpp).
  std::erase(v, KineticsVariant::brinson);
  return v;
}();

std::vector<io::MeasuredTest> flexinol_tests(const fs::path& dir) {
  std::vector<io::MeasuredTest> tests;
  for (const char* s : {"50", "150", "200"}) {
    auto t = io::load_measured_data(dir / (std::string("filtered_data_") + s + "MPa.txt"));
    tests.insert(tests.end(), t.begin(), t.end());
  }
  return tests;
}

/// The MODEL.md §6 minor-loop protocol (a): 20 → 53 → 50 → 58 → 32 → 35 →
/// 30 → 10 → 20 °C at 150 MPa, one row per 0.5 °C: reversals inside both
/// bands at the defaults, where the original laws jump.
io::MeasuredTest minor_loop_test() {
  const double corners[] = {20, 53, 50, 58, 32, 35, 30, 10, 20};
  io::MeasuredTest t;
  t.name = "minor_loops";
  t.source = "MODEL.md 6 (a)";
  t.nominal_stress_mpa = 150.0;
  std::vector<double> temperature{corners[0]};
  for (std::size_t c = 1; c < std::size(corners); ++c) {
    const int steps = static_cast<int>(std::round(std::abs(corners[c] - corners[c - 1]) / 0.5));
    for (int k = 1; k <= steps; ++k)
      temperature.push_back(corners[c - 1] + (corners[c] - corners[c - 1]) * k / steps);
  }
  t.columns[Quantity::temperature] = temperature;
  t.columns[Quantity::strain] = std::vector<double>(temperature.size(), 0.0);
  // A load that is not constant (for the measured-stress input): ±4 MPa.
  std::vector<double> stress(temperature.size());
  for (std::size_t k = 0; k < stress.size(); ++k) stress[k] = 150.0 + 4.0 * std::sin(0.37 * static_cast<double>(k));
  t.columns[Quantity::stress] = stress;
  t.line.resize(temperature.size());
  std::iota(t.line.begin(), t.line.end(), std::size_t{2});
  return t;
}

/// The IDA path's run of `test`, as simulate_isobaric sets it up, with
/// its event log (simulate_isobaric keeps only the count).
simulation::SimulationResult ida_run(const io::MeasuredTest& test, const models::PlantParameters& p,
                                     const RegressionOptions& o) {
  const std::size_t n = test.rows();
  std::vector<double> t(n);
  std::iota(t.begin(), t.end(), 0.0);
  simulation::Scenario scenario;
  scenario.name = test.name;
  scenario.kind = simulation::ScenarioKind::material_point;
  scenario.parameters = p;
  scenario.variants = {o.variant};
  scenario.temperature_c = models::InputProfile(t, test.column(Quantity::temperature), models::Interpolation::linear);
  const validation::IsobaricStress stress = validation::isobaric_stress(test, o.stress);
  scenario.sigma_mpa = o.stress == StressInput::measured
                           ? models::InputProfile(t, stress.sigma_mpa, models::Interpolation::linear)
                           : models::InputProfile::constant(stress.used_mpa);
  scenario.t_end_s = static_cast<double>(n - 1);
  scenario.output_interval_s = 1.0;
  scenario.solver = o.solver;
  return simulation::simulate(scenario, o.variant);
}

/// The IDA reference at tolerances where its own error is below the 1e-9
/// the paths are compared to: ξ is an algebraic unknown that IDA solves by
/// Newton to its tolerance, so at the fit's rtol 1e-6 (RegressionOptions)
/// the IDA ξ differs from the exact branch value by up to ~6e-8 (measured;
/// printed as "at the fit's rtol" below). The events are located to ~1e-12 s
/// at either tolerance.
RegressionOptions tight(RegressionOptions o) {
  o.solver.relative_tolerance = 1e-10;
  o.solver.absolute_tolerance = 1e-12;
  return o;
}

struct Agreement {
  double max_dxi = 0.0;
  double max_dxi_fit_tolerance = 0.0;  ///< against IDA at the fit's own rtol 1e-6
  double max_dstrain = 0.0;
  double max_dt_event = 0.0;
  std::size_t events = 0;
};

/// Fast path against IDA on one test: ξ and strain at every row, events.
Agreement check_against_ida(const io::MeasuredTest& test, const models::PlantParameters& p,
                            const RegressionOptions& o) {
  const std::string what = test.name + " " + std::string(models::to_string(o.variant)) + " " +
                           std::string(validation::to_string(o.stress));
  Agreement a;
  const validation::IsobaricSimulation ida = validation::simulate_isobaric(test, p, tight(o));
  const validation::IsobaricSimulation fast = validation::simulate_isobaric_fast(test, p, o);
  {
    const validation::IsobaricSimulation ida_fit = validation::simulate_isobaric(test, p, o);
    for (std::size_t k = 0; k < ida_fit.xi.size() && k < fast.xi.size(); ++k)
      a.max_dxi_fit_tolerance = std::max(a.max_dxi_fit_tolerance, std::abs(fast.xi[k] - ida_fit.xi[k]));
  }
  EXPECT_TRUE(ida.completed()) << what << ": " << ida.driver.message;
  if (!ida.completed()) return a;
  EXPECT_EQ(fast.xi.size(), ida.xi.size()) << what;
  for (std::size_t k = 0; k < ida.xi.size() && k < fast.xi.size(); ++k) {
    a.max_dxi = std::max(a.max_dxi, std::abs(fast.xi[k] - ida.xi[k]));
    a.max_dstrain = std::max(a.max_dstrain, std::abs(fast.strain_model[k] - ida.strain_model[k]));
  }
  EXPECT_LE(a.max_dxi, 1e-9) << what;
  EXPECT_LE(a.max_dstrain, 1e-9) << what;
  EXPECT_EQ(fast.process_changes, ida.process_changes) << what;
  EXPECT_EQ(fast.initial_xi, ida.initial_xi) << what;
  EXPECT_EQ(fast.initial_state_attributes, ida.initial_state_attributes) << what;
  EXPECT_EQ(fast.stress_note, ida.stress_note) << what;
  EXPECT_EQ(fast.start_note, ida.start_note) << what;

  // The events themselves: same processes and causes in the same order;
  // times to the root finder's tolerance (IDA at rtol 1e-6 locates a
  // band edge to ~1e-6 of a 1 s segment), ξ before/after to 1e-9 where ξ
  // is continuous, and the jumps of the original laws to 1e-6.
  const simulation::SimulationResult run = ida_run(test, p, tight(o));
  std::vector<double> t(test.rows());
  std::iota(t.begin(), t.end(), 0.0);
  const validation::IsobaricStress stress = validation::isobaric_stress(test, o.stress);
  const models::IsobaricPath<double> path =
      models::isobaric_path({t, test.column(Quantity::temperature), stress.sigma_mpa}, p, o.variant);
  EXPECT_EQ(path.changes.size(), run.changes.size()) << what;
  a.events = run.changes.size();
  for (std::size_t i = 0; i < path.changes.size() && i < run.changes.size(); ++i) {
    const models::ProcessChange &f = path.changes[i], &r = run.changes[i];
    EXPECT_EQ(f.from, r.from) << what << " event " << i;
    EXPECT_EQ(f.to, r.to) << what << " event " << i;
    EXPECT_EQ(f.cause, r.cause) << what << " event " << i << " at t = " << r.t;
    EXPECT_NEAR(f.t, r.t, 1e-5) << what << " event " << i;
    EXPECT_NEAR(f.xi_before, r.xi_before, 1e-9) << what << " event " << i;
    EXPECT_NEAR(f.xi_after, r.xi_after, 1e-9) << what << " event " << i;
    EXPECT_NEAR(f.memory_after, r.memory_after, 1e-9) << what << " event " << i;
    a.max_dt_event = std::max(a.max_dt_event, std::abs(f.t - r.t));
  }
  return a;
}

void check_dataset(const std::vector<io::MeasuredTest>& tests, const models::PlantParameters& p,
                   const std::string& name) {
  for (const StressInput stress : {StressInput::nominal, StressInput::measured}) {
    for (const KineticsVariant v : kVariants) {
      RegressionOptions o;
      o.variant = v;
      o.stress = stress;
      Agreement worst;
      for (const io::MeasuredTest& t : tests) {
        const Agreement a = check_against_ida(t, p, o);
        worst.max_dxi = std::max(worst.max_dxi, a.max_dxi);
        worst.max_dxi_fit_tolerance = std::max(worst.max_dxi_fit_tolerance, a.max_dxi_fit_tolerance);
        worst.max_dstrain = std::max(worst.max_dstrain, a.max_dstrain);
        worst.max_dt_event = std::max(worst.max_dt_event, a.max_dt_event);
        worst.events += a.events;
      }
      std::printf("%-22s %-16s %-9s max|dxi| %.2e (at the fit's rtol %.2e)  max|dstrain| %.2e  events %3zu  "
                  "max|dt_event| %.2e\n",
                  name.c_str(), std::string(models::to_string(v)).c_str(),
                  std::string(validation::to_string(stress)).c_str(), worst.max_dxi, worst.max_dxi_fit_tolerance,
                  worst.max_dstrain, worst.events, worst.max_dt_event);
    }
  }
}

}  // namespace

TEST(IsobaricPath, MatchesIdaOnTheSyntheticDataset) {
  check_dataset(io::load_measured_data(kSynthetic / "dataset.toml"), validation::synthetic_isobaric_parameters(),
                "synthetic_isobaric");
}

TEST(IsobaricPath, MatchesIdaOnTheFlexinolTests) {
  SMASIM_REQUIRE_SHARED_DATA(dir, "flexinol-isobaric", "filtered_data_50MPa.txt");
  const std::vector<io::MeasuredTest> tests = flexinol_tests(dir);
  // The Flexinol-like parameters put both bands inside the data's 30–140 °C;
  // the MODEL.md defaults put M_f below the data's coldest row (a partial
  // cooling transformation, starts inside nothing).
  check_dataset(tests, validation::synthetic_isobaric_parameters(), "flexinol (synthetic p)");
  check_dataset(tests, models::PlantParameters{}, "flexinol (defaults)");
}

TEST(IsobaricPath, MatchesIdaOnMinorLoopsWhereTheOriginalLawsJump) {
  const io::MeasuredTest t = minor_loop_test();
  check_dataset({t}, models::PlantParameters{}, "minor loops");
  // The original law really jumps here (MODEL.md §6: about 0.1 at the
  // re-heating at 50 °C), so the agreement above covers the jumps.
  const std::vector<double> time = [&] {
    std::vector<double> v(t.rows());
    std::iota(v.begin(), v.end(), 0.0);
    return v;
  }();
  const std::vector<double> sigma(t.rows(), 150.0);
  const auto path = models::isobaric_path({time, t.column(Quantity::temperature), sigma}, models::PlantParameters{},
                                          KineticsVariant::original);
  double largest_jump = 0.0;
  for (const models::ProcessChange& c : path.changes)
    largest_jump = std::max(largest_jump, std::abs(c.xi_after - c.xi_before));
  EXPECT_GT(largest_jump, 0.05);
}

TEST(IsobaricPath, StartsHotAsTheInitialPhaseRuleSays) {
  // A test that starts above A_f starts austenitic (from_cold rule: ξ = 0
  // there) and then cools: the same as IDA, and ξ_0 = 0 exactly.
  io::MeasuredTest t = minor_loop_test();
  std::vector<double>& temperature = t.columns[Quantity::temperature];
  std::reverse(temperature.begin(), temperature.end());
  for (double& v : temperature) v = 90.0 - v;  // 70 → … → 32 → … → 37 → … → 80 → 70
  const models::PlantParameters p{};
  for (const KineticsVariant v : kVariants) {
    RegressionOptions o;
    o.variant = v;
    const Agreement a = check_against_ida(t, p, o);
    EXPECT_LE(a.max_dxi, 1e-9);
  }
  const auto fast = validation::simulate_isobaric_fast(t, p, {});
  EXPECT_EQ(fast.xi.front(), 0.0);
  EXPECT_FALSE(fast.start_note.empty());
}

namespace {

/// max over rows and parameters of |J_ad − J_cd| / (|J_cd| + scale_j), with
/// J_cd central differences of the double path at h_j = 1e-6·max(|c_j|, 1).
double derivative_check(const io::MeasuredTest& test, const models::PlantParameters& p, const RegressionOptions& o) {
  constexpr std::size_t m = models::kMaterialConstantCount;
  const validation::IsobaricStrainJacobian jac = validation::isobaric_strain_jacobian(test, p, o);
  const validation::IsobaricSimulation base = validation::simulate_isobaric_fast(test, p, o);
  const std::size_t n = test.rows();
  for (std::size_t i = 0; i < n; ++i) {
    // Not bit for bit: ceres::Jet divides through a reciprocal.
    EXPECT_NEAR(jac.strain[i], base.strain_model[i], 1e-15);
    EXPECT_NEAR(jac.xi[i], base.xi[i], 1e-14);
  }
  // The cost-function form: the same derivatives chained through a
  // parametrisation (unknown 0 moves A_s and A_f together, as the fit's
  // start + width layout does; unknown 1 is eps_L scaled by 1/32).
  {
    constexpr std::size_t u = 2;
    std::vector<double> chain(m * u, 0.0);
    chain[static_cast<std::size_t>(models::MaterialConstant::A_s) * u + 0] = 1.0;
    chain[static_cast<std::size_t>(models::MaterialConstant::A_f) * u + 0] = 1.0;
    chain[static_cast<std::size_t>(models::MaterialConstant::eps_L) * u + 1] = 1.0 / 32;
    std::vector<double> strain(n), jacobian(n * u);
    validation::isobaric_strain_and_jacobian(test, p, o, chain, u, strain, jacobian);
    for (std::size_t i = 0; i < n; ++i) {
      EXPECT_EQ(strain[i], jac.strain[i]);
      const double* row = &jac.dstrain[i * m];
      EXPECT_NEAR(jacobian[i * u + 0],
                  row[static_cast<std::size_t>(models::MaterialConstant::A_s)] +
                      row[static_cast<std::size_t>(models::MaterialConstant::A_f)],
                  1e-15 * (1 + std::abs(jacobian[i * u + 0])));
      EXPECT_NEAR(jacobian[i * u + 1], row[static_cast<std::size_t>(models::MaterialConstant::eps_L)] / 32,
                  1e-15 * (1 + std::abs(jacobian[i * u + 1])));
    }
    EXPECT_THROW(validation::isobaric_strain_and_jacobian(test, p, o, chain, u, strain, std::span<double>(jacobian).first(n)),
                 std::invalid_argument);
  }
  double worst = 0.0;
  for (std::size_t j = 0; j < m; ++j) {
    const auto field = models::material_constant_fields[j];
    const double c = p.material.*field, h = 1e-6 * std::max(std::abs(c), 1.0);
    models::PlantParameters up = p, down = p;
    up.material.*field = c + h;
    down.material.*field = c - h;
    const auto sp = validation::simulate_isobaric_fast(test, up, o);
    const auto sm = validation::simulate_isobaric_fast(test, down, o);
    // The column's size, so that a column of ~0 is judged absolutely.
    double column = 0.0;
    for (std::size_t i = 0; i < n; ++i) column = std::max(column, std::abs(jac.dstrain[i * m + j]));
    for (std::size_t i = 0; i < n; ++i) {
      const double cd = (sp.strain_model[i] - sm.strain_model[i]) / (2 * h);
      const double err = std::abs(jac.dstrain[i * m + j] - cd) / (column + 1e-12);
      if (err > worst) worst = err;
      EXPECT_LE(err, 1e-5) << test.name << " " << models::to_string(o.variant) << " d strain / d "
                           << models::material_constant_names[j] << " at row " << i << ": AD "
                           << jac.dstrain[i * m + j] << ", central differences " << cd;
    }
  }
  return worst;
}

}  // namespace

TEST(IsobaricPath, AutomaticDerivativesMatchCentralDifferences) {
  const std::vector<io::MeasuredTest> synthetic = io::load_measured_data(kSynthetic / "dataset.toml");
  const io::MeasuredTest minor = minor_loop_test();
  for (const StressInput stress : {StressInput::nominal, StressInput::measured}) {
    for (const KineticsVariant v : kVariants) {
      RegressionOptions o;
      o.variant = v;
      o.stress = stress;
      double worst = 0.0;
      for (const io::MeasuredTest& t : synthetic)
        worst = std::max(worst, derivative_check(t, validation::synthetic_isobaric_parameters(), o));
      worst = std::max(worst, derivative_check(minor, models::PlantParameters{}, o));
      std::printf("derivatives %-16s %-9s max relative |AD - CD| %.2e\n", std::string(models::to_string(v)).c_str(),
                  std::string(validation::to_string(stress)).c_str(), worst);
    }
  }
}

TEST(IsobaricPath, CrossingsInsideSegmentsOnACoarseHistory) {
  // Rows 10 °C apart: every band crossing falls strictly inside a segment,
  // where the path locates it as the root of a line. Checked: against IDA,
  // the derivatives against central differences, and the crossing time
  // against its closed form t* = t_k + (A_s + σ/C_A − T_k)/T' and its
  // derivative dt*/dA_s = 1/T' (the event moves with the parameter).
  const std::vector<double> time{0, 1, 2, 3, 4, 5, 6, 7, 8};
  const std::vector<double> temperature{20, 30, 40, 50, 60, 70, 50, 30, 10};
  const std::vector<double> sigma(time.size(), 150.0);
  io::MeasuredTest t;
  t.name = "coarse";
  t.source = "test";
  t.nominal_stress_mpa = 150.0;
  t.columns[Quantity::temperature] = temperature;
  t.columns[Quantity::strain] = std::vector<double>(time.size(), 0.0);
  t.line.assign(time.size(), 1);
  const models::PlantParameters p{};
  for (const KineticsVariant v : kVariants) {
    RegressionOptions o;
    o.variant = v;
    EXPECT_LE(derivative_check(t, p, o), 1e-5);
    const Agreement a = check_against_ida(t, p, o);
    EXPECT_GT(a.events, 2u);

    auto entry_time = [&](double a_s) {
      models::PlantParameters q = p;
      q.material.austenite_start_c = a_s;
      for (const models::ProcessChange& c : models::isobaric_path({time, temperature, sigma}, q, v).changes)
        if (c.to == models::TransformationProcess::martensite_to_austenite) return c.t;
      return std::numeric_limits<double>::quiet_NaN();
    };
    const double a_s = p.material.austenite_start_c, tau_shift = 150.0 / p.material.stress_influence_a_mpa_per_c;
    const double expected = 2.0 + (a_s + tau_shift - 40.0) / 10.0;  // segment 40 → 50 °C
    EXPECT_NEAR(entry_time(a_s), expected, 1e-12) << models::to_string(v);
    EXPECT_NEAR((entry_time(a_s + 1e-3) - entry_time(a_s - 1e-3)) / 2e-3, 0.1, 1e-9) << models::to_string(v);
  }
}

// A measurement, not a test (DISABLED_: not run by ctest or CI; timings on
// a shared machine are noisy). Run it with
//   build/tests/test_isobaric_path --gtest_also_run_disabled_tests --gtest_filter='*Timing*'
// It prints (thread CPU time, median of repeats), per Flexinol test (else the synthetic ones), the median wall
// time of one IDA simulation (simulate_isobaric), of the closed-form path in
// double, and of the path with the nine-column Jacobian (ceres::Jet), and
// the fit's cost per Ceres iteration both ways: today one residual
// evaluation plus 2m simulations for central differences (m = 8 unknowns,
// data/fit/default.toml), with the fast path one Jacobian evaluation.
TEST(IsobaricPath, DISABLED_Timing) {
  std::vector<io::MeasuredTest> tests;
  const fs::path dir = test::shared_data_root() / "flexinol-isobaric";
  if (fs::is_regular_file(dir / "filtered_data_50MPa.txt"))
    tests = flexinol_tests(dir);
  else
    tests = io::load_measured_data(kSynthetic / "dataset.toml");
  const models::PlantParameters p = validation::synthetic_isobaric_parameters();
  const RegressionOptions o;
  // CPU time of this thread: on a shared machine (load 12 on 2 cores while
  // this was written) wall time measures the neighbours.
  auto cpu_now = [] {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
  };
  auto median_time = [&](int repeats, auto&& f) {
    std::vector<double> t;
    for (int r = 0; r < repeats; ++r) {
      const double t0 = cpu_now();
      f();
      t.push_back(cpu_now() - t0);
    }
    std::sort(t.begin(), t.end());
    return t[t.size() / 2];
  };
  double ida_total = 0.0, fast_total = 0.0, jet_total = 0.0;
  for (const io::MeasuredTest& t : tests) {
    const double ida = median_time(5, [&] { (void)validation::simulate_isobaric(t, p, o); });
    const double fast = median_time(51, [&] { (void)validation::simulate_isobaric_fast(t, p, o); });
    const double jet = median_time(51, [&] { (void)validation::isobaric_strain_jacobian(t, p, o); });
    std::printf("%-22s %5zu rows  IDA %8.3f ms  closed form %8.4f ms  with Jacobian %8.4f ms  (x%.0f, x%.0f)\n",
                t.name.c_str(), t.rows(), 1e3 * ida, 1e3 * fast, 1e3 * jet, ida / fast, ida / jet);
    ida_total += ida;
    fast_total += fast;
    jet_total += jet;
  }
  constexpr int unknowns = 8;
  std::printf("per Ceres iteration over the %zu tests: today (1 + 2*%d) IDA runs = %.1f ms (serial), "
              "fast path (1 Jacobian evaluation) = %.3f ms, residuals only %.3f ms\n",
              tests.size(), unknowns, 1e3 * (1 + 2 * unknowns) * ida_total, 1e3 * jet_total, 1e3 * fast_total);
  // Long tests: the first test's cycle repeated (30 times: ~15,000 rows).
  for (const int cycles : {3, 10, 30}) {
    io::MeasuredTest big = tests.front();
    for (auto& [q, column] : big.columns) {
      const std::vector<double> one = column;
      for (int r = 1; r < cycles; ++r) column.insert(column.end(), one.begin(), one.end());
    }
    big.line.resize(big.columns.begin()->second.size());
    const double big_fast = median_time(5, [&] { (void)validation::simulate_isobaric_fast(big, p, o); });
    const double big_jet = median_time(5, [&] { (void)validation::isobaric_strain_jacobian(big, p, o); });
    const double big_ida = median_time(1, [&] { (void)validation::simulate_isobaric(big, p, o); });
    std::printf("%zu rows: IDA %.1f ms, closed form %.2f ms, with Jacobian %.2f ms\n", big.rows(), 1e3 * big_ida,
                1e3 * big_fast, 1e3 * big_jet);
  }
}
