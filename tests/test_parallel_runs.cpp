// validation/parallel_runs.h and the paper study on threads (issue 13 §3):
// every task runs exactly once, a task's exception comes back, and the
// paper study on 2 threads writes bitwise what it writes on 1.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "io/hdf5_file.h"
#include "validation/paper_study.h"
#include "validation/parallel_runs.h"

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

namespace {
std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}
}  // namespace

TEST(ParallelRuns, PaperStudyOnTwoThreadsEqualsTheSerialOneBitwise) {
  const fs::path dir = fs::temp_directory_path() / ("smasim-test-parallel-paper-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  std::ostringstream log1, log2;
  ASSERT_EQ(validation::run_paper_study({.output_directory = dir / "serial", .plots = false, .threads = 1}, log1), 0)
      << log1.str();
  ASSERT_EQ(validation::run_paper_study({.output_directory = dir / "threads", .plots = false, .threads = 2}, log2), 0)
      << log2.str();
  EXPECT_EQ(read_text(dir / "serial" / "table1.txt"), read_text(dir / "threads" / "table1.txt"));
  const fs::path a = dir / "serial" / "paper.h5", b = dir / "threads" / "paper.h5";
  const std::vector<std::string> runs = io::list_runs(a);
  ASSERT_EQ(runs, io::list_runs(b));
  ASSERT_GE(runs.size(), 10u);  // the hysteresis runs, the search, six loops
  for (const std::string& path : runs) {
    SCOPED_TRACE(path);
    const io::RunRecord x = io::read_run(a, path), y = io::read_run(b, path);
    ASSERT_EQ(x.channels.size(), y.channels.size());
    for (std::size_t c = 0; c < x.channels.size(); ++c) {
      EXPECT_EQ(x.channels[c].name, y.channels[c].name);
      EXPECT_EQ(x.channels[c].values, y.channels[c].values) << x.channels[c].name;  // bitwise
    }
    ASSERT_EQ(x.events.size(), y.events.size());
    for (std::size_t e = 0; e < x.events.size(); ++e) {
      EXPECT_EQ(x.events[e].t, y.events[e].t);
      EXPECT_EQ(x.events[e].xi_after, y.events[e].xi_after);
    }
    ASSERT_EQ(x.metrics.size(), y.metrics.size());
    for (std::size_t k = 0; k < x.metrics.size(); ++k) EXPECT_EQ(x.metrics[k].value, y.metrics[k].value) << x.metrics[k].name;
    ASSERT_EQ(x.stats.size(), y.stats.size());
    for (std::size_t k = 0; k < x.stats.size(); ++k) {
      if (x.stats[k].name != "wall_time") {
        EXPECT_EQ(x.stats[k].value, y.stats[k].value) << x.stats[k].name;
      }
    }
    EXPECT_EQ(x.attributes, y.attributes);
  }
  fs::remove_all(dir);
}
