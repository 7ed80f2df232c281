// The integrator registry (solver/integrator_registry.h): it lists every
// integrator with its capabilities, refuses names and methods nobody knows
// with a message that lists the known ones, and its type-erased integrator
// is the concrete one: the same bounce times, bit for bit, and the same
// statistics through the driver (the indirection changes no number).

#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "solver/cvode_integrator.h"
#include "solver/hybrid_driver.h"
#include "solver/integrator_registry.h"
#include "solver/odeint_integrators.h"
#include "tests/bouncing_ball.h"

using namespace smasim;
using solver::RowKind;

namespace {

template <class Integrator>
std::vector<double> bounce_times(Integrator& integrator, test::BouncingBall& ball,
                                 solver::DriverResult& result) {
  std::vector<double> times;
  result = solver::run_hybrid(ball, integrator, {.t_start = 0.0, .t_end = 2.0, .output_interval = 0.1},
                              [&](double t, std::span<const double>, std::span<const double>, int,
                                  RowKind kind) {
                                if (kind == RowKind::after_event) times.push_back(t);
                              });
  return times;
}

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no std::invalid_argument)";
}

}  // namespace

TEST(IntegratorRegistry, ListsEveryIntegratorOnceWithItsCapabilities) {
  const std::vector<std::string> names = solver::integrator_names();
  const std::set<std::string> unique(names.begin(), names.end());
  EXPECT_EQ(unique.size(), names.size());
  for (const char* expected : {"ida", "cvode", "dopri5", "rk4"})
    EXPECT_TRUE(unique.count(expected)) << expected;
  // The study order of the reference outputs comes first.
  ASSERT_GE(names.size(), 4u);
  EXPECT_EQ(std::vector<std::string>(names.begin(), names.begin() + 4),
            (std::vector<std::string>{"ida", "cvode", "dopri5", "rk4"}));
  const auto& ida = solver::integrator_entry("ida").capabilities;
  EXPECT_TRUE(ida.implicit);
  EXPECT_EQ(ida.form, solver::IntegratorForm::dae);
  EXPECT_EQ(ida.double_crossings_default, solver::DoubleCrossingCheck::locate);
  const auto& rk4 = solver::integrator_entry("rk4").capabilities;
  EXPECT_TRUE(rk4.fixed_step);
  EXPECT_FALSE(rk4.implicit);
  EXPECT_EQ(rk4.double_crossings_default, solver::DoubleCrossingCheck::warn);
  EXPECT_EQ(solver::integrator_entry("dopri5").capabilities.double_crossings_default,
            solver::DoubleCrossingCheck::locate);
  for (const solver::IntegratorEntry& e : solver::integrator_registry()) {
    EXPECT_EQ(e.name.find('-'), std::string::npos) << e.name << ": labels split at '-'";
    EXPECT_FALSE(e.summary.empty()) << e.name;
  }
  // Labels: one per integrator without methods, one per method otherwise,
  // and each parses back.
  for (const std::string& label : solver::integrator_labels()) {
    const solver::IntegratorChoice c = solver::parse_integrator_label(label);
    const solver::IntegratorEntry& e = solver::integrator_entry(c.name);
    EXPECT_EQ(c.method.empty(), e.methods.empty()) << label;
  }
}

TEST(IntegratorRegistry, EveryEntryIsBuiltByItsFactory) {
  // The catalogue (integrator_catalog.cpp) and the factories
  // (integrator_registry.cpp) are two tables: every catalogued name and
  // method must build an integrator of that name that runs.
  for (const std::string& label : solver::integrator_labels()) {
    const solver::IntegratorChoice c = solver::parse_integrator_label(label);
    if (solver::needs_split(c)) continue;  // the ball declares no IMEX split
    test::BouncingBall ball(0.8);
    solver::DaeAdapter<test::BouncingBall> view(ball);
    solver::IntegratorSettings settings{.relative_tolerance = 1e-8, .absolute_tolerances = {1e-10},
                                        .fixed_step = 1e-3, .method = c.method};
    const auto integrator = solver::make_integrator(c.name, view, settings);
    ASSERT_NE(integrator, nullptr) << label;
    EXPECT_EQ(integrator->name(), c.name) << label;
    solver::DriverResult result;
    const std::vector<double> times = bounce_times(*integrator, ball, result);
    EXPECT_TRUE(result.completed) << label << ": " << result.message;
    EXPECT_FALSE(times.empty()) << label;
  }
}

