#pragma once
/// Where a scenario's [solver] table becomes an integrator: through the one
/// registry (solver/integrator_registry.h), which knows every name, its
/// capabilities and its factory. Open-loop scenarios (simulation/simulation.cpp)
/// and the sampled closed loop (simulation/closed_loop.cpp) both build their
/// integrator here, so a scenario's [solver] table means the same thing in
/// either.
///
///   solver::HybridContext<System> context;   (the run's discrete state)
///   with_integrator(system, context, settings, [&](auto& integrator) {
///     return solver::run_hybrid(system, context, integrator, options, record);
///   });
///
/// The options mapping (SolverSettings → solver::IntegratorSettings):
/// rtol, atol (one value for every component), max_steps (per advance
/// call), max_step (0: no limit), step (fixed-step methods' h),
/// double_crossings, method; each integrator reads those its registry entry
/// lists. An unknown name throws std::invalid_argument. The integrator (and
/// the adapter it views the system through, in the discrete state of
/// `context`, which run_hybrid must be given too) lives only for the call
/// to fn.

#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

#include "models/material_point.h"
#include "models/wire_actuator.h"
#include "solver/hybrid_system.h"
#include "solver/integrator_registry.h"
#include "simulation/scenario.h"

namespace smasim::simulation {

inline solver::IntegratorSettings integrator_settings(const SolverSettings& s) {
  return {.relative_tolerance = s.relative_tolerance,
          .absolute_tolerances = {s.absolute_tolerance},
          .max_steps_per_call = s.max_steps,
          .max_step = s.max_step_s,
          .fixed_step = s.fixed_step_s,
          .double_crossings = s.double_crossings,
          .method = s.method,
          .implicit_components = {}};
}

/// The double-crossing check the run uses: the setting, else the
/// integrator's default; nullopt for an integrator without its own check
/// (the SUNDIALS ones). Throws std::invalid_argument for an unknown name.
inline std::optional<solver::DoubleCrossingCheck> effective_double_crossings(const SolverSettings& s) {
  const solver::IntegratorEntry& e = solver::integrator_entry(s.name);
  if (!e.capabilities.double_crossings_default) return std::nullopt;
  return s.double_crossings ? s.double_crossings : e.capabilities.double_crossings_default;
}

/// The IMEX split (arkode "imex"): the differential components integrated
/// implicitly. The actuator's mechanics (θ, ω): its stiff part, λ ≈ −ρ/J =
/// −5000 s⁻¹ on the stiff plant (data/params/stiff.toml), a lightly damped
/// −5 ± 18i s⁻¹ on the default one; its heat balance T explicit, λ =
/// −4h/(ρ_w c_p d_w) ≈ −0.5 s⁻¹ (MODEL.md §1.3), where an explicit stage is
/// cheap and exact enough. The material point's T and σ follow prescribed
/// profiles and nothing is stiff: both implicit (IMEX then is its DIRK).
inline std::vector<std::size_t> imex_implicit_components(const models::ActuatorDae&) {
  return {models::actuator_index::theta, models::actuator_index::omega};
}
inline std::vector<std::size_t> imex_implicit_components(const models::MaterialPointDae&) {
  return {models::material_point_index::temperature, models::material_point_index::sigma};
}
/// Any other system declares no split (arkode "imex" refuses it at set-up).
template <class System>
std::vector<std::size_t> imex_implicit_components(const System&) {
  return {};
}

/// Builds the integrator `s.name` on `system` and returns fn(integrator),
/// integrator a solver::AnyIntegrator&.
template <class System, class Fn>
auto with_integrator(System& system, const solver::HybridContext<System>& context,
                     const SolverSettings& s, Fn&& fn) {
  solver::DaeAdapter<System> view(system, context);
  solver::IntegratorSettings settings = integrator_settings(s);
  settings.implicit_components = imex_implicit_components(system);
  const std::unique_ptr<solver::AnyIntegrator> integrator = solver::make_integrator(s.name, view, settings);
  return std::forward<Fn>(fn)(*integrator);
}

}  // namespace smasim::simulation
