#pragma once
/// Plant parameter files (TOML): reading with full checking, and writing
/// (e.g. fitted parameter sets). The layout, every key optional with the
/// default of models::PlantParameters (MODEL.md §5):
///
///     name = "..."          # optional, free text
///     description = "..."   # optional, free text
///     [material]  E [MPa], eps_L [-], Theta [MPa/°C], M_f, M_s, A_s, A_f [°C],
///                 C_M, C_A [MPa/°C]
///     [wire]      diameter [m], length [m], density [kg/m³], c_p [J/(kg K)],
///                 r_e [Ω/m], h [W/(m² K)], H [J/kg]
///     [rig]       R [m], K [N/m], sigma_0 [MPa], J [kg m²], rho [N m s/rad]
///                 (the rotary load's), T_amb [°C], V_max [V]
///     [load]      type = "rotary" (default) | "linear" | "dead_weight";
///                 linear: mass [kg], stiffness [N/m], preload [N], damping [N s/m];
///                 dead_weight: mass [kg], damping [N s/m] (models/README.md, Loads)
///     [brinson]   E_A, E_M, sigma_s_cr, sigma_f_cr [MPa]: read by the `brinson`
///                 kinetics only (models/README.md, Brinson); written only
///                 when they differ from the defaults
///
/// A key of a load other than the chosen one is refused (it would be
/// unused): [rig] R, K, sigma_0, J, rho with a linear load, [load] keys
/// with the rotary one, stiffness and preload with a dead weight.
/// Integers are accepted wherever a number is wanted. See data/params/ for
/// examples.

#include <filesystem>
#include <string>

#include "io/input_error.h"
#include "models/parameters.h"

namespace smasim::simulation {

/// Reads and checks a parameter file.
/// Postcondition: the result satisfies models::validate (no violation).
/// Throws InputError, naming the file, when it cannot be read, is not valid
/// TOML, has an unknown table or key, a value of the wrong type or a
/// non-finite value, or violates any constraint of models::validate; every
/// problem found is reported, one per line.
models::PlantParameters load_parameters(const std::filesystem::path& path);

/// As load_parameters, from the file's text; `source_name` names it in
/// messages (a path, or e.g. "<scenario>:plant" for embedded text).
models::PlantParameters parse_parameters(const std::string& text, const std::string& source_name);

/// Writes every key of `p` in the layout above, each with a comment giving
/// its unit, numbers in their shortest exact form, so that
/// parse_parameters(to_toml(p)) == p bit for bit (for finite values).
/// `name` and `description`, when not empty, become the top-level keys.
std::string to_toml(const models::PlantParameters& p, const std::string& name = {},
                    const std::string& description = {});

}  // namespace smasim::simulation
