// The smasim command line. Exit codes: 0 success, 1 a failure at run time
// (a run's file is kept and marked failed; an I/O error such as a full
// disk), 2 bad input or usage, always found before any output file exists.
//
// Before any command creates anything, every output it will write (the
// `.failed.h5` name an abandoned HDF5 file is kept under and the PNGs
// included) is checked against every input it reads (io::check_outputs): an
// output that is an input, or an existing path that is not a regular file,
// is refused with exit 2.
#include <CLI/CLI.hpp>

#include <exception>
#include <filesystem>
#include <initializer_list>
#include <iostream>
#include <optional>
#include <vector>

#include "io/hdf5_file.h"
#include "io/input_error.h"
#include "io/output_file.h"
#include "models/kinetics.h"
#include "validation/hysteresis_study.h"
#include "validation/paper_study.h"
#include "validation/plot_command.h"
#include "simulation/provenance.h"
#include "validation/regression.h"
#include "simulation/rerun.h"
#include "validation/tuning_study.h"
#include "simulation/scenario.h"
#include "simulation/scenario_run.h"
#include "validation/solver_study.h"
#include "simulation/simulation.h"
#include "simulation/sweep.h"
#include "simulation/sweep_design.h"
#ifdef SMASIM_HAVE_MPI
#include "simulation/mpi/sweep_mpi.h"
#endif

