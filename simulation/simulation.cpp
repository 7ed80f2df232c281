#include "simulation/simulation.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "io/toml_support.h"
#include "models/material_point.h"
#include "models/rotary_actuator.h"
#include "simulation/integrator_choice.h"
#include "simulation/provenance.h"

namespace smasim::simulation {

namespace {

solver::DriverOptions driver_options(const Scenario& s) {
  return {.t_start = 0.0,
          .t_end = s.t_end_s,
          .output_interval = s.output_interval_s,
          .sample_period = 0.0,
          .chattering = s.chattering,
          .max_evaluations = s.solver.max_evaluations};
}

/// The scenario's integrator (simulation/integrator_choice.h) on the DAE
/// (ida) or on the reduced ODE (cvode, rk4, dopri5), all through the same
/// hybrid driver.
template <class System, class Record>
solver::DriverResult integrate(System& system, const Scenario& scenario, Record&& record) {
  return with_integrator(system, scenario.solver, [&](auto& integrator) {
    return solver::run_hybrid(system, integrator, driver_options(scenario), record);
  });
}

}  // namespace

void SimulationResult::append_row(double time, double temperature_c, double sigma_mpa,
                                  double martensite_fraction, const models::KineticsState& k,
                                  solver::RowKind kind) {
  t.push_back(time);
  temperature.push_back(temperature_c);
  sigma.push_back(sigma_mpa);
  xi.push_back(martensite_fraction);
  process.push_back(static_cast<int>(k.process));
  memory.push_back(models::active_memory(k));
  row_kind.push_back(static_cast<int>(kind));
}

void SimulationResult::append_actuator_row(double time, std::span<const double> y,
                                           const models::KineticsState& k, solver::RowKind kind) {
  namespace ix = models::actuator_index;
  append_row(time, y[ix::temperature], y[ix::sigma], y[ix::xi], k, kind);
  theta.push_back(y[ix::theta]);
  omega.push_back(y[ix::omega]);
}

SimulationResult simulate(const Scenario& scenario, models::KineticsVariant variant) {
  SimulationResult r;
  r.variant = variant;
  r.kind = scenario.kind;
  r.drive = scenario.drive;
  r.initial_phase = scenario.initial;
  if (scenario.kind == ScenarioKind::material_point) {
    namespace ix = models::material_point_index;
    models::MaterialPointDae system(scenario.parameters, variant, scenario.temperature_c,
                                    scenario.sigma_mpa, scenario.initial);
    r.driver = integrate(system, scenario,
                         [&](double t, std::span<const double> y, std::span<const double>,
                             const models::KineticsState& k, solver::RowKind kind) {
                           r.append_row(t, y[ix::temperature], y[ix::sigma], y[ix::xi], k, kind);
                           r.strain.push_back(
                               system.strain(y[ix::temperature], y[ix::sigma], y[ix::xi]));
                         });
    r.changes = system.process_changes();
    r.initial = system.initial_kinetics();
    return r;
  }

  namespace ix = models::actuator_index;
  const models::RotaryActuator plant(scenario.parameters, variant,
                                     {.temperature_c = initial_temperature_c(scenario),
                                      .phase = scenario.initial});
  r.initial = plant.initial_kinetics();
  r.load = scenario.parameters.load.kind;
  const bool voltage_drive = scenario.drive == models::ThermalDrive::voltage;
  const bool own_input = voltage_drive && scenario.electrical.quantity != models::ElectricalQuantity::voltage;
  if (own_input) {
    const bool current = scenario.electrical.quantity == models::ElectricalQuantity::current;
    r.input_name = current ? "I" : "duty";
    r.input_unit = current ? "A" : "1";
  }
  models::ActuatorDae system(plant, scenario.drive,
                             voltage_drive ? scenario.voltage : scenario.temperature_c,
                             scenario.electrical);
  r.driver = integrate(system, scenario,
                       [&](double t, std::span<const double> y, std::span<const double>,
                           const models::KineticsState& k, solver::RowKind kind) {
                         r.append_actuator_row(t, y, k, kind);
                         if (voltage_drive) r.voltage.push_back(system.wire_voltage(t));
                         if (own_input) r.input.push_back(system.input_value(t));
                       });
  r.changes = system.process_changes();
  return r;
}

io::RunRecord to_record(const SimulationResult& r, const std::string& group_path) {
  io::RunRecord rec;
  rec.path = group_path;
  auto channel = [&rec](std::string name, std::string units, std::vector<double> values) {
    if (!values.empty() || name == "t") rec.channels.push_back({std::move(name), std::move(units), std::move(values)});
  };
  auto as_double = [](const std::vector<int>& v) { return std::vector<double>(v.begin(), v.end()); };
  channel("t", "s", r.t);
  if (r.load != models::LoadKind::rotary) {
    // A linear load's coordinate is the displacement x [m] (models/load.h).
    channel("x", "m", r.theta);
    channel("x_dot", "m/s", r.omega);
  }
  else channel("theta", "rad", r.theta);
  if (!r.theta.empty() && r.load == models::LoadKind::rotary) {
    std::vector<double> deg(r.theta.size());
    for (std::size_t i = 0; i < deg.size(); ++i) deg[i] = r.theta[i] * 180.0 / std::numbers::pi;
    channel("theta_deg", "deg", std::move(deg));
  }
  if (r.load == models::LoadKind::rotary) channel("omega", "rad/s", r.omega);
  channel("T", "degC", r.temperature);
  channel("sigma", "MPa", r.sigma);
  channel("xi", "1", r.xi);
  channel("V", "V", r.voltage);
  if (!r.input_name.empty()) channel(r.input_name, r.input_unit, r.input);
  channel("strain", "1", r.strain);
  channel("process", "1 (0 none, 1 MA, 2 AM)", as_double(r.process));
  channel("memory", "1 (xi_M in MA, xi_A in AM, xi_hold in none)", r.memory);
  channel("row_kind", "1 (0 output, 1 before event, 2 after event)", as_double(r.row_kind));

  for (const models::ProcessChange& c : r.changes)
    rec.events.push_back({c.t, c.cause, std::string(models::to_string(c.from)),
                          std::string(models::to_string(c.to)), c.xi_before, c.xi_after,
                          c.memory_after});
  for (const solver::StatisticRow& s : solver::rows(r.driver.statistics))
    rec.stats.push_back({s.name, s.value, s.units});
  rec.attributes["variant"] = std::string(models::to_string(r.variant));
  rec.attributes["kind"] = r.kind == ScenarioKind::actuator ? "actuator" : "material_point";
  // Only for the new loads: a rotary run's group reads as it always did.
  if (r.kind == ScenarioKind::actuator && r.load != models::LoadKind::rotary)
    rec.attributes["load"] = models::to_string(r.load);
  if (!r.driver.warnings.empty()) rec.attributes["warnings"] = io::join(r.driver.warnings);
  rec.attributes.merge(initial_state_attributes(r));
  rec.failed = !r.driver.completed;
  rec.failure_message = r.driver.message;
  return rec;
}

std::map<std::string, std::string> initial_state_attributes(const SimulationResult& r) {
  std::map<std::string, std::string> a;
  a["initial_phase_rule"] = std::string(models::to_string(r.initial_phase.rule));
  a["initial_history"] = std::string(models::to_string(r.initial.history));
  a["initial_xi"] = io::format_float(r.initial.xi);
  // After the start's re-evaluation (MODEL.md §1.5): the last row at t = 0
  // (a change there has a before and an after row).
  if (!r.process.empty()) {
    std::size_t i = 0;
    while (i + 1 < r.t.size() && r.t[i + 1] == r.t.front()) ++i;
    a["initial_process"] = std::string(
        models::to_string(static_cast<models::TransformationProcess>(r.process[i])));
    a["initial_memory"] = io::format_float(r.memory[i]);
  }
  return a;
}

std::string version_string() {
  return std::string("smasim ") + SMASIM_VERSION + " (git " + SMASIM_GIT_REVISION + ")";
}

io::FileHeader file_header(const std::string& scenario_text, const SolverSettings& solver) {
  io::FileHeader h;
  h.smasim_version = SMASIM_VERSION;
  h.git_revision = SMASIM_GIT_REVISION;
  h.scenario_text = scenario_text;
  h.attributes["solver"] = solver.name;
  h.attributes["build"] = build_description();
  // Numbers, not text: std::to_string's "%f" wrote 1e-8 as "0.000000".
  h.numeric_attributes["rtol"] = solver.relative_tolerance;
  h.numeric_attributes["atol"] = solver.absolute_tolerance;
  h.numeric_attributes["max_steps"] = static_cast<double>(solver.max_steps);
  h.numeric_attributes["max_step"] = solver.max_step_s;
  if (const auto check = effective_double_crossings(solver))
    h.attributes["double_crossings"] = std::string(solver::to_string(*check));
  if (solver::integrator_entry(solver.name).capabilities.fixed_step) h.numeric_attributes["step"] = solver.fixed_step_s;
  if (!solver.method.empty()) h.attributes["method"] = solver.method;
  return h;
}

}  // namespace smasim::simulation
