#include "simulation/sweep_design.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <set>
#include <sstream>

#include "io/input_record.h"
#include "io/output_file.h"
#include "simulation/parameter_file.h"
#include "io/toml_table_reader.h"
#include "simulation/embedded_data.h"
#include "simulation/gains_file.h"
#include "simulation/scenario_run.h"
#include "simulation/simulation.h"
#include "simulation/sweep_sampling.h"

namespace smasim::simulation {

namespace {

using io::TableReader;
using io::TomlValue;

/// The names a case gives a varied parameter or gain file; they resolve
/// against the base scenario's folder and are served from the case's text.
constexpr const char* kCaseParameters = "sweep_case.parameters.toml";
constexpr const char* kCaseGains = "sweep_case.gains.toml";

/// At most this many invalid cases are listed (then "and N more").
constexpr std::size_t kMaxCaseProblems = 10;

// ---------------------------------------------------------------- keys ---

std::vector<std::string> split_key(const std::string& key) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = key.find('.', start);
    parts.push_back(key.substr(start, dot == std::string::npos ? std::string::npos : dot - start));
    if (dot == std::string::npos) return parts;
    start = dot + 1;
  }
}

const TomlValue* find_key(const TomlValue& root, const std::vector<std::string>& path) {
  const TomlValue* t = &root;
  for (const std::string& p : path) {
    if (!t->is_table()) return nullptr;
    const auto it = t->as_table().find(p);
    if (it == t->as_table().end()) return nullptr;
    t = &it->second;
  }
  return t;
}

/// Sets `path` in `root`, creating missing tables; false if a component on
/// the way is a value that is not a table.
bool set_key(TomlValue& root, const std::vector<std::string>& path, const TomlValue& value) {
  TomlValue* t = &root;
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    auto& table = t->as_table();
    auto it = table.find(path[i]);
    if (it == table.end()) it = table.emplace(path[i], TomlValue(TomlValue::table_type{})).first;
    if (!it->second.is_table()) return false;
    t = &it->second;
  }
  t->as_table()[path.back()] = value;
  return true;
}

std::optional<double> as_number(const TomlValue& v) {
  if (v.is_floating()) return v.as_floating();
  if (v.is_integer()) return static_cast<double>(v.as_integer());
  return std::nullopt;
}

std::string list_keys(const TomlValue& table) {
  std::string list;
  for (const auto& [k, v] : table.as_table())
    if (!v.is_table()) list += (list.empty() ? "" : ", ") + k;
  return list;
}

// ------------------------------------------------------------- reading ---

/// The space and in-file path of a dotted key, checked: parameter and gain
/// files are complete tables of their keys, so a key not there is one no
/// reader knows. `problem` reports against the key's place in the file.
bool resolve_key(const std::string& key, const SweepDefinition& d, SweepKeySpace& space,
                 std::vector<std::string>& path, const std::function<void(const std::string&)>& problem) {
  std::vector<std::string> parts = split_key(key);
  const bool empty_part = std::any_of(parts.begin(), parts.end(), [](const std::string& p) { return p.empty(); });
  if (parts.size() < 2 || empty_part || (parts[0] != "scenario" && parts[0] != "parameters" && parts[0] != "gains")) {
    problem("must be scenario.<key>, parameters.<table>.<key> or gains.<table>.<key> (dotted, no empty part), got \"" +
            key + "\"");
    return false;
  }
  space = parts[0] == "scenario" ? SweepKeySpace::scenario
          : parts[0] == "parameters" ? SweepKeySpace::parameters
                                     : SweepKeySpace::gains;
  path.assign(parts.begin() + 1, parts.end());
  const auto require_in = [&](const TomlValue& root, const char* what, const std::string& file) {
    const TomlValue* table = path.size() == 2 ? find_key(root, {path[0]}) : nullptr;
    if (!table || !table->is_table()) {
      std::string tables;
      for (const auto& [k, v] : root.as_table())
        if (v.is_table()) tables += (tables.empty() ? "" : ", ") + k;
      problem(std::string("must name a ") + what + " as " + parts[0] + ".<table>.<key> with <table> one of " + tables +
              " (" + file + "), got \"" + key + "\"");
      return false;
    }
    if (!find_key(root, path)) {
      problem(std::string("names no ") + what + ": [" + path[0] + "] has " + list_keys(*table) + " (" + file +
              "), got \"" + key + "\"");
      return false;
    }
    return true;
  };
  if (space == SweepKeySpace::parameters)
    return require_in(d.parameters_root, "plant parameter", "simulation/parameter_file.h, data/params/default.toml");
  if (space == SweepKeySpace::gains) {
    if (!d.base.controller) {
      problem("gain keys need a closed-loop base scenario (a [controller] table); " + d.scenario_path.string() +
              " has none, got \"" + key + "\"");
      return false;
    }
    return require_in(d.gains_root, "gain", "data/gains/default.toml");
  }
  return true;
}

