// libFuzzer target: the MATLAB .mat reader (io/mat_file.h) on arbitrary
// bytes.
//
// libmatio opens files by name only, so each input is written to one
// scratch file of this process and opened from there. The reader lists the
// file's contents, then reads every numeric value it listed as a vector
// and as column 1, and every pair of numeric values as a time/value signal.
//
// Contract: each call returns or throws io::InputError. Anything else is a
// bug: another exception, a crash, a sanitizer report, a hang, running out
// of memory. So is a result that breaks what the header promises: a
// vector holds exactly as many values as the entry lists (numel), column 1
// of an n×k matrix holds n, a signal's time and values have equal length.
//
// libmatio itself is Debian's build, not instrumented: AddressSanitizer
// still catches its out-of-bounds writes into memory this process owns
// through the intercepted libc calls, and its crashes, but libFuzzer's
// coverage guidance sees only smasim's code.
//
// Built and run by scripts/fuzz.sh (clang++ -fsanitize=fuzzer,address,undefined).
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "io/input_error.h"
#include "io/mat_file.h"
#include "tests/fuzz/fuzz_support.h"

namespace {

namespace io = smasim::io;

[[noreturn]] void fail(const char* what, const std::string& detail = {}) {
  std::fprintf(stderr, "mat file: %s %s\n", what, detail.c_str());
  std::abort();
}

template <typename Read>
void run(smasim::fuzz::Tally& tally, const char* call, Read&& read) {
  try {
    read();
    ++tally.accepted;
  } catch (const io::InputError&) {
    ++tally.rejected;
  } catch (const std::exception& e) {
    fail((std::string(call) + " threw something other than io::InputError:").c_str(), e.what());
  } catch (...) {
    fail(call, "threw a non-std exception");
  }
}

/// Splits a listed path ("v.signals(2).values", "runs(2).force") into the
/// variable and the field path the reader takes.
std::pair<std::string, std::string> split(const std::string& path) {
  const std::size_t at = path.find_first_of(".(");
  if (at == std::string::npos) return {path, ""};
  return {path.substr(0, at), path.substr(path[at] == '.' ? at + 1 : at)};
}

/// Values read per input are bounded: a few dozen reads of a small file.
constexpr std::size_t kMaxEntries = 32;

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::filesystem::path scratch =
      std::filesystem::temp_directory_path() / ("fuzz_mat_file_" + std::to_string(::getpid()) + ".mat");
  smasim::fuzz::Tally& tally = smasim::fuzz::tally("fuzz_mat_file");
  {
    std::ofstream out(scratch, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
    if (!out) fail("cannot write the scratch file", scratch.string());
  }
  run(tally, "MatFile", [&] {
    const io::MatFile f(scratch);
    (void)f.version();
    (void)f.variables();
    std::vector<io::MatEntry> entries = f.list_contents();
    if (entries.size() > kMaxEntries) entries.resize(kMaxEntries);
    std::vector<std::pair<std::string, std::string>> numeric;
    for (const io::MatEntry& e : entries) {
      const auto [variable, field] = split(e.path);
      run(tally, "MatFile::vector", [&] {
        const std::vector<double> v = f.vector(variable, field);
        if (v.size() != e.numel()) fail("vector() size differs from the listed numel:", e.path);
        numeric.emplace_back(variable, field);
      });
      run(tally, "MatFile::column", [&] {
        const std::vector<double> c = f.column(variable, field, 1);
        if (e.dims.size() == 2 && e.dims[0] != 1 && e.dims[1] != 1 && c.size() != e.dims[0])
          fail("column(1) of a matrix does not hold one value per row:", e.path);
      });
    }
    for (std::size_t i = 0; i + 1 < numeric.size() && i < 4; ++i)
      run(tally, "MatFile::signal", [&] {
        const io::MatSignal s =
            f.signal(numeric[i].first, numeric[i].second, numeric[i + 1].first, numeric[i + 1].second);
        if (s.time.size() != s.values.size()) fail("signal() returned unequal lengths");
      });
  });
  return 0;
}
