// Run guards (issue 10, "No silent wrong answer"): a run whose state leaves
// the model's admissible region, that does unbounded work, whose input has
// breakpoints closer than the solver resolves, whose event handler fails,
// or that throws mid-run, ends as failed with a message and its record;
// never as "complete", never hanging.
//
//  - The issue's reproducers on the plant: rk4 at 0.05 s on the stiff
//    plant (J = 1e-6) with a short voltage ramp reported "complete" with
//    sigma = -9e157 MPa; rk4 on J = 1e-12 at 1 ms hung for minutes in
//    root finding (each located root a few 1e-10 s further on). Both now
//    stop as diverged within one output interval; ida, cvode and dopri5
//    on J = 1e-12 either complete inside the bounds or stop with a bound.
//  - Generic systems (solver/ knows nothing of SMAs): y' = y with a
//    declared bound |y| <= 10 stops at ln 10 on every integrator; an
//    indicator that fires every 1e-4 s without changing anything stops
//    with "too much work" at max_evaluations on every integrator.
//  - Breakpoints one ulp apart: refused by InputProfile (library), by the
//    scenario reader (io::InputError naming the key and index; the binary
//    exits 2 and writes nothing), and by the driver for any system.
//  - A failed algebraic solve in reevaluate (NaN angle or temperature)
//    comes back as DiscreteUpdate::failure; the driver fails the run.
//  - An exception mid-run (a SolverSetupError from a re-initialisation,
//    a throwing begin_segment) becomes a failed DriverResult, rows kept.
//  - The shipped scenarios complete with the process changes they had.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <optional>
#include <sstream>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "io/hdf5_file.h"
#include "io/input_error.h"
#include "models/input_profile.h"
#include "models/material_point.h"
#include "models/wire_actuator.h"
#include "models/state_bounds.h"
#include "solver/cvode_integrator.h"
#include "solver/hybrid_driver.h"
#include "solver/ida_integrator.h"
#include "solver/odeint_integrators.h"
#include "simulation/scenario.h"
#include "simulation/simulation.h"

using namespace smasim;
using solver::DriverResult;
using solver::RowKind;
namespace fs = std::filesystem;

