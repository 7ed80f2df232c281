/// Plant parameter files: TOML ↔ models::PlantParameters (layout in the header).

#include "simulation/parameter_file.h"

#include "io/toml_support.h"

#include <toml.hpp>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string_view>
#include <system_error>
#include <vector>

namespace smasim::simulation {

// The schema is written with the TOML reading helpers of io/ (TableReader,
// InputError, float formatting); only the schema lives here, beside the
// scenario's, so that io/ stays format-only (ARCHITECTURE.md).
using namespace smasim::io;
namespace {

/// The tables of a parameter file, in the order they are written.
struct TableSpec {
  std::string_view name;
  std::string_view comment;
};

constexpr std::array<TableSpec, 5> kTables{{
    {"material", "Liang-Rogers material constants (paper Eq. 1, MODEL.md 1.2, 1.4)"},
    {"wire", "the wire: geometry, electrical and thermal data (MODEL.md 1.3)"},
    {"rig", "the rig around the wire (MODEL.md 1.1, 2)"},
    {"load", "what the wire pulls (models/README.md, Loads)"},
    {"brinson", "constants of the brinson kinetics only (Brinson 1993, models/README.md)"},
}};

/// [load] type: the load's kind by name (models::LoadKind).
constexpr std::array<models::LoadKind, 3> kLoadKinds{
    models::LoadKind::rotary, models::LoadKind::linear, models::LoadKind::dead_weight};

/// The [rig] keys that describe the rotary load (the pulley, its spring and
/// rotor); the other loads are described in [load].
constexpr std::array<std::string_view, 5> kRotaryRigKeys{"R", "K", "sigma_0", "J", "rho"};

/// Which [load] keys each kind reads.
bool load_key_applies(models::LoadKind kind, std::string_view key) {
  switch (kind) {
    case models::LoadKind::rotary: return false;
    case models::LoadKind::linear: return true;
    case models::LoadKind::dead_weight: return key == "mass" || key == "damping";
  }
  return false;
}

/// Free-text top-level keys; accepted and checked to be strings, not stored.
constexpr std::array<std::string_view, 2> kTextKeys{"name", "description"};

/// Every numeric key with its unit, bound to the field of `p` it fills.
/// `Params` is PlantParameters (for reading) or const PlantParameters (for
/// writing); one list serves both so that reader and writer cannot disagree.
template <class Params>
auto fields(Params& p) {
  using Pointer = decltype(&p.material.youngs_modulus_mpa);  // double* or const double*
  struct Field {
    std::string_view table;
    std::string_view key;
    std::string_view unit;
    std::string_view meaning;
    Pointer value;
  };
  auto& m = p.material;
  auto& w = p.wire;
  auto& r = p.rig;
  auto& l = p.load;
  auto& b = p.material.brinson;
  return std::array<Field, 31>{{
      {"material", "E", "MPa", "martensite Young's modulus", &m.youngs_modulus_mpa},
      {"material", "eps_L", "-", "maximum recoverable strain", &m.max_recoverable_strain},
      {"material", "Theta", "MPa/°C", "thermoelastic coefficient", &m.thermal_coefficient_mpa_per_c},
      {"material", "M_f", "°C", "martensite finish temperature", &m.martensite_finish_c},
      {"material", "M_s", "°C", "martensite start temperature", &m.martensite_start_c},
      {"material", "A_s", "°C", "austenite start temperature", &m.austenite_start_c},
      {"material", "A_f", "°C", "austenite finish temperature", &m.austenite_finish_c},
      {"material", "C_M", "MPa/°C", "stress influence on M_s, M_f", &m.stress_influence_m_mpa_per_c},
      {"material", "C_A", "MPa/°C", "stress influence on A_s, A_f", &m.stress_influence_a_mpa_per_c},
      {"wire", "diameter", "m", "wire diameter d_w", &w.diameter},
      {"wire", "length", "m", "wire length L_w", &w.length},
      {"wire", "density", "kg/m³", "mass density rho_w", &w.density},
      {"wire", "c_p", "J/(kg K)", "specific heat", &w.specific_heat},
      {"wire", "r_e", "Ω/m", "electrical resistance per length", &w.resistance_per_length},
      {"wire", "h", "W/(m² K)", "convective heat transfer coefficient", &w.heat_transfer_coefficient},
      {"wire", "H", "J/kg", "latent heat; 0 is the paper's linear thermal model", &w.latent_heat},
      {"rig", "R", "m", "pulley radius", &r.pulley_radius},
      {"rig", "K", "N/m", "bias spring stiffness", &r.spring_stiffness},
      {"rig", "sigma_0", "MPa", "preload stress at theta = 0", &r.preload_stress_mpa},
      {"rig", "J", "kg m²", "rotor inertia", &r.inertia},
      {"rig", "rho", "N m s/rad", "viscous damping", &r.damping},
      {"rig", "T_amb", "°C", "ambient (and initial) temperature", &r.ambient_temperature_c},
      {"rig", "V_max", "V", "largest supply voltage", &r.max_voltage},
      {"load", "mass", "kg", "slider or weight mass m", &l.mass},
      {"load", "stiffness", "N/m", "bias spring stiffness k (linear)", &l.stiffness},
      {"load", "preload", "N", "bias spring force F_0 at x = 0 (linear)", &l.preload},
      {"load", "damping", "N s/m", "viscous friction c", &l.damping},
      {"brinson", "E_A", "MPa", "austenite Young's modulus", &b.austenite_modulus_mpa},
      {"brinson", "E_M", "MPa", "martensite Young's modulus", &b.martensite_modulus_mpa},
      {"brinson", "sigma_s_cr", "MPa", "critical detwinning start stress below M_s", &b.critical_stress_start_mpa},
      {"brinson", "sigma_f_cr", "MPa", "critical detwinning finish stress below M_s", &b.critical_stress_finish_mpa},
  }};
}

/// A TOML basic string with the escapes the TOML spec requires.
std::string quote(std::string_view text) {
  std::string out = "\"";
  for (const char c : text) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\b': out += "\\b"; break;
      case '\t': out += "\\t"; break;
      case '\n': out += "\\n"; break;
      case '\f': out += "\\f"; break;
      case '\r': out += "\\r"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
          char escape[8];
          std::snprintf(escape, sizeof escape, "\\u%04x", static_cast<unsigned>(c));
          out += escape;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

/// "[material], [wire], [rig], name, description": what the top level allows.
std::string allowed_top_level() {
  std::string out;
  for (const TableSpec& t : kTables) {
    out += "[" + std::string(t.name) + "], ";
  }
  for (const std::string_view key : kTextKeys) {
    out += std::string(key) + (key == kTextKeys.back() ? "" : ", ");
  }
  return out;
}

/// "E, eps_L, Theta, ...": the keys table `table` allows.
std::string allowed_keys(std::string_view table) {
  models::PlantParameters dummy;
  std::string out;
  if (table == "load") out = "type";
  for (const auto& f : fields(dummy)) {
    if (f.table == table) {
      out += (out.empty() ? "" : ", ") + std::string(f.key);
    }
  }
  return out;
}

std::string load_kind_list() {
  std::string out;
  for (const models::LoadKind k : kLoadKinds) out += (out.empty() ? "\"" : ", \"") + std::string(models::to_string(k)) + "\"";
  return out;
}

/// Reads one table's keys into `p`, appending every problem to `problems`.
void read_table(const TomlValue& table, std::string_view table_name, models::PlantParameters& p,
                const std::string& source, std::vector<std::string>& problems,
                std::vector<std::string>& given) {
  auto all = fields(p);
  // Not `const auto& [key, value]`: clang < 16 cannot capture a structured
  // binding in the lambda below (valid C++20, P1091R3), and clang 14 is
  // Debian 12's default clang.
  for (const auto& entry : table.as_table()) {
    const std::string& key = entry.first;
    const TomlValue& value = entry.second;
    const std::string path = std::string(table_name) + "." + key;
    given.push_back(path);
    if (table_name == "load" && key == "type") {
      const auto kind = value.is_string() ? std::find_if(kLoadKinds.begin(), kLoadKinds.end(),
                                                         [&](models::LoadKind k) {
                                                           return value.as_string().str == models::to_string(k);
                                                         })
                                          : kLoadKinds.end();
      if (kind == kLoadKinds.end())
        problems.push_back(input_problem(source, path,
                                         "must be one of " + load_kind_list() + ", got " + describe(value)));
      else
        p.load.kind = *kind;
      continue;
    }
    const auto field = std::find_if(all.begin(), all.end(), [&](const auto& f) {
      return f.table == table_name && f.key == key;
    });
    if (field == all.end()) {
      problems.push_back(input_problem(
          source, path,
          std::string(value.is_table() ? "unknown table" : "unknown key") + "; [" +
              std::string(table_name) + "] allows " + allowed_keys(table_name)));
      continue;
    }
    if (value.is_integer()) {
      // Integers are numbers too: "K = 50" must not be an error.
      *field->value = static_cast<double>(value.as_integer());
    } else if (value.is_floating()) {
      const double x = value.as_floating();
      if (!std::isfinite(x)) {
        problems.push_back(input_problem(source, path,
                                         "must be a finite number (" + std::string(field->unit) +
                                             "), got " + format_float(x)));
        continue;
      }
      *field->value = x;
    } else {
      problems.push_back(input_problem(
          source, path,
          "must be a number (" + std::string(field->unit) + "), got " + describe(value)));
    }
  }
}

}  // namespace

models::PlantParameters parse_parameters(const std::string& text, const std::string& source_name) {
  const TomlValue root = parse_toml(text, source_name);

  models::PlantParameters p;
  std::vector<std::string> problems;
  std::vector<std::string> given;  // "table.key" of every key the file sets
  for (const auto& entry : root.as_table()) {  // no structured binding: see read_table
    const std::string& key = entry.first;
    const TomlValue& value = entry.second;
    const auto table = std::find_if(kTables.begin(), kTables.end(),
                                    [&](const TableSpec& t) { return t.name == key; });
    if (table != kTables.end()) {
      if (value.is_table()) {
        read_table(value, table->name, p, source_name, problems, given);
      } else {
        problems.push_back(input_problem(source_name, key, "must be a table, got " + describe(value)));
      }
    } else if (std::find(kTextKeys.begin(), kTextKeys.end(), key) != kTextKeys.end()) {
      if (!value.is_string()) {
        problems.push_back(input_problem(source_name, key, "must be a string, got " + describe(value)));
      }
    } else {
      problems.push_back(input_problem(
          source_name, key,
          std::string(value.is_table() ? "unknown table" : "unknown key") + "; allowed at the top level: " +
              allowed_top_level()));
    }
  }
  // A key of another load than the chosen one would be silently unused:
  // refuse it, naming what the chosen load reads instead.
  const std::string kind = models::to_string(p.load.kind);
  for (const std::string& path : given) {
    const std::string_view key = std::string_view(path).substr(path.find('.') + 1);
    if (path.starts_with("rig.") && p.load.kind != models::LoadKind::rotary &&
        std::find(kRotaryRigKeys.begin(), kRotaryRigKeys.end(), key) != kRotaryRigKeys.end())
      problems.push_back(input_problem(
          source_name, path,
          "describes the rotary load (pulley, spring, rotor) but load.type is \"" + kind +
              "\"; that load is set by [load] " +
              (p.load.kind == models::LoadKind::linear ? "mass, stiffness, preload, damping" : "mass, damping")));
    if (path.starts_with("load.") && key != "type" && !load_key_applies(p.load.kind, key))
      problems.push_back(input_problem(
          source_name, path,
          std::string("is not used by load.type = \"") + kind + "\"" +
              (p.load.kind == models::LoadKind::rotary
                   ? " (the default; the rotary load is set by [rig] R, K, sigma_0, J, rho): set load.type "
                     "= \"linear\" or \"dead_weight\""
                   : " (a dead weight has mass and damping; stiffness and preload belong to \"linear\")")));
  }
  // Physical constraints only make sense once every value was read as a
  // finite number; otherwise they would repeat the problems above.
  if (problems.empty()) {
    for (const models::ParameterViolation& v : models::validate(p)) {
      problems.push_back(input_problem(source_name, v.key, v.message));
    }
  }
  if (!problems.empty()) {
    throw InputError(join(problems));
  }
  return p;
}

models::PlantParameters load_parameters(const std::filesystem::path& path) {
  return parse_parameters(read_input_file(path), path.string());
}

std::string to_toml(const models::PlantParameters& p, const std::string& name,
                    const std::string& description) {
  std::ostringstream out;
  out << "# smasim plant parameters (layout: simulation/parameter_file.h; defaults: MODEL.md 5).\n"
         "# Units: stresses and material constants in MPa, temperatures in °C, else SI.\n";
  if (!name.empty()) out << "name = " << quote(name) << "\n";
  if (!description.empty()) out << "description = " << quote(description) << "\n";

  const auto all = fields(p);
  // [load] only for a load other than the default: the rotary load's file
  // (and every output that stores it) reads as it always did.
  // The keys of a load the file does not choose are left out (a parser
  // refuses them: they would be unused).
  const bool rotary = p.load.kind == models::LoadKind::rotary;
  const bool write_load = !rotary;
  // [brinson] likewise only when it differs from the defaults, which a
  // parser restores for a file without it: every file and output written
  // before the table existed reads as it always did.
  const bool write_brinson = p.material.brinson != models::BrinsonParameters{};
  for (const TableSpec& table : kTables) {
    if (table.name == "load" && !write_load) continue;
    if (table.name == "brinson" && !write_brinson) continue;
    out << "\n# " << table.comment << "\n[" << table.name << "]\n";
    if (table.name == "load") {
      std::string assignment = "type = " + quote(models::to_string(p.load.kind));
      assignment.resize(std::max<std::size_t>(assignment.size() + 1, 28), ' ');
      out << assignment << "# rotary, linear or dead_weight\n";
    }
    for (const auto& f : all) {
      if (f.table != table.name) continue;
      if (f.table == "load" && !load_key_applies(p.load.kind, f.key)) continue;
      if (f.table == "rig" && !rotary &&
          std::find(kRotaryRigKeys.begin(), kRotaryRigKeys.end(), f.key) != kRotaryRigKeys.end())
        continue;
      std::string assignment = std::string(f.key) + " = " + format_float(*f.value);
      // Align the comments for reading; the column is cosmetic.
      assignment.resize(std::max<std::size_t>(assignment.size() + 1, 28), ' ');
      out << assignment << "# [" << f.unit << "] " << f.meaning << "\n";
    }
  }
  return out.str();
}

}  // namespace smasim::simulation