namespace {

using namespace smasim;

/// A stream that discards what it is given (for --quiet).
std::ostream& null_log() {
  static std::ostream sink(nullptr);
  return sink;
}

namespace fs = std::filesystem;

/// An HDF5 output and the name an abandoned writer keeps its data under.
std::vector<fs::path> hdf5_outputs(const fs::path& out) {
  fs::path failed = out;
  failed += ".failed.h5";
  return {out, failed};
}

/// The outputs of a study writing `dir/<hdf5>`, `dir/<each of files>` and,
/// when `plots`, `dir/<each of pngs>` (the names the plot scripts save).
std::vector<fs::path> study_outputs(const fs::path& dir, const char* hdf5,
                                    std::initializer_list<const char*> files, bool plots,
                                    const std::vector<std::string>& pngs) {
  std::vector<fs::path> out = hdf5_outputs(dir / hdf5);
  for (const char* f : files) out.push_back(dir / f);
  if (plots)
    for (const std::string& f : pngs) out.push_back(dir / f);
  return out;
}

/// compare's and fit's outputs: OUT, OUT.failed.h5 and, when `plots`, the
/// PNGs validation/plots/regression.py draws beside OUT.
std::vector<fs::path> regression_outputs(const fs::path& out, bool plots) {
  std::vector<fs::path> outputs = hdf5_outputs(out);
  if (plots) {
    const fs::path dir = out.parent_path().empty() ? fs::path(".") : out.parent_path();
    for (const char* suffix : {"_overlay.png", "_residuals.png"})
      outputs.push_back(dir / (out.stem().string() + suffix));
  }
  return outputs;
}

/// compare's and fit's inputs: the data paths, the files their descriptions
/// name, and the parameter file (and fit specification) when given.
std::vector<fs::path> regression_inputs(const validation::MeasuredDataScan& scan, const fs::path& params,
                                        const fs::path& fit_spec = {}) {
  std::vector<fs::path> inputs = scan.files;
  for (const fs::path& p : {params, fit_spec})
    if (!p.empty()) inputs.push_back(p);
  return inputs;
}

/// io::InputError when an actuator dataset comes with other data (its tests
/// are simulated as the full plant, the others as material points).
void check_actuator_alone(const validation::MeasuredDataScan& scan, std::size_t paths) {
  if (scan.actuator_dataset && paths > 1)
    throw io::InputError(io::input_problem(scan.actuator_dataset->string(), "kind",
                                           "an actuator dataset (kind = \"actuator\") is compared or fitted on "
                                           "its own: give it as the only data path (got " +
                                               std::to_string(paths) + " paths)"));
}

int write_run_file(const simulation::Scenario& scenario, const std::filesystem::path& out, bool quiet);

int run_scenario(const std::filesystem::path& scenario_path, const std::filesystem::path& out,
                 bool quiet) {
  const simulation::Scenario scenario = simulation::load_scenario(scenario_path);
  simulation::check_runnable(scenario);
  std::vector<fs::path> inputs{scenario_path};
  if (scenario.parameters_source != "default") inputs.emplace_back(scenario.parameters_source);
  if (scenario.controller && scenario.controller->gains != "default")
    inputs.emplace_back(scenario.controller->gains);
  io::check_outputs(hdf5_outputs(out), inputs);
  return write_run_file(scenario, out, quiet);
}

/// `smasim rerun`: the run again, from the stored inputs of `recorded` alone.
int rerun_scenario(const fs::path& recorded, const fs::path& out, bool quiet) {
  io::check_outputs(hdf5_outputs(out), {recorded});
  const simulation::RecordedRun r = simulation::load_recorded_run(recorded);
  simulation::check_runnable(r.scenario);
  for (const std::string& w : r.warnings) std::cerr << "smasim: " << recorded.string() << ": warning: " << w << "\n";
  return write_run_file(r.scenario, out, quiet);
}

int write_run_file(const simulation::Scenario& scenario, const std::filesystem::path& out, bool quiet) {
  // check_outputs refused every bad -o (exit 2); a failure to create the
  // file now is the machine's (a full disk), exit 1.
  io::Hdf5Writer writer = io::Hdf5Writer::create(out, simulation::run_file_header(scenario));
  int status = 0;
  for (const models::KineticsVariant variant : scenario.variants) {
    const std::string path = scenario.name + "/" + std::string(models::to_string(variant));
    // Streamed: the rows go to the file as they are produced, so a long
    // run's memory does not grow with t_end.
    const simulation::ScenarioRunResult r =
        simulation::stream_scenario(writer, scenario, variant, path, quiet ? null_log() : std::cout);
    for (const std::string& w : r.warnings) std::cerr << "smasim: " << path << ": warning: " << w << "\n";
    if (!r.completed) {
      std::cerr << "smasim: " << path << " failed: " << r.message << "\n";
      status = 1;
    }
    if (!quiet) {
      std::cout << path << ": " << (r.completed ? "completed" : "failed") << ", "
                << r.process_changes << " process changes, " << r.rows << " rows\n";
      solver::print_table(std::cout, r.statistics);
    }
  }
  writer.finish();
  if (!quiet) std::cout << "wrote " << out.string() << (status ? " (marked failed)" : "") << "\n";
  return status;
}

/// `smasim sweep`'s outputs: the file, its `.failed.h5` name and the journal.
std::vector<fs::path> sweep_outputs(const fs::path& out) {
  std::vector<fs::path> outputs = hdf5_outputs(out);
  outputs.push_back(simulation::journal_path(out));
  return outputs;
}

std::vector<fs::path> sweep_inputs(const fs::path& sweep_path, const simulation::SweepDefinition& d) {
  std::vector<fs::path> inputs{sweep_path, d.scenario_path};
  for (const auto& [source, text] : d.files)
    if (source.rfind("embedded:", 0) != 0) inputs.emplace_back(source);
  return inputs;
}

struct SweepCommand {
  fs::path sweep, output;
  int threads = 1;
  bool quiet = false, restart = false;
  long export_case = -1;
};

int report_sweep(const SweepCommand& c, const simulation::SweepSummary& s) {
  if (!c.quiet) {
    std::cout << "sweep: " << s.cases << " cases, " << s.resumed << " from the journal, " << s.ran << " run now, "
              << s.failed << " failed, " << s.wall_time_s << " s\n"
              << "wrote " << c.output.string() << "\n";
  }
  if (s.failed) {
    std::cerr << "smasim: sweep: " << s.failed << " of " << s.cases
              << " cases failed (their status and message are in /cases)\n";
    return 1;
  }
  return 0;
}

/// `smasim sweep`; `report_errors` is cleared on MPI ranks other than 0,
/// so that an error every rank meets is printed once.
int sweep_command(int& argc, char**& argv, const SweepCommand& c, bool& report_errors) {
  if (c.export_case >= 0) {
    const simulation::SweepDefinition d = simulation::load_sweep(c.sweep);
    if (static_cast<std::size_t>(c.export_case) >= d.cases)
      throw io::InputError(c.sweep.string() + ": --export-case: must be a case index in [0, " +
                           std::to_string(d.cases - 1) + "], got " + std::to_string(c.export_case));
    fs::create_directories(c.output);
    const fs::path scenario = simulation::export_case(d, static_cast<std::size_t>(c.export_case), c.output);
    if (!c.quiet) std::cout << "wrote " << scenario.string() << " (smasim run it for the case's full output)\n";
    return 0;
  }
  simulation::SweepOptions options{.output = c.output, .threads = c.threads, .quiet = c.quiet, .restart = c.restart};
  if (simulation::launched_under_mpi()) {
#ifdef SMASIM_HAVE_MPI
    simulation::MpiSession mpi(argc, argv);
    report_errors = mpi.rank() == 0;
    // Collective from here on: an error on any rank ends every rank, never
    // leaving one waiting for another (simulation/mpi/sweep_mpi.h).
    const simulation::SweepDefinition d = simulation::load_sweep_on_every_rank(mpi, [&] {
      simulation::SweepDefinition loaded = simulation::load_sweep(c.sweep);
      io::check_outputs(sweep_outputs(c.output), sweep_inputs(c.sweep, loaded));
      return loaded;
    });
    if (mpi.rank() != 0) options.quiet = true;
    const std::optional<simulation::SweepSummary> s = simulation::run_sweep_mpi(mpi, d, options);
    return s ? report_sweep(c, *s) : 0;
#else
    (void)argc;
    (void)argv;
    // Every process the launcher started meets this: print it once.
    report_errors = simulation::launcher_rank() == 0;
    throw io::InputError(
        "smasim sweep: started by an MPI launcher with several processes, but this smasim was built without MPI "
        "(SMASIM_WITH_MPI=OFF, or CMake found no MPI: install libopenmpi-dev and rebuild): run it without mpirun, "
        "with --threads N");
#endif
  }
  const simulation::SweepDefinition d = simulation::load_sweep(c.sweep);
  io::check_outputs(sweep_outputs(c.output), sweep_inputs(c.sweep, d));
  return report_sweep(c, simulation::run_sweep(d, options));
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"smasim: a research simulator for shape-memory-alloy actuators"};
  app.require_subcommand(0, 1);
  bool show_version = false;
  app.add_flag("--version", show_version, "print the version and git revision");

