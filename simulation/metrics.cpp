#include "simulation/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace smasim::simulation {

StepMetrics step_metrics(std::span<const double> t, std::span<const double> error_deg,
                         std::span<const double> u, double reference_deg, double window_s) {
  const std::size_t n = t.size();
  if (n == 0) throw std::invalid_argument("step metrics need at least one sample");
  if (error_deg.size() != n || u.size() != n)
    throw std::invalid_argument("step metrics: t, error and u have lengths " + std::to_string(n) +
                                ", " + std::to_string(error_deg.size()) + ", " +
                                std::to_string(u.size()));
  for (std::size_t k = 1; k < n; ++k)
    if (!(t[k] > t[k - 1]))
      throw std::invalid_argument("step metrics: t must increase strictly (sample " +
                                  std::to_string(k) + ")");
  if (!(reference_deg != 0) || !std::isfinite(reference_deg))
    throw std::invalid_argument("step metrics need a finite, non-zero reference");
  if (!(window_s > 0)) throw std::invalid_argument("step metrics need a positive window");

  StepMetrics m;
  const double band = 0.02 * std::abs(reference_deg);
  // Walk back from the end to the last sample outside the band.
  std::size_t first_inside = n;
  while (first_inside > 0 && std::abs(error_deg[first_inside - 1]) <= band) --first_inside;
  m.settled = first_inside < n;
  m.t_settle_s = m.settled ? t[first_inside] : std::numeric_limits<double>::infinity();

  const double window_start = t[n - 1] - window_s;
  const auto begin = static_cast<std::size_t>(
      std::lower_bound(t.begin(), t.end(), window_start) - t.begin());
  m.window_samples = n - begin;

  double sum = 0.0;
  double e_min = error_deg[begin], e_max = error_deg[begin];
  double rate_min = std::numeric_limits<double>::infinity();
  double rate_max = -std::numeric_limits<double>::infinity();
  double previous_difference = 0.0;  // the last non-zero u_k − u_{k−1}
  for (std::size_t k = begin; k < n; ++k) {
    sum += error_deg[k];
    e_min = std::min(e_min, error_deg[k]);
    e_max = std::max(e_max, error_deg[k]);
    if (k == 0) continue;
    const double rate = (error_deg[k] - error_deg[k - 1]) / (t[k] - t[k - 1]);
    rate_min = std::min(rate_min, rate);
    rate_max = std::max(rate_max, rate);
    const double difference = u[k] - u[k - 1];
    if (difference == 0.0) continue;
    if (previous_difference != 0.0 && (difference > 0) != (previous_difference > 0))
      ++m.chattering;
    previous_difference = difference;
  }
  m.mean_error_deg = sum / static_cast<double>(m.window_samples);
  m.delta_error_deg = e_max - e_min;
  m.delta_error_dot_deg_per_s = rate_max >= rate_min ? rate_max - rate_min : 0.0;
  return m;
}

}  // namespace smasim::simulation
