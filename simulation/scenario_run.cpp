#include "simulation/scenario_run.h"

#include <optional>
#include <stdexcept>
#include <vector>

#include "io/input_error.h"
#include "simulation/gains_file.h"
#include "simulation/ziegler_nichols.h"

namespace smasim::simulation {

ClosedLoopSettings closed_loop_settings(const Scenario& s) {
  const ControllerSpec& c = *s.controller;
  ClosedLoopSettings settings;
  settings.law = control_law_from_string(c.law);
  settings.reference_deg = c.reference_deg;
  settings.reference_m = c.reference_m;
  settings.t_end_s = s.t_end_s;
  settings.period_s = c.period_s;
  const LoopOutput output = loop_output(s.parameters.load.kind);
  settings.gains = !c.gains_text.empty()    ? parse_gains(c.gains_text, c.gains_source, output)
                   : c.gains == "default" ? default_gains()
                                          : load_gains(c.gains, output);
  settings.pid_form = c.pid_form == "i_pd" ? controllers::PidForm::i_pd : controllers::PidForm::parallel;
  settings.sensor = {.resolution_deg = c.sensor_resolution_deg,
                     .noise_std_deg = c.sensor_noise_std_deg,
                     .seed = static_cast<std::uint64_t>(c.sensor_seed)};
  settings.position_sensor = {.resolution_m = c.sensor_resolution_m,
                              .noise_std_m = c.sensor_noise_std_m,
                              .seed = static_cast<std::uint64_t>(c.sensor_seed)};
  settings.anti_windup = c.anti_windup;
  settings.solver = s.solver;
  settings.chattering = s.chattering;
  settings.initial_phase = s.initial;
  settings.output_every = s.output_every;
  return settings;
}

void check_runnable(const Scenario& s) {
  if (!s.controller) return;
  try {
    make_closed_loop_parts(s.parameters, closed_loop_settings(s));
  } catch (const std::invalid_argument& e) {
    throw io::InputError(io::input_problem(s.source, "controller", e.what()));
  }
}

namespace {

/// The closed loop's settings, after pid_zn's ultimate-gain search; nullopt
/// (and `out` says why) when the search failed.
std::optional<ClosedLoopSettings> prepared_closed_loop(const Scenario& s, models::KineticsVariant variant,
                                                       const std::string& group_path, std::ostream& log,
                                                       ScenarioRunResult& out) {
  ClosedLoopSettings settings = closed_loop_settings(s);
  if (settings.law == ControlLaw::pid_zn) {
    const UltimateGainResult zn = find_ultimate_gain(s.parameters, variant, settings);
    log << group_path << ": ultimate-gain search, " << zn.trials.size() << " trials: K_u = "
        << zn.ultimate_gain << ", P_u = " << zn.ultimate_period_s << " s\n";
    if (!zn.found) {
      out.record.path = group_path;
      out.record.failed = true;
      out.message = out.record.failure_message = "pid_zn: " + zn.message;
      return std::nullopt;
    }
    settings.gains.ziegler_nichols = zn.pid;
  }
  return settings;
}

std::vector<io::ChannelSpec> specs(const std::vector<ChannelLayout>& layout) {
  std::vector<io::ChannelSpec> out;
  for (const ChannelLayout& c : layout) out.push_back({c.name, c.units, c.kept_when_empty});
  return out;
}

/// Writes the rows it is given to a RunStream: table 0 the trajectory,
/// table 1 (a closed loop) the samples. Remembers the rows at the first t,
/// which initial_state_attributes reads.
class StreamedRows final : public RowSink {
 public:
  StreamedRows(io::RunStream& stream, const TrajectoryChannels& channels, double reference_deg)
      : stream_(stream), channels_(channels), reference_deg_(reference_deg) {}
  void trajectory_row(const TrajectoryRow& row) override {
    trajectory_values(row, channels_, values_);
    stream_.append(0, values_);
    if (at_start_ && (head_.t.empty() || row.t == head_.t.front())) {
      head_.t.push_back(row.t);
      head_.process.push_back(row.process);
      head_.memory.push_back(row.memory);
    } else {
      at_start_ = false;
    }
  }
  void sample_row(const SampleRow& row) override {
    sample_values(row, reference_deg_, values_);
    stream_.append(1, values_);
  }
  /// Gives `r` (whose rows went to the stream) the rows at the first t.
  void add_head(SimulationResult& r) const {
    r.t = head_.t;
    r.process = head_.process;
    r.memory = head_.memory;
  }

