#pragma once
/// Import of numeric data from MATLAB `.mat` files (ARCHITECTURE.md, io/:
/// "MATLAB .mat import") through libmatio: level-5 files (MATLAB's default
/// up to `save -v7`, what Simulink writes) and v7.3 files (HDF5-based;
/// Debian's libmatio is built with HDF5), also v4. Formats only, no model.
///
/// A value is named by its variable and a *field path* inside it, the way
/// MATLAB writes it, with 1-based indices into struct arrays:
///
///     variable "SensorVoltage", field path "signals.values"
///         → SensorVoltage.signals.values       (Simulink "Structure with time")
///     variable "logsout", field path "signals(2).values"
///         → logsout.signals(2).values          (a multi-signal log)
///     variable "t", field path ""              → t (a plain array)
///     variable "runs", field path "(3).force"  → runs(3).force (a struct-array variable)
///
/// Numeric classes (double, single, integers, logical) are converted to
/// double. Everything else is refused with an InputError whose line reads
/// `<file>: <variable.field.path>: <what was expected>, got <what was found>`:
/// a missing file, a file that is not a MAT file, a missing variable (the
/// message lists the file's variables), a missing field or struct index
/// (it lists the fields, or the struct array's size), a path through a value
/// that is not a struct, a char/cell/sparse/object value, a complex value,
/// an empty array, and a matrix where a vector was expected (with its shape).
/// Damaged files, which libmatio alone would read as zeros or answer with
/// gigabyte allocations, are refused too: a level-5 file whose top-level
/// elements run past its end, a v7.3 file HDF5 cannot open, a variable
/// whose header declares more data than the file could hold (1100 bytes
/// per byte of file, above deflate's ratio) or 1 GiB.
///
/// A MatFile holds the file open for its lifetime (RAII); every read opens
/// nothing else. Values are read when asked for, not cached.

#include <cstddef>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "io/input_error.h"

namespace smasim::io {

enum class MatVersion { v4, v5, v73 };
/// "v4", "v5", "v7.3".
std::string_view to_string(MatVersion v);

/// One value of a MAT file as list_contents() reports it.
struct MatEntry {
  std::string path;                ///< e.g. "SensorVoltage.signals.values"
  std::string class_name;          ///< "double", "struct", "char", "cell", ...
  std::vector<std::size_t> dims;   ///< MATLAB's size(), e.g. {5001, 1}
  bool complex = false;
  std::size_t numel() const;
  /// "double 5001×1", "complex double 3×1", "struct 1×2".
  std::string describe() const;
};

/// The time vector and values of one logged signal (a Simulink "Structure
/// with time" variable, or two plain arrays), of equal length.
struct MatSignal {
  std::vector<double> time;    ///< as stored (no unit conversion)
  std::vector<double> values;  ///< as stored
};

class MatFile {
 public:
  /// Opens `path` read-only. InputError if it does not exist, is not a
  /// regular file, or is not a MAT file libmatio can read.
  explicit MatFile(const std::filesystem::path& path);
  ~MatFile();
  MatFile(const MatFile&) = delete;
  MatFile& operator=(const MatFile&) = delete;
  MatFile(MatFile&&) noexcept;
  MatFile& operator=(MatFile&&) noexcept;

  const std::filesystem::path& path() const { return path_; }
  MatVersion version() const;
  /// The names of the top-level variables, in file order.
  std::vector<std::string> variables() const;
  /// Every variable and, recursively, every field of every struct (struct
  /// arrays element by element, `signals(2).values`), with class and size;
  /// cells are listed but not entered.
  std::vector<MatEntry> list_contents() const;

  /// What `variable` + `field_path` names, as list_contents() would describe it.
  MatEntry entry(std::string_view variable, std::string_view field_path) const;

  /// The numeric vector (n×1, 1×n, or any array with one non-singleton
  /// dimension; a scalar is a vector of one) at variable/field_path.
  /// InputError as in the header comment.
  std::vector<double> vector(std::string_view variable, std::string_view field_path) const;
  /// Column `column_1based` of the numeric n×k matrix at variable/field_path
  /// (MATLAB's `x(:, column)`: the rows are the samples, as Simulink logs a
  /// k-wide signal). A vector has one column.
  std::vector<double> column(std::string_view variable, std::string_view field_path,
                             std::size_t column_1based) const;
  /// Time and values of a logged signal: time at time_variable/time_field,
  /// values at variable/field (optionally one column of a matrix); their
  /// lengths must agree (InputError naming both paths and lengths).
  MatSignal signal(std::string_view time_variable, std::string_view time_field,
                   std::string_view variable, std::string_view field,
                   std::optional<std::size_t> column_1based = std::nullopt) const;

 private:
  struct Handle;
  std::filesystem::path path_;
  std::unique_ptr<Handle> handle_;
};

/// "var", "var.field.path" or "var(2).field" (empty path → the variable alone).
std::string mat_path(std::string_view variable, std::string_view field_path);

/// Checks a field path's syntax: names ([A-Za-z][A-Za-z0-9_]*) separated by
/// '.', each optionally followed by a 1-based index "(k)"; the path may
/// start with an index alone, "(k).name", for an element of a struct-array
/// variable. Empty is valid.
/// nullopt if valid, else what is wrong.
std::optional<std::string> check_field_path(std::string_view field_path);

}  // namespace smasim::io
