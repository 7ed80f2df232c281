#pragma once
/// What a kinetics law of the martensite fraction provides (MODEL.md
/// §1.4–1.7 for Liang; models/README.md for every law), and the one table
/// of their names.
///
/// A kinetics law is a const object (class `Kinetics`) that offers, as
/// pure functions of the material constants and an explicit discrete state:
///
/// | what | member | Liang (`modified`, `original`) | Tanaka (`tanaka`, `tanaka_original`) |
/// |---|---|---|---|
/// | mode and memory | `KineticsState` (process + branch memory) | none/MA/AM, ξ_M, ξ_A, ξ_hold | the same |
/// | fractions (algebraic unknowns beside σ) | `fraction_count()` | 1 (ξ) | 1 (ξ) |
/// | indicators, their names and root directions | `indicator_set()`, `indicator_direction(id)` | g1–g4 + g5, g6 (modified) or g7 (original) | g1, g3 + g5, g6 or g7 |
/// | the branch ξ(T, σ, memory) and its slope | `branch(state, T, σ)`, `stress_influence(mode)` | cosine | exponential |
/// | the re-evaluation at a mode change | `reevaluate(state, g, fired, ξ, T, σ)` | MODEL.md §1.5 | models/README.md |
/// | the initial state | `initial_kinetics(T, σ, phase)` | | |
///
/// `brinson` (models/brinson_kinetics.h) has 2 fractions, ξ and ξ_S, and
/// its own indicators g8–g12 beside g1, g2, g5, g7.
///
/// Every indicator of the set is active in every mode: SUNDIALS fixes the
/// number of root functions at initialisation, and a crossing that cannot
/// change the current mode costs one quiet re-evaluation (the driver
/// re-initialises at every root anyway). The directions (+1, −1, 0) say
/// which crossings can change a mode at all; the root finder ignores the
/// others.
///
/// The Jacobian needs ∂ξ/∂T and ∂ξ/∂σ of the branch; every one-fraction
/// law here is a function of one effective temperature τ = T − σ/C of its
/// mode, so
/// `BranchValue::dxi_dtau` and `stress_influence(mode)` = C give both:
/// ∂ξ/∂T = ξ_br', ∂ξ/∂σ = −ξ_br'/C (`partial_derivatives`).
///
/// Why a small type-erased interface and not templates: the law is chosen
/// at run time from a scenario string, the DAE's size and indicator count
/// are run-time numbers for SUNDIALS anyway, and one virtual call per
/// residual costs nothing beside the Newton solve of σ; templates would
/// turn ActuatorDae, MaterialPointDae and every study that builds them into
/// templates (or a std::variant visited in a dozen places) for no gain. The
/// hierarchy is one level deep (STYLE.md §3).
///
/// Adding a law: a `models/<law>_kinetics.{h,cpp}` implementing `Kinetics`,
/// one row in `kinetics_names` and `make_kinetics` (models/kinetics.cpp),
/// and its tests. Nothing in the DAEs, the solvers or validation/ changes.
///
/// A law with two fractions (Brinson 1993: ξ = ξ_S + ξ_T, models/
/// brinson_kinetics.h) fits as follows: `fraction_count()` returns 2 and
/// the DAEs size themselves from it (`actuator_state_size`,
/// `material_point_state_size`): the algebraic block becomes σ, ξ, ξ_S —
/// the total ξ stays where every consumer of a run reads it, ξ_T = ξ − ξ_S.
/// `fractions` returns each fraction with its ∂/∂T and ∂/∂σ (Brinson's
/// branches depend on T and σ separately, σ_eff(T, σ), so no single τ
/// slope serves); `branch` returns the total ξ. Its memory (ξ_S0, ξ_T0 at
/// the start of a transformation, which martensite A→M makes) are fields
/// of `KineticsState`, which every law copies and compares as one value.
/// Brinson also brings its own constitutive law (E(ξ), Ω(ξ)ξ_S), which
/// WireActuator and MaterialPointDae apply when fraction_count() is 2.

#include <array>
#include <initializer_list>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>

#include "models/event_indicators.h"
#include "models/parameters.h"

