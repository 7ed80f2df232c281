#pragma once
/// What a hybrid system must offer to be integrated by smasim's solvers.
///
/// `solver/` knows nothing of SMAs (ARCHITECTURE.md): any type with these
/// members is a hybrid DAE. The continuous part is an implicit system
/// F(t, y, y') = 0 with declared differential components; the discrete part
/// changes only in `begin_segment` (at samples and input breakpoints) and in
/// `handle_event` (at a located sign change of an indicator). Both may
/// rewrite y and y' to restore consistency; the integrator is then
/// re-initialised. Both return an update: whether the discrete state
/// changed (`discrete_changed`: the integrator must restart), whether its
/// mode did (`mode_changed`: an event, with before/after rows, counted by
/// the chattering guard) and, optionally, the event's record (see
/// ModeChangeRecord) and a failure.
///
/// The discrete state takes one of two forms: the system holds it and
/// changes it in place (HybridDaeWithHeldState), or it is an explicit
/// value S::DiscreteState, a const argument of every function, which the
/// driver owns in a HybridContext and replaces with what the re-evaluations
/// return (HybridDaeWithExplicitState; the SMA DAEs).
///
/// User functions return anything `static_cast<int>` turns into SUNDIALS'
/// convention: 0 ok, > 0 recoverable (retry with a smaller step), < 0 fatal.

#include <concepts>
#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace smasim::solver {

/// What every hybrid DAE offers, whichever form its discrete state takes.
template <class S>
concept HybridDaeShape = requires(const S& cs, double t, std::span<double> out, std::size_t i) {
  { cs.size() } -> std::convertible_to<std::size_t>;
  cs.differential_ids(out);
  { cs.provides_jacobian() } -> std::convertible_to<bool>;
  { cs.indicator_count() } -> std::convertible_to<std::size_t>;
  { cs.indicator_name(i) } -> std::convertible_to<std::string>;
  { cs.next_breakpoint(t) } -> std::convertible_to<double>;
};

/// A hybrid DAE that holds its discrete state: the continuous functions
/// read it, the re-evaluations change it in place.
template <class S>
concept HybridDaeWithHeldState =
    HybridDaeShape<S> &&
    requires(S& s, const S& cs, double t, double cj, std::span<const double> y,
             std::span<const double> yp, std::span<double> out, std::span<double> y_mut,
             std::span<double> yp_mut, std::span<const int> root_directions) {
      static_cast<int>(cs.residual(t, y, yp, out));
      /// Column-major dF/dy + cj dF/dy', size()² entries.
      static_cast<int>(cs.jacobian(t, cj, y, yp, out));
      static_cast<int>(cs.indicators(t, y, yp, out));
      /// May return an update too (void is fine): its event, if any, is the
      /// log's first row.
      s.initial_state(t, y_mut, yp_mut);
      { s.begin_segment(t, y_mut, yp_mut).discrete_changed } -> std::convertible_to<bool>;
      { s.begin_segment(t, y_mut, yp_mut).mode_changed } -> std::convertible_to<bool>;
      { s.handle_event(t, y_mut, yp_mut, root_directions).discrete_changed } -> std::convertible_to<bool>;
      { s.handle_event(t, y_mut, yp_mut, root_directions).mode_changed } -> std::convertible_to<bool>;
      /// A copy of the discrete state, for recording rows.
      { cs.discrete_state() } -> std::copy_constructible;
    };

/// A hybrid DAE whose discrete state is an explicit value `S::DiscreteState`
/// (Drake: the context's discrete state) that the caller holds in a
/// HybridContext: the continuous functions are const functions of it, and
/// the re-evaluations return a transition, `.update` (as above) and
/// `.state`, the discrete state after it, which the driver stores:
///   start(t0, y, y')                      the consistent initial state
///   begin_segment(x, t, y, y')            at samples and input breakpoints
///   handle_event(x, t, y, y', fired)      at a located root
template <class S>
concept HybridDaeWithExplicitState =
    HybridDaeShape<S> && requires { typename S::DiscreteState; } &&
    std::copy_constructible<typename S::DiscreteState> &&
    requires(const S& cs, const typename S::DiscreteState& x, double t, double cj,
             std::span<const double> y, std::span<const double> yp, std::span<double> out,
             std::span<double> y_mut, std::span<double> yp_mut,
             std::span<const int> root_directions) {
      static_cast<int>(cs.residual(x, t, y, yp, out));
      static_cast<int>(cs.jacobian(x, t, cj, y, yp, out));
      static_cast<int>(cs.indicators(x, t, y, yp, out));
      { cs.start(t, y_mut, yp_mut).state } -> std::convertible_to<typename S::DiscreteState>;
      { cs.start(t, y_mut, yp_mut).update.mode_changed } -> std::convertible_to<bool>;
      { cs.begin_segment(x, t, y_mut, yp_mut).state } -> std::convertible_to<typename S::DiscreteState>;
      { cs.begin_segment(x, t, y_mut, yp_mut).update.discrete_changed } -> std::convertible_to<bool>;
      { cs.begin_segment(x, t, y_mut, yp_mut).update.mode_changed } -> std::convertible_to<bool>;
      { cs.handle_event(x, t, y_mut, yp_mut, root_directions).state } -> std::convertible_to<typename S::DiscreteState>;
      { cs.handle_event(x, t, y_mut, yp_mut, root_directions).update.discrete_changed } -> std::convertible_to<bool>;
      { cs.handle_event(x, t, y_mut, yp_mut, root_directions).update.mode_changed } -> std::convertible_to<bool>;
    };

