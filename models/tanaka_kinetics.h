#pragma once
/// Tanaka (1986) exponential kinetics of the martensite fraction ξ, with a
/// continuous (`tanaka`) and the published (`tanaka_original`) treatment of
/// reversals inside a band. The equations, their sign conventions and the
/// references are in models/README.md; in effective temperatures
/// τ_A = T − σ/C_A, τ_M = T − σ/C_M (MODEL.md §1.4):
///
///     heating (M→A):  ξ = ξ_M exp(−k_A (τ_A − A_s))              τ_A ≥ A_s
///     cooling (A→M):  ξ = 1 − (1 − ξ_A) exp(−k_M (M_s − τ_M))     τ_M ≤ M_s
///     k_A = ln(100)/(A_f − A_s) = a_A,   k_M = ln(100)/(M_s − M_f) = −a_M
///
/// with Tanaka's a_A = ln(0.01)/(A_s − A_f), a_M = ln(0.01)/(M_s − M_f),
/// b = a/C. The exponentials reach 0 and 1 only asymptotically (ξ = 0.01 at
/// τ_A = A_f, 0.99 at τ_M = M_f from a full transformation), so a band is
/// open on its far side: a transformation runs until its direction
/// reverses. The mode selection is Liang's (MODEL.md §1.5) with these
/// bands; `tanaka` resets the memory so that ξ is continuous at every mode
/// change, `tanaka_original` takes ξ_M, ξ_A from the start of the current
/// heating or cooling (T'_0), so ξ jumps at a reversal inside a band.

#include <span>

#include "models/kinetics.h"
#include "models/parameters.h"

namespace smasim::models {

class TanakaKinetics final : public Kinetics {
 public:
  /// `variant` is `tanaka` or `tanaka_original`; throws std::invalid_argument otherwise.
  TanakaKinetics(const MaterialParameters& material, KineticsVariant variant);

  KineticsVariant variant() const override { return variant_; }
  /// g1 (τ_A − A_s), g3 (τ_M − M_s), then g5, g6 (tanaka) or g7 (tanaka_original).
  std::span<const IndicatorId> indicator_set() const override;
  int indicator_direction(IndicatorId id) const override;

  /// ξ = ξ_M exp(−k_A (τ_A − A_s)), ξ_M below A_s.
  BranchValue heating_branch(double tau_a, double xi_m) const;
  /// ξ = 1 − (1 − ξ_A) exp(−k_M (M_s − τ_M)), ξ_A above M_s.
  BranchValue cooling_branch(double tau_m, double xi_a) const;

  BranchValue branch(const KineticsState& s, double temperature_c,
                     double sigma_mpa) const override;
  KineticsState reevaluate(const KineticsState& s, const IndicatorValues& g,
                           std::span<const Crossing> fired, double xi, double temperature_c,
                           double sigma_mpa) const override;
  InitialKinetics initial_kinetics(double temperature_c, double sigma_mpa,
                                   const InitialPhase& phase) const override;

 private:
  double continuous_heating_memory(double xi, double tau_a) const;
  double continuous_cooling_memory(double xi, double tau_m) const;

  KineticsVariant variant_;
  double k_austenite_;   ///< k_A = ln(100)/(A_f − A_s) [1/°C]
  double k_martensite_;  ///< k_M = ln(100)/(M_s − M_f) [1/°C]
};

}  // namespace smasim::models