/// The leaves of [set] as dotted keys.
void flatten(const TomlValue& t, const std::string& prefix, std::vector<std::pair<std::string, TomlValue>>& out) {
  for (const auto& [k, v] : t.as_table()) {
    const std::string key = prefix.empty() ? k : prefix + "." + k;
    if (v.is_table())
      flatten(v, key, out);
    else
      out.emplace_back(key, v);
  }
}

/// Reads `[[vary]]` entry `i` into an axis; problems go to `problems`.
std::optional<SweepAxis> read_axis(const TomlValue& entry, std::size_t i, SweepDesignKind design,
                                   const SweepDefinition& d, const std::string& source,
                                   std::vector<std::string>& problems) {
  const std::string where = "vary[" + std::to_string(i) + "]";
  if (!entry.is_table()) {
    problems.push_back(io::input_problem(source, where, "must be a table, got " + io::describe(entry)));
    return std::nullopt;
  }
  TableReader r(entry, where, source, problems);
  if (design == SweepDesignKind::monte_carlo)
    r.reject_unknown({"key", "distribution", "low", "high", "mean", "std", "relative", "relative_std"});
  else
    r.reject_unknown({"key", "values"});
  const auto key = r.text("key", true);
  if (!key) return std::nullopt;
  SweepAxis a;
  a.key = *key;
  if (!resolve_key(*key, d, a.space, a.path, [&](const std::string& m) { r.problem("key", m); }))
    return std::nullopt;
  const TomlValue& root = a.space == SweepKeySpace::scenario     ? d.scenario_root
                          : a.space == SweepKeySpace::parameters ? d.parameters_root
                                                                 : d.gains_root;
  if (const TomlValue* v = find_key(root, a.path)) a.base = *v;

  if (design != SweepDesignKind::monte_carlo) {
    if (!r.has("values")) {
      r.problem("values", "is required: the list of values of " + *key);
      return std::nullopt;
    }
    const TomlValue& values = entry.as_table().at("values");
    if (!values.is_array() || values.as_array().empty() || values.as_array().size() > kMaxSweepCases) {
      r.problem("values", "must be a non-empty array of at most " + std::to_string(kMaxSweepCases) +
                              " values, got " + io::describe(values));
      return std::nullopt;
    }
    a.values.assign(values.as_array().begin(), values.as_array().end());
    return a;
  }

  const auto distribution = r.choice("distribution", {"uniform", "normal", "log_uniform", "seed"}, true);
  if (!distribution) return std::nullopt;
  const double inf = std::numeric_limits<double>::infinity();
  const double big = std::numeric_limits<double>::max();
  const std::optional<double> base_number = a.base ? as_number(*a.base) : std::nullopt;
  const auto need_base = [&](const char* relative_key) {
    if (base_number) return true;
    r.problem(relative_key, "is relative to the base value of " + *key + ", which the base files do not give as "
                            "a number: give the absolute range instead");
    return false;
  };
  const auto only = [&](std::initializer_list<const char*> allowed) {
    for (const char* k : {"low", "high", "mean", "std", "relative", "relative_std"})
      if (r.has(k) && std::find_if(allowed.begin(), allowed.end(), [&](const char* x) {
                        return std::string_view(x) == k;
                      }) == allowed.end())
        r.problem(k, "is not used by distribution \"" + *distribution + "\"");
  };
  if (*distribution == "seed") {
    a.distribution = SweepDistribution::seed;
    only({});
    return a;
  }
  if (*distribution == "uniform" || *distribution == "log_uniform") {
    a.distribution = *distribution == "uniform" ? SweepDistribution::uniform : SweepDistribution::log_uniform;
    const bool log = a.distribution == SweepDistribution::log_uniform;
    if (!log && r.has("relative")) {
      only({"relative"});
      const auto rel = r.number("relative", "1 (fraction of the base value)", 0.0, 1e3, true, true);
      if (!rel || !need_base("relative")) return std::nullopt;
      a.low = std::min(*base_number * (1.0 - *rel), *base_number * (1.0 + *rel));
      a.high = std::max(*base_number * (1.0 - *rel), *base_number * (1.0 + *rel));
      if (!(a.low < a.high)) {
        r.problem("relative", "gives an empty range around the base value 0 of " + *key + ": give low and high");
        return std::nullopt;
      }
      return a;
    }
    only({"low", "high"});
    const auto low = r.number("low", "", log ? 0.0 : -big, big, true, log);
    const auto high = r.number("high", "", log ? 0.0 : -big, big, true, log);
    if (!low || !high) return std::nullopt;
    if (!(*high > *low)) {
      r.problem("high", "must be greater than low (" + io::format_float(*low) + "), got " + io::format_float(*high));
      return std::nullopt;
    }
    a.low = *low;
    a.high = *high;
    return a;
  }
  a.distribution = SweepDistribution::normal;
  only({"mean", "std", "relative_std", "low", "high"});
  a.low = -inf;
  a.high = inf;
  if (r.has("relative_std")) {
    if (r.has("mean") || r.has("std")) r.problem("relative_std", "give either mean and std, or relative_std");
    const auto rel = r.number("relative_std", "1 (fraction of the base value)", 0.0, 1e3, true, true);
    if (!rel || !need_base("relative_std")) return std::nullopt;
    a.mean = *base_number;
    a.std_dev = std::abs(*base_number) * *rel;
    if (!(a.std_dev > 0.0)) {
      r.problem("relative_std", "gives std 0 around the base value 0 of " + *key + ": give mean and std");
      return std::nullopt;
    }
  } else {
    const auto mean = r.number("mean", "", -big, big, true);
    const auto std_dev = r.number("std", "", 0.0, big, true, true);
    if (!mean || !std_dev) return std::nullopt;
    a.mean = *mean;
    a.std_dev = *std_dev;
  }
  if (auto v = r.number("low", "(truncation)", -big, big, false)) a.low = *v;
  if (auto v = r.number("high", "(truncation)", -big, big, false)) a.high = *v;
  if (!(a.high > a.low)) {
    r.problem("high", "must be greater than low (" + io::format_float(a.low) + "), got " + io::format_float(a.high));
    return std::nullopt;
  }
  return a;
}

