#pragma once
/// Liang–Rogers cosine kinetics of the martensite fraction ξ with the
/// `modified` (paper Eq. 3, Fig. 2) and `original` (Liang & Rogers 1990)
/// process-selection rules: MODEL.md §1.4–1.5.
///
/// Everything here is a pure function of the material constants and of an
/// explicit discrete state; no solver, no time integration.

#include <string_view>

#include "models/parameters.h"

namespace smasim::models {

enum class KineticsVariant { modified, original };

/// The transformation that currently runs (MODEL.md §1.4 "process p").
enum class TransformationProcess { none, martensite_to_austenite, austenite_to_martensite };

/// Short names used in files and tables: "none", "MA", "AM".
std::string_view to_string(TransformationProcess p);
std::string_view to_string(KineticsVariant v);

/// The discrete state of the kinetics: the process and its branch memory.
/// ξ_M and ξ_A are branch parameters, not fractions (ξ_M > 1 is legitimate
/// in the modified model, MODEL.md §1.5).
struct KineticsState {
  TransformationProcess process = TransformationProcess::none;
  double xi_m = 1.0;     ///< ξ_M, memory of the M→A branch
  double xi_a = 0.0;     ///< ξ_A, memory of the A→M branch
  double xi_hold = 1.0;  ///< ξ while no process runs
  /// Original model only: sign of T'_0 at the last re-evaluation (+1
  /// heating, −1 cooling, 0 neither) and ξ when that heating or cooling
  /// began, which become ξ_M / ξ_A on entering a process.
  int thermal_direction = 0;
  double xi_at_heating_start = 1.0;
  double xi_at_cooling_start = 1.0;

  bool operator==(const KineticsState&) const = default;
};

/// How a run's initial martensite fraction and kinetics history follow from
/// the initial temperature and stress (data/scenarios/README.md, [initial]).
/// `from_cold` always starts austenite (ξ = 0) above the A band (τ_A ≥ A_f)
/// and martensite (ξ = 1) below the M band (τ_M ≤ M_f) while
/// σ(1/C_M − 1/C_A) ≤ A_s − M_f (485 MPa at the defaults); `from_hot` does
/// while σ(1/C_M − 1/C_A) ≤ A_f − M_s (582 MPa). Beyond, the bands cross
/// and each rule follows its own branch. In between the bands the rule
/// decides.
enum class InitialPhaseRule {
  from_cold,  ///< heated from fully martensitic at this stress: ξ = heating branch with ξ_M = 1 (the default)
  from_hot,   ///< cooled from fully austenitic at this stress: ξ = cooling branch with ξ_A = 0
  given,      ///< an explicit fraction `xi` with the history `history`
};

/// The path by which the initial state was reached, which fixes the branch
/// memory (MODEL.md §1.5) that the first re-evaluation starts from.
enum class InitialHistory {
  rest,     ///< held there: ξ_hold = ξ, no heating or cooling under way (original: the next heating or cooling begins at ξ)
  heating,  ///< on a heating branch through (τ_A, ξ), still heating (original: ξ_M of that branch)
  cooling,  ///< on a cooling branch through (τ_M, ξ), still cooling (original: ξ_A of that branch)
};

std::string_view to_string(InitialPhaseRule r);  ///< "from_cold", "from_hot", "given"
std::string_view to_string(InitialHistory h);    ///< "rest", "heating", "cooling"

struct InitialPhase {
  InitialPhaseRule rule = InitialPhaseRule::from_cold;
  double xi = 1.0;                                 ///< `given` only [-], in [0, 1]
  InitialHistory history = InitialHistory::rest;   ///< `given` only
};

/// The martensite fraction at t = 0 and the discrete state the first
/// re-evaluation (MODEL.md §1.5) starts from. The process is always `none`
/// (nothing has been selected yet); the memory is that of the history, so
/// that the first re-evaluation keeps ξ continuous in `modified`, and in
/// `original` continues the heating or cooling the history describes.
struct InitialKinetics {
  double xi = 1.0;
  KineticsState state;
  InitialHistory history = InitialHistory::rest;  ///< the history actually used (rest outside its band)
};

/// Value and slope of a branch at an effective temperature.
struct BranchValue {
  double xi;        ///< ξ_br(τ) [-]
  double dxi_dtau;  ///< ξ_br'(τ) ≤ 0 [1/°C]; 0 outside the band (clamped)
};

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

class LiangKinetics {
 public:
  LiangKinetics(const MaterialParameters& material, KineticsVariant variant);

  KineticsVariant variant() const { return variant_; }
  const MaterialParameters& material() const { return m_; }

  /// τ_A = T − σ/C_A and τ_M = T − σ/C_M [°C].
  double tau_austenite(double temperature_c, double sigma_mpa) const;
  double tau_martensite(double temperature_c, double sigma_mpa) const;

  /// Heating branch ξ = (ξ_M/2)(1 + cos(a_A(τ_A − A_s))), clamped outside [A_s, A_f].
  BranchValue heating_branch(double tau_a, double xi_m) const;
  /// Cooling branch ξ = (1+ξ_A)/2 + ((1−ξ_A)/2) cos(a_M(τ_M − M_f)), clamped outside [M_f, M_s].
  BranchValue cooling_branch(double tau_m, double xi_a) const;

  /// ξ_br of the running process at (T, σ); for `none` {ξ_hold, 0}.
  BranchValue branch(const KineticsState& s, double temperature_c, double sigma_mpa) const;

  /// The initial kinetics at (T, σ) under `phase` (InitialPhase). A start
  /// outside its history's band (the branch clamped there: the cold and the
  /// hot plateaus of the rules) has no history that can matter: it is
  /// `rest` with every memory at ξ, which for ξ = 1 is exactly
  /// KineticsState{}, the start of every run before the initial phase
  /// followed the initial state.
  /// Precondition (checked by the caller, e.g. the scenario reader):
  /// `given` has 0 ≤ xi ≤ 1.
  InitialKinetics initial_kinetics(double temperature_c, double sigma_mpa,
                                   const InitialPhase& phase) const;

  /// The stress-influence coefficient of a process (C_A for MA, C_M for AM).
  double stress_influence(TransformationProcess p) const;

  /// MODEL.md §1.5 selection: keep the current process if still admissible,
  /// else MA if admissible, else AM if admissible, else none; then set the
  /// memory (continuity for `modified`, heating/cooling-start ξ for
  /// `original`). `xi` is the current martensite fraction, τ_A, τ_M the
  /// current effective temperatures. Returns the new discrete state.
  KineticsState reevaluate(const KineticsState& s, const ProcessConditions& c, double xi,
                           double tau_a, double tau_m) const;

 private:
  bool admissible(TransformationProcess p, const ProcessConditions& c, double xi) const;
  double continuous_heating_memory(double xi, double tau_a) const;
  double continuous_cooling_memory(double xi, double tau_m) const;

  MaterialParameters m_;
  KineticsVariant variant_;
  double a_austenite_;   ///< a_A = π/(A_f − A_s) [1/°C]
  double a_martensite_;  ///< a_M = π/(M_s − M_f) [1/°C]
};

}  // namespace smasim::models
