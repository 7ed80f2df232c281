// Newton convergence failures, forced, through the hybrid driver and the
// command line (robustness item "Solver failures: forced convergence
// failure"). Each run must stop, say where (the time), why (the return code
// in words and the package's own message) and in what state, and keep the
// rows computed before the failure.
//
//  - Finite-time blow-up: y' = y², y(0) = 1, exact y = 1/(1 − t), which
//    leaves every bound at t* = 1; asked for t_end = 2. IDA and CVODE follow
//    it to within 1e-5 s of t*; there the BDF corrector's equation
//    y − γ y² = a has a real root only for 4γa ≤ 1, the step collapses, and
//    in the last step Newton's iterates run off to ±∞: IDA_CONV_FAIL and
//    CV_CONV_FAILURE (measured with SUNDIALS 6.4, default maxncf = 10).
//  - A Jacobian with its sign flipped from t = 0.5 on, after a breakpoint
//    (so that IDA restarts and evaluates it there): Newton's error doubles
//    each iteration whatever the step, all values finite, so IDA gives
//    IDA_CONV_FAIL within 1e-5 s after 0.5, at y ≈ 2. CVODE, whose
//    Jacobian is its own difference quotient (solver/cvode_integrator.h),
//    never sees it.
//  - The plant, through `smasim run`: valid tolerances below round-off
//    (rtol 1e-14, atol 1e-100; atol may be anything in (0, 1]) make the
//    corrector's convergence test unmeetable at t = 0, where θ = ω = 0 get
//    the weight 1/atol: exit 1, the file kept and marked failed with the
//    message. At atol 1e-17 IDA fails mid-run instead (near the end of M→A,
//    where ξ → 0), and the file keeps the rows up to the failure.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "io/hdf5_file.h"
#include "solver/cvode_integrator.h"
#include "solver/hybrid_driver.h"
#include "solver/ida_integrator.h"

using namespace smasim;
using solver::CvodeIntegrator;
using solver::CvodeOptions;
using solver::DaeAdapter;
using solver::DriverResult;
using solver::IdaIntegrator;
using solver::IdaOptions;
using solver::RowKind;
namespace fs = std::filesystem;

namespace {

/// y' = y² as a one-component HybridOde (residual F = y' − y², analytic
/// Jacobian −2y + cj), y(0) = 1: y(t) = 1/(1 − t), blowing up at t = 1.
///
/// From `sign_error_after` on, the Jacobian has the wrong sign (what a
/// model with a sign error in one regime hands IDA), and the system has a
/// breakpoint there, so the driver re-initialises the integrator at that
/// instant. The residual never flags non-finite values: near the blow-up it
/// is Newton's iterates that run off to ±∞, and that is what is tested.
class Riccati {
 public:
  explicit Riccati(double sign_error_after = std::numeric_limits<double>::infinity())
      : sign_error_after_(sign_error_after) {}
  struct Update {
    bool discrete_changed;
    bool mode_changed;
  };
  std::size_t size() const { return 1; }
  void differential_ids(std::span<double> ids) const { ids[0] = 1.0; }
  int residual(double, std::span<const double> y, std::span<const double> yp,
               std::span<double> r) const {
    r[0] = yp[0] - y[0] * y[0];
    return 0;
  }
  bool provides_jacobian() const { return true; }
  int jacobian(double t, double cj, std::span<const double> y, std::span<const double>,
               std::span<double> j) const {
    j[0] = cj - 2.0 * y[0];
    if (t >= sign_error_after_) j[0] = -j[0];
    return 0;
  }
  int complete_state(double, std::span<double> y, std::span<double> yp) const {
    yp[0] = y[0] * y[0];
    return 0;
  }
  std::size_t indicator_count() const { return 0; }
  std::string indicator_name(std::size_t) const { return {}; }
  int indicators(double, std::span<const double>, std::span<const double>, std::span<double>) const {
    return 0;
  }
  void initial_state(double, std::span<double> y, std::span<double> yp) {
    y[0] = 1.0;
    yp[0] = 1.0;
  }
  Update begin_segment(double, std::span<double>, std::span<double>) { return {false, false}; }
  Update handle_event(double, std::span<double>, std::span<double>, std::span<const int>) {
    return {false, false};
  }
  double next_breakpoint(double t) const {
    return t < sign_error_after_ ? sign_error_after_ : std::numeric_limits<double>::infinity();
  }
  int discrete_state() const { return 0; }

