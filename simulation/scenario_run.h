#pragma once
/// One scenario variant, open or closed loop, as the `smasim run` command
/// runs it: simulate, then turn the result into its HDF5 group.

#include <ostream>
#include <string>

#include "io/hdf5_file.h"
#include "io/run_record.h"
#include "solver/integrator_statistics.h"
#include "simulation/closed_loop.h"
#include "simulation/scenario.h"

namespace smasim::simulation {

struct ScenarioRunResult {
  io::RunRecord record;
  bool completed = false;
  std::string message;  ///< why it failed, when it did
  std::vector<std::string> warnings;  ///< what the run reported while going on
  solver::IntegratorStatistics statistics;
  std::size_t process_changes = 0;
  std::size_t rows = 0;
};

/// The closed-loop settings a [controller] table describes (gains read
/// from its gain file; io::InputError naming that file if it is bad).
ClosedLoopSettings closed_loop_settings(const Scenario& s);

/// Builds what a run of `s` builds before it starts (for a closed loop the
/// law, the sensor and the inner loop, each checking its options), so that
/// settings no run could use are refused as bad input before any output
/// file exists. Throws io::InputError naming the scenario file.
void check_runnable(const Scenario& s);

/// Simulates the scenario with one variant; `pid_zn` runs its ultimate-gain
/// search first (reported on `log`). The rows are kept in memory (every
/// `[output] every`-th, the event rows and the last): a scenario storing
/// more than kMaxRowsInMemory rows is refused before it starts
/// (io::InputError, simulation/simulation.h require_rows_fit_in_memory).
ScenarioRunResult run_scenario(const Scenario& s, models::KineticsVariant variant,
                               const std::string& group_path, std::ostream& log);

/// As run_scenario, but the run is written into `writer` as the group
/// `group_path` while it goes on: each row goes to an io::RunStream as the
/// driver produces it (decimated by `[output] every`), so memory does not
/// grow with t_end (one chunk per channel, the event table, and the
/// metrics' window). The file's content is what write_run(run_scenario(…)
/// .record) writes. The result's `record` holds everything but the
/// channels (they are in the file). An exception (an HDF5 failure) leaves
/// the group marked failed with the rows written so far.
ScenarioRunResult stream_scenario(io::Hdf5Writer& writer, const Scenario& s, models::KineticsVariant variant,
                                  const std::string& group_path, std::ostream& log);

}  // namespace smasim::simulation
