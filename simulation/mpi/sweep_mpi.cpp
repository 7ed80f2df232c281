#include "simulation/mpi/sweep_mpi.h"

#include <mpi.h>

#include <atomic>
#include <chrono>
#include <climits>
#include <cstdint>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "io/input_error.h"

namespace smasim::simulation {

namespace {

constexpr int kTagResult = 1;  ///< worker → 0: the last case's bytes (empty: the first request)
constexpr int kTagWork = 2;    ///< 0 → worker: the next case index, −1 to stop

void check(int rc, const char* what) {
  if (rc != MPI_SUCCESS) {
    char text[MPI_MAX_ERROR_STRING];
    int n = 0;
    MPI_Error_string(rc, text, &n);
    throw std::runtime_error(std::string("MPI: ") + what + ": " + std::string(text, n));
  }
}

std::string error_text(const std::exception_ptr& e) {
  try {
    std::rethrow_exception(e);
  } catch (const std::exception& x) {
    return x.what();
  } catch (...) {
    return "an exception that is not a std::exception";
  }
}

/// The exit code an error stands for (app/main.cpp): 2 bad input, 1 the rest.
int exit_code(const std::exception_ptr& e) {
  if (!e) return 0;
  try {
    std::rethrow_exception(e);
  } catch (const io::InputError&) {
    return 2;
  } catch (...) {
    return 1;
  }
}

void broadcast(std::string& text) {
  std::uint64_t n = text.size();
  check(MPI_Bcast(&n, 1, MPI_UINT64_T, 0, MPI_COMM_WORLD), "broadcast a length");
  if (n > static_cast<std::uint64_t>(INT_MAX)) throw std::runtime_error("MPI: a message larger than 2 GiB");
  text.resize(static_cast<std::size_t>(n));
  check(MPI_Bcast(text.data(), static_cast<int>(n), MPI_CHAR, 0, MPI_COMM_WORLD), "broadcast a message");
}

/// Collective: returns on every rank when no rank has an error, else throws
/// on every rank (see load_sweep_on_every_rank). Rank 0's message is
/// broadcast so that another rank prints its own only when it differs
/// (a bad sweep file fails alike everywhere and is printed once).
void agree(const MpiSession& mpi, const std::exception_ptr& local) {
  const int mine = exit_code(local);
  int worst = 0;
  check(MPI_Allreduce(&mine, &worst, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD), "agree on the start");
  if (worst == 0) return;
  std::string first = mpi.rank() == 0 && local ? error_text(local) : "";
  broadcast(first);
  if (mpi.rank() != 0 && local && error_text(local) != first)
    std::cerr << "smasim: sweep: rank " << mpi.rank() << ": " << error_text(local) << "\n" << std::flush;
  if (mpi.rank() == 0 && mine == worst) std::rethrow_exception(local);
  const std::string what =
      (first.empty() ? std::string() : first + "\n") +
      "smasim sweep: another MPI rank cannot start the sweep (its error is printed above, naming its rank)";
  if (worst == 2) throw io::InputError(what);
  throw std::runtime_error(what);
}

/// Prints what went wrong where and ends every rank: a rank that waits
/// for another that has stopped would wait forever.
[[noreturn]] void abort_job(int rank, std::int64_t case_index, const std::string& what) {
  std::cerr << "smasim: sweep: rank " << rank;
  if (case_index >= 0) std::cerr << ", case " << case_index;
  std::cerr << ": " << what << "\nsmasim: sweep: ending every rank (MPI_Abort); run the same command again to "
            << "continue from the journal\n" << std::flush;
  MPI_Abort(MPI_COMM_WORLD, 1);
  std::abort();  // MPI_Abort does not return
}

/// The pending cases, handed out in order to whoever asks first.
class Dispenser {
 public:
  explicit Dispenser(std::vector<std::size_t> pending) : pending_(std::move(pending)) {}
  std::int64_t take() {
    std::lock_guard lock(mutex_);
    return next_ < pending_.size() ? static_cast<std::int64_t>(pending_[next_++]) : -1;
  }

 private:
  std::mutex mutex_;
  std::vector<std::size_t> pending_;
  std::size_t next_ = 0;
};

/// Rank 0's own worker thread. It may not call MPI (MPI_THREAD_FUNNELED):
/// an error is left here for the main thread, which aborts the job.
class LocalWorker {
 public:
  LocalWorker(const SweepDefinition& d, SweepSession& session, Dispenser& dispenser)
      : thread_([this, &d, &session, &dispenser] {
          std::int64_t k = -1;
          try {
            while ((k = dispenser.take()) >= 0) session.record(run_case(d, static_cast<std::size_t>(k)));
          } catch (...) {
            std::lock_guard lock(mutex_);
            error_ = std::current_exception();
            case_ = k;
            failed_ = true;
          }
        }) {}
  ~LocalWorker() {
    if (thread_.joinable()) thread_.join();
  }
  void join() { thread_.join(); }
  /// Aborts the job when the thread has failed.
  void abort_if_failed() {
    if (!failed_) return;
    std::lock_guard lock(mutex_);
    abort_job(0, case_, error_text(error_));
  }

