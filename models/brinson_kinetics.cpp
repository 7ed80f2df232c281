#include "models/brinson_kinetics.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace smasim::models {

namespace {
// As in LiangKinetics: a continuity denominator below this is zero; it
// vanishes only at the far band edge, where the fraction is already at
// its limit.
constexpr double kEdgeDenominator = 1e-12;

using I = IndicatorId;
constexpr IndicatorId kIndicators[] = {I::austenite_start,      I::austenite_finish,
                                       I::austenite_direction,  I::free_heating_rate,
                                       I::detwinning_start,     I::detwinning_finish,
                                       I::twinning_start,       I::twinning_finish,
                                       I::detwinning_direction};

/// A cosine that rises from 0 at phase π to 1 at phase 0: (1 + cos φ)/2,
/// with its derivative d/dφ. The phase is clamped to [0, π] (the plateaus).
struct Shape {
  double value;
  double d_phase;
};
Shape rising_cosine(double phase) {
  if (phase <= 0.0) return {1.0, 0.0};
  if (phase >= std::numbers::pi) return {0.0, 0.0};
  return {0.5 * (1.0 + std::cos(phase)), -0.5 * std::sin(phase)};
}

KineticsState at_rest(double xi, double xi_s) {
  KineticsState s;
  s.xi_hold = xi;
  s.xi_at_heating_start = xi;
  s.xi_at_cooling_start = xi;
  s.xi_s0 = xi_s;
  s.xi_t0 = xi - xi_s;
  return s;
}
}  // namespace

BrinsonKinetics::BrinsonKinetics(const MaterialParameters& material)
    : Kinetics(material),
      a_austenite_(std::numbers::pi / (material.austenite_finish_c - material.austenite_start_c)),
      a_martensite_(std::numbers::pi /
                    (material.martensite_start_c - material.martensite_finish_c)),
      a_detwinning_(std::numbers::pi / (material.brinson.critical_stress_finish_mpa -
                                        material.brinson.critical_stress_start_mpa)) {}

std::span<const IndicatorId> BrinsonKinetics::indicator_set() const { return kIndicators; }

int BrinsonKinetics::indicator_direction(IndicatorId id) const {
  switch (id) {
    // M→A needs s_A > 0 (τ_A rising): only rising crossings of the A band
    // edges can start or end it (as Liang's modified law).
    case I::austenite_start:
    case I::austenite_finish: return +1;
    // Detwinning needs s_D > 0 (σ_eff rising): only a rising σ_eff can
    // start it at σ_s^cr or end it at σ_f^cr. Twinning does not depend on
    // σ_eff, and a falling σ_eff has already stopped detwinning through
    // g12 (the sign of s_D), so a falling crossing of g8 or g9 changes no
    // mode.
    case I::detwinning_start:
    case I::detwinning_finish: return +1;
    // T = M_f both ways: falling ends twinning; rising makes it admissible
    // again while T'_0 < 0 (the gate is T'_0, not T': latent heat can lift
    // T through M_f during a cooling command). T = M_s both ways: it also
    // is the kink of σ_eff, where the integrator should restart.
    default: return 0;
  }
}

double BrinsonKinetics::effective_stress(double temperature_c, double sigma_mpa) const {
  return sigma_mpa -
         m_.stress_influence_m_mpa_per_c * std::max(temperature_c - m_.martensite_start_c, 0.0);
}

double BrinsonKinetics::modulus(double xi) const {
  const BrinsonParameters& b = m_.brinson;
  return b.austenite_modulus_mpa + xi * (b.martensite_modulus_mpa - b.austenite_modulus_mpa);
}

BrinsonStress BrinsonKinetics::stress(const BrinsonReference& ref, double strain_change,
                                      double temperature_c, double xi, double xi_s) const {
  const BrinsonParameters& b = m_.brinson;
  const double e = modulus(xi);
  const double elastic = ref.sigma_mpa / modulus(ref.xi) + strain_change -
                         m_.max_recoverable_strain * (xi_s - ref.xi_s);
  BrinsonStress s;
  s.sigma = e * elastic + m_.thermal_coefficient_mpa_per_c * (temperature_c - ref.temperature_c);
  s.d_strain = e;
  s.d_temperature = m_.thermal_coefficient_mpa_per_c;
  s.d_xi = (b.martensite_modulus_mpa - b.austenite_modulus_mpa) * elastic;
  s.d_xi_s = -m_.max_recoverable_strain * e;
  return s;
}

double BrinsonKinetics::strain_change(const BrinsonReference& ref, double sigma_mpa,
                                      double temperature_c, double xi, double xi_s) const {
  return (sigma_mpa - m_.thermal_coefficient_mpa_per_c * (temperature_c - ref.temperature_c)) /
             modulus(xi) -
         ref.sigma_mpa / modulus(ref.xi) + m_.max_recoverable_strain * (xi_s - ref.xi_s);
}

