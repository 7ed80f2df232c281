// Step-response metrics (MODEL.md §4, paper Table 1) on synthetic signals
// whose settling time, mean, peak-to-peak and chattering are known.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "simulation/metrics.h"

using smasim::simulation::step_metrics;
using smasim::simulation::StepMetrics;

namespace {

constexpr double kPeriod = 0.05, kEnd = 100.0, kReference = 80.0;

std::vector<double> times() {
  std::vector<double> t;
  for (int k = 0; k <= static_cast<int>(std::lround(kEnd / kPeriod)); ++k) t.push_back(k * kPeriod);
  return t;
}

template <class F>
std::vector<double> sample(const std::vector<double>& t, F f) {
  std::vector<double> v;
  for (double tk : t) v.push_back(f(tk));
  return v;
}

}  // namespace

TEST(StepMetrics, ExponentialSettlesAtTauLn50) {
  const auto t = times();
  const double tau = 2.0;
  const auto e = sample(t, [&](double x) { return kReference * std::exp(-x / tau); });
  const std::vector<double> u(t.size(), 1.0);
  const StepMetrics m = step_metrics(t, e, u, kReference);
  ASSERT_TRUE(m.settled);
  // |e| ≤ 1.6° from t = τ ln 50 on; the metric is the first sample after it.
  const double exact = tau * std::log(50.0);
  EXPECT_GE(m.t_settle_s, exact);
  EXPECT_LT(m.t_settle_s, exact + kPeriod);
  EXPECT_NEAR(m.mean_error_deg, 0.0, 1e-6);
  EXPECT_EQ(m.chattering, 0u);
  EXPECT_GE(m.window_samples, 400u);
  EXPECT_LE(m.window_samples, 401u);
}

TEST(StepMetrics, NeverSettles) {
  const auto t = times();
  const std::vector<double> u(t.size(), 0.0);
  const auto ringing = sample(t, [](double x) { return 5.0 * std::sin(x); });
  StepMetrics m = step_metrics(t, ringing, u, kReference);
  EXPECT_FALSE(m.settled);
  EXPECT_TRUE(std::isinf(m.t_settle_s));
  // Inside the band everywhere except the very last sample: not settled either.
  std::vector<double> late(t.size(), 0.0);
  late.back() = 2.0;
  m = step_metrics(t, late, u, kReference);
  EXPECT_FALSE(m.settled);
  // Inside from the start: settled at the first sample.
  m = step_metrics(t, std::vector<double>(t.size(), 1.0), u, kReference);
  EXPECT_TRUE(m.settled);
  EXPECT_EQ(m.t_settle_s, 0.0);
}

TEST(StepMetrics, MeanAndPeakToPeakOfASinusoidInTheLastWindow) {
  const auto t = times();
  const double mean = 0.3, amplitude = 0.1, period = 2.0;
  // Large before the window, a small limit cycle inside it.
  const auto e = sample(t, [&](double x) {
    return x < 70.0 ? 30.0 * std::cos(x)
                    : mean + amplitude * std::sin(2.0 * std::numbers::pi * x / period);
  });
  const std::vector<double> u(t.size(), 0.0);
  const StepMetrics m = step_metrics(t, e, u, kReference, 20.0);
  EXPECT_NEAR(m.mean_error_deg, mean, 1e-12);  // whole periods (plus one zero sample)
  EXPECT_NEAR(m.delta_error_deg, 2.0 * amplitude, 1e-12);  // the samples hit both peaks
  // Backward difference of A sin(ωt): its extremes are ±A sin(ωL/2)·2/L · cos(ωL/2),
  // i.e. A sin(ωL)/L (the sample grid puts the difference's midpoint L/2 off a peak).
  const double omega = 2.0 * std::numbers::pi / period;
  EXPECT_NEAR(m.delta_error_dot_deg_per_s, 2.0 * amplitude * std::sin(omega * kPeriod) / kPeriod,
              1e-9);
  EXPECT_TRUE(m.settled);
  EXPECT_LT(m.t_settle_s, 70.0 + kPeriod);
}

TEST(StepMetrics, ChatteringCountsSignReversalsOfTheIncrementsInTheWindow) {
  const auto t = times();
  const std::vector<double> e(t.size(), 0.0);
  std::vector<double> u(t.size(), 0.0);
  // Before the window: reversals at every sample, which must not count.
  for (std::size_t k = 0; k < t.size() / 2; ++k) u[k] = (k % 2 == 0) ? 1.0 : -1.0;
  for (std::size_t k = t.size() / 2; k < t.size(); ++k) u[k] = 0.0;
  EXPECT_EQ(step_metrics(t, e, u, kReference).chattering, 0u);
  // In the window: increments + + 0 − 0 + − 0 0 + → zeros skipped, 4 reversals.
  const std::vector<double> tail{0, 1, 2, 2, 1, 1, 3, 0, 0, 0, 4};
  for (std::size_t j = 0; j < tail.size(); ++j) u[t.size() - tail.size() + j] = tail[j];
  EXPECT_EQ(step_metrics(t, e, u, kReference).chattering, 4u);
  // A monotone ramp never reverses; an alternating command reverses every sample.
  const auto ramp = sample(t, [](double x) { return 0.1 * x; });
  EXPECT_EQ(step_metrics(t, e, ramp, kReference).chattering, 0u);
  std::vector<double> alternating(t.size());
  for (std::size_t k = 0; k < t.size(); ++k) alternating[k] = (k % 2 == 0) ? 0.5 : 0.7;
  const StepMetrics m = step_metrics(t, e, alternating, kReference);
  EXPECT_EQ(m.chattering, m.window_samples - 1);  // one difference per window sample
}

TEST(StepMetrics, RejectsInconsistentInput) {
  const std::vector<double> t{0.0, 0.05, 0.1}, e{1, 2, 3}, u{0, 0};
  EXPECT_THROW(step_metrics(t, e, u, kReference), std::invalid_argument);
  EXPECT_THROW(step_metrics(t, e, e, 0.0), std::invalid_argument);
  EXPECT_THROW(step_metrics(std::vector<double>{0.0, 0.0, 0.1}, e, e, kReference),
               std::invalid_argument);
  EXPECT_THROW(step_metrics({}, {}, {}, kReference), std::invalid_argument);
}
