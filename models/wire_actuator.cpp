#include "models/wire_actuator.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "models/number_format.h"

namespace smasim::models {

namespace {
constexpr double kPascalPerMegapascal = 1e6;

bool all_finite(std::span<const double> v) {
  return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
}
}  // namespace

WireActuator::WireActuator(const PlantParameters& p, KineticsVariant variant,
                               const ActuatorStart& start)
    : WireActuator(p, make_kinetics(p.material, variant), start) {}

WireActuator::WireActuator(const PlantParameters& p, std::shared_ptr<const Kinetics> kinetics,
                               const ActuatorStart& start)
    : p_(p),
      d_(derive(p)),
      load_(mechanical_load(p)),
      kinetics_(std::move(kinetics)),
      initial_temperature_c_(start.temperature_c.value_or(p.rig.ambient_temperature_c)),
      // σ = σ_0 at the initial equilibrium by the choice of reference, so
      // the phase follows from (T_0, σ_0) without a circular solve.
      initial_(kinetics_->initial_kinetics(initial_temperature_c_, load_.preload_stress_mpa,
                                          start.phase)) {
  brinson_ = dynamic_cast<const BrinsonKinetics*>(kinetics_.get());
  brinson_reference_ = {load_.preload_stress_mpa, initial_temperature_c_, initial_.xi,
                        initial_.state.xi_s0};
}

double WireActuator::wire_strain_rate(double omega) const {
  return -load_.transmission * omega / p_.wire.length;
}

double WireActuator::free_heating_rate(double temperature_c, double voltage) const {
  return free_heating_rate_at_power(temperature_c, voltage * voltage / d_.electrical_resistance);
}

double WireActuator::free_heating_rate_at_power(double temperature_c, double power_w) const {
  return (power_w - d_.conductance * (temperature_c - p_.rig.ambient_temperature_c)) /
         d_.heat_capacity;
}

double WireActuator::constitutive_stress(double theta, double temperature_c, double xi) const {
  const auto& m = p_.material;
  // Eq. 1 with ε − ε_0 = −Gq/L_w (MODEL.md §1.1–1.2, models/load.h).
  return load_.preload_stress_mpa -
         m.youngs_modulus_mpa * load_.transmission * theta / p_.wire.length +
         d_.omega_mpa * (xi - initial_.xi) +
         m.thermal_coefficient_mpa_per_c * (temperature_c - initial_temperature_c_);
}

std::optional<AlgebraicState> WireActuator::solve_algebraic(double theta, double temperature_c,
                                                              const KineticsState& k) const {
  if (!std::isfinite(theta) || !std::isfinite(temperature_c)) return std::nullopt;
  if (brinson_) return solve_brinson(theta, temperature_c, k);
  if (k.process == TransformationProcess::none) {
    return AlgebraicState{constitutive_stress(theta, temperature_c, k.xi_hold), k.xi_hold, 0.0};
  }
  // g(σ) = σ − σ(θ, T, ξ_br(τ(T, σ))) is increasing (g' = 1 + Ωξ_br'/C ≥ 1),
  // and ξ_br is confined to the branch's range, so the stresses at the two
  // ends of that range bracket the root.
  const bool heating = k.process == TransformationProcess::martensite_to_austenite;
  const double xi_low = heating ? std::min(0.0, k.xi_m) : std::min(k.xi_a, 1.0);
  const double xi_high = heating ? std::max(0.0, k.xi_m) : std::max(k.xi_a, 1.0);
  double lo = constitutive_stress(theta, temperature_c, xi_high);  // Ω < 0: more ξ, less σ
  double hi = constitutive_stress(theta, temperature_c, xi_low);
  const double c = kinetics_->stress_influence(k.process);
  auto g = [&](double sigma) {
    const BranchValue b = kinetics_->branch(k, temperature_c, sigma);
    return std::pair{sigma - constitutive_stress(theta, temperature_c, b.xi),
                     1.0 + d_.omega_mpa * b.dxi_dtau / c};
  };
  // Converged when g is at the round-off of its largest term (Ω ξ, of the
  // order of |Ω|), or the bracket cannot shrink further.
  const double tolerance = 8.0 * std::numeric_limits<double>::epsilon() *
                           (std::abs(hi) + std::abs(d_.omega_mpa) + std::abs(lo));
  double sigma = 0.5 * (lo + hi);
  for (int iteration = 0; iteration < 200; ++iteration) {
    const auto [value, slope] = g(sigma);
    if (std::abs(value) <= tolerance) break;
    (value > 0.0 ? hi : lo) = sigma;
    if (hi - lo <= tolerance) break;
    const double newton = sigma - value / slope;
    sigma = newton > lo && newton < hi ? newton : 0.5 * (lo + hi);  // bisect when Newton leaves
  }
  // (σ, ξ_br(σ)) satisfies F5 exactly and F4 to the tolerance above.
  const BranchValue b = kinetics_->branch(k, temperature_c, sigma);
  return AlgebraicState{sigma, b.xi, b.dxi_dtau};
}

BrinsonStress WireActuator::brinson_stress(double theta, double temperature_c, double xi,
                                            double xi_s) const {
  // ε − ε_0 = −Gq/L_w (MODEL.md §1.1, models/load.h).
  return brinson_->stress(brinson_reference_, -load_.transmission * theta / p_.wire.length,
                          temperature_c, xi, xi_s);
}

std::optional<AlgebraicState> WireActuator::solve_brinson(double theta, double temperature_c,
                                                            const KineticsState& k) const {
  if (k.process == TransformationProcess::none) {
    return AlgebraicState{brinson_stress(theta, temperature_c, k.xi_hold, k.xi_s0).sigma, k.xi_hold,
                          0.0, k.xi_s0};
  }
  // g(σ) = σ − σ_B1(θ, T, ξ(T, σ), ξ_S(T, σ)). σ_B1 is bilinear in (ξ, ξ_S),
  // so while both fractions lie in [0, 1] its values at the four corners
  // bracket every value g's second term can take: g(lo) ≤ 0 ≤ g(hi). In
  // tension g' = 1 − σ_ξ ∂ξ/∂σ − σ_ξS ∂ξ_S/∂σ ≥ 1 (E_M ≤ E_A, both
  // fractions rise with σ); Newton is used where g' > 0, bisection else.
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const double xi : {0.0, 1.0})
    for (const double xi_s : {0.0, 1.0}) {
      const double corner = brinson_stress(theta, temperature_c, xi, xi_s).sigma;
      lo = std::min(lo, corner);
      hi = std::max(hi, corner);
    }
  auto g = [&](double sigma) {
    const FractionValues f = brinson_->fractions(k, temperature_c, sigma);
    const BrinsonStress b = brinson_stress(theta, temperature_c, f.xi[0], f.xi[1]);
    return std::pair{sigma - b.sigma, 1.0 - b.d_xi * f.d_sigma[0] - b.d_xi_s * f.d_sigma[1]};
  };
  // The continuity memories (models/README.md "Brinson") can put a branch's
  // fractions outside [0, 1] (ξ_S* < 0, ξ_M > 1): then the corners need
  // not bracket, and each end is moved out, by a doubling step, until g
  // changes sign across the bracket (g ≥ σ − const grows without bound).
  // Where the corners bracket, nothing changes: the same iterates.
  const double step0 = std::max(hi - lo, 1.0);
  double step = step0;
  for (int widening = 0; widening < 64 && g(lo).first > 0.0; ++widening, step *= 2.0) lo -= step;
  step = step0;
  for (int widening = 0; widening < 64 && g(hi).first < 0.0; ++widening, step *= 2.0) hi += step;
  const double tolerance = 8.0 * std::numeric_limits<double>::epsilon() *
                           (std::abs(hi) + std::abs(lo) + std::abs(d_.omega_mpa));
  double sigma = 0.5 * (lo + hi);
  bool converged = false;
  for (int iteration = 0; iteration < 200 && !converged; ++iteration) {
    const auto [value, slope] = g(sigma);
    if (!std::isfinite(value)) return std::nullopt;
    if (std::abs(value) <= tolerance) {
      converged = true;
      break;
    }
    (value > 0.0 ? hi : lo) = sigma;
    if (hi - lo <= tolerance) {
      // The bracket cannot shrink: σ is the root to round-off only if g
      // changes sign across it (a bracket that never held a root ends here too).
      converged = g(lo).first <= tolerance && g(hi).first >= -tolerance;
      break;
    }
    const double newton = slope > 0.0 ? sigma - value / slope : lo - 1.0;
    sigma = newton > lo && newton < hi ? newton : 0.5 * (lo + hi);
  }
  // Not converged in 200 iterations: no σ, and the caller fails the run
  // (complete_state: a recoverable failure; a process change: a message).
  if (!converged) return std::nullopt;
  const FractionValues f = brinson_->fractions(k, temperature_c, sigma);
  return AlgebraicState{sigma, f.xi[0], 0.0, f.xi[1]};
}

