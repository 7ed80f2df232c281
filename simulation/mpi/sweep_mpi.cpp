#include "simulation/mpi/sweep_mpi.h"

#include <mpi.h>

#include <chrono>
#include <climits>
#include <cstdint>
#include <exception>
#include <iostream>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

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

SweepSummary coordinate(const MpiSession& mpi, const SweepDefinition& d, SweepSession& session) {
  Dispenser dispenser(session.pending());
  std::exception_ptr local_error;
  // Rank 0 computes too: on two ranks that is half the work.
  std::thread local([&] {
    try {
      for (std::int64_t k; (k = dispenser.take()) >= 0;) session.record(run_case(d, static_cast<std::size_t>(k)));
    } catch (...) {
      local_error = std::current_exception();
    }
  });
  try {
    int active = mpi.size() - 1;
    std::string bytes;
    while (active > 0) {
      int arrived = 0;
      MPI_Status status;
      check(MPI_Iprobe(MPI_ANY_SOURCE, kTagResult, MPI_COMM_WORLD, &arrived, &status), "probe");
      if (!arrived) {
        // Polling, not a blocking receive: Open MPI spins in MPI_Recv, which
        // would take a core from the local worker.
        std::this_thread::sleep_for(std::chrono::microseconds(200));
        continue;
      }
      int count = 0;
      check(MPI_Get_count(&status, MPI_BYTE, &count), "result size");
      bytes.resize(static_cast<std::size_t>(count));
      check(MPI_Recv(bytes.data(), count, MPI_BYTE, status.MPI_SOURCE, kTagResult, MPI_COMM_WORLD, MPI_STATUS_IGNORE),
            "receive a result");
      if (count > 0) session.record(decode_case(bytes));
      const std::int64_t next = dispenser.take();
      check(MPI_Send(&next, 1, MPI_INT64_T, status.MPI_SOURCE, kTagWork, MPI_COMM_WORLD), "send work");
      if (next < 0) --active;
    }
  } catch (const std::exception& e) {
    std::cerr << "smasim: sweep: rank 0: " << e.what() << "\n";
    MPI_Abort(MPI_COMM_WORLD, 1);
  }
  local.join();
  if (local_error) {
    try {
      std::rethrow_exception(local_error);
    } catch (const std::exception& e) {
      std::cerr << "smasim: sweep: rank 0: " << e.what() << "\n";
    }
    MPI_Abort(MPI_COMM_WORLD, 1);
  }
  return session.finish();
}

void work(const SweepDefinition& d) {
  std::string bytes;  // nothing to report yet
  while (true) {
    if (bytes.size() > static_cast<std::size_t>(INT_MAX))
      throw std::runtime_error("MPI: a case's result is larger than 2 GiB");
    check(MPI_Send(bytes.data(), static_cast<int>(bytes.size()), MPI_BYTE, 0, kTagResult, MPI_COMM_WORLD),
          "send a result");
    std::int64_t k = -1;
    check(MPI_Recv(&k, 1, MPI_INT64_T, 0, kTagWork, MPI_COMM_WORLD, MPI_STATUS_IGNORE), "receive work");
    if (k < 0) return;
    bytes = encode_case(run_case(d, static_cast<std::size_t>(k)));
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

std::optional<SweepSummary> run_sweep_mpi(const MpiSession& mpi, const SweepDefinition& d,
                                          const SweepOptions& options) {
  if (mpi.rank() != 0) {
    int go = 0;
    check(MPI_Bcast(&go, 1, MPI_INT, 0, MPI_COMM_WORLD), "start");
    if (go) work(d);
    return std::nullopt;
  }
  std::optional<SweepSession> session;
  std::exception_ptr error;
  try {
    session.emplace(d, options);
  } catch (...) {
    error = std::current_exception();
  }
  int go = error ? 0 : 1;
  check(MPI_Bcast(&go, 1, MPI_INT, 0, MPI_COMM_WORLD), "start");
  if (error) std::rethrow_exception(error);
  return coordinate(mpi, d, *session);
}

}  // namespace smasim::simulation