  auto* run = app.add_subcommand("run", "simulate a scenario file, write one HDF5 file");
  std::filesystem::path scenario_path, run_output;
  bool quiet = false;
  run->add_option("scenario", scenario_path, "scenario file (TOML, see data/scenarios/README.md)")
      ->required();
  run->add_option("-o,--output", run_output, "HDF5 file to write")->required();
  run->add_flag("-q,--quiet", quiet, "print nothing but errors");

  auto* rerun = app.add_subcommand(
      "rerun", "run again from a `smasim run` output's stored inputs alone, write a new HDF5 file");
  std::filesystem::path rerun_input, rerun_output;
  rerun->add_option("recorded", rerun_input, "HDF5 file written by `smasim run`")->required();
  rerun->add_option("-o,--output", rerun_output, "HDF5 file to write")->required();
  rerun->add_flag("-q,--quiet", quiet, "print nothing but errors");

  auto* hysteresis = app.add_subcommand(
      "hysteresis", "major and minor hysteresis loops (paper Figs. 3-4): DIR/hysteresis.h5 + PNGs");
  std::filesystem::path hysteresis_dir;
  bool no_plots = false;
  hysteresis->add_option("-o,--output", hysteresis_dir, "output directory")->required();
  hysteresis->add_flag("--no-plots", no_plots, "write the HDF5 file only");

