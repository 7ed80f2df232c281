#pragma once
/// The bias-spring SMA actuator (paper Fig. 1 and Eq. 2, MODEL.md
/// §1.1–1.3, §1.6) as an index-1 hybrid DAE, y = (q, q', T, σ, ξ) — with
/// Brinson's law (q, q', T, σ, ξ, ξ_S) and its Eq. B1 (models/README.md) —, with the
/// load the parameters choose (models/load.h): the rotary pulley of the
/// paper (q = θ, the name the class keeps), a linear slider against a bias
/// spring or a dead weight (q = x [m]).
///
/// `WireActuator` holds the immutable physics: the closed forms of §1.6
/// as functions of the continuous state and the kinetics state.
/// `ActuatorDae` is one run's hybrid system: the plant, the thermal drive
/// and its input, and the discrete state that events change. It offers the
/// members a solver needs (residual, Jacobian, indicators, event handling)
/// without knowing of any solver.

#include <memory>
#include <optional>
#include <stdexcept>
#include <span>
#include <string>
#include <vector>

#include "models/brinson_kinetics.h"
#include "models/event_indicators.h"
#include "models/input_profile.h"
#include "models/kinetics.h"
#include "models/load.h"
#include "models/parameters.h"
#include "models/process_change.h"
#include "models/state_bounds.h"

namespace smasim::models {

/// SUNDIALS' split of a user-function result: 0 ok, > 0 recoverable (the
/// solver may retry with a smaller step), < 0 fatal.
enum class EvaluationStatus : int { ok = 0, recoverable = 1, fatal = -1 };

/// σ and ξ from (θ, T) and the kinetics state (MODEL.md §1.6), with the
/// branch slope the rates need.
struct AlgebraicState {
  double sigma_mpa;
  double xi;
  double dxi_dtau;  ///< ξ_br'(τ) of the running process, 0 for none [1/°C]; Brinson: unused
  double xi_s = 0.0;  ///< Brinson only: the stress-induced part ξ_S
};

/// Time derivatives of the full state (MODEL.md §1.6 "Rates").
struct StateRates {
  double theta;      ///< θ' = ω [rad/s]
  double omega;      ///< ω' [rad/s²]
  double temperature;///< T' [°C/s]
  double sigma;      ///< σ' [MPa/s]
  double xi;         ///< ξ' [1/s]
  double xi_s = 0.0; ///< Brinson only: ξ_S' [1/s]
};

/// Where an actuator run starts, which is also the state the constitutive
/// law (MODEL.md §1.2) is written about: at rest, θ = ω = 0 and σ = σ_0,
/// at the initial temperature T_0 with the fraction ξ_0 that the initial
/// phase gives at (T_0, σ_0). θ = 0 is thus the initial equilibrium
/// whatever the phase; a wire that starts austenitic is ε_L shorter than a
/// martensitic one, and its stroke is measured from there.
struct ActuatorStart {
  std::optional<double> temperature_c;  ///< T_0 [°C]; unset: T_amb (a voltage drive starts at ambient)
  InitialPhase phase;
};

class WireActuator {
 public:
  WireActuator(const PlantParameters& p, KineticsVariant variant, const ActuatorStart& start = {});
  /// With a kinetics law built elsewhere (models/kinetics.h).
  WireActuator(const PlantParameters& p, std::shared_ptr<const Kinetics> kinetics,
                 const ActuatorStart& start = {});

  const PlantParameters& parameters() const { return p_; }
  const DerivedQuantities& derived() const { return d_; }
  const Kinetics& kinetics() const { return *kinetics_; }
  /// The load's coefficients (models/load.h); θ, ω below stand for its q, q'.
  const MechanicalLoad& load() const { return load_; }

  /// ε' = −G q'/L_w (MODEL.md §1.1, G = R for the pulley).
  double wire_strain_rate(double omega) const;
  /// T'_0 = (V²/R_e − h A_s (T − T_amb))/(m c_p): the heating rate without latent heat.
  double free_heating_rate(double temperature_c, double voltage) const;
  /// T'_0 at Joule power P [W]: (P − h A_s (T − T_amb))/(m c_p).
  double free_heating_rate_at_power(double temperature_c, double power_w) const;
  /// T_0, the initial temperature [°C].
  double initial_temperature_c() const { return initial_temperature_c_; }
  /// ξ_0 and the discrete state the first re-evaluation starts from.
  const InitialKinetics& initial_kinetics() const { return initial_; }
  /// σ of the constitutive law (paper Eq. 1) at (θ, T, ξ), relative to the
  /// initial state (T_0, ξ_0, σ_0) at θ = 0.
  double constitutive_stress(double theta, double temperature_c, double xi) const;

