#pragma once
/// `smasim rerun OUT.h5 -o NEW.h5`: rebuilds the scenario of a `smasim run`
/// output from what the file stores (simulation/provenance.h) and nothing
/// else: the scenario text, the parameter and gain files it names (the
/// stored copies, never the files on disk) and the resolved parameter set.
/// Run again by the same binary, every dataset and run attribute of NEW.h5
/// equals OUT.h5's bit for bit, except stats/wall_time (tests/test_provenance.cpp).

#include <filesystem>
#include <string>
#include <vector>

#include "simulation/scenario.h"

namespace smasim::simulation {

struct RecordedRun {
  Scenario scenario;                  ///< as the original run used it
  std::vector<std::string> warnings;  ///< what may make the numbers differ (version, build, defaults)
};

/// Reads the scenario a `smasim run` output was made from. Throws
/// io::InputError naming the file when it is not an HDF5 file, was not
/// written by `smasim run` (file attribute command), lacks /inputs/scenario
/// or a stored copy of a file the scenario names, when a stored text does
/// not match its recorded SHA-256, or when the stored texts do not parse.
/// Warns when smasim_version, git_revision or build differ from this binary,
/// and when this binary resolves other parameter values than the recorded
/// resolved_parameters (which are then used).
RecordedRun load_recorded_run(const std::filesystem::path& path);

}  // namespace smasim::simulation
