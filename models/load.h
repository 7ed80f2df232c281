#pragma once
/// The load the wire drives, as the actuator DAE sees it (models/README.md
/// "Loads"): one generalised coordinate q (θ [rad] for the rotary load,
/// x [m] for the linear ones) with
///
///     M q'' + c q' + K_q q = G A_w (σ − σ_0)·10⁶,      ε = ε_0 − G q / L_w
///
/// where G is the wire length taken up per unit of q (R for the pulley, 1
/// for a slider or weight on the wire's axis). The three loads differ only
/// in these coefficients, so the DAE, its Jacobian, the reduced ODE and the
/// indicators are written once (models/wire_actuator.h) and every
/// integrator of the registry runs every load.

#include "models/parameters.h"

namespace smasim::models {

struct MechanicalLoad {
  LoadKind kind = LoadKind::rotary;
  double transmission;        ///< G: wire length per unit of q [m/rad or m/m]
  double inertia;             ///< M: J [kg m²] or m [kg]
  double damping;             ///< c: ρ [N m s/rad] or c [N s/m]
  double stiffness;           ///< K_q: K R² [N m/rad], k [N/m] or 0
  double spring_stiffness;    ///< the bias spring along the wire [N/m]: K, k or 0
  double preload_stress_mpa;  ///< σ_0 [MPa]: rig.sigma_0, F_0/A_w or m g_n/A_w
  double constant_force;      ///< the weight m g_n [N] (dead weight), else 0

  // Names of q and q' in output and messages (SI units).
  const char* coordinate_name;  ///< "theta" or "x"
  const char* coordinate_unit;  ///< "rad" or "m"
  const char* rate_name;        ///< "omega" or "x_dot"
  const char* rate_unit;        ///< "rad/s" or "m/s"
};

/// The load of validated parameters `p` (precondition: validate(p) empty).
/// The rotary coefficients are formed as MODEL.md §1.1 writes them (K R² as
/// K·R·R), so that the rotary plant computes what it always did, to the bit.
MechanicalLoad mechanical_load(const PlantParameters& p);

}  // namespace smasim::models
