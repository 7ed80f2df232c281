#pragma once
/// Piecewise-linear or piecewise-constant input histories (MODEL.md §2):
/// voltage V(t), current I(t), PWM duty cycle d(t), prescribed temperature
/// T_p(t), prescribed stress σ_p(t).
/// Breakpoints are where the slope (or, piecewise-constant, the value)
/// jumps; the hybrid driver stops at each one.

#include <cstddef>
#include <string>
#include <vector>

namespace smasim::models {

enum class Interpolation { linear, constant };

/// The least gap t_k − t_{k−1} between two breakpoints [s], given
/// t = t_{k−1}: 1e-9 max(1 s, |t|). A closer pair is an input step faster than any
/// integrator resolves (a segment of a few ulp, that no integrator can step
/// across), so the input between them would be skipped: such a profile is
/// ill-posed and refused.
double minimum_breakpoint_spacing(double t);

/// The part of a profile that holds on one segment [t_start, next
/// breakpoint): value(t) = value_at_start + slope·(t − t_start). Solvers
/// evaluate it even a hair past the segment's end, so the input inside a
/// segment is smooth by construction.
struct InputPiece {
  double t_start = 0.0;
  double value_at_start = 0.0;
  double slope = 0.0;
  double value(double t) const { return value_at_start + slope * (t - t_start); }
};

class InputProfile {
 public:
  /// A constant input.
  static InputProfile constant(double value);
  /// Points (t_k, v_k) with strictly increasing t_k, each at least
  /// minimum_breakpoint_spacing(t_{k−1}) after the one before (at least one
  /// point). Before t_0 and after t_last the value is held. Throws
  /// std::invalid_argument naming the offending index otherwise.
  InputProfile(std::vector<double> times, std::vector<double> values, Interpolation kind);

  /// The piece that starts at t (right-continuous: at a breakpoint, the
  /// segment that follows it).
  InputPiece piece_at(double t) const;
  double value(double t) const { return piece_at(t).value(t); }
  /// The first breakpoint strictly after t; +∞ if none.
  double next_breakpoint(double t) const;

  const std::vector<double>& times() const { return times_; }
  const std::vector<double>& values() const { return values_; }
  Interpolation interpolation() const { return kind_; }

 private:
  std::vector<double> times_;
  std::vector<double> values_;
  Interpolation kind_;
};

/// What the electrical profile of a wire-heating run prescribes, and the
/// Joule power it gives in a wire of resistance R_e (models/README.md
/// "Inputs"). The thermal model (MODEL.md §1.3) sees only the power.
enum class ElectricalQuantity {
  voltage,     ///< V [V]: P = V²/R_e
  current,     ///< I [A]: P = I² R_e
  duty_cycle,  ///< d [-] of a supply V_s switched fast: mean power P = d V_s²/R_e
};

struct ElectricalInput {
  ElectricalQuantity quantity = ElectricalQuantity::voltage;
  double supply_voltage = 0.0;  ///< V_s [V]; duty_cycle only

  /// The Joule power [W] at input value u (V, A or d) in resistance R_e [Ω].
  double power(double u, double resistance) const {
    switch (quantity) {
      case ElectricalQuantity::current: return u * u * resistance;
      case ElectricalQuantity::duty_cycle: return u * supply_voltage * supply_voltage / resistance;
      case ElectricalQuantity::voltage: break;
    }
    return u * u / resistance;
  }
  /// The voltage across the wire [V]: V, I R_e, or the RMS sqrt(d) V_s.
  double voltage(double u, double resistance) const;
};

/// A PWM duty-cycle profile switched at `frequency_hz`, as the
/// piecewise-constant voltage across the wire: V_s from each period's start
/// k/f for d_k/f, then 0, with d_k = duty(k/f) clamped to [0, 1] (the duty
/// is latched at the start of each period, as a PWM timer's compare
/// register is). A breakpoint at every switching edge up to t_end; a pulse
/// or a gap shorter than minimum_breakpoint_spacing is dropped (merged with
/// its neighbour). Precondition: frequency_hz > 0, t_end ≥ 0, supply ≥ 0.
InputProfile switched_pwm(const InputProfile& duty, double supply_voltage, double frequency_hz,
                          double t_end);

}  // namespace smasim::models
