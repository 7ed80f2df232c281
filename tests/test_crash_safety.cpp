// A run killed with SIGKILL leaves no file that looks complete, and a rerun
// succeeds; the same scenario run twice gives bitwise-identical datasets.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <thread>

#include "io/hdf5_file.h"
#include "io/output_file.h"

using namespace smasim;
namespace fs = std::filesystem;

namespace {

fs::path fresh_directory(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / (name + "_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

/// Starts `smasim args…` as a child process, output to /dev/null.
pid_t spawn(const std::vector<std::string>& args) {
  const pid_t pid = fork();
  if (pid == 0) {
    std::vector<char*> argv;
    static std::string binary = SMASIM_BINARY;
    argv.push_back(binary.data());
    std::vector<std::string> copy = args;
    for (std::string& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    freopen("/dev/null", "w", stdout);
    freopen("/dev/null", "w", stderr);
    execv(SMASIM_BINARY, argv.data());
    _exit(127);
  }
  return pid;
}

int wait_for(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
}

}  // namespace

TEST(CrashSafety, KilledRunLeavesNoCompleteLookingFileAndARerunSucceeds) {
  const fs::path dir = fresh_directory("smasim_kill");
  // `paper` runs for a second or more: kill it mid-way, several times at
  // different moments to catch it in different phases.
  for (const int delay_ms : {150, 400, 800}) {
    const pid_t pid = spawn({"paper", "--no-plots", "-o", dir.string()});
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
    kill(pid, SIGKILL);
    EXPECT_EQ(wait_for(pid), -SIGKILL) << "the run ended before it was killed; lengthen it";
    EXPECT_FALSE(fs::exists(dir / "paper.h5")) << "killed after " << delay_ms << " ms";
    for (const auto& entry : fs::directory_iterator(dir)) {
      const std::string name = entry.path().filename().string();
      // Only the temporary file may be left, and it says it is incomplete.
      ASSERT_TRUE(io::is_temporary_name_for(dir / "paper.h5", name) ||
                  io::is_temporary_name_for(dir / "table1.txt", name))
          << name;
      if (fs::file_size(entry.path()) > 0) {
        try {
          EXPECT_NE(io::read_file_status(entry.path()), "complete") << name;
        } catch (const io::Hdf5Error&) {
          // A file killed mid-write may not even open: it cannot look complete.
        }
      }
    }
  }
  EXPECT_EQ(wait_for(spawn({"paper", "--no-plots", "-o", dir.string()})), 0);
  EXPECT_EQ(io::read_file_status(dir / "paper.h5"), "complete");
  // The rerun removed what the killed runs left.
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir)) names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"paper.h5", "table1.txt"}));
  fs::remove_all(dir);
}

TEST(Determinism, TheSameScenarioTwiceGivesIdenticalDatasets) {
  const fs::path dir = fresh_directory("smasim_twice");
  const std::string scenario = std::string(SMASIM_SOURCE_DIR) + "/data/scenarios/minor_actuator.toml";
  for (const char* name : {"a.h5", "b.h5"})
    ASSERT_EQ(wait_for(spawn({"run", scenario, "-o", (dir / name).string(), "-q"})), 0);
  for (const std::string& run : io::list_runs(dir / "a.h5")) {
    const io::RunRecord a = io::read_run(dir / "a.h5", run), b = io::read_run(dir / "b.h5", run);
    ASSERT_EQ(a.channels.size(), b.channels.size());
    for (std::size_t i = 0; i < a.channels.size(); ++i) {
      // Bitwise: memcmp-equal doubles (== would also pass for −0 vs +0).
      ASSERT_EQ(a.channels[i].values.size(), b.channels[i].values.size());
      EXPECT_EQ(0, std::memcmp(a.channels[i].values.data(), b.channels[i].values.data(),
                               a.channels[i].values.size() * sizeof(double)))
          << run << "/" << a.channels[i].name;
    }
    ASSERT_EQ(a.events.size(), b.events.size());
    for (std::size_t i = 0; i < a.events.size(); ++i) EXPECT_EQ(a.events[i].t, b.events[i].t);
  }
  fs::remove_all(dir);
}
