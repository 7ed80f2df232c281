#include "models/material_point.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "models/number_format.h"

namespace smasim::models {

namespace ix = material_point_index;

MaterialPointDae::MaterialPointDae(const PlantParameters& p, KineticsVariant variant,
                                   InputProfile temperature_c, InputProfile sigma_mpa,
                                   InitialPhase initial_phase)
    : MaterialPointDae(p, make_kinetics(p.material, variant), std::move(temperature_c),
                       std::move(sigma_mpa), initial_phase) {}

MaterialPointDae::MaterialPointDae(const PlantParameters& p,
                                   std::shared_ptr<const Kinetics> kinetics,
                                   InputProfile temperature_c, InputProfile sigma_mpa,
                                   InitialPhase initial_phase)
    : p_(p),
      kinetics_(std::move(kinetics)),
      temperature_(std::move(temperature_c)),
      sigma_(std::move(sigma_mpa)),
      bounds_(material_point_bounds(temperature_, sigma_)),
      x_{KineticsState{}, temperature_.piece_at(0.0), sigma_.piece_at(0.0)},
      initial_phase_(initial_phase),
      brinson_(dynamic_cast<const BrinsonKinetics*>(kinetics_.get())),
      size_(material_point_state_size(*kinetics_)) {
  if (kinetics_->fraction_count() == 2 && !brinson_)
    throw std::invalid_argument("MaterialPointDae: a two-fraction kinetics law other than "
                                "Brinson's has no constitutive law here (models/kinetics.h)");
  for (const IndicatorId id : kinetics_->indicator_set()) {
    const bool rate = id == IndicatorId::austenite_direction ||
                      id == IndicatorId::martensite_direction ||
                      id == IndicatorId::free_heating_rate ||
                      id == IndicatorId::detwinning_direction;
    if (!rate) active_indicators_.push_back(id);
  }
}

void MaterialPointDae::differential_ids(std::span<double> ids) const {
  ids[ix::temperature] = ids[ix::sigma] = 1.0;
  ids[ix::xi] = 0.0;
  if (size_ > ix::size) ids[ix::xi_s] = 0.0;
}

EvaluationStatus MaterialPointDae::residual(const DiscreteState& x, double t, std::span<const double> y,
                                            std::span<const double> yp,
                                            std::span<double> r) const {
  (void)t;
  r[0] = yp[ix::temperature] - x.temperature.slope;
  r[1] = yp[ix::sigma] - x.sigma.slope;
  if (brinson_) {
    const FractionValues f = brinson_->fractions(x.kinetics, y[ix::temperature], y[ix::sigma]);
    r[2] = y[ix::xi] - f.xi[0];
    r[3] = y[ix::xi_s] - f.xi[1];
  } else {
    r[2] = y[ix::xi] - kinetics_->branch(x.kinetics, y[ix::temperature], y[ix::sigma]).xi;
  }
  return std::all_of(r.begin(), r.end(), [](double v) { return std::isfinite(v); })
             ? EvaluationStatus::ok
             : EvaluationStatus::recoverable;
}

EvaluationStatus MaterialPointDae::jacobian(const DiscreteState& x, double t, double cj,
                                            std::span<const double> y,
                                            std::span<const double> yp,
                                            std::span<double> jac) const {
  (void)t;
  (void)yp;
  const std::size_t n = size_;
  std::fill(jac.begin(), jac.end(), 0.0);
  auto at = [&](std::size_t row, std::size_t col) -> double& { return jac[col * n + row]; };
  at(0, ix::temperature) = cj;
  at(1, ix::sigma) = cj;
  if (brinson_) {
    const FractionValues f = brinson_->fractions(x.kinetics, y[ix::temperature], y[ix::sigma]);
    for (std::size_t i = 0; i < 2; ++i) {
      at(ix::xi + i, ix::xi + i) = 1.0;
      at(ix::xi + i, ix::temperature) = -f.d_temperature[i];
      at(ix::xi + i, ix::sigma) = -f.d_sigma[i];
    }
    return EvaluationStatus::ok;
  }
  at(2, ix::xi) = 1.0;
  if (x.kinetics.process != TransformationProcess::none) {
    const BranchPartials partials =
        kinetics_->partial_derivatives(x.kinetics, y[ix::temperature], y[ix::sigma]);
    at(2, ix::temperature) = -partials.dxi_dtemperature;
    at(2, ix::sigma) = -partials.dxi_dsigma;
  }
  return EvaluationStatus::ok;
}

std::string MaterialPointDae::indicator_name(std::size_t i) const {
  return std::string(to_string(active_indicators_.at(i)));
}

IndicatorValues MaterialPointDae::all_indicators(const DiscreteState& x,
                                                 std::span<const double> y) const {
  const auto& m = p_.material;
  const double tau_a = kinetics_->tau_austenite(y[ix::temperature], y[ix::sigma]);
  const double tau_m = kinetics_->tau_martensite(y[ix::temperature], y[ix::sigma]);
  const double dT = x.temperature.slope, dsigma = x.sigma.slope;
  // MODEL.md §2: with no mechanics the direction indicators are the exact
  // rates of the effective temperatures.
  IndicatorValues g{tau_a - m.austenite_start_c,
                    tau_a - m.austenite_finish_c,
                    tau_m - m.martensite_start_c,
                    tau_m - m.martensite_finish_c,
                    dT - dsigma / m.stress_influence_a_mpa_per_c,
                    dT - dsigma / m.stress_influence_m_mpa_per_c,
                    dT};
  if (brinson_) {
    const double temperature = y[ix::temperature];
    const double sigma_eff = brinson_->effective_stress(temperature, y[ix::sigma]);
    const double above_ms = temperature > m.martensite_start_c ? 1.0 : 0.0;
    g[static_cast<std::size_t>(IndicatorId::detwinning_start)] =
        sigma_eff - m.brinson.critical_stress_start_mpa;
    g[static_cast<std::size_t>(IndicatorId::detwinning_finish)] =
        sigma_eff - m.brinson.critical_stress_finish_mpa;
    g[static_cast<std::size_t>(IndicatorId::twinning_start)] = temperature - m.martensite_start_c;
    g[static_cast<std::size_t>(IndicatorId::twinning_finish)] = temperature - m.martensite_finish_c;
    g[static_cast<std::size_t>(IndicatorId::detwinning_direction)] =
        dsigma - above_ms * m.stress_influence_m_mpa_per_c * dT;
  }
  return g;
}

EvaluationStatus MaterialPointDae::indicators(const DiscreteState& x, double t,
                                              std::span<const double> y,
                                              std::span<const double> yp,
                                              std::span<double> g) const {
  (void)t;
  (void)yp;
  const IndicatorValues all = all_indicators(x, y);
  for (std::size_t i = 0; i < active_indicators_.size(); ++i)
    g[i] = all[static_cast<std::size_t>(active_indicators_[i])];
  return std::all_of(g.begin(), g.end(), [](double v) { return std::isfinite(v); })
             ? EvaluationStatus::ok
             : EvaluationStatus::fatal;
}

DiscreteTransition<MaterialPointDiscreteState> MaterialPointDae::start(double t0,
                                                                       std::span<double> y,
                                                                       std::span<double> yp) const {
  const DiscreteState x0{KineticsState{}, temperature_.piece_at(t0), sigma_.piece_at(t0)};
  y[ix::temperature] = x0.temperature.value(t0);
  y[ix::sigma] = x0.sigma.value(t0);
  const InitialKinetics initial = initial_kinetics_at(t0);
  const DiscreteState x{initial.state, x0.temperature, x0.sigma};
  y[ix::xi] = initial.xi;
  if (size_ > ix::size) y[ix::xi_s] = initial.state.xi_s0;
  return reevaluate(x, t0, y, yp, {}, "start");
}

InitialKinetics MaterialPointDae::initial_kinetics_at(double t0) const {
  return kinetics_->initial_kinetics(temperature_.piece_at(t0).value(t0),
                                     sigma_.piece_at(t0).value(t0), initial_phase_);
}

DiscreteUpdate MaterialPointDae::initial_state(double t0, std::span<double> y, std::span<double> yp) {
  auto transition = start(t0, y, yp);
  initial_ = initial_kinetics_at(t0);
  return apply(std::move(transition));
}

DiscreteTransition<MaterialPointDiscreteState> MaterialPointDae::begin_segment(
    const DiscreteState& x_before, double t, std::span<double> y, std::span<double> yp) const {
  DiscreteState x = x_before;
  x.temperature = temperature_.piece_at(t);
  x.sigma = sigma_.piece_at(t);
  y[ix::temperature] = x.temperature.value(t);
  y[ix::sigma] = x.sigma.value(t);
  return reevaluate(x, t, y, yp, {}, "breakpoint");
}

DiscreteTransition<MaterialPointDiscreteState> MaterialPointDae::handle_event(
    const DiscreteState& x, double t, std::span<double> y, std::span<double> yp,
    std::span<const int> root_directions) const {
  std::string cause;
  const std::vector<Crossing> fired = fired_crossings(active_indicators_, root_directions, cause);
  return reevaluate(x, t, y, yp, fired, cause);
}

DiscreteUpdate MaterialPointDae::apply(DiscreteTransition<DiscreteState> transition) {
  x_ = transition.state;
  return std::move(transition.update);
}

EvaluationStatus MaterialPointDae::complete_state(const DiscreteState& x, double t,
                                                  std::span<double> y,
                                                  std::span<double> yp) const {
  (void)t;
  if (!std::isfinite(y[ix::temperature]) || !std::isfinite(y[ix::sigma]))
    return EvaluationStatus::recoverable;
  if (brinson_) {
    const FractionValues f = brinson_->fractions(x.kinetics, y[ix::temperature], y[ix::sigma]);
    const double dT = x.temperature.slope, dsigma = x.sigma.slope;
    yp[ix::temperature] = dT;
    yp[ix::sigma] = dsigma;
    for (std::size_t i = 0; i < 2; ++i) {
      y[ix::xi + i] = f.xi[i];
      yp[ix::xi + i] = f.d_temperature[i] * dT + f.d_sigma[i] * dsigma;
    }
    return EvaluationStatus::ok;
  }
  const BranchValue b = kinetics_->branch(x.kinetics, y[ix::temperature], y[ix::sigma]);
  y[ix::xi] = b.xi;
  yp[ix::temperature] = x.temperature.slope;
  yp[ix::sigma] = x.sigma.slope;
  yp[ix::xi] = x.kinetics.process == TransformationProcess::none
                   ? 0.0
                   : b.dxi_dtau * (x.temperature.slope -
                                   x.sigma.slope / kinetics_->stress_influence(x.kinetics.process));
  return EvaluationStatus::ok;
}

std::optional<std::string> MaterialPointDae::violated_bound(double t,
                                                           std::span<const double> y) const {
  (void)t;
  return violated_material_point_bound(bounds_, y[ix::temperature], y[ix::sigma], y[ix::xi]);
}

double MaterialPointDae::next_breakpoint(double t) const {
  return std::min(temperature_.next_breakpoint(t), sigma_.next_breakpoint(t));
}

double MaterialPointDae::strain(double temperature_c, double sigma_mpa, double xi,
                                double xi_s) const {
  if (!brinson_) return strain(temperature_c, sigma_mpa, xi);
  const BrinsonReference reference{p_.rig.preload_stress_mpa, p_.rig.ambient_temperature_c, 1.0, 1.0};
  return brinson_->strain_change(reference, sigma_mpa, temperature_c, xi, xi_s);
}

double MaterialPointDae::strain(const DiscreteState& x, double temperature_c, double sigma_mpa,
                                double xi) const {
  if (brinson_)
    return strain(temperature_c, sigma_mpa, xi,
                  brinson_->stress_induced_fraction(x.kinetics, temperature_c, sigma_mpa));
  const auto& m = p_.material;
  const double omega = -m.max_recoverable_strain * m.youngs_modulus_mpa;
  return (sigma_mpa - p_.rig.preload_stress_mpa - omega * (xi - 1.0) -
          m.thermal_coefficient_mpa_per_c * (temperature_c - p_.rig.ambient_temperature_c)) /
         m.youngs_modulus_mpa;
}

DiscreteTransition<MaterialPointDiscreteState> MaterialPointDae::reevaluate(
    const DiscreteState& x, double t, std::span<double> y, std::span<double> yp,
    std::span<const Crossing> fired, std::string cause) const {
  const double temperature = y[ix::temperature], sigma = y[ix::sigma];
  // ξ from the closed form of the state before the change, not the
  // solver's interpolated value (see ActuatorDae::reevaluate).
  const double xi_before = kinetics_->branch(x.kinetics, temperature, sigma).xi;
  DiscreteState after = x;
  after.kinetics =
      kinetics_->reevaluate(x.kinetics, all_indicators(x, y), fired, xi_before, temperature, sigma);
  if (complete_state(after, t, y, yp) != EvaluationStatus::ok) {
    // T or σ not finite: there is no consistent state to go on from (the
    // kinetics state stays what it was).
    DiscreteUpdate u;
    u.failure = "the closed form for xi failed (T = " + format_number(temperature) +
                " degC, sigma = " + format_number(sigma) + " MPa)";
    return {std::move(u), x};
  }
  DiscreteUpdate u = note_reevaluation(t, std::move(cause), x.kinetics, after.kinetics, xi_before,
                                       y[ix::xi], active_memory(after.kinetics));
  return {std::move(u), after};
}

}  // namespace smasim::models