template <class S>
concept HybridDae = HybridDaeWithHeldState<S> || HybridDaeWithExplicitState<S>;

/// Optional, with an explicit discrete state: `discrete_state(x)`, the part
/// of x the rows record (the observer gets it; without it, x itself).
template <class S>
concept NamesRecordedState = HybridDaeWithExplicitState<S> &&
    requires(const S& cs, const typename S::DiscreteState& x) {
      { cs.discrete_state(x) } -> std::copy_constructible;
    };

/// The discrete state of one run of S, which the hybrid driver owns
/// (run_hybrid writes what start, begin_segment and handle_event return)
/// and the integrator's view (DaeAdapter) reads. For a system that holds
/// its own discrete state it is empty. Build it before the adapter and
/// give the same one to run_hybrid.
template <class S>
struct HybridContext {};
template <class S>
  requires HybridDaeWithExplicitState<S>
struct HybridContext<S> {
  typename S::DiscreteState x{};
};

/// Optional: a system that declares the region of states its model allows
/// (bounds on temperature, stress, position, …): `violated_bound(t, y)`
/// describes the first bound y violates, nullopt inside. The driver checks
/// it (and finiteness, for every system) after every advance, every event
/// and every segment start, and fails the run as diverged outside.
///
/// Optional too: the update `begin_segment` and `handle_event` return may
/// carry `failure`, a string, non-empty when the system could not restore a
/// consistent state (an algebraic solve that failed); the driver then fails
/// the run with it instead of integrating on.
template <class S>
concept DeclaresStateBounds = requires(const S& cs, double t, std::span<const double> y) {
  { cs.violated_bound(t, y) } -> std::convertible_to<std::optional<std::string>>;
};

/// Optional: a system that declares the direction of each indicator's
/// crossings that can change its discrete state (Drake's witness
/// functions, SUNDIALS' IDASetRootDirection): `indicator_direction(i)` is
/// +1 (only rising crossings matter), −1 (only falling) or 0 (both). The
/// event location passes over a crossing of the other direction (no stop,
/// no re-initialisation), so the system must guarantee that such a
/// crossing changes nothing: its next re-evaluation (at the next located
/// event or segment start) reads the indicators' current signs, not a
/// history of crossings. A system without it: every crossing stops.
template <class S>
concept DeclaresIndicatorDirections = requires(const S& cs, std::size_t i) {
  { cs.indicator_direction(i) } -> std::convertible_to<int>;
};

/// The record of one mode change in a run's event log, which the driver
/// keeps (solver/hybrid_driver.h, HybridResult::events). A system names its
/// own record type `S::EventRecord` (time, cause, mode before and after and
/// whatever the system wants logged with them: models::ProcessChange) and
/// returns it in its updates as `event`, a std::optional<EventRecord> set
/// when the mode changed. `undoes(previous)` says whether this change takes
/// `previous` back (mode back to what it was, state continuous): the
/// driver then drops both rows when they are at the same instant.
template <class R>
concept ModeChangeRecord = std::copy_constructible<R> && requires(const R& r, const R& previous) {
  { r.t } -> std::convertible_to<double>;
  { r.undoes(previous) } -> std::convertible_to<bool>;
};

/// The record the driver logs for a system that names none: when, and
/// what caused it (the indicators that fired, "sample", "breakpoint" or
/// "start"). Such a change never counts as undone.
struct ModeChange {
  double t = 0.0;
  std::string cause;
  bool undoes(const ModeChange&) const { return false; }
};

template <class S>
struct EventRecordOf {
  using type = ModeChange;
};
template <class S>
  requires requires { typename S::EventRecord; }
struct EventRecordOf<S> {
  using type = typename S::EventRecord;
};
/// S::EventRecord, or ModeChange for a system without one.
template <class S>
using event_record_t = typename EventRecordOf<S>::type;

