#pragma once
/// Independent runs of a study on the machine's cores (issue 13 §3), on
/// simulation/parallel_for.h's pool: each task writes only its own result
/// slot, the caller writes files and logs afterwards in its fixed order, so
/// what a study produces is bitwise the same on any number of threads
/// (every run is deterministic and shares no state with another: each
/// builds its own plant, system and integrator).

#include <functional>
#include <vector>

namespace smasim::simulation {
class ProgressLine;
}

namespace smasim::validation {

/// How a study runs its independent runs: on how many threads, and the
/// progress line it advances per run (none: nullptr).
struct StudyExecution {
  unsigned threads = 1;
  simulation::ProgressLine* progress = nullptr;
};

/// The worker threads a study uses: the hardware's concurrency, at least 1.
unsigned default_study_threads();

/// `requested` threads, or default_study_threads() when it is 0 (a
/// study's `threads` option: 0 means "the machine's cores").
unsigned study_threads(unsigned requested);

/// Runs every task once on up to `threads` threads (1: in order on the
/// calling thread), handing them out in the given order (put the longest
/// first). When a task throws, no further task starts and the exception of
/// the first task (by order) that threw is rethrown once the running ones
/// have finished (simulation::parallel_for).
void run_parallel(const std::vector<std::function<void()>>& tasks, unsigned threads);

}  // namespace smasim::validation
