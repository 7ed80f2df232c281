#pragma once
/// A material point with prescribed temperature and stress histories and
/// no mechanics (MODEL.md §2 "Material point"): isobaric and other
/// constitutive tests, and regression against measured wire data.
/// State y = (T, σ, ξ), with Brinson's law (T, σ, ξ, ξ_S): T and σ follow their prescribed rates exactly
/// (piecewise constant, so every integrator reproduces them), ξ is
/// algebraic, ξ = ξ_br(τ) (MODEL.md §1.4).

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "models/brinson_kinetics.h"
#include "models/event_indicators.h"
#include "models/input_profile.h"
#include "models/kinetics.h"
#include "models/parameters.h"
#include "models/process_change.h"
#include "models/wire_actuator.h"
#include "models/state_bounds.h"

namespace smasim::models {

namespace material_point_index {
inline constexpr std::size_t temperature = 0, sigma = 1, xi = 2;
inline constexpr std::size_t xi_s = 3;  ///< Brinson only: ξ_S
inline constexpr std::size_t size = 3;  ///< of a one-fraction law
}  // namespace material_point_index

/// T, σ and the law's fractions: 3, or 4 with Brinson (ξ, ξ_S).
inline std::size_t material_point_state_size(const Kinetics& k) { return 2 + k.fraction_count(); }

/// The discrete state of a material-point run (Drake's context, its
/// discrete part): the kinetics' mode and memory and the pieces of the two
/// prescribed histories the current segment holds.
struct MaterialPointDiscreteState {
  KineticsState kinetics;
  InputPiece temperature;
  InputPiece sigma;
};

class MaterialPointDae {
 public:
  using DiscreteState = MaterialPointDiscreteState;

  /// `initial_phase` gives ξ and the kinetics history at (T(t0), σ(t0))
  /// (LiangKinetics::initial_kinetics).
  MaterialPointDae(const PlantParameters& p, KineticsVariant variant, InputProfile temperature_c,
                   InputProfile sigma_mpa, InitialPhase initial_phase = {});
  /// With a kinetics law built elsewhere (models/kinetics.h).
  MaterialPointDae(const PlantParameters& p, std::shared_ptr<const Kinetics> kinetics,
                   InputProfile temperature_c, InputProfile sigma_mpa,
                   InitialPhase initial_phase = {});

  std::size_t size() const { return size_; }
  void differential_ids(std::span<double> ids) const;
  EvaluationStatus residual(double t, std::span<const double> y, std::span<const double> yp,
                            std::span<double> r) const {
    return residual(x_, t, y, yp, r);
  }
  bool provides_jacobian() const { return true; }
  EvaluationStatus jacobian(double t, double cj, std::span<const double> y,
                            std::span<const double> yp, std::span<double> jac) const {
    return jacobian(x_, t, cj, y, yp, jac);
  }
  /// Only the kinetics' band edges (g1…g4 for Liang): with prescribed
  /// histories the direction indicators τ_A' = T' − σ'/C_A,
  /// τ_M' = T' − σ'/C_M and T' are constant on a segment and change only at
  /// breakpoints.
  std::size_t indicator_count() const { return active_indicators_.size(); }
  std::string indicator_name(std::size_t i) const;
  /// The kinetics' direction of indicator i (Kinetics::indicator_direction):
  /// the root finder passes over a crossing the other way (hybrid_system.h).
  int indicator_direction(std::size_t i) const {
    return kinetics_->indicator_direction(active_indicators_.at(i));
  }
  EvaluationStatus indicators(double t, std::span<const double> y, std::span<const double> yp,
                              std::span<double> g) const {
    return indicators(x_, t, y, yp, g);
  }
  /// The row of the event log a process change returns (as ActuatorDae's).
  using EventRecord = ProcessChange;
  /// The state at t0 and its "start" re-evaluation (as ActuatorDae's).
  DiscreteUpdate initial_state(double t0, std::span<double> y, std::span<double> yp);
  DiscreteUpdate begin_segment(double t, std::span<double> y, std::span<double> yp) {
    return apply(begin_segment(x_, t, y, yp));
  }
  DiscreteUpdate handle_event(double t, std::span<double> y, std::span<double> yp,
                              std::span<const int> root_directions) {
    return apply(handle_event(x_, t, y, yp, root_directions));
  }
  double next_breakpoint(double t) const;
  /// ODE form: given T and σ in y, fills ξ = ξ_br(τ) and all of y'.
  EvaluationStatus complete_state(double t, std::span<double> y, std::span<double> yp) const {
    return complete_state(x_, t, y, yp);
  }
  /// The first bound of the admissible region (models/state_bounds.h,
  /// MaterialPointBounds) that y violates, nullopt inside.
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
  DiscreteTransition<DiscreteState> start(double t0, std::span<double> y,
                                          std::span<double> yp) const;
  DiscreteTransition<DiscreteState> begin_segment(const DiscreteState& x, double t,
                                                  std::span<double> y, std::span<double> yp) const;
  DiscreteTransition<DiscreteState> handle_event(const DiscreteState& x, double t,
                                                 std::span<double> y, std::span<double> yp,
                                                 std::span<const int> root_directions) const;

