/// Measured-data import: dataset descriptions (TOML), text and HDF5 tests.

#include "io/measured_data.h"

#include "io/hdf5_quiet.h"

#include <hdf5.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>
#include <regex>
#include <stdexcept>
#include <system_error>

#include "io/toml_support.h"
#include "io/toml_table_reader.h"

namespace smasim::io {

namespace fs = std::filesystem;

namespace {

using detail::QuietHdf5;

// ------------------------------------------------------------- units ---

struct UnitSpelling {
  Quantity quantity;
  std::string_view spelling;
  double scale;   ///< smasim value = scale · value + shift
  double shift;
};

/// Every accepted unit, its quantity and its conversion to smasim's unit.
constexpr std::array<UnitSpelling, 24> kUnits{{
    {Quantity::time, "s", 1.0, 0.0},
    {Quantity::time, "ms", 1e-3, 0.0},
    {Quantity::time, "min", 60.0, 0.0},
    {Quantity::temperature, "°C", 1.0, 0.0},
    {Quantity::temperature, "degC", 1.0, 0.0},
    {Quantity::temperature, "C", 1.0, 0.0},
    {Quantity::temperature, "K", 1.0, -273.15},
    {Quantity::stress, "MPa", 1.0, 0.0},
    {Quantity::stress, "kPa", 1e-3, 0.0},
    {Quantity::stress, "Pa", 1e-6, 0.0},
    {Quantity::stress, "GPa", 1e3, 0.0},
    {Quantity::strain, "1", 1.0, 0.0},
    {Quantity::strain, "-", 1.0, 0.0},
    {Quantity::strain, "–", 1.0, 0.0},  // en dash, as in ../shared/data/README.md
    {Quantity::strain, "%", 1e-2, 0.0},
    {Quantity::voltage, "V", 1.0, 0.0},
    {Quantity::voltage, "mV", 1e-3, 0.0},
    {Quantity::current, "A", 1.0, 0.0},
    {Quantity::current, "mA", 1e-3, 0.0},
    {Quantity::angle, "rad", 1.0, 0.0},
    {Quantity::angle, "deg", 3.14159265358979323846 / 180.0, 0.0},
    {Quantity::angle, "°", 3.14159265358979323846 / 180.0, 0.0},
    {Quantity::strain, "mm/mm", 1.0, 0.0},
    {Quantity::strain, "m/m", 1.0, 0.0},
}};

const UnitSpelling* find_unit(Quantity q, std::string_view unit) {
  for (const UnitSpelling& u : kUnits)
    if (u.quantity == q && u.spelling == unit) return &u;
  return nullptr;
}

/// `value` converted to smasim's unit; nullopt when that is no longer a
/// finite number (1e308 GPa in MPa): the header promises finite values.
std::optional<double> converted(const UnitSpelling& u, double value) {
  const double x = u.scale * value + u.shift;
  return std::isfinite(x) ? std::optional<double>(x) : std::nullopt;
}

std::string conversion_problem(const UnitSpelling& u, double value) {
  return "must be a finite number in " + std::string(smasim_unit(u.quantity)) + " after conversion from " +
         std::string(u.spelling) + ", got " + format_float(value) + " " + std::string(u.spelling);
}

/// The quantity another spelling belongs to, for "a stress unit" in messages.
std::optional<Quantity> quantity_of_unit(std::string_view unit) {
  for (const UnitSpelling& u : kUnits)
    if (u.spelling == unit) return u.quantity;
  return std::nullopt;
}

std::string unit_problem(Quantity q, std::string_view unit) {
  std::string msg = "unit must be one of " + accepted_units(q) + " (a " +
                    std::string(to_string(q)) + " unit), got \"" + std::string(unit) + "\"";
  if (const auto other = quantity_of_unit(unit))
    msg += " (a " + std::string(to_string(*other)) + " unit)";
  else
    msg += " (unknown unit)";
  return msg;
}

/// HDF5 `units` attributes written by smasim say "degC", "1", ...; these
/// are compared after mapping both sides to (quantity, scale, shift).
bool same_unit(Quantity q, std::string_view a, std::string_view b) {
  const UnitSpelling* ua = find_unit(q, a);
  const UnitSpelling* ub = find_unit(q, b);
  return ua && ub && ua->scale == ub->scale && ua->shift == ub->shift;
}

// ----------------------------------------------------------- helpers ---

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::string_view trim(std::string_view s) {
  const auto is_space = [](char c) { return std::isspace(static_cast<unsigned char>(c)) != 0; };
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

/// `text` without a UTF-8 byte-order mark at its start.
std::string_view without_bom(std::string_view text) {
  constexpr std::string_view kBom = "\xEF\xBB\xBF";
  return text.substr(0, kBom.size()) == kBom ? text.substr(kBom.size()) : text;
}

std::string_view unquote(std::string_view s) {
  if (s.size() >= 2 && ((s.front() == '"' && s.back() == '"') || (s.front() == '\'' && s.back() == '\'')))
    return s.substr(1, s.size() - 2);
  return s;
}

std::vector<std::string_view> split(std::string_view line, bool comma) {
  std::vector<std::string_view> cells;
  if (comma) {
    std::size_t start = 0;
    while (true) {
      const std::size_t end = line.find(',', start);
      cells.push_back(trim(line.substr(start, end == std::string_view::npos ? end : end - start)));
      if (end == std::string_view::npos) break;
      start = end + 1;
    }
    return cells;
  }
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    if (i >= line.size()) break;
    std::size_t j = i;
    while (j < line.size() && !std::isspace(static_cast<unsigned char>(line[j]))) ++j;
    cells.push_back(line.substr(i, j - i));
    i = j;
  }
  return cells;
}

/// Collects problems up to kMaxReportedProblems and counts the rest.
class Problems {
 public:
  void add(std::string line) {
    if (lines_.size() < kMaxReportedProblems)
      lines_.push_back(std::move(line));
    else
      ++more_;
  }
  bool empty() const { return lines_.empty(); }
  void throw_if_any(const std::string& source) const {
    if (lines_.empty()) return;
    std::vector<std::string> all = lines_;
    if (more_ > 0)
      all.push_back(input_problem(source, "", "... and " + std::to_string(more_) +
                                                  " more problems of the same kind"));
    throw InputError(join(all));
  }

