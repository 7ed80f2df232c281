#pragma once
/// A sweep file (data/sweeps/README.md): a base scenario and a design over
/// any of its scenario keys, the plant-parameter keys of its parameter file
/// and the gain keys of its gain file; read with every key checked, and
/// turned into the cases it describes. A case is a complete scenario (its
/// text, and the parameter and gain texts it names), built from the stored
/// texts alone, so that it is the same wherever and whenever it is run.
///
/// Designs, for axes a = 1..m:
/// - grid: every combination of the axes' values, the first axis varying
///   slowest (case k = Σ_a j_a Π_{b>a} n_b);
/// - one_at_a_time: case 0 the base, then each axis's values in turn with
///   every other key at the base (1 + Σ n_a cases);
/// - monte_carlo: `samples` cases, each axis drawn from its distribution
///   (uniform, normal, log_uniform, seed) by a counter-based generator of
///   (design seed, case index, axis), so that case k's inputs do not depend
///   on how many cases there are or who runs them.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "io/toml_support.h"
#include "simulation/scenario.h"

namespace smasim::simulation {

/// More cases than this are refused: every case's scenario is built and
/// checked before the sweep starts (about 1 ms each), and the table is
/// held in memory.
inline constexpr std::size_t kMaxSweepCases = 100000;

enum class SweepKeySpace { scenario, parameters, gains };
enum class SweepDesignKind { grid, one_at_a_time, monte_carlo };
enum class SweepDistribution { uniform, normal, log_uniform, seed };

/// One varied key.
struct SweepAxis {
  std::string key;                ///< as written: "parameters.material.E"
  SweepKeySpace space = SweepKeySpace::scenario;
  std::vector<std::string> path;  ///< the key inside its file: {"material", "E"}
  std::vector<io::TomlValue> values;  ///< grid, one_at_a_time
  SweepDistribution distribution = SweepDistribution::uniform;  ///< monte_carlo
  double low = 0.0, high = 0.0;          ///< uniform, log_uniform; normal: truncation (±∞: none)
  double mean = 0.0, std_dev = 0.0;      ///< normal
  std::optional<io::TomlValue> base;     ///< the key's value in the base files, if it has one
};

/// A key set to one value in every case ([set]).
struct SweepSetting {
  std::string key;
  SweepKeySpace space = SweepKeySpace::scenario;
  std::vector<std::string> path;
  io::TomlValue value;
};

struct SweepDefinition {
  std::string source;   ///< the sweep file as named
  std::string text;     ///< its full text
  std::string description;
  std::filesystem::path scenario_path;  ///< resolved against the sweep file's folder
  std::string scenario_text;
  Scenario base;        ///< the base scenario as read
  /// Every file the cases read (the base's parameter and gain files, and
  /// any file a scenario-key axis names), path or "embedded:..." → text,
  /// read once when the sweep is loaded: the cases never read the disk.
  std::map<std::string, std::string> files;
  std::string parameters_source;  ///< resolved path, or "default"
  std::string gains_source;       ///< resolved path or kEmbeddedDefaultGains; "" open loop
  SweepDesignKind design = SweepDesignKind::grid;
  std::vector<SweepSetting> settings;  ///< applied first, then the axes
  std::vector<SweepAxis> axes;
  std::size_t samples = 0;     ///< monte_carlo
  std::uint64_t seed = 0;      ///< monte_carlo
  bool trajectories = false;   ///< [output] trajectories: each case's run groups too
  std::size_t cases = 0;
  /// SHA-256 of everything that decides the cases' results (the sweep
  /// text, the base scenario and every file in `files`): the journal of an
  /// interrupted sweep is only continued by the same definition.
  std::string digest;

  /// The base-file roots the overrides are applied to.
  io::TomlValue scenario_root;
  io::TomlValue parameters_root;  ///< every parameter, defaults included
  io::TomlValue gains_root;       ///< closed loop only
};

/// One case: the value of every axis (nullopt: the key keeps the base's
/// value, which the base file does not write: one_at_a_time only) and the
/// texts of the scenario it runs.
struct SweepCase {
  std::size_t index = 0;
  std::vector<std::optional<io::TomlValue>> inputs;  ///< one per axis
  std::string scenario_text;
  std::string parameters_text;  ///< set when a parameter key is varied
  std::string gains_text;       ///< set when a gain key is varied
};

/// Reads and checks a sweep file and its base scenario, builds every case
/// and checks each as a scenario (and that it can run: check_runnable).
/// Throws io::InputError listing every problem: file, key, what is allowed,
/// what was found; a case that is no valid scenario is named by its index
/// and inputs.
SweepDefinition load_sweep(const std::filesystem::path& path);

/// The value of every axis in case `index` < d.cases (nullopt: the base's).
std::vector<std::optional<io::TomlValue>> sweep_case_inputs(const SweepDefinition& d, std::size_t index);

/// The inputs and texts of case `index` < d.cases.
SweepCase sweep_case(const SweepDefinition& d, std::size_t index);

/// The case as a scenario, parsed from its texts (no disk access).
/// Throws io::InputError when it is not a valid one.
Scenario case_scenario(const SweepDefinition& d, const SweepCase& c);

/// Writes case `index` as stand-alone files in `directory`: `case_<k>.toml`
/// and, when varied, `case_<k>.parameters.toml` / `case_<k>.gains.toml`;
/// files the case uses unchanged are named by absolute path. Returns the
/// scenario file's path; `smasim run` on it runs exactly the case.
std::filesystem::path export_case(const SweepDefinition& d, std::size_t index,
                                  const std::filesystem::path& directory);

/// The value as TOML text (for messages and string columns).
std::string toml_text(const io::TomlValue& v);

std::string_view to_string(SweepDesignKind kind);

}  // namespace smasim::simulation
