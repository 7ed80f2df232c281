// libFuzzer target: the scenario parser on arbitrary bytes.
//
// Contract (validation/scenario.h): parse_scenario either returns a
// Scenario or throws io::InputError listing the problems. Anything else —
// another exception, a crash, an AddressSanitizer or UndefinedBehavior-
// Sanitizer report, a hang, running out of memory — is a bug.
//
// Built and run by scripts/fuzz.sh (clang++ -fsanitize=fuzzer,address,undefined).
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <string>

#include "io/input_error.h"
#include "tests/fuzz/fuzz_support.h"
#include "validation/scenario.h"

namespace {

/// Relative `parameters = "..."` paths resolve here: an empty directory.
std::filesystem::path base_directory() {
  static const std::filesystem::path dir = [] {
    auto d = std::filesystem::temp_directory_path() / "smasim_fuzz_scenario_base";
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

/// `parameters` names a file that is read to its end; special files that
/// never end (/dev/zero, /dev/urandom) exhaust memory. That is a known
/// finding (issue 6 report: io/toml_support.cpp read_input_file); such
/// inputs are skipped so that the fuzzer looks for new ones.
bool names_a_special_file(const std::string& text) {
  for (const char* prefix : {"/dev/", "/proc/", "/sys/"})
    if (text.find(prefix) != std::string::npos) return true;
  return false;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  // Skipped inputs return -1: libFuzzer does not add them to the corpus.
  smasim::fuzz::Tally& tally = smasim::fuzz::tally("fuzz_scenario");
  if (names_a_special_file(text)) {
    ++tally.skipped;
    return -1;
  }
  try {
    const smasim::validation::Scenario s =
        smasim::validation::parse_scenario(text, "fuzz.toml", base_directory());
    // A scenario that parsed must be usable: touch what a run reads first.
    (void)s.voltage.value(0.0);
    (void)s.temperature_c.value(0.0);
    (void)s.sigma_mpa.value(s.t_end_s);
    ++tally.accepted;
  } catch (const smasim::io::InputError&) {
    // The documented way to reject an input.
    ++tally.rejected;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "parse_scenario threw something other than io::InputError: %s\n", e.what());
    std::abort();
  } catch (...) {
    std::fprintf(stderr, "parse_scenario threw a non-std exception\n");
    std::abort();
  }
  return 0;
}