IndicatorValues WireActuator::brinson_indicators(double omega, double temperature_c,
                                                   double sigma_mpa, double xi,
                                                   double free_heating_rate) const {
  const auto& m = p_.material;
  const auto& b = m.brinson;
  const double tau_a = kinetics_->tau_austenite(temperature_c, sigma_mpa);
  const double tau_m = kinetics_->tau_martensite(temperature_c, sigma_mpa);
  // The rates at frozen fractions: σ' = E(ξ)ε' + ΘT'_0 (Eq. B1).
  const double elastic_rate = brinson_->modulus(xi) * wire_strain_rate(omega);
  const double sigma_rate = elastic_rate + m.thermal_coefficient_mpa_per_c * free_heating_rate;
  const double sigma_eff = brinson_->effective_stress(temperature_c, sigma_mpa);
  const double above_ms = temperature_c > m.martensite_start_c ? 1.0 : 0.0;
  return {tau_a - m.austenite_start_c,
          tau_a - m.austenite_finish_c,
          tau_m - m.martensite_start_c,
          tau_m - m.martensite_finish_c,
          m.stress_influence_a_mpa_per_c * free_heating_rate - sigma_rate,  // C_A τ_A'
          m.stress_influence_m_mpa_per_c * free_heating_rate - sigma_rate,  // C_M τ_M'
          free_heating_rate,
          sigma_eff - b.critical_stress_start_mpa,
          sigma_eff - b.critical_stress_finish_mpa,
          temperature_c - m.martensite_start_c,
          temperature_c - m.martensite_finish_c,
          sigma_rate - above_ms * m.stress_influence_m_mpa_per_c * free_heating_rate};
}