  const Kinetics& kinetics() const { return *kinetics_; }
  const KineticsState& kinetics_state() const { return x_.kinetics; }
  /// The kinetics part of the discrete state, for recording rows.
  KineticsState discrete_state() const { return x_.kinetics; }
  /// The part of x the rows record (solver::NamesRecordedState).
  const KineticsState& discrete_state(const DiscreteState& x) const { return x.kinetics; }
  /// The whole discrete state the DAE holds.
  const DiscreteState& state() const { return x_; }
  /// The initial ξ and kinetics state of the last initial_state().
  const InitialKinetics& initial_kinetics() const { return initial_; }
  /// The initial ξ and kinetics state that start(t0) begins from.
  InitialKinetics initial_kinetics_at(double t0) const;
  /// Strain of the constitutive law (paper Eq. 1) relative to the fixed
  /// reference state (σ_0, T_amb, ξ = 1) of MODEL.md §1.2, ε_0 = 0, whatever
  /// the initial phase: strains of runs that start in different phases (and
  /// a strain offset fitted to measured data) stay on one scale.
  /// Brinson: Eq. B1 relative to the same reference (ξ = ξ_S = 1), with
  /// ξ_S of the branch of discrete state x at (T, σ).
  double strain(const DiscreteState& x, double temperature_c, double sigma_mpa, double xi) const;
  /// The same in the discrete state the DAE holds.
  double strain(double temperature_c, double sigma_mpa, double xi) const {
    return strain(x_, temperature_c, sigma_mpa, xi);
  }
  /// Brinson: the same with ξ_S given.
  double strain(double temperature_c, double sigma_mpa, double xi, double xi_s) const;

 private:
  IndicatorValues all_indicators(const DiscreteState& x, std::span<const double> y) const;
  DiscreteTransition<DiscreteState> reevaluate(const DiscreteState& x, double t,
                                               std::span<double> y, std::span<double> yp,
                                               std::span<const Crossing> fired,
                                               std::string cause) const;
  /// Stores the transition's state; returns its update.
  DiscreteUpdate apply(DiscreteTransition<DiscreteState> transition);

  PlantParameters p_;
  std::shared_ptr<const Kinetics> kinetics_;
  InputProfile temperature_;
  InputProfile sigma_;
  MaterialPointBounds bounds_;
  DiscreteState x_;  ///< the discrete state the member interface runs on
  InitialPhase initial_phase_;
  InitialKinetics initial_;
  std::vector<IndicatorId> active_indicators_;
  const BrinsonKinetics* brinson_ = nullptr;  ///< kinetics_ when it is Brinson's
  std::size_t size_;
};

}  // namespace smasim::models
