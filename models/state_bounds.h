#pragma once
/// The region of states the SMA models allow: a state outside it is not an
/// answer of the model but a run that diverged (an explicit method past its
/// stability limit, a stiff plant at too long a step). The hybrid driver
/// fails a run whose state leaves it (solver/hybrid_system.h,
/// DeclaresStateBounds). The bounds are far outside every state the model
/// reaches (the default actuator: θ within ±2 rad, σ 100 … 300 MPa, T below
/// 90 °C), so they never touch a legitimate run, and derived from the
/// validated parameters, so they hold for any plant.

#include <optional>
#include <span>
#include <string>

#include "models/input_profile.h"
#include "models/load.h"
#include "models/parameters.h"

namespace smasim::models {

struct StateBounds {
  double temperature_min_c = kAbsoluteZeroC;             ///< [°C]
  double temperature_max_c = kNiTiMeltingTemperatureC;   ///< [°C]
  /// |σ| ≤ this [MPa]: the constitutive law (paper Eq. 1) over the whole
  /// region, |σ_0| + E + |Ω| + |Θ| (T_max − T_min): a wire strained by
  /// 100 % (|ε| = 1), any ξ in [0, 1], any T above. No wire carries that
  /// (NiTi breaks near 1–2 GPa; this is E ≈ 26 GPa and more).
  double sigma_max_mpa = 0.0;
  /// |θ| ≤ this [rad]: L_w / R, where the pulley would have wound the whole
  /// wire length (|ε| = Rθ/L_w = 1); for a linear load (q = x [m]) L_w.
  /// Not used for a material point.
  double theta_max_rad = 0.0;
  /// |ω| ≤ this [rad/s] (linear loads: |x'| [m/s]): ½ J ω² at most the
  /// work the wire can do at the stress bound over a strain of 1
  /// (σ_max A_w L_w) plus the spring's energy at the θ bound, ½ K (R θ_max)²,
  /// plus a dead weight's m g_n L_w. Not used for a material point.
  double omega_max_rad_per_s = 0.0;
  /// ξ is a fraction in [0, 1]; a margin of 1 on each side leaves alone
  /// the integration error of any tolerance a scenario may set (ξ is
  /// algebraic in the DAE) and catches a state that has left the model.
  double xi_min = -1.0;
  double xi_max = 2.0;
};

/// The bounds of the actuator (MODEL.md §1) with plant `p` and its load.
StateBounds actuator_state_bounds(const PlantParameters& p);

/// The first bound the actuator state (q, q', T, σ, ξ) violates, in words
/// with the value and the bound (q, q' named as `load` names them); nullopt
/// inside.
std::optional<std::string> violated_actuator_bound(const StateBounds& b, const MechanicalLoad& load,
                                                   double theta, double omega, double temperature_c,
                                                   double sigma_mpa, double xi);

/// The material point (MODEL.md §2): T and σ are prescribed and every
/// integrator reproduces them exactly (linear between breakpoints, reset
/// at each), so their bounds are the ranges of the prescribed values
/// widened by 1 °C and 1 MPa; ξ as above.
struct MaterialPointBounds {
  double temperature_min_c, temperature_max_c;  ///< [°C]
  double sigma_min_mpa, sigma_max_mpa;          ///< [MPa]
  double xi_min = -1.0, xi_max = 2.0;
};
MaterialPointBounds material_point_bounds(const InputProfile& temperature_c,
                                          const InputProfile& sigma_mpa);
std::optional<std::string> violated_material_point_bound(const MaterialPointBounds& b,
                                                         double temperature_c, double sigma_mpa,
                                                         double xi);

}  // namespace smasim::models
