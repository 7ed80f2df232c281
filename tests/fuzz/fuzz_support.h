#pragma once
// Shared by the libFuzzer targets in this folder.

#include <cstdio>
#include <cstdlib>

namespace smasim::fuzz {

/// What the target did with its inputs, printed when the fuzzer exits
/// normally (scripts/fuzz.sh reports it beside libFuzzer's "Done N runs").
struct Tally {
  long accepted = 0;  ///< parsed into a valid result
  long rejected = 0;  ///< io::InputError
};

inline Tally& tally(const char* target) {
  static Tally t;
  static const char* name = target;
  static const bool registered = [] {
    std::atexit([] {
      std::fprintf(stderr, "%s: parsed %ld inputs (%ld accepted, %ld rejected with io::InputError)\n",
                   name, t.accepted + t.rejected, t.accepted, t.rejected);
    });
    return true;
  }();
  (void)registered;
  return t;
}

}  // namespace smasim::fuzz
