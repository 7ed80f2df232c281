// The material point (MODEL.md §2) on IDA: band-entry and band-exit event
// times against their analytic values.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "models/material_point.h"
#include "solver/hybrid_driver.h"
#include "solver/ida_integrator.h"

using namespace smasim;

namespace {

struct RampRun {
  std::vector<models::ProcessChange> changes;
  solver::DriverResult result;
  double max_constraint_violation = 0;  // |ξ − ξ_br(τ)| over the output rows
};

RampRun heat_at_constant_stress(models::KineticsVariant variant, double sigma_mpa, double rtol) {
  const models::PlantParameters p;
  // T_p = 20 + t °C for 60 s, σ constant.
  models::MaterialPointDae system(p, variant,
                                  models::InputProfile({0.0, 60.0}, {20.0, 80.0},
                                                       models::Interpolation::linear),
                                  models::InputProfile::constant(sigma_mpa));
  solver::HybridContext<models::MaterialPointDae> context;
  solver::DaeAdapter<models::MaterialPointDae> view(system, context);
  solver::IdaIntegrator ida(view, {.relative_tolerance = rtol, .absolute_tolerances = {rtol * 1e-2}});
  RampRun run;
  auto r = solver::run_hybrid(
      system, context, ida, {.t_start = 0.0, .t_end = 60.0, .output_interval = 0.25},
      [&](double, std::span<const double> y, std::span<const double>,
          const models::KineticsState& k, solver::RowKind) {
        namespace ix = models::material_point_index;
        const double xi_br = system.kinetics().branch(k, y[ix::temperature], y[ix::sigma]).xi;
        run.max_constraint_violation =
            std::max(run.max_constraint_violation, std::abs(y[ix::xi] - xi_br));
      });
  run.result = r;
  run.changes = std::move(r.events);
  return run;
}

}  // namespace

TEST(MaterialPoint, BandEntryAndExitAtTheAnalyticTimes) {
  const models::MaterialParameters m;
  for (const double sigma : {50.0, 150.0, 250.0}) {
    for (const double rtol : {1e-6, 1e-10}) {
      const RampRun run = heat_at_constant_stress(models::KineticsVariant::modified, sigma, rtol);
      ASSERT_TRUE(run.result.completed) << run.result.message;
      ASSERT_EQ(run.changes.size(), 2u);
      // T_p(t) = A_s + σ/C_A ⇒ t = A_s + σ/C_A − 20, and likewise for A_f.
      const double t_start = m.austenite_start_c + sigma / m.stress_influence_a_mpa_per_c - 20.0;
      const double t_finish = m.austenite_finish_c + sigma / m.stress_influence_a_mpa_per_c - 20.0;
      EXPECT_EQ(run.changes[0].to, models::TransformationProcess::martensite_to_austenite);
      EXPECT_EQ(run.changes[1].to, models::TransformationProcess::none);
      // IDA's root finder locates a root to about 100 u (|t| + |h|).
      EXPECT_NEAR(run.changes[0].t, t_start, 1e-9) << "sigma " << sigma << " rtol " << rtol;
      EXPECT_NEAR(run.changes[1].t, t_finish, 1e-9);
      EXPECT_NEAR(run.changes[1].xi_after, 0.0, 1e-12);
      // The output rows are IDA's interpolant, so the algebraic constraint
      // F = ξ − ξ_br(τ) holds there to the integration tolerance, not to
      // round-off (at steps it holds to the Newton tolerance).
      EXPECT_LT(run.max_constraint_violation, 10.0 * rtol);
    }
  }
}

TEST(MaterialPoint, OriginalAndModifiedAgreeOnAMonotoneRamp) {
  // Without reversals the two variants are the same model.
  const RampRun modified = heat_at_constant_stress(models::KineticsVariant::modified, 150.0, 1e-9);
  const RampRun original = heat_at_constant_stress(models::KineticsVariant::original, 150.0, 1e-9);
  ASSERT_EQ(modified.changes.size(), original.changes.size());
  for (std::size_t i = 0; i < modified.changes.size(); ++i) {
    EXPECT_NEAR(modified.changes[i].t, original.changes[i].t, 1e-9);
    EXPECT_EQ(modified.changes[i].to, original.changes[i].to);
  }
}

TEST(MaterialPoint, StrainRecoversTheTransformationStrain) {
  const models::PlantParameters p;
  models::MaterialPointDae system(p, models::KineticsVariant::modified,
                                  models::InputProfile::constant(20.0),
                                  models::InputProfile::constant(150.0));
  // ξ: 1 → 0 at fixed σ and T changes the strain by −ε_L (paper Eq. 1).
  EXPECT_NEAR(system.strain(20.0, 150.0, 1.0) - system.strain(20.0, 150.0, 0.0),
              p.material.max_recoverable_strain, 1e-15);
  EXPECT_DOUBLE_EQ(system.strain(20.0, 150.0, 1.0), 0.0);  // the reference state
}

