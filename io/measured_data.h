#pragma once
/// Import of measured data (ARCHITECTURE.md, io/: "CSV import of measured
/// data"): text files with a header line (whitespace- or comma-separated,
/// the format of ../shared/data/flexinol-isobaric/) and 1-D HDF5 datasets,
/// described by a small TOML "dataset description" that maps columns to
/// quantities with their units. Every value is converted to smasim's units
/// (MODEL.md §0): s, °C, MPa, strain as a fraction, V, A, rad.
///
/// Dataset description (TOML; every path relative to the description's
/// folder; see data/measured/synthetic_isobaric/dataset.toml):
///
///     name = "..."                  # optional, free text
///     description = "..."           # optional, free text
///     kind = "isobaric"             # "isobaric" (default) | "time_series"
///     format = "text"               # "text" | "hdf5"; default from the file
///                                   #   extension (.h5, .hdf5, .he5 → hdf5)
///     delimiter = "auto"            # text: "auto" (comma if the header line
///                                   #   has one, else whitespace) | "comma" | "whitespace"
///     header = true                 # text: false when the first line is data
///                                   #   (MATLAB dlmwrite, save -ascii); columns
///                                   #   are then given by number
///     initial_phase = "from_data"   # isobaric: "from_data" (default) | "from_cold"
///                                   #   | "from_hot": how compare and fit start
///                                   #   each test (validation/regression.h)
///     [columns]                     # default for every test
///     temperature = { column = "Temperature", unit = "degC" }
///     strain      = { column = "Strain", unit = "1" }
///     stress      = { column = "Stress", unit = "MPa" }
///     [[tests]]
///     name = "sigma_50MPa"          # letters, digits, '_', '-', '.'; unique
///     file = "isobaric_50MPa.txt"
///     nominal_stress_mpa = 50.0     # optional [MPa]
///     description = "..."           # optional
///     group = "/run1"               # HDF5 only: prefix of the dataset paths
///     columns = { ... }             # optional, replaces the listed quantities
///     header = false                # optional, as above, for this test
///     initial_phase = "from_hot"    # optional, as above, for this test
///
/// `column` is a header name (text; exact, else case-insensitive), a 1-based
/// column number (text), or a dataset path (HDF5). Units accepted:
///   time s, ms, min · temperature °C, degC, C, K · stress MPa, kPa, Pa, GPa ·
///   strain 1, -, – (fraction), % · voltage V, mV · current A, mA ·
///   angle deg, rad.
/// A unit of another quantity (e.g. "MPa" for temperature) or an unknown one
/// is rejected. For HDF5, a dataset's own `units` attribute, when present,
/// must agree with the description.
///
/// Text files: a UTF-8 byte-order mark at the start is skipped; '#' starts a
/// comment line; blank lines are skipped; the first other line is the header
/// (with header = false, the first data row). Every data row has exactly as
/// many cells as the header (the first row). Bad files (empty, missing columns, truncated rows, extra cells,
/// non-numeric cells, NaN or infinite values (also after conversion to
/// smasim's unit: 1e308 GPa), a time column that does not
/// increase strictly, wrong or unknown units) throw InputError with one
/// problem per line, each `<file>: line <n>, column <k> ("<name>"): <what>`
/// (HDF5: `<file>: row <n>, dataset "<path>": <what>`), at most
/// kMaxReportedProblems of them plus a count of the rest.
///
/// Kinds: `isobaric` needs temperature and strain, and stress either as a
/// column or as nominal_stress_mpa; `time_series` needs time. Whenever a
/// time column is mapped it must increase strictly. Rows are never
/// reordered: a time out of order, repeated or not finite is refused with
/// its line (and the line before); without a time column the file's row
/// order is the time order.

#include <cstddef>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "io/input_error.h"