namespace {

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// ---------------------------------------------------------------------------
// The plant's reproducers

std::string params_with_inertia(double inertia) {
  std::ifstream in(std::string(SMASIM_SOURCE_DIR) + "/data/params/stiff.toml");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string key = "\nJ = 1e-6";
  const auto at = text.find(key);
  if (at == std::string::npos) throw std::runtime_error("stiff.toml has no J = 1e-6");
  std::ostringstream j;
  j << "\nJ = " << inertia;
  return text.replace(at, key.size(), j.str());
}

/// A short voltage ramp 0 → 4 V over 0.5 s on a plant of inertia J.
simulation::Scenario ramp_scenario(double inertia, const std::string& solver_table, double t_end) {
  const fs::path dir = fs::temp_directory_path() / ("smasim_run_guards_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "plant.toml") << params_with_inertia(inertia);
  std::ostringstream s;
  s << "name = \"ramp\"\nt_end = " << t_end << "\nparameters = \"plant.toml\"\n"
    << "[voltage]\ntimes = [0.0, 0.5]\nvalues = [0.0, 4.0]\n[output]\ninterval = 0.1\n"
    << "[solver]\n" << solver_table;
  return simulation::parse_scenario(s.str(), "ramp.toml", dir);
}

TEST(PlantDivergence, Rk4OnTheStiffPlantStopsAsDivergedInsteadOfComplete) {
  // Before: "complete" at t = 1 s with sigma = -9.2e157 MPa, theta = 1e155 rad.
  const auto s = ramp_scenario(1e-6, "name = \"rk4\"\nstep = 0.05\n", 1.0);
  const auto r = simulation::simulate(s, models::KineticsVariant::modified);
  EXPECT_FALSE(r.driver.completed);
  EXPECT_TRUE(contains(r.driver.message, "diverged: theta")) << r.driver.message;
  EXPECT_TRUE(contains(r.driver.message, "state at t = ")) << r.driver.message;
  // The last row kept is the diverged state, beyond the bound, and before
  // it every row is inside the bounds.
  const auto bounds = models::actuator_state_bounds(s.parameters);
  ASSERT_GE(r.theta.size(), 2u);
  EXPECT_GT(std::abs(r.theta.back()), bounds.theta_max_rad);
  for (std::size_t i = 0; i + 1 < r.theta.size(); ++i) {
    EXPECT_LE(std::abs(r.theta[i]), bounds.theta_max_rad);
    EXPECT_LE(std::abs(r.sigma[i]), bounds.sigma_max_mpa);
  }
  EXPECT_LE(r.driver.t_reached, 0.2);  // within two output intervals
}

TEST(PlantDivergence, Rk4OnATinyInertiaStopsAsDivergedInsteadOfHanging) {
  // Before: minutes in root finding (t = 0.0011 s after 8 s). J = 1e-12 kg m²:
  // |omega| bound sqrt(2 E/J) = 1.8e7 rad/s; rk4 at 1 ms passes it in the first step.
  for (const double step : {0.001, 0.05}) {
    std::ostringstream table;
    table << "name = \"rk4\"\nstep = " << step << "\nmax_evaluations = 1000000\n";
    const auto s = ramp_scenario(1e-12, table.str(), 1.0);
    const auto r = simulation::simulate(s, models::KineticsVariant::modified);
    EXPECT_FALSE(r.driver.completed) << step;
    EXPECT_TRUE(contains(r.driver.message, "diverged: omega")) << step << ": " << r.driver.message;
    EXPECT_LT(r.driver.statistics.residual_evaluations, 100000) << step;
  }
}

TEST(PlantDivergence, TheBinaryKeepsTheRecordMarkedFailedAndExitsOne) {
  const fs::path dir = fs::temp_directory_path() / ("smasim_run_guards_cli_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "plant.toml") << params_with_inertia(1e-6);
  std::ofstream(dir / "ramp.toml") << "name = \"ramp\"\nt_end = 1.0\nparameters = \"plant.toml\"\n"
                                      "[voltage]\ntimes = [0.0, 0.5]\nvalues = [0.0, 4.0]\n"
                                      "[output]\ninterval = 0.1\n[solver]\nname = \"rk4\"\nstep = 0.05\n";
  const fs::path out = dir / "out.h5", err = dir / "stderr.log";
  const std::string command = std::string(SMASIM_BINARY) + " run '" + (dir / "ramp.toml").string() + "' -o '" +
                              out.string() + "' > /dev/null 2> '" + err.string() + "'";
  const int rc = std::system(command.c_str());
  ASSERT_TRUE(WIFEXITED(rc));
  EXPECT_EQ(WEXITSTATUS(rc), 1);
  std::ifstream in(err);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_TRUE(contains(text, "diverged: theta")) << text;
  ASSERT_TRUE(fs::exists(out));
  EXPECT_EQ(io::read_file_status(out), "failed");
  fs::remove_all(dir);
}

TEST(PlantDivergence, EveryIntegratorOnATinyInertiaEndsInsideTheBoundsOrFails) {
  // The same plant through ida, cvode and dopri5 (t_end 0.6 s, a work
  // bound that keeps the explicit dopri5 short): whatever the outcome, no
  // run reports "complete" with a state outside the bounds, and a failure
  // names a bound.
  for (const char* name : {"ida", "cvode"}) {
    const auto s = ramp_scenario(1e-12, std::string("name = \"") + name + "\"\nmax_evaluations = 200000\n", 0.6);
    const auto r = simulation::simulate(s, models::KineticsVariant::modified);
    const auto bounds = models::actuator_state_bounds(s.parameters);
    if (r.driver.completed) {
      for (std::size_t i = 0; i < r.theta.size(); ++i) {
        ASSERT_LE(std::abs(r.theta[i]), bounds.theta_max_rad) << name;
        ASSERT_LE(std::abs(r.omega[i]), bounds.omega_max_rad_per_s) << name;
        ASSERT_LE(std::abs(r.sigma[i]), bounds.sigma_max_mpa) << name;
      }
    } else {
      EXPECT_TRUE(contains(r.driver.message, "too much work") || contains(r.driver.message, "diverged") ||
                  contains(r.driver.message, "failed"))
          << name << ": " << r.driver.message;
    }
  }
  // dopri5, explicit, cannot follow this plant's 1e-9 s time scale: it
  // stops with "too much work" (its max_steps, before the work bound).
  const auto s = ramp_scenario(1e-12, "name = \"dopri5\"\nmax_evaluations = 200000\n", 0.6);
  const auto r = simulation::simulate(s, models::KineticsVariant::modified);
  EXPECT_FALSE(r.driver.completed);
  EXPECT_TRUE(contains(r.driver.message, "too much work")) << r.driver.message;
}

TEST(WorkBound, TheScenarioKeySetsItAndIsChecked) {
  const std::string base = R"(name = "iso"
kind = "material_point"
t_end = 20.0
[temperature]
times = [0.0, 10.0, 20.0]
values = [20.0, 60.0, 20.0]
[stress]
times = [0.0]
values = [150.0]
[solver]
)";
  const auto s = simulation::parse_scenario(base + "max_evaluations = 100\n", "iso.toml", ".");
  EXPECT_EQ(s.solver.max_evaluations, 100);
  const auto r = simulation::simulate(s, models::KineticsVariant::modified);
  EXPECT_FALSE(r.driver.completed);
  EXPECT_TRUE(contains(r.driver.message, "too much work")) << r.driver.message;
  EXPECT_TRUE(contains(r.driver.message, "exceed the bound of 100")) << r.driver.message;
  // The default leaves the run alone.
  const auto d = simulation::parse_scenario(base, "iso.toml", ".");
  EXPECT_EQ(d.solver.max_evaluations, solver::kDefaultMaxEvaluations);
  EXPECT_TRUE(simulation::simulate(d, models::KineticsVariant::modified).driver.completed);
  for (const char* bad : {"max_evaluations = 0\n", "max_evaluations = 1.5e9\n"}) {
    try {
      simulation::parse_scenario(base + bad, "iso.toml", ".");
      ADD_FAILURE() << "accepted " << bad;
    } catch (const io::InputError& e) {
      EXPECT_TRUE(contains(e.what(), "iso.toml: solver.max_evaluations")) << e.what();
    }
  }
}

TEST(StateBounds, FollowFromTheParameters) {
  const models::PlantParameters p;  // MODEL.md §5
  const auto b = models::actuator_state_bounds(p);
  EXPECT_DOUBLE_EQ(b.theta_max_rad, 0.30 / 0.010);
  EXPECT_DOUBLE_EQ(b.sigma_max_mpa, 150.0 + 26.3e3 + 26.3e3 * 0.067 + 0.55 * (1310.0 + 273.15));
  const double area = std::numbers::pi * 150e-6 * 150e-6 / 4.0;
  const double energy = b.sigma_max_mpa * 1e6 * area * 0.30 + 0.5 * 50.0 * 0.30 * 0.30;
  EXPECT_NEAR(b.omega_max_rad_per_s, std::sqrt(2.0 * energy / 5e-4), 1e-9 * b.omega_max_rad_per_s);
  EXPECT_FALSE(models::violated_actuator_bound(b, models::mechanical_load(p), 2.0, 5.0, 88.0, 210.0, 0.0));
  const auto nan = models::violated_actuator_bound(b, models::mechanical_load(p), 0.0, 0.0, std::nan(""), 150.0, 1.0);
  ASSERT_TRUE(nan);
  EXPECT_TRUE(contains(*nan, "T = nan")) << *nan;
  const auto cold = models::violated_actuator_bound(b, models::mechanical_load(p), 0.0, 0.0, -300.0, 150.0, 1.0);
  ASSERT_TRUE(cold);
  EXPECT_TRUE(contains(*cold, "T = -300 degC is outside [-273.15, 1310]")) << *cold;
  EXPECT_TRUE(models::violated_actuator_bound(b, models::mechanical_load(p), 0.0, 0.0, 20.0, 150.0, 2.5));

  // The material point: the prescribed ranges widened by 1 °C / 1 MPa.
  const models::InputProfile temperature({0.0, 10.0}, {20.0, 60.0}, models::Interpolation::linear);
  const models::InputProfile sigma({0.0}, {150.0}, models::Interpolation::constant);
  models::MaterialPointDae point(p, models::KineticsVariant::modified, temperature, sigma);
  const std::vector<double> inside{60.5, 150.5, 0.3}, hot{61.5, 150.0, 0.3}, stressed{30.0, 152.0, 0.3};
  EXPECT_FALSE(point.violated_bound(0.0, inside));
  ASSERT_TRUE(point.violated_bound(0.0, hot));
  EXPECT_TRUE(contains(*point.violated_bound(0.0, hot), "T = 61.5 degC is outside [19, 61]"));
  ASSERT_TRUE(point.violated_bound(0.0, stressed));
  EXPECT_TRUE(contains(*point.violated_bound(0.0, stressed), "sigma = 152 MPa"));
}

// ---------------------------------------------------------------------------
// Generic systems

/// y' = y (y(0) = 1) as a one-component HybridOde, with options: an
/// admissible region |y| ≤ bound, an indicator sin(2π t/period) that fires
/// every period/2 and changes nothing, breakpoints, and an event handler
/// or segment start that fails or throws.
class Growth {
 public:
  struct Update {
    bool discrete_changed = false;
    bool mode_changed = false;
    std::string failure;
  };
  double bound = std::numeric_limits<double>::infinity();
  double indicator_period = 0.0;  ///< 0: no indicator
  std::vector<double> breakpoints;
  bool event_fails = false;
  bool segment_throws = false;

  std::size_t size() const { return 1; }
  void differential_ids(std::span<double> ids) const { ids[0] = 1.0; }
  int residual(double, std::span<const double> y, std::span<const double> yp, std::span<double> r) const {
    r[0] = yp[0] - y[0];
    return 0;
  }
  bool provides_jacobian() const { return true; }
  int jacobian(double, double cj, std::span<const double>, std::span<const double>, std::span<double> j) const {
    j[0] = cj - 1.0;
    return 0;
  }
  int complete_state(double, std::span<double> y, std::span<double> yp) const {
    yp[0] = y[0];
    return 0;
  }
  std::size_t indicator_count() const { return indicator_period > 0.0 ? 1 : 0; }
  std::string indicator_name(std::size_t) const { return "wave"; }
  int indicators(double t, std::span<const double>, std::span<const double>, std::span<double> g) const {
    if (indicator_period > 0.0) g[0] = std::sin(2.0 * std::numbers::pi * (t / indicator_period + 0.25));
    return 0;
  }
  void initial_state(double, std::span<double> y, std::span<double> yp) {
    y[0] = 1.0;
    yp[0] = 1.0;
  }
  Update begin_segment(double, std::span<double>, std::span<double>) {
    if (segment_throws) throw solver::SolverSetupError("IDAReInit failed (forced)");
    return {};
  }
  Update handle_event(double, std::span<double>, std::span<double>, std::span<const int>) {
    Update u;
    if (event_fails) u.failure = "the algebraic solve failed (forced)";
    return u;
  }
  double next_breakpoint(double t) const {
    for (double b : breakpoints)
      if (b > t) return b;
    return std::numeric_limits<double>::infinity();
  }
  int discrete_state() const { return 0; }
  std::optional<std::string> violated_bound(double, std::span<const double> y) const {
    if (std::abs(y[0]) <= bound) return std::nullopt;
    return "y = " + std::to_string(y[0]) + " exceeds " + std::to_string(bound);
  }
};

struct GrowthRun {
  DriverResult result;
  std::vector<double> t, y;
};

template <class Fn>
void for_each_integrator(Growth& system, Fn&& fn) {
  solver::DaeAdapter<Growth> view(system);
  {
    solver::IdaIntegrator i(view, {.relative_tolerance = 1e-8, .absolute_tolerances = {1e-10}});
    fn("ida", i);
  }
  {
    solver::CvodeIntegrator i(view, {.relative_tolerance = 1e-8, .absolute_tolerances = {1e-10}});
    fn("cvode", i);
  }
  {
    solver::Rk4Integrator i(view, {.step = 1e-4});
    fn("rk4", i);
  }
  {
    solver::Dopri5Integrator i(view, {});
    fn("dopri5", i);
  }
}

template <class I>
GrowthRun drive(Growth& system, I& integrator, solver::DriverOptions options) {
  GrowthRun run;
  run.result = solver::run_hybrid(system, integrator, options,
                                  [&](double t, std::span<const double> y, std::span<const double>, int, RowKind) {
                                    run.t.push_back(t);
                                    run.y.push_back(y[0]);
                                  });
  return run;
}

TEST(DriverGuards, AStateOutsideTheDeclaredRegionStopsTheRunOnEveryIntegrator) {
  Growth system;
  system.bound = 10.0;  // y = e^t reaches it at ln 10 = 2.303 s
  for_each_integrator(system, [&](const char* name, auto& integrator) {
    const GrowthRun run = drive(system, integrator, {.t_end = 5.0, .output_interval = 0.1});
    EXPECT_FALSE(run.result.completed) << name;
    EXPECT_TRUE(contains(run.result.message, "diverged: y = ")) << name << ": " << run.result.message;
    // Stopped at the first output after ln 10, the diverged state kept as the last row.
    EXPECT_NEAR(run.result.t_reached, 2.4, 1e-9) << name;
    ASSERT_FALSE(run.y.empty());
    EXPECT_GT(run.y.back(), 10.0) << name;
    EXPECT_NEAR(run.y.back(), std::exp(2.4), 1e-3) << name;
  });
}

TEST(DriverGuards, RootStopsThatChangeNothingEndWithTooMuchWorkOnEveryIntegrator) {
  Growth system;
  system.indicator_period = 2e-3;  // a root every 1e-3 s: 1000 in 1 s
  for_each_integrator(system, [&](const char* name, auto& integrator) {
    const GrowthRun run = drive(system, integrator, {.t_end = 1.0, .output_interval = 0.5, .max_evaluations = 1000});
    EXPECT_FALSE(run.result.completed) << name;
    EXPECT_TRUE(contains(run.result.message, "too much work")) << name << ": " << run.result.message;
    const auto& s = run.result.statistics;
    // Stopped after the advance that crossed the bound: at most one
    // root stop's work beyond it (a few hundred evaluations).
    EXPECT_GT(s.residual_evaluations + s.indicator_evaluations + s.root_stops, 1000) << name;
    EXPECT_LT(s.residual_evaluations + s.indicator_evaluations + s.root_stops, 1500) << name;
    EXPECT_LT(run.result.t_reached, 1.0) << name;
  });
}

TEST(DriverGuards, BreakpointsOneUlpApartAreRefusedNotSkipped) {
  Growth system;
  system.breakpoints = {1.0, std::nextafter(1.0, 2.0), 1.5};
  for_each_integrator(system, [&](const char* name, auto& integrator) {
    const GrowthRun run = drive(system, integrator, {.t_end = 2.0, .output_interval = 0.5});
    EXPECT_FALSE(run.result.completed) << name;
    EXPECT_TRUE(contains(run.result.message, "closer than the driver resolves")) << name << ": " << run.result.message;
    EXPECT_DOUBLE_EQ(run.result.t_reached, 1.0) << name;
  });
}

TEST(DriverGuards, AFailedEventHandlerStopsTheRunWithItsMessage) {
  Growth system;
  system.indicator_period = 1.0;  // first root at 0.25 s
  system.event_fails = true;
  for_each_integrator(system, [&](const char* name, auto& integrator) {
    const GrowthRun run = drive(system, integrator, {.t_end = 2.0, .output_interval = 0.1});
    EXPECT_FALSE(run.result.completed) << name;
    EXPECT_TRUE(contains(run.result.message, "the event (wave) could not be handled: the algebraic solve failed"))
        << name << ": " << run.result.message;
    EXPECT_NEAR(run.result.t_reached, 0.25, 1e-6) << name;
    ASSERT_FALSE(run.t.empty());
    EXPECT_NEAR(run.t.back(), 0.25, 1e-6) << name;  // the state at the event is kept
  });
}

TEST(DriverGuards, AnExceptionMidRunBecomesAFailedResultWithTheRowsKept) {
  Growth system;
  system.breakpoints = {0.5};
  system.segment_throws = true;
  for_each_integrator(system, [&](const char* name, auto& integrator) {
    GrowthRun run;
    ASSERT_NO_THROW(run = drive(system, integrator, {.t_end = 1.0, .output_interval = 0.1})) << name;
    EXPECT_FALSE(run.result.completed) << name;
    EXPECT_TRUE(contains(run.result.message, "IDAReInit failed (forced)")) << name << ": " << run.result.message;
    EXPECT_DOUBLE_EQ(run.result.t_reached, 0.5) << name;
    EXPECT_EQ(run.t.size(), 6u) << name;  // t = 0, 0.1, …, 0.5
  });
}

/// An integrator whose re-initialisation fails after `good` calls, as
/// IDAReInit or CVodeReInit may (a SolverSetupError from SundialsWorkspace::check).
class FailingReinit {
 public:
  FailingReinit(solver::IdaIntegrator& inner, int good) : inner_(inner), good_(good) {}
  void reinitialize(double t, std::span<const double> y, std::span<const double> yp) {
    if (calls_++ >= good_) throw solver::SolverSetupError("IDAReInit failed with IDA_MEM_NULL");
    inner_.reinitialize(t, y, yp);
  }
  solver::StepResult advance(double t_out, double t_stop) { return inner_.advance(t_out, t_stop); }
  std::span<const double> y() const { return inner_.y(); }
  std::span<const double> yp() const { return inner_.yp(); }
  solver::IntegratorStatistics statistics() const { return inner_.statistics(); }

 private:
  solver::IdaIntegrator& inner_;
  int good_;
  int calls_ = 0;
};

TEST(DriverGuards, ASetupErrorFromAReinitializationMidRunIsAFailedRun) {
  Growth system;
  system.breakpoints = {0.3};
  solver::DaeAdapter<Growth> view(system);
  solver::IdaIntegrator ida(view, {});
  FailingReinit integrator(ida, 1);  // the first (initial) call works, the one at 0.3 s throws
  GrowthRun run;
  ASSERT_NO_THROW(run.result = solver::run_hybrid(
                      system, integrator, {.t_end = 1.0, .output_interval = 0.1},
                      [&](double t, std::span<const double> y, std::span<const double>, int, RowKind) {
                        run.t.push_back(t);
                        run.y.push_back(y[0]);
                      }));
  EXPECT_FALSE(run.result.completed);
  EXPECT_TRUE(contains(run.result.message, "the run stopped on an error: IDAReInit failed")) << run.result.message;
  EXPECT_DOUBLE_EQ(run.result.t_reached, 0.3);
  ASSERT_EQ(run.t.size(), 4u);
  EXPECT_NEAR(run.y.back(), std::exp(0.3), 1e-6);
}

// ---------------------------------------------------------------------------
// Models: reevaluate reports a failed algebraic solve

TEST(ReevaluateStatus, AFailedAlgebraicSolveIsReportedNotSkipped) {
  const models::PlantParameters p;
  const models::WireActuator plant(p, models::KineticsVariant::modified);
  models::ActuatorDae dae(plant, models::ThermalDrive::voltage, models::InputProfile::constant(2.0));
  std::vector<double> y(5), yp(5);
  dae.initial_state(0.0, y, yp);
  y[models::actuator_index::theta] = std::nan("");
  const std::vector<int> none(dae.indicator_count(), 0);
  const auto u = dae.handle_event(0.1, y, yp, none);
  EXPECT_TRUE(contains(u.failure, "algebraic solve for sigma and xi failed")) << u.failure;
  EXPECT_FALSE(u.mode_changed);

  const models::InputProfile temperature({0.0, 10.0}, {20.0, 60.0}, models::Interpolation::linear);
  models::MaterialPointDae point(p, models::KineticsVariant::modified, temperature,
                                 models::InputProfile::constant(150.0));
  std::vector<double> z(3), zp(3);
  point.initial_state(0.0, z, zp);
  z[models::material_point_index::temperature] = std::numeric_limits<double>::infinity();
  const std::vector<int> none_point(point.indicator_count(), 0);
  const auto v = point.handle_event(0.1, z, zp, none_point);
  EXPECT_TRUE(contains(v.failure, "closed form for xi failed")) << v.failure;
}

// ---------------------------------------------------------------------------
// Breakpoints one ulp apart: library and binary

TEST(Breakpoints, InputProfileRefusesTimesCloserThanTheSolverResolves) {
  const double one_ulp_later = std::nextafter(1.0, 2.0);  // 1.0000000000000002
  try {
    models::InputProfile({0.0, 1.0, one_ulp_later, 2.0}, {20.0, 20.0, 90.0, 20.0}, models::Interpolation::linear);
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_TRUE(contains(e.what(), "profile point 2 is closer to point 1")) << e.what();
  }
  EXPECT_DOUBLE_EQ(models::minimum_breakpoint_spacing(0.5), 1e-9);
  EXPECT_DOUBLE_EQ(models::minimum_breakpoint_spacing(100.0), 1e-7);
  // A gap of the least spacing is accepted.
  EXPECT_NO_THROW(models::InputProfile({0.0, 1.0, 1.0 + 2e-9}, {1.0, 2.0, 3.0}, models::Interpolation::linear));
}

const char* kUlpScenario = R"(name = "ulp_excursion"
kind = "material_point"
t_end = 3.0
[temperature]
times = [0.0, 1.0, 1.0000000000000002, 1.0000000000000004, 3.0]
values = [20.0, 20.0, 90.0, 20.0, 20.0]
[stress]
times = [0.0]
values = [150.0]
)";

TEST(Breakpoints, TheScenarioReaderRefusesThemNamingKeyAndIndex) {
  try {
    simulation::parse_scenario(kUlpScenario, "ulp.toml", ".");
    FAIL() << "accepted";
  } catch (const io::InputError& e) {
    EXPECT_TRUE(contains(e.what(), "ulp.toml: temperature.times[2]: must be at least 1e-09 s after times[1]"))
        << e.what();
    EXPECT_TRUE(contains(e.what(), "temperature.times[3]")) << e.what();
  }
  // The driver's resolution grows with t_end: at t_end = 1e6 s two
  // breakpoints 1e-7 s apart (far above 1e-9) are refused too.
  const std::string long_run = R"(name = "long"
kind = "material_point"
t_end = 1e6
[temperature]
times = [0.0, 1.0, 1.0000001]
values = [20.0, 20.0, 30.0]
[stress]
times = [0.0]
values = [150.0]
)";
  try {
    simulation::parse_scenario(long_run, "long.toml", ".");
    FAIL() << "accepted";
  } catch (const io::InputError& e) {
    EXPECT_TRUE(contains(e.what(), "long.toml: temperature.times[2]: must be at least 2e-06 s")) << e.what();
  }
}

