#pragma once
/// Regression against measured isobaric tests (issue 5): simulate each
/// test as a material point (MODEL.md §2), compare (`smasim compare`),
/// identify parameters by bounded nonlinear least squares with Ceres
/// (`smasim fit`), and the synthetic dataset shipped in data/measured/.
///
/// One header per stage, all included here: regression_import.h (dataset
/// descriptions to tests), regression_simulate.h (one test),
/// regression_compare.h (metrics, compare file), regression_fit.h (Ceres
/// fit, standard errors, fit file), regression_synthetic.h (synthetic data);
/// actuator datasets (issue 12 §2, the full plant driven by a measured
/// input): regression_actuator.h (simulate, compare) and
/// regression_actuator_fit.h (fit), sharing regression_fit_core.h.
///
/// How a measured isobaric test is simulated (simulate_isobaric):
///  - Pseudo-time: row index, t_k = k seconds for data row k = 0 … n−1.
///    The Liang kinetics are rate-independent (ξ depends on the order of
///    the states, not on their timing), so any strictly increasing time
///    gives the same ξ at the rows; the row index puts every data row on
///    the driver's 1 s output grid exactly, and every row is an input
///    breakpoint (the process is re-evaluated there, MODEL.md §1.7). A
///    measured time column, if any, is not used for the simulation.
///  - Inputs: T(t) piecewise linear through the measured temperatures; σ(t)
///    constant at the nominal stress (StressInput::nominal: the test's
///    nominal_stress_mpa, else the mean of its stress column), or piecewise
///    linear through the measured stress row by row (StressInput::measured).
///  - Integration: models::MaterialPointDae through solver::run_hybrid with
///    IDA, i.e. simulation::simulate on a material-point Scenario, exactly
///    as `smasim run` does; the strain at row k is the output row at t = k.
///  - Initial state: a rule of `smasim run`'s [initial] phase at the first
///    row's temperature and stress (models::LiangKinetics::initial_kinetics,
///    exactly as `smasim run` applies it), re-evaluated at the first row.
///    Which rule (initial_phase_of): the dataset description's
///    `initial_phase` when it names one, else the direction of the first
///    temperature change (the first branch, below): heating → `from_cold`
///    (heated from fully martensitic: ξ = 1 below the A band, 0 above it,
///    the heating branch from ξ_M = 1 inside), cooling → `from_hot` (cooled
///    from fully austenitic: ξ = 0 above the M band, 1 below it, the cooling
///    branch from ξ_A = 0 inside). The two differ only for a start between
///    or inside the bands. A start off the plateau its rule starts from is
///    reported in `start_note`; the rule, its source and its result are
///    attributes of each test's group (initial_phase_rule,
///    initial_phase_source, initial_xi, …).
///  - Strain offset: the model's strain is relative to its reference state
///    (σ_0, T_amb, ξ = 1, MODEL.md §1.2), the data's to the hot austenitic
///    state of each test. Each test gets an explicit additive offset c,
///    ε_sim = ε_model + c: `compare` fits it in closed form by least squares
///    (c = mean(ε_data − ε_model)), `fit` estimates it jointly with the
///    material parameters. Both report it beside c_ref = −ε_model at the
///    test's hottest row (the offset the data's definition implies).
///
/// Branches (thermal_branches, regression_import.h): the monotone parts of
/// the temperature history, any number of cycles starting hot or cold; a
/// branch ends at its extremum once the temperature has turned back from it
/// by more than kTurnFraction (5 %) of the test's range; consecutive
/// branches share the turning row. A single cold-start cycle gives heating
/// = rows [0, k_max], cooling = rows [k_max, n), k_max the (first) row of
/// maximum temperature. Metrics and tangent temperatures are given per
/// branch and for all heating (all cooling) branches together.
///
/// Transformation temperatures by tangent intersection (on data and model
/// alike, per branch; tangent_intersection):
///   normalised strain f = (ε − ε_min)/(ε_max − ε_min) over the branch;
///   the transformation tangent is the least-squares line through the rows
///   with 0.25 ≤ f ≤ 0.75 (the steep middle part), T_mid where it crosses
///   f = 0.5; the martensite (cold) baseline is the least-squares line through
///   the rows with f ≥ 0.9 and T < T_mid, the austenite (hot) baseline
///   through f ≤ 0.1 and T > T_mid (a horizontal line at the mean when the
///   rows span less than 1 °C or are fewer than 3). The start/finish
///   temperatures are the intersections of the tangent with the baselines:
///   heating A_s = tangent ∩ cold, A_f = tangent ∩ hot; cooling
///   M_s = tangent ∩ hot, M_f = tangent ∩ cold. NaN when a line cannot be
///   fitted or the intersections are not ordered. For the model's cosine
///   branch these are not the parameters A_s, A_f, … themselves: the
///   tangent at the midpoint meets the plateaus at 18.2 % and 81.8 % of the
///   band (1/2 ∓ 1/π), shifted by σ/C.
///
/// Error metrics (per test, and per branch): RMSE and max |ε_sim − ε_data|,
/// and NRMSE = RMSE / (max − min of the test's measured strain).

#include "validation/regression_actuator.h"
#include "validation/regression_actuator_fit.h"
#include "validation/regression_compare.h"
#include "validation/regression_fit.h"
#include "validation/regression_import.h"
#include "validation/regression_simulate.h"
#include "validation/regression_synthetic.h"
