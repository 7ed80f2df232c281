#include "simulation/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace smasim::simulation {

StepMetricsAccumulator::StepMetricsAccumulator(double reference_deg, double window_s)
    : reference_deg_(reference_deg), window_s_(window_s), band_(0.02 * std::abs(reference_deg)) {
  if (!(reference_deg != 0) || !std::isfinite(reference_deg))
    throw std::invalid_argument("step metrics need a finite, non-zero reference");
  if (!(window_s > 0)) throw std::invalid_argument("step metrics need a positive window");
}

void StepMetricsAccumulator::add(double t, double error_deg, double u) {
  if (count_ > 0 && !(t > recent_.back().t) && first_non_increasing_ == 0) first_non_increasing_ = count_;
  // T_settle: the first sample of the last unbroken run inside the band.
  if (std::abs(error_deg) <= band_) {
    if (!inside_) t_entered_ = t;
    inside_ = true;
  } else {
    inside_ = false;
  }
  recent_.push_back({t, error_deg, u});
  ++count_;
  // Keep the samples with t ≥ t_last − W and the one before the first of
  // them (its backward difference); the window only moves forward.
  const double window_start = t - window_s_;
  while (recent_.size() >= 2 && recent_[1].t < window_start) {
    recent_.pop_front();
    front_is_first_ = false;
  }
}

StepMetrics StepMetricsAccumulator::result() const {
  if (count_ == 0) throw std::invalid_argument("step metrics need at least one sample");
  if (first_non_increasing_ != 0)
    throw std::invalid_argument("step metrics: t must increase strictly (sample " +
                                std::to_string(first_non_increasing_) + ")");
  StepMetrics m;
  m.settled = inside_;
  m.t_settle_s = m.settled ? t_entered_ : std::numeric_limits<double>::infinity();

  const double window_start = recent_.back().t - window_s_;
  const std::size_t begin = recent_.front().t >= window_start ? 0 : 1;
  const std::size_t n = recent_.size();
  m.window_samples = n - begin;

  double sum = 0.0;
  double e_min = recent_[begin].error_deg, e_max = recent_[begin].error_deg;
  double rate_min = std::numeric_limits<double>::infinity();
  double rate_max = -std::numeric_limits<double>::infinity();
  double previous_difference = 0.0;  // the last non-zero u_k − u_{k−1}
  for (std::size_t k = begin; k < n; ++k) {
    const Sample& s = recent_[k];
    sum += s.error_deg;
    e_min = std::min(e_min, s.error_deg);
    e_max = std::max(e_max, s.error_deg);
    if (k == 0 && front_is_first_) continue;  // sample 0 has no backward difference
    const Sample& before = recent_[k - 1];
    const double rate = (s.error_deg - before.error_deg) / (s.t - before.t);
    rate_min = std::min(rate_min, rate);
    rate_max = std::max(rate_max, rate);
    const double difference = s.u - before.u;
    if (difference == 0.0) continue;
    if (previous_difference != 0.0 && (difference > 0) != (previous_difference > 0)) ++m.chattering;
    previous_difference = difference;
  }
  m.mean_error_deg = sum / static_cast<double>(m.window_samples);
  m.delta_error_deg = e_max - e_min;
  m.delta_error_dot_deg_per_s = rate_max >= rate_min ? rate_max - rate_min : 0.0;
  return m;
}

StepMetrics step_metrics(std::span<const double> t, std::span<const double> error_deg,
                         std::span<const double> u, double reference_deg, double window_s) {
  const std::size_t n = t.size();
  if (n == 0) throw std::invalid_argument("step metrics need at least one sample");
  if (error_deg.size() != n || u.size() != n)
    throw std::invalid_argument("step metrics: t, error and u have lengths " + std::to_string(n) +
                                ", " + std::to_string(error_deg.size()) + ", " +
                                std::to_string(u.size()));
  StepMetricsAccumulator accumulator(reference_deg, window_s);
  for (std::size_t k = 0; k < n; ++k) accumulator.add(t[k], error_deg[k], u[k]);
  return accumulator.result();
}

}  // namespace smasim::simulation