  auto* paper = app.add_subcommand(
      "paper", "everything the paper shows (Figs. 3-4, 6-10, Table 1): DIR/paper.h5 + PNGs");
  std::filesystem::path paper_dir;
  bool paper_no_plots = false;
  paper->add_option("-o,--output", paper_dir, "output directory")->required();
  paper->add_flag("--no-plots", paper_no_plots, "write the HDF5 file and table only");
  // --threads as for `smasim sweep`: runs at once, one per thread; the
  // studies default to the machine's cores (0), the sweep to 1.
  // solvers: one run at a time by default, so that every wall time is
  // measured with the machine to itself (a work-precision study times runs).
  unsigned paper_threads = 0, tune_threads = 0, solvers_threads = 1;
  const auto add_threads = [](CLI::App* command, unsigned& threads,
                               const char* help = "independent runs at once, one per thread (default: the machine's cores)") {
    command->add_option("--threads", threads, help)->check(CLI::Range(1, 1024));
  };
  add_threads(paper, paper_threads);

  auto* tune = app.add_subcommand(
      "tune", "TDC gain map and SMCTE-BL boundary layer (paper 4.2): DIR/tune.h5, gains.toml, PNG");
  std::filesystem::path tune_dir;
  bool tune_no_plots = false;
  tune->add_option("-o,--output", tune_dir, "output directory")->required();
  tune->add_flag("--no-plots", tune_no_plots, "write the HDF5 file and gains only");
  add_threads(tune, tune_threads);

  auto* solvers = app.add_subcommand(
      "solvers", "work-precision study of every integrator (ida, cvode, dopri5, rk4, rosenbrock4, arkode): DIR/solvers.h5 + PNGs; "
                 "--problems: HIRES, ROBER, Van der Pol, Robertson DAE: DIR/problems.h5 + PNG");
  std::filesystem::path solvers_dir;
  bool solvers_problems = false, solvers_no_plots = false;
  int solvers_repeats = 3;
  solvers->add_option("-o,--output", solvers_dir, "output directory")->required();
  solvers->add_flag("--problems", solvers_problems, "the standard stiff problems instead of the plant");
  solvers->add_option("--repeats", solvers_repeats, "runs per point (wall time = median)")
      ->check(CLI::PositiveNumber);
  solvers->add_flag("--no-plots", solvers_no_plots, "write the HDF5 file only");
  add_threads(solvers, solvers_threads,
              "independent runs at once, one per thread (default 1: each timed run has the machine to itself)");

  auto* compare = app.add_subcommand(
      "compare", "simulate measured isobaric tests (strain errors, transformation temperatures) or "
                 "actuator tests (output RMSE): OUT.h5 + PNGs");
  std::vector<std::filesystem::path> compare_data;
  std::filesystem::path compare_params, compare_out;
  std::string compare_stress = "nominal";
  bool compare_no_plots = false;
  compare->add_option("data", compare_data, "dataset descriptions (.toml) or text files")->required();
  compare->add_option("--params", compare_params, "parameter file (default: embedded MODEL.md 5)");
  compare->add_option("-o,--output", compare_out, "HDF5 file to write")->required();
  compare->add_option("--stress", compare_stress, "nominal or measured stress")
      ->check(CLI::IsMember({"nominal", "measured"}));
  std::string compare_kinetics = "modified";
  compare->add_option("--kinetics", compare_kinetics, "kinetics law (models/README.md)")
      ->check(CLI::IsMember(std::vector<std::string>(models::kinetics_names.begin(),
                                                     models::kinetics_names.end())));
  compare->add_flag("--no-plots", compare_no_plots, "write the HDF5 file only");
  double compare_input_tolerance = validation::ActuatorOptions{}.input_tolerance;
  compare->add_option("--input-tolerance", compare_input_tolerance,
                      "actuator datasets: merge input samples within this fraction of the largest input "
                      "into one piece (0: a breakpoint at every change; validation/regression_actuator.h)")
      ->check(CLI::Range(0.0, 1.0));

