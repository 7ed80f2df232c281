#pragma once
/// Controller gain files (data/gains/*.toml): [tdc] b_hat [deg/s² per °C]
/// > 0, zeta [-] ≥ 1 (Eq. 17 is real only for ζ ≥ 1), omega_n [rad/s] > 0;
/// [smcte] phi [deg/s] > 0. Every key required, unknown keys rejected.

#include <filesystem>
#include <string>

#include "simulation/closed_loop.h"

namespace smasim::simulation {

/// The source name of the embedded data/gains/default.toml.
inline constexpr const char* kEmbeddedDefaultGains = "embedded:data/gains/default.toml";

ControllerGains parse_gains(const std::string& text, const std::string& source_name);
ControllerGains load_gains(const std::filesystem::path& path);
/// The embedded data/gains/default.toml.
ControllerGains default_gains();
/// A gain file; `provenance` becomes its header comment (one line per '\n').
std::string gains_to_toml(const ControllerGains& g, const std::string& provenance);

}  // namespace smasim::simulation
