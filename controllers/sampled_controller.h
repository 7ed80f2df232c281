#pragma once
/// The common frame of the main (angle) controllers of MODEL.md §3: a
/// sampled law run every L seconds on the measured angle, whose output u is
/// a temperature increment [°C] (T_cmd = T_i + u, MODEL.md §2 "Closed loop").
///
/// Every law sees the same sample estimates (MODEL.md §3), in degrees (the
/// arithmetic is unit-free: on a linear load the loop feeds the slider's
/// displacement in metres, and the gains are per metre, simulation/closed_loop.h):
///
///     e_k        = x_d − x_k
///     ẋ_k        = (x_k − x_{k−1}) / L
///     ẍ(t − L)   = (x_k − 2x_{k−1} + x_{k−2}) / L²
///     ė_k        = −ẋ_k            (step reference: ẋ_d = ẍ_d = 0)
///
/// with the initial state x_{−1} = x_{−2} = x_0 (the first measurement) and
/// u_{−1} = 0. Each step, in order:
///
///     u_unclamped = law(sample_k, state)       (the derived class)
///     u_k         = clamp(u_unclamped, u_min, u_max)
///     state      ← (x_k, x_{k−1}, u_k, e_k)     (u_k is the u(t − L) of step k+1)
///
/// so the *clamped* value is the u(t − L) that the TDC-type laws build on
/// (MODEL.md §2). The controllers know nothing of the plant
/// (ARCHITECTURE.md): they see a measurement and a reference and emit u.

#include <cstdint>
#include <limits>
#include <string_view>

namespace smasim::controllers {

/// Sampling period and output clamp shared by every main controller.
struct SamplingOptions {
  double period_s = 0.05;  ///< L [s] (20 Hz, paper §4.2)
  /// u_min, u_max [°C]: the clamp on the output. The defaults leave it
  /// inactive; the closed-loop simulation sets [0, T_max − T_i].
  double u_min = -std::numeric_limits<double>::infinity();
  double u_max = std::numeric_limits<double>::infinity();
};

/// What a law sees at sample k (all in degrees and seconds).
struct Sample {
  double measured_deg;         ///< x_k
  double reference_deg;        ///< x_d
  double error_deg;            ///< e_k = x_d − x_k
  double rate_deg_per_s;       ///< ẋ_k, backward difference
  double error_rate_deg_per_s; ///< ė_k = −ẋ_k (ẋ_d = 0)
  double delayed_acceleration_deg_per_s2;  ///< ẍ(t − L), second backward difference
};

/// Everything a controller remembers between samples. One struct for all
/// laws (each uses what it needs), so that the state of a run is one value
/// that can be inspected, copied and reset.
struct ControllerState {
  bool started = false;          ///< false until the first sample sets x_{−1} = x_{−2} = x_0
  std::int64_t samples = 0;      ///< samples taken so far
  double first_measured_deg = 0; ///< x_0
  double previous_measured_deg = 0;         ///< x_{k−1}
  double second_previous_measured_deg = 0;  ///< x_{k−2}
  double previous_error_deg = 0;  ///< e_{k−1} (e_{−1} = e_0)
  double previous_command = 0;    ///< u_{k−1} [°C], clamped; u_{−1} = 0
  double integral_deg_s = 0;      ///< PID only: Σ e_j L [deg·s]
  double sliding_variable = 0;    ///< SMCTE and relay only: the last s_k [deg/s], a diagnostic
  bool clamped = false;           ///< the last output was clamped
};

/// The paper's sgn (Eq. 5): +1, 0 at exactly 0, −1.
constexpr double sgn(double a) { return a > 0 ? 1.0 : (a < 0 ? -1.0 : 0.0); }

/// The paper's sat (Eq. 9): a inside [−1, 1], sgn(a) outside.
constexpr double sat(double a) { return a > 1 ? 1.0 : (a < -1 ? -1.0 : a); }

/// A main controller: one level of interface over the laws of MODEL.md §3.
/// `update` is the only way to advance it; call it exactly once per period.
class SampledController {
 public:
  virtual ~SampledController() = default;

  /// One sample: the measured angle x_k [deg] and the reference x_d [deg]
  /// in, the clamped command u_k [°C] out, held by the caller for the next
  /// period. Precondition: both finite.
  double update(double measured_deg, double reference_deg);

  /// Back to the initial state (x_{−1} = x_{−2} = x_0 at the next sample, u_{−1} = 0).
  void reset() { state_ = ControllerState{}; }

  /// The law's name as MODEL.md §3 spells it (`tdc`, `smcte_bl`, …).
  virtual std::string_view name() const = 0;

  double period_s() const { return sampling_.period_s; }  ///< L [s]
  const SamplingOptions& sampling() const { return sampling_; }
  const ControllerState& state() const { return state_; }

 protected:
  /// Throws std::invalid_argument unless L > 0 and u_min ≤ u_max (both not NaN).
  explicit SampledController(const SamplingOptions& sampling);

 private:
  /// The law proper: u_k before the clamp, from the sample and the state
  /// as it was after step k − 1 (a law may update the fields it owns,
  /// e.g. the PID's integral).
  virtual double law(const Sample& sample, ControllerState& state) const = 0;

  SamplingOptions sampling_;
  ControllerState state_;
};

}  // namespace smasim::controllers
