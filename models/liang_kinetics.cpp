#include "models/liang_kinetics.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace smasim::models {

namespace {
// Below this the continuity denominators 1 + cos(...) and 1 − cos(...) are
// treated as zero: they vanish only at the far band edge, where ξ is
// already 0 (heating) or 1 (cooling), MODEL.md §1.5.
constexpr double kEdgeDenominator = 1e-12;
}  // namespace

namespace {
/// Held at ξ with no heating or cooling under way: every memory at ξ. For
/// ξ = 1 this is KineticsState{}.
KineticsState at_rest(double xi) {
  KineticsState s;
  s.xi_hold = xi;
  s.xi_at_heating_start = xi;
  s.xi_at_cooling_start = xi;
  return s;
}

KineticsVariant liang_variant(KineticsVariant v) {
  if (v != KineticsVariant::modified && v != KineticsVariant::original)
    throw std::invalid_argument("LiangKinetics: \"" + std::string(to_string(v)) +
                                "\" is not a Liang variant (allowed: \"modified\", \"original\")");
  return v;
}

using I = IndicatorId;
constexpr IndicatorId kModifiedIndicators[] = {I::austenite_start,     I::austenite_finish,
                                               I::martensite_start,    I::martensite_finish,
                                               I::austenite_direction, I::martensite_direction};
constexpr IndicatorId kOriginalIndicators[] = {I::austenite_start, I::austenite_finish,
                                               I::martensite_start, I::martensite_finish,
                                               I::free_heating_rate};
}  // namespace

ProcessConditions process_conditions(const IndicatorValues& g, std::span<const Crossing> fired,
                                     KineticsVariant variant) {
  const std::array<int, kIndicatorCount> sign = indicator_signs(g, fired);
  auto s = [&](IndicatorId id) { return sign[static_cast<std::size_t>(id)]; };

  ProcessConditions c{};
  c.in_austenite_band = s(IndicatorId::austenite_start) >= 0 && s(IndicatorId::austenite_finish) < 0;
  c.in_martensite_band =
      s(IndicatorId::martensite_finish) > 0 && s(IndicatorId::martensite_start) <= 0;
  c.thermal_direction = s(IndicatorId::free_heating_rate);
  if (variant == KineticsVariant::modified) {
    c.austenite_direction = s(IndicatorId::austenite_direction) > 0;
    c.martensite_direction = s(IndicatorId::martensite_direction) < 0;
  } else {
    c.austenite_direction = c.thermal_direction > 0;
    c.martensite_direction = c.thermal_direction < 0;
  }
  return c;
}

LiangKinetics::LiangKinetics(const MaterialParameters& material, KineticsVariant variant)
    : Kinetics(material),
      variant_(liang_variant(variant)),
      a_austenite_(std::numbers::pi / (material.austenite_finish_c - material.austenite_start_c)),
      a_martensite_(std::numbers::pi /
                    (material.martensite_start_c - material.martensite_finish_c)) {}

std::span<const IndicatorId> LiangKinetics::indicator_set() const {
  if (variant_ == KineticsVariant::modified) return kModifiedIndicators;
  return kOriginalIndicators;
}

int LiangKinetics::indicator_direction(IndicatorId id) const {
  // Modified: MA needs s_A > 0, which has the sign of τ_A' (MODEL.md §1.5),
  // so a falling τ_A can neither start nor end MA: only rising crossings
  // of the A band edges matter; likewise only falling ones of the M band
  // edges. Original: MA runs while heating, whichever way τ_A goes (the
  // stress may rise faster), so both directions matter everywhere.
  if (variant_ == KineticsVariant::original) return 0;
  switch (id) {
    case I::austenite_start:
    case I::austenite_finish: return +1;
    case I::martensite_start:
    case I::martensite_finish: return -1;
    default: return 0;
  }
}

BranchValue LiangKinetics::heating_branch(double tau_a, double xi_m) const {
  if (tau_a <= m_.austenite_start_c) return {xi_m, 0.0};
  if (tau_a >= m_.austenite_finish_c) return {0.0, 0.0};
  const double phase = a_austenite_ * (tau_a - m_.austenite_start_c);
  return {0.5 * xi_m * (1.0 + std::cos(phase)), -0.5 * xi_m * a_austenite_ * std::sin(phase)};
}

BranchValue LiangKinetics::cooling_branch(double tau_m, double xi_a) const {
  if (tau_m >= m_.martensite_start_c) return {xi_a, 0.0};
  if (tau_m <= m_.martensite_finish_c) return {1.0, 0.0};
  const double phase = a_martensite_ * (tau_m - m_.martensite_finish_c);
  return {0.5 * (1.0 + xi_a) + 0.5 * (1.0 - xi_a) * std::cos(phase),
          -0.5 * (1.0 - xi_a) * a_martensite_ * std::sin(phase)};
}

BranchValue LiangKinetics::branch(const KineticsState& s, double temperature_c,
                                  double sigma_mpa) const {
  switch (s.process) {
    case TransformationProcess::martensite_to_austenite:
      return heating_branch(tau_austenite(temperature_c, sigma_mpa), s.xi_m);
    case TransformationProcess::austenite_to_martensite:
      return cooling_branch(tau_martensite(temperature_c, sigma_mpa), s.xi_a);
    case TransformationProcess::none: break;
  }
  return {s.xi_hold, 0.0};
}

