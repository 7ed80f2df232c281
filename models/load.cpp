#include "models/load.h"

namespace smasim::models {

MechanicalLoad mechanical_load(const PlantParameters& p) {
  const RigParameters& r = p.rig;
  const LoadParameters& l = p.load;
  MechanicalLoad m;
  m.kind = l.kind;
  m.preload_stress_mpa = preload_stress_mpa(p);
  if (l.kind == LoadKind::rotary) {
    m.transmission = r.pulley_radius;
    m.inertia = r.inertia;
    m.damping = r.damping;
    m.stiffness = r.spring_stiffness * r.pulley_radius * r.pulley_radius;
    m.spring_stiffness = r.spring_stiffness;
    m.constant_force = 0.0;
    m.coordinate_name = "theta";
    m.coordinate_unit = "rad";
    m.rate_name = "omega";
    m.rate_unit = "rad/s";
    return m;
  }
  // A slider or a weight moves along the wire: q = x is the wire's
  // shortening, G = 1. The preload (the spring's pre-extension, or the
  // weight) balances σ_0 at x = 0, so only k x remains of the spring.
  const bool linear = l.kind == LoadKind::linear;
  m.transmission = 1.0;
  m.inertia = l.mass;
  m.damping = l.damping;
  m.stiffness = linear ? l.stiffness : 0.0;
  m.spring_stiffness = m.stiffness;
  m.constant_force = linear ? 0.0 : l.mass * kStandardGravity;
  m.coordinate_name = "x";
  m.coordinate_unit = "m";
  m.rate_name = "x_dot";
  m.rate_unit = "m/s";
  return m;
}

}  // namespace smasim::models
