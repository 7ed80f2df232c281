#pragma once
/// The inner temperature loop of the closed loop (MODEL.md §2 "Closed
/// loop", paper §4.1 and Fig. 5): it turns the main controller's
/// temperature command into a wire voltage. Sampled at the control period L,
/// the voltage held constant over the period (zero-order hold).
///
/// Discrete form, at sample k with command T*_k and measured T_k:
///
///     e_k       = T*_k − T_k
///     P_unsat,k = G (T_k − T_amb) + K_p e_k + I_k        feed-forward of the losses + PI
///     P_sat,k   = clamp(P_unsat,k, 0, P_max),  P_max = V_max² / R_e
///     V_k       = sqrt(P_sat,k R_e)                      held on [t_k, t_k + L)
///     I_{k+1}   = I_k + L [ (K_p / T_i) e_k + (P_sat,k − P_unsat,k) / T_t ]
///
/// i.e. a forward-Euler integral updated after the clamp, with the
/// back-calculation term (P_sat − P_unsat)/T_t of Fig. 5(b); without
/// anti-windup the last term is dropped. I_0 = 0. While saturated the
/// back-calculation makes I_k + (its other terms) approach P_sat by the
/// factor (1 − L/T_t) per sample, which is why T_t > L/2 is required.
///
/// The feed-forward supplies the steady-state power G (T − T_amb), so at a
/// steady state T = T* the integrator holds (ideally) nothing and the PI
/// only acts on transients. The loop knows no plant equation: G, T_amb,
/// R_e and V_max are numbers handed to it (see default_inner_loop).

#include <limits>

namespace smasim::controllers {

/// The plant-side numbers (K_p, G, T_amb, R_e) default to NaN, which the
/// constructor rejects: they must come from the plant, usually through
/// default_inner_loop.
struct InnerLoopOptions {
  static constexpr double unset = std::numeric_limits<double>::quiet_NaN();
  double proportional_gain_w_per_k = unset;  ///< K_p [W/K], ≥ 0
  double integral_time_s = 1.0;              ///< T_i [s], > 0
  double tracking_time_s = 0.1;              ///< T_t [s], > L/2: back-calculation time constant
  double period_s = 0.05;                    ///< L [s], > 0
  double conductance_w_per_k = unset;        ///< G = h A_s [W/K], ≥ 0: loss feed-forward
  double ambient_c = unset;                  ///< T_amb [°C]
  double resistance_ohm = unset;             ///< R_e [Ω], > 0
  double max_voltage = 4.0;                  ///< V_max [V], > 0 (paper §4.1: 4 V)
  bool anti_windup = true;                   ///< back-calculation on (Fig. 5(b)) or off
};

/// The defaults of MODEL.md §2 for a plant with heat capacity m c_p [J/K]:
/// K_p = 0.5 m c_p / L (half the deadbeat gain of the integrator the
/// feed-forward leaves), T_i = 1 s, T_t = max(0.1 s, L) (MODEL.md's 0.1 s
/// at 20 Hz, and never so short that the back-calculation diverges),
/// anti-windup on. The
/// simulation calls it with the plant's numbers; the loop stays plant-blind.
InnerLoopOptions default_inner_loop(double heat_capacity_J_per_K, double conductance_W_per_K,
                                    double ambient_c, double resistance_ohm, double max_voltage,
                                    double period_s);

class InnerTemperatureLoop {
 public:
  /// Throws std::invalid_argument for a value outside the ranges above.
  explicit InnerTemperatureLoop(const InnerLoopOptions& options);

  /// One sample: the voltage [V] to hold for the next period, in
  /// [0, V_max], from the temperature command and measurement [°C]; updates
  /// the integrator. Precondition: both finite.
  double voltage(double temperature_command_c, double measured_temperature_c);

  /// Integrator and last outputs back to zero.
  void reset();

  const InnerLoopOptions& options() const { return options_; }
  double max_power_w() const { return max_power_w_; }        ///< P_max = V_max²/R_e [W]
  double integrator_w() const { return integrator_w_; }      ///< I_{k+1} after the last sample [W]
  double power_w() const { return power_w_; }                ///< P_sat of the last sample [W]
  double unsaturated_power_w() const { return unsaturated_w_; }  ///< P_unsat of the last sample [W]
  bool saturated() const { return power_w_ != unsaturated_w_; }  ///< the last sample was clamped

 private:
  InnerLoopOptions options_;
  double max_power_w_;
  double integrator_w_ = 0.0;
  double power_w_ = 0.0;
  double unsaturated_w_ = 0.0;
};

}  // namespace smasim::controllers