StateRates WireActuator::brinson_rates(double theta, double omega, double temperature_c,
                                         double sigma_mpa, double xi, double xi_s,
                                         const KineticsState& k, double free_heating_rate,
                                         bool latent_heat_active) const {
  const MechanicalLoad& load = load_;
  const double strain_rate = wire_strain_rate(omega);
  const double latent = latent_heat_active ? p_.wire.latent_heat / p_.wire.specific_heat : 0.0;
  const BrinsonStress s = brinson_stress(theta, temperature_c, xi, xi_s);
  StateRates r{};
  if (k.process == TransformationProcess::none) {
    r.temperature = free_heating_rate;
    r.sigma = s.d_strain * strain_rate + s.d_temperature * r.temperature;
  } else {
    // Differentiating σ = σ_B1(ε, T, ξ, ξ_S) with ξ = ξ(T, σ), ξ_S = ξ_S(T, σ):
    // σ' D = E ε' + P T', D = 1 − σ_ξ ξ_σ − σ_ξS ξ_S,σ, P = Θ + σ_ξ ξ_T + σ_ξS ξ_S,T;
    // ξ' = ξ_T T' + ξ_σ σ' = α + β T'; T' = T'_0 + (H/c_p) ξ'.
    const FractionValues f = brinson_->fractions(k, temperature_c, sigma_mpa);
    const double d = 1.0 - s.d_xi * f.d_sigma[0] - s.d_xi_s * f.d_sigma[1];
    const double pt = s.d_temperature + s.d_xi * f.d_temperature[0] + s.d_xi_s * f.d_temperature[1];
    const double alpha = f.d_sigma[0] * s.d_strain * strain_rate / d;
    const double beta = f.d_temperature[0] + f.d_sigma[0] * pt / d;
    r.temperature = (free_heating_rate + latent * alpha) / (1.0 - latent * beta);
    r.sigma = (s.d_strain * strain_rate + pt * r.temperature) / d;
    r.xi = f.d_temperature[0] * r.temperature + f.d_sigma[0] * r.sigma;
    r.xi_s = f.d_temperature[1] * r.temperature + f.d_sigma[1] * r.sigma;
  }
  r.theta = omega;
  r.omega = (load.transmission * d_.wire_area * (sigma_mpa - load.preload_stress_mpa) *
                 kPascalPerMegapascal -
             load.damping * omega - load.stiffness * theta) /
            load.inertia;
  return r;
}

