// libFuzzer target: the plant-parameter parser on arbitrary bytes.
//
// Contract (simulation/parameter_file.h): parse_parameters either returns
// parameters that satisfy models::validate or throws io::InputError. Any
// other exception, a crash, a sanitizer report, a hang or running out of
// memory is a bug; so is a returned parameter set that validate rejects, and
// one that does not survive to_toml → parse_parameters bit for bit.
//
// Built and run by scripts/fuzz.sh (clang++ -fsanitize=fuzzer,address,undefined).
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>

#include "io/input_error.h"
#include "simulation/parameter_file.h"
#include "models/parameters.h"
#include "tests/fuzz/fuzz_support.h"

namespace {

[[noreturn]] void fail(const char* what, const std::string& detail = {}) {
  std::fprintf(stderr, "parse_parameters: %s %s\n", what, detail.c_str());
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  smasim::fuzz::Tally& tally = smasim::fuzz::tally("fuzz_parameters");
  try {
    const smasim::models::PlantParameters p = smasim::simulation::parse_parameters(text, "fuzz_params.toml");
    if (!smasim::models::validate(p).empty()) fail("returned parameters that validate() rejects");
    // Compared through the written text, which holds every value to the
    // last bit: a memcmp of the structs also compared their padding bytes,
    // which are indeterminate (a false finding once the structs had padding).
    const std::string text_p = smasim::simulation::to_toml(p, "fuzz");
    const smasim::models::PlantParameters back = smasim::simulation::parse_parameters(text_p, "fuzz_round_trip.toml");
    if (smasim::simulation::to_toml(back, "fuzz") != text_p) fail("to_toml/parse_parameters round trip changed a value");
    ++tally.accepted;
  } catch (const smasim::io::InputError&) {
    // The documented way to reject an input.
    ++tally.rejected;
  } catch (const std::exception& e) {
    fail("threw something other than io::InputError:", e.what());
  } catch (...) {
    fail("threw a non-std exception");
  }
  return 0;
}