  static double exact(double t) { return 1.0 / (1.0 - t); }
  static constexpr double kBlowUpTime = 1.0;

 private:
  double sign_error_after_;
};

struct Row {
  double t;
  double y;
  RowKind kind;
};

struct DriverRun {
  DriverResult result;
  std::vector<Row> rows;
};

template <class Integrator, class Options>
DriverRun run_riccati(Riccati& system, double t_end, const Options& options) {
  DaeAdapter<Riccati> view(system);
  Integrator integrator(view, options);
  DriverRun run;
  run.result = solver::run_hybrid(
      system, integrator, {.t_start = 0.0, .t_end = t_end, .output_interval = 0.1},
      [&](double t, std::span<const double> y, std::span<const double>, int, RowKind kind) {
        run.rows.push_back({t, y[0], kind});
      });
  return run;
}

/// The number printed right after `label` in `text`, NaN if there is none.
double number_after(const std::string& text, const std::string& label) {
  const auto at = text.find(label);
  if (at == std::string::npos) return std::nan("");
  return std::strtod(text.c_str() + at + label.size(), nullptr);
}

/// What every forced failure through the driver must show: stopped at
/// t_reached, the time and the state in the message as printed (six
/// significant digits), the code in words, and the rows before it kept,
/// ending with the state where the integrator gave up.
void expect_reported_failure(const DriverRun& run, const std::string& package,
                             const std::string& code) {
  const DriverResult& r = run.result;
  const std::string& m = r.message;
  ASSERT_FALSE(r.completed);
  EXPECT_NE(m.find(package + " failed at t = "), std::string::npos) << m;
  EXPECT_NEAR(number_after(m, package + " failed at t = "), r.t_reached, 1e-5 * r.t_reached) << m;
  EXPECT_NE(m.find(" with " + code + " ("), std::string::npos) << m;
  EXPECT_NE(m.find("the corrector convergence"), std::string::npos) << m;  // the package's own words
  EXPECT_NEAR(number_after(m, "; state at t = "), r.t_reached, 1e-5 * r.t_reached) << m;
  ASSERT_FALSE(run.rows.empty());
  const Row& last = run.rows.back();
  EXPECT_EQ(last.t, r.t_reached);
  EXPECT_EQ(last.kind, RowKind::output);
  EXPECT_NEAR(number_after(m, "y = ["), last.y, 1e-5 * std::abs(last.y)) << m;
  // The regular rows before the failure, on the exact solution. A blow-up
  // amplifies errors: δ' = 2yδ gives δ ∝ y², so at rtol 1e-8 the relative
  // error is 4e-6 at t = 0.9 (measured); 1e-4 tells following the solution
  // from not.
  std::size_t regular = 0;
  for (std::size_t k = 0; k + 1 < run.rows.size(); ++k) {
    const Row& row = run.rows[k];
    EXPECT_NEAR(row.t, 0.1 * static_cast<double>(k), 1e-12) << "row " << k;
    EXPECT_NEAR(row.y, Riccati::exact(row.t), 1e-4 * Riccati::exact(row.t)) << "row " << k;
    ++regular;
  }
  EXPECT_EQ(regular, static_cast<std::size_t>(std::floor(r.t_reached / 0.1 + 1e-9)) + 1)
      << "a regular row before the failure is missing";
  // The code is the package's giving up after maxncf (10) Newton failures
  // in one step; the counters saw them.
  EXPECT_GE(r.statistics.nonlinear_convergence_failures, 10) << m;
}

}  // namespace

