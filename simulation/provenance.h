#pragma once
/// What an output file records of how it was made (README, "Output
/// layout"): the full text of every input of the command, the parameter set
/// it resolved (every value used, defaults included, as a parameter file
/// simulation::parse_parameters accepts), the solver settings as full-precision
/// numbers, and the build. `smasim rerun` (simulation/rerun.h) rebuilds a
/// run from these alone.

#include <filesystem>
#include <string>
#include <vector>

#include "io/run_record.h"
#include "models/parameters.h"
#include "simulation/scenario.h"

namespace smasim::simulation {

/// The `command` file attribute of a `smasim run` output (what rerun accepts).
inline constexpr const char* kRunCommand = "run";

/// Collects a command's inputs for FileHeader::inputs: each a unique name
/// under /inputs; an input added twice (same role, source and text) is kept
/// once, and a second distinct input of a name gets "_2", "_3", ...
class InputList {
 public:
  /// A text input stored in full (a scenario, parameter file, gain file, fit
  /// specification, dataset description).
  void add_text(const std::string& name, const std::string& role, const std::string& source,
                const std::string& text);
  /// A file identified by size and SHA-256 only (a measured data file).
  void add_digest(const std::string& name, const std::string& role, const std::filesystem::path& path);
  /// The scenario's text and the files it names (parameters, gains);
  /// `suffix` is appended to each name ("" for `smasim run`).
  void add_scenario(const Scenario& s, const std::string& suffix = "");
  /// `resolved_parameters`: simulation::to_toml(p), source "resolved for <used_by>";
  /// a set already listed gets ", <used_by>" added to its source instead.
  void add_resolved_parameters(const models::PlantParameters& p, const std::string& used_by);

  const std::vector<io::InputFile>& files() const { return files_; }

 private:
  void add(io::InputFile f);
  std::vector<io::InputFile> files_;
};

/// The file header of a `smasim run` output: file_header() plus
/// command = "run", the scenario and the files it names, and
/// resolved_parameters.
io::FileHeader run_file_header(const Scenario& s);

/// The inputs of a study built from several scenarios (hysteresis, paper,
/// solvers): each scenario as scenario_<name>, the files they name, and
/// the resolved parameter sets.
void add_study_scenarios(InputList& inputs, const std::vector<Scenario>& scenarios);

/// Compiler, build type and library versions (SUNDIALS, HDF5, Boost,
/// Eigen): what besides the source could change the numbers.
std::string build_description();

}  // namespace smasim::simulation
