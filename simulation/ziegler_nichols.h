#pragma once
/// The Ziegler–Nichols ultimate-gain experiment done by simulation
/// (MODEL.md §3 `pid_zn`): a proportional-only loop on the plant, the gain
/// searched for the onset of sustained oscillation; K_u and P_u then give
/// the PID by the ultimate-gain rule.
///
/// What "sustained oscillation" means on this loop. The sensor quantizes
/// (q = 360°/4096) and the command is clamped to [0, u_max], so a P loop at
/// any gain ends either in the quantizer's dither (the error toggles between
/// neighbouring quanta: 1–2 quanta peak to peak at every gain below the
/// onset on the default plant) or, above the onset, in a large limit cycle
/// (the clamp turns the loop into a relay: ≈ 72 quanta, 6.3°, on the default
/// plant). An oscillation counts only when it is beyond the dither and does
/// not decay. On one trial of `record_s` seconds, with the analysed tail
/// (the last 60 %, after the step's transient) split into an early and a
/// late half, the measured angle's peak-to-peak swings S_early and S_late:
///   oscillating ⇔ S_late ≥ S_min  and  S_late ≥ sustained_ratio · S_early
///                 and the tail has a period (controllers::analyze_oscillation
///                 finds two full cycles),
///   S_min = min_swing_quanta·q + noise_swing_sigmas·σ_noise, and at least
///           min_swing_of_step·|r| (a floor for an ideal sensor).
/// The former rule (analyze_oscillation's class, at one quantum) counted the
/// dither and irregular decaying transients as oscillation and reported
/// K_u = 227 °C/deg on the default plant, where the loop still settles.
///
/// The search doubles K from `initial_gain` until a trial oscillates, then
/// bisects (geometrically) between the last gain without and the first with
/// oscillation; K_u is the smallest oscillating gain found, P_u its period.
/// Near the onset the decay of the transient gets slow (at 40 s the record
/// can still show it), so the classification is monotone only outside a few
/// per cent around the onset; the bisection's last steps resolve no better
/// than that, which is why it stops at `bisection_steps` = 5 (2.2 %).

#include <string>
#include <vector>

#include "controllers/pid.h"
#include "simulation/closed_loop.h"

namespace smasim::simulation {

struct UltimateGainSearch {
  double initial_gain = 0.5;        ///< K to start from [°C/deg]
  double max_gain = 1000.0;         ///< give up above this
  int bisection_steps = 5;          ///< after bracketing
  double record_s = 40.0;           ///< length of each trial [s]
  double min_swing_quanta = 4.0;    ///< S_min's part from quantization [quanta]
  double noise_swing_sigmas = 8.0;  ///< S_min's part from sensor noise [σ]
  double min_swing_of_step = 1e-3;  ///< S_min ≥ this · |reference| [-]
  double sustained_ratio = 0.9;     ///< S_late / S_early at least this [-]
};

struct GainTrial {
  double gain;             ///< K [°C/deg]
  bool oscillating;        ///< by the rule above
  double period_s;         ///< the tail's period (0 when it has none) [s]
  double amplitude_deg;    ///< S_late / 2 [deg]
  double early_swing_deg;  ///< S_early [deg]
  double late_swing_deg;   ///< S_late [deg]
};

struct UltimateGainResult {
  bool found = false;
  double ultimate_gain = 0.0;     ///< K_u [°C/deg]
  double ultimate_period_s = 0.0; ///< P_u [s]
  double min_swing_deg = 0.0;     ///< S_min the trials were judged by [deg]
  controllers::PidGains pid;      ///< 0.6 K_u, T_i = P_u/2, T_d = P_u/8
  std::vector<GainTrial> trials;  ///< every simulation run, in order
  std::string message;            ///< why nothing was found; empty when found
};

/// S_min of the rule above for this loop's sensor and reference [deg].
double minimum_sustained_swing_deg(const ClosedLoopSettings& base, const UltimateGainSearch& search);

UltimateGainResult find_ultimate_gain(const models::PlantParameters& p,
                                      models::KineticsVariant variant,
                                      const ClosedLoopSettings& base,
                                      const UltimateGainSearch& search = {});

}  // namespace smasim::simulation
