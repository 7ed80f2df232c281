#include "io/actuator_dataset.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <set>
#include <string_view>

#include "io/mat_file.h"
#include "io/toml_support.h"
#include "io/toml_table_reader.h"

namespace smasim::io {
namespace fs = std::filesystem;
namespace {

struct UnitFactor {
  std::string_view unit;
  double scale;   ///< SI = scale · value + offset
  double offset;
};

const std::vector<UnitFactor>& units_of(ActuatorQuantity q) {
  static const std::vector<UnitFactor> voltage{{"V", 1.0, 0.0}, {"mV", 1e-3, 0.0}};
  static const std::vector<UnitFactor> current{{"A", 1.0, 0.0}, {"mA", 1e-3, 0.0}};
  static const std::vector<UnitFactor> power{{"W", 1.0, 0.0}, {"mW", 1e-3, 0.0}};
  static const std::vector<UnitFactor> duty{{"1", 1.0, 0.0}, {"%", 0.01, 0.0}};
  static const std::vector<UnitFactor> displacement{
      {"m", 1.0, 0.0}, {"mm", 1e-3, 0.0}, {"um", 1e-6, 0.0}, {"µm", 1e-6, 0.0}};
  static const std::vector<UnitFactor> angle{{"rad", 1.0, 0.0}, {"deg", std::numbers::pi / 180.0, 0.0}};
  static const std::vector<UnitFactor> temperature{
      {"degC", 1.0, 0.0}, {"°C", 1.0, 0.0}, {"C", 1.0, 0.0}, {"K", 1.0, -273.15}};
  switch (q) {
    case ActuatorQuantity::voltage: return voltage;
    case ActuatorQuantity::current: return current;
    case ActuatorQuantity::power: return power;
    case ActuatorQuantity::pwm_duty: return duty;
    case ActuatorQuantity::displacement: return displacement;
    case ActuatorQuantity::angle: return angle;
    case ActuatorQuantity::temperature: return temperature;
  }
  return voltage;
}

const std::vector<UnitFactor>& time_units() {
  static const std::vector<UnitFactor> t{{"s", 1.0, 0.0}, {"ms", 1e-3, 0.0}, {"min", 60.0, 0.0}};
  return t;
}

std::optional<UnitFactor> find_unit(const std::vector<UnitFactor>& table, std::string_view unit) {
  for (const auto& u : table)
    if (u.unit == unit) return u;
  return std::nullopt;
}

std::string unit_list(const std::vector<UnitFactor>& table) {
  std::string s;
  for (const auto& u : table) s += (s.empty() ? "\"" : ", \"") + std::string(u.unit) + "\"";
  return s;
}

bool valid_test_name(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.';
  });
}

enum class Role { input, output, temperature };

std::string_view role_name(Role r) {
  switch (r) {
    case Role::input: return "input";
    case Role::output: return "output";
    case Role::temperature: return "temperature";
  }
  return "?";
}

/// The keys of a signal table (TableReader::reject_unknown takes a list).
void reject_unknown_signal_keys(TableReader& r) {
  r.reject_unknown({"file", "quantity", "variable", "field", "column", "time_variable", "time_field",
                    "time_unit", "unit", "map", "interpolation", "supply_voltage_v"});
}

/// Reads one key of a signal from the test's table, else from the
/// top-level defaults of that role; problems name the table the key is in.
class LayeredReader {
 public:
  LayeredReader(TableReader& own, TableReader* defaults, const TomlValue* own_table,
                const TomlValue* default_table)
      : own_(own), defaults_(defaults), own_table_(own_table), default_table_(default_table) {}

  /// The reader holding `key`, or nullptr.
  TableReader* holder(const std::string& key) {
    if (own_.has(key)) return &own_;
    if (defaults_ && defaults_->has(key)) return defaults_;
    return nullptr;
  }
  const TomlValue* value(const std::string& key) const {
    for (const TomlValue* t : {own_table_, default_table_})
      if (t) {
        const auto it = t->as_table().find(key);
        if (it != t->as_table().end()) return &it->second;
      }
    return nullptr;
  }
  std::string path_of(const std::string& key) {
    TableReader* r = holder(key);
    return r ? r->path(key) : own_.path(key);
  }
  void missing(const std::string& key, std::string_view role) {
    own_.problem(key, "is required (in this table or the top-level [" + std::string(role) + "] table)");
  }
  std::optional<std::string> text(const std::string& key) {
    TableReader* r = holder(key);
    return r ? r->text(key, true) : std::nullopt;
  }
  std::optional<std::string> choice(const std::string& key, std::initializer_list<std::string_view> allowed) {
    TableReader* r = holder(key);
    return r ? r->choice(key, allowed, true) : std::nullopt;
  }
  std::optional<long> integer(const std::string& key, long low, long high) {
    TableReader* r = holder(key);
    return r ? r->integer(key, low, high, true) : std::nullopt;
  }
  std::optional<double> number(const std::string& key, std::string_view unit, double low, double high,
                               bool low_open) {
    TableReader* r = holder(key);
    return r ? r->number(key, unit, low, high, true, low_open) : std::nullopt;
  }
  TableReader& own() { return own_; }