TEST(SolverFailures, BlowUpStopsIdaWithAConvergenceFailureJustBeforeTheBlowUpTime) {
  Riccati system;
  const DriverRun run = run_riccati<IdaIntegrator>(system, 2.0, IdaOptions{});
  expect_reported_failure(run, "IDA", "IDA_CONV_FAIL");
  // y(1 − 1e-5) = 1e5 is far from any floating-point limit: at rtol 1e-8
  // IDA must follow the solution at least that far, and cannot pass t*.
  EXPECT_GT(run.result.t_reached, Riccati::kBlowUpTime - 1e-5) << run.result.message;
  EXPECT_LE(run.result.t_reached, Riccati::kBlowUpTime) << run.result.message;
}

TEST(SolverFailures, BlowUpStopsCvodeWithAConvergenceFailureJustBeforeTheBlowUpTime) {
  Riccati system;
  const DriverRun run = run_riccati<CvodeIntegrator>(system, 2.0, CvodeOptions{});
  expect_reported_failure(run, "CVODE", "CV_CONV_FAILURE");
  EXPECT_GT(run.result.t_reached, Riccati::kBlowUpTime - 1e-5) << run.result.message;
  EXPECT_LE(run.result.t_reached, Riccati::kBlowUpTime) << run.result.message;
}

TEST(SolverFailures, AJacobianWithTheWrongSignStopsIdaWhereTheErrorStarts) {
  const double sign_error_after = 0.5;
  Riccati system(sign_error_after);
  const DriverRun run = run_riccati<IdaIntegrator>(system, 0.9, IdaOptions{});
  expect_reported_failure(run, "IDA", "IDA_CONV_FAIL");
  // IDA restarts at the breakpoint; from there only steps so small that
  // the predictor's error is below Newton's tolerance get through (the
  // wrong correction is then as small), 1.8e-7 s of them when measured,
  // until IDA gives up with h ≈ 1e-313 s.
  EXPECT_GE(run.result.t_reached, sign_error_after) << run.result.message;
  EXPECT_LE(run.result.t_reached, sign_error_after + 1e-5) << run.result.message;
}

TEST(SolverFailures, CvodeNeverSeesTheSystemsJacobian) {
  Riccati system(0.5);
  const DriverRun run = run_riccati<CvodeIntegrator>(system, 0.9, CvodeOptions{});
  ASSERT_TRUE(run.result.completed) << run.result.message;
  EXPECT_NEAR(run.rows.back().y, Riccati::exact(0.9), 1e-4 * Riccati::exact(0.9));
}

// ---------------------------------------------------------------------------
// The plant through `smasim run`