/// The case's value of every axis.
std::vector<std::optional<TomlValue>> inputs_of_case(const SweepDefinition& d, std::size_t index) {
  std::vector<std::optional<TomlValue>> in(d.axes.size());
  switch (d.design) {
    case SweepDesignKind::grid: {
      std::size_t rest = index;
      for (std::size_t a = d.axes.size(); a-- > 0;) {
        const std::size_t n = d.axes[a].values.size();
        in[a] = d.axes[a].values[rest % n];
        rest /= n;
      }
      break;
    }
    case SweepDesignKind::one_at_a_time: {
      if (index == 0) break;
      std::size_t offset = index - 1;
      for (std::size_t a = 0; a < d.axes.size(); ++a) {
        if (offset < d.axes[a].values.size()) {
          in[a] = d.axes[a].values[offset];
          break;
        }
        offset -= d.axes[a].values.size();
      }
      break;
    }
    case SweepDesignKind::monte_carlo:
      for (std::size_t a = 0; a < d.axes.size(); ++a) {
        const SweepAxis& axis = d.axes[a];
        if (axis.distribution == SweepDistribution::seed) {
          // A sensor seed in [1, 2^32 − 1] (the scenario's range).
          in[a] = TomlValue(static_cast<std::int64_t>(1 + sweep_draw_bits(d.seed, index, a, 0) % 4294967295ULL));
        } else if (const auto x = sweep_draw(axis, d.seed, index, a)) {
          in[a] = TomlValue(*x);
        } else {
          throw io::InputError(io::input_problem(
              d.source, "vary[" + std::to_string(a) + "]",
              "case " + std::to_string(index) + ": " + std::to_string(kMaxNormalDraws) + " draws of the normal "
              "distribution fell outside [low, high]: widen the truncation"));
        }
      }
      break;
  }
  return in;
}