double WireActuator::direction_indicator(double free_heating_rate, double strain_rate,
                                           double c) const {
  return free_heating_rate * (c - p_.material.thermal_coefficient_mpa_per_c) -
         p_.material.youngs_modulus_mpa * strain_rate;
}

StateRates WireActuator::rates(double theta, double omega, const AlgebraicState& a,
                                 const KineticsState& k, double free_heating_rate,
                                 bool latent_heat_active) const {
  const auto& m = p_.material;
  const MechanicalLoad& load = load_;
  const double strain_rate = wire_strain_rate(omega);
  const double latent = latent_heat_active ? p_.wire.latent_heat / p_.wire.specific_heat : 0.0;
  double xi_rate = 0.0;
  if (k.process != TransformationProcess::none) {
    const double c = kinetics_->stress_influence(k.process);
    const double s = direction_indicator(free_heating_rate, strain_rate, c);
    // MODEL.md §1.6: τ' = s / (C + Ωξ_br' − (H/c_p)(C − Θ)ξ_br'), denominator ≥ C > 0.
    const double tau_rate =
        s / (c + d_.omega_mpa * a.dxi_dtau -
             latent * (c - m.thermal_coefficient_mpa_per_c) * a.dxi_dtau);
    xi_rate = a.dxi_dtau * tau_rate;
  }
  const double temperature_rate = free_heating_rate + latent * xi_rate;
  const double sigma_rate = m.youngs_modulus_mpa * strain_rate + d_.omega_mpa * xi_rate +
                            m.thermal_coefficient_mpa_per_c * temperature_rate;
  // M q'' = G A_w (σ − σ_0) − c q' − K_q q (models/load.h).
  const double omega_rate =
      (load.transmission * d_.wire_area * (a.sigma_mpa - load.preload_stress_mpa) *
           kPascalPerMegapascal -
       load.damping * omega - load.stiffness * theta) /
      load.inertia;
  return {omega, omega_rate, temperature_rate, sigma_rate, xi_rate};
}

IndicatorValues WireActuator::indicators(double omega, double temperature_c, double sigma_mpa,
                                           double free_heating_rate) const {
  const auto& m = p_.material;
  const double tau_a = kinetics_->tau_austenite(temperature_c, sigma_mpa);
  const double tau_m = kinetics_->tau_martensite(temperature_c, sigma_mpa);
  const double strain_rate = wire_strain_rate(omega);
  return {tau_a - m.austenite_start_c,
          tau_a - m.austenite_finish_c,
          tau_m - m.martensite_start_c,
          tau_m - m.martensite_finish_c,
          direction_indicator(free_heating_rate, strain_rate, m.stress_influence_a_mpa_per_c),
          direction_indicator(free_heating_rate, strain_rate, m.stress_influence_m_mpa_per_c),
          free_heating_rate};
}

// ---------------------------------------------------------------------------
// ActuatorDae

namespace ix = actuator_index;

ActuatorDae::ActuatorDae(const WireActuator& plant, ThermalDrive drive, InputProfile input,
                         ElectricalInput electrical)
    : plant_(plant),
      bounds_(actuator_state_bounds(plant.parameters())),
      drive_(drive),
      input_(std::move(input)),
      electrical_(electrical),
      x_{KineticsState{}, input_.piece_at(0.0)},
      size_(actuator_state_size(plant.kinetics())) {
  if (plant_.kinetics().fraction_count() == 2 && !plant_.brinson())
    throw std::invalid_argument("ActuatorDae: a two-fraction kinetics law other than Brinson's "
                                "has no constitutive law here (models/kinetics.h)");
  for (const IndicatorId id : plant_.kinetics().indicator_set()) {
    // Under a prescribed temperature T'_0 = T_p' is constant on a segment and
    // changes sign only at breakpoints, where the process is re-evaluated
    // anyway; a root function that sits at exactly 0 would trouble the
    // root finder (ARCHITECTURE.md, SUNDIALS notes). s_A, s_M move with ε'.
    if (id == IndicatorId::free_heating_rate && drive_ == ThermalDrive::prescribed_temperature)
      continue;
    active_indicators_.push_back(id);
  }
}

