#pragma once
/// Hidden crossings: an indicator that changes sign twice inside one step
/// has the same sign at both step ends, so a root finder that looks only
/// at the ends (SUNDIALS' and the Odeint integrators' sign-change rule)
/// never sees the pair (a band edge touched and left within one step:
/// data/scenarios/adversarial/double_crossing_in_one_step.toml). What gives
/// it away is the slope: g moves towards 0 at the start of the step and
/// away from it at the end, so g has an extremum on its near side of 0
/// inside the step (Shampine & Thompson's "event location" check for
/// one-step methods). The integrators then look for the closest approach
/// to 0 on their step polynomial; if g reached 0 or the other side there,
/// the earlier of the pair is located like any other root.
///
/// Limitation, documented where it is used: a step holding a maximum and a
/// minimum (g' of one sign at both ends) is not checked.

#include <functional>
#include <string_view>

namespace smasim::solver {

/// What an integrator does about a step with a suspected hidden pair.
enum class DoubleCrossingCheck {
  locate,  ///< find the closest approach and, if g crossed, return the first root
  warn,    ///< find it, and if g crossed, only report a warning (the paper's RK4 misses it)
  off,     ///< look at the step ends only
};

std::string_view to_string(DoubleCrossingCheck check);

/// Whether g, with values g_a, g_b and slopes dg_a, dg_b at the ends of a
/// step, may hide a pair: both ends non-zero on one side, moving towards 0
/// at the start and away from it at the end.
bool may_hide_crossing(double g_a, double dg_a, double g_b, double dg_b);

struct ClosestApproach {
  bool crossed = false;  ///< g reached 0 or the other side
  double offset = 0.0;   ///< from the step start: where it crossed, or the closest approach [s]
  double value = 0.0;    ///< g there
  int evaluations = 0;
};

/// The closest approach of g to 0 over offsets (0, span) from the step
/// start, where g is on the side `side` (+1 or −1) at both ends: Brent's
/// minimisation (Boost.Math brent_find_minima) of side·g, stopped as soon
/// as an evaluation finds g at 0 or beyond. g_at_offset may throw; the
/// exception passes through.
ClosestApproach closest_approach(const std::function<double(double)>& g_at_offset, double span,
                                 int side);

}  // namespace smasim::solver
