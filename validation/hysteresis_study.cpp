#include "validation/hysteresis_study.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <limits>
#include <numbers>
#include <optional>
#include <tuple>
#include <stdexcept>

#include "io/hdf5_file.h"
#include "io/toml_support.h"
#include "simulation/embedded_data.h"
#include "simulation/provenance.h"

namespace smasim::validation {

namespace {
using models::TransformationProcess;

/// A process change whose ξ moved by more than this is a jump (the
/// modified model's changes are at round-off, MODEL.md §6).
constexpr double kJumpThreshold = 1e-9;

std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}
}  // namespace

double temperature_at_change(const simulation::SimulationResult& r, double t) {
  for (std::size_t i = 0; i < r.t.size(); ++i)
    if (r.t[i] == t && r.row_kind[i] == static_cast<int>(solver::RowKind::after_event))
      return r.temperature[i];
  throw std::runtime_error("no row recorded after the process change at t = " + io::format_float(t));
}

namespace {
/// The temperature at which ξ of a run first passes `level` while `mode`
/// runs, after t_from, linearly interpolated between rows; NaN if never.
double temperature_at_fraction(const simulation::SimulationResult& r, TransformationProcess mode, double t_from,
                               double level) {
  const bool falling = mode == TransformationProcess::martensite_to_austenite;
  for (std::size_t i = 1; i < r.t.size(); ++i) {
    if (r.t[i] < t_from || r.process[i] != static_cast<int>(mode) ||
        r.process[i - 1] != static_cast<int>(mode))
      continue;
    const double a = r.xi[i - 1] - level, b = r.xi[i] - level;
    if (falling ? (a > 0.0 && b <= 0.0) : (a < 0.0 && b >= 0.0))
      return r.temperature[i - 1] + (r.temperature[i] - r.temperature[i - 1]) * a / (a - b);
  }
  return std::numeric_limits<double>::quiet_NaN();
}

/// The last row after t_from at which `mode` runs, or none.
std::optional<std::size_t> last_row_of(const simulation::SimulationResult& r, TransformationProcess mode,
                                       double t_from) {
  std::optional<std::size_t> last;
  for (std::size_t i = 0; i < r.t.size(); ++i)
    if (r.t[i] >= t_from && r.process[i] == static_cast<int>(mode)) last = i;
  return last;
}
}  // namespace

MajorLoopSummary summarize_major_loop(const simulation::SimulationResult& r) {
  MajorLoopSummary s;
  int found = 0;
  double ma_start_t = 0.0, am_start_t = 0.0;
  bool ma_complete = false, am_complete = false;
  for (const models::ProcessChange& c : r.changes) {
    const double temperature = temperature_at_change(r, c.t);
    if (c.to == TransformationProcess::martensite_to_austenite && !(found & 1)) {
      s.ma_start_c = temperature;
      ma_start_t = c.t;
      found |= 1;
    } else if (c.from == TransformationProcess::martensite_to_austenite && (found & 1)) {
      s.ma_end_c = temperature;  // the last end of M→A
      ma_complete = c.xi_after <= kJumpThreshold;
      found |= 2;
    } else if (c.to == TransformationProcess::austenite_to_martensite && !(found & 4)) {
      s.am_start_c = temperature;
      am_start_t = c.t;
      found |= 4;
    } else if (c.from == TransformationProcess::austenite_to_martensite && (found & 4)) {
      s.am_end_c = temperature;
      am_complete = c.xi_after >= 1.0 - kJumpThreshold;
      found |= 8;
    }
  }
  // A law whose branches reach 0 and 1 only asymptotically (Tanaka,
  // models/README.md) ends a transformation where its direction reverses,
  // not where it is complete: it is said to finish where 99 % has
  // transformed (ξ = 0.01, 0.99), the meaning of its A_f and M_f.
  if ((found & 1) && !ma_complete) {
    s.ma_end_c = temperature_at_fraction(r, TransformationProcess::martensite_to_austenite, ma_start_t, 0.01);
    if (std::isfinite(s.ma_end_c)) found |= 2;
  }
  if ((found & 4) && !am_complete) {
    s.am_end_c = temperature_at_fraction(r, TransformationProcess::austenite_to_martensite, am_start_t, 0.99);
    if (std::isfinite(s.am_end_c)) found |= 8;
  }
  // Neither complete nor at 99 %: where the process was last seen running.
  for (const auto& [bit, mode, start_t, end_c, end_xi] :
       {std::tuple{2, TransformationProcess::martensite_to_austenite, ma_start_t, &s.ma_end_c, &s.ma_end_xi},
        std::tuple{8, TransformationProcess::austenite_to_martensite, am_start_t, &s.am_end_c, &s.am_end_xi}}) {
    if (!(found & (bit >> 1)) || (found & bit)) continue;
    if (const auto last = last_row_of(r, mode, start_t)) {
      *end_c = r.temperature[*last];
      *end_xi = r.xi[*last];
      found |= bit;
    }
  }
  if (found != 15)
    throw std::runtime_error("the run does not hold a complete major loop (both transformations "
                             "started and ended)");
  const auto [lo, hi] = std::minmax_element(r.theta.begin(), r.theta.end());
  s.stroke_deg = (*hi - *lo) * 180.0 / std::numbers::pi;
  return s;
}

