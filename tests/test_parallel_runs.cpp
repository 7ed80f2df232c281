// validation/parallel_runs.h (simulation/parallel_for.h) and the studies on
// threads (issue 13 §3): every task runs exactly once, a task's exception
// comes back, and the paper study, the tuning study and the solver study on
// 2 threads give bitwise what they give on 1 (wall times aside).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "io/hdf5_file.h"
#include "validation/paper_study.h"
#include "validation/parallel_runs.h"
#include "validation/solver_study.h"
#include "validation/tuning_study.h"

using namespace smasim;
namespace fs = std::filesystem;

TEST(ParallelRuns, EveryTaskRunsOnceIntoItsOwnSlot) {
  std::vector<int> slots(37, 0);
  std::atomic<int> calls{0};
  std::vector<std::function<void()>> tasks;
  for (std::size_t i = 0; i < slots.size(); ++i)
    tasks.emplace_back([&, i] {
      slots[i] += static_cast<int>(i) + 1;
      ++calls;
    });
  validation::run_parallel(tasks, 3);
  EXPECT_EQ(calls.load(), 37);
  for (std::size_t i = 0; i < slots.size(); ++i) EXPECT_EQ(slots[i], static_cast<int>(i) + 1);
}

TEST(ParallelRuns, ATaskExceptionStopsFurtherTasksAndTheFirstComesBack) {
  // Serially: the tasks before the failing one run, none after it.
  std::atomic<int> calls{0};
  std::vector<std::function<void()>> tasks;
  for (int i = 0; i < 6; ++i)
    tasks.emplace_back([&, i] {
      ++calls;
      if (i == 2) throw std::runtime_error("task 2");
    });
  EXPECT_THROW(validation::run_parallel(tasks, 1), std::runtime_error);
  EXPECT_EQ(calls.load(), 3);
  // On threads: whichever fails first in time, the exception of the first
  // failing task by order comes back (every task before it was started).
  for (int repeat = 0; repeat < 20; ++repeat) {
    std::vector<std::function<void()>> failing;
    for (int i = 0; i < 8; ++i)
      failing.emplace_back([i] {
        if (i == 3) std::this_thread::sleep_for(std::chrono::milliseconds(2));
        if (i >= 3) throw std::runtime_error("task " + std::to_string(i));
      });
    try {
      validation::run_parallel(failing, 3);
      ADD_FAILURE() << "no exception";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "task 3");
    }
  }
}

// The paper study on two threads against the serial one, bitwise: in
// test_closed_loop.cpp (PaperCommand.EveryControllerGroupHoldsItsTrajectoriesAndMetrics),
// which compares its `smasim paper --threads 2` file with a serial run
// instead of running the study a third time here.

namespace {
bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
}  // namespace

TEST(ParallelRuns, TuningOnTwoThreadsEqualsTheSerialOneBitwise) {
  // A 3 x 3 corner of the grid around the committed choice, and 4 layers.
  const validation::TuningGrid grid{.b_hat = {600, 700, 800}, .omega_n = {3.25, 3.5, 3.75}, .phi = {25, 100, 300, 500}};
  std::ostringstream log1, log2;
  const validation::TuningResult a = validation::tune_gains(models::PlantParameters{}, grid, log1, {.threads = 1});
  const validation::TuningResult b = validation::tune_gains(models::PlantParameters{}, grid, log2, {.threads = 2});
  EXPECT_EQ(log1.str(), log2.str());
  ASSERT_TRUE(a.found);
  ASSERT_EQ(a.map.size(), 9u);
  ASSERT_EQ(b.map.size(), 9u);
  for (std::size_t k = 0; k < a.map.size(); ++k) {
    EXPECT_EQ(a.map[k].b_hat, grid.b_hat[k / 3]);
    EXPECT_EQ(a.map[k].omega_n, grid.omega_n[k % 3]);
    EXPECT_EQ(a.map[k].b_hat, b.map[k].b_hat);
    EXPECT_EQ(a.map[k].omega_n, b.map[k].omega_n);
    EXPECT_EQ(a.map[k].settled, b.map[k].settled);
    EXPECT_TRUE(same_bits(a.map[k].t_settle_s, b.map[k].t_settle_s)) << k;
    EXPECT_TRUE(same_bits(a.map[k].overshoot_deg, b.map[k].overshoot_deg)) << k;
  }
  ASSERT_EQ(a.phi_t_settle_s.size(), 4u);
  for (std::size_t k = 0; k < 4; ++k) EXPECT_TRUE(same_bits(a.phi_t_settle_s[k], b.phi_t_settle_s[k])) << k;
  EXPECT_EQ(a.chosen.b_hat, b.chosen.b_hat);
  EXPECT_EQ(a.chosen.omega_n, b.chosen.omega_n);
  EXPECT_EQ(a.chosen.phi, b.chosen.phi);
}

TEST(ParallelRuns, SolverStudyOnTwoThreadsEqualsTheSerialOneBitwise) {
  const fs::path dir = fs::temp_directory_path() / ("smasim-test-parallel-solvers-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  std::ostringstream log1, log2;
  const std::vector<std::string> cases{"minor_isobaric/original"};
  ASSERT_EQ(validation::run_solver_study(
                {.output_directory = dir / "serial", .plots = false, .repeats = 1, .cases = cases, .threads = 1}, log1),
            0)
      << log1.str();
  ASSERT_EQ(validation::run_solver_study(
                {.output_directory = dir / "threads", .plots = false, .repeats = 1, .cases = cases, .threads = 2}, log2),
            0)
      << log2.str();
  const fs::path a = dir / "serial" / "solvers.h5", b = dir / "threads" / "solvers.h5";
  const std::vector<std::string> runs = io::list_runs(a);
  ASSERT_EQ(runs, io::list_runs(b));
  ASSERT_EQ(runs.size(), 1 + validation::study_solvers().size());  // the reference and every solver
  // Wall times, and what is chosen by them, differ between any two runs.
  const auto timed = [](const std::string& name) {
    return name.find("wall_time") != std::string::npos || name.find("fastest") != std::string::npos;
  };
  for (const std::string& path : runs) {
    SCOPED_TRACE(path);
    const io::RunRecord x = io::read_run(a, path), y = io::read_run(b, path);
    ASSERT_EQ(x.channels.size(), y.channels.size());
    for (std::size_t c = 0; c < x.channels.size(); ++c) {
      EXPECT_EQ(x.channels[c].name, y.channels[c].name);
      if (timed(x.channels[c].name)) continue;
      ASSERT_EQ(x.channels[c].values.size(), y.channels[c].values.size());
      for (std::size_t k = 0; k < x.channels[c].values.size(); ++k)
        EXPECT_TRUE(same_bits(x.channels[c].values[k], y.channels[c].values[k])) << x.channels[c].name << "[" << k << "]";
    }
    ASSERT_EQ(x.metrics.size(), y.metrics.size());
    for (std::size_t m = 0; m < x.metrics.size(); ++m) {
      EXPECT_EQ(x.metrics[m].name, y.metrics[m].name);
      if (!timed(x.metrics[m].name)) {
        EXPECT_TRUE(same_bits(x.metrics[m].value, y.metrics[m].value)) << x.metrics[m].name;
      }
    }
    EXPECT_EQ(x.events.size(), y.events.size());
  }
  fs::remove_all(dir);
}