// A material point stops at the breakpoints of both profiles: a stress
// breakpoint 1e-13 s after a temperature breakpoint passes each profile's
// own check but used to fail the run in the driver (exit 1); it is bad
// input. Equal times are one stop and stay allowed.
TEST(Breakpoints, TemperatureAndStressBreakpointsTooCloseAreRefusedTogether) {
  const std::string text = R"(name = "two"
kind = "material_point"
t_end = 2.0
[temperature]
times = [0.0, 1.0, 2.0]
values = [20.0, 30.0, 20.0]
[stress]
times = [0.0, 1.0000000000001, 2.0]
values = [150.0, 160.0, 150.0]
)";
  try {
    simulation::parse_scenario(text, "two.toml", ".");
    FAIL() << "accepted";
  } catch (const io::InputError& e) {
    EXPECT_TRUE(contains(e.what(), "two.toml: stress.times[1]: must be equal to temperature.times[1] or at least 1e-09 s from it"))
        << e.what();
    EXPECT_FALSE(contains(e.what(), "stress.times[2]")) << "equal times are one stop: " << e.what();
  }
}

TEST(Breakpoints, TheBinaryExitsTwoAndWritesNothing) {
  const fs::path dir = fs::temp_directory_path() / ("smasim_run_guards_bin_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "ulp.toml") << kUlpScenario;
  const fs::path out = dir / "out.h5", err = dir / "stderr.log";
  fs::remove(out);
  const std::string command = std::string(SMASIM_BINARY) + " run '" + (dir / "ulp.toml").string() + "' -o '" +
                              out.string() + "' > /dev/null 2> '" + err.string() + "'";
  const int rc = std::system(command.c_str());
  ASSERT_TRUE(WIFEXITED(rc));
  EXPECT_EQ(WEXITSTATUS(rc), 2);
  std::ifstream in(err);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_TRUE(contains(text, "temperature.times[2]")) << text;
  EXPECT_FALSE(fs::exists(out));
  fs::remove_all(dir);
}

// ---------------------------------------------------------------------------
// The shipped scenarios are untouched by the guards

TEST(ShippedScenarios, CompleteWithTheirProcessChanges) {
  struct Expected {
    const char* file;
    std::vector<std::size_t> changes;  ///< per variant, in the file's order
  };
  // The counts `smasim run` printed before the guards (README: 4 events in
  // the major loop), in the variants' order modified, original, tanaka,
  // tanaka_original: Tanaka's transformation completes only asymptotically,
  // so its major loop has no "A->M complete" event (models/README.md);
  // brinson last: its detwinning does not complete on this plant, and its
  // switches between detwinning and twinning are no process change.
  const std::vector<Expected> expected = {{"major_loop.toml", {4, 4, 3, 3, 3}},
                                          {"minor_isobaric.toml", {8, 8, 8, 8, 6}},
                                          {"minor_actuator.toml", {10, 8, 10, 8, 8}}};
  for (const Expected& e : expected) {
    const auto s = simulation::load_scenario(fs::path(SMASIM_SOURCE_DIR) / "data/scenarios" / e.file);
    ASSERT_EQ(s.variants.size(), e.changes.size()) << e.file;
    for (std::size_t v = 0; v < s.variants.size(); ++v) {
      const auto r = simulation::simulate(s, s.variants[v]);
      EXPECT_TRUE(r.driver.completed) << e.file << ": " << r.driver.message;
      EXPECT_EQ(r.changes.size(), e.changes[v]) << e.file;
      EXPECT_LT(r.driver.statistics.residual_evaluations + r.driver.statistics.indicator_evaluations,
                solver::kDefaultMaxEvaluations / 1000)
          << e.file;
    }
  }
}

}  // namespace