std::vector<double> xi_jumps(const simulation::SimulationResult& r) {
  std::vector<double> jumps;
  for (const models::ProcessChange& c : r.changes) jumps.push_back(std::abs(c.xi_after - c.xi_before));
  return jumps;
}

bool draw_plots(const std::string& script, const std::vector<std::string>& args,
                std::ostream& log) {
  const std::string python = "/usr/bin/python3";
  if (std::system((python + " -c 'import matplotlib, h5py' >/dev/null 2>&1").c_str()) != 0) {
    log << "plots: not drawn: " << python
        << " with matplotlib and h5py is not available (scripts/setup.sh installs "
           "python3-matplotlib and python3-h5py); the HDF5 file is complete\n";
    return false;
  }
  const auto path = std::filesystem::path(SMASIM_SOURCE_DIR) / "validation" / "plots" / script;
  std::string command = python + " " + shell_quote(path.string());
  for (const std::string& a : args) command += " " + shell_quote(a);
  if (std::system(command.c_str()) != 0) {
    log << "plots: " << script << " failed (command: " << command
        << "); the HDF5 file is complete\n";
    return false;
  }
  return true;
}

std::vector<std::string> hysteresis_figure_files() {
  return {"major_loop.png", "minor_loops.png", "kinetics_comparison.png"};
}

std::string join_file_names(const std::vector<std::string>& names) {
  std::string all;
  for (std::size_t i = 0; i < names.size(); ++i) all += (i == 0 ? "" : ", ") + names[i];
  return all;
}

std::vector<simulation::Scenario> hysteresis_scenarios() {
  std::vector<simulation::Scenario> scenarios;
  for (const char* name : {"major_loop", "minor_isobaric", "minor_actuator"})
    scenarios.push_back(simulation::embedded_scenario(name));
  return scenarios;
}

std::string scenario_texts(const std::vector<simulation::Scenario>& scenarios) {
  std::string all;
  for (const simulation::Scenario& s : scenarios) all += "# ---- " + s.source + "\n" + s.text + "\n";
  return all;
}

std::vector<HysteresisRun> hysteresis_runs(const std::vector<simulation::Scenario>& scenarios,
                                           const std::string& prefix) {
  std::vector<HysteresisRun> runs;
  for (const simulation::Scenario& scenario : scenarios)
    for (const models::KineticsVariant variant : scenario.variants)
      runs.push_back({.scenario = &scenario, .variant = variant,
                      .path = prefix + scenario.name + "/" + std::string(models::to_string(variant)),
                      .result = {}});
  return runs;
}

void HysteresisRun::simulate() { result = simulation::simulate(*scenario, variant); }

