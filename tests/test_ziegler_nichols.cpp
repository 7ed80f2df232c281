// The Ziegler–Nichols ultimate-gain search (simulation/ziegler_nichols.h,
// MODEL.md §3 `pid_zn`) on the default plant.
//
// Tested: the search follows its documented rule (doubling, geometric
// bisection, K_u the smallest oscillating gain of its trials, bracketed
// within 2^(1/2^steps)), P_u is the K_u trial's period, the PID follows the
// ultimate-gain table; and, judged by an analysis of the true angle written
// here (not the search's), K_u is the onset of sustained oscillation: below
// it the loop settles into the quantizer's dither, at and above it it keeps
// swinging far beyond it. The former rule failed that (issue 10): it counted
// the dither and a decaying transient as oscillation and reported
// K_u = 227 °C/deg, where the loop still settles (the onset is ≈ 325).
// With an ideal sensor the same rule finds the loop's small limit cycle,
// which a 12-bit encoder cannot tell from dither, at a far lower gain.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "simulation/closed_loop.h"
#include "simulation/ziegler_nichols.h"

using namespace smasim;

namespace {

struct Swings {
  double early_deg = 0;  ///< peak-to-peak of θ over the first half of the analysed tail
  double late_deg = 0;   ///< … and over the second half
  double period_s = 0;   ///< mean spacing of upward crossings of the tail's mean (0 if < 3)
};

/// The proportional loop u = K e for `record_s` seconds, as the search runs it.
Swings proportional_loop(double gain, double record_s, const simulation::ClosedLoopSettings& base = {}) {
  simulation::ClosedLoopSettings s = base;
  s.law = simulation::ControlLaw::proportional;
  s.gains.proportional_gain = gain;
  s.t_end_s = record_s;
  const simulation::ClosedLoopResult r =
      simulation::simulate_closed_loop(models::PlantParameters{}, models::KineticsVariant::modified, s);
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
  // Upward crossings with hysteresis (a Schmitt trigger at ± the dither's
  // size, two quanta, about the mean), so wiggles near the mean count no
  // extra cycle and the modulated cycles near the onset none fewer.
  const double band = 2 * s.sensor.resolution_deg;
  std::vector<double> up;
  bool below = false;
  for (std::size_t k = start; k < n; ++k) {
    if (theta[k] < mean - band) below = true;
    if (below && theta[k] >= mean + band) {
      up.push_back(r.t_sample[k]);
      below = false;
    }
  }
  if (up.size() >= 3) w.period_s = (up.back() - up.front()) / static_cast<double>(up.size() - 1);
  return w;
}


const simulation::UltimateGainResult& search_result() {
  static const simulation::UltimateGainResult r = simulation::find_ultimate_gain(
      models::PlantParameters{}, models::KineticsVariant::modified, simulation::ClosedLoopSettings{},
      simulation::UltimateGainSearch{});
  return r;
}

simulation::ClosedLoopSettings ideal_sensor() {
  simulation::ClosedLoopSettings s;
  s.sensor.resolution_deg = 0.0;
  return s;
}

void search_follows_its_rule_and_the_ultimate_gain_table() {
  const simulation::ClosedLoopSettings base;
  const simulation::UltimateGainSearch search;
  const simulation::UltimateGainResult& r = search_result();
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
  // The K_u trial oscillated beyond the dither band, and P_u is its period.
  const auto at_ku = std::find_if(trials.begin(), trials.end(),
                                  [&](const simulation::GainTrial& t) { return t.gain == ku; });
  ASSERT_NE(at_ku, trials.end());
  EXPECT_TRUE(at_ku->oscillating);
  EXPECT_DOUBLE_EQ(r.min_swing_deg, search.min_swing_quanta * base.sensor.resolution_deg);
  EXPECT_GE(at_ku->late_swing_deg, r.min_swing_deg);
  EXPECT_GE(at_ku->late_swing_deg, search.sustained_ratio * at_ku->early_swing_deg);
  EXPECT_EQ(at_ku->amplitude_deg, at_ku->late_swing_deg / 2);
  // Every trial below the bracket's lower end is judged not oscillating by the same rule.
  for (const simulation::GainTrial& t : trials)
    EXPECT_EQ(t.oscillating, t.late_swing_deg >= r.min_swing_deg &&
                                 t.late_swing_deg >= search.sustained_ratio * t.early_swing_deg && t.period_s > 0)
        << "K = " << t.gain;
  EXPECT_EQ(at_ku->period_s, r.ultimate_period_s);
  EXPECT_GT(r.ultimate_period_s, 2 * base.period_s);  // resolved by the 20 Hz samples

  // The PID of the ultimate-gain rule (MODEL.md §3): K_p = 0.6 K_u,
  // T_i = P_u/2, T_d = P_u/8, in parallel form K_i = K_p/T_i, K_d = K_p T_d.
  EXPECT_DOUBLE_EQ(r.pid.kp, 0.6 * ku);
  EXPECT_DOUBLE_EQ(r.pid.ki, 0.6 * ku / (r.ultimate_period_s / 2));
  EXPECT_DOUBLE_EQ(r.pid.kd, 0.6 * ku * r.ultimate_period_s / 8);
}

// Below K_u the oscillation dies out into the quantizer's dither (the true
// angle toggles across one or two quanta: ≤ 3 q peak to peak); at K_u and
// above it persists beyond the dither band (≥ 4 q), not decaying, at P_u.
void ku_is_the_onset_of_sustained_oscillation() {
  const simulation::ClosedLoopSettings base;
  const simulation::UltimateGainSearch search;
  const simulation::UltimateGainResult& r = search_result();
  ASSERT_TRUE(r.found);
  const double ku = r.ultimate_gain, q = base.sensor.resolution_deg;
  const Swings lower = proportional_loop(0.9 * ku, search.record_s);
  const Swings onset = proportional_loop(ku, search.record_s);
  const Swings upper = proportional_loop(1.1 * ku, search.record_s);
  std::printf("K_u = %.4g: 0.9 K_u: %.4g -> %.4g deg; K_u: %.4g -> %.4g deg (period %.4g s); 1.1 K_u: %.4g -> %.4g deg\n",
              ku, lower.early_deg, lower.late_deg, onset.early_deg, onset.late_deg, onset.period_s,
              upper.early_deg, upper.late_deg);
  EXPECT_LE(lower.late_deg, 3 * q);
  EXPECT_GE(onset.late_deg, 4 * q);
  EXPECT_GT(onset.late_deg, 0.9 * onset.early_deg);
  EXPECT_GE(upper.late_deg, 4 * q);
  EXPECT_GT(upper.late_deg, 0.9 * upper.early_deg);
  EXPECT_NEAR(onset.period_s, r.ultimate_period_s, 0.05 * r.ultimate_period_s);
}

// The rule judges by what the sensor can show, so with an ideal sensor the
// onset is the loop's own small limit cycle (the 20 Hz sampling and the
// thermal lag destabilise the linearised loop; the hysteresis of minor loops
// bounds the swing at about 0.1 deg). It sets in at a gain far below the
// quantized loop's onset, at a much shorter period, with the floor
// min_swing_of_step · r as the only threshold.
void an_ideal_sensor_finds_the_loops_small_limit_cycle() {
  const simulation::ClosedLoopSettings base = ideal_sensor();
  const simulation::UltimateGainSearch search;
  const simulation::UltimateGainResult ideal = simulation::find_ultimate_gain(
      models::PlantParameters{}, models::KineticsVariant::modified, base, search);
  ASSERT_TRUE(ideal.found);
  const double ku = ideal.ultimate_gain;
  EXPECT_DOUBLE_EQ(ideal.min_swing_deg, search.min_swing_of_step * base.reference_deg);
  const Swings lower = proportional_loop(0.8 * ku, search.record_s, base);
  const Swings onset = proportional_loop(ku, search.record_s, base);
  std::printf("ideal sensor: K_u = %.4g, P_u = %.4g s; 0.8 K_u: %.3g -> %.3g deg; K_u: %.3g -> %.3g deg\n", ku,
              ideal.ultimate_period_s, lower.early_deg, lower.late_deg, onset.early_deg, onset.late_deg);
  EXPECT_LT(ku, search_result().ultimate_gain / 5);
  EXPECT_LT(ideal.ultimate_period_s, search_result().ultimate_period_s / 2);
  EXPECT_LT(lower.late_deg, ideal.min_swing_deg);
  EXPECT_LT(lower.late_deg, lower.early_deg);  // decaying
  EXPECT_GE(onset.late_deg, ideal.min_swing_deg);
  EXPECT_GT(onset.late_deg, 0.9 * onset.early_deg);
}

}  // namespace

