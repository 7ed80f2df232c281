#pragma once
/// The one place where a SolverSettings::name becomes an integrator: the
/// DAE itself for `ida`, the reduced ODE (solver/reduced_ode.h, through the
/// same DaeAdapter) for `cvode`, `rk4` and `dopri5`. Open-loop scenarios
/// (validation/simulation.cpp) and the sampled closed loop
/// (validation/closed_loop.cpp) both build their integrator here, so a
/// scenario's [solver] table means the same thing in either.
///
///   with_integrator(system, settings, [&](auto& integrator) {
///     return solver::run_hybrid(system, integrator, options, record);
///   });
///
/// The options mapping:
///   ida     rtol, atol (one value for every component), max_steps (per
///           advance call), max_step (0: no limit)
///   cvode   the same four
///   rk4     fixed_step_s as the step h (event bisection bracket: the
///           integrator's default, 1e-10 s), double_crossings; tolerances
///           are not used
///   dopri5  rtol, atol, max_steps, double_crossings; max_step is not used
///           (Odeint's dense stepper has no step limit)
/// An unknown name throws std::invalid_argument. The integrator (and the
/// adapter it views the system through) lives only for the call to fn.

#include <stdexcept>
#include <string>
#include <utility>

#include "solver/cvode_integrator.h"
#include "solver/hybrid_system.h"
#include "solver/ida_integrator.h"
#include "solver/odeint_integrators.h"
#include "validation/scenario.h"

namespace smasim::validation {

inline solver::IdaOptions ida_options(const SolverSettings& s) {
  return {.relative_tolerance = s.relative_tolerance,
          .absolute_tolerances = {s.absolute_tolerance},
          .max_steps_per_call = s.max_steps,
          .max_step = s.max_step_s};
}

inline solver::CvodeOptions cvode_options(const SolverSettings& s) {
  return {.relative_tolerance = s.relative_tolerance,
          .absolute_tolerances = {s.absolute_tolerance},
          .max_steps_per_call = s.max_steps,
          .max_step = s.max_step_s};
}

inline solver::Rk4Options rk4_options(const SolverSettings& s) {
  solver::Rk4Options o{.step = s.fixed_step_s};
  if (s.double_crossings) o.double_crossings = *s.double_crossings;
  return o;
}

inline solver::Dopri5Options dopri5_options(const SolverSettings& s) {
  solver::Dopri5Options o{.relative_tolerance = s.relative_tolerance,
                          .absolute_tolerance = s.absolute_tolerance,
                          .max_steps_per_call = s.max_steps};
  if (s.double_crossings) o.double_crossings = *s.double_crossings;
  return o;
}

/// Builds the integrator `s.name` on `system` and returns fn(integrator).
/// fn must return the same type for every integrator.
template <class System, class Fn>
auto with_integrator(System& system, const SolverSettings& s, Fn&& fn) {
  solver::DaeAdapter<System> view(system);
  if (s.name == "ida") {
    solver::IdaIntegrator ida(view, ida_options(s));
    return std::forward<Fn>(fn)(ida);
  }
  if (s.name == "cvode") {
    solver::CvodeIntegrator cvode(view, cvode_options(s));
    return std::forward<Fn>(fn)(cvode);
  }
  if (s.name == "rk4") {
    solver::Rk4Integrator rk4(view, rk4_options(s));
    return std::forward<Fn>(fn)(rk4);
  }
  if (s.name == "dopri5") {
    solver::Dopri5Integrator dopri5(view, dopri5_options(s));
    return std::forward<Fn>(fn)(dopri5);
  }
  throw std::invalid_argument("solver \"" + s.name + "\" is not available");
}

}  // namespace smasim::validation
