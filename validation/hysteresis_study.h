#pragma once
/// The hysteresis study (paper Figs. 3 and 4, MODEL.md §6): the major loop
/// under an open-loop voltage triangle and the two minor-loop sequences,
/// each with the kinetics laws its scenario lists (every law,
/// models/README.md). Writes DIR/hysteresis.h5 and,
/// when Debian's Python with matplotlib and h5py is present, PNG figures.

#include <filesystem>
#include <limits>
#include <ostream>
#include <string>
#include <vector>

#include "io/hdf5_file.h"
#include "simulation/simulation.h"

namespace smasim::validation {

/// The transformation temperatures and stroke of a major loop, read off
/// its event log and trajectory. A transformation ends at the process
/// change that completes it (ξ = 0 or 1: Liang's finish edges); one that
/// never completes (Tanaka's exponentials) ends where ξ passes 0.01 (M→A)
/// or 0.99 (A→M), its nominal A_f, M_f.
///
/// A transformation that neither completes nor reaches 99 % before the run
/// ends or the process stops (Brinson's detwinning on the default plant:
/// σ_eff stays below σ_f^cr at T_amb, models/README.md "Brinson") ends at
/// the last row of that process; `*_end_xi` then holds the ξ reached there
/// (NaN for a transformation that completed or reached 99 %).
struct MajorLoopSummary {
  double ma_start_c = 0, ma_end_c = 0;  ///< M→A begins / ends [°C]
  double am_start_c = 0, am_end_c = 0;  ///< A→M begins / ends [°C]
  double stroke_deg = 0;                ///< max θ − min θ [deg]
  double ma_end_xi = std::numeric_limits<double>::quiet_NaN();  ///< incomplete M→A only
  double am_end_xi = std::numeric_limits<double>::quiet_NaN();  ///< incomplete A→M only
};

/// Reads the summary from a run; throws std::runtime_error if the run does
/// not hold the four process changes of a complete major loop.
MajorLoopSummary summarize_major_loop(const simulation::SimulationResult& r);

/// |ξ_after − ξ_before| at every process change.
std::vector<double> xi_jumps(const simulation::SimulationResult& r);

/// The temperature at the row recorded right after the change at t
/// (every change has one, solver::RowKind::after_event).
double temperature_at_change(const simulation::SimulationResult& r, double t);

/// The three embedded scenarios of the study and their texts, for a file header.
std::vector<simulation::Scenario> hysteresis_scenarios();
std::string scenario_texts(const std::vector<simulation::Scenario>& scenarios);

/// Simulates each scenario with each of its variants and writes the runs as
/// `<prefix><name>/<variant>`, printing a summary; returns 1 if any failed.
int append_hysteresis_runs(io::Hdf5Writer& writer, const std::vector<simulation::Scenario>& scenarios,
                           const std::string& prefix, std::ostream& log);

/// The figures the study draws (validation/plots/hysteresis.py; the same
/// names in plot_file.py's list): Figs. 3 and 4 and the page comparing
/// every kinetics law on the three scenarios.
std::vector<std::string> hysteresis_figure_files();

/// "a, b and c": the files named in one line of a study's log.
std::string join_file_names(const std::vector<std::string>& names);
/// The same in two halves, for a study that runs them in parallel
/// (validation/parallel_runs.h): one slot per scenario and variant, in
/// append_hysteresis_runs' order, each simulated by simulate(slot) on any
/// thread, then written (and summarised on `log`) in that order.
struct HysteresisRun {
  const simulation::Scenario* scenario = nullptr;
  models::KineticsVariant variant = models::KineticsVariant::modified;
  std::string path;  ///< `<prefix><name>/<variant>`
  simulation::SimulationResult result;
  void simulate();
};
std::vector<HysteresisRun> hysteresis_runs(const std::vector<simulation::Scenario>& scenarios,
                                           const std::string& prefix);
/// Returns 1 if any failed.
int write_hysteresis_runs(io::Hdf5Writer& writer, const std::vector<HysteresisRun>& runs, std::ostream& log);

struct HysteresisStudyOptions {
  std::filesystem::path output_directory;
  bool plots = true;
};

/// Runs the study; returns 0 when every run completed, 1 otherwise. The
/// HDF5 file is complete whether or not the plots could be drawn.
int run_hysteresis_study(const HysteresisStudyOptions& options, std::ostream& log);

/// Runs `/usr/bin/python3 validation/plots/<script> <args>`; returns false
/// (after saying why on `log`) when Python, matplotlib or h5py is missing
/// or the script fails.
bool draw_plots(const std::string& script, const std::vector<std::string>& args,
                std::ostream& log);

}  // namespace smasim::validation
