/// Validation and derived quantities of the plant parameters (MODEL.md §1, §5).
///
/// Keys in violations use the parameter file's spelling (simulation/parameter_file.h)
/// so that a file parser can report them verbatim; the spelling is repeated
/// here, not imported, because models/ must not depend on io/.

#include "models/parameters.h"

#include "models/number_format.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string_view>

namespace smasim::models {
namespace {

/// The closed interval [low, high] (or (low, high] with low_open) of
/// values that describe a real material or rig, and why.
struct PhysicalRange {
  double low;
  double high;
  bool low_open;
  std::string_view why;
};

/// Above every transformation temperature of a known SMA (NiTiHf, NiTiZr,
/// TiPd stay below 600 °C) and below the melting point of NiTi (1310 °C).
constexpr double kHottestC = 1000.0;
constexpr PhysicalRange kTemperature{kAbsoluteZeroC, kHottestC, true,
                                     "above absolute zero, at most 1000 °C"};
constexpr PhysicalRange kStressInfluence{0.0, 1000.0, true, "SMAs have 2 to 30 MPa/°C"};

/// One parameter as validation sees it: file key, unit for messages, value,
/// physically meaningful range.
struct Entry {
  std::string_view key;
  std::string_view unit;  ///< empty for dimensionless values
  double value;
  PhysicalRange range;
};

/// Collects violations; every check is skipped for a value that is not
/// finite, because "must be positive, got nan" would only repeat the
/// finiteness violation already recorded for it.
class Checker {
 public:
  /// Records every non-finite value once.
  void finite(const Entry& e) {
    if (!std::isfinite(e.value)) {
      add(e, "must be a finite number, got " + format_number(e.value));
    }
  }

  void greater_than_zero(const Entry& e) {
    if (std::isfinite(e.value) && !(e.value > 0.0)) {
      add(e, "must be greater than 0" + with_unit(e) + ", got " + format_number(e.value));
    }
  }

  void at_least_zero(const Entry& e) {
    if (std::isfinite(e.value) && !(e.value >= 0.0)) {
      add(e, "must be at least 0" + with_unit(e) + ", got " + format_number(e.value));
    }
  }

  /// `e` must exceed `other`; reported on `e`, naming `other` and its value.
  void greater_than(const Entry& e, const Entry& other) {
    if (std::isfinite(e.value) && std::isfinite(other.value) && !(e.value > other.value)) {
      add(e, "must be greater than " + std::string(other.key) + " (" + format_number(other.value) +
                 with_unit(other) + "), got " + format_number(e.value));
    }
  }

  /// The physically meaningful range of a value that passed its sign
  /// checks (a value already reported is not reported again).
  void within(const Entry& e) {
    const PhysicalRange& range = e.range;
    if (!std::isfinite(e.value) || reported(e)) return;
    const bool above_low = range.low_open ? e.value > range.low : e.value >= range.low;
    if (above_low && e.value <= range.high) return;
    add(e, "must be in " + std::string(range.low_open ? "(" : "[") + format_number(range.low) + ", " +
               format_number(range.high) + "]" + with_unit(e) + " (" + std::string(range.why) +
               "), got " + format_number(e.value));
  }

  std::vector<ParameterViolation> take() { return std::move(violations_); }

 private:
  static std::string with_unit(const Entry& e) {
    return e.unit.empty() ? std::string() : " " + std::string(e.unit);
  }

  bool reported(const Entry& e) const {
    return std::any_of(violations_.begin(), violations_.end(),
                       [&](const ParameterViolation& v) { return v.key == e.key; });
  }

  void add(const Entry& e, std::string message) {
    violations_.push_back({std::string(e.key), std::move(message)});
  }

