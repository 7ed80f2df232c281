#pragma once
/// `mpirun -n N smasim sweep ...`: the cases of a sweep across the ranks of
/// MPI_COMM_WORLD with dynamic load balancing (case costs differ tenfold
/// between control laws). Built only when CMake finds MPI (target
/// smasim_sweep_mpi, SMASIM_HAVE_MPI); nothing else in smasim depends on it.
///
/// Rank 0 owns the journal and the output (simulation/sweep.h,
/// SweepSession) and runs cases itself on a second thread; its main thread
/// hands out case indices: a worker rank sends its last result (empty at
/// first) and receives the next index, or −1 to stop. Results travel as
/// encode_case bytes, so the file is bitwise the threaded run's.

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

/// Runs the sweep on every rank of `mpi` (each rank has loaded the same
/// definition). The summary on rank 0, nullopt elsewhere. An error that
/// stops rank 0 before the cases start (a journal of another definition)
/// stops every rank: rank 0 rethrows it, the others return nullopt. A
/// failure on rank 0 later (a full disk) aborts the job (MPI_Abort).
std::optional<SweepSummary> run_sweep_mpi(const MpiSession& mpi, const SweepDefinition& d,
                                          const SweepOptions& options);

}  // namespace smasim::simulation