FractionValues BrinsonKinetics::fractions(const KineticsState& s, double temperature_c,
                                          double sigma_mpa) const {
  FractionValues f;
  switch (s.process) {
    case TransformationProcess::martensite_to_austenite: {
      // Case 4: ξ = (ξ_M/2)(1 + cos a_A(τ_A − A_s)), both parts in the
      // proportion they had when M→A began.
      const double tau_a = tau_austenite(temperature_c, sigma_mpa);
      const Shape h = rising_cosine(std::clamp(a_austenite_ * (tau_a - m_.austenite_start_c), 0.0,
                                               std::numbers::pi));
      const bool inside = tau_a > m_.austenite_start_c && tau_a < m_.austenite_finish_c;
      const double xi = s.xi_m * h.value;
      const double dxi_dtau = inside ? s.xi_m * h.d_phase * a_austenite_ : 0.0;
      const double total0 = s.xi_s0 + s.xi_t0;
      const double share = total0 > 0.0 ? s.xi_s0 / total0 : 1.0;
      f.xi = {xi, share * xi};
      f.d_temperature = {dxi_dtau, share * dxi_dtau};
      const double c = m_.stress_influence_a_mpa_per_c;
      f.d_sigma = {-dxi_dtau / c, -share * dxi_dtau / c};
      return f;
    }
    case TransformationProcess::austenite_to_martensite: {
      if (!s.twinned) {
        // Cases 1 and 2: ξ_S = (1+ξ_S*)/2 + ((1−ξ_S*)/2) cos a_D(σ_f^cr − σ_eff);
        // ξ_T = ξ_T0 (1 − ξ_S)/(1 − ξ_S0).
        const double sigma_eff = effective_stress(temperature_c, sigma_mpa);
        const double sigma_f = m_.brinson.critical_stress_finish_mpa;
        const double sigma_s = m_.brinson.critical_stress_start_mpa;
        const Shape d = rising_cosine(a_detwinning_ * (sigma_f - sigma_eff));
        const bool inside = sigma_eff > sigma_s && sigma_eff < sigma_f;
        const double xi_s = s.xi_a + (1.0 - s.xi_a) * (sigma_eff >= sigma_f ? 1.0 : sigma_eff <= sigma_s ? 0.0 : d.value);
        // dξ_S/dσ_eff = (1 − ξ_S*) dShape/dφ · dφ/dσ_eff, dφ/dσ_eff = −a_D.
        const double dxi_s = inside ? -(1.0 - s.xi_a) * d.d_phase * a_detwinning_ : 0.0;
        const double ratio = 1.0 - s.xi_s0 > kEdgeDenominator ? s.xi_t0 / (1.0 - s.xi_s0) : 0.0;
        const double dsigma_eff_dt =
            temperature_c > m_.martensite_start_c ? -m_.stress_influence_m_mpa_per_c : 0.0;
        f.xi = {xi_s + ratio * (1.0 - xi_s), xi_s};
        f.d_sigma = {(1.0 - ratio) * dxi_s, dxi_s};
        f.d_temperature = {(1.0 - ratio) * dxi_s * dsigma_eff_dt, dxi_s * dsigma_eff_dt};
        return f;
      }
      // Case 3: ξ_T = ξ_T*(1 − c) + (1 − ξ_S0) c, c = (1 + cos a_M(T − M_f))/2,
      // ξ_S = ξ_S0.
      const Shape c = rising_cosine(a_martensite_ * (temperature_c - m_.martensite_finish_c));
      const bool inside =
          temperature_c > m_.martensite_finish_c && temperature_c < m_.martensite_start_c;
      const double xi_t = s.xi_a * (1.0 - c.value) + (1.0 - s.xi_s0) * c.value;
      const double dxi_t = inside ? (1.0 - s.xi_s0 - s.xi_a) * c.d_phase * a_martensite_ : 0.0;
      f.xi = {s.xi_s0 + xi_t, s.xi_s0};
      f.d_temperature = {dxi_t, 0.0};
      f.d_sigma = {0.0, 0.0};
      return f;
    }
    case TransformationProcess::none: break;
  }
  f.xi = {s.xi_hold, s.xi_s0};
  return f;
}

BranchValue BrinsonKinetics::branch(const KineticsState& s, double temperature_c,
                                    double sigma_mpa) const {
  return {fractions(s, temperature_c, sigma_mpa).xi[0], 0.0};
}

BranchPartials BrinsonKinetics::partial_derivatives(const KineticsState& s, double temperature_c,
                                                   double sigma_mpa) const {
  const FractionValues f = fractions(s, temperature_c, sigma_mpa);
  return {f.d_temperature[0], f.d_sigma[0]};
}