ActuatorDae ActuatorDae::with_held_voltage(const WireActuator& plant) {
  ActuatorDae dae(plant, ThermalDrive::voltage, InputProfile::constant(0.0));
  dae.held_piece_ = InputPiece{0.0, 0.0, 0.0};
  return dae;
}

void ActuatorDae::differential_ids(std::span<double> ids) const {
  ids[ix::theta] = ids[ix::omega] = ids[ix::temperature] = 1.0;
  ids[ix::sigma] = ids[ix::xi] = 0.0;
  if (size_ > ix::size) ids[ix::xi_s] = 0.0;
}

IndicatorValues ActuatorDae::all_indicators(const InputPiece& piece, double t,
                                            std::span<const double> y) const {
  const double temperature = y[ix::temperature];
  if (plant_.brinson())
    return plant_.brinson_indicators(y[ix::omega], temperature, y[ix::sigma], y[ix::xi],
                                     free_heating_rate(piece, t, temperature));
  return plant_.indicators(y[ix::omega], temperature, y[ix::sigma],
                           free_heating_rate(piece, t, temperature));
}

double ActuatorDae::free_heating_rate(const InputPiece& piece, double t, double temperature_c) const {
  if (drive_ == ThermalDrive::prescribed_temperature) return piece.slope;
  return plant_.free_heating_rate_at_power(temperature_c, joule_power(piece, t));
}

double ActuatorDae::joule_power(const InputPiece& piece, double t) const {
  return electrical_.power(piece.value(t), plant_.derived().electrical_resistance);
}

double ActuatorDae::wire_voltage(const DiscreteState& x, double t) const {
  return electrical_.voltage(x.piece.value(t), plant_.derived().electrical_resistance);
}

EvaluationStatus ActuatorDae::residual(const DiscreteState& x, double t, std::span<const double> y,
                                       std::span<const double> yp, std::span<double> r) const {
  if (!all_finite(y) || !all_finite(yp)) return EvaluationStatus::recoverable;
  const auto& p = plant_.parameters();
  const auto& d = plant_.derived();
  const double theta = y[ix::theta], omega = y[ix::omega], temperature = y[ix::temperature];
  const double sigma = y[ix::sigma], xi = y[ix::xi];
  const auto& rig = p.rig;
  const MechanicalLoad& load = plant_.load();

  const BrinsonKinetics* brinson = plant_.brinson();
  r[0] = yp[ix::theta] - omega;
  r[1] = load.inertia * yp[ix::omega] + load.damping * omega + load.stiffness * theta -
         load.transmission * d.wire_area * (sigma - load.preload_stress_mpa) * kPascalPerMegapascal;
  if (drive_ == ThermalDrive::prescribed_temperature) {
    r[2] = yp[ix::temperature] - x.piece.slope;
  } else {
    double latent_term = 0.0;
    if (p.wire.latent_heat != 0.0 && x.kinetics.process != TransformationProcess::none) {
      // F3's m H ξ'(y): ξ' from the closed form at y, not from y', so the
      // DAE stays index 1 (MODEL.md §1.6).
      const double heating_rate = free_heating_rate(x.piece, t, temperature);
      StateRates rates{};
      if (brinson) {
        rates = plant_.brinson_rates(theta, omega, temperature, sigma, xi, y[ix::xi_s], x.kinetics, heating_rate, true);
      } else {
        const BranchValue b = plant_.kinetics().branch(x.kinetics, temperature, sigma);
        rates = plant_.rates(theta, omega, AlgebraicState{sigma, xi, b.dxi_dtau}, x.kinetics, heating_rate, true);
      }
      latent_term = d.wire_mass * p.wire.latent_heat * rates.xi;
    }
    r[2] = d.heat_capacity * yp[ix::temperature] - joule_power(x.piece, t) +
           d.conductance * (temperature - rig.ambient_temperature_c) - latent_term;
  }
  if (brinson) {
    const double xi_s = y[ix::xi_s];
    r[3] = sigma - plant_.brinson_stress(theta, temperature, xi, xi_s).sigma;
    const FractionValues f = brinson->fractions(x.kinetics, temperature, sigma);
    r[4] = xi - f.xi[0];
    r[5] = xi_s - f.xi[1];
  } else {
    r[3] = sigma - plant_.constitutive_stress(theta, temperature, xi);
    r[4] = xi - plant_.kinetics().branch(x.kinetics, temperature, sigma).xi;
  }
  return all_finite(std::span<const double>(r.data(), r.size())) ? EvaluationStatus::ok
                                                                 : EvaluationStatus::recoverable;
}

