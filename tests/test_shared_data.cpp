// tests/shared_data.h: a test that needs the measured datasets of
// ../shared/data skips on a developer's machine without them and FAILS in CI
// (CI=true), so that a missing mount cannot turn the measured-data tests
// green without running them.
#include "tests/shared_data.h"

#include <gtest/gtest.h>
#include <gtest/gtest-spi.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>

#include <unistd.h>

namespace fs = std::filesystem;

namespace {

/// Sets an environment variable for the scope, restoring the old value.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    if (value) ::setenv(name, value, 1);
    else ::unsetenv(name);
  }
  ~ScopedEnv() {
    if (old_) ::setenv(name_, old_->c_str(), 1);
    else ::unsetenv(name_);
  }

 private:
  const char* name_;
  std::optional<std::string> old_;
};

bool reached_after_require = false;

void require_absent_dataset() {
  SMASIM_REQUIRE_SHARED_DATA(dir, "no-such-dataset", "no-such-file.txt");
  reached_after_require = true;
  (void)dir;
}

}  // namespace

TEST(SharedData, MissingDatasetFailsUnderCI) {
  const ScopedEnv ci("CI", "true");
  ASSERT_TRUE(smasim::test::running_in_ci());
  reached_after_require = false;
  EXPECT_FATAL_FAILURE(require_absent_dataset(), "no-such-dataset/no-such-file.txt does not exist");
  EXPECT_FALSE(reached_after_require);  // the test body stops there
}

TEST(SharedData, OnlyCITrueOrOneCountsAsCI) {
  {
    const ScopedEnv ci("CI", nullptr);
    EXPECT_FALSE(smasim::test::running_in_ci());
  }
  {
    const ScopedEnv ci("CI", "1");
    EXPECT_TRUE(smasim::test::running_in_ci());
  }
  {
    const ScopedEnv ci("CI", "false");
    EXPECT_FALSE(smasim::test::running_in_ci());
  }
}

TEST(SharedData, RootFollowsTheEnvironmentAndPresentDataPasses) {
  const fs::path dir = fs::temp_directory_path() / ("smasim_shared_data_" + std::to_string(::getpid()));
  fs::create_directories(dir / "some-dataset");
  std::ofstream(dir / "some-dataset" / "probe.txt") << "x\n";
  {
    const ScopedEnv root("SMASIM_SHARED_DATA", dir.c_str());
    EXPECT_EQ(smasim::test::shared_data_root(), dir);
    EXPECT_EQ(smasim::test::missing_shared_data(dir, "some-dataset", "probe.txt"), "");
    EXPECT_NE(smasim::test::missing_shared_data(dir, "some-dataset", "absent.txt"), "");
    // A directory where the probe file should be does not count.
    fs::create_directories(dir / "some-dataset" / "sub");
    EXPECT_NE(smasim::test::missing_shared_data(dir, "some-dataset", "sub"), "");
  }
  {
    const ScopedEnv root("SMASIM_SHARED_DATA", nullptr);
    EXPECT_EQ(smasim::test::shared_data_root(), fs::path(SMASIM_SHARED_DATA_DIR));
  }
  fs::remove_all(dir);
}