int write_hysteresis_runs(io::Hdf5Writer& writer, const std::vector<HysteresisRun>& runs, std::ostream& log) {
  int status = 0;
  for (const HysteresisRun& run : runs) {
    const simulation::Scenario& scenario = *run.scenario;
    const std::string& path = run.path;
    const simulation::SimulationResult& r = run.result;
    io::RunRecord record = simulation::to_record(r, path);
    log << path << ": " << (r.driver.completed ? "completed" : "FAILED: " + r.driver.message)
        << ", " << r.changes.size() << " process changes\n";
    if (!r.driver.completed) status = 1;
    if (r.driver.completed && scenario.name == "major_loop") {
      const MajorLoopSummary s = summarize_major_loop(r);
      record.metrics = {{"ma_start_T", s.ma_start_c, "degC"}, {"ma_end_T", s.ma_end_c, "degC"},
                        {"am_start_T", s.am_start_c, "degC"}, {"am_end_T", s.am_end_c, "degC"},
                        {"stroke", s.stroke_deg, "deg"}};
      // Only for a transformation left incomplete: the other laws' metrics
      // read as they always did.
      if (std::isfinite(s.ma_end_xi)) record.metrics.push_back({"ma_end_xi", s.ma_end_xi, "1"});
      if (std::isfinite(s.am_end_xi)) record.metrics.push_back({"am_end_xi", s.am_end_xi, "1"});
      log << std::fixed << std::setprecision(2) << "  M->A " << s.ma_start_c << " -> "
          << s.ma_end_c << " degC";
      if (std::isfinite(s.ma_end_xi)) log << " (incomplete, xi = " << s.ma_end_xi << ")";
      log << ", A->M " << s.am_start_c << " -> " << s.am_end_c << " degC";
      if (std::isfinite(s.am_end_xi)) log << " (incomplete, xi = " << s.am_end_xi << ")";
      log << ", stroke " << s.stroke_deg << " deg\n";
      log.unsetf(std::ios::fixed);
    }
    const std::vector<double> jumps = xi_jumps(r);
    const double largest = jumps.empty() ? 0.0 : *std::max_element(jumps.begin(), jumps.end());
    const auto count = std::count_if(jumps.begin(), jumps.end(),
                                     [](double j) { return j > kJumpThreshold; });
    record.metrics.push_back({"max_xi_jump", largest, "1"});
    record.metrics.push_back({"xi_jumps", static_cast<double>(count), "1"});
    for (const models::ProcessChange& c : r.changes) {
      if (std::abs(c.xi_after - c.xi_before) > kJumpThreshold)
        log << std::setprecision(6) << "  jump at t = " << c.t << " s ("
            << models::to_string(c.from) << " -> " << models::to_string(c.to) << "): xi "
            << c.xi_before << " -> " << c.xi_after << "\n";
    }
    solver::print_table(log, r.driver.statistics);
    writer.write_run(record);
  }
  return status;
}

int append_hysteresis_runs(io::Hdf5Writer& writer, const std::vector<simulation::Scenario>& scenarios,
                           const std::string& prefix, std::ostream& log) {
  std::vector<HysteresisRun> runs = hysteresis_runs(scenarios, prefix);
  for (HysteresisRun& run : runs) run.simulate();
  return write_hysteresis_runs(writer, runs, log);
}

int run_hysteresis_study(const HysteresisStudyOptions& options, std::ostream& log) {
  const std::vector<simulation::Scenario> scenarios = hysteresis_scenarios();
  std::filesystem::create_directories(options.output_directory);
  const auto file = options.output_directory / "hysteresis.h5";
  io::FileHeader header = simulation::file_header(scenario_texts(scenarios), scenarios.front().solver);
  header.attributes["study"] = "hysteresis (paper Figs. 3 and 4)";
  header.attributes["command"] = "hysteresis";
  simulation::InputList inputs;
  add_study_scenarios(inputs, scenarios);
  header.inputs = inputs.files();
  io::Hdf5Writer writer = io::Hdf5Writer::create(file, header);
  const int status = append_hysteresis_runs(writer, scenarios, "", log);
  writer.finish();
  log << "wrote " << file.string() << "\n";
  if (options.plots &&
      draw_plots("plot_file.py", {file.string(), "-o", options.output_directory.string()}, log))
    log << "plots: " << join_file_names(hysteresis_figure_files()) << " in "
        << options.output_directory.string() << "\n";
  return status;
}

}  // namespace smasim::validation