bool ActuatorDae::provides_jacobian() const {
  return drive_ == ThermalDrive::prescribed_temperature ||
         plant_.parameters().wire.latent_heat == 0.0;
}

EvaluationStatus ActuatorDae::jacobian(const DiscreteState& x, double t, double cj,
                                       std::span<const double> y, std::span<const double> yp,
                                       std::span<double> jac) const {
  (void)t;
  (void)yp;
  const auto& p = plant_.parameters();
  const auto& d = plant_.derived();
  const auto& m = p.material;
  const MechanicalLoad& load = plant_.load();
  const std::size_t n = size_;
  std::fill(jac.begin(), jac.end(), 0.0);
  auto at = [&](std::size_t row, std::size_t col) -> double& { return jac[col * n + row]; };

  at(0, ix::theta) = cj;
  at(0, ix::omega) = -1.0;
  at(1, ix::theta) = load.stiffness;
  at(1, ix::omega) = cj * load.inertia + load.damping;
  at(1, ix::sigma) = -load.transmission * d.wire_area * kPascalPerMegapascal;
  at(2, ix::temperature) =
      drive_ == ThermalDrive::prescribed_temperature ? cj : cj * d.heat_capacity + d.conductance;
  if (const BrinsonKinetics* brinson = plant_.brinson()) {
    // F4 = σ − σ_B1(θ, T, ξ, ξ_S); F5 = ξ − ξ_br(T, σ); F6 = ξ_S − ξ_S,br(T, σ).
    const BrinsonStress s =
        plant_.brinson_stress(y[ix::theta], y[ix::temperature], y[ix::xi], y[ix::xi_s]);
    at(3, ix::theta) = s.d_strain * load.transmission / p.wire.length;
    at(3, ix::temperature) = -s.d_temperature;
    at(3, ix::sigma) = 1.0;
    at(3, ix::xi) = -s.d_xi;
    at(3, ix::xi_s) = -s.d_xi_s;
    const FractionValues f = brinson->fractions(x.kinetics, y[ix::temperature], y[ix::sigma]);
    for (std::size_t i = 0; i < 2; ++i) {
      const std::size_t row = 4 + i;
      at(row, row) = 1.0;
      at(row, ix::temperature) = -f.d_temperature[i];
      at(row, ix::sigma) = -f.d_sigma[i];
    }
    return all_finite(std::span<const double>(jac.data(), jac.size()))
               ? EvaluationStatus::ok
               : EvaluationStatus::recoverable;
  }
  at(3, ix::theta) = m.youngs_modulus_mpa * load.transmission / p.wire.length;
  at(3, ix::temperature) = -m.thermal_coefficient_mpa_per_c;
  at(3, ix::sigma) = 1.0;
  at(3, ix::xi) = -d.omega_mpa;
  at(4, ix::xi) = 1.0;
  if (x.kinetics.process != TransformationProcess::none) {
    // F5 = ξ − ξ_br(T, σ).
    const BranchPartials partials =
        plant_.kinetics().partial_derivatives(x.kinetics, y[ix::temperature], y[ix::sigma]);
    at(4, ix::temperature) = -partials.dxi_dtemperature;
    at(4, ix::sigma) = -partials.dxi_dsigma;
  }
  return all_finite(std::span<const double>(jac.data(), jac.size())) ? EvaluationStatus::ok
                                                                     : EvaluationStatus::recoverable;
}