 private:
  TableReader& own_;
  TableReader* defaults_;
  const TomlValue* own_table_;
  const TomlValue* default_table_;
};

std::optional<ActuatorQuantity> quantity_from(const std::string& s) {
  for (ActuatorQuantity q : {ActuatorQuantity::voltage, ActuatorQuantity::current, ActuatorQuantity::power,
                             ActuatorQuantity::pwm_duty, ActuatorQuantity::displacement,
                             ActuatorQuantity::angle, ActuatorQuantity::temperature})
    if (to_string(q) == s) return q;
  return std::nullopt;
}

SignalDescription read_signal_description(const TomlValue* own_table, const TomlValue* default_table,
                                          const std::string& prefix, const std::string& default_prefix,
                                          Role role, const std::optional<std::string>& test_file,
                                          const fs::path& data_directory, const std::string& source,
                                          std::vector<std::string>& problems) {
  static const TomlValue empty_table = TomlValue(toml::table{});
  TableReader own(own_table ? *own_table : empty_table, prefix, source, problems);
  std::optional<TableReader> defaults;
  if (default_table) defaults.emplace(*default_table, default_prefix, source, problems);
  reject_unknown_signal_keys(own);
  LayeredReader r(own, defaults ? &*defaults : nullptr, own_table, default_table);
  const std::string role_str(role_name(role));

  SignalDescription s;
  // The quantity: fixed by the role's list of choices.
  std::optional<std::string> q;
  switch (role) {
    case Role::input: q = r.choice("quantity", {"voltage", "current", "power", "pwm_duty"}); break;
    case Role::output: q = r.choice("quantity", {"displacement", "angle"}); break;
    case Role::temperature:
      q = r.holder("quantity") ? r.choice("quantity", {"temperature"}) : std::optional<std::string>("temperature");
      break;
  }
  if (!r.holder("quantity") && role != Role::temperature) r.missing("quantity", role_str);
  const std::optional<ActuatorQuantity> quantity = q ? quantity_from(*q) : std::nullopt;
  const bool known = quantity.has_value();  // else the problem is reported already
  if (known) s.quantity = *quantity;

  // The signal's own file, else the test's, else the top-level default's.
  std::optional<std::string> file;
  if (own.has("file")) file = own.text("file", true);
  else if (test_file) file = test_file;
  else if (r.holder("file")) file = r.text("file");
  if (file) {
    s.file = (fs::path(*file).is_absolute() ? fs::path(*file) : data_directory / *file).lexically_normal();
  } else if (!own.has("file") && !r.holder("file")) {
    own.problem("file", "is required (here, in the test's table, or the top-level [" + role_str + "] table)");
  }
  if (auto v = r.text("variable")) {
    s.variable = *v;
    if (s.variable.empty()) own.problem("variable", "must not be empty");
  } else if (!r.holder("variable")) {
    r.missing("variable", role_str);
  }
  auto check_path = [&](const std::string& key, const std::string& value) {
    if (auto bad = check_field_path(value)) {
      TableReader* h = r.holder(key);
      (h ? *h : own).problem(key, "must be a MATLAB field path like \"signals.values\" or "
                                  "\"signals(2).values\" (or \"\"): " + *bad + ", got \"" + value + "\"");
    }
  };
  if (r.holder("field")) {
    if (auto f = r.text("field")) {
      s.field = *f;
      check_path("field", s.field);
    }
  }
  if (r.holder("column"))
    if (auto c = r.integer("column", 1, 1000000)) s.column = static_cast<std::size_t>(*c);
  const bool own_time_variable = r.holder("time_variable") != nullptr;
  if (own_time_variable) {
    if (auto tv = r.text("time_variable")) {
      s.time_variable = *tv;
      if (s.time_variable.empty()) r.holder("time_variable")->problem("time_variable", "must not be empty");
    }
  } else {
    s.time_variable = s.variable;
  }
  s.time_field = own_time_variable ? "" : "time";
  if (r.holder("time_field"))
    if (auto tf = r.text("time_field")) {
      s.time_field = *tf;
      check_path("time_field", s.time_field);
    }
  if (r.holder("time_unit")) {
    if (auto tu = r.text("time_unit")) {
      if (find_unit(time_units(), *tu)) s.time_unit = *tu;
      else r.holder("time_unit")->problem("time_unit", "must be one of " + unit_list(time_units()) + ", got \"" + *tu + "\"");
    }
  }
  if (auto u = r.text("unit")) {
    if (known && !find_unit(units_of(s.quantity), *u))
      r.holder("unit")->problem("unit", "a " + to_string(s.quantity) + " unit must be one of " +
                                            unit_list(units_of(s.quantity)) + ", got \"" + *u + "\"");
    s.unit = *u;
  } else if (!r.holder("unit")) {
    r.missing("unit", role_str);
  }
  if (const TomlValue* map = r.value("map")) {
    const std::string map_prefix = r.path_of("map");
    if (!map->is_table()) {
      r.holder("map")->problem("map", "must be a table { a = ..., b = ..., raw_unit = \"...\" }, got " + describe(*map));
    } else {
      TableReader m(*map, map_prefix, source, problems);
      m.reject_unknown({"a", "b", "raw_unit"});
      const auto a = m.number("a", "unit per raw unit", -1e300, 1e300, true);
      if (a && *a == 0.0) m.problem("a", "must not be 0 (the values would not depend on the data)");
      if (a) s.map_a = *a;
      s.map_b = m.number("b", "unit", -1e300, 1e300, false).value_or(0.0);
      s.raw_unit = m.text("raw_unit", false).value_or("");
    }
  }
  if (r.holder("interpolation"))
    if (auto i = r.choice("interpolation", {"linear", "previous"}))
      s.interpolation = *i == "previous" ? Interpolation::previous : Interpolation::linear;
  if (r.holder("supply_voltage_v")) {
    if (known && s.quantity != ActuatorQuantity::pwm_duty)
      r.holder("supply_voltage_v")->problem("supply_voltage_v", "is for quantity = \"pwm_duty\" only, this is " + to_string(s.quantity));
    else
      s.supply_voltage_v = r.number("supply_voltage_v", "V", 0.0, 1e6, true);
  } else if (known && s.quantity == ActuatorQuantity::pwm_duty) {
    r.missing("supply_voltage_v", role_str);
  }
  return s;
}

