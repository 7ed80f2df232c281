// Declared root directions (solver/hybrid_system.h, DeclaresIndicatorDirections)
// reach the event location of IDA, CVODE and ARKODE (the SUNDIALS
// integrators, IDASetRootDirection's convention): a crossing the other way
// no longer stops the integrator, and the result is the same.
//
// 1. The bouncing ball (bouncing_ball.h) bounces only on a fall through
//    h = 0. Every bounce restarts just below h = 0 (the root is located
//    past it), so without a direction the ball's rise back through 0 is a
//    second, quiet root stop after every bounce; declared falling-only, the
//    rise passes: the root stops halve and equal the bounces, whose times
//    stay the closed form's.
// 2. The plant: data/scenarios/adversarial/simultaneous_crossing.toml under
//    the modified Liang kinetics, whose band-edge indicators matter in one
//    direction only (models/liang_kinetics.cpp). Heating passes g4 = τ_M − M_f
//    rising and cooling g2 = τ_A − A_f falling, neither of which can change
//    the process: with the directions every root stop is a process change,
//    without them (the same system seen through a view that declares none)
//    those two are quiet stops more; the event log and ξ(t) agree.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "bouncing_ball.h"
#include "models/material_point.h"
#include "simulation/scenario.h"
#include "simulation/simulation.h"
#include "solver/hybrid_driver.h"
#include "solver/integrator_registry.h"

using namespace smasim;
using smasim::test::BouncingBall;

namespace {

/// The ball, declared to bounce on falling crossings only.
class FallingOnlyBall : public BouncingBall {
 public:
  using BouncingBall::BouncingBall;
  int indicator_direction(std::size_t) const { return -1; }
};
static_assert(solver::DeclaresIndicatorDirections<FallingOnlyBall>);
static_assert(!solver::DeclaresIndicatorDirections<BouncingBall>);

/// A view of a system that hides its declared directions (every crossing stops).
class WithoutDirections final : public solver::DaeView {
 public:
  explicit WithoutDirections(const solver::DaeView& inner) : inner_(inner) {}
  std::size_t size() const override { return inner_.size(); }
  void differential_ids(std::span<double> ids) const override { inner_.differential_ids(ids); }
  int residual(double t, std::span<const double> y, std::span<const double> yp,
               std::span<double> r) const override {
    return inner_.residual(t, y, yp, r);
  }
  bool provides_jacobian() const override { return inner_.provides_jacobian(); }
  int jacobian(double t, double cj, std::span<const double> y, std::span<const double> yp,
               std::span<double> jac) const override {
    return inner_.jacobian(t, cj, y, yp, jac);
  }
  std::size_t indicator_count() const override { return inner_.indicator_count(); }
  std::string indicator_name(std::size_t i) const override { return inner_.indicator_name(i); }
  int indicator_direction(std::size_t) const override { return 0; }
  int indicators(double t, std::span<const double> y, std::span<const double> yp,
                 std::span<double> g) const override {
    return inner_.indicators(t, y, yp, g);
  }
  int complete_state(double t, std::span<double> y, std::span<double> yp) const override {
    return inner_.complete_state(t, y, yp);
  }
  bool has_reduced_ode() const override { return inner_.has_reduced_ode(); }

 private:
  const solver::DaeView& inner_;
};

struct Solver {
  std::string name, method;
};
const std::vector<Solver> kSundials = {{"ida", ""}, {"cvode", ""}, {"arkode", "dirk"}, {"arkode", "erk"}};

solver::IntegratorSettings settings_for(const Solver& s) {
  return {.relative_tolerance = 1e-10, .absolute_tolerances = {1e-12}, .method = s.method};
}

struct BallRun {
  std::vector<double> bounce_times;
  solver::DriverResult driver;
};

template <class Ball>
BallRun run_ball(Ball& ball, const solver::DaeView& view, const Solver& s, double t_end) {
  BallRun out;
  auto integrator = solver::make_integrator(s.name, view, settings_for(s));
  int bounces = 0;
  out.driver = solver::run_hybrid(ball, *integrator, {.t_end = t_end, .output_interval = 0.05},
                                  [&](double t, auto, auto, int k, solver::RowKind kind) {
                                    if (kind == solver::RowKind::after_event && k > bounces) {
                                      bounces = k;
                                      out.bounce_times.push_back(t);
                                    }
                                  });
  return out;
}

}  // namespace

