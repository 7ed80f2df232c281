#pragma once
/// The one registry of smasim's integrators: name → capabilities and a
/// factory, so that scenarios (simulation/integrator_choice.h), the solver
/// study and the standard-problem study all choose an integrator the same
/// way, and a name nobody knows is an error that lists the known ones
/// (STYLE.md §12). Adding an integrator: its own .h/.cpp, one entry in
/// integrator_registry.cpp, its tests.
///
///   auto integrator = make_integrator("cvode", view, settings);   // AnyIntegrator
///   run_hybrid(system, *integrator, options, observe);
///
/// `AnyIntegrator` is the type-erased face of the `Integrator` concept
/// (hybrid_driver.h): one virtual call per `advance`, which is per output
/// row or event, never per step or evaluation (measured: no visible cost,
/// see the registry's tests and the note).

#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "solver/hidden_crossing.h"
#include "solver/hybrid_system.h"
#include "solver/integrator_statistics.h"
#include "solver/step_result.h"

namespace smasim::solver {

/// What an integrator integrates: the DAE F(t, y, y') = 0 itself, or the
/// reduced ODE x' = f(t, x) of a HybridOde (reduced_ode.h).
enum class IntegratorForm { dae, reduced_ode };

struct IntegratorCapabilities {
  bool implicit = false;        ///< solves a nonlinear system per step (stiff problems)
  bool uses_jacobian = false;   ///< builds a Jacobian (analytic when the system offers one)
  bool fixed_step = false;      ///< steps by `fixed_step`, not by tolerances
  /// A fixed-step method's right-hand-side evaluations per step, at least
  /// (rk4: 4): what a scenario's work limit is checked against before a run.
  int evaluations_per_step = 0;
  IntegratorForm form = IntegratorForm::reduced_ode;
  /// The event search passes over crossings against the system's declared
  /// directions (hybrid_system.h, IDASetRootDirection's convention: ida,
  /// cvode, arkode); the Odeint integrators locate every sign change.
  bool root_directions = false;
  /// Has its own check for a pair of sign changes inside one step
  /// (hidden_crossing.h), with this default.
  std::optional<DoubleCrossingCheck> double_crossings_default;
};

/// The options of any integrator; each reads those it uses (the entry's
/// `options` says which).
struct IntegratorSettings {
  double relative_tolerance = 1e-8;
  /// One value for all, or one per component of y (reduced-ODE integrators
  /// also take one per differential component).
  std::vector<double> absolute_tolerances = {1e-10};
  long max_steps_per_call = 50000;  ///< steps between two outputs
  double max_step = 0.0;            ///< 0: no limit [s]
  double fixed_step = 0.05;         ///< the step h of a fixed-step method [s]
  /// Unset: the integrator's default (IntegratorCapabilities).
  std::optional<DoubleCrossingCheck> double_crossings;
  /// One of the entry's `methods`; empty: its first.
  std::string method;
  /// An IMEX split (arkode "imex"): the positions in y of the differential
  /// components whose right-hand side is treated implicitly.
  std::vector<std::size_t> implicit_components;
};

/// The Integrator concept (hybrid_driver.h) behind one virtual interface.
class AnyIntegrator {
 public:
  virtual ~AnyIntegrator() = default;
  virtual std::string_view name() const = 0;
  virtual void reinitialize(double t, std::span<const double> y, std::span<const double> yp) = 0;
  /// hybrid_driver.h's Resumable; reinitialize for an integrator without it.
  virtual void resume(double t, std::span<const double> y, std::span<const double> yp) = 0;
  virtual StepResult advance(double t_out, double t_stop) = 0;
  virtual std::span<const double> y() const = 0;
  virtual std::span<const double> yp() const = 0;
  virtual IntegratorStatistics statistics() const = 0;
};

/// A concrete integrator as an AnyIntegrator (one level deep, STYLE.md §3).
template <class I>
class IntegratorModel final : public AnyIntegrator {
 public:
  template <class... Args>
  explicit IntegratorModel(Args&&... args) : integrator_(std::forward<Args>(args)...) {}
  std::string_view name() const override { return I::name(); }
  void reinitialize(double t, std::span<const double> y, std::span<const double> yp) override {
    integrator_.reinitialize(t, y, yp);
  }
  void resume(double t, std::span<const double> y, std::span<const double> yp) override {
    if constexpr (requires { integrator_.resume(t, y, yp); })
      integrator_.resume(t, y, yp);
    else
      integrator_.reinitialize(t, y, yp);
  }
  StepResult advance(double t_out, double t_stop) override { return integrator_.advance(t_out, t_stop); }
  std::span<const double> y() const override { return integrator_.y(); }
  std::span<const double> yp() const override { return integrator_.yp(); }
  IntegratorStatistics statistics() const override { return integrator_.statistics(); }
  I& get() { return integrator_; }

 private:
  I integrator_;
};

/// One method of an integrator that has several (arkode's ERK, DIRK, IMEX).
struct IntegratorMethod {
  std::string name;
  IntegratorCapabilities capabilities;
  /// Needs IntegratorSettings::implicit_components (an IMEX split).
  bool needs_split = false;
};

struct IntegratorEntry {
  std::string name;
  std::string summary;  ///< one line, for help texts and the note
  IntegratorCapabilities capabilities;  ///< of the default method
  /// The allowed values of IntegratorSettings::method, default first; empty:
  /// the integrator has none.
  std::vector<IntegratorMethod> methods;
  /// The IntegratorSettings it reads, in words (documentation).
  std::string options;
};

/// The catalogue (integrator_catalog.cpp, no solver library behind it) and
/// make_integrator (integrator_registry.cpp, every integrator behind it).
/// Every integrator, in the order studies show them.
const std::vector<IntegratorEntry>& integrator_registry();
/// The names in registry order.
std::vector<std::string> integrator_names();
/// "\"ida\", \"cvode\", …" for messages.
std::string integrator_name_list();
/// nullptr for an unknown name.
const IntegratorEntry* find_integrator(std::string_view name);
/// The entry, or std::invalid_argument("integrator \"x\" is not known (known: …)").
const IntegratorEntry& integrator_entry(std::string_view name);
/// The method of `e` named `method`, or nullptr.
const IntegratorMethod* find_method(const IntegratorEntry& e, std::string_view method);
/// An integrator and one of its methods, as studies label it: "cvode",
/// "arkode-dirk" (name, '-', method; names hold no '-').
struct IntegratorChoice {
  std::string name;
  std::string method;  ///< empty: the default (or none)
};
/// "name" → {name, ""}, "name-method" → {name, method}; no check of either.
IntegratorChoice parse_integrator_label(std::string_view label);
/// The capabilities of a choice (its method's, when it names one), and
/// whether it needs a declared IMEX split. Throws like integrator_entry.
IntegratorCapabilities capabilities_of(const IntegratorChoice& choice);
bool needs_split(const IntegratorChoice& choice);
/// Every integrator, and every method of those that have several, as
/// labels in registry order: what the studies sweep.
std::vector<std::string> integrator_labels();

/// Builds `name` on `system` (which must outlive it). Throws
/// std::invalid_argument for an unknown name or a method the entry does not
/// offer, SolverSetupError for bad settings.
std::unique_ptr<AnyIntegrator> make_integrator(std::string_view name, const DaeView& system,
                                               const IntegratorSettings& settings);

}  // namespace smasim::solver
