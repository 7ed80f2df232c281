#include "solver/integrator_registry.h"

// The catalogue half of the registry: names, capabilities, methods and
// options, with no integrator behind them, so that a reader of settings
// (the scenario parser, its fuzz target) needs none of the solver
// libraries. The factories are in integrator_registry.cpp.

#include <algorithm>
#include <stdexcept>

namespace smasim::solver {

const std::vector<IntegratorEntry>& integrator_registry() {
  static const std::vector<IntegratorEntry> entries = {
      {.name = "ida",
       .summary = "SUNDIALS IDA: variable-order BDF on the DAE, analytic or difference-quotient Jacobian",
       .capabilities = {.implicit = true, .uses_jacobian = true, .fixed_step = false,
                        .form = IntegratorForm::dae, .root_directions = true,
                        .double_crossings_default = DoubleCrossingCheck::locate},
       .methods = {},
       .options = "rtol, atol, max_steps, max_step, double_crossings"},
      {.name = "cvode",
       .summary = "SUNDIALS CVODE: variable-order BDF on the reduced ODE, difference-quotient Jacobian",
       .capabilities = {.implicit = true, .uses_jacobian = true, .fixed_step = false,
                        .form = IntegratorForm::reduced_ode, .root_directions = true,
                        .double_crossings_default = DoubleCrossingCheck::locate},
       .methods = {},
       .options = "rtol, atol, max_steps, max_step, double_crossings"},
      {.name = "dopri5",
       .summary = "Boost.Odeint Dormand-Prince 5(4), dense output, events on the interpolant",
       .capabilities = {.implicit = false, .uses_jacobian = false, .fixed_step = false,
                        .form = IntegratorForm::reduced_ode, .root_directions = false,
                        .double_crossings_default = DoubleCrossingCheck::locate},
       .methods = {},
       .options = "rtol, atol (one value), max_steps, double_crossings"},
      {.name = "rk4",
       .summary = "Boost.Odeint classical Runge-Kutta at a fixed step, the paper's event bisection",
       .capabilities = {.implicit = false, .uses_jacobian = false, .fixed_step = true,
                        .evaluations_per_step = 4, .form = IntegratorForm::reduced_ode,
                        .root_directions = false, .double_crossings_default = DoubleCrossingCheck::warn},
       .methods = {},
       .options = "step, double_crossings"},
      {.name = "rosenbrock4",
       .summary = "Boost.Odeint Rosenbrock 4(3), linearly implicit, dense output, Jacobian of the reduced ODE",
       .capabilities = {.implicit = true, .uses_jacobian = true, .fixed_step = false,
                        .form = IntegratorForm::reduced_ode, .root_directions = false,
                        .double_crossings_default = DoubleCrossingCheck::locate},
       .methods = {},
       .options = "rtol, atol (one value), max_steps, double_crossings"},
      {.name = "arkode",
       .summary = "SUNDIALS ARKODE ARKStep, order 4: adaptive ERK, DIRK (Newton, dense, reduced Jacobian) or IMEX",
       .capabilities = {.implicit = true, .uses_jacobian = true, .fixed_step = false,
                        .form = IntegratorForm::reduced_ode, .root_directions = true,
                        .double_crossings_default = DoubleCrossingCheck::locate},
       .methods = {{.name = "dirk",
                    .capabilities = {.implicit = true, .uses_jacobian = true, .fixed_step = false,
                                     .form = IntegratorForm::reduced_ode, .root_directions = true,
                                     .double_crossings_default = DoubleCrossingCheck::locate}},
                   {.name = "erk",
                    .capabilities = {.implicit = false, .uses_jacobian = false, .fixed_step = false,
                                     .form = IntegratorForm::reduced_ode, .root_directions = true,
                                     .double_crossings_default = DoubleCrossingCheck::locate}},
                   {.name = "imex",
                    .capabilities = {.implicit = true, .uses_jacobian = true, .fixed_step = false,
                                     .form = IntegratorForm::reduced_ode, .root_directions = true,
                                     .double_crossings_default = DoubleCrossingCheck::locate},
                    .needs_split = true}},
       .options = "rtol, atol, max_steps, max_step, method (dirk, erk, imex), double_crossings"},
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

const IntegratorMethod* find_method(const IntegratorEntry& e, std::string_view method) {
  for (const IntegratorMethod& m : e.methods)
    if (m.name == method) return &m;
  return nullptr;
}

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

}  // namespace smasim::solver
