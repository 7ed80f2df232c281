#include "simulation/gains_file.h"

#include <sstream>

#include "io/toml_support.h"
#include "io/toml_table_reader.h"

namespace smasim::simulation {

ControllerGains parse_gains(const std::string& text, const std::string& source_name) {
  const io::TomlValue root = io::parse_toml(text, source_name);
  std::vector<std::string> problems;
  io::TableReader top(root, "", source_name, problems);
  top.reject_unknown({"tdc", "smcte"});
  ControllerGains g;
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
    r.reject_unknown({"b_hat", "zeta", "omega_n"});
    if (auto v = r.number("b_hat", "deg/s^2 per degC", 0.0, 1e9, true, true)) g.b_hat = *v;
    if (auto v = r.number("zeta", "1", 1.0, 100.0, true)) g.zeta = *v;
    if (auto v = r.number("omega_n", "rad/s", 0.0, 1e3, true, true)) g.omega_n = *v;
  }
  if (const io::TomlValue* t = table("smcte")) {
    io::TableReader r(*t, "smcte", source_name, problems);
    r.reject_unknown({"phi"});
    if (auto v = r.number("phi", "deg/s", 0.0, 1e9, true, true)) g.phi = *v;
  }
  if (!problems.empty()) throw io::InputError(io::join(problems));
  return g;
}

ControllerGains load_gains(const std::filesystem::path& path) {
  return parse_gains(io::read_input_file(path), path.string());
}

std::string gains_to_toml(const ControllerGains& g, const std::string& provenance) {
  std::ostringstream out;
  std::istringstream lines(provenance);
  for (std::string line; std::getline(lines, line);) out << "# " << line << "\n";
  out << "\n[tdc]\n"
      << "b_hat = " << io::format_float(g.b_hat) << "     # deg/s² per °C\n"
      << "zeta = " << io::format_float(g.zeta) << "        # -\n"
      << "omega_n = " << io::format_float(g.omega_n) << "    # rad/s\n"
      << "\n[smcte]\n"
      << "phi = " << io::format_float(g.phi) << "       # deg/s, boundary-layer thickness\n";
  return out.str();
}

}  // namespace smasim::simulation