/// A test's start: its own `start` table over the top-level [start].
StartDescription read_start(const TomlValue* own_table, const TomlValue* default_table, const std::string& prefix,
                            const std::string& source, std::vector<std::string>& problems) {
  static const TomlValue empty_table = TomlValue(toml::table{});
  TableReader own(own_table ? *own_table : empty_table, prefix, source, problems);
  std::optional<TableReader> defaults;
  if (default_table) defaults.emplace(*default_table, "start", source, problems);
  own.reject_unknown({"phase", "xi", "temperature_c"});
  if (defaults) defaults->reject_unknown({"phase", "xi", "temperature_c"});
  LayeredReader r(own, defaults ? &*defaults : nullptr, own_table, default_table);
  StartDescription s;
  if (r.holder("phase")) {
    s.source = r.path_of("phase");
    if (const auto p = r.choice("phase", {"from_cold", "from_hot", "given"})) {
      s.phase = *p == "from_hot" ? StartPhase::from_hot : *p == "given" ? StartPhase::given : StartPhase::from_cold;
      s.phase_given = true;
    }
  }
  if (r.holder("xi")) {
    if (const auto xi = r.number("xi", "1", 0.0, 1.0, false)) s.xi = *xi;
    if (s.phase != StartPhase::given)
      r.holder("xi")->problem("xi", "is for phase = \"given\" only (from_cold and from_hot follow from the "
                                   "start temperature and stress)");
  } else if (s.phase_given && s.phase == StartPhase::given) {
    own.problem("xi", "is required with phase = \"given\" (the martensite fraction at the start, 0 ... 1)");
  }
  if (r.holder("temperature_c")) s.temperature_c = r.number("temperature_c", "degC", -273.15, 1300.0, false);
  return s;
}

std::string format_value(double x) { return format_float(x); }