namespace smasim::models {

/// The kinetics laws smasim implements (models/README.md).
enum class KineticsVariant { modified, original, tanaka, tanaka_original, brinson };

/// The names of every law, in KineticsVariant order: what scenario files'
/// `variants` and dataset descriptions' `kinetics` accept. An
/// initializer_list so that io::TableReader's choice lists take it as is.
inline const std::initializer_list<std::string_view> kinetics_names = {
    "modified", "original", "tanaka", "tanaka_original", "brinson"};

/// "modified", "original", "tanaka", "tanaka_original", "brinson".
std::string_view to_string(KineticsVariant v);

/// The law of a name; throws UnknownKinetics (naming what is allowed and
/// what was found) for any other name. The only place names become laws.
KineticsVariant kinetics_from_string(std::string_view name);

class UnknownKinetics : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// The transformation that currently runs (MODEL.md §1.4 "process p"):
/// the kinetics' discrete mode.
enum class TransformationProcess { none, martensite_to_austenite, austenite_to_martensite };

/// Short names used in files and tables: "none", "MA", "AM".
std::string_view to_string(TransformationProcess p);

/// The discrete state of a kinetics law: the mode (process) and its branch
/// memory. ξ_M and ξ_A are branch parameters, not fractions (ξ_M > 1 is
/// legitimate in the continuous laws, MODEL.md §1.5).
struct KineticsState {
  TransformationProcess process = TransformationProcess::none;
  double xi_m = 1.0;     ///< ξ_M, memory of the M→A branch
  double xi_a = 0.0;     ///< ξ_A, memory of the A→M branch
  double xi_hold = 1.0;  ///< ξ while no process runs
  /// Original laws only: sign of T'_0 at the last re-evaluation (+1
  /// heating, −1 cooling, 0 neither) and ξ when that heating or cooling
  /// began, which become ξ_M / ξ_A on entering a process.
  int thermal_direction = 0;
  double xi_at_heating_start = 1.0;
  double xi_at_cooling_start = 1.0;
  /// Brinson only (models/README.md "Brinson"): which martensite the A→M
  /// process makes (false: stress-induced, detwinning; true:
  /// temperature-induced, twinned, below M_s), and the stress- and
  /// temperature-induced fractions ξ_S0, ξ_T0 when the running process
  /// began (in `none`: the held ones). The defaults are fully detwinned
  /// martensite, consistent with ξ_hold = 1; the other laws never change
  /// them.
  bool twinned = false;
  double xi_s0 = 1.0;
  double xi_t0 = 0.0;

  bool operator==(const KineticsState&) const = default;
};

/// The memory that belongs to the state's mode.
double active_memory(const KineticsState& k);

/// How a run's initial martensite fraction and kinetics history follow from
/// the initial temperature and stress (data/scenarios/README.md, [initial]).
/// `from_cold` always starts austenite (ξ = 0) above the A band (τ_A ≥ A_f)
/// and martensite (ξ = 1) below the M band (τ_M ≤ M_f) while
/// σ(1/C_M − 1/C_A) ≤ A_s − M_f (485 MPa at the defaults); `from_hot` does
/// while σ(1/C_M − 1/C_A) ≤ A_f − M_s (582 MPa). Beyond, the bands cross
/// and each rule follows its own branch. In between the bands the rule
/// decides. (Tanaka's exponentials reach 0 and 1 only asymptotically: see
/// models/README.md.)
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
/// re-evaluation starts from. The process is always `none` (nothing has
/// been selected yet); the memory is that of the history, so that the
/// first re-evaluation keeps ξ continuous in the continuous laws, and in
/// the original ones continues the heating or cooling the history
/// describes.
struct InitialKinetics {
  double xi = 1.0;
  KineticsState state;
  InitialHistory history = InitialHistory::rest;  ///< the history actually used (rest outside its band)
};

/// Value and slope of a branch at an effective temperature.
struct BranchValue {
  double xi;        ///< ξ_br(τ) [-]
  double dxi_dtau;  ///< ξ_br'(τ) ≤ 0 [1/°C]; 0 outside the band (clamped) and in mode none
};

/// The most fractions a law carries (Brinson: ξ and ξ_S).
inline constexpr std::size_t kMaxFractions = 2;

/// The fractions a DAE carries as algebraic unknowns after σ, with their
/// partial derivatives at (T, σ) on the running branch: index 0 is the
/// total martensite fraction ξ for every law (so every consumer of ξ reads
/// the same component), index 1 Brinson's stress-induced part ξ_S (its
/// temperature-induced part is ξ_T = ξ − ξ_S).
struct FractionValues {
  std::array<double, kMaxFractions> xi{};
  std::array<double, kMaxFractions> d_temperature{};  ///< ∂/∂T [1/°C]
  std::array<double, kMaxFractions> d_sigma{};        ///< ∂/∂σ [1/MPa]
};

/// ∂ξ/∂T [1/°C] and ∂ξ/∂σ [1/MPa] of the running branch at (T, σ).
struct BranchPartials {
  double dxi_dtemperature;
  double dxi_dsigma;
};

class Kinetics {
 public:
  explicit Kinetics(const MaterialParameters& material) : m_(material) {}
  virtual ~Kinetics() = default;
  Kinetics(const Kinetics&) = default;
  Kinetics& operator=(const Kinetics&) = delete;

