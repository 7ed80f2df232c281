#pragma once
/// Physical parameters of the rotary bias-spring SMA actuator (MODEL.md §5)
/// and their validation (MODEL.md §1.2–1.5 constraints).
///
/// Units follow MODEL.md §0: stresses and material constants in MPa,
/// temperatures in °C, everything else SI. A `PlantParameters` value is only
/// meaningful after `validate()` returned no violation; every constructor of a
/// model takes it by const reference and assumes it valid.

#include <string>
#include <vector>

namespace smasim::models {

/// NiTi melts near 1310 °C: no model of its phases holds above [°C].
inline constexpr double kNiTiMeltingTemperatureC = 1310.0;
inline constexpr double kAbsoluteZeroC = -273.15;

/// The constants only Brinson's (1993) law uses beside the Liang–Rogers
/// ones (models/README.md "Brinson"; the parameter file's [brinson]
/// table). Defaults: Brinson (1993), Table 1.
struct BrinsonParameters {
  double austenite_modulus_mpa = 67e3;     ///< E_A [MPa]
  double martensite_modulus_mpa = 26.3e3;  ///< E_M [MPa]
  double critical_stress_start_mpa = 100.0;   ///< σ_s^cr, detwinning start below M_s [MPa]
  double critical_stress_finish_mpa = 170.0;  ///< σ_f^cr, detwinning finish below M_s [MPa]

  bool operator==(const BrinsonParameters&) const = default;
};

/// Liang–Rogers material constants (paper Eq. 1, MODEL.md §1.2, §1.4).
struct MaterialParameters {
  double youngs_modulus_mpa = 26.3e3;        ///< E, martensite modulus [MPa]
  double max_recoverable_strain = 0.067;     ///< ε_L [-]
  double thermal_coefficient_mpa_per_c = 0.55;  ///< Θ [MPa/°C]
  double martensite_finish_c = 9.0;          ///< M_f [°C]
  double martensite_start_c = 18.4;          ///< M_s [°C]
  double austenite_start_c = 34.5;           ///< A_s [°C]
  double austenite_finish_c = 49.0;          ///< A_f [°C]
  double stress_influence_m_mpa_per_c = 8.0;   ///< C_M [MPa/°C]
  double stress_influence_a_mpa_per_c = 13.8;  ///< C_A [MPa/°C]
  BrinsonParameters brinson;  ///< used by the `brinson` law only
};

/// The wire: geometry, electrical and thermal data (MODEL.md §1.3).
struct WireParameters {
  double diameter = 150e-6;             ///< d_w [m]
  double length = 0.30;                 ///< L_w [m]
  double density = 6450.0;              ///< ρ_w [kg/m³]
  double specific_heat = 837.0;         ///< c_p [J/(kg·K)]
  double resistance_per_length = 55.0;  ///< r_e [Ω/m]
  double heat_transfer_coefficient = 100.0;  ///< h [W/(m²·K)]
  double latent_heat = 0.0;             ///< H [J/kg]; 0 is the paper's linear model
};

/// The rig around the wire (MODEL.md §1.1, §2).
struct RigParameters {
  double pulley_radius = 0.010;        ///< R [m]
  double spring_stiffness = 50.0;      ///< K [N/m]
  double preload_stress_mpa = 150.0;   ///< σ_0 [MPa]
  double inertia = 5e-4;               ///< J [kg·m²]
  double damping = 5e-3;               ///< ρ [N·m·s/rad]
  double ambient_temperature_c = 20.0; ///< T_amb = T_0 [°C]
  double max_voltage = 4.0;            ///< V_max [V]
};

/// What the wire pulls (models/load.h, models/README.md "Loads").
enum class LoadKind {
  rotary,       ///< the pulley, bias spring and rotor of `RigParameters` (MODEL.md §1.1)
  linear,       ///< a slider of mass m on a rail against a preloaded bias spring
  dead_weight,  ///< a hanging mass: the constant force m g_n, with the mass's inertia
};

/// The parameters of a linear load (`linear`, `dead_weight`); unused by
/// `rotary`. Defaults: the linear PWM rig of ../shared/data/actuator-linear-pwm
/// (20 g slider, 61.5 N/m spring, 2.66 N s/m friction) with a 10 N preload.
struct LoadParameters {
  LoadKind kind = LoadKind::rotary;
  double mass = 0.020;         ///< m, slider or weight mass [kg]
  double stiffness = 61.5;     ///< k, bias spring stiffness [N/m] (linear only)
  double preload = 10.0;       ///< F_0, spring force at x = 0 [N] (linear only)
  double damping = 2.66;       ///< c, viscous friction [N s/m]
};

/// Everything the plant needs. Defaults are MODEL.md §5 (the rotary load).
struct PlantParameters {
  MaterialParameters material;
  WireParameters wire;
  RigParameters rig;
  LoadParameters load;
};

/// Standard gravity g_n [m/s²] (CGPM 1901): the weight of a dead-weight load.
inline constexpr double kStandardGravity = 9.80665;

/// "rotary", "linear", "dead_weight".
const char* to_string(LoadKind kind);
/// The σ_0 [MPa] the load holds the wire at when the run starts
/// (x = θ = 0): rig.sigma_0 for the rotary load, F_0/A_w (linear) or
/// m g_n/A_w (dead weight).
double preload_stress_mpa(const PlantParameters& p);

/// One violated constraint: the key in the parameter file's spelling
/// (e.g. "material.C_A") and what is allowed, in words.
struct ParameterViolation {
  std::string key;
  std::string message;
};

/// Every physical constraint of MODEL.md: positivity of geometry and
/// constants, A_s < A_f, M_f < M_s, C_A > Θ, C_M > Θ (needed for the
/// direction indicators of §1.5), finiteness of every value, a physically
/// meaningful range for every value, and a hottest reachable temperature
/// (steady state at V_max) below the melting point of NiTi.
/// Returns all violations (empty when valid).
std::vector<ParameterViolation> validate(const PlantParameters& p);

/// Quantities derived from the parameters (MODEL.md §1.3), precomputed once.
struct DerivedQuantities {
  double wire_area;          ///< A_w = π d_w²/4 [m²]
  double wire_mass;          ///< m = ρ_w A_w L_w [kg]
  double heat_capacity;      ///< m c_p [J/K]
  double surface_area;       ///< A_s = π d_w L_w [m²]
  double conductance;        ///< h A_s [W/K]
  double electrical_resistance;  ///< R_e = r_e L_w [Ω]
  double omega_mpa;          ///< Ω = −ε_L E [MPa]
  double thermal_time_constant;  ///< m c_p / (h A_s) [s]
  double max_temperature_c;  ///< steady T at V_max [°C]
};

/// Computes the derived quantities. Precondition: `validate(p)` is empty
/// (otherwise the results may be infinite or NaN; nothing is checked here).
DerivedQuantities derive(const PlantParameters& p);

}  // namespace smasim::models