std::string describe_inputs(const SweepDefinition& d, const SweepCase& c) {
  std::string text;
  for (std::size_t a = 0; a < d.axes.size(); ++a)
    if (c.inputs[a]) text += (text.empty() ? "" : ", ") + d.axes[a].key + " = " + toml_text(*c.inputs[a]);
  return text.empty() ? "the base scenario" : text;
}

using FileFallback = std::function<std::string(const std::string&)>;

Scenario parse_case(const SweepDefinition& d, const SweepCase& c, const FileFallback& fallback) {
  const std::filesystem::path dir = d.scenario_path.parent_path();
  const std::string case_parameters = (dir / kCaseParameters).string();
  const std::string case_gains = (dir / kCaseGains).string();
  const auto reader = [&](const std::string& source) -> std::string {
    if (!c.parameters_text.empty() && source == case_parameters) return c.parameters_text;
    if (!c.gains_text.empty() && source == case_gains) return c.gains_text;
    if (const auto it = d.files.find(source); it != d.files.end()) return it->second;
    if (fallback) return fallback(source);
    throw io::InputError(io::input_problem(source, "", "is not one of the files the sweep read when it was loaded"));
  };
  return parse_scenario(c.scenario_text, d.scenario_path.string(), dir, reader);
}

std::string digest_of(const SweepDefinition& d) {
  // Length-prefixed, so that no two different definitions concatenate alike.
  std::string all = "smasim sweep definition 1\n";
  const auto add = [&all](const std::string& s) { all += std::to_string(s.size()) + ":" + s + "\n"; };
  add(version_string());
  add(d.text);
  add(d.scenario_path.string());
  add(d.scenario_text);
  for (const auto& [path, text] : d.files) {
    add(path);
    add(text);
  }
  return io::sha256_hex(all);
}

}  // namespace

std::string toml_text(const TomlValue& v) {
  if (v.is_string()) {
    // toml11 writes strings with their quotes; a column holds the string.
    return v.as_string().str;
  }
  // Wide enough that toml11 writes an array on one line.
  std::string text = toml::format(v, std::size_t{1} << 20);
  std::replace(text.begin(), text.end(), '\n', ' ');
  while (!text.empty() && text.back() == ' ') text.pop_back();
  return text;
}

std::string_view to_string(SweepDesignKind kind) {
  switch (kind) {
    case SweepDesignKind::grid: return "grid";
    case SweepDesignKind::one_at_a_time: return "one_at_a_time";
    case SweepDesignKind::monte_carlo: return "monte_carlo";
  }
  return "?";
}

std::vector<std::optional<TomlValue>> sweep_case_inputs(const SweepDefinition& d, std::size_t index) {
  return inputs_of_case(d, index);
}

