#include "simulation/gains_file.h"

#include <sstream>

#include "io/toml_support.h"
#include "io/toml_table_reader.h"

namespace smasim::simulation {

ControllerGains parse_gains(const std::string& text, const std::string& source_name, LoopOutput output) {
  const io::TomlValue root = io::parse_toml(text, source_name);
  std::vector<std::string> problems;
  io::TableReader top(root, "", source_name, problems);
  top.reject_unknown({"tdc", "smcte"});
  ControllerGains g;
  g.output = output;
  const bool angle = output == LoopOutput::angle_deg;
  // The keys whose unit is the loop's output unit, and the other load's.
  const std::string b_key = angle ? "b_hat" : "b_hat_m", other_b_key = angle ? "b_hat_m" : "b_hat";
  const std::string phi_key = angle ? "phi" : "phi_m", other_phi_key = angle ? "phi_m" : "phi";
  const std::string used_for = angle ? "the rotary load's angle loop, per degree"
                                     : "a linear load's displacement loop, per metre";
  // A key of the other unit: refused by name, with the one expected here.
  auto refuse_other = [&](io::TableReader& r, const std::string& other, const std::string& expected) {
    if (r.has(other))
      r.problem(other, std::string(angle ? "is per metre (a linear load's loop)" : "is per degree (the rotary load's loop)") +
                           "; these gains are for " + used_for + ": give " + expected + " instead");
  };
  auto table = [&](const std::string& name) -> const io::TomlValue* {
    if (!top.has(name)) {
      top.problem(name, "table is required");
      return nullptr;
    }
    const io::TomlValue& t = root.as_table().at(name);
    if (t.is_table()) return &t;
    top.problem(name, "must be a table, got " + io::describe(t));
    return nullptr;
  };
  if (const io::TomlValue* t = table("tdc")) {
    io::TableReader r(*t, "tdc", source_name, problems);
    refuse_other(r, other_b_key, b_key);
    r.reject_unknown({b_key, other_b_key, "zeta", "omega_n"});
    if (auto v = r.number(b_key, angle ? "deg/s^2 per degC" : "m/s^2 per degC", 0.0, 1e9, true, true))
      g.b_hat = *v;
    if (auto v = r.number("zeta", "1", 1.0, 100.0, true)) g.zeta = *v;
    if (auto v = r.number("omega_n", "rad/s", 0.0, 1e3, true, true)) g.omega_n = *v;
  }
  if (const io::TomlValue* t = table("smcte")) {
    io::TableReader r(*t, "smcte", source_name, problems);
    refuse_other(r, other_phi_key, phi_key);
    r.reject_unknown({phi_key, other_phi_key});
    if (auto v = r.number(phi_key, angle ? "deg/s" : "m/s", 0.0, 1e9, true, true)) g.phi = *v;
  }
  if (!problems.empty()) throw io::InputError(io::join(problems));
  return g;
}

ControllerGains load_gains(const std::filesystem::path& path, LoopOutput output) {
  return parse_gains(io::read_input_file(path), path.string(), output);
}

std::string gains_to_toml(const ControllerGains& g, const std::string& provenance) {
  std::ostringstream out;
  std::istringstream lines(provenance);
  for (std::string line; std::getline(lines, line);) out << "# " << line << "\n";
  const bool angle = g.output == LoopOutput::angle_deg;
  out << "\n[tdc]\n"
      << (angle ? "b_hat = " : "b_hat_m = ") << io::format_float(g.b_hat)
      << (angle ? "     # deg/s² per °C\n" : "     # m/s² per °C\n")
      << "zeta = " << io::format_float(g.zeta) << "        # -\n"
      << "omega_n = " << io::format_float(g.omega_n) << "    # rad/s\n"
      << "\n[smcte]\n"
      << (angle ? "phi = " : "phi_m = ") << io::format_float(g.phi)
      << (angle ? "       # deg/s, boundary-layer thickness\n" : "       # m/s, boundary-layer thickness\n");
  return out.str();
}

}  // namespace smasim::simulation
