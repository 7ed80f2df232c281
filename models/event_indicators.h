#pragma once
/// The event indicators of MODEL.md §1.7 (the union over every kinetics
/// law: each law picks its set, models/kinetics.h) and the rule that turns
/// their values into signs with fired crossings counted as crossed.

#include <array>
#include <span>
#include <string>
#include <string_view>
#include <vector>


namespace smasim::models {

/// g1…g7 of MODEL.md §1.7 and Brinson's g8…g12 (models/README.md). The numeric value is the index into
/// `IndicatorValues`.
enum class IndicatorId : int {
  austenite_start = 0,   ///< g1 = τ_A − A_s
  austenite_finish = 1,  ///< g2 = τ_A − A_f
  martensite_start = 2,  ///< g3 = τ_M − M_s
  martensite_finish = 3, ///< g4 = τ_M − M_f
  austenite_direction = 4,   ///< g5 = s_A
  martensite_direction = 5,  ///< g6 = s_M
  free_heating_rate = 6,     ///< g7 = T'_0
  // Brinson (1993) only (models/README.md "Brinson"): the detwinning band
  // in the effective stress σ_eff = σ − C_M max(T − M_s, 0), the
  // temperature band of twinned martensite, and the detwinning direction.
  detwinning_start = 7,      ///< g8 = σ_eff − σ_s^cr
  detwinning_finish = 8,     ///< g9 = σ_eff − σ_f^cr
  twinning_start = 9,        ///< g10 = T − M_s
  twinning_finish = 10,      ///< g11 = T − M_f
  detwinning_direction = 11, ///< g12 = s_D, σ_eff' at frozen fractions
};
inline constexpr std::size_t kIndicatorCount = 12;
using IndicatorValues = std::array<double, kIndicatorCount>;

/// Names as they appear in event tables: "tau_A-A_s", …, "s_A", "s_M", "dT0".
std::string_view to_string(IndicatorId id);

/// An indicator whose sign change the solver located, with the direction
/// of the change (+1 rising, −1 falling).
struct Crossing {
  IndicatorId id;
  int direction;
};

/// The signs (+1, 0, −1) of the indicator values, with those that fired
/// counted as already crossed (MODEL.md §1.7): a fired indicator's sign is
/// the direction of its crossing, whatever its computed value, so a root
/// located a hair before the boundary cannot make a mode change be missed.
std::array<int, kIndicatorCount> indicator_signs(const IndicatorValues& g,
                                                 std::span<const Crossing> fired);

}  // namespace smasim::models

namespace smasim::models {
/// The crossings a solver reported, as per-root directions over the active
/// indicators (SUNDIALS' rootsfound convention: ±1 fired, 0 not), and
/// their names joined by "+" for the event log.
std::vector<Crossing> fired_crossings(std::span<const IndicatorId> active,
                                      std::span<const int> root_directions, std::string& cause);
}  // namespace smasim::models
