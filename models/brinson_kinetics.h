#pragma once
/// Brinson's (1993) one-dimensional constitutive model as a kinetics law
/// (`brinson`): the martensite fraction splits into a stress-induced
/// (detwinned) part ξ_S and a temperature-induced (twinned) part ξ_T,
/// ξ = ξ_S + ξ_T, with the cosine kinetics of its four transformation
/// cases and the constitutive law with a phase-dependent modulus
/// E(ξ) = E_A + ξ(E_M − E_A). The equations, sign conventions, the
/// inconsistencies of the 1993 formulation and how this continuous variant
/// resolves them are in models/README.md "Brinson".
///
/// Fractions (FractionValues): slot 0 the total ξ, slot 1 ξ_S. Modes:
/// `martensite_to_austenite` (case 4), `austenite_to_martensite` with
/// KineticsState::twinned false (detwinning, cases 1 and 2 in one branch
/// of the effective stress σ_eff = σ − C_M max(T − M_s, 0)) or true
/// (twinned martensite below M_s, case 3), `none`.

#include <span>

#include "models/event_indicators.h"
#include "models/kinetics.h"
#include "models/parameters.h"

namespace smasim::models {

/// The stress of Brinson's constitutive law and its partial derivatives
/// (models/README.md "Brinson", Eq. B1):
/// σ = E(ξ)(ε_e0 + Δε − ε_L(ξ_S − ξ_S0)) + Θ(T − T_0), where Δε = ε − ε_0 and
/// ε_e0 = σ_0/E(ξ_0) the elastic strain of the reference state.
struct BrinsonStress {
  double sigma;
  double d_strain;       ///< ∂σ/∂Δε = E(ξ) [MPa]
  double d_temperature;  ///< Θ [MPa/°C]
  double d_xi;           ///< (E_M − E_A)(σ − Θ(T − T_0))/E(ξ) [MPa]
  double d_xi_s;         ///< −ε_L E(ξ) [MPa]
};

/// The reference state of Eq. B1: (σ_0, T_0, ξ_0, ξ_S0) at Δε = 0.
struct BrinsonReference {
  double sigma_mpa;
  double temperature_c;
  double xi;
  double xi_s;
};

class BrinsonKinetics final : public Kinetics {
 public:
  explicit BrinsonKinetics(const MaterialParameters& material);

  KineticsVariant variant() const override { return KineticsVariant::brinson; }
  std::size_t fraction_count() const override { return 2; }

  /// g1, g2 (A band), g5 (s_A), g7 (T'_0), g8, g9 (detwinning band),
  /// g10, g11 (twinning band), g12 (s_D).
  std::span<const IndicatorId> indicator_set() const override;
  int indicator_direction(IndicatorId id) const override;

  /// σ_eff = σ − C_M max(T − M_s, 0): the stress the critical stresses
  /// σ_s^cr, σ_f^cr bound (Brinson's σ_cr(T) lines, moved to constants).
  double effective_stress(double temperature_c, double sigma_mpa) const;
  /// E(ξ) = E_A + ξ(E_M − E_A).
  double modulus(double xi) const;
  /// Eq. B1 at strain change Δε, temperature T and fractions (ξ, ξ_S).
  BrinsonStress stress(const BrinsonReference& ref, double strain_change, double temperature_c,
                       double xi, double xi_s) const;
  /// Eq. B1 solved for Δε at (σ, T, ξ, ξ_S).
  double strain_change(const BrinsonReference& ref, double sigma_mpa, double temperature_c,
                       double xi, double xi_s) const;

  /// The total ξ of the running branch (dxi_dtau is 0: use `fractions`).
  BranchValue branch(const KineticsState& s, double temperature_c,
                     double sigma_mpa) const override;
  FractionValues fractions(const KineticsState& s, double temperature_c,
                           double sigma_mpa) const override;
  /// ∂ξ/∂T, ∂ξ/∂σ of the total ξ (slot 0 of `fractions`).
  BranchPartials partial_derivatives(const KineticsState& s, double temperature_c,
                                     double sigma_mpa) const override;

  /// The selection of models/README.md "Brinson": keep the running
  /// process while admissible, else M→A, else detwinning, else twinning,
  /// else none; the new process's memory makes (ξ, ξ_S) continuous. `xi`
  /// is ignored: both fractions are taken from `s`'s branch at (T, σ).
  KineticsState reevaluate(const KineticsState& s, const IndicatorValues& g,
                           std::span<const Crossing> fired, double xi, double temperature_c,
                           double sigma_mpa) const override;

  /// from_cold: detwinned martensite heated at σ (ξ_S = heating branch
  /// from 1, ξ_T = 0); from_hot: austenite cooled at σ (detwinning from 0,
  /// then below M_s twinned martensite in the rest); given: ξ detwinned
  /// (ξ_S = ξ, the actuator's premise). Always at rest: the law is
  /// continuous, its memory is set by continuity at the first process.
  InitialKinetics initial_kinetics(double temperature_c, double sigma_mpa,
                                   const InitialPhase& phase) const override;

  /// The stress-induced fraction ξ_S held or reached on `s` at (T, σ).
  double stress_induced_fraction(const KineticsState& s, double temperature_c,
                                 double sigma_mpa) const {
    return fractions(s, temperature_c, sigma_mpa).xi[1];
  }

 private:
  double a_austenite_;   ///< a_A = π/(A_f − A_s) [1/°C]
  double a_martensite_;  ///< a_M = π/(M_s − M_f) [1/°C]
  double a_detwinning_;  ///< a_D = π/(σ_f^cr − σ_s^cr) [1/MPa]
};

}  // namespace smasim::models