  auto* fit = app.add_subcommand(
      "fit", "identify parameters from measured isobaric or actuator tests (Ceres, bounded Levenberg-Marquardt)");
  std::vector<std::filesystem::path> fit_data;
  std::filesystem::path fit_spec, fit_params, fit_out, fit_params_out;
  bool fit_no_plots = false;
  fit->add_option("data", fit_data, "dataset descriptions (.toml) or text files")->required();
  fit->add_option("--fit", fit_spec, "fit specification (see data/fit/default.toml)")->required();
  fit->add_option("--params", fit_params, "starting parameter file (default: embedded)");
  fit->add_option("-o,--output", fit_out, "HDF5 file to write")->required();
  fit->add_option("--params-out", fit_params_out, "fitted parameter file to write")->required();
  fit->add_flag("--no-plots", fit_no_plots, "write the files only");

  auto* plot = app.add_subcommand(
      "plot", "figures from smasim HDF5 files (a study's own figures, or every run's), after the fact");
  validation::PlotOptions plot_options;
  std::string plot_runs;
  plot->add_option("files", plot_options.files, "HDF5 files written by smasim")->required();
  plot->add_option("-o,--output", plot_options.output_directory,
                   "directory of the figures (default: the first file's directory)");
  plot->add_option("--runs", plot_runs, "only the run groups whose path matches this glob (fnmatch)");
  plot->add_option("--format", plot_options.format, "png, pdf or svg")
      ->check(CLI::IsMember({"png", "pdf", "svg"}));
  plot->add_option("--report", plot_options.report, "also write the plotted lines' data (TSV)");

  auto* sweep = app.add_subcommand(
      "sweep", "run the cases of a sweep file (grid, one-at-a-time or Monte-Carlo design over scenario, parameter "
               "and gain keys) on threads or MPI ranks, resumably: one HDF5 file (data/sweeps/README.md)");
  SweepCommand sweep_options;
  sweep->add_option("sweep", sweep_options.sweep, "sweep file (TOML, see data/sweeps/README.md)")->required();
  sweep->add_option("-o,--output", sweep_options.output,
                    "HDF5 file to write (with --export-case: the directory for the case's files)")
      ->required();
  sweep->add_option("--threads", sweep_options.threads, "cases run at once (one per thread; under mpirun one per rank)")
      ->check(CLI::Range(1, 1024));
  sweep->add_flag("--restart", sweep_options.restart, "discard the journal of an unfinished run and start over");
  sweep->add_option("--export-case", sweep_options.export_case,
                    "write case K's scenario (and its parameter and gain files) into the -o directory instead")
      ->check(CLI::NonNegativeNumber);
  sweep->add_flag("-q,--quiet", sweep_options.quiet, "print nothing but errors (no progress)");

