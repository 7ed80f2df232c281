#pragma once
/// Controller gain files (data/gains/*.toml): [tdc] b_hat [deg/s² per °C]
/// > 0, zeta [-] ≥ 1 (Eq. 17 is real only for ζ ≥ 1), omega_n [rad/s] > 0;
/// [smcte] phi [deg/s] > 0. Every key required, unknown keys rejected.
/// A gain file for a linear load's loop (displacement in metres,
/// simulation/closed_loop.h) gives b_hat_m [m/s² per °C] and phi_m [m/s]
/// instead of b_hat and phi; each pair is refused where the other is
/// expected, with what is allowed.

#include <filesystem>
#include <string>

#include "simulation/closed_loop.h"

namespace smasim::simulation {

/// The source name of the embedded data/gains/default.toml.
inline constexpr const char* kEmbeddedDefaultGains = "embedded:data/gains/default.toml";

ControllerGains parse_gains(const std::string& text, const std::string& source_name,
                            LoopOutput output = LoopOutput::angle_deg);
ControllerGains load_gains(const std::filesystem::path& path, LoopOutput output = LoopOutput::angle_deg);
/// The embedded data/gains/default.toml.
ControllerGains default_gains();
/// A gain file (keys by g.output); `provenance` becomes its header comment (one line per '\n').
std::string gains_to_toml(const ControllerGains& g, const std::string& provenance);

}  // namespace smasim::simulation
