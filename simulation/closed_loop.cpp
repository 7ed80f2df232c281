#include "simulation/closed_loop.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "controllers/inner_temperature_loop.h"
#include "controllers/proportional.h"
#include "controllers/relay.h"
#include "controllers/smcte.h"
#include "controllers/tdc.h"
#include "models/wire_actuator.h"
#include "simulation/integrator_choice.h"

namespace smasim::simulation {

namespace {
constexpr double kDegreesPerRadian = 180.0 / std::numbers::pi;
}

std::string_view to_string(ControlLaw law) {
  switch (law) {
    case ControlLaw::tdc: return "tdc";
    case ControlLaw::smcte: return "smcte";
    case ControlLaw::smcte_bl: return "smcte_bl";
    case ControlLaw::relay: return "relay";
    case ControlLaw::pid_zn: return "pid_zn";
    case ControlLaw::pid_tdc: return "pid_tdc";
    case ControlLaw::proportional: return "proportional";
  }
  return "?";
}

double loop_reference(const ClosedLoopSettings& s, LoopOutput output) {
  return output == LoopOutput::angle_deg ? s.reference_deg : s.reference_m;
}

ControlLaw control_law_from_string(std::string_view name) {
  for (ControlLaw law : {ControlLaw::tdc, ControlLaw::smcte, ControlLaw::smcte_bl, ControlLaw::relay,
                         ControlLaw::pid_zn, ControlLaw::pid_tdc, ControlLaw::proportional})
    if (to_string(law) == name) return law;
  throw std::invalid_argument("unknown control law \"" + std::string(name) + "\"");
}

std::unique_ptr<controllers::SampledController> make_controller(const ClosedLoopSettings& s,
                                                                double u_max) {
  const controllers::SamplingOptions sampling{.period_s = s.period_s, .u_min = 0.0, .u_max = u_max};
  if (s.custom_controller) return s.custom_controller(sampling);
  const ControllerGains& g = s.gains;
  using namespace controllers;
  switch (s.law) {
    case ControlLaw::tdc:
      return std::make_unique<Tdc>(TdcOptions{.b_hat = g.b_hat, .zeta = g.zeta, .omega_n = g.omega_n,
                                              .sampling = sampling});
    case ControlLaw::smcte:
    case ControlLaw::smcte_bl: {
      // Paper §4.2: SMCTE tuned by comparison with TDC through Eq. 17.
      const SmcteGains sg = smcte_gains_from_tdc(g.zeta, g.omega_n, g.phi);
      return std::make_unique<Smcte>(SmcteOptions{.b_hat = g.b_hat, .lambda = sg.lambda, .k = sg.k,
                                                  .phi = sg.phi,
                                                  .boundary_layer = s.law == ControlLaw::smcte_bl,
                                                  .sampling = sampling});
    }
    case ControlLaw::relay: {
      const SmcteGains sg = smcte_gains_from_tdc(g.zeta, g.omega_n, g.phi);
      return std::make_unique<Relay>(
          RelayOptions{.b_hat = g.b_hat, .lambda = sg.lambda, .k = sg.k, .sampling = sampling});
    }
    case ControlLaw::pid_tdc:
      return std::make_unique<Pid>(PidOptions{.gains = pid_tdc_gains(g.b_hat, g.zeta, g.omega_n, s.period_s),
                                              .form = s.pid_form, .label = "pid_tdc",
                                              .sampling = sampling});
    case ControlLaw::pid_zn:
      return std::make_unique<Pid>(PidOptions{.gains = g.ziegler_nichols, .form = PidForm::parallel,
                                              .label = "pid_zn", .sampling = sampling});
    case ControlLaw::proportional:
      return std::make_unique<Proportional>(
          ProportionalOptions{.gain = g.proportional_gain, .sampling = sampling});
  }
  throw std::invalid_argument("unknown control law");
}

ClosedLoopParts make_closed_loop_parts(const models::PlantParameters& p, const ClosedLoopSettings& s) {
  const models::DerivedQuantities d = models::derive(p);
  // MODEL.md §2: u ∈ [0, T_max − T_i], T_i the initial (ambient) temperature.
  const double u_max = d.max_temperature_c - p.rig.ambient_temperature_c;
  controllers::InnerLoopOptions inner_options = controllers::default_inner_loop(
      d.heat_capacity, d.conductance, p.rig.ambient_temperature_c, d.electrical_resistance,
      p.rig.max_voltage, s.period_s);
  inner_options.anti_windup = s.anti_windup;
  const LoopOutput output = loop_output(p.load.kind);
  if (output == LoopOutput::displacement_m) {
    if (!(s.reference_m != 0) || !std::isfinite(s.reference_m))
      throw std::invalid_argument("the reference_m of a closed loop on a linear load must be a non-zero "
                                  "finite displacement [m]");
    // K_u is searched from 0.5 °C/deg with the angle sensor's swing rule.
    if (s.law == ControlLaw::pid_zn)
      throw std::invalid_argument("pid_zn's ultimate-gain search is set up for the rotary load's angle "
                                  "(simulation/ziegler_nichols.h); on a linear load use tdc, smcte, "
                                  "smcte_bl, relay or pid_tdc");
  }
  // Laws written outside the library take no gains.
  if (!s.custom_controller && s.gains.output != output) {
    const bool angle = output == LoopOutput::angle_deg;
    throw std::invalid_argument(std::string("the controller gains are per ") + (angle ? "metre" : "degree") +
                                " but the load (" + models::to_string(p.load.kind) + ") is controlled in " +
                                (angle ? "degrees" : "metres") + ": use a gain file with [tdc] " +
                                (angle ? "b_hat and [smcte] phi" : "b_hat_m and [smcte] phi_m"));
  }
  return {.controller = make_controller(s, u_max),
          .sensor = controllers::AngleSensor(s.sensor),
          .position_sensor = controllers::PositionSensor(s.position_sensor),
          .inner = controllers::InnerTemperatureLoop(inner_options),
          .u_max = u_max};
}

namespace {

/// The loop with its rows given to `rows`; fills everything of `out` but the rows.
void run_closed_loop(const models::PlantParameters& p, models::KineticsVariant variant,
                     const ClosedLoopSettings& s, RowSink& rows, ClosedLoopResult& out) {
  namespace ix = models::actuator_index;
  const models::WireActuator plant(p, variant, {.phase = s.initial_phase});
  const LoopOutput output = loop_output(p.load.kind);
  const double reference = loop_reference(s, output);
  models::ActuatorDae system = models::ActuatorDae::with_held_voltage(plant);
  solver::HybridContext<models::ActuatorDae> context;  // the run's discrete state

  const double initial_temperature = p.rig.ambient_temperature_c;
  ClosedLoopParts parts = make_closed_loop_parts(p, s);
  out.u_max = parts.u_max;
  const auto& controller = parts.controller;
  controllers::AngleSensor& sensor = parts.sensor;
  controllers::PositionSensor& position_sensor = parts.position_sensor;
  controllers::InnerTemperatureLoop& inner = parts.inner;
  // MODEL.md §4 on every sample, decimated or not, without keeping them.
  StepMetricsAccumulator measured_metrics(reference), true_metrics(reference);

  auto on_sample = [&](double t, std::span<const double> y) {
    // The output in the loop's unit: θ [deg], or a linear load's x [m]
    // (the DAE's coordinate q, models/load.h).
    const bool angle = output == LoopOutput::angle_deg;
    const double y_true = angle ? y[ix::theta] * kDegreesPerRadian : y[ix::theta];
    const double measured = angle ? sensor.measure(y_true) : position_sensor.measure(y_true);
    const double u = controller->update(measured, reference);
    // The wire temperature is taken as measured (paper Fig. 5: the inner
    // loop closes on temperature).
    const double voltage = inner.voltage(initial_temperature + u, y[ix::temperature]);
    system.hold_input({t, voltage, 0.0});
    measured_metrics.add(t, reference - measured, u);
    true_metrics.add(t, reference - y_true, u);
    rows.sample_row({.t = t,
                     .theta_true_deg = y_true,
                     .measured_deg = measured,
                     .u = u,
                     .voltage = voltage,
                     .temperature_c = y[ix::temperature]});
  };

  SimulationResult& r = out.trajectory;
  r.variant = variant;
  r.kind = ScenarioKind::actuator;
  r.drive = models::ThermalDrive::voltage;
  r.load = p.load.kind;
  r.initial_phase = s.initial_phase;
  r.initial = plant.initial_kinetics();
  r.output_every = s.output_every;
  // Brinson: the state has ξ_S (models::actuator_state_size).
  const bool two_fractions = has_stress_induced_fraction(p, variant);
  auto observe = [&](double t, std::span<const double> y, std::span<const double>,
                     const models::KineticsState& k, solver::RowKind kind) {
    rows.trajectory_row({.t = t,
                         .theta = y[ix::theta],
                         .omega = y[ix::omega],
                         .temperature = y[ix::temperature],
                         .sigma = y[ix::sigma],
                         .xi = y[ix::xi],
                         .xi_s = two_fractions ? y[ix::xi_s] : 0.0,
                         .voltage = system.input_value(context.x, t),
                         .process = static_cast<int>(k.process),
                         .memory = models::active_memory(k),
                         .kind = kind});
  };

  // The scenario's integrator (simulation/integrator_choice.h). Every sample
  // is a stop and a re-initialisation (the held voltage changes there).
  auto run = with_integrator(system, context, s.solver, [&](auto& integrator) {
    return solver::run_hybrid(system, context, integrator,
                              {.t_start = 0.0, .t_end = s.t_end_s, .output_interval = s.period_s,
                               .sample_period = s.period_s, .chattering = s.chattering,
                               .max_evaluations = s.solver.max_evaluations},
                              observe, on_sample);
  });
  r.driver = run;
  r.changes = std::move(run.events);
  out.measured_metrics = measured_metrics.result();
  out.true_metrics = true_metrics.result();
}

/// Keeps the rows in a ClosedLoopResult.
class KeptLoopRows final : public RowSink {
 public:
  KeptLoopRows(ClosedLoopResult& r, const TrajectoryChannels& channels) : r_(r), channels_(channels) {}
  void trajectory_row(const TrajectoryRow& row) override { r_.trajectory.append(row, channels_); }
  void sample_row(const SampleRow& row) override {
    r_.t_sample.push_back(row.t);
    r_.theta_true_deg.push_back(row.theta_true_deg);
    r_.measured_deg.push_back(row.measured_deg);
    r_.u.push_back(row.u);
    r_.voltage.push_back(row.voltage);
    r_.temperature_c.push_back(row.temperature_c);
  }

