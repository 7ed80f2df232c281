#include "models/kinetics.h"

#include "models/brinson_kinetics.h"
#include "models/liang_kinetics.h"
#include "models/tanaka_kinetics.h"

namespace smasim::models {

std::string_view to_string(KineticsVariant v) {
  const auto index = static_cast<std::size_t>(v);
  return index < kinetics_names.size() ? *(kinetics_names.begin() + index) : "?";
}

KineticsVariant kinetics_from_string(std::string_view name) {
  std::string allowed;
  for (std::size_t i = 0; i < kinetics_names.size(); ++i) {
    const std::string_view candidate = *(kinetics_names.begin() + i);
    if (candidate == name) return static_cast<KineticsVariant>(i);
    allowed += (allowed.empty() ? "\"" : ", \"") + std::string(candidate) + "\"";
  }
  throw UnknownKinetics("unknown kinetics \"" + std::string(name) + "\" (allowed: " + allowed + ")");
}

std::string_view to_string(TransformationProcess p) {
  switch (p) {
    case TransformationProcess::none: return "none";
    case TransformationProcess::martensite_to_austenite: return "MA";
    case TransformationProcess::austenite_to_martensite: return "AM";
  }
  return "?";
}

std::string_view to_string(InitialPhaseRule r) {
  switch (r) {
    case InitialPhaseRule::from_cold: return "from_cold";
    case InitialPhaseRule::from_hot: return "from_hot";
    case InitialPhaseRule::given: return "given";
  }
  return "?";
}

std::string_view to_string(InitialHistory h) {
  switch (h) {
    case InitialHistory::rest: return "rest";
    case InitialHistory::heating: return "heating";
    case InitialHistory::cooling: return "cooling";
  }
  return "?";
}

double active_memory(const KineticsState& k) {
  switch (k.process) {
    case TransformationProcess::martensite_to_austenite: return k.xi_m;
    case TransformationProcess::austenite_to_martensite: return k.xi_a;
    case TransformationProcess::none: break;
  }
  return k.xi_hold;
}

double Kinetics::tau_austenite(double temperature_c, double sigma_mpa) const {
  return temperature_c - sigma_mpa / m_.stress_influence_a_mpa_per_c;
}

double Kinetics::tau_martensite(double temperature_c, double sigma_mpa) const {
  return temperature_c - sigma_mpa / m_.stress_influence_m_mpa_per_c;
}

double Kinetics::stress_influence(TransformationProcess p) const {
  return p == TransformationProcess::austenite_to_martensite ? m_.stress_influence_m_mpa_per_c
                                                             : m_.stress_influence_a_mpa_per_c;
}

BranchPartials Kinetics::partial_derivatives(const KineticsState& s, double temperature_c,
                                             double sigma_mpa) const {
  if (s.process == TransformationProcess::none) return {0.0, 0.0};
  // Every law here is ξ_br(τ), τ = T − σ/C of the running mode.
  const double slope = branch(s, temperature_c, sigma_mpa).dxi_dtau;
  return {slope, -slope / stress_influence(s.process)};
}

FractionValues Kinetics::fractions(const KineticsState& s, double temperature_c,
                                  double sigma_mpa) const {
  FractionValues f;
  f.xi[0] = branch(s, temperature_c, sigma_mpa).xi;
  const BranchPartials p = partial_derivatives(s, temperature_c, sigma_mpa);
  f.d_temperature[0] = p.dxi_dtemperature;
  f.d_sigma[0] = p.dxi_dsigma;
  return f;
}

std::shared_ptr<const Kinetics> make_kinetics(const MaterialParameters& material,
                                              KineticsVariant variant) {
  switch (variant) {
    case KineticsVariant::modified:
    case KineticsVariant::original: return std::make_shared<LiangKinetics>(material, variant);
    case KineticsVariant::tanaka:
    case KineticsVariant::tanaka_original: return std::make_shared<TanakaKinetics>(material, variant);
    case KineticsVariant::brinson: return std::make_shared<BrinsonKinetics>(material);
  }
  throw UnknownKinetics("make_kinetics: no law for kinetics #" +
                        std::to_string(static_cast<int>(variant)));
}

}  // namespace smasim::models
