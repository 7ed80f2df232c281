// The standard stiff problems of validation/stiff_problems.h through
// smasim's solver layer:
//  - the test set's mixed significant correct digits (scd) as defined;
//  - the analytic Jacobians against difference quotients;
//  - HIRES, ROBER and Van der Pol (μ = 1000, vdpolm) reach ≥ 8 scd against
//    the Bari test set's published references with ida and cvode at
//    rtol 1e-12;
//  - the Robertson DAE of SUNDIALS' idaRoberts_dns: replayed through
//    IdaIntegrator it prints the example's root times, rows and step
//    counts; through run_hybrid (ida, cvode) its root times agree with the
//    example's to the example's own accuracy;
//  - rk4 fails, with a message, on stiff problems at a large step (beyond
//    its stability bound), and dopri5 on ROBER runs out of steps;
//  - the --problems study runs and checks itself.
// The measured numbers are printed.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>
#include <vector>

#include <unistd.h>

#include "io/hdf5_file.h"
#include "validation/solver_study.h"
#include "validation/stiff_problems.h"

using namespace smasim;
using namespace smasim::validation;

namespace {

template <class P>
void expect_jacobian_matches_difference_quotients(const std::vector<double>& y) {
  P p;
  const std::size_t n = P::n;
  std::vector<double> yp(n, 0.0), r0(n), r1(n), jac(n * n);
  const double cj = 3.7;
  ASSERT_EQ(p.jacobian(0.0, cj, y, yp, jac), 0);
  for (std::size_t col = 0; col < n; ++col) {
    // Central differences along e_col of dF/dy + cj dF/dy' (exact for the
    // quadratic terms up to round-off).
    std::vector<double> ya = y, ypa = yp, yb = y, ypb = yp;
    const double h = 1e-6 * std::max(std::abs(y[col]), 1e-3);
    ya[col] += h, ypa[col] += cj * h;
    yb[col] -= h, ypb[col] -= cj * h;
    p.residual(0.0, yb, ypb, r0);
    p.residual(0.0, ya, ypa, r1);
    for (std::size_t row = 0; row < n; ++row) {
      const double fd = (r1[row] - r0[row]) / (2.0 * h);
      EXPECT_NEAR(jac[col * n + row], fd, 1e-5 * std::max(1.0, std::abs(fd)))
          << P::name() << " (" << row << ", " << col << ")";
    }
  }
}

void print(const ProblemResult& r) {
  std::printf("  %-12s %-6s rtol %-6.0e h %-6g: %s scd %6.2f  steps %7ld  evals %8ld  jacs %5ld  %.1f ms\n",
              r.problem.c_str(), r.settings.name.c_str(), r.settings.relative_tolerance,
              r.settings.step_s, r.completed ? "ok    " : "FAILED", r.scd, r.statistics.steps,
              r.statistics.residual_evaluations, r.statistics.jacobian_evaluations,
              1e3 * r.wall_time_s);
}

}  // namespace

TEST(StiffProblems, MixedSignificantDigitsIsTheTestSetsMeasure) {
  const std::vector<double> ref = {1.0, 1e-6};
  EXPECT_TRUE(std::isinf(mixed_significant_digits(ref, ref, 1e-3)));
  // Relative where |ref| ≫ atol/rtol: an error of 1e-8 on 1.0 gives 8 digits.
  EXPECT_NEAR(mixed_significant_digits(std::vector<double>{1.0 + 1e-8, 1e-6}, ref, 1e-12), 8.0, 1e-6);
  // Absolute (scaled by rtol/atol) where |ref| ≪ atol/rtol: 1e-9 on 1e-6
  // with atol/rtol = 1e-3 is 1e-9/(1e-3 + 1e-6).
  EXPECT_NEAR(mixed_significant_digits(std::vector<double>{1.0, 1e-6 + 1e-9}, ref, 1e-3),
              -std::log10(1e-9 / (1e-3 + 1e-6)), 1e-9);
  EXPECT_TRUE(std::isnan(mixed_significant_digits(std::vector<double>{std::nan(""), 0.0}, ref, 1.0)));
}

