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

/// Everything the plant needs. Defaults are MODEL.md §5.
struct PlantParameters {
  MaterialParameters material;
  WireParameters wire;
  RigParameters rig;
};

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