 private:
  ClosedLoopResult& r_;
  TrajectoryChannels channels_;
};

}  // namespace

TrajectoryChannels closed_loop_channels(models::LoadKind load, bool stress_induced_fraction) {
  return {.mechanics = true, .voltage = true, .xi_s = stress_induced_fraction, .load = load};
}

ClosedLoopResult simulate_closed_loop(const models::PlantParameters& p,
                                      models::KineticsVariant variant,
                                      const ClosedLoopSettings& s) {
  ClosedLoopResult out;
  KeptLoopRows kept(out, closed_loop_channels(p.load.kind, has_stress_induced_fraction(p, variant)));
  DecimatingSink rows(kept, s.output_every);
  run_closed_loop(p, variant, s, rows, out);
  rows.close();
  return out;
}

ClosedLoopResult simulate_closed_loop(const models::PlantParameters& p, models::KineticsVariant variant,
                                      const ClosedLoopSettings& s, RowSink& rows) {
  ClosedLoopResult out;
  run_closed_loop(p, variant, s, rows, out);
  return out;
}

std::vector<ChannelLayout> sample_layout(models::LoadKind load) {
  if (loop_output(load) == LoopOutput::displacement_m)
    return {{"t_sample", "s", true},   {"x_sample", "m", true},
            {"measured", "m", true},   {"u", "degC (temperature increment)", true},
            {"V_sample", "V", true},   {"T_sample", "degC", true},
            {"reference", "m", true}};
  return {{"t_sample", "s", true},        {"theta_sample_deg", "deg", true},
          {"measured", "deg", true},      {"u", "degC (temperature increment)", true},
          {"V_sample", "V", true},        {"T_sample", "degC", true},
          {"reference", "deg", true}};
}

void sample_values(const SampleRow& row, double reference_deg, std::vector<double>& out) {
  out.assign({row.t, row.theta_true_deg, row.measured_deg, row.u, row.voltage, row.temperature_c, reference_deg});
}

io::RunRecord to_record(const ClosedLoopResult& r, const ClosedLoopSettings& s,
                        const std::string& group_path) {
  io::RunRecord rec = to_record(r.trajectory, group_path);
  const LoopOutput output = loop_output(r.trajectory.load);
  const bool angle = output == LoopOutput::angle_deg;
  const std::string unit = output_unit(output);
  rec.channels.push_back({"t_sample", "s", r.t_sample});
  rec.channels.push_back({angle ? "theta_sample_deg" : "x_sample", unit, r.theta_true_deg});
  rec.channels.push_back({"measured", unit, r.measured_deg});
  rec.channels.push_back({"u", "degC (temperature increment)", r.u});
  rec.channels.push_back({"V_sample", "V", r.voltage});
  rec.channels.push_back({"T_sample", "degC", r.temperature_c});
  rec.channels.push_back(
      {"reference", unit, std::vector<double>(r.t_sample.size(), loop_reference(s, output))});
  add_closed_loop_details(r, s, rec);
  return rec;
}

void add_closed_loop_details(const ClosedLoopResult& r, const ClosedLoopSettings& s, io::RunRecord& rec) {
  // MODEL.md §4's metrics in the loop's unit (deg, or m on a linear load).
  const std::string unit = output_unit(loop_output(r.trajectory.load));
  auto add = [&rec, &unit](const std::string& prefix, const StepMetrics& m) {
    rec.metrics.push_back({prefix + "t_settle", m.settled ? m.t_settle_s : INFINITY, "s"});
    rec.metrics.push_back({prefix + "mean_error", m.mean_error_deg, unit});
    rec.metrics.push_back({prefix + "delta_error", m.delta_error_deg, unit});
    rec.metrics.push_back({prefix + "delta_error_dot", m.delta_error_dot_deg_per_s, unit + "/s"});
    rec.metrics.push_back({prefix + "chattering", static_cast<double>(m.chattering), "1"});
  };
  add("", r.measured_metrics);
  add("true_", r.true_metrics);
  rec.attributes["controller"] = std::string(to_string(s.law));
  rec.attributes["sensor_seed"] = std::to_string(s.sensor.seed);
  rec.attributes["anti_windup"] = s.anti_windup ? "on" : "off";
}

}  // namespace smasim::simulation
