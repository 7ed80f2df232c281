#pragma once
/// The one exception type of the solver layer.

#include <stdexcept>

namespace smasim::solver {

/// Thrown only when an integrator cannot be set up (bad options, out of
/// memory, a SUNDIALS set-up call that failed); failures during
/// integration come back as StepResult.
class SolverSetupError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace smasim::solver