std::string ActuatorDae::indicator_name(std::size_t i) const {
  return std::string(to_string(active_indicators_.at(i)));
}

EvaluationStatus ActuatorDae::indicators(const DiscreteState& x, double t,
                                         std::span<const double> y, std::span<const double> yp,
                                         std::span<double> g) const {
  (void)yp;
  const IndicatorValues all = all_indicators(x.piece, t, y);
  for (std::size_t i = 0; i < active_indicators_.size(); ++i)
    g[i] = all[static_cast<std::size_t>(active_indicators_[i])];
  // A NaN in a root function makes SUNDIALS' root finder loop forever
  // (ARCHITECTURE.md): refuse it here.
  return all_finite(std::span<const double>(g.data(), g.size())) ? EvaluationStatus::ok
                                                                 : EvaluationStatus::fatal;
}

void ActuatorDae::consistent_rates(const DiscreteState& x, double t, std::span<const double> y,
                                   std::span<double> yp) const {
  if (plant_.brinson()) {
    const StateRates r = plant_.brinson_rates(
        y[ix::theta], y[ix::omega], y[ix::temperature], y[ix::sigma], y[ix::xi], y[ix::xi_s], x.kinetics,
        free_heating_rate(x.piece, t, y[ix::temperature]), drive_ == ThermalDrive::voltage);
    yp[ix::theta] = r.theta;
    yp[ix::omega] = r.omega;
    yp[ix::temperature] = r.temperature;
    yp[ix::sigma] = r.sigma;
    yp[ix::xi] = r.xi;
    yp[ix::xi_s] = r.xi_s;
    return;
  }
  const BranchValue b = plant_.kinetics().branch(x.kinetics, y[ix::temperature], y[ix::sigma]);
  const AlgebraicState a{y[ix::sigma], y[ix::xi], b.dxi_dtau};
  const StateRates r = plant_.rates(y[ix::theta], y[ix::omega], a, x.kinetics,
                                    free_heating_rate(x.piece, t, y[ix::temperature]),
                                    drive_ == ThermalDrive::voltage);
  yp[ix::theta] = r.theta;
  yp[ix::omega] = r.omega;
  yp[ix::temperature] = r.temperature;
  yp[ix::sigma] = r.sigma;
  yp[ix::xi] = r.xi;
}

EvaluationStatus ActuatorDae::complete_state(const DiscreteState& x, double t,
                                             std::span<double> y, std::span<double> yp) const {
  const auto a = plant_.solve_algebraic(y[ix::theta], y[ix::temperature], x.kinetics);
  if (!a || !std::isfinite(y[ix::omega])) return EvaluationStatus::recoverable;
  y[ix::sigma] = a->sigma_mpa;
  y[ix::xi] = a->xi;
  if (size_ > ix::size) y[ix::xi_s] = a->xi_s;
  consistent_rates(x, t, y, yp);
  return all_finite(std::span<const double>(yp.data(), yp.size())) ? EvaluationStatus::ok
                                                                   : EvaluationStatus::recoverable;
}

std::optional<std::string> ActuatorDae::violated_bound(double t, std::span<const double> y) const {
  (void)t;
  return violated_actuator_bound(bounds_, plant_.load(), y[ix::theta], y[ix::omega], y[ix::temperature], y[ix::sigma], y[ix::xi]);
}

DiscreteTransition<ActuatorDiscreteState> ActuatorDae::start(double t0, std::span<double> y,
                                                             std::span<double> yp) const {
  const InitialKinetics& initial = plant_.initial_kinetics();
  const DiscreteState x{initial.state, held_piece_ ? *held_piece_ : input_.piece_at(t0)};
  y[ix::theta] = 0.0;
  y[ix::omega] = 0.0;
  y[ix::temperature] = drive_ == ThermalDrive::prescribed_temperature
                           ? x.piece.value(t0)
                           : plant_.parameters().rig.ambient_temperature_c;
  // The initial phase was chosen at T_0: starting elsewhere would put the
  // run off its own initial equilibrium.
  if (y[ix::temperature] != plant_.initial_temperature_c())
    throw InitialStateMismatch(
        "actuator: the run starts at T = " + format_number(y[ix::temperature]) +
        " degC but the plant's initial state is at T_0 = " +
        format_number(plant_.initial_temperature_c()) + " degC (ActuatorStart)");
  y[ix::xi] = initial.xi;
  if (plant_.brinson()) {
    y[ix::xi_s] = initial.state.xi_s0;
    y[ix::sigma] = plant_.brinson_stress(0.0, y[ix::temperature], initial.xi, initial.state.xi_s0).sigma;
  } else {
    y[ix::sigma] = plant_.constitutive_stress(0.0, y[ix::temperature], initial.xi);
  }
  return reevaluate(x, t0, y, yp, {}, "start");
}