namespace {

/// The major loop (data/scenarios/major_loop.toml) with the given solver table.
std::string major_loop_with(const std::string& solver_table) {
  return "name = \"tolerance_below_roundoff\"\n"
         "kind = \"actuator\"\n"
         "variants = [\"modified\"]\n"
         "t_end = 200.0\n"
         "[voltage]\n"
         "times = [0.0, 100.0, 200.0]\n"
         "values = [0.0, 4.0, 0.0]\n"
         "interpolation = \"linear\"\n"
         "[output]\n"
         "interval = 0.1\n" +
         solver_table;
}

struct CommandLineRun {
  int exit_code = -1;
  fs::path out;
  std::string log;
};

CommandLineRun smasim_run(const std::string& scenario_text, const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("smasim_solver_failures_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const fs::path scenario = dir / (name + ".toml");
  std::ofstream(scenario) << scenario_text;
  CommandLineRun run;
  run.out = dir / (name + ".h5");
  fs::remove(run.out);
  const fs::path log = dir / (name + ".log");
  const std::string command = std::string(SMASIM_BINARY) + " run '" + scenario.string() + "' -o '" +
                              run.out.string() + "' -q > '" + log.string() + "' 2>&1";
  const int rc = std::system(command.c_str());
  if (WIFEXITED(rc)) run.exit_code = WEXITSTATUS(rc);
  std::ifstream in(log);
  run.log.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return run;
}

/// Exit 1, the file kept and marked failed, the run's message with the
/// package, code and time; returns the run's time channel.
std::vector<double> expect_marked_failed(const CommandLineRun& run, const std::string& package,
                                         const std::string& code) {
  EXPECT_EQ(run.exit_code, 1) << run.log;
  EXPECT_NE(run.log.find(package + " failed at t = "), std::string::npos) << run.log;
  EXPECT_NE(run.log.find(code), std::string::npos) << run.log;
  if (!fs::exists(run.out)) {
    ADD_FAILURE() << run.out << " was not kept";
    return {};
  }
  EXPECT_EQ(io::read_file_status(run.out), "failed");
  const auto file_message = io::read_file_attribute(run.out, "failure_message");
  EXPECT_TRUE(file_message.has_value() && file_message->find(code) != std::string::npos)
      << file_message.value_or("(no failure_message)");
  const io::RunRecord rec = io::read_run(run.out, "tolerance_below_roundoff/modified");
  EXPECT_TRUE(rec.failed);
  EXPECT_NE(rec.failure_message.find(package + " failed at t = "), std::string::npos)
      << rec.failure_message;
  EXPECT_NE(rec.failure_message.find(code), std::string::npos) << rec.failure_message;
  EXPECT_NE(rec.failure_message.find("state at t = "), std::string::npos) << rec.failure_message;
  for (const io::Channel& c : rec.channels)
    if (c.name == "t") {
      if (!c.values.empty()) {
        EXPECT_NEAR(c.values.back(), number_after(rec.failure_message, package + " failed at t = "),
                    1e-5 * std::max(1.0, c.values.back()))
            << "the last row is not where the run failed: " << rec.failure_message;
      }
      return c.values;
    }
  ADD_FAILURE() << "no time channel in " << run.out;
  return {};
}

}  // namespace

TEST(SolverFailuresCommandLine, ToleranceBelowRoundOffFailsIdaAtTheStartAndMarksTheFile) {
  const CommandLineRun run = smasim_run(
      major_loop_with("[solver]\nname = \"ida\"\nrtol = 1e-14\natol = 1e-100\n"), "ida_start");
  const std::vector<double> t = expect_marked_failed(run, "IDA", "IDA_CONV_FAIL");
  ASSERT_FALSE(t.empty());
  EXPECT_EQ(t.back(), 0.0);
  fs::remove_all(run.out.parent_path());
}

TEST(SolverFailuresCommandLine, ToleranceBelowRoundOffFailsCvodeAtTheStartAndMarksTheFile) {
  const CommandLineRun run = smasim_run(
      major_loop_with("[solver]\nname = \"cvode\"\nrtol = 1e-14\natol = 1e-100\n"), "cvode_start");
  const std::vector<double> t = expect_marked_failed(run, "CVODE", "CV_CONV_FAILURE");
  ASSERT_FALSE(t.empty());
  EXPECT_EQ(t.back(), 0.0);
  fs::remove_all(run.out.parent_path());
}

TEST(SolverFailuresCommandLine, ToleranceBelowRoundOffFailsIdaMidRunAndKeepsTheRowsBefore) {
  // Where exactly depends on round-off (81.08 s when written, near the end
  // of M→A, with h ≈ 1e-19 s); what must hold is asserted.
  const CommandLineRun run = smasim_run(
      major_loop_with("[solver]\nname = \"ida\"\nrtol = 1e-14\natol = 1e-17\n"), "ida_mid_run");
  const std::vector<double> t = expect_marked_failed(run, "IDA", "IDA_CONV_FAIL");
  ASSERT_GT(t.size(), 100u);
  EXPECT_GT(t.back(), 1.0);
  EXPECT_LT(t.back(), 200.0);
  for (std::size_t k = 1; k < t.size(); ++k) ASSERT_GE(t[k], t[k - 1]) << "row " << k;
  // The regular grid up to the failure is all there (event rows add to it).
  std::size_t on_grid = 0;
  for (double v : t)
    if (std::abs(v / 0.1 - std::round(v / 0.1)) < 1e-6) ++on_grid;
  EXPECT_GE(on_grid, static_cast<std::size_t>(std::floor(t.back() / 0.1)) + 1);
  fs::remove_all(run.out.parent_path());
}