/// InputError unless `t` is finite and strictly increasing.
void check_time(const std::vector<double>& t, const SignalDescription& s) {
  const std::string where = mat_path(s.time_variable, s.time_field);
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (!std::isfinite(t[i]))
      throw InputError(input_problem(s.file.string(), where,
                                     "sample " + std::to_string(i + 1) + ": time is not finite, got " + format_value(t[i])));
    if (i > 0 && !(t[i] > t[i - 1]))
      throw InputError(input_problem(
          s.file.string(), where,
          "sample " + std::to_string(i + 1) + ": time must increase strictly, got " + format_value(t[i]) +
              " after " + format_value(t[i - 1]) + " at sample " + std::to_string(i)));
  }
}

}  // namespace

std::string to_string(ActuatorQuantity q) {
  switch (q) {
    case ActuatorQuantity::voltage: return "voltage";
    case ActuatorQuantity::current: return "current";
    case ActuatorQuantity::power: return "power";
    case ActuatorQuantity::pwm_duty: return "pwm_duty";
    case ActuatorQuantity::displacement: return "displacement";
    case ActuatorQuantity::angle: return "angle";
    case ActuatorQuantity::temperature: return "temperature";
  }
  return "?";
}

std::string to_string(StartPhase p) {
  switch (p) {
    case StartPhase::from_cold: return "from_cold";
    case StartPhase::from_hot: return "from_hot";
    case StartPhase::given: return "given";
  }
  return "?";
}

std::string si_unit(ActuatorQuantity q) {
  switch (q) {
    case ActuatorQuantity::voltage: return "V";
    case ActuatorQuantity::current: return "A";
    case ActuatorQuantity::power: return "W";
    case ActuatorQuantity::pwm_duty: return "1";
    case ActuatorQuantity::displacement: return "m";
    case ActuatorQuantity::angle: return "rad";
    case ActuatorQuantity::temperature: return "degC";
  }
  return "?";
}

ActuatorDatasetOptions actuator_dataset_options_from_environment() {
  ActuatorDatasetOptions o;
  if (const char* env = std::getenv("SMASIM_SHARED_DATA"); env && *env) o.shared_data_root = fs::path(env);
  return o;
}

