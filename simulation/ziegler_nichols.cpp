#include "simulation/ziegler_nichols.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "controllers/oscillation.h"

namespace smasim::simulation {

namespace {

/// Peak-to-peak of v over [first, last).
double swing(const std::vector<double>& v, std::size_t first, std::size_t last) {
  if (last <= first) return 0.0;
  const auto [lo, hi] = std::minmax_element(v.begin() + static_cast<std::ptrdiff_t>(first),
                                            v.begin() + static_cast<std::ptrdiff_t>(last));
  return *hi - *lo;
}

GainTrial trial(const models::PlantParameters& p, models::KineticsVariant variant,
                ClosedLoopSettings s, double gain, const UltimateGainSearch& search, double min_swing_deg) {
  s.law = ControlLaw::proportional;
  s.gains.proportional_gain = gain;
  s.t_end_s = search.record_s;
  const ClosedLoopResult r = simulate_closed_loop(p, variant, s);
  const std::vector<double>& measured = r.measured_deg;
  std::vector<double> error(measured.size());
  for (std::size_t i = 0; i < error.size(); ++i) error[i] = s.reference_deg - measured[i];
  const controllers::OscillationOptions options;
  const controllers::OscillationAnalysis a = controllers::analyze_oscillation(error, s.period_s, options);
  // The same tail analyze_oscillation looks at, split in two halves.
  const std::size_t n = measured.size();
  const auto tail = static_cast<std::size_t>(std::ceil(options.window_fraction * static_cast<double>(n)));
  const std::size_t start = n - tail, middle = start + tail / 2;
  const double early = swing(measured, start, middle), late = swing(measured, middle, n);
  const bool oscillating = r.trajectory.driver.completed && a.period_s > 0.0 && late >= min_swing_deg &&
                           late >= search.sustained_ratio * early;
  return {gain, oscillating, a.period_s, late / 2.0, early, late};
}

}  // namespace

double minimum_sustained_swing_deg(const ClosedLoopSettings& base, const UltimateGainSearch& search) {
  const double sensor = search.min_swing_quanta * base.sensor.resolution_deg +
                        search.noise_swing_sigmas * base.sensor.noise_std_deg;
  return std::max(sensor, search.min_swing_of_step * std::abs(base.reference_deg));
}

UltimateGainResult find_ultimate_gain(const models::PlantParameters& p,
                                      models::KineticsVariant variant,
                                      const ClosedLoopSettings& base,
                                      const UltimateGainSearch& search) {
  UltimateGainResult result;
  result.min_swing_deg = minimum_sustained_swing_deg(base, search);
  double low = 0.0;
  GainTrial high{};
  for (double k = search.initial_gain; k <= search.max_gain; k *= 2.0) {
    const GainTrial t = trial(p, variant, base, k, search, result.min_swing_deg);
    result.trials.push_back(t);
    if (t.oscillating) {
      high = t;
      break;
    }
    low = k;
  }
  if (!high.oscillating) {
    std::ostringstream why;
    why << "none of the " << result.trials.size() << " proportional gains tried from " << search.initial_gain
        << " to " << (result.trials.empty() ? 0.0 : result.trials.back().gain)
        << " degC/deg (doubling, up to max_gain " << search.max_gain << ") made the loop oscillate beyond " << result.min_swing_deg
        << " deg peak to peak without decaying (trials of " << search.record_s
        << " s): the ultimate-gain rule has nothing to work from on this plant; use pid_tdc or tdc";
    result.message = why.str();
    return result;
  }
  for (int i = 0; i < search.bisection_steps && low > 0.0; ++i) {
    const double mid = std::sqrt(low * high.gain);
    const GainTrial t = trial(p, variant, base, mid, search, result.min_swing_deg);
    result.trials.push_back(t);
    if (t.oscillating) high = t;
    else low = mid;
  }
  result.found = true;
  result.ultimate_gain = high.gain;
  result.ultimate_period_s = high.period_s;
  result.pid = controllers::ziegler_nichols_pid(high.gain, high.period_s);
  return result;
}

}  // namespace smasim::simulation
