#pragma once
/// The scenario and gain files of data/scenarios/ and data/gains/, compiled
/// into the binary (see simulation/CMakeLists.txt), keyed by
/// "scenarios/<name>" and "gains/<name>" (file names without .toml).

#include <map>
#include <string>

#include "simulation/scenario.h"

namespace smasim::simulation {

const std::map<std::string, std::string>& embedded_data_texts();

/// The text of an embedded file; std::invalid_argument if there is none.
const std::string& embedded_text(const std::string& key);

/// Parses the embedded scenario `name` (e.g. "major_loop"); relative
/// parameter paths resolve against the source tree's data/scenarios/.
Scenario embedded_scenario(const std::string& name);

}  // namespace smasim::simulation