TEST(RootDirections, AWrongWayCrossingNoLongerStopsTheBall) {
  constexpr double kRestitution = 0.8, kEnd = 3.0;
  for (const Solver& s : kSundials) {
    SCOPED_TRACE(s.name + " " + s.method);
    FallingOnlyBall directed(kRestitution);
    solver::DaeAdapter<FallingOnlyBall> directed_view(directed);
    const BallRun with = run_ball(directed, directed_view, s, kEnd);
    FallingOnlyBall plain(kRestitution);
    solver::DaeAdapter<FallingOnlyBall> plain_inner(plain);
    const WithoutDirections plain_view(plain_inner);
    const BallRun without = run_ball(plain, plain_view, s, kEnd);
    ASSERT_TRUE(with.driver.completed) << with.driver.message;
    ASSERT_TRUE(without.driver.completed) << without.driver.message;

    // The same bounces at the closed-form times.
    ASSERT_GE(with.bounce_times.size(), 5u);
    ASSERT_EQ(with.bounce_times.size(), without.bounce_times.size());
    for (std::size_t k = 0; k < with.bounce_times.size(); ++k) {
      EXPECT_NEAR(with.bounce_times[k], directed.bounce_time(static_cast<int>(k) + 1), 1e-6) << k;
      EXPECT_NEAR(with.bounce_times[k], without.bounce_times[k], 1e-6) << k;
    }
    // Directed: one root stop per bounce. Undirected: the rise back through
    // h = 0 after every bounce stops too.
    const long bounces = static_cast<long>(with.bounce_times.size());
    std::printf("  ball %-6s %-4s: %ld bounces; root stops %ld with directions, %ld without\n", s.name.c_str(),
                s.method.c_str(), bounces, with.driver.statistics.root_stops, without.driver.statistics.root_stops);
    EXPECT_EQ(with.driver.statistics.root_stops, bounces);
    EXPECT_GE(without.driver.statistics.root_stops, 2 * bounces - 1);
    EXPECT_LT(with.driver.statistics.reinitializations, without.driver.statistics.reinitializations);
  }
}

namespace {

struct PlantRun {
  simulation::SimulationResult trajectory;
  std::vector<models::ProcessChange> changes;
  solver::DriverResult driver;
};

/// simultaneous_crossing.toml's material point under `variant`, with its
/// declared directions or without, through the registry's integrator.
PlantRun run_plant(const Solver& s, models::KineticsVariant variant, bool directions) {
  const simulation::Scenario sc = simulation::load_scenario(std::filesystem::path(SMASIM_SOURCE_DIR) /
                                                            "data/scenarios/adversarial/simultaneous_crossing.toml");
  models::MaterialPointDae dae(sc.parameters, variant, sc.temperature_c, sc.sigma_mpa, sc.initial);
  solver::HybridContext<models::MaterialPointDae> context;
  solver::DaeAdapter<models::MaterialPointDae> view(dae, context);
  const WithoutDirections plain(view);
  const solver::DaeView& used = directions ? static_cast<const solver::DaeView&>(view) : plain;
  auto integrator = solver::make_integrator(s.name, used, settings_for(s));
  PlantRun out;
  std::vector<double> xi;
  auto r = solver::run_hybrid(dae, context, *integrator, {.t_end = sc.t_end_s, .output_interval = 1.0},
                                  [&](double t, std::span<const double> y, auto, const auto&, solver::RowKind kind) {
                                    if (kind != solver::RowKind::output) return;
                                    out.trajectory.t.push_back(t);
                                    out.trajectory.xi.push_back(y[models::material_point_index::xi]);
                                  });
  out.driver = r;
  out.changes = std::move(r.events);
  return out;
}

}  // namespace

TEST(RootDirections, PlantPassesOverCrossingsThatCannotChangeTheProcess) {
  for (const Solver& s : kSundials) {
    SCOPED_TRACE(s.name + " " + s.method);
    const PlantRun with = run_plant(s, models::KineticsVariant::modified, true);
    const PlantRun without = run_plant(s, models::KineticsVariant::modified, false);
    ASSERT_TRUE(with.driver.completed) << with.driver.message;
    ASSERT_TRUE(without.driver.completed) << without.driver.message;
    // The four changes of test_adversarial_events' SimultaneousCrossing, alike.
    ASSERT_EQ(with.changes.size(), 4u);
    ASSERT_EQ(without.changes.size(), 4u);
    for (std::size_t k = 0; k < 4; ++k) {
      EXPECT_EQ(with.changes[k].from, without.changes[k].from) << k;
      EXPECT_EQ(with.changes[k].to, without.changes[k].to) << k;
      EXPECT_NEAR(with.changes[k].t, without.changes[k].t, 1e-9) << k;
      EXPECT_NEAR(with.changes[k].xi_after, without.changes[k].xi_after, 1e-9) << k;
    }
    ASSERT_EQ(with.trajectory.xi.size(), without.trajectory.xi.size());
    for (std::size_t i = 0; i < with.trajectory.xi.size(); ++i)
      EXPECT_NEAR(with.trajectory.xi[i], without.trajectory.xi[i], 1e-8) << "t = " << with.trajectory.t[i];
    // Every stop a change with the directions; g4 rising and g2 falling
    // (and whichever of the simultaneous pair has the wrong direction) are
    // quiet stops more without them.
    std::printf("  plant %-6s %-4s: root stops %ld with directions, %ld without\n", s.name.c_str(), s.method.c_str(),
                with.driver.statistics.root_stops, without.driver.statistics.root_stops);
    EXPECT_EQ(with.driver.statistics.root_stops, 4);
    EXPECT_GE(without.driver.statistics.root_stops, 6);
  }
}
