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
  return build<IdaIntegrator>(system, IdaOptions{.relative_tolerance = s.relative_tolerance,
                                                 .absolute_tolerances = s.absolute_tolerances,
                                                 .max_steps_per_call = s.max_steps_per_call,
                                                 .max_step = s.max_step});
}

std::unique_ptr<AnyIntegrator> make_cvode(const DaeView& system, const IntegratorSettings& s) {
  return build<CvodeIntegrator>(system, CvodeOptions{.relative_tolerance = s.relative_tolerance,
                                                     .absolute_tolerances = s.absolute_tolerances,
                                                     .max_steps_per_call = s.max_steps_per_call,
                                                     .max_step = s.max_step});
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
  return build<ArkodeIntegrator>(system, ArkodeOptions{.method = method,
                                                       .relative_tolerance = s.relative_tolerance,
                                                       .absolute_tolerances = s.absolute_tolerances,
                                                       .max_steps_per_call = s.max_steps_per_call,
                                                       .max_step = s.max_step,
                                                       .implicit_components = s.implicit_components});
}

}  // namespace

const std::vector<IntegratorEntry>& integrator_registry() {
  static const std::vector<IntegratorEntry> entries = {
      {.name = "ida",
       .summary = "SUNDIALS IDA: variable-order BDF on the DAE, analytic or difference-quotient Jacobian",
       .capabilities = {.implicit = true, .uses_jacobian = true, .fixed_step = false,
                        .form = IntegratorForm::dae, .root_directions = true},
       .methods = {},
       .options = "rtol, atol, max_steps, max_step",
       .make = &make_ida},
      {.name = "cvode",
       .summary = "SUNDIALS CVODE: variable-order BDF on the reduced ODE, difference-quotient Jacobian",
       .capabilities = {.implicit = true, .uses_jacobian = true, .fixed_step = false,
                        .form = IntegratorForm::reduced_ode, .root_directions = true},
       .methods = {},
       .options = "rtol, atol, max_steps, max_step",
       .make = &make_cvode},
      {.name = "dopri5",
       .summary = "Boost.Odeint Dormand-Prince 5(4), dense output, events on the interpolant",
       .capabilities = {.implicit = false, .uses_jacobian = false, .fixed_step = false,
                        .form = IntegratorForm::reduced_ode, .root_directions = false,
                        .double_crossings_default = DoubleCrossingCheck::locate},
       .methods = {},
       .options = "rtol, atol (one value), max_steps, double_crossings",
       .make = &make_dopri5},
      {.name = "rk4",
       .summary = "Boost.Odeint classical Runge-Kutta at a fixed step, the paper's event bisection",
       .capabilities = {.implicit = false, .uses_jacobian = false, .fixed_step = true,
                        .evaluations_per_step = 4, .form = IntegratorForm::reduced_ode,
                        .root_directions = false, .double_crossings_default = DoubleCrossingCheck::warn},
       .methods = {},
       .options = "step, double_crossings",
       .make = &make_rk4},
      {.name = "rosenbrock4",
       .summary = "Boost.Odeint Rosenbrock 4(3), linearly implicit, dense output, Jacobian of the reduced ODE",
       .capabilities = {.implicit = true, .uses_jacobian = true, .fixed_step = false,
                        .form = IntegratorForm::reduced_ode, .root_directions = false,
                        .double_crossings_default = DoubleCrossingCheck::locate},
       .methods = {},
       .options = "rtol, atol (one value), max_steps, double_crossings",
       .make = &make_rosenbrock4},
      {.name = "arkode",
       .summary = "SUNDIALS ARKODE ARKStep, order 4: adaptive ERK, DIRK (Newton, dense, reduced Jacobian) or IMEX",
       .capabilities = {.implicit = true, .uses_jacobian = true, .fixed_step = false,
                        .form = IntegratorForm::reduced_ode, .root_directions = true},
       .methods = {{.name = "dirk",
                    .capabilities = {.implicit = true, .uses_jacobian = true, .fixed_step = false,
                                     .form = IntegratorForm::reduced_ode, .root_directions = true}},
                   {.name = "erk",
                    .capabilities = {.implicit = false, .uses_jacobian = false, .fixed_step = false,
                                     .form = IntegratorForm::reduced_ode, .root_directions = true}},
                   {.name = "imex",
                    .capabilities = {.implicit = true, .uses_jacobian = true, .fixed_step = false,
                                     .form = IntegratorForm::reduced_ode, .root_directions = true},
                    .needs_split = true}},
       .options = "rtol, atol, max_steps, max_step, method (dirk, erk, imex)",
       .make = &make_arkode},
  };
  return entries;
}

std::vector<std::string> integrator_names() {
  std::vector<std::string> names;
  for (const IntegratorEntry& e : integrator_registry()) names.push_back(e.name);
  return names;
}

std::string integrator_name_list() {
  std::string list;
  for (const IntegratorEntry& e : integrator_registry()) list += (list.empty() ? "\"" : ", \"") + e.name + "\"";
  return list;
}

const IntegratorEntry* find_integrator(std::string_view name) {
  const auto& entries = integrator_registry();
  const auto it = std::find_if(entries.begin(), entries.end(),
                               [&](const IntegratorEntry& e) { return e.name == name; });
  return it == entries.end() ? nullptr : &*it;
}

const IntegratorEntry& integrator_entry(std::string_view name) {
  if (const IntegratorEntry* e = find_integrator(name)) return *e;
  throw std::invalid_argument("integrator \"" + std::string(name) + "\" is not known (known: " +
                              integrator_name_list() + ")");
}

namespace {
const IntegratorMethod* find_method(const IntegratorEntry& e, std::string_view method) {
  for (const IntegratorMethod& m : e.methods)
    if (m.name == method) return &m;
  return nullptr;
}
}  // namespace

IntegratorCapabilities capabilities_of(const IntegratorChoice& choice) {
  const IntegratorEntry& e = integrator_entry(choice.name);
  if (const IntegratorMethod* m = find_method(e, choice.method)) return m->capabilities;
  return e.capabilities;
}

bool needs_split(const IntegratorChoice& choice) {
  const IntegratorEntry& e = integrator_entry(choice.name);
  const IntegratorMethod* m = choice.method.empty() ? (e.methods.empty() ? nullptr : &e.methods.front())
                                                    : find_method(e, choice.method);
  return m && m->needs_split;
}

IntegratorChoice parse_integrator_label(std::string_view label) {
  const std::size_t dash = label.find('-');
  if (dash == std::string_view::npos) return {std::string(label), {}};
  return {std::string(label.substr(0, dash)), std::string(label.substr(dash + 1))};
}

std::vector<std::string> integrator_labels() {
  std::vector<std::string> labels;
  for (const IntegratorEntry& e : integrator_registry()) {
    if (e.methods.empty()) labels.push_back(e.name);
    for (const IntegratorMethod& m : e.methods) labels.push_back(e.name + "-" + m.name);
  }
  return labels;
}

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
  return e.make(system, settings);
}

}  // namespace smasim::solver
