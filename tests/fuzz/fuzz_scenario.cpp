// libFuzzer target: the scenario parser on arbitrary bytes.
//
// Contract (simulation/scenario.h): parse_scenario either returns a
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
#include "simulation/scenario.h"

namespace {

/// Relative `parameters = "..."` paths resolve here: an empty directory.
/// Absolute ones are read as they are, /dev/zero included: io::read_input_file
/// must refuse it (not a regular file), and files above its size limit.
std::filesystem::path base_directory() {
  static const std::filesystem::path dir = [] {
    auto d = std::filesystem::temp_directory_path() / "smasim_fuzz_scenario_base";
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  smasim::fuzz::Tally& tally = smasim::fuzz::tally("fuzz_scenario");
  try {
    const smasim::simulation::Scenario s =
        smasim::simulation::parse_scenario(text, "fuzz.toml", base_directory());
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
