#pragma once
/// The material point of MODEL.md §2 driven by a measured row history,
/// evaluated in closed form instead of by time integration (issue 12 §3,
/// "fits in seconds").
///
/// With T(t) and σ(t) prescribed piecewise linear through the rows, the
/// kinetics are rate-independent: on a segment [t_k, t_{k+1}] the effective
/// temperatures τ_A = T − σ/C_A, τ_M = T − σ/C_M are linear in t, so every
/// band-edge indicator (g1…g4, MODEL.md §1.7) is linear on the segment and
/// its crossing is the root t* = t_k − g(t_k)/g' of a known line; between
/// crossings ξ is the running branch ξ_br(τ(T, σ), memory) itself. The path
/// replays exactly what models::MaterialPointDae does under the hybrid
/// driver (solver/hybrid_driver.h), with the same `Kinetics` object making
/// every decision:
///   t_0:  initial_kinetics, then the "start" re-evaluation with the first
///         segment's rates; row 0 is the state after it;
///   t_k (0 < k < n−1): row k is recorded, then the "breakpoint"
///         re-evaluation with segment k's rates (so in the `original` laws a
///         jump at a reversal shows at the row after, as in the IDA output);
///   inside a segment: the band-edge crossings the law's root directions
///         admit (Kinetics::indicator_direction), in time order, crossings
///         at the same instant together, each re-evaluated with the fired
///         indicators counted as crossed;
///   t_{n−1}: recorded, no re-evaluation.
/// The event log is built by note_reevaluation and log_process_change,
/// exactly as the driver builds the DAE's.
///
/// Derivatives: the path is a template on the scalar type of the nine
/// material constants (double, or an automatic-differentiation type such as
/// ceres::Jet, instantiated where that library is linked: see
/// validation/isobaric_fast.cpp). Every discrete decision (which process,
/// which crossing) is made on the value part by the law's own
/// `reevaluate`; every value that enters ξ — the branch, the memory set at a
/// change, the crossing time t* and T(t*), σ(t*) there — is computed in the
/// scalar type, so the derivative of ξ and ε at every row includes how the
/// event times move with the parameters. The derivative is that of the
/// piecewise-smooth map on the current sequence of decisions (it does not
/// exist at parameter values where a decision flips).
///
/// The template's definition is in models/isobaric_path_impl.h, with
/// isobaric_path_visit, the same path handing each row to a callback
/// instead of storing it (what a cost function uses to write a long test's
/// Jacobian straight into the solver's arrays); models/isobaric_path.cpp
/// instantiates isobaric_path for double.

#include <array>
#include <cstddef>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "models/kinetics.h"
#include "models/parameters.h"
#include "models/process_change.h"

namespace smasim::models {

/// The nine material constants a fit can identify, in this order (the order
/// of the regression's parameter table and of the Jacobian columns).
enum class MaterialConstant : std::size_t { E, eps_L, Theta, M_f, M_s, A_s, A_f, C_M, C_A };
inline constexpr std::size_t kMaterialConstantCount = 9;
/// "E", "eps_L", "Theta", "M_f", "M_s", "A_s", "A_f", "C_M", "C_A" (the fit
/// specification's spelling).
inline constexpr std::array<std::string_view, kMaterialConstantCount> material_constant_names = {
    "E", "eps_L", "Theta", "M_f", "M_s", "A_s", "A_f", "C_M", "C_A"};

/// The field of MaterialParameters each constant is.
inline constexpr std::array<double MaterialParameters::*, kMaterialConstantCount>
    material_constant_fields = {&MaterialParameters::youngs_modulus_mpa,
                                &MaterialParameters::max_recoverable_strain,
                                &MaterialParameters::thermal_coefficient_mpa_per_c,
                                &MaterialParameters::martensite_finish_c,
                                &MaterialParameters::martensite_start_c,
                                &MaterialParameters::austenite_start_c,
                                &MaterialParameters::austenite_finish_c,
                                &MaterialParameters::stress_influence_m_mpa_per_c,
                                &MaterialParameters::stress_influence_a_mpa_per_c};

template <class S>
using MaterialConstants = std::array<S, kMaterialConstantCount>;

/// The constants of `m` as an array in MaterialConstant order.
MaterialConstants<double> material_constants(const MaterialParameters& m);

/// The row history that drives the material point: strictly increasing
/// times (the regression uses the row index, t_k = k s), and T, σ at each
/// row; all three the same length ≥ 1.
struct IsobaricRows {
  std::span<const double> time_s;
  std::span<const double> temperature_c;
  std::span<const double> sigma_mpa;
};

template <class S>
struct IsobaricPath {
  /// ξ at each row, as the hybrid driver's output row there [-] (value
  /// parts: its derivatives are in `strain`'s, ε being affine in ξ; a
  /// vector of nine-column Jets as long as a 15,000-row test costs more in
  /// memory traffic than the path itself).
  std::vector<double> xi;
  std::vector<S> strain;  ///< MaterialPointDae::strain at each row: relative to (σ_0, T_amb, ξ = 1) [-]
  std::vector<ProcessChange> changes;  ///< the event log (value parts), as the driver keeps MaterialPointDae's
  InitialKinetics initial;             ///< the initial ξ and state (value parts)
  KineticsState start_state;           ///< the state after the "start" re-evaluation at t_0
  std::size_t crossings = 0;           ///< band-edge crossings located (quiet ones included)
};

/// Why the closed-form path refuses the `brinson` law (its two fractions
/// and E(ξ) have no closed form here), with what to use instead; the fit
/// reports it on `[simulation] path` (validation/regression_fit.cpp).
inline constexpr std::string_view kIsobaricPathRefusesBrinson =
    "the closed-form isobaric path (path = \"closed_form\", the default) does not support "
    "kinetics \"brinson\"; set [simulation] path = \"ida\" to run it through the material-point DAE";

/// The path through `rows` with the material constants `material` (the rest
/// of the plant — σ_0, T_amb — from `p`; p.material is ignored in favour of
/// the value parts of `material`), the law `variant` and the initial phase
/// rule `phase`. Preconditions: models::validate of the parameters with
/// these constants is empty; rows as IsobaricRows says (std::invalid_argument
/// otherwise).
template <class S>
IsobaricPath<S> isobaric_path(const IsobaricRows& rows, const PlantParameters& p,
                              const MaterialConstants<S>& material, KineticsVariant variant,
                              const InitialPhase& phase = {});

/// The same with p.material, in double.
IsobaricPath<double> isobaric_path(const IsobaricRows& rows, const PlantParameters& p,
                                   KineticsVariant variant, const InitialPhase& phase = {});

extern template IsobaricPath<double> isobaric_path<double>(const IsobaricRows&, const PlantParameters&,
                                                           const MaterialConstants<double>&,
                                                           KineticsVariant, const InitialPhase&);

}  // namespace smasim::models
