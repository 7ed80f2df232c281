#pragma once
/// `mpirun -n N smasim sweep ...`: the cases of a sweep across the ranks of
/// MPI_COMM_WORLD with dynamic load balancing (case costs differ tenfold
/// between control laws). Built only when CMake finds MPI and
/// SMASIM_WITH_MPI is on (target smasim_sweep_mpi, SMASIM_HAVE_MPI);
/// nothing else in smasim depends on it.
///
/// Rank 0 owns the journal and the output (simulation/sweep.h,
/// SweepSession) and runs cases itself on a second thread; its main thread
/// hands out case indices: a worker rank sends its last result (empty at
/// first) and receives the next index, or −1 to stop. Results travel as
/// encode_case bytes, so the file is bitwise the threaded run's.
///
/// Errors never leave a rank waiting for another:
///  - before the cases start (a bad sweep file, a refused output, a
///    journal of another definition, ranks that loaded different
///    definitions), the ranks agree on the outcome collectively: every rank
///    throws, the error is printed once (rank 0), a rank whose own error
///    differs prints it naming its rank, and every process exits with the
///    same code (2 for bad input, else 1);
///  - once cases run, an error outside a case (a full disk on rank 0, a
///    result that cannot be decoded, memory) is printed naming the rank and
///    the case, and the job is ended with MPI_Abort (exit code 1). A case
///    that fails in the simulation is recorded as failed, as on threads.
///
/// Testing aid: a worker rank (not rank 0) started with the environment
/// variable SMASIM_SWEEP_TEST_WORKER_FAILS_AFTER = n fails as a rank whose
/// MPI or memory fails would, by an exception in place of its (n+1)-th case
/// (tests/test_sweep.cpp, SweepMpi.AFailureOnAWorkerRankAbortsTheJob...):
/// the only way to reach that error path on demand, since Open MPI's
/// default error handler ends the job itself before smasim sees an error.

#include <functional>
#include <optional>

#include "simulation/sweep.h"

namespace smasim::simulation {

/// MPI_Init_thread (MPI_THREAD_FUNNELED: only the main thread calls MPI) on
/// construction, MPI_Finalize on destruction.
class MpiSession {
 public:
  MpiSession(int& argc, char**& argv);
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  int rank() const { return rank_; }
  int size() const { return size_; }

 private:
  int rank_ = 0, size_ = 1;
};

/// Collective (every rank must call it): runs `load` on every rank (it
/// loads the sweep file and checks the outputs), then checks that every
/// rank loaded the definition rank 0 did (same digest). Throws on every
/// rank when it failed on any: io::InputError when one of the errors is
/// bad input, std::runtime_error otherwise; rank 0's exception is its own
/// (or names the rank that failed), the other ranks' are not meant to be
/// printed.
SweepDefinition load_sweep_on_every_rank(const MpiSession& mpi, const std::function<SweepDefinition()>& load);

/// Runs the sweep on every rank of `mpi` (each rank has loaded the same
/// definition, load_sweep_on_every_rank). The summary on rank 0, nullopt
/// elsewhere. An error opening the journal on rank 0 throws on every rank,
/// as above; an error once the cases run aborts the job (MPI_Abort).
std::optional<SweepSummary> run_sweep_mpi(const MpiSession& mpi, const SweepDefinition& d,
                                          const SweepOptions& options);

}  // namespace smasim::simulation
