// libFuzzer target: the measured-data importer (io/measured_data.h) on
// arbitrary bytes, both of its text parsers.
//
// The input is a dataset description and a text data file, split at the
// first line that is exactly "#---- data": the description goes to
// parse_dataset_description, the data file to parse_text_test once for
// every text test the description accepted. An input without that line is
// a data file alone, read with two fixed descriptions (the flexinol
// format by header names, and a time series by column numbers).
//
// Contract: each parser returns a value or throws io::InputError. Anything
// else is a bug: another exception, a crash, a sanitizer report, a hang,
// running out of memory. So is a returned test that breaks what the header
// promises: every column has one value per row, all finite, temperatures
// not below absolute zero, time strictly increasing, rows in file order,
// and the columns and row counts its kind needs.
//
// Built and run by scripts/fuzz.sh (clang++ -fsanitize=fuzzer,address,undefined).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "io/input_error.h"
#include "io/measured_data.h"
#include "tests/fuzz/fuzz_support.h"

namespace {

namespace io = smasim::io;

constexpr std::string_view kSeparator = "#---- data\n";

[[noreturn]] void fail(const char* what, const std::string& detail = {}) {
  std::fprintf(stderr, "measured data: %s %s\n", what, detail.c_str());
  std::abort();
}

/// Relative `file = "..."` paths resolve here; nothing is read from it.
const std::filesystem::path kBase = "/nonexistent/fuzz_measured_data";

/// The fixed descriptions for an input without a separator.
const io::DatasetDescription& fixed_description(io::TestKind kind) {
  static const io::DatasetDescription isobaric = io::parse_dataset_description(
      "kind = \"isobaric\"\n"
      "[columns]\n"
      "temperature = { column = \"Temperature\", unit = \"degC\" }\n"
      "strain = { column = \"Strain\", unit = \"1\" }\n"
      "stress = { column = \"Stress\", unit = \"MPa\" }\n"
      "[[tests]]\nname = \"bare\"\nfile = \"bare.txt\"\n",
      "fixed_isobaric.toml", kBase);
  static const io::DatasetDescription series = io::parse_dataset_description(
      "kind = \"time_series\"\n"
      "[columns]\n"
      "time = { column = 1, unit = \"ms\" }\n"
      "temperature = { column = 2, unit = \"K\" }\n"
      "voltage = { column = 3, unit = \"mV\" }\n"
      "[[tests]]\nname = \"series\"\nfile = \"series.txt\"\n",
      "fixed_series.toml", kBase);
  return kind == io::TestKind::isobaric ? isobaric : series;
}

/// What io/measured_data.h promises about a test it returns.
void check_test(const io::MeasuredTest& t, io::TestKind kind) {
  for (const auto& entry : t.columns) {
    const io::Quantity q = entry.first;
    const std::vector<double>& v = entry.second;
    const std::string name(io::to_string(q));
    if (v.size() != t.rows()) fail("column of another length than the rows:", name);
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (!std::isfinite(v[i])) fail("returned a value that is not finite in column", name);
      if (q == io::Quantity::temperature && v[i] < -273.15) fail("returned a temperature below absolute zero");
      if (q == io::Quantity::time && i > 0 && !(v[i] > v[i - 1])) fail("returned a time that does not increase");
    }
  }
  for (std::size_t i = 1; i < t.rows(); ++i)
    if (!(t.line[i] > t.line[i - 1])) fail("returned rows out of file order");
  if (kind == io::TestKind::isobaric) {
    if (!t.has(io::Quantity::temperature) || !t.has(io::Quantity::strain))
      fail("returned an isobaric test without temperature or strain");
    if (!t.has(io::Quantity::stress) && !t.nominal_stress_mpa) fail("returned an isobaric test without stress");
    if (t.rows() < 3) fail("returned an isobaric test with fewer than 3 rows");
  } else {
    if (!t.has(io::Quantity::time)) fail("returned a time series without time");
    if (t.rows() < 2) fail("returned a time series with fewer than 2 rows");
  }
}

/// Runs `parse`; io::InputError is the documented way to reject an input.
template <class Parse>
void run(smasim::fuzz::Tally& tally, const char* parser, Parse&& parse) {
  try {
    parse();
    ++tally.accepted;
  } catch (const io::InputError&) {
    ++tally.rejected;
  } catch (const std::exception& e) {
    fail((std::string(parser) + " threw something other than io::InputError:").c_str(), e.what());
  } catch (...) {
    fail(parser, "threw a non-std exception");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  smasim::fuzz::Tally& tally = smasim::fuzz::tally("fuzz_measured_data");

  std::size_t split = std::string_view::npos;
  if (input.substr(0, kSeparator.size()) == kSeparator) split = 0;
  else if (const std::size_t at = input.find("\n" + std::string(kSeparator)); at != std::string_view::npos)
    split = at + 1;

  if (split == std::string_view::npos) {
    const std::string text(input);
    for (const io::TestKind kind : {io::TestKind::isobaric, io::TestKind::time_series}) {
      const io::DatasetDescription& d = fixed_description(kind);
      run(tally, "parse_text_test", [&] {
        check_test(io::parse_text_test(text, "fuzz_data.txt", d.tests.front(), d.kind), d.kind);
      });
    }
    return 0;
  }

  const std::string description(input.substr(0, split));
  const std::string text(input.substr(split + kSeparator.size()));
  run(tally, "parse_dataset_description", [&] {
    const io::DatasetDescription d = io::parse_dataset_description(description, "fuzz_dataset.toml", kBase);
    if (d.tests.empty()) fail("parse_dataset_description returned no tests");
    for (const io::TestDescription& t : d.tests) {
      if (t.columns.empty()) fail("parse_dataset_description returned a test without columns");
      if (t.format != io::DataFormat::text) continue;  // HDF5 needs a file
      run(tally, "parse_text_test", [&] { check_test(io::parse_text_test(text, "fuzz_data.txt", t, d.kind), d.kind); });
    }
  });
  return 0;
}
