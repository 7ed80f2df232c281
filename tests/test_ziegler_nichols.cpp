// The Ziegler–Nichols ultimate-gain search (validation/ziegler_nichols.h,
// MODEL.md §3 `pid_zn`) on the default plant.
//
// What holds and is tested: the search follows its documented rule
// (doubling, geometric bisection, K_u the smallest oscillating gain of its
// trials, bracketed within 2^(1/2^steps)), P_u is the K_u trial's period,
// and the PID follows the ultimate-gain table.
//
// What does not hold (DISABLED_ below, reported on issue 10): that K_u is the
// onset of sustained oscillation. Judged by an analysis of the true angle
// written here (not controllers::analyze_oscillation), 0.9 K_u still swings
// by 4 deg at the end of the 40 s record (the search's own classifier calls
// it sustained at 1.0 deg, i.e. "oscillating"), while the K_u trial itself
// decays from 1.8 to 0.3 deg into a one-quantum limit cycle: with the clamp
// and a gain of ~200 °C/deg the P loop is a relay with a 0.3 deg linear zone,
// its classification is not monotone in K, and the K_u trial's "growing"
// comes from a few irregular swings of the decaying transient (the small
// cycle is below analyze_oscillation's 20 % swing threshold).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "validation/closed_loop.h"
#include "validation/ziegler_nichols.h"

using namespace smasim;

namespace {

struct Swings {
  double early_deg = 0;  ///< peak-to-peak of θ over the first half of the analysed tail
  double late_deg = 0;   ///< … and over the second half
  double period_s = 0;   ///< mean spacing of upward crossings of the tail's mean (0 if < 2)
};

/// The proportional loop u = K e for `record_s` seconds, as the search runs it.
Swings proportional_loop(double gain, double record_s) {
  validation::ClosedLoopSettings s;
  s.law = validation::ControlLaw::proportional;
  s.gains.proportional_gain = gain;
  s.t_end_s = record_s;
  const validation::ClosedLoopResult r =
      validation::simulate_closed_loop(models::PlantParameters{}, models::KineticsVariant::modified, s);
  EXPECT_TRUE(r.trajectory.driver.completed) << r.trajectory.driver.message;
  // The tail after the step's transient: the last 60 % of the record, split in two.
  const std::vector<double>& theta = r.theta_true_deg;
  const std::size_t n = theta.size(), start = n * 2 / 5, middle = (start + n) / 2;
  auto peak_to_peak = [&](std::size_t a, std::size_t b) {
    const auto [lo, hi] = std::minmax_element(theta.begin() + a, theta.begin() + b);
    return *hi - *lo;
  };
  Swings w{peak_to_peak(start, middle), peak_to_peak(middle, n), 0.0};
  double mean = 0;
  for (std::size_t k = start; k < n; ++k) mean += theta[k];
  mean /= static_cast<double>(n - start);
  std::vector<double> up;
  for (std::size_t k = start + 1; k < n; ++k)
    if (theta[k - 1] < mean && theta[k] >= mean) up.push_back(r.t_sample[k]);
  if (up.size() >= 3) w.period_s = (up.back() - up.front()) / static_cast<double>(up.size() - 1);
  return w;
}


const validation::UltimateGainResult& search_result() {
  static const validation::UltimateGainResult r = validation::find_ultimate_gain(
      models::PlantParameters{}, models::KineticsVariant::modified, validation::ClosedLoopSettings{},
      validation::UltimateGainSearch{});
  return r;
}

}  // namespace

