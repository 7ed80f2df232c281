#include "simulation/simulation.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <utility>

#include "io/input_error.h"
#include "io/toml_support.h"
#include "models/material_point.h"
#include "models/wire_actuator.h"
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
/// hybrid driver; the result holds the driver's event log.
template <class System, class Record>
auto integrate(System& system, solver::HybridContext<System>& context, const Scenario& scenario,
               Record&& record) {
  return with_integrator(system, context, scenario.solver, [&](auto& integrator) {
    return solver::run_hybrid(system, context, integrator, driver_options(scenario), record);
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

void SimulationResult::append(const TrajectoryRow& row, const TrajectoryChannels& channels) {
  // The whole row or none of it, as the streamed path (one
  // RunStream::append per row): a row is the channels' values at one t,
  // and channels of unequal length would pair values with a t that is not
  // theirs. A push_back that throws (out of memory) mid-row takes back
  // those before it.
  const std::size_t n = t.size();
  try {
    t.push_back(row.t);
    temperature.push_back(row.temperature);
    sigma.push_back(row.sigma);
    xi.push_back(row.xi);
    process.push_back(row.process);
    memory.push_back(row.memory);
    row_kind.push_back(static_cast<int>(row.kind));
    if (channels.mechanics) {
      theta.push_back(row.theta);
      omega.push_back(row.omega);
    }
    if (channels.voltage) voltage.push_back(row.voltage);
    if (channels.input) input.push_back(row.input);
    if (channels.strain) strain.push_back(row.strain);
    if (channels.xi_s) xi_s.push_back(row.xi_s);
  } catch (...) {
    const auto back_to_n = [n](auto& channel) {
      if (channel.size() > n) channel.resize(n);
    };
    back_to_n(t), back_to_n(temperature), back_to_n(sigma), back_to_n(xi), back_to_n(process);
    back_to_n(memory), back_to_n(row_kind), back_to_n(theta), back_to_n(omega), back_to_n(voltage);
    back_to_n(input), back_to_n(strain), back_to_n(xi_s);
    throw;
  }
}

// ------------------------------------------------------------ decimation ---

DecimatingSink::DecimatingSink(RowSink& next, std::size_t every) : next_(next), every_(every) {
  if (every_ == 0) throw std::invalid_argument("DecimatingSink: every must be at least 1");
}

void DecimatingSink::trajectory_row(const TrajectoryRow& row) {
  const bool event = row.kind != solver::RowKind::output;
  const bool kept = event || output_rows_ % every_ == 0;
  if (!event) ++output_rows_;
  if (!kept) {
    held_row_ = row;  // the last row, should no kept one follow
    return;
  }
  held_row_.reset();
  next_.trajectory_row(row);
}

void DecimatingSink::sample_row(const SampleRow& row) {
  const bool kept = samples_++ % every_ == 0;
  if (!kept) {
    held_sample_ = row;
    return;
  }
  held_sample_.reset();
  next_.sample_row(row);
}

void DecimatingSink::close() {
  if (held_row_) next_.trajectory_row(*std::exchange(held_row_, std::nullopt));
  if (held_sample_) next_.sample_row(*std::exchange(held_sample_, std::nullopt));
  next_.close();
}

// ------------------------------------------------------------------ runs ---

bool has_stress_induced_fraction(const models::PlantParameters& p, models::KineticsVariant variant) {
  return models::make_kinetics(p.material, variant)->fraction_count() == 2;
}

TrajectoryChannels trajectory_channels(const Scenario& scenario, models::KineticsVariant variant) {
  TrajectoryChannels c;
  c.xi_s = has_stress_induced_fraction(scenario.parameters, variant);
  if (scenario.kind == ScenarioKind::material_point) {
    c.strain = true;
    return c;
  }
  c.mechanics = true;
  c.load = scenario.parameters.load.kind;
  const bool voltage_drive = scenario.drive == models::ThermalDrive::voltage;
  c.voltage = voltage_drive;
  c.input = voltage_drive && scenario.electrical.quantity != models::ElectricalQuantity::voltage;
  if (c.input) {
    const bool current = scenario.electrical.quantity == models::ElectricalQuantity::current;
    c.input_name = current ? "I" : "duty";
    c.input_unit = current ? "A" : "1";
  }
  return c;
}

namespace {

/// The run with its rows given to `rows`; fills everything of `r` but the rows.
void simulate_into(const Scenario& scenario, models::KineticsVariant variant, RowSink& rows,
                   SimulationResult& r) {
  r.variant = variant;
  r.kind = scenario.kind;
  r.drive = scenario.drive;
  r.initial_phase = scenario.initial;
  r.output_every = scenario.output_every;
  const TrajectoryChannels channels = trajectory_channels(scenario, variant);
  if (scenario.kind == ScenarioKind::material_point) {
    namespace ix = models::material_point_index;
    models::MaterialPointDae system(scenario.parameters, variant, scenario.temperature_c,
                                    scenario.sigma_mpa, scenario.initial);
    solver::HybridContext<models::MaterialPointDae> context;
    auto run = integrate(system, context, scenario,
                         [&](double t, std::span<const double> y, std::span<const double>,
                             const models::KineticsState& k, solver::RowKind kind) {
                           TrajectoryRow row{.t = t,
                                             .temperature = y[ix::temperature],
                                             .sigma = y[ix::sigma],
                                             .xi = y[ix::xi],
                                             .process = static_cast<int>(k.process),
                                             .memory = models::active_memory(k),
                                             .kind = kind};
                           // Brinson: the strain of the row's own ξ_S (not one
                           // recomputed from the kinetics state, which at an
                           // event row is not the row's).
                           if (channels.xi_s) {
                             row.xi_s = y[ix::xi_s];
                             row.strain = system.strain(y[ix::temperature], y[ix::sigma], y[ix::xi], row.xi_s);
                           } else {
                             row.strain = system.strain(context.x, y[ix::temperature], y[ix::sigma], y[ix::xi]);
                           }
                           rows.trajectory_row(row);
                         });
    r.driver = run;
    r.changes = std::move(run.events);
    r.initial = system.initial_kinetics_at(driver_options(scenario).t_start);
    return;
  }

  namespace ix = models::actuator_index;
  const models::WireActuator plant(scenario.parameters, variant,
                                     {.temperature_c = initial_temperature_c(scenario),
                                      .phase = scenario.initial});
  r.initial = plant.initial_kinetics();
  r.load = channels.load;
  r.input_name = channels.input_name;
  r.input_unit = channels.input_unit;
  models::ActuatorDae system(plant, scenario.drive,
                             channels.voltage ? scenario.voltage : scenario.temperature_c,
                             scenario.electrical);
  solver::HybridContext<models::ActuatorDae> context;
  auto run = integrate(system, context, scenario,
                       [&](double t, std::span<const double> y, std::span<const double>,
                           const models::KineticsState& k, solver::RowKind kind) {
                         TrajectoryRow row{.t = t,
                                           .theta = y[ix::theta],
                                           .omega = y[ix::omega],
                                           .temperature = y[ix::temperature],
                                           .sigma = y[ix::sigma],
                                           .xi = y[ix::xi],
                                           .process = static_cast<int>(k.process),
                                           .memory = models::active_memory(k),
                                           .kind = kind};
                         // The input of the segment the driver is on (for a
                         // row before a segment start's change too).
                         if (channels.voltage) row.voltage = system.wire_voltage(context.x, t);
                         if (channels.input) row.input = system.input_value(context.x, t);
                         if (channels.xi_s) row.xi_s = y[ix::xi_s];
                         rows.trajectory_row(row);
                       });
  r.driver = run;
  r.changes = std::move(run.events);
}

/// Keeps the rows in a SimulationResult.
class KeptRows final : public RowSink {
 public:
  KeptRows(SimulationResult& r, const TrajectoryChannels& channels) : r_(r), channels_(channels) {}
  void trajectory_row(const TrajectoryRow& row) override { r_.append(row, channels_); }
  void sample_row(const SampleRow&) override {}

 private:
  SimulationResult& r_;
  TrajectoryChannels channels_;
};

}  // namespace

namespace {
/// The output grid's rows: t = 0, interval, 2 interval, ... up to t_end;
/// a closed loop's samples t_k = k L < t_end (the trajectory has one more
/// row, at t_end).
double grid_rows(const Scenario& s) {
  if (s.controller) return std::ceil(s.t_end_s / s.controller->period_s);
  return std::floor(s.t_end_s / s.output_interval_s) + 1.0;
}

/// A row count as people write it: "1e7" for a power of ten, else digits.
std::string count_text(double n) {
  const double exponent = std::round(std::log10(n));
  if (n >= 10.0 && n == std::pow(10.0, exponent)) return "1e" + std::to_string(static_cast<int>(exponent));
  return std::to_string(static_cast<long long>(n));
}
}  // namespace

double stored_grid_rows(const Scenario& s) {
  // DecimatingSink: every `every`-th grid row from the first, and the last.
  const double every = static_cast<double>(std::max<std::size_t>(s.output_every, 1));
  const double grid = grid_rows(s);
  return std::ceil(grid / every) + (std::fmod(grid - 1.0, every) != 0.0 ? 1.0 : 0.0);
}

void require_rows_fit_in_memory(const Scenario& s, const std::string& where, double max_rows) {
  const double rows = stored_grid_rows(s);
  if (rows <= max_rows) return;
  const std::string key = s.controller ? "controller.period" : "output.interval";
  const std::string what = s.controller ? "samples (one row each)" : "output rows";
  // The smallest k with ceil(grid / k) + 1 ≤ max_rows.
  const double every_needed = std::max(2.0, std::ceil(grid_rows(s) / (max_rows - 1.0)));
  throw io::InputError(io::input_problem(
      s.source, key,
      "the run stores " + count_text(rows) + " " + what + " (t_end = " + io::format_float(s.t_end_s) +
          " s, every = " + std::to_string(s.output_every) + "); " + where + " keeps its rows in memory, at most " +
          count_text(max_rows) + " (about 180 bytes a row): run it with `smasim run`, which "
          "streams its rows to the file (up to 1e8), or store fewer with [output] every = " +
          count_text(every_needed) + " or more (event rows and the last are always kept)"));
}

SimulationResult simulate(const Scenario& scenario, models::KineticsVariant variant) {
  require_rows_fit_in_memory(scenario, "this command (the Python package, a sweep or a study)");
  SimulationResult r;
  KeptRows kept(r, trajectory_channels(scenario, variant));
  DecimatingSink rows(kept, scenario.output_every);
  simulate_into(scenario, variant, rows, r);
  rows.close();
  return r;
}

SimulationResult simulate(const Scenario& scenario, models::KineticsVariant variant, RowSink& rows) {
  SimulationResult r;
  simulate_into(scenario, variant, rows, r);
  return r;
}

std::vector<ChannelLayout> trajectory_layout(const TrajectoryChannels& c) {
  // to_record's channels, in its order.
  std::vector<ChannelLayout> out{{"t", "s", true}};
  const bool rotary = c.load == models::LoadKind::rotary;
  if (c.mechanics) {
    if (!rotary) {
      out.push_back({"x", "m"});
      out.push_back({"x_dot", "m/s"});
    } else {
      out.push_back({"theta", "rad"});
      out.push_back({"theta_deg", "deg"});
      out.push_back({"omega", "rad/s"});
    }
  }
  out.push_back({"T", "degC"});
  out.push_back({"sigma", "MPa"});
  out.push_back({"xi", "1"});
  if (c.xi_s) out.push_back({"xi_S", "1"});
  if (c.voltage) out.push_back({"V", "V"});
  if (c.input) out.push_back({c.input_name, c.input_unit});
  if (c.strain) out.push_back({"strain", "1"});
  out.push_back({"process", "1 (0 none, 1 MA, 2 AM)"});
  out.push_back({"memory", "1 (xi_M in MA, xi_A in AM, xi_hold in none)"});
  out.push_back({"row_kind", "1 (0 output, 1 before event, 2 after event)"});
  return out;
}

void trajectory_values(const TrajectoryRow& row, const TrajectoryChannels& c, std::vector<double>& out) {
  out.clear();
  out.push_back(row.t);
  if (c.mechanics) {
    out.push_back(row.theta);
    // The same expression as to_record's, so the same bits.
    if (c.load == models::LoadKind::rotary) out.push_back(row.theta * 180.0 / std::numbers::pi);
    out.push_back(row.omega);
  }
  out.push_back(row.temperature);
  out.push_back(row.sigma);
  out.push_back(row.xi);
  if (c.xi_s) out.push_back(row.xi_s);
  if (c.voltage) out.push_back(row.voltage);
  if (c.input) out.push_back(row.input);
  if (c.strain) out.push_back(row.strain);
  out.push_back(static_cast<double>(row.process));
  out.push_back(row.memory);
  out.push_back(static_cast<double>(static_cast<int>(row.kind)));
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
  channel("xi_S", "1", r.xi_s);  // Brinson only (empty otherwise: not written)
  channel("V", "V", r.voltage);
  if (!r.input_name.empty()) channel(r.input_name, r.input_unit, r.input);
  channel("strain", "1", r.strain);
  channel("process", "1 (0 none, 1 MA, 2 AM)", as_double(r.process));
  channel("memory", "1 (xi_M in MA, xi_A in AM, xi_hold in none)", r.memory);
  channel("row_kind", "1 (0 output, 1 before event, 2 after event)", as_double(r.row_kind));
  add_run_details(r, rec);
  return rec;
}

void add_run_details(const SimulationResult& r, io::RunRecord& rec) {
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
  // Only when rows were dropped: an undecimated run's group reads as it always did.
  if (r.output_every > 1) rec.attributes["output_every"] = std::to_string(r.output_every);
  rec.attributes.merge(initial_state_attributes(r));
  rec.failed = !r.driver.completed;
  rec.failure_message = r.driver.message;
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
