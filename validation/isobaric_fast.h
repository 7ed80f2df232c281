#pragma once
/// The closed-form path (models/isobaric_path.h) on measured isobaric
/// tests: the drop-in for simulate_isobaric (validation/regression.h) in
/// `smasim fit`, and the exact strain Jacobian for its cost function
/// (issue 12 §3). The IDA path, simulate_isobaric, stays the reference the
/// fast path is tested against (tests/test_isobaric_path.cpp).
///
/// The test is driven exactly as simulate_isobaric drives it: pseudo-time
/// t_k = k s, T through the measured temperatures, σ constant at the
/// nominal stress (nominal_stress_mpa, else the mean of the stress column)
/// or, StressInput::measured, through the stress column row by row; the
/// initial phase rule from_cold at the first row.
///
/// Wiring into `smasim fit` (validation/regression.cpp, TestResidual):
/// its `strain()` calls simulate_isobaric_fast instead of simulate_isobaric;
/// its Evaluate, when Ceres asks for jacobians[0], calls
/// isobaric_strain_and_jacobian with `chain` = Layout::jacobian() with its
/// rows moved from the specification's parameter order to MaterialConstant
/// order, writing residuals and jacobians[0] directly, in place of the 2m
/// central-difference simulations; Ceres may then evaluate the tests in
/// parallel (Solver::Options::num_threads). IDA stays selectable as the
/// reference. Measured on the joint 3-test Flexinol fit this way: the same
/// optimum (cost 1.2e-9 relative, parameters 3.7e-6 relative, 3e-4 of
/// their standard errors), solve 0.18 s against 167 s.

#include <span>
#include <vector>

#include "io/measured_data.h"
#include "models/isobaric_path.h"
#include "models/parameters.h"
#include "validation/regression.h"

namespace smasim::validation {

/// The driving stress at every row and the note simulate_isobaric gives
/// for it. Throws io::InputError (naming the file) when StressInput::measured
/// is asked of a test without a stress column.
struct IsobaricStress {
  std::vector<double> sigma_mpa;
  double used_mpa = 0.0;
  std::string note;
};
IsobaricStress isobaric_stress(const io::MeasuredTest& test, StressInput stress);

/// simulate_isobaric's result from the closed-form path: the same rows,
/// ξ, strain, process-change count, initial state and notes. `driver`
/// reports completed = true with no solver statistics (there is no solver).
/// Preconditions as simulate_isobaric's.
IsobaricSimulation simulate_isobaric_fast(const io::MeasuredTest& test, const models::PlantParameters& p,
                                          const RegressionOptions& options);

/// The model strain at every row and its exact derivatives with respect to
/// the nine material constants (forward-mode automatic differentiation,
/// ceres::Jet, through the closed-form path, event times included).
struct IsobaricStrainJacobian {
  std::vector<double> strain;  ///< ε_model at each row [-]
  std::vector<double> xi;      ///< ξ at each row [-]
  /// Row-major, rows × kMaterialConstantCount: ∂ε_k/∂c_j in the units of
  /// c_j (MaterialConstant order: E, eps_L, Theta, M_f, M_s, A_s, A_f, C_M, C_A).
  std::vector<double> dstrain;
  std::vector<models::ProcessChange> changes;
};
IsobaricStrainJacobian isobaric_strain_jacobian(const io::MeasuredTest& test,
                                                const models::PlantParameters& p,
                                                const RegressionOptions& options);

/// What a Ceres cost function needs, written into its own arrays with no
/// per-row allocation: strain[k] = ε_model at row k, and
/// jacobian[k·unknowns + j] = Σ_c ∂ε_k/∂c · chain[c·unknowns + j], where
/// `chain` (kMaterialConstantCount × unknowns, row-major) is ∂(constant
/// c)/∂(unknown j) of the fit's parametrisation (zero rows for constants
/// not fitted). strain.size() and jacobian.size() must be rows and
/// rows × unknowns (std::invalid_argument otherwise).
void isobaric_strain_and_jacobian(const io::MeasuredTest& test, const models::PlantParameters& p,
                                  const RegressionOptions& options, std::span<const double> chain,
                                  std::size_t unknowns, std::span<double> strain, std::span<double> jacobian);

}  // namespace smasim::validation