 private:
  std::mutex mutex_;
  std::exception_ptr error_;
  std::int64_t case_ = -1;
  std::atomic<bool> failed_{false};
  std::thread thread_;
};

SweepSummary coordinate(const MpiSession& mpi, const SweepDefinition& d, SweepSession& session) {
  Dispenser dispenser(session.pending());
  // Rank 0 computes too: on two ranks that is half the work.
  LocalWorker local(d, session, dispenser);
  std::vector<std::int64_t> assigned(static_cast<std::size_t>(mpi.size()), -1);  ///< per rank: its case
  int source = 0;
  try {
    int active = mpi.size() - 1;
    std::string bytes;
    while (active > 0) {
      local.abort_if_failed();
      int arrived = 0;
      MPI_Status status;
      check(MPI_Iprobe(MPI_ANY_SOURCE, kTagResult, MPI_COMM_WORLD, &arrived, &status), "probe");
      if (!arrived) {
        // Polling, not a blocking receive: Open MPI spins in MPI_Recv, which
        // would take a core from the local worker.
        std::this_thread::sleep_for(std::chrono::microseconds(200));
        continue;
      }
      source = status.MPI_SOURCE;
      int count = 0;
      check(MPI_Get_count(&status, MPI_BYTE, &count), "result size");
      bytes.resize(static_cast<std::size_t>(count));
      check(MPI_Recv(bytes.data(), count, MPI_BYTE, source, kTagResult, MPI_COMM_WORLD, MPI_STATUS_IGNORE),
            "receive a result");
      if (count > 0) session.record(decode_case(bytes));
      const std::int64_t next = dispenser.take();
      assigned[static_cast<std::size_t>(source)] = next;
      check(MPI_Send(&next, 1, MPI_INT64_T, source, kTagWork, MPI_COMM_WORLD), "send work");
      if (next < 0) --active;
    }
  } catch (...) {
    abort_job(0, source > 0 ? assigned[static_cast<std::size_t>(source)] : -1,
              (source > 0 ? "the result from rank " + std::to_string(source) + ": " : std::string()) +
                  error_text(std::current_exception()));
  }
  local.join();
  local.abort_if_failed();
  return session.finish();
}

/// SMASIM_SWEEP_TEST_WORKER_FAILS_AFTER (sweep_mpi.h): the cases a worker
/// runs before it fails; −1 when unset.
long injected_failure_after() {
  const char* v = std::getenv("SMASIM_SWEEP_TEST_WORKER_FAILS_AFTER");
  if (!v || !*v) return -1;
  char* end = nullptr;
  const long n = std::strtol(v, &end, 10);
  if (*end != '\0' || n < 0)
    throw std::runtime_error(std::string("SMASIM_SWEEP_TEST_WORKER_FAILS_AFTER must be a count >= 0, got \"") + v +
                             "\"");
  return n;
}

void work(const MpiSession& mpi, const SweepDefinition& d) {
  std::int64_t k = -1;
  try {
    const long fail_after = injected_failure_after();
    long cases_run = 0;
    std::string bytes;  // nothing to report yet
    while (true) {
      if (bytes.size() > static_cast<std::size_t>(INT_MAX))
        throw std::runtime_error("MPI: the case's result is larger than 2 GiB");
      check(MPI_Send(bytes.data(), static_cast<int>(bytes.size()), MPI_BYTE, 0, kTagResult, MPI_COMM_WORLD),
            "send a result");
      k = -1;
      check(MPI_Recv(&k, 1, MPI_INT64_T, 0, kTagWork, MPI_COMM_WORLD, MPI_STATUS_IGNORE), "receive work");
      if (k < 0) return;
      if (fail_after >= 0 && cases_run++ == fail_after)
        throw std::runtime_error("injected failure (SMASIM_SWEEP_TEST_WORKER_FAILS_AFTER = " +
                                 std::to_string(fail_after) + ")");
      bytes = encode_case(run_case(d, static_cast<std::size_t>(k)));
    }
  } catch (...) {
    abort_job(mpi.rank(), k, error_text(std::current_exception()));
  }
}

}  // namespace

MpiSession::MpiSession(int& argc, char**& argv) {
  int provided = 0;
  check(MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided), "init");
  if (provided < MPI_THREAD_FUNNELED) {
    MPI_Finalize();
    throw std::runtime_error("MPI: the library does not support MPI_THREAD_FUNNELED");
  }
  check(MPI_Comm_rank(MPI_COMM_WORLD, &rank_), "rank");
  check(MPI_Comm_size(MPI_COMM_WORLD, &size_), "size");
}

MpiSession::~MpiSession() { MPI_Finalize(); }

SweepDefinition load_sweep_on_every_rank(const MpiSession& mpi, const std::function<SweepDefinition()>& load) {
  SweepDefinition d;
  std::exception_ptr error;
  try {
    d = load();
  } catch (...) {
    error = std::current_exception();
  }
  agree(mpi, error);
  // The ranks must run the same cases: on a cluster, a node with another
  // copy of a file (or another smasim build) would give other results.
  std::string digest = d.digest;
  broadcast(digest);
  if (digest != d.digest)
    error = std::make_exception_ptr(io::InputError(
        d.source + ": rank " + std::to_string(mpi.rank()) + " loaded another sweep definition than rank 0 (digest " +
        d.digest + ", rank 0: " + digest + "): every rank must read the same sweep file, base scenario and files "
        "they name, and run the same smasim build"));
  agree(mpi, error);
  return d;
}

std::optional<SweepSummary> run_sweep_mpi(const MpiSession& mpi, const SweepDefinition& d,
                                          const SweepOptions& options) {
  std::optional<SweepSession> session;
  std::exception_ptr error;
  if (mpi.rank() == 0) {
    try {
      session.emplace(d, options);
    } catch (...) {
      error = std::current_exception();
    }
  }
  agree(mpi, error);
  if (mpi.rank() != 0) {
    work(mpi, d);
    return std::nullopt;
  }
  return coordinate(mpi, d, *session);
}

}  // namespace smasim::simulation