 private:
  std::vector<std::string> lines_;
  std::size_t more_ = 0;
};

/// A cell's number, or what is wrong with it.
struct CellValue {
  double value = 0.0;
  std::string problem;  ///< empty when the value is usable
};

CellValue parse_cell(std::string_view cell) {
  if (cell.empty()) return {0.0, "empty cell"};
  std::string_view digits = cell;
  if (digits.front() == '+') digits.remove_prefix(1);
  double x = 0.0;
  const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), x);
  if (ec != std::errc() || end != digits.data() + digits.size())
    return {0.0, "not a number, got \"" + std::string(cell) + "\""};
  if (std::isnan(x)) return {x, "NaN, a measured value must be a finite number"};
  if (!std::isfinite(x)) return {x, "infinite, a measured value must be a finite number"};
  return {x, {}};
}

bool valid_test_name(const std::string& name) {
  return !name.empty() && std::all_of(name.begin(), name.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.';
  });
}

std::string sanitize_name(const std::string& raw) {
  std::string out;
  for (char c : raw)
    out += (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.') ? c : '_';
  return out.empty() ? std::string("test") : out;
}

bool is_hdf5_extension(const fs::path& p) {
  const std::string e = lower(p.extension().string());
  return e == ".h5" || e == ".hdf5" || e == ".he5";
}

std::optional<Quantity> quantity_from_name(std::string_view name) {
  for (Quantity q : all_quantities())
    if (to_string(q) == name) return q;
  return std::nullopt;
}

/// Checks every converted column: finite after conversion, above absolute
/// zero, time strictly increasing. `where(row, q)` names a cell.
template <class Where>
void check_values(const MeasuredTest& t, Problems& problems, Where&& where) {
  for (const auto& [q, values] : t.columns) {
    for (std::size_t i = 0; i < values.size(); ++i) {
      if (q == Quantity::temperature && values[i] < -273.15)
        problems.add(where(i, q, "below absolute zero: " + format_float(values[i]) + " degC"));
      if (q == Quantity::time && i > 0 && !(values[i] > values[i - 1]))
        problems.add(where(i, q,
                           "time must increase strictly from row to row, got " +
                               format_float(values[i]) + " s after " + format_float(values[i - 1]) +
                               " s (line " + std::to_string(t.line[i - 1]) + ")"));
    }
  }
}

void check_kind(const MeasuredTest& t, const TestDescription& d, TestKind kind, Problems& problems) {
  (void)d;
  if (kind == TestKind::isobaric) {
    for (Quantity q : {Quantity::temperature, Quantity::strain})
      if (!t.has(q))
        problems.add(input_problem(t.source, "", "an isobaric test needs a " +
                                                     std::string(to_string(q)) + " column"));
    if (!t.has(Quantity::stress) && !t.nominal_stress_mpa)
      problems.add(input_problem(t.source, "",
                                 "an isobaric test needs a stress column or nominal_stress_mpa"));
    if (t.rows() < 3)
      problems.add(input_problem(t.source, "", "an isobaric test needs at least 3 data rows, got " +
                                                   std::to_string(t.rows())));
  } else {
    if (!t.has(Quantity::time))
      problems.add(input_problem(t.source, "", "a time_series test needs a time column"));
    if (t.rows() < 2)
      problems.add(input_problem(t.source, "", "a time_series test needs at least 2 data rows, got " +
                                                   std::to_string(t.rows())));
  }
}

MeasuredTest empty_test(const TestDescription& d, const std::string& source, TestKind kind) {
  MeasuredTest t;
  t.name = d.name;
  t.source = source;
  t.description = d.description;
  t.kind = kind;
  t.nominal_stress_mpa = d.nominal_stress_mpa;
  t.initial_phase = d.initial_phase;
  t.source_columns = d.columns;
  return t;
}

// --------------------------------------------------------------- HDF5 ---


/// An HDF5 identifier closed by `close` on scope exit.
class Hid {
 public:
  Hid(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  ~Hid() {
    if (id_ >= 0) (void)close_(id_);
  }
  Hid(const Hid&) = delete;
  Hid& operator=(const Hid&) = delete;
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

std::optional<std::string> read_string_attribute(hid_t object, const char* name) {
  if (H5Aexists(object, name) <= 0) return std::nullopt;
  Hid attr(H5Aopen(object, name, H5P_DEFAULT), H5Aclose);
  if (!attr.ok()) return std::nullopt;
  Hid type(H5Aget_type(attr.get()), H5Tclose);
  if (!type.ok() || H5Tget_class(type.get()) != H5T_STRING) return std::nullopt;
  if (H5Tis_variable_str(type.get()) > 0) {
    Hid mem(H5Tcopy(H5T_C_S1), H5Tclose);
    if (H5Tset_size(mem.get(), H5T_VARIABLE) < 0) return std::nullopt;
    (void)H5Tset_cset(mem.get(), H5Tget_cset(type.get()));
    char* text = nullptr;
    if (H5Aread(attr.get(), mem.get(), &text) < 0 || !text) return std::nullopt;
    std::string out(text);
    H5free_memory(text);
    return out;
  }
  const std::size_t size = H5Tget_size(type.get());
  std::string buffer(size, '\0');
  Hid mem(H5Tcopy(type.get()), H5Tclose);
  if (H5Aread(attr.get(), mem.get(), buffer.data()) < 0) return std::nullopt;
  buffer.resize(std::strlen(buffer.c_str()));
  return buffer;
}

MeasuredTest read_hdf5_test(const TestDescription& d, TestKind kind) {
  const std::string source = d.file.string();
  // HDF5 would block opening a FIFO, and read a device as if it were a file.
  require_regular_file(d.file);
  const QuietHdf5 quiet;
  if (H5Fis_hdf5(source.c_str()) <= 0)
    throw InputError(input_problem(source, "", "is not an HDF5 file (the description says format = \"hdf5\")"));
  Hid file(H5Fopen(source.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!file.ok()) throw InputError(input_problem(source, "", "cannot be opened as an HDF5 file"));

  MeasuredTest t = empty_test(d, source, kind);
  Problems problems;
  std::map<Quantity, std::string> paths;
  std::optional<std::size_t> length;
  Quantity length_from = Quantity::time;
  for (const auto& [q, spec] : d.columns) {
    std::string path = spec.column;
    if (!d.group.empty()) path = d.group + (d.group.back() == '/' ? "" : "/") + path;
    if (path.empty() || path.front() != '/') path = "/" + path;
    paths[q] = path;
    const std::string where = "dataset \"" + path + "\" (" + std::string(to_string(q)) + ")";
    if (H5Oexists_by_name(file.get(), path.c_str(), H5P_DEFAULT) <= 0) {
      problems.add(input_problem(source, where, "no such dataset"));
      continue;
    }
    Hid set(H5Dopen2(file.get(), path.c_str(), H5P_DEFAULT), H5Dclose);
    if (!set.ok()) {
      problems.add(input_problem(source, where, "is not a dataset"));
      continue;
    }
    Hid type(H5Dget_type(set.get()), H5Tclose);
    const H5T_class_t cls = H5Tget_class(type.get());
    if (cls != H5T_FLOAT && cls != H5T_INTEGER) {
      problems.add(input_problem(source, where, "must hold numbers (integer or float)"));
      continue;
    }
    Hid space(H5Dget_space(set.get()), H5Sclose);
    const int rank = H5Sget_simple_extent_ndims(space.get());
    hsize_t dims[2] = {0, 0};
    if (rank < 1 || rank > 2 || H5Sget_simple_extent_dims(space.get(), dims, nullptr) < 0 ||
        (rank == 2 && dims[1] != 1)) {
      problems.add(input_problem(source, where,
                                 "must be one-dimensional (n or n x 1), got rank " + std::to_string(rank)));
      continue;
    }
    const auto n = static_cast<std::size_t>(dims[0]);
    if (length && *length != n) {
      problems.add(input_problem(source, where,
                                 "has " + std::to_string(n) + " rows, the " +
                                     std::string(to_string(length_from)) + " dataset has " +
                                     std::to_string(*length)));
      continue;
    }
    if (!length) {
      length = n;
      length_from = q;
    }
    if (const auto file_unit = read_string_attribute(set.get(), "units")) {
      if (find_unit(q, *file_unit) && !same_unit(q, *file_unit, spec.unit))
        problems.add(input_problem(source, where + " attribute units",
                                   "says \"" + *file_unit + "\" but the description says \"" +
                                       spec.unit + "\""));
      else if (!find_unit(q, *file_unit))
        problems.add(input_problem(source, where + " attribute units",
                                   unit_problem(q, *file_unit) + " (the description says \"" +
                                       spec.unit + "\")"));
    }
    std::vector<double> values(n);
    if (n > 0 &&
        H5Dread(set.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()) < 0) {
      problems.add(input_problem(source, where, "cannot be read"));
      continue;
    }
    const UnitSpelling* unit = find_unit(q, spec.unit);
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite(values[i])) {
        problems.add(input_problem(source,
                                   "row " + std::to_string(i + 1) + ", " + where,
                                   std::string(std::isnan(values[i]) ? "NaN" : "infinite") +
                                       ", a measured value must be a finite number"));
        continue;
      }
      const auto x = converted(*unit, values[i]);
      if (!x) {
        problems.add(input_problem(source, "row " + std::to_string(i + 1) + ", " + where,
                                   conversion_problem(*unit, values[i])));
        continue;
      }
      values[i] = *x;
    }
    t.columns[q] = std::move(values);
  }
  problems.throw_if_any(source);
  if (length && *length == 0) throw InputError(input_problem(source, "", "the datasets are empty (0 rows)"));
  t.line.resize(length.value_or(0));
  for (std::size_t i = 0; i < t.line.size(); ++i) t.line[i] = i + 1;
  check_values(t, problems, [&](std::size_t row, Quantity q, const std::string& what) {
    return input_problem(source, "row " + std::to_string(row + 1) + ", dataset \"" + paths[q] +
                                     "\" (" + std::string(to_string(q)) + ")",
                         what);
  });
  check_kind(t, d, kind, problems);
  problems.throw_if_any(source);
  return t;
}

// -------------------------------------------------------- description ---

std::string at_line(const TomlValue& v, const std::string& key) {
  const auto line = v.location().line();
  return line > 0 ? "line " + std::to_string(line) + ", " + key : key;
}

/// Reads a `columns` table into `out` (listed quantities replaced).
void read_columns(const TomlValue& table, const std::string& prefix, const std::string& source,
                  std::map<Quantity, ColumnSpec>& out, std::vector<std::string>& problems) {
  if (!table.is_table()) {
    problems.push_back(input_problem(source, at_line(table, prefix),
                                     "must be a table of quantity = { column = ..., unit = ... }, got " +
                                         describe(table)));
    return;
  }
  for (const auto& [key, value] : table.as_table()) {
    const std::string where = prefix + "." + key;
    const auto q = quantity_from_name(key);
    if (!q) {
      std::string list;
      for (Quantity x : all_quantities()) list += (list.empty() ? "" : ", ") + std::string(to_string(x));
      problems.push_back(input_problem(source, at_line(value, where),
                                       "unknown quantity; allowed: " + list));
      continue;
    }
    if (!value.is_table()) {
      problems.push_back(input_problem(source, at_line(value, where),
                                       "must be a table { column = ..., unit = ... }, got " +
                                           describe(value)));
      continue;
    }
    ColumnSpec spec;
    bool good = true;
    for (const auto& [k, v] : value.as_table()) {
      if (k != "column" && k != "unit") {
        problems.push_back(input_problem(source, at_line(v, where + "." + k),
                                         "unknown key; allowed here: column, unit"));
        good = false;
      }
    }
    const auto& t = value.as_table();
    const auto c = t.find("column");
    if (c == t.end()) {
      problems.push_back(input_problem(source, at_line(value, where + ".column"), "is required"));
      good = false;
    } else if (c->second.is_string() && !c->second.as_string().str.empty()) {
      spec.column = c->second.as_string().str;
    } else if (c->second.is_integer() && c->second.as_integer() >= 1) {
      spec.column = std::to_string(c->second.as_integer());
    } else {
      problems.push_back(input_problem(source, at_line(c->second, where + ".column"),
                                       "must be a column name, a 1-based column number or a "
                                       "dataset path, got " + describe(c->second)));
      good = false;
    }
    const auto u = t.find("unit");
    if (u == t.end()) {
      problems.push_back(input_problem(source, at_line(value, where + ".unit"),
                                       "is required (" + accepted_units(*q) + ")"));
      good = false;
    } else if (!u->second.is_string()) {
      problems.push_back(input_problem(source, at_line(u->second, where + ".unit"),
                                       "must be a string (" + accepted_units(*q) + "), got " +
                                           describe(u->second)));
      good = false;
    } else if (!find_unit(*q, u->second.as_string().str)) {
      problems.push_back(input_problem(source, at_line(u->second, where + ".unit"),
                                       unit_problem(*q, u->second.as_string().str)));
      good = false;
    } else {
      spec.unit = u->second.as_string().str;
    }
    if (good) out[*q] = spec;
  }
}

std::optional<DataFormat> read_format(TableReader& r) {
  const auto f = r.choice("format", {"text", "hdf5"}, false);
  if (!f) return std::nullopt;
  return *f == "hdf5" ? DataFormat::hdf5 : DataFormat::text;
}

std::optional<Delimiter> read_delimiter(TableReader& r) {
  const auto d = r.choice("delimiter", {"auto", "comma", "whitespace"}, false);
  if (!d) return std::nullopt;
  return *d == "comma" ? Delimiter::comma : *d == "whitespace" ? Delimiter::whitespace : Delimiter::automatic;
}

}  // namespace

// ------------------------------------------------------------- public ---

std::string_view to_string(Quantity q) {
  switch (q) {
    case Quantity::time: return "time";
    case Quantity::temperature: return "temperature";
    case Quantity::stress: return "stress";
    case Quantity::strain: return "strain";
    case Quantity::voltage: return "voltage";
    case Quantity::current: return "current";
    case Quantity::angle: return "angle";
  }
  return "?";
}

std::string_view smasim_unit(Quantity q) {
  switch (q) {
    case Quantity::time: return "s";
    case Quantity::temperature: return "degC";
    case Quantity::stress: return "MPa";
    case Quantity::strain: return "1";
    case Quantity::voltage: return "V";
    case Quantity::current: return "A";
    case Quantity::angle: return "rad";
  }
  return "?";
}

const std::vector<Quantity>& all_quantities() {
  static const std::vector<Quantity> all{Quantity::time,    Quantity::temperature, Quantity::stress,
                                         Quantity::strain,  Quantity::voltage,     Quantity::current,
                                         Quantity::angle};
  return all;
}

std::optional<double> to_smasim_unit(Quantity q, std::string_view unit, double value) {
  const UnitSpelling* u = find_unit(q, unit);
  if (!u) return std::nullopt;
  return u->scale * value + u->shift;
}

std::string accepted_units(Quantity q) {
  std::string list;
  for (const UnitSpelling& u : kUnits)
    if (u.quantity == q) list += (list.empty() ? "" : ", ") + std::string(u.spelling);
  return list;
}

const std::vector<double>& MeasuredTest::column(Quantity q) const {
  const auto it = columns.find(q);
  if (it == columns.end())
    throw std::out_of_range("measured test \"" + name + "\" (" + source + ") has no " +
                            std::string(to_string(q)) + " column");
  return it->second;
}

namespace {

std::optional<InitialPhaseChoice> read_initial_phase(TableReader& r) {
  const auto v = r.choice("initial_phase", {"from_data", "from_cold", "from_hot"}, false);
  if (!v) return std::nullopt;
  return *v == "from_cold" ? InitialPhaseChoice::from_cold
         : *v == "from_hot" ? InitialPhaseChoice::from_hot
                            : InitialPhaseChoice::from_data;
}

}  // namespace

std::string_view to_string(InitialPhaseChoice c) {
  switch (c) {
    case InitialPhaseChoice::from_cold: return "from_cold";
    case InitialPhaseChoice::from_hot: return "from_hot";
    case InitialPhaseChoice::from_data: break;
  }
  return "from_data";
}

DatasetDescription parse_dataset_description(const std::string& text, const std::string& source_name,
                                             const fs::path& base_directory) {
  const TomlValue root = parse_toml(text, source_name);
  std::vector<std::string> problems;
  TableReader top(root, "", source_name, problems);
  top.reject_unknown({"name", "description", "kind", "format", "delimiter", "header", "initial_phase",
                      "columns", "tests"});
  DatasetDescription d;
  d.source = source_name;
  d.text = text;
  d.name = top.text("name", false).value_or("");
  d.description = top.text("description", false).value_or("");
  const auto kind = top.choice("kind", {"isobaric", "time_series"}, false);
  d.kind = kind && *kind == "time_series" ? TestKind::time_series : TestKind::isobaric;
  const auto format = read_format(top);
  const Delimiter delimiter = read_delimiter(top).value_or(Delimiter::automatic);
  const bool header = top.boolean("header", false).value_or(true);
  const InitialPhaseChoice initial_phase = read_initial_phase(top).value_or(InitialPhaseChoice::from_data);

  std::map<Quantity, ColumnSpec> columns;
  const auto& table = root.as_table();
  if (const auto c = table.find("columns"); c != table.end())
    read_columns(c->second, "columns", source_name, columns, problems);

  const auto tests = table.find("tests");
  if (tests == table.end() || !tests->second.is_array() || tests->second.as_array().empty()) {
    problems.push_back(input_problem(source_name, "tests",
                                     "is required: an array of tables [[tests]] with name and file"));
  } else {
    const auto& array = tests->second.as_array();
    for (std::size_t i = 0; i < array.size(); ++i) {
      const TomlValue& entry = array[i];
      const std::string prefix = "tests[" + std::to_string(i) + "]";
      if (!entry.is_table()) {
        problems.push_back(input_problem(source_name, prefix, "must be a table, got " + describe(entry)));
        continue;
      }
      TableReader r(entry, prefix, source_name, problems);
      r.reject_unknown({"name", "file", "nominal_stress_mpa", "description", "group", "columns",
                        "format", "delimiter", "header", "initial_phase"});
      TestDescription t;
      const auto file = r.text("file", true);
      t.name = r.text("name", false).value_or(file ? sanitize_name(fs::path(*file).stem().string()) : "");
      if (!t.name.empty() && !valid_test_name(t.name))
        r.problem("name", "must be letters, digits, '_', '-' or '.', got \"" + t.name + "\"");
      if (file) t.file = (fs::path(*file).is_absolute() ? fs::path(*file) : base_directory / *file).lexically_normal();
      t.nominal_stress_mpa = r.number("nominal_stress_mpa", "MPa", -1e5, 1e5, false);
      t.description = r.text("description", false).value_or("");
      t.group = r.text("group", false).value_or("");
      const auto own_format = read_format(r);
      t.format = own_format ? *own_format
                 : format   ? *format
                 : is_hdf5_extension(t.file) ? DataFormat::hdf5
                                             : DataFormat::text;
      t.delimiter = read_delimiter(r).value_or(delimiter);
      t.header = r.boolean("header", false).value_or(header);
      t.initial_phase = read_initial_phase(r).value_or(initial_phase);
      t.columns = columns;
      if (const auto c = entry.as_table().find("columns"); c != entry.as_table().end())
        read_columns(c->second, prefix + ".columns", source_name, t.columns, problems);
      if (!t.header && t.format == DataFormat::text) {
        // Without a header line there are no names to find.
        for (const auto& [q, spec] : t.columns)
          if (spec.column.empty() || !std::all_of(spec.column.begin(), spec.column.end(),
                                                  [](char ch) { return std::isdigit(static_cast<unsigned char>(ch)); }))
            r.problem("columns", "header = false: columns must be given by number (1-based), got \"" +
                                     spec.column + "\" for " + std::string(to_string(q)));
      }
      if (t.columns.empty())
        r.problem("columns", "no columns: give a [columns] table or tests.columns");
      for (const TestDescription& other : d.tests)
        if (!t.name.empty() && other.name == t.name) r.problem("name", "\"" + t.name + "\" is used twice");
      if (d.kind == TestKind::isobaric) {
        for (Quantity q : {Quantity::temperature, Quantity::strain})
          if (!t.columns.count(q))
            r.problem("columns", "an isobaric test needs a " + std::string(to_string(q)) + " column");
        if (!t.columns.count(Quantity::stress) && !t.nominal_stress_mpa)
          r.problem("nominal_stress_mpa",
                    "an isobaric test needs a stress column or nominal_stress_mpa");
      } else if (!t.columns.count(Quantity::time)) {
        r.problem("columns", "a time_series test needs a time column");
      }
      d.tests.push_back(std::move(t));
    }
  }
  if (!problems.empty()) throw InputError(join(problems));
  return d;
}

DatasetDescription load_dataset_description(const fs::path& path) {
  return parse_dataset_description(read_input_file(path), path.string(), path.parent_path());
}

DatasetDescription describe_bare_text_file(const fs::path& path) {
  const std::string text = read_input_file(path, kMaxTextDataBytes);
  const std::string source = path.string();
  // The header: the first line that is neither blank nor a comment.
  std::string_view rest = without_bom(text);
  std::string_view header;
  while (!rest.empty()) {
    const std::size_t end = rest.find('\n');
    std::string_view line = trim(rest.substr(0, end));
    rest = end == std::string_view::npos ? std::string_view{} : rest.substr(end + 1);
    if (line.empty() || line.front() == '#') continue;
    header = line;
    break;
  }
  if (header.empty())
    throw InputError(input_problem(source, "line 1", "the file is empty: no header line and no data rows"));
  const bool comma = header.find(',') != std::string_view::npos;
  struct Alias {
    std::string_view name;
    Quantity q;
    std::string_view unit;
  };
  constexpr std::array<Alias, 14> aliases{{{"time", Quantity::time, "s"},
                                           {"t", Quantity::time, "s"},
                                           {"temperature", Quantity::temperature, "degC"},
                                           {"T", Quantity::temperature, "degC"},
                                           {"stress", Quantity::stress, "MPa"},
                                           {"sigma", Quantity::stress, "MPa"},
                                           {"strain", Quantity::strain, "1"},
                                           {"eps", Quantity::strain, "1"},
                                           {"voltage", Quantity::voltage, "V"},
                                           {"V", Quantity::voltage, "V"},
                                           {"current", Quantity::current, "A"},
                                           {"I", Quantity::current, "A"},
                                           {"angle", Quantity::angle, "deg"},
                                           {"theta", Quantity::angle, "deg"}}};
  TestDescription t;
  t.file = path;
  t.name = sanitize_name(path.stem().string());
  for (std::string_view cell : split(header, comma)) {
    const std::string name(unquote(cell));
    for (const Alias& a : aliases) {
      // Single-letter aliases are case-sensitive (t is time, T temperature).
      const bool match = a.name.size() == 1 ? name == a.name : lower(name) == a.name;
      if (match && !t.columns.count(a.q)) t.columns[a.q] = {name, std::string(a.unit)};
    }
  }
  static const std::regex mpa(R"(([0-9]+(\.[0-9]+)?)\s*MPa)", std::regex::icase);
  std::smatch m;
  const std::string filename = path.filename().string();
  if (std::regex_search(filename, m, mpa)) t.nominal_stress_mpa = std::stod(m[1].str());
  t.description = "bare text file; columns from its header, default units";
  DatasetDescription d;
  d.source = source;
  d.name = t.name;
  d.kind = TestKind::isobaric;
  d.tests.push_back(std::move(t));
  return d;
}

MeasuredTest parse_text_test(const std::string& text, const std::string& source,
                             const TestDescription& d, TestKind kind) {
  MeasuredTest t = empty_test(d, source, kind);
  Problems problems;

  // Lines with their 1-based numbers; '\r' of CRLF files dropped, and a
  // UTF-8 byte-order mark at the start (Excel's "CSV UTF-8" writes one).
  struct Line {
    std::size_t number;
    std::string_view text;
  };
  std::vector<Line> lines;
  {
    std::string_view rest = without_bom(text);
    std::size_t number = 0;
    while (!rest.empty()) {
      const std::size_t end = rest.find('\n');
      std::string_view line = rest.substr(0, end);
      rest = end == std::string_view::npos ? std::string_view{} : rest.substr(end + 1);
      ++number;
      if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
      const std::string_view content = trim(line);
      if (content.empty() || content.front() == '#') continue;
      lines.push_back({number, line});
    }
  }
  if (lines.empty())
    throw InputError(input_problem(source, "line 1", "the file is empty: no header line and no data rows"));

  // Without a header (MATLAB's dlmwrite, save -ascii) the first line is
  // data: its cells name the columns "column 1", "column 2", ...
  const Line& header_line = lines.front();
  const bool comma = d.delimiter == Delimiter::comma ||
                     (d.delimiter == Delimiter::automatic &&
                      header_line.text.find(',') != std::string_view::npos);
  std::vector<std::string> header;
  for (std::string_view cell : split(header_line.text, comma))
    header.emplace_back(d.header ? std::string(unquote(cell)) : "column " + std::to_string(header.size() + 1));
  const std::string header_where =
      "line " + std::to_string(header_line.number) + (d.header ? " (header)" : " (first data row)");
  std::string header_list;
  for (const std::string& h : header) header_list += (header_list.empty() ? "\"" : ", \"") + h + "\"";

  // Resolve each mapped quantity to a column index.
  std::map<Quantity, std::size_t> index;
  for (const auto& [q, spec] : d.columns) {
    const std::string& c = spec.column;
    const bool numeric = !c.empty() && std::all_of(c.begin(), c.end(), [](char ch) { return std::isdigit(static_cast<unsigned char>(ch)); });
    if (numeric) {
      // from_chars, not stoul: a number too large for size_t (a string
      // column of 20 digits) is no column either, not std::out_of_range.
      std::size_t k = 0;
      const auto [end, ec] = std::from_chars(c.data(), c.data() + c.size(), k);
      if (ec != std::errc() || end != c.data() + c.size() || k < 1 || k > header.size())
        problems.add(input_problem(source, header_where,
                                   "no column " + c + " for " + std::string(to_string(q)) +
                                       ": the header has " + std::to_string(header.size()) +
                                       " columns (" + header_list + ")"));
      else
        index[q] = k - 1;
      continue;
    }
    std::vector<std::size_t> exact, folded;
    for (std::size_t k = 0; k < header.size(); ++k) {
      if (header[k] == c) exact.push_back(k);
      if (lower(header[k]) == lower(c)) folded.push_back(k);
    }
    const std::vector<std::size_t>& found = exact.empty() ? folded : exact;
    if (found.size() == 1) {
      index[q] = found.front();
    } else if (found.empty()) {
      problems.add(input_problem(source, header_where,
                                 "missing column \"" + c + "\" (" + std::string(to_string(q)) +
                                     "); the header has " + header_list));
    } else {
      problems.add(input_problem(source, header_where,
                                 "column \"" + c + "\" (" + std::string(to_string(q)) +
                                     ") is ambiguous: it appears " + std::to_string(found.size()) +
                                     " times in " + header_list));
    }
  }
  problems.throw_if_any(source);
  if (d.header && lines.size() == 1)
    throw InputError(input_problem(source, "line " + std::to_string(header_line.number + 1),
                                   "no data rows after the header (line " +
                                       std::to_string(header_line.number) + ")"));

  auto cell_where = [&](std::size_t line_number, std::size_t k) {
    return "line " + std::to_string(line_number) + ", column " + std::to_string(k + 1) + " (\"" +
           header[k] + "\")";
  };
  std::map<Quantity, const UnitSpelling*> units;
  for (const auto& [q, k] : index) {
    units[q] = find_unit(q, d.columns.at(q).unit);
    if (!units[q])  // descriptions are checked on reading; a hand-made one may not be
      problems.add(input_problem(source, cell_where(header_line.number, k),
                                 unit_problem(q, d.columns.at(q).unit)));
    t.columns[q].reserve(lines.size() - 1);
  }
  problems.throw_if_any(source);

  for (std::size_t li = d.header ? 1 : 0; li < lines.size(); ++li) {
    const Line& line = lines[li];
    const std::vector<std::string_view> cells = split(line.text, comma);
    if (cells.size() < header.size()) {
      problems.add(input_problem(
          source, cell_where(line.number, cells.size()),
          "missing: the row has " + std::to_string(cells.size()) + " cells, the " +
              (d.header ? "header " : "first row ") + std::to_string(header.size()) + " (truncated row)"));
      continue;
    }
    if (cells.size() > header.size()) {
      problems.add(input_problem(source,
                                 "line " + std::to_string(line.number) + ", column " +
                                     std::to_string(header.size() + 1),
                                 "extra cell \"" + std::string(cells[header.size()]) +
                                     "\": the row has " + std::to_string(cells.size()) + " cells, the " +
                                     (d.header ? "header " : "first row ") + std::to_string(header.size())));
      continue;
    }
    bool row_good = true;
    std::map<Quantity, double> row;
    for (const auto& [q, k] : index) {
      const CellValue v = parse_cell(cells[k]);
      if (!v.problem.empty()) {
        problems.add(input_problem(source, cell_where(line.number, k), v.problem));
        row_good = false;
        continue;
      }
      const auto x = converted(*units[q], v.value);
      if (!x) {
        problems.add(input_problem(source, cell_where(line.number, k), conversion_problem(*units[q], v.value)));
        row_good = false;
        continue;
      }
      row[q] = *x;
    }
    if (!row_good) continue;
    t.line.push_back(line.number);
    for (const auto& [q, value] : row) t.columns[q].push_back(value);
  }
  problems.throw_if_any(source);
  check_values(t, problems, [&](std::size_t row, Quantity q, const std::string& what) {
    return input_problem(source, cell_where(t.line[row], index.at(q)), what);
  });
  check_kind(t, d, kind, problems);
  problems.throw_if_any(source);
  return t;
}

MeasuredTest read_test(const TestDescription& test, TestKind kind) {
  if (test.format == DataFormat::hdf5) return read_hdf5_test(test, kind);
  return parse_text_test(read_input_file(test.file, kMaxTextDataBytes), test.file.string(), test, kind);
}

bool is_dataset_description(const fs::path& path) { return lower(path.extension().string()) == ".toml"; }

namespace {

/// The description of one path given to load_measured_data.
DatasetDescription describe_path(const fs::path& path) {
  if (is_dataset_description(path)) return load_dataset_description(path);
  if (is_hdf5_extension(path))
    throw InputError(input_problem(path.string(), "",
                                   "an HDF5 data file needs a dataset description (.toml) that "
                                   "names its datasets and units; see io/measured_data.h"));
  return describe_bare_text_file(path);
}

}  // namespace

std::vector<MeasuredTest> load_measured_data(const fs::path& path) {
  const DatasetDescription d = describe_path(path);
  std::vector<MeasuredTest> tests;
  for (const TestDescription& t : d.tests) tests.push_back(read_test(t, d.kind));
  return tests;
}

std::vector<MeasuredTest> load_measured_data(const std::vector<fs::path>& paths) {
  return read_measured_data(paths).tests;
}

MeasuredData read_measured_data(const std::vector<fs::path>& paths) {
  MeasuredData all;
  for (const fs::path& p : paths) {
    DatasetDescription d = describe_path(p);
    for (const TestDescription& description : d.tests) {
      MeasuredTest t = read_test(description, d.kind);
      for (const MeasuredTest& other : all.tests)
        if (other.name == t.name)
          throw InputError(input_problem(t.source, "",
                                         "test name \"" + t.name + "\" is also used by " +
                                             other.source + "; give the tests distinct names"));
      all.tests.push_back(std::move(t));
    }
    all.descriptions.push_back(std::move(d));
  }
  if (all.tests.empty()) throw InputError("no measured data given");
  return all;
}

std::string describe_sources(const std::vector<DatasetDescription>& descriptions) {
  std::string all;
  for (const DatasetDescription& d : descriptions) {
    if (is_dataset_description(d.source)) {
      all += "# ---- dataset description " + d.source + "\n" + d.text + "\n";
    } else {
      all += "# ---- bare data file " + d.source + "\n";
    }
  }
  return all;
}

}  // namespace smasim::io
