#include "models/tanaka_kinetics.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

namespace smasim::models {

namespace {
using I = IndicatorId;
constexpr IndicatorId kContinuousIndicators[] = {I::austenite_start, I::martensite_start,
                                                 I::austenite_direction, I::martensite_direction};
constexpr IndicatorId kOriginalIndicators[] = {I::austenite_start, I::martensite_start,
                                               I::free_heating_rate};
// exp(−x) underflows to 0 beyond this; a memory reset there would divide
// by 0. Reached only far beyond a band (ξ ≈ 0 or 1 already).
constexpr double kLargestExponent = 700.0;

KineticsVariant tanaka_variant(KineticsVariant v) {
  if (v != KineticsVariant::tanaka && v != KineticsVariant::tanaka_original)
    throw std::invalid_argument("TanakaKinetics: \"" + std::string(to_string(v)) +
                                "\" is not a Tanaka variant (allowed: \"tanaka\", \"tanaka_original\")");
  return v;
}

KineticsState at_rest(double xi) {
  KineticsState s;
  s.xi_hold = xi;
  s.xi_at_heating_start = xi;
  s.xi_at_cooling_start = xi;
  return s;
}
}  // namespace

TanakaKinetics::TanakaKinetics(const MaterialParameters& material, KineticsVariant variant)
    : Kinetics(material),
      variant_(tanaka_variant(variant)),
      // Tanaka's a_A = ln(0.01)/(A_s − A_f) and −a_M = −ln(0.01)/(M_s − M_f), both > 0.
      k_austenite_(std::log(0.01) / (material.austenite_start_c - material.austenite_finish_c)),
      k_martensite_(-std::log(0.01) /
                    (material.martensite_start_c - material.martensite_finish_c)) {}

std::span<const IndicatorId> TanakaKinetics::indicator_set() const {
  if (variant_ == KineticsVariant::tanaka) return kContinuousIndicators;
  return kOriginalIndicators;
}

int TanakaKinetics::indicator_direction(IndicatorId id) const {
  // As Liang modified (LiangKinetics::indicator_direction): with the
  // direction rule on s_A, s_M only a rising τ_A can start M→A and only a
  // falling τ_M A→M. The original rule runs on T'_0: both directions.
  if (variant_ == KineticsVariant::tanaka_original) return 0;
  if (id == I::austenite_start) return +1;
  if (id == I::martensite_start) return -1;
  return 0;
}

BranchValue TanakaKinetics::heating_branch(double tau_a, double xi_m) const {
  if (tau_a <= m_.austenite_start_c) return {xi_m, 0.0};
  const double xi = xi_m * std::exp(-k_austenite_ * (tau_a - m_.austenite_start_c));
  return {xi, -k_austenite_ * xi};
}

BranchValue TanakaKinetics::cooling_branch(double tau_m, double xi_a) const {
  if (tau_m >= m_.martensite_start_c) return {xi_a, 0.0};
  const double austenite = (1.0 - xi_a) * std::exp(-k_martensite_ * (m_.martensite_start_c - tau_m));
  return {1.0 - austenite, -k_martensite_ * austenite};
}

BranchValue TanakaKinetics::branch(const KineticsState& s, double temperature_c,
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

double TanakaKinetics::continuous_heating_memory(double xi, double tau_a) const {
  // ξ_M with ξ_M exp(−k_A (τ_A − A_s)) = ξ.
  const double x = std::min(k_austenite_ * std::max(tau_a - m_.austenite_start_c, 0.0), kLargestExponent);
  return xi * std::exp(x);
}

double TanakaKinetics::continuous_cooling_memory(double xi, double tau_m) const {
  // ξ_A with 1 − (1 − ξ_A) exp(−k_M (M_s − τ_M)) = ξ.
  const double x =
      std::min(k_martensite_ * std::max(m_.martensite_start_c - tau_m, 0.0), kLargestExponent);
  return 1.0 - (1.0 - xi) * std::exp(x);
}

KineticsState TanakaKinetics::reevaluate(const KineticsState& s, const IndicatorValues& g,
                                         std::span<const Crossing> fired, double xi,
                                         double temperature_c, double sigma_mpa) const {
  const std::array<int, kIndicatorCount> sign = indicator_signs(g, fired);
  auto sg = [&](IndicatorId id) { return sign[static_cast<std::size_t>(id)]; };
  const bool original = variant_ == KineticsVariant::tanaka_original;
  const int thermal_direction = sg(I::free_heating_rate);
  const bool heating = original ? thermal_direction > 0 : sg(I::austenite_direction) > 0;
  const bool cooling = original ? thermal_direction < 0 : sg(I::martensite_direction) < 0;
  // The bands are open on their far side (models/README.md).
  const bool in_austenite_band = sg(I::austenite_start) >= 0;
  const bool in_martensite_band = sg(I::martensite_start) <= 0;

  KineticsState next = s;
  if (original && thermal_direction != s.thermal_direction) {
    // As Liang & Rogers: the fraction at which the current heating or
    // cooling began is the branch's start, which makes ξ jump at a
    // reversal inside a band.
    if (thermal_direction > 0) next.xi_at_heating_start = xi;
    if (thermal_direction < 0) next.xi_at_cooling_start = xi;
    next.thermal_direction = thermal_direction;
  }

  using P = TransformationProcess;
  auto admissible = [&](P p) {
    if (p == P::martensite_to_austenite) return in_austenite_band && heating && xi > 0.0;
    if (p == P::austenite_to_martensite) return in_martensite_band && cooling && xi < 1.0;
    return true;
  };
  P chosen = P::none;
  if (s.process != P::none && admissible(s.process)) {
    chosen = s.process;
  } else if (admissible(P::martensite_to_austenite)) {
    chosen = P::martensite_to_austenite;
  } else if (admissible(P::austenite_to_martensite)) {
    chosen = P::austenite_to_martensite;
  }
  if (chosen == s.process) return next;

  next.process = chosen;
  switch (chosen) {
    case P::none: next.xi_hold = xi; break;
    case P::martensite_to_austenite:
      next.xi_m = original ? next.xi_at_heating_start
                           : continuous_heating_memory(xi, tau_austenite(temperature_c, sigma_mpa));
      break;
    case P::austenite_to_martensite:
      next.xi_a = original ? next.xi_at_cooling_start
                           : continuous_cooling_memory(xi, tau_martensite(temperature_c, sigma_mpa));
      break;
  }
  return next;
}

InitialKinetics TanakaKinetics::initial_kinetics(double temperature_c, double sigma_mpa,
                                                 const InitialPhase& phase) const {
  // As LiangKinetics::initial_kinetics, with Tanaka's branches and bands.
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
  const bool heating_inside = tau_a > m_.austenite_start_c;
  const bool cooling_inside = tau_m < m_.martensite_start_c;
  if ((k.history == InitialHistory::heating && !heating_inside) ||
      (k.history == InitialHistory::cooling && !cooling_inside))
    k.history = InitialHistory::rest;

  k.state = at_rest(k.xi);
  if (k.history == InitialHistory::heating) {
    k.state.xi_m = phase.rule == InitialPhaseRule::from_cold ? 1.0
                                                             : continuous_heating_memory(k.xi, tau_a);
    k.state.xi_at_heating_start = k.state.xi_m;
    k.state.thermal_direction = +1;
  } else if (k.history == InitialHistory::cooling) {
    k.state.xi_a = phase.rule == InitialPhaseRule::from_hot ? 0.0
                                                            : continuous_cooling_memory(k.xi, tau_m);
    k.state.xi_at_cooling_start = k.state.xi_a;
    k.state.thermal_direction = -1;
  }
  return k;
}

}  // namespace smasim::models