InitialKinetics LiangKinetics::initial_kinetics(double temperature_c, double sigma_mpa,
                                               const InitialPhase& phase) const {
  const double tau_a = tau_austenite(temperature_c, sigma_mpa);
  const double tau_m = tau_martensite(temperature_c, sigma_mpa);
  InitialKinetics k;
  switch (phase.rule) {
    case InitialPhaseRule::from_cold:
      k.xi = heating_branch(tau_a, 1.0).xi;
      k.history = InitialHistory::heating;
      break;
    case InitialPhaseRule::from_hot:
      k.xi = cooling_branch(tau_m, 0.0).xi;
      k.history = InitialHistory::cooling;
      break;
    case InitialPhaseRule::given:
      k.xi = phase.xi;
      k.history = phase.history;
      break;
  }
  // Outside the history's band its memory can never be used before the
  // next re-evaluation overwrites it (entering the band re-enters the
  // process with new memory, and `original` records a new heating or
  // cooling start at the first change of direction): such a start is
  // at rest. This keeps every cold start exactly KineticsState{}.
  const bool heating_inside = tau_a > m_.austenite_start_c && tau_a < m_.austenite_finish_c;
  const bool cooling_inside = tau_m > m_.martensite_finish_c && tau_m < m_.martensite_start_c;
  if ((k.history == InitialHistory::heating && !heating_inside) ||
      (k.history == InitialHistory::cooling && !cooling_inside))
    k.history = InitialHistory::rest;

  k.state = at_rest(k.xi);
  if (k.history == InitialHistory::heating) {
    // On the heating branch through (τ_A, ξ), heating still under way: the
    // `original` model takes ξ_M from the start of the current heating, so
    // that start is the branch's ξ_M, and continuing to heat stays on the
    // branch. from_cold: the branch from fully martensitic, ξ_M = 1 exactly.
    k.state.xi_m = phase.rule == InitialPhaseRule::from_cold
                       ? 1.0
                       : continuous_heating_memory(k.xi, tau_a);
    k.state.xi_at_heating_start = k.state.xi_m;
    k.state.thermal_direction = +1;
  } else if (k.history == InitialHistory::cooling) {
    k.state.xi_a = phase.rule == InitialPhaseRule::from_hot
                       ? 0.0
                       : continuous_cooling_memory(k.xi, tau_m);
    k.state.xi_at_cooling_start = k.state.xi_a;
    k.state.thermal_direction = -1;
  }
  return k;
}

bool LiangKinetics::admissible(TransformationProcess p, const ProcessConditions& c,
                               double xi) const {
  switch (p) {
    case TransformationProcess::martensite_to_austenite:
      return c.in_austenite_band && c.austenite_direction && xi > 0.0;
    case TransformationProcess::austenite_to_martensite:
      return c.in_martensite_band && c.martensite_direction && xi < 1.0;
    case TransformationProcess::none: return true;
  }
  return false;
}

double LiangKinetics::continuous_heating_memory(double xi, double tau_a) const {
  const double t = std::clamp(tau_a, m_.austenite_start_c, m_.austenite_finish_c);
  const double denominator = 1.0 + std::cos(a_austenite_ * (t - m_.austenite_start_c));
  return denominator > kEdgeDenominator ? 2.0 * xi / denominator : 0.0;
}

double LiangKinetics::continuous_cooling_memory(double xi, double tau_m) const {
  const double t = std::clamp(tau_m, m_.martensite_finish_c, m_.martensite_start_c);
  const double c = std::cos(a_martensite_ * (t - m_.martensite_finish_c));
  return 1.0 - c > kEdgeDenominator ? (2.0 * xi - 1.0 - c) / (1.0 - c) : 1.0;
}

KineticsState LiangKinetics::reevaluate(const KineticsState& s, const ProcessConditions& c,
                                        double xi, double tau_a, double tau_m) const {
  KineticsState next = s;
  if (variant_ == KineticsVariant::original && c.thermal_direction != s.thermal_direction) {
    // Liang & Rogers keep the fraction at which the current heating or
    // cooling began; this is what makes ξ jump at a reversal in the band.
    if (c.thermal_direction > 0) next.xi_at_heating_start = xi;
    if (c.thermal_direction < 0) next.xi_at_cooling_start = xi;
    next.thermal_direction = c.thermal_direction;
  }

  using P = TransformationProcess;
  P chosen = P::none;
  if (s.process != P::none && admissible(s.process, c, xi)) {
    chosen = s.process;
  } else if (admissible(P::martensite_to_austenite, c, xi)) {
    chosen = P::martensite_to_austenite;
  } else if (admissible(P::austenite_to_martensite, c, xi)) {
    chosen = P::austenite_to_martensite;
  }
  if (chosen == s.process) return next;

  next.process = chosen;
  switch (chosen) {
    case P::none: next.xi_hold = xi; break;
    case P::martensite_to_austenite:
      next.xi_m = variant_ == KineticsVariant::modified ? continuous_heating_memory(xi, tau_a)
                                                        : next.xi_at_heating_start;
      break;
    case P::austenite_to_martensite:
      next.xi_a = variant_ == KineticsVariant::modified ? continuous_cooling_memory(xi, tau_m)
                                                        : next.xi_at_cooling_start;
      break;
  }
  return next;
}

KineticsState LiangKinetics::reevaluate(const KineticsState& s, const IndicatorValues& g,
                                        std::span<const Crossing> fired, double xi,
                                        double temperature_c, double sigma_mpa) const {
  return reevaluate(s, process_conditions(g, fired, variant_), xi,
                    tau_austenite(temperature_c, sigma_mpa), tau_martensite(temperature_c, sigma_mpa));
}

}  // namespace smasim::models
