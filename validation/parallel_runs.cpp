#include "validation/parallel_runs.h"

#include "simulation/parallel_for.h"

namespace smasim::validation {

unsigned default_study_threads() { return simulation::hardware_threads(); }

unsigned study_threads(unsigned requested) { return requested > 0 ? requested : default_study_threads(); }

void run_parallel(const std::vector<std::function<void()>>& tasks, unsigned threads) {
  simulation::parallel_for(tasks.size(), threads, [&](std::size_t i) { tasks[i](); });
}

}  // namespace smasim::validation