/// A hybrid DAE whose algebraic components follow from the differential
/// ones in closed form: the reduced ODE x' = f(t, x), x = the components
/// with differential id 1, that ODE integrators (CVODE, Boost.Odeint)
/// integrate. `complete_state(t, y, y')` (`complete_state(x, t, y, y')`
/// with an explicit discrete state x) reads the differential
/// components of y, fills the algebraic ones and all of y'.
template <class S>
concept HybridOde =
    HybridDae<S> &&
    (requires(const S& cs, double t, std::span<double> y, std::span<double> yp) {
      static_cast<int>(cs.complete_state(t, y, yp));
    } || (HybridDaeWithExplicitState<S> &&
          requires(const S& cs, const typename S::DiscreteState& x, double t, std::span<double> y,
                   std::span<double> yp) { static_cast<int>(cs.complete_state(x, t, y, yp)); }));

/// The continuous part of a hybrid DAE seen through one virtual interface,
/// so that integrators can live in .cpp files and hand SUNDIALS a plain
/// `void*`. One level deep on purpose (STYLE.md §3).
class DaeView {
 public:
  virtual ~DaeView() = default;
  virtual std::size_t size() const = 0;
  virtual void differential_ids(std::span<double> ids) const = 0;
  virtual int residual(double t, std::span<const double> y, std::span<const double> yp,
                       std::span<double> r) const = 0;
  virtual bool provides_jacobian() const = 0;
  virtual int jacobian(double t, double cj, std::span<const double> y,
                       std::span<const double> yp, std::span<double> jac) const = 0;
  virtual std::size_t indicator_count() const = 0;
  virtual std::string indicator_name(std::size_t i) const = 0;
  /// +1, −1 or 0 (DeclaresIndicatorDirections); 0 for a system that
  /// declares none.
  virtual int indicator_direction(std::size_t i) const = 0;
  virtual int indicators(double t, std::span<const double> y, std::span<const double> yp,
                         std::span<double> g) const = 0;
  /// The reduced ODE (see HybridOde); −1 when the system offers none.
  virtual int complete_state(double t, std::span<double> y, std::span<double> yp) const = 0;
  /// Whether complete_state is the system's (HybridOde).
  virtual bool has_reduced_ode() const = 0;
};

/// The declared directions of every indicator of `system`, in the form
/// EventLocationOptions::root_directions takes (all 0: none declared).
inline std::vector<int> indicator_directions(const DaeView& system) {
  std::vector<int> d(system.indicator_count(), 0);
  for (std::size_t i = 0; i < d.size(); ++i) d[i] = system.indicator_direction(i);
  return d;
}

/// The integrators' view of `system` in the discrete state of `context`
/// (HybridContext: the one run_hybrid updates; both must outlive the view).
/// A system that holds its own discrete state needs no context.
template <HybridDae S>
class DaeAdapter final : public DaeView {
 public:
  DaeAdapter(const S& system, const HybridContext<S>& context) : s_(system), ctx_(&context) {}
  explicit DaeAdapter(const S& system)
    requires(!HybridDaeWithExplicitState<S>)
      : s_(system) {}
  std::size_t size() const override { return s_.size(); }
  void differential_ids(std::span<double> ids) const override { s_.differential_ids(ids); }
  int residual(double t, std::span<const double> y, std::span<const double> yp,
               std::span<double> r) const override {
    if constexpr (HybridDaeWithExplicitState<S>)
      return static_cast<int>(s_.residual(ctx_->x, t, y, yp, r));
    else
      return static_cast<int>(s_.residual(t, y, yp, r));
  }
  bool provides_jacobian() const override { return s_.provides_jacobian(); }
  int jacobian(double t, double cj, std::span<const double> y, std::span<const double> yp,
               std::span<double> jac) const override {
    if constexpr (HybridDaeWithExplicitState<S>)
      return static_cast<int>(s_.jacobian(ctx_->x, t, cj, y, yp, jac));
    else
      return static_cast<int>(s_.jacobian(t, cj, y, yp, jac));
  }
  std::size_t indicator_count() const override { return s_.indicator_count(); }
  std::string indicator_name(std::size_t i) const override { return s_.indicator_name(i); }
  int indicator_direction(std::size_t i) const override {
    if constexpr (DeclaresIndicatorDirections<S>) return static_cast<int>(s_.indicator_direction(i));
    return 0;
  }
  int indicators(double t, std::span<const double> y, std::span<const double> yp,
                 std::span<double> g) const override {
    if constexpr (HybridDaeWithExplicitState<S>)
      return static_cast<int>(s_.indicators(ctx_->x, t, y, yp, g));
    else
      return static_cast<int>(s_.indicators(t, y, yp, g));
  }
  int complete_state(double t, std::span<double> y, std::span<double> yp) const override {
    if constexpr (HybridOde<S>) {
      if constexpr (HybridDaeWithExplicitState<S>)
        return static_cast<int>(s_.complete_state(ctx_->x, t, y, yp));
      else
        return static_cast<int>(s_.complete_state(t, y, yp));
    }
    return -1;
  }
  bool has_reduced_ode() const override { return HybridOde<S>; }

 private:
  const S& s_;
  const HybridContext<S>* ctx_ = nullptr;  ///< null: S holds its discrete state
};

}  // namespace smasim::solver