SweepCase sweep_case(const SweepDefinition& d, std::size_t index) {
  SweepCase c;
  c.index = index;
  c.inputs = inputs_of_case(d, index);
  TomlValue scenario = d.scenario_root, parameters = d.parameters_root, gains = d.gains_root;
  bool parameters_varied = false, gains_varied = false;
  for (const SweepSetting& x : d.settings) {
    TomlValue& target = x.space == SweepKeySpace::scenario     ? scenario
                        : x.space == SweepKeySpace::parameters ? parameters
                                                               : gains;
    if (!set_key(target, x.path, x.value))
      throw io::InputError(io::input_problem(d.source, "set." + x.key.substr(x.key.find('.') + 1),
                                             "\"" + x.key + "\" goes through a value that is not a table in " +
                                                 d.scenario_path.string()));
    parameters_varied |= x.space == SweepKeySpace::parameters;
    gains_varied |= x.space == SweepKeySpace::gains;
  }
  for (std::size_t a = 0; a < d.axes.size(); ++a) {
    if (!c.inputs[a]) continue;
    const SweepAxis& axis = d.axes[a];
    TomlValue& target = axis.space == SweepKeySpace::scenario     ? scenario
                        : axis.space == SweepKeySpace::parameters ? parameters
                                                                  : gains;
    if (!set_key(target, axis.path, *c.inputs[a]))
      throw io::InputError(io::input_problem(d.source, "vary[" + std::to_string(a) + "].key",
                                             "\"" + axis.key + "\" goes through a value that is not a table in " +
                                                 d.scenario_path.string()));
    parameters_varied |= axis.space == SweepKeySpace::parameters;
    gains_varied |= axis.space == SweepKeySpace::gains;
  }
  if (parameters_varied) {
    set_key(scenario, {"parameters"}, TomlValue(kCaseParameters));
    c.parameters_text = toml::format(parameters);
  }
  if (gains_varied) {
    set_key(scenario, {"controller", "gains"}, TomlValue(kCaseGains));
    c.gains_text = toml::format(gains);
  }
  c.scenario_text = toml::format(scenario);
  return c;
}

Scenario case_scenario(const SweepDefinition& d, const SweepCase& c) { return parse_case(d, c, {}); }

std::filesystem::path export_case(const SweepDefinition& d, std::size_t index, const std::filesystem::path& directory) {
  const SweepCase c = sweep_case(d, index);
  std::filesystem::create_directories(directory);
  TomlValue root = io::parse_toml(c.scenario_text, "case");
  const std::string stem = "case_" + std::to_string(index);
  const std::filesystem::path scenario_dir = std::filesystem::absolute(d.scenario_path).parent_path();
  const auto place = [&](std::vector<std::string> key, const std::string& varied_text, const std::string& suffix) {
    const TomlValue* v = find_key(root, key);
    if (!v || !v->is_string() || v->as_string().str == "default") return;
    std::string target;
    if (!varied_text.empty()) {
      target = stem + suffix;
      io::write_text_file(directory / target, varied_text);
    } else {
      std::filesystem::path p = v->as_string().str;
      target = (p.is_relative() ? scenario_dir / p : p).lexically_normal().string();
    }
    set_key(root, key, TomlValue(target));
  };
  place({"parameters"}, c.parameters_text, ".parameters.toml");
  place({"controller", "gains"}, c.gains_text, ".gains.toml");
  const std::filesystem::path out = directory / (stem + ".toml");
  io::write_text_file(out, toml::format(root));
  return out;
}

