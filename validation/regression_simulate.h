#pragma once
/// Regression, stage simulate: one measured isobaric test as a material
/// point (MODEL.md §2). How, in detail: validation/regression.h.
#include <cstddef>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "io/measured_data.h"
#include "models/kinetics.h"
#include "models/parameters.h"
#include "simulation/scenario.h"
#include "solver/hybrid_driver.h"

namespace smasim::validation {

enum class StressInput {
  nominal,   ///< constant: nominal_stress_mpa, else the mean of the stress column
  measured,  ///< the stress column, piecewise linear row by row
};
std::string_view to_string(StressInput s);

/// How `smasim fit` evaluates the model on a test: the closed-form path
/// with its exact Jacobian (validation/isobaric_fast.h; ξ at every row to
/// 1e-9 of IDA's, tests/test_isobaric_path.cpp), or IDA with a
/// central-difference Jacobian (2 simulations per fitted parameter), the
/// reference. The comparison a fit ends with, and `smasim compare`, always
/// run IDA.
enum class FitModelPath { closed_form, ida };

struct RegressionOptions {
  StressInput stress = StressInput::nominal;
  FitModelPath fit_path = FitModelPath::closed_form;
  models::KineticsVariant variant = models::KineticsVariant::modified;
  /// IDA at rtol 1e-6, atol 1e-8: ξ is algebraic and T, σ are linear on
  /// every segment, so the tolerance only sets how precisely band edges
  /// are located; measured on the synthetic dataset the strain at the rows
  /// differs from rtol 1e-8 by < 3e-10 (noise: 1e-4) at 60 % of the cost.
  simulation::SolverSettings solver{.name = "ida", .relative_tolerance = 1e-6, .absolute_tolerance = 1e-8};
};

/// The model along one measured test, one entry per data row.
struct IsobaricSimulation {
  std::vector<double> pseudo_time_s;  ///< t_k = k [s]
  std::vector<double> temperature_c;  ///< the driving temperature [°C]
  std::vector<double> sigma_mpa;      ///< the driving stress [MPa]
  std::vector<double> xi;             ///< martensite fraction [-]
  std::vector<double> strain_model;   ///< relative to (σ_0, T_amb, ξ = 1) [-]; NaN after a failure
  double stress_used_mpa = 0.0;       ///< the constant stress (nominal input), else the mean
  std::string stress_note;            ///< where the stress came from, in words
  std::string start_note;             ///< empty, or why the start is not on the plateau its rule
                                      ///< starts from (M for from_cold, A for from_hot)
  models::InitialPhaseRule initial_phase_rule = models::InitialPhaseRule::from_cold;
  std::string initial_phase_source;   ///< why that rule (initial_phase_of), in words
  double initial_xi = 1.0;            ///< ξ at the first row, from the initial-phase rule
  std::map<std::string, std::string> initial_state_attributes;  ///< simulation::initial_state_attributes
  std::size_t process_changes = 0;
  solver::DriverResult driver;
  bool completed() const { return driver.completed; }
};

/// The initial-phase rule of a test and where it came from.
struct TestInitialPhase {
  models::InitialPhaseRule rule = models::InitialPhaseRule::from_cold;
  std::string source;  ///< in words, for the log and the output
};

/// The rule a test starts with (regression.h, "Initial state"): the
/// dataset description's `initial_phase` when it names one; otherwise
/// (`from_data`) from the direction of the test's first temperature change,
/// its first branch (thermal_branches): heating → `from_cold` (the state
/// reached by heating from fully martensitic), cooling → `from_hot` (by
/// cooling from fully austenitic). The rule is then applied at the first
/// row's temperature and stress exactly as `smasim run` applies its
/// [initial] phase (models::LiangKinetics::initial_kinetics).
TestInitialPhase initial_phase_of(const io::MeasuredTest& test);

/// Why a test's start is not on the plateau its rule starts from (M for
/// from_cold, A for from_hot), or "" when it is: what the log says about
/// the first row (T_0 [°C], σ_0 [MPa], ξ_0 as the rule gave it). Shared by
/// the IDA path and the closed-form one (validation/isobaric_fast.h).
std::string isobaric_start_note(const models::PlantParameters& p, models::KineticsVariant variant,
                                models::InitialPhaseRule rule, double temperature0_c, double sigma0_mpa,
                                double xi0);

/// Simulates one isobaric test (see the header comment). Never throws for
/// a solver failure: `driver.completed` is false and the rows not reached
/// hold NaN. Precondition: models::validate(p) is empty; the test is
/// isobaric (temperature, strain, stress column or nominal stress).
/// The initial phase comes from the test itself (initial_phase_of), so
/// this signature is all a faster path needs to reproduce.
IsobaricSimulation simulate_isobaric(const io::MeasuredTest& test, const models::PlantParameters& p,
                                     const RegressionOptions& options);

}  // namespace smasim::validation
