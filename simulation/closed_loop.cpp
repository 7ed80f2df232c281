#include "simulation/closed_loop.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "controllers/inner_temperature_loop.h"
#include "controllers/proportional.h"
#include "controllers/relay.h"
#include "controllers/smcte.h"
#include "controllers/tdc.h"
#include "models/rotary_actuator.h"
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
  return {.controller = make_controller(s, u_max),
          .sensor = controllers::AngleSensor(s.sensor),
          .inner = controllers::InnerTemperatureLoop(inner_options),
          .u_max = u_max};
}

namespace {

/// The loop with its rows given to `rows`; fills everything of `out` but the rows.
void run_closed_loop(const models::PlantParameters& p, models::KineticsVariant variant,
                     const ClosedLoopSettings& s, RowSink& rows, ClosedLoopResult& out) {
  namespace ix = models::actuator_index;
  const models::RotaryActuator plant(p, variant, {.phase = s.initial_phase});
  models::ActuatorDae system = models::ActuatorDae::with_held_voltage(plant);
  solver::HybridContext<models::ActuatorDae> context;  // the run's discrete state

  const double initial_temperature = p.rig.ambient_temperature_c;
  ClosedLoopParts parts = make_closed_loop_parts(p, s);
  out.u_max = parts.u_max;
  const auto& controller = parts.controller;
  controllers::AngleSensor& sensor = parts.sensor;
  controllers::InnerTemperatureLoop& inner = parts.inner;
  // MODEL.md §4 on every sample, decimated or not, without keeping them.
  StepMetricsAccumulator measured_metrics(s.reference_deg), true_metrics(s.reference_deg);

  auto on_sample = [&](double t, std::span<const double> y) {
    const double theta_deg = y[ix::theta] * kDegreesPerRadian;
    const double measured = sensor.measure(theta_deg);
    const double u = controller->update(measured, s.reference_deg);
    // The wire temperature is taken as measured (paper Fig. 5: the inner
    // loop closes on temperature).
    const double voltage = inner.voltage(initial_temperature + u, y[ix::temperature]);
    system.hold_input({t, voltage, 0.0});
    measured_metrics.add(t, s.reference_deg - measured, u);
    true_metrics.add(t, s.reference_deg - theta_deg, u);
    rows.sample_row({.t = t,
                     .theta_true_deg = theta_deg,
                     .measured_deg = measured,
                     .u = u,
                     .voltage = voltage,
                     .temperature_c = y[ix::temperature]});
  };

  SimulationResult& r = out.trajectory;
  r.variant = variant;
  r.kind = ScenarioKind::actuator;
  r.drive = models::ThermalDrive::voltage;
  r.initial_phase = s.initial_phase;
  r.initial = plant.initial_kinetics();
  r.output_every = s.output_every;
  auto observe = [&](double t, std::span<const double> y, std::span<const double>,
                     const models::KineticsState& k, solver::RowKind kind) {
    rows.trajectory_row({.t = t,
                         .theta = y[ix::theta],
                         .omega = y[ix::omega],
                         .temperature = y[ix::temperature],
                         .sigma = y[ix::sigma],
                         .xi = y[ix::xi],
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
  explicit KeptLoopRows(ClosedLoopResult& r) : r_(r), channels_(closed_loop_channels()) {}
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

TrajectoryChannels closed_loop_channels() { return {.mechanics = true, .voltage = true}; }

ClosedLoopResult simulate_closed_loop(const models::PlantParameters& p,
                                      models::KineticsVariant variant,
                                      const ClosedLoopSettings& s) {
  ClosedLoopResult out;
  KeptLoopRows kept(out);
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

std::vector<ChannelLayout> sample_layout() {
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
  rec.channels.push_back({"t_sample", "s", r.t_sample});
  rec.channels.push_back({"theta_sample_deg", "deg", r.theta_true_deg});
  rec.channels.push_back({"measured", "deg", r.measured_deg});
  rec.channels.push_back({"u", "degC (temperature increment)", r.u});
  rec.channels.push_back({"V_sample", "V", r.voltage});
  rec.channels.push_back({"T_sample", "degC", r.temperature_c});
  rec.channels.push_back({"reference", "deg", std::vector<double>(r.t_sample.size(), s.reference_deg)});
  add_closed_loop_details(r, s, rec);
  return rec;
}

void add_closed_loop_details(const ClosedLoopResult& r, const ClosedLoopSettings& s, io::RunRecord& rec) {
  auto add = [&rec](const std::string& prefix, const StepMetrics& m) {
    rec.metrics.push_back({prefix + "t_settle", m.settled ? m.t_settle_s : INFINITY, "s"});
    rec.metrics.push_back({prefix + "mean_error", m.mean_error_deg, "deg"});
    rec.metrics.push_back({prefix + "delta_error", m.delta_error_deg, "deg"});
    rec.metrics.push_back({prefix + "delta_error_dot", m.delta_error_dot_deg_per_s, "deg/s"});
    rec.metrics.push_back({prefix + "chattering", static_cast<double>(m.chattering), "1"});
  };
  add("", r.measured_metrics);
  add("true_", r.true_metrics);
  rec.attributes["controller"] = std::string(to_string(s.law));
  rec.attributes["sensor_seed"] = std::to_string(s.sensor.seed);
  rec.attributes["anti_windup"] = s.anti_windup ? "on" : "off";
}

}  // namespace smasim::simulation
