#include "solver/integrator_registry.h"

#include <algorithm>
#include <stdexcept>

#include "solver/arkode_integrator.h"
#include "solver/cvode_integrator.h"
#include "solver/ida_integrator.h"
#include "solver/odeint_integrators.h"
#include "solver/rosenbrock4_integrator.h"

namespace smasim::solver {

namespace {

template <class I, class Options>
std::unique_ptr<AnyIntegrator> build(const DaeView& system, const Options& options) {
  return std::make_unique<IntegratorModel<I>>(system, options);
}

std::unique_ptr<AnyIntegrator> make_ida(const DaeView& system, const IntegratorSettings& s) {
  IdaOptions o{.relative_tolerance = s.relative_tolerance,
               .absolute_tolerances = s.absolute_tolerances,
               .max_steps_per_call = s.max_steps_per_call,
               .max_step = s.max_step};
  if (s.double_crossings) o.double_crossings = *s.double_crossings;
  return build<IdaIntegrator>(system, o);
}

std::unique_ptr<AnyIntegrator> make_cvode(const DaeView& system, const IntegratorSettings& s) {
  CvodeOptions o{.relative_tolerance = s.relative_tolerance,
                 .absolute_tolerances = s.absolute_tolerances,
                 .max_steps_per_call = s.max_steps_per_call,
                 .max_step = s.max_step};
  if (s.double_crossings) o.double_crossings = *s.double_crossings;
  return build<CvodeIntegrator>(system, o);
}

std::unique_ptr<AnyIntegrator> make_rk4(const DaeView& system, const IntegratorSettings& s) {
  Rk4Options o{.step = s.fixed_step};
  if (s.double_crossings) o.double_crossings = *s.double_crossings;
  return build<Rk4Integrator>(system, o);
}

/// One absolute tolerance for the reduced ODE's x (Odeint's controlled
/// steppers take a scalar): one value, or one per component of y whose
/// differential components all agree (roberts_dae gives three, of which
/// only the algebraic one differs).
double single_absolute_tolerance(const DaeView& system, const IntegratorSettings& s, const char* integrator) {
  const std::vector<double>& a = s.absolute_tolerances;
  if (a.size() == 1) return a.front();
  if (a.size() == system.size()) {
    std::vector<double> ids(system.size(), 0.0);
    system.differential_ids(ids);
    double value = -1.0;
    bool same = true;
    for (std::size_t i = 0; i < a.size(); ++i)
      if (ids[i] != 0.0) {
        if (value >= 0.0 && a[i] != value) same = false;
        value = a[i];
      }
    if (same && value >= 0.0) return value;
  }
  throw SolverSetupError(std::string(integrator) +
                         " set-up: one absolute tolerance for all differential components, got " +
                         std::to_string(a.size()) + " values that differ");
}

std::unique_ptr<AnyIntegrator> make_dopri5(const DaeView& system, const IntegratorSettings& s) {
  Dopri5Options o{.relative_tolerance = s.relative_tolerance,
                  .absolute_tolerance = single_absolute_tolerance(system, s, "dopri5"),
                  .max_steps_per_call = s.max_steps_per_call};
  if (s.double_crossings) o.double_crossings = *s.double_crossings;
  return build<Dopri5Integrator>(system, o);
}

std::unique_ptr<AnyIntegrator> make_rosenbrock4(const DaeView& system, const IntegratorSettings& s) {
  Rosenbrock4Options o{.relative_tolerance = s.relative_tolerance,
                       .absolute_tolerance = single_absolute_tolerance(system, s, "rosenbrock4"),
                       .max_steps_per_call = s.max_steps_per_call};
  if (s.double_crossings) o.double_crossings = *s.double_crossings;
  return build<Rosenbrock4Integrator>(system, o);
}

std::unique_ptr<AnyIntegrator> make_arkode(const DaeView& system, const IntegratorSettings& s) {
  const ArkodeMethod method = s.method == "erk" ? ArkodeMethod::erk
                              : s.method == "imex" ? ArkodeMethod::imex
                                                   : ArkodeMethod::dirk;
  ArkodeOptions o{.method = method,
                  .relative_tolerance = s.relative_tolerance,
                  .absolute_tolerances = s.absolute_tolerances,
                  .max_steps_per_call = s.max_steps_per_call,
                  .max_step = s.max_step,
                  .implicit_components = s.implicit_components};
  if (s.double_crossings) o.double_crossings = *s.double_crossings;
  return build<ArkodeIntegrator>(system, o);
}

}  // namespace

namespace {

using Factory = std::unique_ptr<AnyIntegrator> (*)(const DaeView& system, const IntegratorSettings& settings);

/// The factory of every catalogued integrator (integrator_catalog.cpp);
/// IntegratorRegistry.EveryEntryIsBuiltByItsFactory checks that none is missing.
Factory factory_of(std::string_view name) {
  static const std::pair<std::string_view, Factory> factories[] = {
      {"ida", &make_ida},         {"cvode", &make_cvode},           {"dopri5", &make_dopri5},
      {"rk4", &make_rk4},         {"rosenbrock4", &make_rosenbrock4}, {"arkode", &make_arkode}};
  for (const auto& [n, f] : factories)
    if (n == name) return f;
  return nullptr;
}

}  // namespace

std::unique_ptr<AnyIntegrator> make_integrator(std::string_view name, const DaeView& system,
                                               const IntegratorSettings& settings) {
  const IntegratorEntry& e = integrator_entry(name);
  if (!settings.method.empty() && !find_method(e, settings.method)) {
    std::string allowed;
    for (const IntegratorMethod& m : e.methods) allowed += (allowed.empty() ? "\"" : ", \"") + m.name + "\"";
    throw std::invalid_argument("integrator \"" + e.name + "\" has no method \"" + settings.method + "\"" +
                                (allowed.empty() ? std::string(" (it has no methods)")
                                                 : " (allowed: " + allowed + ")"));
  }
  const Factory make = factory_of(e.name);
  if (!make) throw std::logic_error("integrator \"" + e.name + "\" is catalogued but has no factory");
  return make(system, settings);
}

}  // namespace smasim::solver