TEST(StiffProblems, AnalyticJacobiansMatchDifferenceQuotients) {
  expect_jacobian_matches_difference_quotients<Hires>({0.7, 0.1, 0.05, 0.1, 0.2, 0.3, 0.2, 0.004});
  expect_jacobian_matches_difference_quotients<Rober>({0.9, 3e-5, 0.1});
  expect_jacobian_matches_difference_quotients<VanDerPol>({1.8, -0.3});
  expect_jacobian_matches_difference_quotients<RobertsonDae>({0.9, 3e-5, 0.1});
}

TEST(StiffProblems, PublishedReferencesReachEightDigitsWithIdaAndCvode) {
  for (const std::string problem : {"hires", "rober", "vdpolm"}) {
    for (const std::string solver : {"ida", "cvode"}) {
      const ProblemResult r = solve_problem(problem, {.name = solver, .relative_tolerance = 1e-12});
      print(r);
      ASSERT_TRUE(r.completed) << problem << " " << solver << ": " << r.message;
      EXPECT_GE(r.scd, 8.0) << problem << " with " << solver;
    }
  }
  // dopri5 is accurate on the non-stiff-enough ones too, at a price.
  for (const std::string problem : {"hires", "vdpolm"}) {
    const ProblemResult r =
        solve_problem(problem, {.name = "dopri5", .relative_tolerance = 1e-10, .max_steps_per_call = 10000000});
    print(r);
    ASSERT_TRUE(r.completed) << r.message;
    EXPECT_GE(r.scd, 8.0) << problem;
  }
  // Van der Pol is stiff: dopri5's work is set by stability, not accuracy
  // (about the same number of steps at rtol 1e-4 as at 1e-8).
  const ProblemResult loose =
      solve_problem("vdpolm", {.name = "dopri5", .relative_tolerance = 1e-4, .max_steps_per_call = 10000000});
  const ProblemResult tight =
      solve_problem("vdpolm", {.name = "dopri5", .relative_tolerance = 1e-8, .max_steps_per_call = 10000000});
  print(loose);
  EXPECT_GT(static_cast<double>(loose.statistics.steps), 0.9 * static_cast<double>(tight.statistics.steps));
  EXPECT_GT(loose.statistics.steps, 500000);
}

TEST(StiffProblems, RobertsonDaeReplaysIdaRobertsDns) {
  const RobertsExampleReplay replay = replay_ida_roberts_example();
  ASSERT_TRUE(replay.completed) << replay.message;
  // The example's two root returns, in its order, to its printed 5 digits.
  ASSERT_EQ(replay.roots.size(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    std::printf("  replay root %zu: indicator %d, direction %+d, t = %.6e (example %.4e)\n", k,
                replay.roots[k].indicator, replay.roots[k].direction, replay.roots[k].t,
                RobertsonDae::example_root_times[k]);
    EXPECT_EQ(replay.roots[k].indicator, RobertsonDae::example_root_indicators[k]);
    EXPECT_EQ(replay.roots[k].direction, RobertsonDae::example_root_directions[k]);
    EXPECT_NEAR(replay.roots[k].t, RobertsonDae::example_root_times[k],
                0.5e-4 * RobertsonDae::example_root_times[k]);
  }
  // Every printed row (5 digits) and the step count at it.
  const auto& rows = RobertsonDae::example_outputs();
  const auto& nst = RobertsonDae::example_steps();
  ASSERT_EQ(replay.t.size(), rows.size());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    for (std::size_t i = 0; i < 3; ++i)
      EXPECT_NEAR(replay.y[k][i], rows[k][i], 0.5e-4 * std::abs(rows[k][i]) * 1.0001)
          << "t = " << replay.t[k] << ", y" << i + 1;
    EXPECT_EQ(replay.steps[k], nst[k]) << "t = " << replay.t[k];
  }
}