KineticsState BrinsonKinetics::reevaluate(const KineticsState& s, const IndicatorValues& g,
                                          std::span<const Crossing> fired, double /*xi*/,
                                          double temperature_c, double sigma_mpa) const {
  const std::array<int, kIndicatorCount> sign = indicator_signs(g, fired);
  auto sg = [&](IndicatorId id) { return sign[static_cast<std::size_t>(id)]; };
  const FractionValues now = fractions(s, temperature_c, sigma_mpa);
  const double xi = now.xi[0], xi_s = now.xi[1], xi_t = xi - xi_s;

  enum class Mode { none, austenite, detwinning, twinning };
  const bool a_band = sg(I::austenite_start) >= 0 && sg(I::austenite_finish) < 0;
  const bool d_band = sg(I::detwinning_start) >= 0 && sg(I::detwinning_finish) < 0;
  const bool t_band = sg(I::twinning_finish) > 0 && sg(I::twinning_start) <= 0;
  // In the dual region (below M_s, σ_s^cr ≤ σ_eff < σ_f^cr) cooling twins
  // the austenite left before a rising σ_eff detwins it: the two do not
  // run at once, and ξ = 1 is reached at M_f whatever the stress
  // (models/README.md "Brinson").
  const bool twinning = t_band && sg(I::free_heating_rate) < 0 && xi < 1.0;
  auto admissible = [&](Mode m) {
    switch (m) {
      case Mode::austenite: return a_band && sg(I::austenite_direction) > 0 && xi > 0.0;
      case Mode::detwinning:
        return d_band && sg(I::detwinning_direction) > 0 && xi_s < 1.0 && !twinning;
      case Mode::twinning: return twinning;
      case Mode::none: return true;
    }
    return false;
  };
  Mode current = Mode::none;
  if (s.process == TransformationProcess::martensite_to_austenite) current = Mode::austenite;
  if (s.process == TransformationProcess::austenite_to_martensite)
    current = s.twinned ? Mode::twinning : Mode::detwinning;

  Mode chosen = Mode::none;
  if (current != Mode::none && admissible(current)) chosen = current;
  else if (admissible(Mode::austenite)) chosen = Mode::austenite;
  else if (admissible(Mode::detwinning)) chosen = Mode::detwinning;
  else if (admissible(Mode::twinning)) chosen = Mode::twinning;
  if (chosen == current) return s;

  KineticsState next = s;
  next.xi_s0 = xi_s;
  next.xi_t0 = xi_t;
  next.twinned = false;
  switch (chosen) {
    case Mode::none:
      next.process = TransformationProcess::none;
      next.xi_hold = xi;
      break;
    case Mode::austenite: {
      next.process = TransformationProcess::martensite_to_austenite;
      const double tau = std::clamp(tau_austenite(temperature_c, sigma_mpa), m_.austenite_start_c,
                                    m_.austenite_finish_c);
      const double denominator = 1.0 + std::cos(a_austenite_ * (tau - m_.austenite_start_c));
      next.xi_m = denominator > kEdgeDenominator ? 2.0 * xi / denominator : 0.0;
      break;
    }
    case Mode::detwinning: {
      next.process = TransformationProcess::austenite_to_martensite;
      const double sigma_f = m_.brinson.critical_stress_finish_mpa;
      const double sigma_eff = std::clamp(effective_stress(temperature_c, sigma_mpa),
                                          m_.brinson.critical_stress_start_mpa, sigma_f);
      const double c = std::cos(a_detwinning_ * (sigma_f - sigma_eff));
      next.xi_a = 1.0 - c > kEdgeDenominator ? (2.0 * xi_s - 1.0 - c) / (1.0 - c) : 1.0;
      break;
    }
    case Mode::twinning: {
      next.process = TransformationProcess::austenite_to_martensite;
      next.twinned = true;
      const double t = std::clamp(temperature_c, m_.martensite_finish_c, m_.martensite_start_c);
      const double c = rising_cosine(a_martensite_ * (t - m_.martensite_finish_c)).value;
      next.xi_a = 1.0 - c > kEdgeDenominator ? (xi_t - (1.0 - xi_s) * c) / (1.0 - c) : 1.0 - xi_s;
      break;
    }
  }
  return next;
}

InitialKinetics BrinsonKinetics::initial_kinetics(double temperature_c, double sigma_mpa,
                                                 const InitialPhase& phase) const {
  double xi = 1.0, xi_s = 1.0;
  switch (phase.rule) {
    case InitialPhaseRule::from_cold: {
      const double tau_a = tau_austenite(temperature_c, sigma_mpa);
      xi = rising_cosine(std::clamp(a_austenite_ * (tau_a - m_.austenite_start_c), 0.0,
                                    std::numbers::pi))
               .value;
      xi_s = xi;
      break;
    }
    case InitialPhaseRule::from_hot: {
      const double sigma_eff = effective_stress(temperature_c, sigma_mpa);
      const double sigma_s = m_.brinson.critical_stress_start_mpa;
      const double sigma_f = m_.brinson.critical_stress_finish_mpa;
      xi_s = sigma_eff <= sigma_s   ? 0.0
             : sigma_eff >= sigma_f ? 1.0
                                    : rising_cosine(a_detwinning_ * (sigma_f - sigma_eff)).value;
      const double c = rising_cosine(a_martensite_ * (temperature_c - m_.martensite_finish_c)).value;
      xi = xi_s + (1.0 - xi_s) * c;
      break;
    }
    case InitialPhaseRule::given:
      xi = xi_s = phase.xi;
      break;
  }
  InitialKinetics k;
  k.xi = xi;
  k.state = at_rest(xi, xi_s);
  k.history = InitialHistory::rest;
  return k;
}

}  // namespace smasim::models