DiscreteTransition<ActuatorDiscreteState> ActuatorDae::begin_segment(const DiscreteState& x_before,
                                                                     double t, std::span<double> y,
                                                                     std::span<double> yp) const {
  DiscreteState x = x_before;
  x.piece = held_piece_ ? *held_piece_ : input_.piece_at(t);
  // A prescribed temperature is reset to its exact value so that no
  // integration error accumulates across segments.
  if (drive_ == ThermalDrive::prescribed_temperature) y[ix::temperature] = x.piece.value(t);
  return reevaluate(x, t, y, yp, {}, "breakpoint");
}

DiscreteTransition<ActuatorDiscreteState> ActuatorDae::handle_event(
    const DiscreteState& x, double t, std::span<double> y, std::span<double> yp,
    std::span<const int> root_directions) const {
  std::string cause;
  const std::vector<Crossing> fired = fired_crossings(active_indicators_, root_directions, cause);
  return reevaluate(x, t, y, yp, fired, cause);
}

DiscreteTransition<ActuatorDiscreteState> ActuatorDae::reevaluate(
    const DiscreteState& x, double t, std::span<double> y, std::span<double> yp,
    std::span<const Crossing> fired, std::string cause) const {
  const auto& kinetics = plant_.kinetics();
  const double temperature = y[ix::temperature];
  // Project onto the algebraic constraints of the state before the change:
  // an interpolated (σ, ξ) carries the integration error, and a fraction a
  // hair below 0 would otherwise become the held ξ. A solve that fails (a
  // state that is not finite) leaves nothing to re-evaluate: the run stops,
  // with the kinetics state it had.
  auto failed_solve = [&](const char* when) {
    DiscreteUpdate u;
    u.failure = std::string("the algebraic solve for sigma and xi failed ") + when +
                " (" + plant_.load().coordinate_name + " = " + format_number(y[ix::theta]) + " " +
                plant_.load().coordinate_unit + ", T = " +
                format_number(temperature) + " degC)";
    return DiscreteTransition<DiscreteState>{std::move(u), x};
  };
  const auto projected = plant_.solve_algebraic(y[ix::theta], temperature, x.kinetics);
  if (!projected) return failed_solve("before the re-evaluation");
  y[ix::sigma] = projected->sigma_mpa;
  y[ix::xi] = projected->xi;
  if (size_ > ix::size) y[ix::xi_s] = projected->xi_s;
  const double xi_before = y[ix::xi];
  const IndicatorValues g = all_indicators(x.piece, t, y);
  DiscreteState after = x;
  after.kinetics = kinetics.reevaluate(x.kinetics, g, fired, xi_before, temperature, y[ix::sigma]);

  // Re-solve the algebraic pair with the (possibly new) branch: for
  // `modified` this reproduces ξ to round-off, for `original` it is the jump.
  const auto solved = plant_.solve_algebraic(y[ix::theta], temperature, after.kinetics);
  if (!solved) return failed_solve("with the new process");
  y[ix::sigma] = solved->sigma_mpa;
  y[ix::xi] = solved->xi;
  if (size_ > ix::size) y[ix::xi_s] = solved->xi_s;
  consistent_rates(after, t, y, yp);

  DiscreteUpdate u = note_reevaluation(t, std::move(cause), x.kinetics, after.kinetics, xi_before,
                                       y[ix::xi], active_memory(after.kinetics));
  return {std::move(u), after};
}

DiscreteUpdate ActuatorDae::apply(DiscreteTransition<DiscreteState> transition) {
  x_ = transition.state;
  return std::move(transition.update);
}

}  // namespace smasim::models