TEST(IntegratorRegistry, UnknownNamesAndMethodsAreRefusedListingTheKnownOnes) {
  test::BouncingBall ball(0.8);
  solver::DaeAdapter<test::BouncingBall> view(ball);
  const std::string unknown = message_of([&] { solver::make_integrator("euler", view, {}); });
  EXPECT_NE(unknown.find("integrator \"euler\" is not known"), std::string::npos) << unknown;
  for (const std::string& name : solver::integrator_names())
    EXPECT_NE(unknown.find("\"" + name + "\""), std::string::npos) << name << " missing in: " << unknown;
  EXPECT_EQ(solver::find_integrator("euler"), nullptr);
  EXPECT_EQ(solver::find_integrator("IDA"), nullptr) << "names are case-sensitive";
  const std::string method = message_of([&] { solver::make_integrator("cvode", view, {.method = "adams"}); });
  EXPECT_NE(method.find("integrator \"cvode\" has no method \"adams\""), std::string::npos) << method;
}

TEST(IntegratorRegistry, BadSettingsAreSetUpErrors) {
  test::BouncingBall ball(0.8);
  solver::DaeAdapter<test::BouncingBall> view(ball);
  EXPECT_THROW(solver::make_integrator("rk4", view, {.fixed_step = -1.0}), solver::SolverSetupError);
  EXPECT_THROW(solver::make_integrator("cvode", view, {.relative_tolerance = 0.0}), solver::SolverSetupError);
  EXPECT_THROW(solver::make_integrator("dopri5", view, {.absolute_tolerances = {1e-8, 1e-8}}),
               solver::SolverSetupError);
}

TEST(IntegratorRegistry, TypeErasedIntegratorGivesTheConcreteOnesNumbers) {
  const solver::IntegratorSettings settings{.relative_tolerance = 1e-9, .absolute_tolerances = {1e-11}};
  auto same = [](const solver::IntegratorStatistics& a, const solver::IntegratorStatistics& b) {
    return a.steps == b.steps && a.rejected_steps == b.rejected_steps &&
           a.residual_evaluations == b.residual_evaluations &&
           a.jacobian_evaluations == b.jacobian_evaluations &&
           a.indicator_evaluations == b.indicator_evaluations && a.root_stops == b.root_stops &&
           a.events == b.events && a.reinitializations == b.reinitializations;
  };
  {
    test::BouncingBall ball(0.8);
    solver::DaeAdapter<test::BouncingBall> view(ball);
    solver::CvodeIntegrator concrete(view, {.relative_tolerance = 1e-9, .absolute_tolerances = {1e-11}});
    solver::DriverResult a, b;
    const std::vector<double> direct = bounce_times(concrete, ball, a);
    test::BouncingBall ball2(0.8);
    solver::DaeAdapter<test::BouncingBall> view2(ball2);
    const auto erased = solver::make_integrator("cvode", view2, settings);
    EXPECT_EQ(erased->name(), "cvode");
    const std::vector<double> through_registry = bounce_times(*erased, ball2, b);
    ASSERT_TRUE(a.completed && b.completed) << a.message << b.message;
    ASSERT_GE(direct.size(), 3u);
    EXPECT_EQ(direct, through_registry);
    EXPECT_TRUE(same(a.statistics, b.statistics));
  }
  {
    test::BouncingBall ball(0.8);
    solver::DaeAdapter<test::BouncingBall> view(ball);
    solver::Dopri5Integrator concrete(view, {.relative_tolerance = 1e-9, .absolute_tolerance = 1e-11});
    solver::DriverResult a, b;
    const std::vector<double> direct = bounce_times(concrete, ball, a);
    test::BouncingBall ball2(0.8);
    solver::DaeAdapter<test::BouncingBall> view2(ball2);
    const auto erased = solver::make_integrator("dopri5", view2, settings);
    const std::vector<double> through_registry = bounce_times(*erased, ball2, b);
    ASSERT_TRUE(a.completed && b.completed);
    EXPECT_EQ(direct, through_registry);
    EXPECT_TRUE(same(a.statistics, b.statistics));
  }
}