namespace smasim::io {

enum class Quantity { time, temperature, stress, strain, voltage, current, angle };

/// "time", "temperature", "stress", "strain", "voltage", "current", "angle".
std::string_view to_string(Quantity q);
/// The unit every imported value is converted to: "s", "degC", "MPa", "1",
/// "V", "A", "rad".
std::string_view smasim_unit(Quantity q);
/// Every quantity, in the order above.
const std::vector<Quantity>& all_quantities();

/// Converts `value`, given in `unit`, to smasim_unit(q). nullopt when the
/// unit is not one of the accepted spellings for q (see the header comment).
std::optional<double> to_smasim_unit(Quantity q, std::string_view unit, double value);
/// The accepted spellings for q, for messages ("°C, degC, C, K").
std::string accepted_units(Quantity q);

enum class DataFormat { text, hdf5 };

/// How an isobaric test's initial phase is chosen (`initial_phase`):
/// from its first rows (the direction of the first temperature change,
/// validation::initial_phase_of), or one of the simulator's rules
/// (models::InitialPhaseRule) for every start of that test.
enum class InitialPhaseChoice { from_data, from_cold, from_hot };
/// "from_data", "from_cold", "from_hot".
std::string_view to_string(InitialPhaseChoice c);
enum class TestKind { isobaric, time_series };
enum class Delimiter { automatic, comma, whitespace };

/// Where a quantity is found in a file and in which unit it is written.
struct ColumnSpec {
  std::string column;  ///< header name, 1-based number (text) or dataset path (HDF5)
  std::string unit;    ///< as written in the description
};

/// One test of a dataset description, paths resolved.
struct TestDescription {
  std::string name;
  std::filesystem::path file;
  DataFormat format = DataFormat::text;
  Delimiter delimiter = Delimiter::automatic;
  bool header = true;  ///< text: the first line names the columns (false: it is data)
  std::string group;  ///< HDF5 only: prefix of dataset paths ("" = root)
  std::map<Quantity, ColumnSpec> columns;
  std::optional<double> nominal_stress_mpa;  ///< [MPa]
  std::string description;
  InitialPhaseChoice initial_phase = InitialPhaseChoice::from_data;
};

struct DatasetDescription {
  std::string name;
  std::string description;
  std::string source;  ///< the description file (or the bare data file)
  std::string text;    ///< the description's full text ("" for a bare data file)
  TestKind kind = TestKind::isobaric;
  std::vector<TestDescription> tests;
};

/// One imported test, every column converted to smasim's units.
struct MeasuredTest {
  std::string name;
  std::string source;       ///< the data file
  std::string description;
  TestKind kind = TestKind::isobaric;
  std::optional<double> nominal_stress_mpa;  ///< [MPa]
  InitialPhaseChoice initial_phase = InitialPhaseChoice::from_data;
  std::vector<std::size_t> line;  ///< per row: 1-based line of the text file, or HDF5 row
  std::map<Quantity, std::vector<double>> columns;  ///< in smasim_unit(q)
  std::map<Quantity, ColumnSpec> source_columns;    ///< what the description said

  std::size_t rows() const { return line.size(); }
  bool has(Quantity q) const { return columns.count(q) != 0; }
  /// The column of q; std::out_of_range naming the test when absent.
  const std::vector<double>& column(Quantity q) const;
};

/// Problems beyond this many are counted, not listed.
inline constexpr std::size_t kMaxReportedProblems = 20;

/// Text data files above this size are refused (descriptions, TOML, have
/// io::kMaxTomlFileBytes). A flexinol-isobaric row is 67 bytes, so 256 MiB is
/// about 4 million rows, more than a test bench records in an hour at 1 kHz;
/// the parsed columns take about half the text again, so one file stays
/// well below 1 GB in memory while read.
inline constexpr std::size_t kMaxTextDataBytes = std::size_t{256} << 20;

/// Reads and checks a dataset description; InputError listing every problem.
DatasetDescription load_dataset_description(const std::filesystem::path& path);
DatasetDescription parse_dataset_description(const std::string& text,
                                             const std::string& source_name,
                                             const std::filesystem::path& base_directory);

/// The description smasim assumes for a bare text file (the flexinol-isobaric
/// format): kind isobaric; header names matched case-insensitively:
/// time|t → s, temperature|T → °C, stress|sigma → MPa, strain|eps → 1
/// (fraction), voltage|V → V, current|I → A, angle|theta → deg;
/// name = the file stem; nominal_stress_mpa from a "<number>MPa" in the file
/// name when there is one (e.g. filtered_data_150MPa.txt → 150).
/// Throws InputError if the file cannot be read or has no header line.
DatasetDescription describe_bare_text_file(const std::filesystem::path& path);

/// Reads one test. Throws InputError (see the header comment).
MeasuredTest read_test(const TestDescription& test, TestKind kind);
/// As read_test for text, from the file's content; `source_name` names it.
MeasuredTest parse_text_test(const std::string& text, const std::string& source_name,
                             const TestDescription& test, TestKind kind);

/// Every test of a path: a dataset description (.toml) or a bare text
/// file (any other extension; see describe_bare_text_file). An HDF5 file
/// needs a description (its dataset paths), and is refused alone.
std::vector<MeasuredTest> load_measured_data(const std::filesystem::path& path);
/// The tests of all paths, in order; InputError if two tests share a name.
std::vector<MeasuredTest> load_measured_data(const std::vector<std::filesystem::path>& paths);

/// What read_measured_data read: the description of each path (a bare
/// file's as describe_bare_text_file gives it) and all their tests.
struct MeasuredData {
  std::vector<DatasetDescription> descriptions;  ///< one per path, in order
  std::vector<MeasuredTest> tests;               ///< as load_measured_data(paths)
};
/// As load_measured_data(paths), keeping the descriptions: each description
/// file is read once, so its `text` is exactly what was parsed (what an
/// output's header stores, even if the file changes meanwhile).
MeasuredData read_measured_data(const std::vector<std::filesystem::path>& paths);
/// The description texts (for output file headers): each description's
/// text, or "# bare data file <path>" for a bare file.
std::string describe_sources(const std::vector<DatasetDescription>& descriptions);
/// True if `path` is read as a dataset description (.toml, any case), the
/// rule of load_measured_data.
bool is_dataset_description(const std::filesystem::path& path);

}  // namespace smasim::io
