#pragma once
/// What one call to an integrator's `advance` came back with.

#include <string>
#include <vector>

namespace smasim::solver {

enum class StepOutcome {
  reached,  ///< the requested output time (or the stop time) was reached
  root,     ///< stopped at a located sign change of an indicator
  failure,  ///< the integrator gave up; `message` says why
};

struct StepResult {
  StepOutcome outcome = StepOutcome::reached;
  double t = 0.0;                  ///< where the integrator stands now
  std::vector<int> root_directions;///< per indicator: +1 rising, −1 falling, 0 not fired
  int return_code = 0;             ///< the library's own code
  std::string message;             ///< the code in words, and the library's message
  /// Things the run should say although it went on (e.g. a double crossing
  /// seen but, by request, not located); the driver collects them.
  std::vector<std::string> warnings;
};

}  // namespace smasim::solver