  /// Solves g(σ) = 0 of MODEL.md §1.6 by a bracketed Newton iteration
  /// (g' ≥ 1, so it converges from any start inside the bracket). Returns
  /// nothing if the inputs are not finite, or (Brinson) when the iteration
  /// ends with the residual above its tolerance.
  std::optional<AlgebraicState> solve_algebraic(double theta, double temperature_c,
                                                const KineticsState& k) const;

  /// The direction indicator s = T'_0 (C − Θ) − E ε' of a process constant C.
  double direction_indicator(double free_heating_rate, double strain_rate, double c) const;

  /// All rates at a consistent state. `free_heating_rate` is T'_0 (or T_p'
  /// under a prescribed temperature); `latent_heat_active` is false when the
  /// temperature is prescribed, so T' = T_p'.
  StateRates rates(double theta, double omega, const AlgebraicState& a, const KineticsState& k,
                   double free_heating_rate,
                   bool latent_heat_active) const;

  /// The seven indicators g1…g7 of MODEL.md §1.7 at (ω, T, σ) given T'_0.
  IndicatorValues indicators(double omega, double temperature_c, double sigma_mpa,
                             double free_heating_rate) const;

  // --- Brinson's law (fraction_count() = 2, models/README.md "Brinson") ---
  /// The Brinson law when the plant has it, else null.
  const BrinsonKinetics* brinson() const { return brinson_; }
  /// Eq. B1 at (θ, T, ξ, ξ_S) relative to the initial state, with partials.
  BrinsonStress brinson_stress(double theta, double temperature_c, double xi, double xi_s) const;
  /// The indicators of Brinson's set at (ω, T, σ, ξ) given T'_0: g1, g2, g5
  /// and g7 as above with E(ξ) in place of E, g8–g12 (event_indicators.h).
  IndicatorValues brinson_indicators(double omega, double temperature_c, double sigma_mpa,
                                     double xi, double free_heating_rate) const;
  /// All rates at a consistent state (θ, ω, T, σ, ξ, ξ_S): the algebraic
  /// block differentiated along the branch (models/README.md "Brinson").
  StateRates brinson_rates(double theta, double omega, double temperature_c, double sigma_mpa,
                           double xi, double xi_s, const KineticsState& k,
                           double free_heating_rate, bool latent_heat_active) const;

 private:
  PlantParameters p_;
  DerivedQuantities d_;
  MechanicalLoad load_;
  std::shared_ptr<const Kinetics> kinetics_;  ///< shared by copies of the plant (immutable)
  const BrinsonKinetics* brinson_ = nullptr;  ///< kinetics_ when it is Brinson's
  double initial_temperature_c_;
  InitialKinetics initial_;
  BrinsonReference brinson_reference_{};
  std::optional<AlgebraicState> solve_brinson(double theta, double temperature_c,
                                              const KineticsState& k) const;
};

/// How the wire is heated (MODEL.md §2).
enum class ThermalDrive {
  voltage,                 ///< V(t) heats the wire through the thermal model 1.3
  prescribed_temperature,  ///< T = T_p(t); the thermal equation is replaced
};

/// Indices into the DAE state vector: the mechanics and the thermal state,
/// then σ, then the kinetics' fractions (ξ; Brinson adds ξ_S after it,
/// models/kinetics.h). `size` is that of a one-fraction law.
namespace actuator_index {
inline constexpr std::size_t theta = 0, omega = 1, temperature = 2, sigma = 3, xi = 4;
inline constexpr std::size_t xi_s = 5;  ///< Brinson only
inline constexpr std::size_t size = 5;
}  // namespace actuator_index

/// θ, ω, T, σ and the law's fractions: 5, or 6 with Brinson.
inline std::size_t actuator_state_size(const Kinetics& k) { return 4 + k.fraction_count(); }


/// A run asked to start somewhere else than the state its plant was built
/// for (ActuatorStart): a wiring error, not bad input.
class InitialStateMismatch : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// The discrete state of an actuator run (Drake's context, its discrete
/// part): the kinetics' mode and memory and the input piece the current
/// segment holds. ActuatorDae's const functions of it are the model; the
/// re-evaluations return a new one (DiscreteTransition).
struct ActuatorDiscreteState {
  KineticsState kinetics;
  InputPiece piece;
};

class ActuatorDae {
 public:
  using DiscreteState = ActuatorDiscreteState;

