#include "models/event_indicators.h"

namespace smasim::models {

std::string_view to_string(IndicatorId id) {
  switch (id) {
    case IndicatorId::austenite_start: return "tau_A-A_s";
    case IndicatorId::austenite_finish: return "tau_A-A_f";
    case IndicatorId::martensite_start: return "tau_M-M_s";
    case IndicatorId::martensite_finish: return "tau_M-M_f";
    case IndicatorId::austenite_direction: return "s_A";
    case IndicatorId::martensite_direction: return "s_M";
    case IndicatorId::free_heating_rate: return "dT0";
    case IndicatorId::detwinning_start: return "sigma_eff-sigma_s";
    case IndicatorId::detwinning_finish: return "sigma_eff-sigma_f";
    case IndicatorId::twinning_start: return "T-M_s";
    case IndicatorId::twinning_finish: return "T-M_f";
    case IndicatorId::detwinning_direction: return "s_D";
  }
  return "?";
}

std::array<int, kIndicatorCount> indicator_signs(const IndicatorValues& g,
                                                 std::span<const Crossing> fired) {
  std::array<int, kIndicatorCount> sign{};
  for (std::size_t i = 0; i < kIndicatorCount; ++i) sign[i] = (g[i] > 0.0) - (g[i] < 0.0);
  for (const Crossing& c : fired) sign[static_cast<std::size_t>(c.id)] = c.direction > 0 ? 1 : -1;
  return sign;
}

}  // namespace smasim::models

namespace smasim::models {
std::vector<Crossing> fired_crossings(std::span<const IndicatorId> active,
                                      std::span<const int> root_directions, std::string& cause) {
  std::vector<Crossing> fired;
  cause.clear();
  for (std::size_t i = 0; i < root_directions.size() && i < active.size(); ++i) {
    if (root_directions[i] == 0) continue;
    fired.push_back({active[i], root_directions[i]});
    if (!cause.empty()) cause += "+";
    cause += to_string(active[i]);
  }
  return fired;
}
}  // namespace smasim::models
