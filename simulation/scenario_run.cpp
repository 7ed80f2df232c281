#include "simulation/scenario_run.h"

#include <stdexcept>

#include "io/input_error.h"
#include "simulation/gains_file.h"
#include "simulation/ziegler_nichols.h"

namespace smasim::simulation {

ClosedLoopSettings closed_loop_settings(const Scenario& s) {
  const ControllerSpec& c = *s.controller;
  ClosedLoopSettings settings;
  settings.law = control_law_from_string(c.law);
  settings.reference_deg = c.reference_deg;
  settings.t_end_s = s.t_end_s;
  settings.period_s = c.period_s;
  settings.gains = !c.gains_text.empty()    ? parse_gains(c.gains_text, c.gains_source)
                   : c.gains == "default" ? default_gains()
                                          : load_gains(c.gains);
  settings.pid_form = c.pid_form == "i_pd" ? controllers::PidForm::i_pd : controllers::PidForm::parallel;
  settings.sensor = {.resolution_deg = c.sensor_resolution_deg,
                     .noise_std_deg = c.sensor_noise_std_deg,
                     .seed = static_cast<std::uint64_t>(c.sensor_seed)};
  settings.anti_windup = c.anti_windup;
  settings.solver = s.solver;
  settings.chattering = s.chattering;
  settings.initial_phase = s.initial;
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
  ClosedLoopSettings settings = closed_loop_settings(s);
  if (settings.law == ControlLaw::pid_zn) {
    const UltimateGainResult zn = find_ultimate_gain(s.parameters, variant, settings);
    log << group_path << ": ultimate-gain search, " << zn.trials.size() << " trials: K_u = "
        << zn.ultimate_gain << ", P_u = " << zn.ultimate_period_s << " s\n";
    if (!zn.found) {
      out.record.path = group_path;
      out.record.failed = true;
      out.message = out.record.failure_message = "pid_zn: " + zn.message;
      return out;
    }
    settings.gains.ziegler_nichols = zn.pid;
  }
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
