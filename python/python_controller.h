#pragma once
/// A main controller whose law is a Python callable (the package's
/// `controller=` argument of smasim.run): it implements the one-level
/// controller interface of controllers/sampled_controller.h, so the closed
/// loop (simulation/closed_loop.h) runs it exactly where it runs TDC, with
/// the same sensor, inner temperature loop and output clamp [0, u_max].
///
/// Each sample the callable gets (measured angle x_k [deg], sample time
/// t_k = kL [s], previous clamped command u_{k−1} [°C]) and returns the next
/// command u_k [°C] before the clamp. The simulation runs with the GIL
/// released; the law takes it for the call only.

#include <pybind11/pybind11.h>

#include <exception>
#include <string_view>

#include "controllers/sampled_controller.h"

namespace smasim::python {

/// Where a run keeps the first Python exception a callback raised, so that
/// it reaches the caller as itself after the run (the hybrid driver turns
/// any exception into a failed run with its message).
struct CallbackError {
  std::exception_ptr error;
};

class PythonController final : public controllers::SampledController {
 public:
  /// `callable` is borrowed: the caller keeps it alive for the run.
  PythonController(PyObject* callable, const controllers::SamplingOptions& sampling,
                   CallbackError* error_sink);
  std::string_view name() const override { return "python"; }

 private:
  double law(const controllers::Sample& sample, controllers::ControllerState& state) const override;
  PyObject* callable_;
  CallbackError* error_sink_;
};

}  // namespace smasim::python
