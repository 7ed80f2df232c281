#include "models/state_bounds.h"

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <sstream>

namespace smasim::models {

namespace {

/// One bound of one state quantity: low ≤ value ≤ high, and why.
struct Bound {
  const char* what;
  double value;
  double low, high;
  const char* unit;
  const char* why;
};

/// For the first bound in `bounds` whose value is outside it (a NaN is):
/// "<what> = <value> <unit> is outside [<low>, <high>] <unit> (<why>)";
/// nullopt when every value is inside its bound.
std::optional<std::string> first_violated(std::initializer_list<Bound> bounds) {
  for (const Bound& b : bounds) {
    if (b.value >= b.low && b.value <= b.high) continue;
    std::ostringstream s;
    s.precision(6);
    s << b.what << " = " << b.value << " " << b.unit << " is outside [" << b.low << ", " << b.high << "] "
      << b.unit << " (" << b.why << ")";
    return s.str();
  }
  return std::nullopt;
}

}  // namespace

StateBounds actuator_state_bounds(const PlantParameters& p) {
  StateBounds b;
  const auto& m = p.material;
  // The constitutive law's reference temperature is the run's initial one
  // (T_amb, or T_p(0) for a prescribed drive): any |T − T_0| inside the
  // temperature bounds is at most their width.
  const double largest_dt = b.temperature_max_c - b.temperature_min_c;
  const MechanicalLoad load = mechanical_load(p);
  b.sigma_max_mpa = std::abs(load.preload_stress_mpa) + m.youngs_modulus_mpa +
                    m.youngs_modulus_mpa * m.max_recoverable_strain +
                    std::abs(m.thermal_coefficient_mpa_per_c) * largest_dt;
  b.theta_max_rad = p.wire.length / load.transmission;
  const DerivedQuantities d = derive(p);
  const double spring_travel_m = load.transmission * b.theta_max_rad;
  double energy_j = b.sigma_max_mpa * 1e6 * d.wire_area * p.wire.length +
                    0.5 * load.spring_stiffness * spring_travel_m * spring_travel_m;
  if (load.constant_force != 0.0) energy_j += load.constant_force * spring_travel_m;
  b.omega_max_rad_per_s = std::sqrt(2.0 * energy_j / load.inertia);
  return b;
}

std::optional<std::string> violated_actuator_bound(const StateBounds& b, const MechanicalLoad& load,
                                                   double theta, double omega, double temperature_c,
                                                   double sigma_mpa, double xi) {
  const bool rotary = load.kind == LoadKind::rotary;
  return first_violated({
      {load.coordinate_name, theta, -b.theta_max_rad, b.theta_max_rad, load.coordinate_unit,
       rotary ? "the pulley would have wound the whole wire, L_w/R"
              : "the load would have pulled in the whole wire, L_w"},
      {load.rate_name, omega, -b.omega_max_rad_per_s, b.omega_max_rad_per_s, load.rate_unit,
       "more kinetic energy than the wire and spring can store or do"},
      {"sigma", sigma_mpa, -b.sigma_max_mpa, b.sigma_max_mpa, "MPa",
       "Eq. 1 at 100 % strain, any xi and T: no wire carries it"},
      {"T", temperature_c, b.temperature_min_c, b.temperature_max_c, "degC",
       "absolute zero to the melting point of NiTi"},
      {"xi", xi, b.xi_min, b.xi_max, "", "a fraction in [0, 1], with a margin of 1"},
  });
}

MaterialPointBounds material_point_bounds(const InputProfile& temperature_c,
                                          const InputProfile& sigma_mpa) {
  const auto [t_low, t_high] = std::minmax_element(temperature_c.values().begin(), temperature_c.values().end());
  const auto [s_low, s_high] = std::minmax_element(sigma_mpa.values().begin(), sigma_mpa.values().end());
  return {.temperature_min_c = *t_low - 1.0,
          .temperature_max_c = *t_high + 1.0,
          .sigma_min_mpa = *s_low - 1.0,
          .sigma_max_mpa = *s_high + 1.0};
}

std::optional<std::string> violated_material_point_bound(const MaterialPointBounds& b,
                                                         double temperature_c, double sigma_mpa,
                                                         double xi) {
  return first_violated({
      {"T", temperature_c, b.temperature_min_c, b.temperature_max_c, "degC",
       "the prescribed temperatures, widened by 1 degC"},
      {"sigma", sigma_mpa, b.sigma_min_mpa, b.sigma_max_mpa, "MPa", "the prescribed stresses, widened by 1 MPa"},
      {"xi", xi, b.xi_min, b.xi_max, "", "a fraction in [0, 1], with a margin of 1"},
  });
}

}  // namespace smasim::models