TEST(StiffProblems, RobertsonDaeRootTimesThroughTheHybridDriver) {
  std::vector<std::vector<ProblemRoot>> tight;
  for (const std::string solver : {"ida", "cvode"}) {
    // At the examples' own tolerances (ida: idaRoberts_dns's atol; cvode:
    // cvRoberts_dns's, whose y2 atol 1e-14 the reduced ODE needs as much as
    // CVODE's example does), one output at 4e10.
    const auto& atol = solver == "ida" ? RobertsonDae::example_atol : RobertsonDae::cvode_example_atol;
    const auto& printed =
        solver == "ida" ? RobertsonDae::example_root_times : RobertsonDae::cvode_example_root_times;
    const ProblemResult at_example =
        solve_problem("roberts_dae", {.name = solver,
                                      .relative_tolerance = 1e-4,
                                      .absolute_tolerances = {atol.begin(), atol.end()}});
    ASSERT_TRUE(at_example.completed) << at_example.message;
    ASSERT_EQ(at_example.roots.size(), 2u) << solver;
    const ProblemResult r = solve_problem("roberts_dae", {.name = solver, .relative_tolerance = 1e-12});
    ASSERT_TRUE(r.completed) << r.message;
    ASSERT_EQ(r.roots.size(), 2u) << solver;
    for (std::size_t k = 0; k < 2; ++k) {
      std::printf("  %-5s root %zu: rtol 1e-4 t = %.6e (its example prints %.4e), rtol 1e-12 t = %.10e\n",
                  solver.c_str(), k, at_example.roots[k].t, printed[k], r.roots[k].t);
      for (const ProblemResult* run : {&at_example, &r}) {
        EXPECT_EQ(run->roots[k].indicator, RobertsonDae::example_root_indicators[k]);
        EXPECT_EQ(run->roots[k].direction, RobertsonDae::example_root_directions[k]);
      }
      // The early root to the printed digits; the late one (sensitive at
      // rtol 1e-4: the two SUNDIALS examples differ by 1.2e-3) to 1e-3.
      EXPECT_NEAR(at_example.roots[k].t, printed[k], (k == 0 ? 0.5e-4 : 1e-3) * printed[k]) << solver;
      // The tight roots against idaRoberts_dns's: its own error at rtol 1e-4.
      EXPECT_NEAR(r.roots[k].t, RobertsonDae::example_root_times[k],
                  1e-3 * RobertsonDae::example_root_times[k])
          << solver;
    }
    tight.push_back(r.roots);
  }
  // At rtol 1e-12 ida and cvode agree on the root times to 1e-9.
  for (std::size_t k = 0; k < 2; ++k)
    EXPECT_NEAR(tight[0][k].t, tight[1][k].t, 1e-9 * tight[0][k].t) << "root " << k;
}

TEST(StiffProblems, ExplicitMethodsFailVisiblyOnStiffProblems) {
  // rk4 beyond its stability bound (|λ h| ≤ 2.78): Van der Pol (∂f2/∂y2 ≈ −3000
  // on the slow branch) at h = 1e-3 and HIRES at h = 0.05 blow up; the run
  // stops with the non-finite right-hand side named, never silently.
  for (const auto& [problem, h] : {std::pair<std::string, double>{"vdpolm", 1e-3}, {"hires", 0.05}}) {
    const ProblemResult r = solve_problem(problem, {.name = "rk4", .step_s = h});
    print(r);
    EXPECT_FALSE(r.completed) << problem << " at h = " << h;
    EXPECT_NE(r.message.find("rk4 failed at t = "), std::string::npos) << r.message;
    EXPECT_TRUE(std::isnan(r.scd));
    EXPECT_LT(r.t_reached, 0.1 * (problem == "hires" ? Hires::t_end : VanDerPol::t_end));
  }
  // … and a stable step gives an accurate answer.
  const ProblemResult stable = solve_problem("hires", {.name = "rk4", .step_s = 0.005});
  print(stable);
  ASSERT_TRUE(stable.completed) << stable.message;
  EXPECT_GE(stable.scd, 8.0);
  // dopri5 on ROBER: its step is held near 3/|λ| ≈ 3e-4 s over 1e11 s.
  const ProblemResult rober =
      solve_problem("rober", {.name = "dopri5", .relative_tolerance = 1e-6, .max_steps_per_call = 100000});
  print(rober);
  EXPECT_FALSE(rober.completed);
  EXPECT_NE(rober.message.find("too much work"), std::string::npos) << rober.message;
}

