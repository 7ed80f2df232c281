#pragma once
/// Step-response metrics of MODEL.md §4 (paper Table 1), from sampled
/// signals: times t_k [s], error e_k = r − x_k [deg] (measured or true
/// angle) and the main controller's command u_k [°C], all of one length.
/// The window is the last W seconds: the samples with t_k ≥ t_end − W.
///
/// Discrete choices:
/// - T_settle: the first sample time t_j such that |e_i| ≤ 0.02·|r| for
///   every i ≥ j (so "to one sample" of the continuous definition). If the
///   last sample is outside the band there is none: `settled` = false and
///   t_settle_s = +∞ (Table 1's "> t_end").
/// - ė_k = (e_k − e_{k−1}) / (t_k − t_{k−1}), the backward difference, for
///   every window sample k ≥ 1 (e_{k−1} may lie just before the window: the
///   rate at t_k belongs to t_k).
/// - Chattering: the differences d_k = u_k − u_{k−1} for window samples
///   k ≥ 1; exact zeros (u held, e.g. at a clamp) are skipped, and a
///   reversal is a sign change between successive non-zero d_k. A held
///   stretch between a rise and a fall therefore counts once.

#include <cstddef>
#include <span>

namespace smasim::simulation {

struct StepMetrics {
  double t_settle_s = 0.0;        ///< T_settle [s]; +∞ when not settled
  bool settled = false;           ///< |e| ≤ 2 % of r from some sample to the end
  double mean_error_deg = 0.0;    ///< mean e over the window [deg]
  double delta_error_deg = 0.0;   ///< max e − min e over the window [deg]
  double delta_error_dot_deg_per_s = 0.0;  ///< max ė − min ė over the window [deg/s]
  std::size_t chattering = 0;     ///< sign reversals of u_k − u_{k−1} in the window
  std::size_t window_samples = 0; ///< samples in the window
};

/// The metrics above for a step of `reference_deg` (r ≠ 0). Throws
/// std::invalid_argument when the spans are empty or of different lengths,
/// t is not strictly increasing, r = 0 or window_s ≤ 0.
StepMetrics step_metrics(std::span<const double> t, std::span<const double> error_deg,
                         std::span<const double> u, double reference_deg, double window_s = 20.0);

}  // namespace smasim::simulation
