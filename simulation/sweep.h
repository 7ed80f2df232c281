#pragma once
/// `smasim sweep`: the cases of a sweep definition (simulation/sweep_design.h)
/// run on a pool of threads (or MPI ranks, simulation/mpi/sweep_mpi.h),
/// journaled as they finish, and gathered into one HDF5 file.
///
/// Determinism: a case is self-contained (its scenario is built from the
/// stored texts, its noise seed is its own), so its result does not depend
/// on which thread or rank runs it, nor when; the file is written in case
/// order. Results are bitwise equal for any number of threads or ranks
/// (only wall times differ).
///
/// Crash safety: every finished case is appended to `<OUT>.journal`
/// (a header with the definition's digest, then one checksummed record per
/// case; synced in batches, at most 0.2 s after it is written), so a sweep
/// killed at any point and run again with the
/// same command continues with the cases not in the journal; a torn last
/// record is dropped. The HDF5 file is written from the journal when every
/// case is in it, atomically (io/hdf5_file.h), and only then is the
/// journal removed.
///
/// The output file (data/sweeps/README.md, "Output"):
///
///     /                 command = "sweep", design, cases, failed_cases, ...
///     /inputs/...       the sweep file, the base scenario, its parameter
///                       and gain files (as for `smasim run`)
///     /cases/index      case k = 0..N-1
///     /cases/status     "complete" | "failed"
///     /cases/message    why a case failed ("" otherwise)
///     /cases/wall_time  [s] the case's wall time (the one column that
///                       differs between runs)
///     /cases/inputs/<key>    each varied key: float64 when every value is
///                            a number, else the TOML text of each value
///     /cases/metrics/<name>  closed loop: MODEL.md §4 (t_settle, ... and
///                            true_*); open loop: θ, T, ξ final/min/max
///     /cases/stats/<name>    the integrator statistics of each case
///     /runs/case_<k>/<variant>/...   with [output] trajectories = true:
///                            each case's run group, as `smasim run` writes it

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

#include "io/run_record.h"
#include "simulation/sweep_design.h"

namespace smasim::simulation {

/// What one case gave.
struct CaseResult {
  std::uint64_t index = 0;
  bool completed = false;
  std::string message;                ///< why it failed
  std::vector<std::string> warnings;
  std::vector<io::Scalar> metrics;
  std::vector<io::Scalar> stats;      ///< integrator statistics (wall_time included)
  double wall_time_s = 0.0;           ///< the whole case, scenario building included
  std::vector<io::RunRecord> runs;    ///< [output] trajectories = true only
};

/// Runs case `index` (never throws: any failure is recorded in the result).
CaseResult run_case(const SweepDefinition& d, std::size_t index);

/// A byte string that decode_case turns back into the same result, every
/// double bit for bit (for the journal and for MPI messages).
std::string encode_case(const CaseResult& r);
/// std::runtime_error when `bytes` is not what encode_case wrote.
CaseResult decode_case(std::string_view bytes);

/// `<out>.journal`.
std::filesystem::path journal_path(const std::filesystem::path& out);

struct SweepOptions {
  std::filesystem::path output;
  int threads = 1;
  bool quiet = false;       ///< no progress, no summary
  bool restart = false;     ///< discard a journal left by an earlier run
  bool progress = true;     ///< show progress on stderr when it is a terminal
};

struct SweepSummary {
  std::size_t cases = 0;
  std::size_t resumed = 0;  ///< found finished in the journal
  std::size_t ran = 0;      ///< run now
  std::size_t failed = 0;
  double wall_time_s = 0.0;
};

/// The coordinating side of a sweep: the journal, the progress line and
/// the final file. One per sweep, on the thread (rank) that writes.
class SweepSession {
 public:
  /// Opens (or creates) the journal and locks it. Throws io::InputError
  /// (exit 2) when the journal was written for another definition, or
  /// another process holds it; io::OutputError when it cannot be written.
  SweepSession(const SweepDefinition& d, const SweepOptions& options);
  ~SweepSession();
  SweepSession(const SweepSession&) = delete;
  SweepSession& operator=(const SweepSession&) = delete;

  /// The cases not yet in the journal, in increasing order.
  std::vector<std::size_t> pending() const;
  /// Journals a finished case (thread-safe; written before it returns, so
  /// that a rerun after the process is killed finds it; synced to disk by
  /// a flusher thread within 0.2 s, see data/sweeps/README.md "Crash
  /// safety") and advances the progress line. Throws io::OutputError when
  /// the journal cannot be written or an earlier sync failed.
  void record(const CaseResult& r);
  /// Writes the HDF5 file from the journal (every case must be in it),
  /// then removes the journal.
  SweepSummary finish();

 private:
  struct State;
  std::unique_ptr<State> state_;
};

/// The whole sweep on `options.threads` threads (simulation/parallel_for.h),
/// each pulling the next pending case.
SweepSummary run_sweep(const SweepDefinition& d, const SweepOptions& options);

/// True when this process was started by an MPI launcher (mpirun, srun:
/// OMPI_COMM_WORLD_SIZE or PMI_SIZE in the environment) with more than one
/// process.
bool launched_under_mpi();

/// This process's rank as its MPI launcher set it in the environment
/// (OMPI_COMM_WORLD_RANK, PMI_RANK or PMIX_RANK), 0 when there is none:
/// for printing an error once in a binary built without MPI.
int launcher_rank();

}  // namespace smasim::simulation