 private:
  io::RunStream& stream_;
  TrajectoryChannels channels_;
  double reference_deg_;
  std::vector<double> values_;
  bool at_start_ = true;
  SimulationResult head_;
};

void summarize(const SimulationResult& r, std::size_t rows, ScenarioRunResult& out) {
  out.completed = r.driver.completed;
  out.message = r.driver.message;
  out.warnings = r.driver.warnings;
  out.statistics = r.driver.statistics;
  out.process_changes = r.changes.size();
  out.rows = rows;
}

}  // namespace

ScenarioRunResult stream_scenario(io::Hdf5Writer& writer, const Scenario& s, models::KineticsVariant variant,
                                  const std::string& group_path, std::ostream& log) {
  ScenarioRunResult out;
  if (!s.controller) {
    const TrajectoryChannels channels = trajectory_channels(s, variant);
    io::RunStream stream = writer.begin_run(group_path, {specs(trajectory_layout(channels))});
    StreamedRows sink(stream, channels, 0.0);
    DecimatingSink rows(sink, s.output_every);
    SimulationResult r = simulate(s, variant, rows);
    rows.close();
    sink.add_head(r);
    out.record.path = group_path;
    add_run_details(r, out.record);
    stream.finish(out.record);
    summarize(r, stream.rows(0), out);
    return out;
  }
  const std::optional<ClosedLoopSettings> settings = prepared_closed_loop(s, variant, group_path, log, out);
  if (!settings) {
    writer.write_run(out.record);
    return out;
  }
  const models::LoadKind load = s.parameters.load.kind;
  const TrajectoryChannels channels = closed_loop_channels(load, has_stress_induced_fraction(s.parameters, variant));
  io::RunStream stream =
      writer.begin_run(group_path, {specs(trajectory_layout(channels)), specs(sample_layout(load))});
  StreamedRows sink(stream, channels, loop_reference(*settings, loop_output(load)));
  DecimatingSink rows(sink, settings->output_every);
  ClosedLoopResult r = simulate_closed_loop(s.parameters, variant, *settings, rows);
  rows.close();
  sink.add_head(r.trajectory);
  out.record.path = group_path;
  add_run_details(r.trajectory, out.record);
  add_closed_loop_details(r, *settings, out.record);
  stream.finish(out.record);
  summarize(r.trajectory, stream.rows(0), out);
  return out;
}

ScenarioRunResult run_scenario(const Scenario& s, models::KineticsVariant variant,
                               const std::string& group_path, std::ostream& log) {
  ScenarioRunResult out;
  if (!s.controller) {
    const SimulationResult r = simulate(s, variant);
    out.record = to_record(r, group_path);
    out.completed = r.driver.completed;
    out.message = r.driver.message;
    out.warnings = r.driver.warnings;
    out.statistics = r.driver.statistics;
    out.process_changes = r.changes.size();
    out.rows = r.t.size();
    return out;
  }
  // simulate() checks the open loop's rows; the closed loop's are checked
  // here, before pid_zn's search.
  require_rows_fit_in_memory(s, "this command (the Python package, a sweep or a study)");
  const std::optional<ClosedLoopSettings> prepared = prepared_closed_loop(s, variant, group_path, log, out);
  if (!prepared) return out;
  const ClosedLoopSettings& settings = *prepared;
  const ClosedLoopResult r = simulate_closed_loop(s.parameters, variant, settings);
  out.record = to_record(r, settings, group_path);
  out.completed = r.trajectory.driver.completed;
  out.message = r.trajectory.driver.message;
  out.warnings = r.trajectory.driver.warnings;
  out.statistics = r.trajectory.driver.statistics;
  out.process_changes = r.trajectory.changes.size();
  out.rows = r.trajectory.t.size();
  return out;
}

}  // namespace smasim::simulation
