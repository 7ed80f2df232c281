#include "validation/paper_study.h"

#include <chrono>
#include <cmath>
#include <fstream>
#include <functional>
#include <iomanip>
#include <map>
#include <sstream>

#include "io/hdf5_file.h"
#include "io/output_file.h"
#include "io/toml_support.h"
#include "simulation/closed_loop.h"
#include "simulation/embedded_data.h"
#include "simulation/gains_file.h"
#include "simulation/provenance.h"
#include "simulation/ziegler_nichols.h"
#include "validation/hysteresis_study.h"
#include "validation/parallel_runs.h"

namespace smasim::validation {

namespace {

const std::vector<simulation::ControlLaw> kTable1Order{simulation::ControlLaw::pid_zn, simulation::ControlLaw::tdc, simulation::ControlLaw::pid_tdc,
                                           simulation::ControlLaw::smcte,  simulation::ControlLaw::smcte_bl, simulation::ControlLaw::relay};

/// Paper Table 1: controller → metric → value (inf = "> 100 s").
std::map<std::string, std::map<std::string, double>> paper_table1() {
  const std::string source = "embedded:data/paper/table1.toml";
  const io::TomlValue root = io::parse_toml(simulation::embedded_text("paper/table1"), source);
  std::map<std::string, std::map<std::string, double>> table;
  for (const auto& [controller, row] : root.as_table())
    for (const auto& [metric, value] : row.as_table())
      table[controller][metric] = value.is_integer() ? static_cast<double>(value.as_integer())
                                                     : value.as_floating();
  return table;
}

std::string cell(double v, int precision) {
  if (std::isinf(v)) return ">100";
  std::ostringstream s;
  s << std::fixed << std::setprecision(precision) << v;
  return s.str();
}

/// Table 1 as text: our measured-angle value, [true-angle value] (paper).
std::string format_table1(const std::map<simulation::ControlLaw, simulation::ClosedLoopResult>& results) {
  const auto paper = paper_table1();
  std::ostringstream out;
  out << "Table 1 (80 deg step, t_end = 100 s, last 20 s): ours on the measured angle "
         "[true angle] (paper)\n";
  out << std::left << std::setw(20) << "";
  for (simulation::ControlLaw law : kTable1Order) out << std::setw(24) << to_string(law);
  out << "\n";
  struct Row {
    const char* label;
    const char* key;
    int precision;
    double (*get)(const simulation::StepMetrics&);
  };
  const Row rows[] = {
      {"T_settle (s)", "t_settle", 2, [](const simulation::StepMetrics& m) { return m.settled ? m.t_settle_s : INFINITY; }},
      {"mean error", "mean_error", 3, [](const simulation::StepMetrics& m) { return m.mean_error_deg; }},
      {"delta_error (deg)", "delta_error", 3, [](const simulation::StepMetrics& m) { return m.delta_error_deg; }},
      {"delta_e_dot (deg/s)", "delta_error_dot", 2, [](const simulation::StepMetrics& m) { return m.delta_error_dot_deg_per_s; }},
      {"chattering", "", 0, [](const simulation::StepMetrics& m) { return static_cast<double>(m.chattering); }},
  };
  for (const Row& row : rows) {
    out << std::left << std::setw(20) << row.label;
    for (simulation::ControlLaw law : kTable1Order) {
      const simulation::ClosedLoopResult& r = results.at(law);
      std::string text = cell(row.get(r.measured_metrics), row.precision) + " [" +
                         cell(row.get(r.true_metrics), row.precision) + "]";
      const auto p = paper.find(std::string(to_string(law)));
      if (*row.key && p != paper.end() && p->second.count(row.key))
        text += " (" + cell(p->second.at(row.key), std::string(row.key) == "t_settle" ? 1 : 2) + ")";
      out << std::setw(24) << text;
    }
    out << "\n";
  }
  return out.str();
}

io::RunRecord search_record(const simulation::UltimateGainResult& zn) {
  io::RunRecord rec;
  rec.path = "pid_zn_search";
  std::vector<double> gain, oscillating, period, amplitude, early_swing, late_swing;
  for (const simulation::GainTrial& t : zn.trials) {
    gain.push_back(t.gain);
    oscillating.push_back(t.oscillating ? 1.0 : 0.0);
    period.push_back(t.period_s);
    amplitude.push_back(t.amplitude_deg);
    early_swing.push_back(t.early_swing_deg);
    late_swing.push_back(t.late_swing_deg);
  }
  // The rule is simulation/ziegler_nichols.h's; the units say it in short.
  rec.channels = {{"gain", "degC/deg", gain},
                  {"oscillating", "1 (1: late swing >= min_swing and not decaying)", oscillating},
                  {"period", "s", period},
                  {"amplitude", "deg", amplitude},
                  {"early_swing", "deg", early_swing},
                  {"late_swing", "deg", late_swing}};
  rec.metrics = {{"ultimate_gain", zn.ultimate_gain, "degC/deg"},
                 {"ultimate_period", zn.ultimate_period_s, "s"},
                 {"min_swing", zn.min_swing_deg, "deg"},
                 {"kp", zn.pid.kp, "degC/deg"},
                 {"ki", zn.pid.ki, "degC/(deg s)"},
                 {"kd", zn.pid.kd, "degC s/deg"}};
  rec.failed = !zn.found;
  if (!zn.found) rec.failure_message = zn.message;
  return rec;
}

}  // namespace

std::vector<std::string> paper_figure_files() {
  std::vector<std::string> files = hysteresis_figure_files();
  for (const char* f : {"step_responses.png", "phase_plots.png", "limit_cycles.png"}) files.emplace_back(f);
  return files;
}

int run_paper_study(const PaperStudyOptions& options, std::ostream& log) {
  const auto start = std::chrono::steady_clock::now();
  std::filesystem::create_directories(options.output_directory);
  const auto file = options.output_directory / "paper.h5";

  const std::vector<simulation::Scenario> scenarios = hysteresis_scenarios();
  const simulation::ControllerGains gains = simulation::default_gains();
  const std::string inputs = scenario_texts(scenarios) + "# ---- embedded:data/gains/default.toml\n" +
                             simulation::embedded_text("gains/default") + "\n# ---- embedded:data/paper/table1.toml\n" +
                             simulation::embedded_text("paper/table1");
  simulation::ClosedLoopSettings base;
  base.gains = gains;
  io::FileHeader header = simulation::file_header(inputs, base.solver);
  header.attributes["study"] = "paper: Figs. 3-4, 6-10 and Table 1";
  header.attributes["command"] = "paper";
  simulation::InputList recorded;
  add_study_scenarios(recorded, scenarios);
  recorded.add_text("gains", "gains", simulation::kEmbeddedDefaultGains, simulation::embedded_text("gains/default"));
  recorded.add_text("paper_table1", "reference", "embedded:data/paper/table1.toml", simulation::embedded_text("paper/table1"));
  recorded.add_resolved_parameters(models::PlantParameters{}, "the closed loops and the ultimate-gain search");
  header.inputs = recorded.files();
  io::Hdf5Writer writer = io::Hdf5Writer::create(file, header);

  // The runs first, in parallel (each into its own slot), then the file
  // and the log in the serial order.
  const models::PlantParameters plant{};
  const auto variant = models::KineticsVariant::modified;
  std::vector<HysteresisRun> hysteresis = hysteresis_runs(scenarios, "hysteresis/");
  simulation::UltimateGainResult zn;
  std::map<simulation::ControlLaw, simulation::ClosedLoopSettings> settings;
  std::map<simulation::ControlLaw, simulation::ClosedLoopResult> results;
  for (simulation::ControlLaw law : kTable1Order) {
    settings[law] = base;
    settings[law].law = law;
    results[law];  // every slot exists before the threads start
  }
  std::vector<std::function<void()>> tasks;
  // The longest first: the search (a dozen trials) and then its loop.
  tasks.emplace_back([&] {
    zn = simulation::find_ultimate_gain(plant, variant, base);
    simulation::ClosedLoopSettings& s = settings.at(simulation::ControlLaw::pid_zn);
    s.gains.ziegler_nichols = zn.pid;
    results.at(simulation::ControlLaw::pid_zn) = simulation::simulate_closed_loop(plant, variant, s);
  });
  for (simulation::ControlLaw law : kTable1Order)
    if (law != simulation::ControlLaw::pid_zn)
      tasks.emplace_back([&, law] { results.at(law) = simulation::simulate_closed_loop(plant, variant, settings.at(law)); });
  for (HysteresisRun& run : hysteresis) tasks.emplace_back([&run] { run.simulate(); });
  run_parallel(tasks, options.threads > 0 ? options.threads : default_study_threads());

  int status = write_hysteresis_runs(writer, hysteresis, log);
  writer.write_run(search_record(zn));
  log << "pid_zn: ultimate-gain search, " << zn.trials.size() << " trials: K_u = " << zn.ultimate_gain
      << " degC/deg, P_u = " << zn.ultimate_period_s << " s -> K_p = " << zn.pid.kp
      << ", K_i = " << zn.pid.ki << ", K_d = " << zn.pid.kd << "\n";
  if (!zn.found) status = 1;
  // Every loop's record carries the gains of all laws, the searched ones too.
  for (auto& [law, s] : settings) s.gains.ziegler_nichols = zn.pid;
  for (simulation::ControlLaw law : kTable1Order) {
    const simulation::ClosedLoopResult& r = results.at(law);
    const std::string name(to_string(law));
    log << name << ": " << (r.trajectory.driver.completed ? "completed" : "FAILED: " + r.trajectory.driver.message)
        << ", " << r.trajectory.changes.size() << " process changes, "
        << r.trajectory.driver.statistics.steps << " IDA steps\n";
    if (!r.trajectory.driver.completed) status = 1;
    writer.write_run(simulation::to_record(r, settings.at(law), name));
  }
  const std::string table = format_table1(results);
  log << "\n" << table;
  io::write_text_file(options.output_directory / "table1.txt", table);
  writer.finish();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  log << "wrote " << file.string() << " and table1.txt (" << std::setprecision(3) << wall << " s)\n";
  if (options.plots) {
    const bool ok = draw_plots("plot_file.py", {file.string(), "-o", options.output_directory.string()}, log);
    if (ok)
      log << "plots: " << join_file_names(paper_figure_files()) << " in " << options.output_directory.string()
          << "\n";
  }
  return status;
}

}  // namespace smasim::validation
