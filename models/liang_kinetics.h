#pragma once
/// Liang–Rogers cosine kinetics of the martensite fraction ξ with the
/// `modified` (paper Eq. 3, Fig. 2) and `original` (Liang & Rogers 1990)
/// process-selection rules: MODEL.md §1.4–1.5.
///
/// Everything here is a pure function of the material constants and of an
/// explicit discrete state; no solver, no time integration. Implements the
/// `Kinetics` interface (models/kinetics.h); the cosine branches and the
/// selection on ProcessConditions are Liang's own members.

#include <span>

#include "models/event_indicators.h"
#include "models/kinetics.h"
#include "models/parameters.h"

namespace smasim::models {

/// What the process selection needs to know, already reduced to truth
/// values (the caller applies the "indicator that fired counts as crossed"
/// rule of MODEL.md §1.7 before filling this in).
struct ProcessConditions {
  bool in_austenite_band;    ///< A_s ≤ τ_A < A_f
  bool in_martensite_band;   ///< M_f < τ_M ≤ M_s
  bool austenite_direction;  ///< modified: s_A > 0; original: heating (T'_0 > 0)
  bool martensite_direction; ///< modified: s_M < 0; original: cooling (T'_0 < 0)
  int thermal_direction;     ///< sign of T'_0 (+1, 0, −1), used by `original` only
};

/// MODEL.md §1.5 conditions from the indicator values, with the indicators
/// that fired counted as already crossed (indicator_signs).
ProcessConditions process_conditions(const IndicatorValues& g, std::span<const Crossing> fired,
                                     KineticsVariant variant);

class LiangKinetics final : public Kinetics {
 public:
  /// `variant` is `modified` or `original`; throws std::invalid_argument otherwise.
  LiangKinetics(const MaterialParameters& material, KineticsVariant variant);

  KineticsVariant variant() const override { return variant_; }

  /// g1–g4, then g5, g6 (modified) or g7 (original), MODEL.md §1.7.
  std::span<const IndicatorId> indicator_set() const override;
  int indicator_direction(IndicatorId id) const override;

  /// Heating branch ξ = (ξ_M/2)(1 + cos(a_A(τ_A − A_s))), clamped outside [A_s, A_f].
  BranchValue heating_branch(double tau_a, double xi_m) const;
  /// Cooling branch ξ = (1+ξ_A)/2 + ((1−ξ_A)/2) cos(a_M(τ_M − M_f)), clamped outside [M_f, M_s].
  BranchValue cooling_branch(double tau_m, double xi_a) const;

  BranchValue branch(const KineticsState& s, double temperature_c,
                     double sigma_mpa) const override;

  /// A start outside its history's band (the branch clamped there: the
  /// cold and the hot plateaus of the rules) has no history that can
  /// matter: it is `rest` with every memory at ξ, which for ξ = 1 is
  /// exactly KineticsState{}, the start of every run before the initial
  /// phase followed the initial state.
  InitialKinetics initial_kinetics(double temperature_c, double sigma_mpa,
                                   const InitialPhase& phase) const override;

  /// MODEL.md §1.5 selection: keep the current process if still admissible,
  /// else MA if admissible, else AM if admissible, else none; then set the
  /// memory (continuity for `modified`, heating/cooling-start ξ for
  /// `original`). `xi` is the current martensite fraction, τ_A, τ_M the
  /// current effective temperatures. Returns the new discrete state.
  KineticsState reevaluate(const KineticsState& s, const ProcessConditions& c, double xi,
                           double tau_a, double tau_m) const;
  /// The same from the indicator values (Kinetics interface).
  KineticsState reevaluate(const KineticsState& s, const IndicatorValues& g,
                           std::span<const Crossing> fired, double xi, double temperature_c,
                           double sigma_mpa) const override;

 private:
  bool admissible(TransformationProcess p, const ProcessConditions& c, double xi) const;
  double continuous_heating_memory(double xi, double tau_a) const;
  double continuous_cooling_memory(double xi, double tau_m) const;

  KineticsVariant variant_;
  double a_austenite_;   ///< a_A = π/(A_f − A_s) [1/°C]
  double a_martensite_;  ///< a_M = π/(M_s − M_f) [1/°C]
};

}  // namespace smasim::models