SweepDefinition load_sweep(const std::filesystem::path& path) {
  SweepDefinition d;
  d.source = path.string();
  d.text = io::read_input_file(path);
  const TomlValue root = io::parse_toml(d.text, d.source);
  std::vector<std::string> problems;
  TableReader top(root, "", d.source, problems);
  top.reject_unknown({"description", "scenario", "set", "design", "vary", "output"});
  d.description = top.text("description", false).value_or("");

  // Files the base scenario (and the cases' scenario keys) name, read once.
  const FileFallback read_and_keep = [&d](const std::string& source) -> std::string {
    std::string text = source == kEmbeddedDefaultGains ? embedded_text("gains/default") : io::read_input_file(source);
    d.files[source] = text;
    return text;
  };
  const auto scenario = top.text("scenario", true);
  if (!scenario) throw io::InputError(io::join(problems));
  d.scenario_path = *scenario;
  if (d.scenario_path.is_relative()) d.scenario_path = path.parent_path() / d.scenario_path;
  try {
    d.scenario_text = io::read_input_file(d.scenario_path);
    d.base = parse_scenario(d.scenario_text, d.scenario_path.string(), d.scenario_path.parent_path(), read_and_keep);
    check_runnable(d.base);
  } catch (const io::InputError& e) {
    problems.push_back(io::input_problem(d.source, "scenario",
                                         std::string("names a scenario that cannot be used:\n") + e.what()));
    throw io::InputError(io::join(problems));
  }
  d.scenario_root = io::parse_toml(d.scenario_text, d.scenario_path.string());
  d.parameters_source = d.base.parameters_source;
  d.parameters_root = io::parse_toml(simulation::to_toml(d.base.parameters), "resolved parameters");
  d.gains_root = TomlValue(TomlValue::table_type{});
  if (d.base.controller) {
    d.gains_source = d.base.controller->gains_source;
    d.gains_root = io::parse_toml(d.base.controller->gains_text, d.gains_source);
  }

  if (top.has("set")) {
    const TomlValue& set = root.as_table().at("set");
    if (!set.is_table()) {
      top.problem("set", "must be a table of dotted keys and the value each case gets, got " + io::describe(set));
    } else {
      std::vector<std::pair<std::string, TomlValue>> leaves;
      flatten(set, "", leaves);
      for (auto& [key, value] : leaves) {
        SweepSetting x{key, SweepKeySpace::scenario, {}, value};
        if (resolve_key(key, d, x.space, x.path, [&](const std::string& m) { top.problem("set." + key, m); }))
          d.settings.push_back(std::move(x));
      }
    }
  }

  bool design_ok = false;
  if (top.has("design") && root.as_table().at("design").is_table()) {
    TableReader r(root.as_table().at("design"), "design", d.source, problems);
    r.reject_unknown({"kind", "samples", "seed"});
    if (auto kind = r.choice("kind", {"grid", "one_at_a_time", "monte_carlo"}, true)) {
      design_ok = true;
      d.design = *kind == "grid" ? SweepDesignKind::grid
                 : *kind == "one_at_a_time" ? SweepDesignKind::one_at_a_time
                                            : SweepDesignKind::monte_carlo;
      if (d.design == SweepDesignKind::monte_carlo) {
        const auto samples = r.integer("samples", 1, static_cast<long>(kMaxSweepCases), true);
        const auto seed = r.integer("seed", 0, std::numeric_limits<long>::max(), true);
        if (samples) d.samples = static_cast<std::size_t>(*samples);
        if (seed) d.seed = static_cast<std::uint64_t>(*seed);
        design_ok = samples && seed;
      } else {
        for (const char* k : {"samples", "seed"})
          if (r.has(k)) r.problem(k, "is used by kind = \"monte_carlo\" only");
      }
    }
  } else {
    top.problem("design", top.has("design") ? "must be a table" : "is required: a [design] table with kind = \"grid\", "
                                                                  "\"one_at_a_time\" or \"monte_carlo\"");
  }

  if (!top.has("vary") || !root.as_table().at("vary").is_array() || root.as_table().at("vary").as_array().empty()) {
    top.problem("vary", "is required: one or more [[vary]] tables, each with a key and its values or distribution");
  } else if (design_ok) {
    const auto& entries = root.as_table().at("vary").as_array();
    std::set<std::string> seen;
    for (std::size_t i = 0; i < entries.size(); ++i) {
      auto axis = read_axis(entries[i], i, d.design, d, d.source, problems);
      if (!axis) continue;
      if (!seen.insert(axis->key).second) {
        problems.push_back(io::input_problem(d.source, "vary[" + std::to_string(i) + "].key",
                                             "\"" + axis->key + "\" is varied twice"));
        continue;
      }
      d.axes.push_back(std::move(*axis));
    }
    for (const SweepSetting& x : d.settings)
      if (seen.count(x.key)) top.problem("set." + x.key, "is also varied in [[vary]]: set it or vary it");
    // A varied parameter (gain) file and varied parameter (gain) keys
    // would overwrite each other.
    const auto clash = [&](const std::string& file_key, SweepKeySpace space, const char* what) {
      const bool file = seen.count(file_key) != 0 ||
                        std::any_of(d.settings.begin(), d.settings.end(), [&](const SweepSetting& x) { return x.key == file_key; });
      const bool keys = std::any_of(d.axes.begin(), d.axes.end(), [&](const SweepAxis& a) { return a.space == space; }) ||
                        std::any_of(d.settings.begin(), d.settings.end(), [&](const SweepSetting& x) { return x.space == space; });
      if (file && keys)
        top.problem("vary", std::string("varies ") + file_key + " and " + what +
                                " keys together: the keys would be applied to which file? Vary one or the other");
    };
    clash("scenario.parameters", SweepKeySpace::parameters, "parameters.*");
    clash("scenario.controller.gains", SweepKeySpace::gains, "gains.*");
  }
  if (top.has("output")) {
    const TomlValue& out = root.as_table().at("output");
    if (!out.is_table()) {
      top.problem("output", "must be a table, got " + io::describe(out));
    } else {
      TableReader r(out, "output", d.source, problems);
      r.reject_unknown({"trajectories"});
      d.trajectories = r.boolean("trajectories", false).value_or(false);
    }
  }
  if (!problems.empty()) throw io::InputError(io::join(problems));

  // The number of cases, refused above kMaxSweepCases (without overflow).
  std::size_t n = d.design == SweepDesignKind::grid ? 1 : d.design == SweepDesignKind::one_at_a_time ? 1 : d.samples;
  if (d.design != SweepDesignKind::monte_carlo) {
    for (const SweepAxis& a : d.axes) {
      if (d.design == SweepDesignKind::grid)
        n = n > kMaxSweepCases / a.values.size() ? kMaxSweepCases + 1 : n * a.values.size();
      else
        n += a.values.size();
    }
  }
  if (n > kMaxSweepCases)
    throw io::InputError(io::input_problem(d.source, "vary", "gives more than " + std::to_string(kMaxSweepCases) +
                                                                 " cases: split the sweep"));
  d.cases = n;

  // Every case is built and checked now, so that a sweep never starts
  // with a case that is bad input.
  std::size_t bad = 0;
  for (std::size_t k = 0; k < d.cases; ++k) {
    const SweepCase c = sweep_case(d, k);
    try {
      const Scenario s = parse_case(d, c, read_and_keep);
      check_runnable(s);
      // A case's rows are kept in memory while it runs (run_case), and in
      // the file's journal too with trajectories = true.
      require_rows_fit_in_memory(s, "a sweep case");
      if (s.variants.size() != 1)
        throw io::InputError(io::input_problem(d.scenario_path.string(), "variants",
                                               "a sweep case runs one kinetics variant, got " +
                                                   std::to_string(s.variants.size()) +
                                                   " (vary scenario.variants to compare them)"));
    } catch (const io::InputError& e) {
      if (++bad <= kMaxCaseProblems)
        problems.push_back(io::input_problem(d.source, "case " + std::to_string(k) + " (" + describe_inputs(d, c) + ")",
                                             std::string("is not a valid scenario:\n") + e.what()));
    }
  }
  if (bad > kMaxCaseProblems)
    problems.push_back(io::input_problem(d.source, "", "and " + std::to_string(bad - kMaxCaseProblems) +
                                                           " more invalid cases (" + std::to_string(bad) + " of " +
                                                           std::to_string(d.cases) + ")"));
  if (!problems.empty()) throw io::InputError(io::join(problems));
  d.digest = digest_of(d);
  return d;
}

}  // namespace smasim::simulation
