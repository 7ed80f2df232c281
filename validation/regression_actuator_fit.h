#pragma once
/// Regression on actuator tests, stage fit (issue 12 §2): the material
/// constants and the thermal and rig parameters (h, c_p, r_e, T_amb; the
/// load's stiffness, preload, damping) identified jointly over every test
/// of an actuator dataset by the bounded Levenberg–Marquardt fit of
/// regression_fit.h (same specification, parametrisation, scaling and
/// covariance), the model being the full plant driven by each test's
/// measured input (regression_actuator.h).
///
/// Residuals: y_model(t_i) + c − y_data(t_i) at every sample of the time
/// base, in SI (m or rad); c is the test's rest offset (rest_offset), or
/// fitted per test with `[offsets] fit = true`. Derivatives: central
/// differences through IDA, h = relative_step · max(|z|, scale) in the
/// scaled unknowns (one-sided at a bound); the 2m perturbed simulations of a
/// test run on `[solver] threads` threads. Standard errors as for the
/// isobaric fit: ceres::Covariance at the optimum scaled by σ² = 2 cost/(N − p).
/// Note that N counts the samples, which are serially correlated (a
/// 100 Hz sensor on a seconds-long response), so the standard errors are
/// lower bounds of the real uncertainty.
#include <filesystem>
#include <ostream>
#include <vector>

#include "io/actuator_dataset.h"
#include "models/parameters.h"
#include "validation/regression_actuator.h"
#include "validation/regression_fit.h"

namespace smasim::validation {

struct ActuatorFitResult {
  FitResult fit;                               ///< fit.comparisons stays empty
  std::vector<ActuatorComparison> comparisons; ///< each test at the optimum
  ActuatorOptions options;                     ///< as the specification gave them
};

/// The actuator options of a fit specification ([simulation] kinetics,
/// rtol, atol, input_tolerance).
ActuatorOptions actuator_options(const FitSpecification& spec);

/// Fits `spec` over every test of `data` from `start`. Throws io::InputError
/// (before simulating) for a layout or start that is not feasible, tests
/// that do not suit the load, or a fitted T_amb when every test's start
/// temperature is given (a test runs at its start temperature as its
/// ambient, so T_amb then changes no residual); `progress` gets one line
/// per iteration.
ActuatorFitResult fit_actuator(const io::ActuatorDataset& data, const FitSpecification& spec,
                               const models::PlantParameters& start, std::ostream* progress = nullptr);

/// The fitted table (initial, value, standard error) and the per-test table
/// (RMSE and max error in mm or deg).
void print_actuator_fit(std::ostream& log, const ActuatorFitResult& r);

/// `smasim fit` on an actuator dataset: as run_fit (regression_fit.h), the
/// tests as actuator groups (to_record of regression_actuator.h).
int run_fit_actuator(const std::filesystem::path& dataset, const std::filesystem::path& fit_spec,
                     const std::filesystem::path& params, const std::filesystem::path& out,
                     const std::filesystem::path& params_out, bool plots, std::ostream& log);

}  // namespace smasim::validation