TEST(StiffProblems, ArkodeDirkDoesRobertsonWithDeducedStageDerivatives) {
  // ROBER and the Robertson DAE, whose y2 has |λ| ≈ 1e4: with each stage's
  // f_i re-evaluated at its Newton iterate, the error estimate carried
  // h|λ| times the Newton residual and DIRK failed near t = 340 s at every
  // tolerance; with f_i deduced from the stage equation it completes to
  // t = 1e11 s. Measured at rtol 1e-6: 5.65 and 5.87 significant digits.
  // The DAE's digits against IDA at rtol 1e-11 (it has no published final state).
  const ProblemResult reference = solve_problem("roberts_dae", {.name = "ida", .relative_tolerance = 1e-11});
  ASSERT_TRUE(reference.completed) << reference.message;
  for (const char* problem : {"rober", "roberts_dae"}) {
    SCOPED_TRACE(problem);
    const ProblemResult r = solve_problem(problem, {.name = "arkode", .method = "dirk", .relative_tolerance = 1e-6},
                                          reference.y_end);
    print(r);
    ASSERT_TRUE(r.completed) << r.message;
    EXPECT_GT(r.scd, 5.0);
    EXPECT_LT(r.statistics.steps, 20000);
  }
}

TEST(StiffProblems, ProblemStudyChecksItselfAndWritesItsFile) {
  const auto dir = std::filesystem::temp_directory_path() / ("smasim_test_problem_study_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::ostringstream log;
  const int status = run_solver_study({.output_directory = dir, .plots = false, .problems = true, .repeats = 1}, log);
  std::printf("%s", log.str().c_str());
  EXPECT_EQ(status, 0);
  const auto file = dir / "problems.h5";
  ASSERT_TRUE(std::filesystem::exists(file));
  EXPECT_EQ(io::read_file_status(file), "complete");
  const io::RunRecord hires = io::read_run(file, "hires/cvode");
  std::vector<std::string> names;
  for (const io::Channel& c : hires.channels) names.push_back(c.name);
  for (const char* want : {"rtol_or_h", "scd", "steps", "evaluations", "jacobians", "wall_time", "completed"})
    EXPECT_NE(std::find(names.begin(), names.end(), want), names.end()) << want;
  // What the study checks of itself is in the file: every IDA and CVODE
  // sweep point completed, and the tightest reaches 8 significant digits
  // (PublishedReferencesReachEightDigits… above), with more digits at the
  // tightest tolerance than at the loosest.
  for (const char* group : {"hires/cvode", "hires/ida", "rober/cvode", "rober/ida", "vdpolm/cvode", "vdpolm/ida"}) {
    const io::RunRecord r = io::read_run(file, group);
    std::map<std::string, std::vector<double>> c;
    for (const io::Channel& ch : r.channels) c[ch.name] = ch.values;
    ASSERT_FALSE(c["scd"].empty()) << group;
    ASSERT_EQ(c["completed"].size(), c["scd"].size()) << group;
    for (double done : c["completed"]) EXPECT_EQ(done, 1.0) << group;
    EXPECT_GE(c["scd"].back(), 8.0) << group;
    EXPECT_GT(c["scd"].back(), c["scd"].front() + 2.0) << group;
    EXPECT_LT(c["rtol_or_h"].back(), c["rtol_or_h"].front()) << group;
  }
  const io::RunRecord dae = io::read_run(file, "roberts_dae/ida");
  EXPECT_TRUE(std::any_of(dae.channels.begin(), dae.channels.end(),
                          [](const io::Channel& c) { return c.name == "root_time_digits"; }));
  std::filesystem::remove_all(dir);
}