  /// `electrical` says what a voltage drive's profile prescribes (V, I or a
  /// PWM duty cycle at mean power, models/input_profile.h); it is ignored
  /// under a prescribed temperature.
  ActuatorDae(const WireActuator& plant, ThermalDrive drive, InputProfile input,
              ElectricalInput electrical = {});
  /// Voltage drive whose input a sampled controller sets with hold_input()
  /// (closed loop, MODEL.md §2): segments keep the held piece.
  static ActuatorDae with_held_voltage(const WireActuator& plant);

  // --- what a solver uses (see solver/hybrid_system.h) ---
  std::size_t size() const { return size_; }
  /// 1 for θ, ω, T (differential), 0 for σ, ξ (and ξ_S) (algebraic).
  void differential_ids(std::span<double> ids) const;
  EvaluationStatus residual(double t, std::span<const double> y, std::span<const double> yp,
                            std::span<double> r) const {
    return residual(x_, t, y, yp, r);
  }
  /// Analytic dF/dy + cj dF/dy' (column-major), available when latent heat
  /// is off; with H > 0 the solver's difference quotients are used.
  bool provides_jacobian() const;
  EvaluationStatus jacobian(double t, double cj, std::span<const double> y,
                            std::span<const double> yp, std::span<double> jac) const {
    return jacobian(x_, t, cj, y, yp, jac);
  }
  std::size_t indicator_count() const { return active_indicators_.size(); }
  std::string indicator_name(std::size_t i) const;
  /// The kinetics' direction of indicator i (Kinetics::indicator_direction):
  /// the root finder passes over a crossing the other way (hybrid_system.h).
  int indicator_direction(std::size_t i) const {
    return plant_.kinetics().indicator_direction(active_indicators_.at(i));
  }
  EvaluationStatus indicators(double t, std::span<const double> y, std::span<const double> yp,
                              std::span<double> g) const {
    return indicators(x_, t, y, yp, g);
  }
  /// The row of the event log that begin_segment, handle_event and
  /// initial_state return for a process change (DiscreteUpdate::event); the
  /// driver keeps the log (solver/hybrid_driver.h).
  using EventRecord = ProcessChange;
  /// The consistent state at t0: rest at the plant's initial equilibrium
  /// (WireActuator::initial_kinetics, ActuatorStart), process selected
  /// (its change is the log's "start" row), input piece frozen. Throws
  /// InitialStateMismatch when a prescribed T_p(t0) differs from the
  /// plant's T_0.
  DiscreteUpdate initial_state(double t0, std::span<double> y, std::span<double> yp) {
    return apply(start(t0, y, yp));
  }
  /// At a sample or input breakpoint: freeze the input piece that starts at
  /// t, re-evaluate the process, restore consistency of y and y'.
  DiscreteUpdate begin_segment(double t, std::span<double> y, std::span<double> yp) {
    return apply(begin_segment(x_, t, y, yp));
  }
  /// At a located root: re-evaluate with the fired indicators counted as
  /// crossed (MODEL.md §1.7); y, y' are made consistent with the new state.
  DiscreteUpdate handle_event(double t, std::span<double> y, std::span<double> yp,
                              std::span<const int> root_directions) {
    return apply(handle_event(x_, t, y, yp, root_directions));
  }
  double next_breakpoint(double t) const { return input_.next_breakpoint(t); }
  /// The reduced ODE of MODEL.md §1.6 (x = θ, ω, T): given the differential
  /// components of y, fills σ, ξ by the algebraic solve and all of y'.
  /// Used by the ODE integrators (CVODE, Boost.Odeint).
  EvaluationStatus complete_state(double t, std::span<double> y, std::span<double> yp) const {
    return complete_state(x_, t, y, yp);
  }
  /// The first bound of the admissible region (models/state_bounds.h) that
  /// y violates, nullopt inside: the driver fails a run that leaves it.
  std::optional<std::string> violated_bound(double t, std::span<const double> y) const;

