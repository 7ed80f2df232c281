#pragma once
/// Measured datasets that live beside the project, not in it
/// (../shared/data, tests/CMakeLists.txt's SMASIM_SHARED_DATA_DIR, or
/// $SMASIM_SHARED_DATA when set). A developer without them may skip the
/// tests that need them; a CI run (CI=true, as GitHub, GitLab and .ci/run
/// set it) must not, or a missing mount would turn those tests green
/// without running them.
///
/// Use in a test body:
///   SMASIM_REQUIRE_SHARED_DATA(dir, "flexinol-isobaric", "filtered_data_50MPa.txt");
///   ... dir / "filtered_data_150MPa.txt" ...

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <string_view>

namespace smasim::test {

/// The shared data folder: $SMASIM_SHARED_DATA if set and non-empty, else
/// the build's SMASIM_SHARED_DATA_DIR.
inline std::filesystem::path shared_data_root() {
  const char* env = std::getenv("SMASIM_SHARED_DATA");
  return env && *env ? std::filesystem::path(env) : std::filesystem::path(SMASIM_SHARED_DATA_DIR);
}

/// True when the environment says this is a CI run (CI=true or CI=1).
inline bool running_in_ci() {
  const char* ci = std::getenv("CI");
  return ci && (std::string_view(ci) == "true" || std::string_view(ci) == "1");
}

/// Empty when root/subfolder/probe_file exists; else why not, naming the path.
inline std::string missing_shared_data(const std::filesystem::path& root, std::string_view subfolder,
                                       std::string_view probe_file) {
  const std::filesystem::path probe = root / subfolder / probe_file;
  if (std::filesystem::is_regular_file(probe)) return {};
  return "shared dataset " + std::string(subfolder) + " not found: " + probe.string() +
         " does not exist (set SMASIM_SHARED_DATA to the folder holding " + std::string(subfolder) + "/)";
}

}  // namespace smasim::test

/// Declares `const std::filesystem::path dir_var` = the dataset's folder;
/// when the dataset is missing, FAILS the test under CI=true and skips it
/// otherwise (both return from the test body).
#define SMASIM_REQUIRE_SHARED_DATA(dir_var, subfolder, probe_file)                                  \
  const std::filesystem::path dir_var = ::smasim::test::shared_data_root() / (subfolder);          \
  if (const std::string smasim_missing_ =                                                           \
          ::smasim::test::missing_shared_data(::smasim::test::shared_data_root(), subfolder, probe_file); \
      !smasim_missing_.empty()) {                                                                   \
    if (::smasim::test::running_in_ci())                                                            \
      GTEST_FAIL() << smasim_missing_ << " (CI=true: a CI run must have it)";                       \
    else                                                                                            \
      GTEST_SKIP() << smasim_missing_;                                                              \
  }
