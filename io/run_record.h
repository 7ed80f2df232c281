#pragma once
/// The plain, physics-free description of one run as it goes to HDF5
/// (ARCHITECTURE.md, "Output"). `validation/` fills it from a simulation
/// result; `io/` writes and reads it and knows nothing of SMAs or solvers.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace smasim::io {

/// One sampled quantity: a 1-D dataset with a `units` attribute.
struct Channel {
  std::string name;   ///< dataset name, e.g. "theta"
  std::string units;  ///< e.g. "rad", "degC", "MPa", "1"
  std::vector<double> values;
};

/// One row of the `events` compound table.
struct EventRow {
  double t = 0.0;             ///< [s]
  std::string indicator;      ///< name of the indicator that fired, or "sample"/"breakpoint"
  std::string from;           ///< process before
  std::string to;             ///< process after
  double xi_before = 0.0;     ///< martensite fraction before [-]
  double xi_after = 0.0;      ///< after [-]
  double memory_after = 0.0;  ///< the new branch memory (ξ_M, ξ_A or ξ_hold) [-]
};

/// A named scalar with units (statistics, metrics).
struct Scalar {
  std::string name;
  double value = 0.0;
  std::string units;  ///< "1" for counts
};

/// One run: an HDF5 group at `path` (e.g. "minor_isobaric/original").
struct RunRecord {
  std::string path;
  std::vector<Channel> channels;        ///< all of equal length
  std::vector<EventRow> events;
  std::vector<Scalar> stats;            ///< written as group `stats`, one attribute each
  std::vector<Scalar> metrics;          ///< written as group `metrics`
  std::map<std::string, std::string> attributes;  ///< free text attributes of the group
  bool failed = false;                  ///< the run stopped early
  std::string failure_message;          ///< where and why, when failed
};

/// One input of the command that wrote a file (a scenario, parameter file,
/// gain file, fit specification, dataset description, measured data file,
/// or the parameter set the command resolved), stored under `/inputs`.
struct InputFile {
  std::string name;    ///< dataset name under /inputs, e.g. "scenario"; unique, no '/'
  std::string role;    ///< "scenario", "parameters", "gains", "fit_specification",
                       ///< "dataset_description", "measured_data", "resolved_parameters", ...
  std::string source;  ///< the path as the command used it, or "embedded:data/..."
  std::string text;    ///< the full content; empty when !text_stored
  bool text_stored = true;      ///< false: too large to embed, identified by size and digest
  std::uint64_t size_bytes = 0; ///< of the content
  std::string sha256;           ///< of the content, 64 lower-case hex digits
};

/// File-level content (ARCHITECTURE.md: version, scenario text, solver, time).
struct FileHeader {
  std::string smasim_version;
  std::string git_revision;
  std::string scenario_text;            ///< full text of the scenario file(s)
  std::map<std::string, std::string> attributes;  ///< e.g. solver, study
  std::map<std::string, double> numeric_attributes;  ///< float64, e.g. rtol, atol
  std::vector<InputFile> inputs;        ///< written as /inputs/<name>
};

}  // namespace smasim::io