  // --- the model as const functions of an explicit discrete state ---
  // What solver::run_hybrid and solver::DaeAdapter call, with the state of
  // a solver::HybridContext (solver::HybridDaeWithExplicitState). The
  // members above are these applied to a discrete state the DAE holds
  // (x_), which a run through a context leaves alone; they remain for
  // callers that use the model without the driver.
  EvaluationStatus residual(const DiscreteState& x, double t, std::span<const double> y,
                            std::span<const double> yp, std::span<double> r) const;
  EvaluationStatus jacobian(const DiscreteState& x, double t, double cj,
                            std::span<const double> y, std::span<const double> yp,
                            std::span<double> jac) const;
  EvaluationStatus indicators(const DiscreteState& x, double t, std::span<const double> y,
                              std::span<const double> yp, std::span<double> g) const;
  EvaluationStatus complete_state(const DiscreteState& x, double t, std::span<double> y,
                                  std::span<double> yp) const;
  /// The initial state's y, y' and discrete state (see initial_state).
  DiscreteTransition<DiscreteState> start(double t0, std::span<double> y,
                                          std::span<double> yp) const;
  DiscreteTransition<DiscreteState> begin_segment(const DiscreteState& x, double t,
                                                  std::span<double> y, std::span<double> yp) const;
  DiscreteTransition<DiscreteState> handle_event(const DiscreteState& x, double t,
                                                 std::span<double> y, std::span<double> yp,
                                                 std::span<const int> root_directions) const;
  /// The voltage across the wire at t [V] in discrete state x (see below).
  double wire_voltage(const DiscreteState& x, double t) const;
  /// The input (V, I, duty cycle or T_p) at t in discrete state x.
  double input_value(const DiscreteState& x, double t) const { return x.piece.value(t); }
  /// The part of x the rows record (solver::NamesRecordedState).
  const KineticsState& discrete_state(const DiscreteState& x) const { return x.kinetics; }

  // --- what studies use ---
  const WireActuator& plant() const { return plant_; }
  ThermalDrive drive() const { return drive_; }
  const KineticsState& kinetics_state() const { return x_.kinetics; }
  /// The kinetics part of the discrete state, for recording rows.
  KineticsState discrete_state() const { return x_.kinetics; }
  /// The whole discrete state the DAE holds.
  const DiscreteState& state() const { return x_; }
  /// The input (V, I, duty cycle or T_p) at t on the current segment.
  double input_value(double t) const { return x_.piece.value(t); }
  /// The voltage across the wire at t [V] (RMS over a period for a PWM
  /// duty cycle at mean power: sqrt(d) V_s); a voltage drive only.
  double wire_voltage(double t) const { return wire_voltage(x_, t); }
  /// Replaces the held input piece (closed loop: the inner loop's voltage,
  /// constant until the next sample). Takes effect at the next
  /// begin_segment, which the driver calls right after its sample hook.
  void hold_input(const InputPiece& piece) { held_piece_ = piece; }

 private:
  double free_heating_rate(const InputPiece& piece, double t, double temperature_c) const;
  double joule_power(const InputPiece& piece, double t) const;
  DiscreteTransition<DiscreteState> reevaluate(const DiscreteState& x, double t,
                                               std::span<double> y, std::span<double> yp,
                                               std::span<const Crossing> fired,
                                               std::string cause) const;
  void consistent_rates(const DiscreteState& x, double t, std::span<const double> y,
                        std::span<double> yp) const;
  /// Stores the transition's state; returns its update.
  DiscreteUpdate apply(DiscreteTransition<DiscreteState> transition);

  const WireActuator& plant_;
  StateBounds bounds_;
  ThermalDrive drive_;
  InputProfile input_;
  ElectricalInput electrical_;
  std::optional<InputPiece> held_piece_;  ///< set in closed loop; overrides input_
  DiscreteState x_;  ///< the discrete state the member interface runs on
  std::vector<IndicatorId> active_indicators_;
  std::size_t size_;
  IndicatorValues all_indicators(const InputPiece& piece, double t, std::span<const double> y) const;
};

}  // namespace smasim::models