// MaterialPointDae::jacobian (dF/dy + cj dF/dy', column-major) against
// central difference quotients of its own residual, at states the
// isobaric minor loop of MODEL.md §6 (a) visits: every process (none, MA,
// AM) and both variants, including the original model's jumped branches.
TEST(MaterialPoint, JacobianMatchesDifferenceQuotientsInEveryProcess) {
  namespace ix = models::material_point_index;
  using P = models::TransformationProcess;
  const models::PlantParameters p;
  const models::MaterialParameters& m = p.material;
  for (const auto variant : {models::KineticsVariant::modified, models::KineticsVariant::original}) {
    models::MaterialPointDae system(
        p, variant,
        models::InputProfile({0, 10, 20, 30, 40, 50, 60, 70, 80}, {20, 53, 50, 58, 32, 35, 30, 10, 20},
                             models::Interpolation::linear),
        models::InputProfile::constant(150.0));
    solver::HybridContext<models::MaterialPointDae> context;
    solver::DaeAdapter<models::MaterialPointDae> view(system, context);
    solver::IdaIntegrator ida(view, {.relative_tolerance = 1e-8, .absolute_tolerances = {1e-10}});
    int checked[3] = {0, 0, 0};
    double worst = 0, largest_coupling = 0;
    const double cj = 23.0;  // any value: the residual is linear in y'
    const solver::DriverResult result = solver::run_hybrid(
        system, context, ida, {.t_start = 0.0, .t_end = 80.0, .output_interval = 0.5},
        [&](double t, std::span<const double> y, std::span<const double> yp,
            const models::KineticsState& k, solver::RowKind kind) {
          // The run's discrete state must be the row's (the Jacobian reads it).
          if (kind != solver::RowKind::output || !(context.x.kinetics == k)) return;
          // Not within a step of a band edge, where ξ_br has a kink in its
          // second derivative and a difference quotient straddles it.
          const double h = 1e-6;
          const double tau_a = y[ix::temperature] - y[ix::sigma] / m.stress_influence_a_mpa_per_c;
          const double tau_m = y[ix::temperature] - y[ix::sigma] / m.stress_influence_m_mpa_per_c;
          for (double edge : {m.austenite_start_c, m.austenite_finish_c})
            if (std::abs(tau_a - edge) < 1e3 * h) return;
          for (double edge : {m.martensite_start_c, m.martensite_finish_c})
            if (std::abs(tau_m - edge) < 1e3 * h) return;
          std::vector<double> jac(9), rp(3), rm(3);
          ASSERT_EQ(system.jacobian(context.x, t, cj, y, yp, jac), models::EvaluationStatus::ok);
          for (std::size_t j = 0; j < 3; ++j) {
            std::vector<double> yplus(y.begin(), y.end()), ypplus(yp.begin(), yp.end());
            std::vector<double> yminus = yplus, ypminus = ypplus;
            yplus[j] += h;
            ypplus[j] += cj * h;
            yminus[j] -= h;
            ypminus[j] -= cj * h;
            ASSERT_EQ(system.residual(context.x, t, yplus, ypplus, rp), models::EvaluationStatus::ok);
            ASSERT_EQ(system.residual(context.x, t, yminus, ypminus, rm), models::EvaluationStatus::ok);
            for (std::size_t i = 0; i < 3; ++i) {
              const double fd = (rp[i] - rm[i]) / (2 * h);
              // Central differences: error h²·|ξ_br'''|/C ≲ 1e-12 plus
              // round-off 1e-16/h ≈ 1e-10.
              const double error = std::abs(jac[j * 3 + i] - fd);
              worst = std::max(worst, error);
              EXPECT_LT(error, 1e-8 * std::max(1.0, std::abs(fd)))
                  << to_string(variant) << " t = " << t << " process " << to_string(k.process)
                  << " entry (" << i << ", " << j << ")";
            }
          }
          largest_coupling = std::max(largest_coupling, std::abs(jac[ix::temperature * 3 + ix::xi]));
          ++checked[static_cast<int>(k.process)];
        });
    ASSERT_TRUE(result.completed) << result.message;
    // Every process was visited, with ξ_br' ≠ 0 in MA and AM.
    EXPECT_GE(checked[static_cast<int>(P::none)], 10) << to_string(variant);
    EXPECT_GE(checked[static_cast<int>(P::martensite_to_austenite)], 10) << to_string(variant);
    EXPECT_GE(checked[static_cast<int>(P::austenite_to_martensite)], 10) << to_string(variant);
    // The coupling entries ∂F_ξ/∂T = −ξ_br' were exercised, not only a
    // diagonal against a diagonal (|ξ_br'| reaches a_A/2 ≈ 0.1 per °C).
    EXPECT_GT(largest_coupling, 0.05) << to_string(variant);
    EXPECT_LT(worst, 1e-8);
  }
}
