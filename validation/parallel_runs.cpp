#include "validation/parallel_runs.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <thread>

namespace smasim::validation {

unsigned default_study_threads() { return std::max(1u, std::thread::hardware_concurrency()); }

void run_parallel(const std::vector<std::function<void()>>& tasks, unsigned threads) {
  std::vector<std::exception_ptr> errors(tasks.size());
  std::atomic<std::size_t> next{0};
  auto work = [&] {
    for (std::size_t i = next++; i < tasks.size(); i = next++) {
      try {
        tasks[i]();
      } catch (...) {
        errors[i] = std::current_exception();
      }
    }
  };
  const std::size_t helpers = std::min<std::size_t>(std::max(1u, threads), tasks.size());
  std::vector<std::thread> pool;
  for (std::size_t k = 1; k < helpers; ++k) pool.emplace_back(work);
  work();  // the calling thread is one of the workers
  for (std::thread& t : pool) t.join();
  for (const std::exception_ptr& e : errors)
    if (e) std::rethrow_exception(e);
}

}  // namespace smasim::validation