// One test for the three checks of the default search (ctest runs every
// test in a process of its own, so a static fixture would be recomputed
// for each: the search is most of their cost).
TEST(UltimateGain, SearchFollowsItsRuleKuIsTheOnsetAndAnIdealSensorFindsTheLoopsLimitCycle) {
  {
    SCOPED_TRACE("search follows its rule and the ultimate-gain table");
    search_follows_its_rule_and_the_ultimate_gain_table();
  }
  {
    SCOPED_TRACE("K_u is the onset of sustained oscillation");
    ku_is_the_onset_of_sustained_oscillation();
  }
  {
    SCOPED_TRACE("an ideal sensor finds the loop's small limit cycle");
    an_ideal_sensor_finds_the_loops_small_limit_cycle();
  }
}

// A plant (or a gain range) on which no gain oscillates is a result with
// a message that says what was tried and what was looked for.
TEST(UltimateGain, NoOscillatingGainIsReportedWithTheRangeAndTheThreshold) {
  simulation::UltimateGainSearch search;
  search.max_gain = 64.0;  // below the default plant's onset (≈ 325)
  search.record_s = 10.0;
  const simulation::ClosedLoopSettings base;
  const simulation::UltimateGainResult r = simulation::find_ultimate_gain(
      models::PlantParameters{}, models::KineticsVariant::modified, base, search);
  EXPECT_FALSE(r.found);
  EXPECT_EQ(r.trials.size(), 8u);  // 0.5, 1, …, 64
  for (const simulation::GainTrial& t : r.trials) EXPECT_FALSE(t.oscillating) << t.gain;
  EXPECT_NE(r.message.find("8 proportional gains tried from 0.5 to 64 degC/deg"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("beyond 0.351562 deg"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("use pid_tdc or tdc"), std::string::npos) << r.message;
}