TEST(UltimateGain, SearchFollowsItsRuleAndTheUltimateGainTable) {
  const validation::ClosedLoopSettings base;
  const validation::UltimateGainSearch search;
  const validation::UltimateGainResult& r = search_result();
  ASSERT_TRUE(r.found);
  const double ku = r.ultimate_gain;
  std::printf("K_u = %.6g degC/deg, P_u = %.4g s after %zu trials\n", ku, r.ultimate_period_s, r.trials.size());

  // Doubling from the initial gain until a trial oscillates, then
  // `bisection_steps` geometric bisections of that bracket.
  const auto& trials = r.trials;
  std::size_t k = 0;
  while (k < trials.size() && !trials[k].oscillating) ++k;
  ASSERT_LT(k, trials.size());
  for (std::size_t i = 0; i <= k; ++i) EXPECT_DOUBLE_EQ(trials[i].gain, search.initial_gain * std::pow(2.0, i));
  ASSERT_EQ(trials.size(), k + 1 + static_cast<std::size_t>(search.bisection_steps));
  double lower = trials[k - 1].gain, upper = trials[k].gain;
  for (std::size_t i = k + 1; i < trials.size(); ++i) {
    EXPECT_DOUBLE_EQ(trials[i].gain, std::sqrt(lower * upper)) << "trial " << i;
    (trials[i].oscillating ? upper : lower) = trials[i].gain;
  }
  // K_u is the upper end of the final bracket, within 2^(1/2^steps) of its lower end.
  EXPECT_EQ(ku, upper);
  EXPECT_LE(upper / lower, std::pow(2.0, std::pow(0.5, search.bisection_steps)) * (1 + 1e-12));
  // The K_u trial oscillated visibly (one sensor quantum at least), and P_u is its period.
  const auto at_ku = std::find_if(trials.begin(), trials.end(),
                                  [&](const validation::GainTrial& t) { return t.gain == ku; });
  ASSERT_NE(at_ku, trials.end());
  EXPECT_TRUE(at_ku->oscillating);
  EXPECT_GE(at_ku->amplitude_deg, base.sensor.resolution_deg);
  EXPECT_EQ(at_ku->period_s, r.ultimate_period_s);
  EXPECT_GT(r.ultimate_period_s, 2 * base.period_s);  // resolved by the 20 Hz samples

  // The PID of the ultimate-gain rule (MODEL.md §3): K_p = 0.6 K_u,
  // T_i = P_u/2, T_d = P_u/8, in parallel form K_i = K_p/T_i, K_d = K_p T_d.
  EXPECT_DOUBLE_EQ(r.pid.kp, 0.6 * ku);
  EXPECT_DOUBLE_EQ(r.pid.ki, 0.6 * ku / (r.ultimate_period_s / 2));
  EXPECT_DOUBLE_EQ(r.pid.kd, 0.6 * ku * r.ultimate_period_s / 8);
}

// Fails today (see the header): kept to be enabled with a search that
// finds the onset of sustained oscillation on this plant.
TEST(UltimateGain, DISABLED_KuIsTheOnsetOfSustainedOscillation) {
  const validation::ClosedLoopSettings base;
  const validation::UltimateGainSearch search;
  const validation::UltimateGainResult& r = search_result();
  ASSERT_TRUE(r.found);
  const double ku = r.ultimate_gain, q = base.sensor.resolution_deg;
  const Swings lower = proportional_loop(0.9 * ku, search.record_s);
  const Swings onset = proportional_loop(ku, search.record_s);
  const Swings upper = proportional_loop(1.1 * ku, search.record_s);
  std::printf("0.9 K_u: %.4g -> %.4g deg; K_u: %.4g -> %.4g deg (period %.4g s); 1.1 K_u: %.4g -> %.4g deg\n",
              lower.early_deg, lower.late_deg, onset.early_deg, onset.late_deg, onset.period_s,
              upper.early_deg, upper.late_deg);
  // Below K_u the oscillation dies out (its late swing is below a quantum);
  // at K_u and above it persists at more than a quantum, at P_u.
  EXPECT_LT(lower.late_deg, q);
  EXPECT_GT(onset.late_deg, q);
  EXPECT_GT(onset.late_deg, 0.9 * onset.early_deg);
  EXPECT_GT(upper.late_deg, q);
  EXPECT_GT(upper.late_deg, 0.9 * upper.early_deg);
  EXPECT_NEAR(onset.period_s, r.ultimate_period_s, 0.05 * r.ultimate_period_s);
}
