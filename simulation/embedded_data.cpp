#include "simulation/embedded_data.h"

#include <stdexcept>

#include "simulation/gains_file.h"

namespace smasim::simulation {

const std::string& embedded_text(const std::string& key) {
  const auto& texts = embedded_data_texts();
  const auto it = texts.find(key);
  if (it == texts.end()) throw std::invalid_argument("no embedded data file \"" + key + ".toml\"");
  return it->second;
}

// Here, not in gains_file.cpp, so that the gain-file parser links without the
// embedded texts (scripts/fuzz.sh builds the scenario parser from its sources).
ControllerGains default_gains() { return parse_gains(embedded_text("gains/default"), kEmbeddedDefaultGains); }

Scenario embedded_scenario(const std::string& name) {
  return parse_scenario(embedded_text("scenarios/" + name),
                        "embedded:data/scenarios/" + name + ".toml",
                        std::filesystem::path(SMASIM_SOURCE_DIR) / "data" / "scenarios");
}

}  // namespace smasim::simulation