  virtual KineticsVariant variant() const = 0;
  const MaterialParameters& material() const { return m_; }

  /// Fractions the law adds to the DAE's algebraic block beside σ (1: ξ).
  virtual std::size_t fraction_count() const { return 1; }

  /// τ_A = T − σ/C_A and τ_M = T − σ/C_M [°C].
  double tau_austenite(double temperature_c, double sigma_mpa) const;
  double tau_martensite(double temperature_c, double sigma_mpa) const;
  /// The stress-influence coefficient of a mode (C_A for MA, C_M for AM).
  double stress_influence(TransformationProcess p) const;

  /// The indicators (of the seven of event_indicators.h) whose sign
  /// changes can change the mode, in the order a DAE offers them. A DAE
  /// leaves out those that are constant on its segments (a prescribed
  /// temperature's T'_0, a material point's exact rates): those change
  /// only at breakpoints, where the mode is re-evaluated anyway.
  virtual std::span<const IndicatorId> indicator_set() const = 0;
  /// +1: only a rising crossing can change the mode, −1: only a falling
  /// one, 0: both (MODEL.md §1.7); what a DAE passes to the root finder.
  virtual int indicator_direction(IndicatorId id) const = 0;

  /// ξ_br of the running mode at (T, σ); for `none` {ξ_hold, 0}.
  virtual BranchValue branch(const KineticsState& s, double temperature_c,
                             double sigma_mpa) const = 0;
  /// ∂ξ/∂T and ∂ξ/∂σ of `branch` (for the Jacobian): ξ_br' and −ξ_br'/C.
  /// Virtual for Brinson, whose total ξ depends on T and σ separately.
  virtual BranchPartials partial_derivatives(const KineticsState& s, double temperature_c,
                                             double sigma_mpa) const;
  /// Every fraction of the law and its partials (FractionValues); for a
  /// one-fraction law `branch` and `partial_derivatives` in slot 0.
  virtual FractionValues fractions(const KineticsState& s, double temperature_c,
                                   double sigma_mpa) const;

  /// The re-evaluation at a segment start or a located root: the new mode
  /// and memory from the indicator values `g` (all seven, whichever the
  /// DAE locates), the ones that `fired` (counted as already crossed,
  /// MODEL.md §1.7), the current fraction ξ and (T, σ).
  virtual KineticsState reevaluate(const KineticsState& s, const IndicatorValues& g,
                                   std::span<const Crossing> fired, double xi,
                                   double temperature_c, double sigma_mpa) const = 0;

  /// The initial kinetics at (T, σ) under `phase`. Precondition (checked
  /// by the scenario reader): `given` has 0 ≤ xi ≤ 1.
  virtual InitialKinetics initial_kinetics(double temperature_c, double sigma_mpa,
                                           const InitialPhase& phase) const = 0;

 protected:
  MaterialParameters m_;
};

/// The law `variant` over `material` (validated parameters).
std::shared_ptr<const Kinetics> make_kinetics(const MaterialParameters& material,
                                              KineticsVariant variant);

}  // namespace smasim::models