ActuatorDatasetDescription parse_actuator_dataset_description(const std::string& text,
                                                              const std::string& source_name,
                                                              const fs::path& base_directory,
                                                              const ActuatorDatasetOptions& options) {
  const TomlValue root = parse_toml(text, source_name);
  std::vector<std::string> problems;
  TableReader top(root, "", source_name, problems);
  top.reject_unknown({"kind", "name", "description", "data_directory", "shared_data_subfolder",
                      "time_base", "input", "output", "temperature", "start", "tests"});
  ActuatorDatasetDescription d;
  d.source = source_name;
  d.text = text;
  if (auto kind = top.text("kind", true); kind && *kind != "actuator")
    top.problem("kind", "must be \"actuator\" for an actuator dataset (isobaric and time_series "
                        "descriptions are read by io/measured_data.h), got \"" + *kind + "\"");
  d.name = top.text("name", false).value_or("");
  d.description = top.text("description", false).value_or("");
  const auto own_dir = top.text("data_directory", false);
  const auto subfolder = top.text("shared_data_subfolder", false);
  if (subfolder && (subfolder->empty() || fs::path(*subfolder).is_absolute()))
    top.problem("shared_data_subfolder", "must be a relative folder name, got \"" + *subfolder + "\"");
  std::string how;  // how the data directory was chosen, for the message when it is missing
  if (options.data_directory) {
    d.data_directory = *options.data_directory;
    how = "given by the caller (--data-dir)";
  } else if (options.shared_data_root && subfolder) {
    d.data_directory = *options.shared_data_root / *subfolder;
    how = "shared-data root (SMASIM_SHARED_DATA) + shared_data_subfolder";
  } else {
    const fs::path rel = own_dir.value_or(".");
    d.data_directory = rel.is_absolute() ? rel : base_directory / rel;
    how = "data_directory, relative to the description's folder";
  }
  d.data_directory = d.data_directory.lexically_normal();
  if (std::error_code ec; !fs::is_directory(d.data_directory, ec))
    top.problem("data_directory",
                "the data directory " + d.data_directory.string() + " (" + how + ") does not exist" +
                    (subfolder ? "; set SMASIM_SHARED_DATA to the folder holding " + *subfolder +
                                     "/ or give the directory explicitly"
                               : ""));
  if (auto tb = top.choice("time_base", {"output", "input"}, false))
    d.time_base = *tb == "input" ? TimeBase::input : TimeBase::output;

  const auto& table = root.as_table();
  auto default_of = [&](const char* key) -> const TomlValue* {
    const auto it = table.find(key);
    if (it == table.end()) return nullptr;
    if (!it->second.is_table()) {
      top.problem(key, "must be a table of signal defaults, got " + describe(it->second));
      return nullptr;
    }
    TableReader defaults(it->second, key, source_name, problems);
    reject_unknown_signal_keys(defaults);
    return &it->second;
  };
  const TomlValue* default_input = default_of("input");
  const TomlValue* default_output = default_of("output");
  const TomlValue* default_temperature = default_of("temperature");
  const TomlValue* default_start = nullptr;
  if (const auto it = table.find("start"); it != table.end()) {
    if (it->second.is_table()) default_start = &it->second;
    else top.problem("start", "must be a table { phase, xi, temperature_c }, got " + describe(it->second));
  }

  const auto tests = table.find("tests");
  if (tests == table.end() || !tests->second.is_array() || tests->second.as_array().empty()) {
    top.problem("tests", "is required: an array of tables [[tests]] with name, input and output");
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
      r.reject_unknown({"name", "description", "file", "input", "output", "temperature", "start"});
      ActuatorTestDescription t;
      t.name = r.text("name", true).value_or("");
      if (r.has("name") && !valid_test_name(t.name))
        r.problem("name", "must be letters, digits, '_', '-' or '.', got \"" + t.name + "\"");
      for (const auto& other : d.tests)
        if (!t.name.empty() && other.name == t.name) r.problem("name", "\"" + t.name + "\" is used twice");
      t.description = r.text("description", false).value_or("");
      const auto test_file = r.text("file", false);
      auto own_table = [&](const char* key) -> const TomlValue* {
        const auto it = entry.as_table().find(key);
        if (it == entry.as_table().end()) return nullptr;
        if (!it->second.is_table()) {
          r.problem(key, "must be a table of signal keys, got " + describe(it->second));
          return nullptr;
        }
        return &it->second;
      };
      const TomlValue* in = own_table("input");
      const TomlValue* out = own_table("output");
      const TomlValue* temp = own_table("temperature");
      if (!in && !default_input) r.problem("input", "is required (here or as a top-level [input] table)");
      if (!out && !default_output) r.problem("output", "is required (here or as a top-level [output] table)");
      t.input = read_signal_description(in, default_input, prefix + ".input", "input", Role::input,
                                        test_file, d.data_directory, source_name, problems);
      t.output = read_signal_description(out, default_output, prefix + ".output", "output", Role::output,
                                         test_file, d.data_directory, source_name, problems);
      if (temp || default_temperature)
        t.temperature = read_signal_description(temp, default_temperature, prefix + ".temperature",
                                                "temperature", Role::temperature, test_file,
                                                d.data_directory, source_name, problems);
      const TomlValue* own_start = nullptr;
      if (const auto it = entry.as_table().find("start"); it != entry.as_table().end()) {
        if (it->second.is_table()) own_start = &it->second;
        else r.problem("start", "must be a table { phase, xi, temperature_c }, got " + describe(it->second));
      }
      t.start = read_start(own_start, default_start, prefix + ".start", source_name, problems);
      d.tests.push_back(std::move(t));
    }
  }
  if (!problems.empty()) {
    // A bad default is met once per test; report it once.
    std::vector<std::string> unique;
    std::set<std::string> seen;
    for (auto& p : problems)
      if (seen.insert(p).second) unique.push_back(std::move(p));
    throw InputError(join(unique));
  }
  return d;
}

ActuatorDatasetDescription load_actuator_dataset_description(const fs::path& path,
                                                             const ActuatorDatasetOptions& options) {
  return parse_actuator_dataset_description(read_input_file(path), path.string(), path.parent_path(), options);
}

