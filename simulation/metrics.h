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
#include <deque>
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

/// The same metrics computed as the samples arrive, in memory bounded by
/// the window (the samples of the last W seconds and the one before them),
/// not by the run's length: step_metrics() is this fed with every sample,
/// so both give the same numbers bit for bit. A long run (10⁶ s at 20 Hz)
/// keeps W/L + 1 samples.
class StepMetricsAccumulator {
 public:
  /// Throws std::invalid_argument for r = 0 or not finite, or window_s ≤ 0.
  explicit StepMetricsAccumulator(double reference_deg, double window_s = 20.0);
  /// The next sample (t_k, e_k, u_k). A t that does not increase strictly
  /// is remembered and reported by result() (add never throws, so that a
  /// sample hook may call it mid-run).
  void add(double t, double error_deg, double u);
  std::size_t samples() const { return count_; }
  /// The metrics of the samples so far. Throws std::invalid_argument when
  /// there is none or t did not increase strictly.
  StepMetrics result() const;

 private:
  struct Sample {
    double t, error_deg, u;
  };
  double reference_deg_, window_s_, band_;
  std::size_t count_ = 0;
  std::size_t first_non_increasing_ = 0;  ///< index of the first bad t; 0: none
  bool inside_ = false;                   ///< the last sample is inside the band
  double t_entered_ = 0.0;                ///< t of the first sample of the last run inside
  std::deque<Sample> recent_;             ///< the window and the sample before it
  bool front_is_first_ = true;            ///< recent_.front() is sample 0
};

/// The metrics above for a step of `reference_deg` (r ≠ 0). Throws
/// std::invalid_argument when the spans are empty or of different lengths,
/// t is not strictly increasing, r = 0 or window_s ≤ 0.
StepMetrics step_metrics(std::span<const double> t, std::span<const double> error_deg,
                         std::span<const double> u, double reference_deg, double window_s = 20.0);

}  // namespace smasim::simulation