  std::vector<ParameterViolation> violations_;
};

}  // namespace

std::vector<ParameterViolation> validate(const PlantParameters& p) {
  const MaterialParameters& m = p.material;
  const WireParameters& w = p.wire;
  const RigParameters& r = p.rig;

  const Entry E{"material.E", "MPa", m.youngs_modulus_mpa,
                  {100.0, 1e6, false, "polymers to diamond; NiTi martensite: 20e3 to 40e3 MPa"}};
  const Entry eps_L{"material.eps_L", "", m.max_recoverable_strain,
                  {0.0, 0.2, true, "SMAs recover at most about 10 % strain"}};
  const Entry Theta{"material.Theta", "MPa/°C", m.thermal_coefficient_mpa_per_c,
                  {0.0, 100.0, false, "NiTi has about 0.55 MPa/°C"}};
  const Entry M_f{"material.M_f", "°C", m.martensite_finish_c, kTemperature};
  const Entry M_s{"material.M_s", "°C", m.martensite_start_c, kTemperature};
  const Entry A_s{"material.A_s", "°C", m.austenite_start_c, kTemperature};
  const Entry A_f{"material.A_f", "°C", m.austenite_finish_c, kTemperature};
  const Entry C_M{"material.C_M", "MPa/°C", m.stress_influence_m_mpa_per_c, kStressInfluence};
  const Entry C_A{"material.C_A", "MPa/°C", m.stress_influence_a_mpa_per_c, kStressInfluence};

  const BrinsonParameters& b = m.brinson;
  const Entry E_A{"brinson.E_A", "MPa", b.austenite_modulus_mpa,
                  {100.0, 1e6, false, "polymers to diamond; NiTi austenite: 40e3 to 90e3 MPa"}};
  const Entry E_M{"brinson.E_M", "MPa", b.martensite_modulus_mpa,
                  {100.0, 1e6, false, "polymers to diamond; NiTi martensite: 20e3 to 40e3 MPa"}};
  const Entry sigma_s_cr{"brinson.sigma_s_cr", "MPa", b.critical_stress_start_mpa,
                  {0.0, 2000.0, false, "above the tensile strength of any SMA wire"}};
  const Entry sigma_f_cr{"brinson.sigma_f_cr", "MPa", b.critical_stress_finish_mpa,
                  {0.0, 2000.0, false, "above the tensile strength of any SMA wire"}};

  const Entry diameter{"wire.diameter", "m", w.diameter,
                  {1e-6, 0.1, false, "from a 1 µm film to a 10 cm bar"}};
  const Entry length{"wire.length", "m", w.length, {1e-4, 1e3, false, "from 0.1 mm to 1 km"}};
  const Entry density{"wire.density", "kg/m³", w.density,
                  {100.0, 3e4, false, "solids lie inside; NiTi has 6450 kg/m³"}};
  const Entry c_p{"wire.c_p", "J/(kg K)", w.specific_heat,
                  {10.0, 1e4, false, "solids lie inside; NiTi has about 840 J/(kg K)"}};
  const Entry r_e{"wire.r_e", "Ω/m", w.resistance_per_length,
                  {1e-6, 1e7, false, "a 150 µm NiTi wire has 55 Ω/m"}};
  const Entry h{"wire.h", "W/(m² K)", w.heat_transfer_coefficient,
                  {1e-3, 1e6, false, "near vacuum to boiling water; still air: 10 to 100"}};
  const Entry H{"wire.H", "J/kg", w.latent_heat, {0.0, 1e6, false, "NiTi has about 24e3 J/kg"}};

  const Entry R{"rig.R", "m", r.pulley_radius, {1e-5, 10.0, false, "from 10 µm to 10 m"}};
  const Entry K{"rig.K", "N/m", r.spring_stiffness,
                  {0.0, 1e9, false, "from no spring to a rigid mount"}};
  const Entry sigma_0{"rig.sigma_0", "MPa", r.preload_stress_mpa,
                  {0.0, 2000.0, true, "above the tensile strength of any SMA wire"}};
  const Entry J{"rig.J", "kg m²", r.inertia,
                  {1e-15, 1e4, false, "from a micro-actuator to a heavy rotor"}};
  const Entry rho{"rig.rho", "N m s/rad", r.damping,
                  {0.0, 1e6, false, "from none to far beyond any viscous damper"}};
  const Entry T_amb{"rig.T_amb", "°C", r.ambient_temperature_c, kTemperature};
  const Entry V_max{"rig.V_max", "V", r.max_voltage, {0.0, 1e4, true, "a supply of up to 10 kV"}};

  const LoadParameters& l = p.load;
  const Entry mass{"load.mass", "kg", l.mass, {1e-9, 1e4, false, "from 1 µg to 10 t"}};
  const Entry stiffness{"load.stiffness", "N/m", l.stiffness,
                        {0.0, 1e9, false, "from no spring to a rigid mount"}};
  const Entry preload{"load.preload", "N", l.preload, {0.0, 1e6, true, "up to 1 MN"}};
  const Entry damping{"load.damping", "N s/m", l.damping,
                      {0.0, 1e6, false, "from none to far beyond any viscous damper"}};

  Checker check;
  for (const Entry& e : {E, eps_L, Theta, M_f, M_s, A_s, A_f, C_M, C_A, E_A, E_M, sigma_s_cr,
                         sigma_f_cr, diameter, length, density, c_p, r_e, h, H, R, K, sigma_0, J,
                         rho, T_amb, V_max, mass, stiffness, preload, damping}) {
    check.finite(e);
  }

  check.greater_than_zero(E);
  check.greater_than_zero(eps_L);
  // Liang–Rogers have Θ > 0; Θ = 0 (no thermoelastic coupling) is still a
  // well-posed model, so only a negative value is rejected.
  check.at_least_zero(Theta);
  // C_M, C_A > 0 is implied by C > Θ ≥ 0 below, but reporting it on its own
  // says what is wrong when Θ itself is also bad.
  check.greater_than_zero(C_M);
  check.greater_than_zero(C_A);
  // The cosine branches of §1.4 divide by A_f − A_s and M_s − M_f.
  check.greater_than(M_s, M_f);
  check.greater_than(A_f, A_s);
  // §1.5: the denominators of τ' in §1.6 contain C − Θ; with C ≤ Θ the
  // direction indicators s_A, s_M no longer have the sign of τ_A', τ_M'.
  check.greater_than(C_A, Theta);
  check.greater_than(C_M, Theta);
  // M_s ≤ A_f is not required: the bands may overlap at high stress (§6).

  // Brinson: E(ξ) = E_A + ξ(E_M − E_A) must stay positive (both moduli
  // are), and the detwinning cosine divides by σ_f^cr − σ_s^cr.
  check.greater_than_zero(E_A);
  check.greater_than_zero(E_M);
  check.at_least_zero(sigma_s_cr);
  check.greater_than(sigma_f_cr, sigma_s_cr);

  for (const Entry& e : {diameter, length, density, c_p, r_e, h}) {
    check.greater_than_zero(e);
  }
  check.at_least_zero(H);  // H = 0 is the paper's linear thermal model

  check.greater_than_zero(R);
  check.at_least_zero(K);  // no bias spring is a legitimate (if odd) rig
  check.greater_than_zero(sigma_0);
  check.greater_than_zero(J);
  check.at_least_zero(rho);
  check.greater_than_zero(V_max);
  check.greater_than_zero(mass);
  check.at_least_zero(stiffness);
  check.greater_than_zero(preload);
  check.at_least_zero(damping);

  // Physically meaningful ranges (documented beside the defaults in
  // data/params/default.toml): outside them the model describes no
  // material, and the solvers meet overflow (E = 1e300) or underflow
  // (d = 1e-300) instead of physics.
  for (const Entry& e : {E, eps_L, Theta, M_f, M_s, A_s, A_f, C_M, C_A, E_A, E_M, sigma_s_cr,
                         sigma_f_cr, diameter, length, density, c_p, r_e, h, H, R, K, sigma_0, J,
                         rho, T_amb, V_max, mass, stiffness, preload, damping}) {
    check.within(e);
  }
  std::vector<ParameterViolation> violations = check.take();
  // A linear load sets σ_0 through its force: it must lie in rig.sigma_0's
  // range, on the key that sets it.
  if (violations.empty() && l.kind != LoadKind::rotary) {
    const double sigma = preload_stress_mpa(p);
    if (!(sigma > 0.0 && sigma <= 2000.0)) {
      const bool linear = l.kind == LoadKind::linear;
      violations.push_back(
          {linear ? "load.preload" : "load.mass",
           std::string(linear ? "gives a wire preload stress F_0/A_w" : "gives a wire stress m g_n/A_w") +
               " of " + format_number(sigma) +
               " MPa with this wire; it must be in (0, 2000] MPa (above the tensile strength of any SMA "
               "wire), got " + format_number(linear ? l.preload : l.mass) + (linear ? " N" : " kg")});
    }
  }
  // The wire reaches T_amb + V_max²/(R_e h A_s) at full voltage (§1.3): a rig
  // that would melt it has no SMA left to model. Checked only on values
  // that are themselves valid, where derive() is finite.
  if (violations.empty()) {
    const DerivedQuantities d = derive(p);
    if (d.max_temperature_c > kNiTiMeltingTemperatureC) {
      const double highest_voltage =
          std::sqrt((kNiTiMeltingTemperatureC - r.ambient_temperature_c) * d.electrical_resistance * d.conductance);
      violations.push_back(
          {"rig.V_max",
           "heats the wire to " + format_number(d.max_temperature_c) +
               " °C at full voltage (T_amb + V_max²/(R_e h A_s)), above the melting point of NiTi (" +
               format_number(kNiTiMeltingTemperatureC) + " °C): with this wire and wire.h at most " +
               format_number(highest_voltage) + " V, got " + format_number(r.max_voltage)});
    }
  }
  return violations;
}

const char* to_string(LoadKind kind) {
  switch (kind) {
    case LoadKind::rotary: return "rotary";
    case LoadKind::linear: return "linear";
    case LoadKind::dead_weight: return "dead_weight";
  }
  return "?";
}

double preload_stress_mpa(const PlantParameters& p) {
  constexpr double kPascalPerMegapascal = 1e6;
  const double wire_area = std::numbers::pi * p.wire.diameter * p.wire.diameter / 4.0;
  switch (p.load.kind) {
    case LoadKind::rotary: return p.rig.preload_stress_mpa;
    case LoadKind::linear: return p.load.preload / (wire_area * kPascalPerMegapascal);
    case LoadKind::dead_weight:
      return p.load.mass * kStandardGravity / (wire_area * kPascalPerMegapascal);
  }
  return p.rig.preload_stress_mpa;
}

DerivedQuantities derive(const PlantParameters& p) {
  const WireParameters& w = p.wire;
  DerivedQuantities d{};
  d.wire_area = std::numbers::pi * w.diameter * w.diameter / 4.0;
  d.wire_mass = w.density * d.wire_area * w.length;
  d.heat_capacity = d.wire_mass * w.specific_heat;
  d.surface_area = std::numbers::pi * w.diameter * w.length;
  d.conductance = w.heat_transfer_coefficient * d.surface_area;
  d.electrical_resistance = w.resistance_per_length * w.length;
  d.omega_mpa = -p.material.max_recoverable_strain * p.material.youngs_modulus_mpa;
  d.thermal_time_constant = d.heat_capacity / d.conductance;
  // Steady state of §1.3 with V = V_max and no transformation: V²/R_e = h A_s (T − T_amb).
  d.max_temperature_c = p.rig.ambient_temperature_c +
                        p.rig.max_voltage * p.rig.max_voltage /
                            (d.electrical_resistance * d.conductance);
  return d;
}

}  // namespace smasim::models