RecordedSignal read_signal(const SignalDescription& s) {
  const MatFile file(s.file);
  MatSignal raw = file.signal(s.time_variable, s.time_field, s.variable, s.field, s.column);
  const std::string source = s.file.string();
  const std::string where = mat_path(s.variable, s.field);
  const UnitFactor tu = find_unit(time_units(), s.time_unit).value_or(UnitFactor{"s", 1.0, 0.0});
  const auto vu = find_unit(units_of(s.quantity), s.unit);
  if (!vu)  // the description reader checked it; a hand-made description may not have
    throw InputError(input_problem(source, where, "unit \"" + s.unit + "\" is not a " + to_string(s.quantity) +
                                                      " unit (" + unit_list(units_of(s.quantity)) + ")"));
  RecordedSignal out;
  out.time_s.reserve(raw.time.size());
  for (double t : raw.time) out.time_s.push_back(tu.scale * t + tu.offset);
  check_time(out.time_s, s);
  out.values.reserve(raw.values.size());
  for (std::size_t i = 0; i < raw.values.size(); ++i) {
    const double v = vu->scale * (s.map_a * raw.values[i] + s.map_b) + vu->offset;
    if (!std::isfinite(v))
      throw InputError(input_problem(source, where,
                                     "sample " + std::to_string(i + 1) + " (t = " + format_value(raw.time[i]) +
                                         "): value is not finite" +
                                         (std::isfinite(raw.values[i]) ? " after conversion" : "") +
                                         ", got " + format_value(raw.values[i])));
    if (s.quantity == ActuatorQuantity::pwm_duty && (v < 0.0 || v > 1.0))
      throw InputError(input_problem(source, where,
                                     "sample " + std::to_string(i + 1) + " (t = " + format_value(raw.time[i]) +
                                         "): a duty cycle must be in [0, 1] (or [0, 100] %), got " +
                                         format_value(raw.values[i]) + " " + s.unit));
    if (s.quantity == ActuatorQuantity::power && v < 0.0)
      throw InputError(input_problem(source, where,
                                     "sample " + std::to_string(i + 1) + " (t = " + format_value(raw.time[i]) +
                                         "): a wire's Joule power is >= 0, got " + format_value(raw.values[i]) +
                                         " " + s.unit + (s.map_a != 1.0 || s.map_b != 0.0 ? " (before the map)" : "")));
    out.values.push_back(v);
  }
  return out;
}

std::vector<double> resample(const std::vector<double>& time, const std::vector<double>& values,
                             const std::vector<double>& at, Interpolation interpolation) {
  std::vector<double> out;
  out.reserve(at.size());
  std::size_t k = 0;  // time[k] <= t < time[k+1]; `at` is increasing, so k only moves forward
  for (double t : at) {
    if (k > 0 && t < time[k]) k = 0;  // `at` not increasing: start over
    while (k + 1 < time.size() && time[k + 1] <= t) ++k;
    if (interpolation == Interpolation::previous || k + 1 == time.size() || t == time[k]) {
      out.push_back(values[k]);
    } else {
      const double w = (t - time[k]) / (time[k + 1] - time[k]);
      out.push_back(values[k] + w * (values[k + 1] - values[k]));
    }
  }
  return out;
}

ActuatorTest read_actuator_test(const ActuatorTestDescription& test, TimeBase time_base) {
  ActuatorTest t;
  t.name = test.name;
  t.description = test.description;
  t.source = test;
  t.input = read_signal(test.input);
  t.output = read_signal(test.output);
  if (test.temperature) t.temperature = read_signal(*test.temperature);
  t.time_s = time_base == TimeBase::input ? t.input.time_s : t.output.time_s;

  auto on_base = [&](const RecordedSignal& s, const SignalDescription& d) {
    const double t0 = t.time_s.front(), t1 = t.time_s.back();
    if (t0 < s.time_s.front() || t1 > s.time_s.back())
      throw InputError(input_problem(
          d.file.string(), mat_path(d.time_variable, d.time_field),
          "test \"" + test.name + "\": the time base (the " +
              std::string(time_base == TimeBase::input ? "input" : "output") + "'s time, " +
              format_value(t0) + " … " + format_value(t1) + " s) must lie within this signal's time " +
              format_value(s.time_s.front()) + " … " + format_value(s.time_s.back()) +
              " s (no extrapolation)"));
    return resample(s.time_s, s.values, t.time_s, d.interpolation);
  };
  t.input_on_time_base = on_base(t.input, test.input);
  t.output_on_time_base = on_base(t.output, test.output);
  if (t.temperature) t.temperature_on_time_base = on_base(*t.temperature, *test.temperature);
  return t;
}

ActuatorDataset load_actuator_dataset(const fs::path& path, const ActuatorDatasetOptions& options) {
  ActuatorDataset d;
  d.description = load_actuator_dataset_description(path, options);
  for (const auto& test : d.description.tests) d.tests.push_back(read_actuator_test(test, d.description.time_base));
  return d;
}

}  // namespace smasim::io