  bool report_errors = true;
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }

  try {
    if (show_version) {
      std::cout << simulation::version_string() << "\n";
      return 0;
    }
    if (*run) return run_scenario(scenario_path, run_output, quiet);
    if (*sweep) return sweep_command(argc, argv, sweep_options, report_errors);
    if (*plot) {
      if (plot->count("--runs")) plot_options.runs = plot_runs;
      return validation::run_plot_command(plot_options, std::cout, std::cerr);
    }
    if (*rerun) return rerun_scenario(rerun_input, rerun_output, quiet);
    if (*hysteresis) {
      io::check_outputs(study_outputs(hysteresis_dir, "hysteresis.h5", {}, !no_plots,
                                      validation::hysteresis_figure_files()),
                        {}, true);
      return validation::run_hysteresis_study({.output_directory = hysteresis_dir, .plots = !no_plots},
                                              std::cout);
    }
    if (*paper) {
      io::check_outputs(study_outputs(paper_dir, "paper.h5", {"table1.txt"}, !paper_no_plots,
                                      validation::paper_figure_files()),
                        {}, true);
      return validation::run_paper_study(
          {.output_directory = paper_dir, .plots = !paper_no_plots, .threads = paper_threads},
                                         std::cout);
    }
    if (*tune) {
      io::check_outputs(study_outputs(tune_dir, "tune.h5", {"gains.toml"}, !tune_no_plots, {"tune.png"}),
                        {}, true);
      return validation::run_tuning_study(
          {.output_directory = tune_dir, .plots = !tune_no_plots, .threads = tune_threads},
                                          std::cout);
    }
    if (*compare) {
      const validation::MeasuredDataScan scan = validation::scan_measured_data(compare_data);
      check_actuator_alone(scan, compare_data.size());
      io::check_outputs(regression_outputs(compare_out, !compare_no_plots),
                        regression_inputs(scan, compare_params));
      if (const auto& actuator = scan.actuator_dataset) {
        validation::ActuatorOptions options;
        options.variant = models::kinetics_from_string(compare_kinetics);
        options.input_tolerance = compare_input_tolerance;
        return validation::run_compare_actuator(*actuator, compare_params, compare_out, options,
                                                !compare_no_plots, std::cout);
      }
      validation::CompareOptions options;
      options.regression.variant = models::kinetics_from_string(compare_kinetics);
      options.regression.stress = compare_stress == "measured" ? validation::StressInput::measured
                                                               : validation::StressInput::nominal;
      options.plots = !compare_no_plots;
      return validation::run_compare(compare_data, compare_params, compare_out, options, std::cout);
    }
    if (*fit) {
      std::vector<fs::path> outputs = regression_outputs(fit_out, !fit_no_plots);
      outputs.push_back(fit_params_out);
      const validation::MeasuredDataScan scan = validation::scan_measured_data(fit_data);
      check_actuator_alone(scan, fit_data.size());
      io::check_outputs(outputs, regression_inputs(scan, fit_params, fit_spec));
      if (const auto& actuator = scan.actuator_dataset)
        return validation::run_fit_actuator(*actuator, fit_spec, fit_params, fit_out, fit_params_out,
                                            !fit_no_plots, std::cout);
      return validation::run_fit(fit_data, fit_spec, fit_params, fit_out, fit_params_out,
                                 {.plots = !fit_no_plots}, std::cout);
    }
    if (*solvers) {
      const validation::SolverStudyOptions options{.output_directory = solvers_dir,
                                                   .plots = !solvers_no_plots,
                                                   .problems = solvers_problems,
                                                   .repeats = solvers_repeats,
                                                   .threads = solvers_threads};
      io::check_outputs(solvers_problems
                            ? study_outputs(solvers_dir, "problems.h5", {}, !solvers_no_plots, {"problems.png"})
                            : study_outputs(solvers_dir, "solvers.h5", {}, !solvers_no_plots,
                                            {"work_precision_evaluations.png", "work_precision_wall_time.png"}),
                        {}, true);
      return solvers_problems ? validation::run_problem_study(options, std::cout)
                              : validation::run_solver_study(options, std::cout);
    }
    std::cout << app.help();
    return 2;
  } catch (const io::InputError& e) {
    // Every input is checked before any output exists: only this is exit 2.
    if (report_errors) std::cerr << "smasim: bad input:\n" << e.what() << "\n";
    return 2;
  } catch (const io::Hdf5Error& e) {
    // io::check_outputs has refused every bad output path: what is left is
    // a failure at run time (a full disk, an I/O error).
    if (report_errors) std::cerr << "smasim: cannot write output: " << e.what() << "\n";
    return 1;
  } catch (const io::OutputError& e) {
    std::cerr << "smasim: cannot write output: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    // A failure at run time, not the user's input (a run's own failures are
    // kept in its record and returned as 1 above).
    if (report_errors) std::cerr << "smasim: error: " << e.what() << "\n";
    return 1;
  }
}
