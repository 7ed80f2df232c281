#include "python_controller.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace py = pybind11;

namespace smasim::python {

PythonController::PythonController(PyObject* callable, const controllers::SamplingOptions& sampling,
                                   CallbackError* error_sink)
    : SampledController(sampling), callable_(callable), error_sink_(error_sink) {}

double PythonController::law(const controllers::Sample& sample, controllers::ControllerState& state) const {
  // t_k = kL: the loop samples at exactly these times (solver/hybrid_driver.h).
  const double t = static_cast<double>(state.samples) * period_s();
  py::gil_scoped_acquire gil;
  try {
    py::handle f(callable_);
    const py::object r = f(sample.measured_deg, t, state.previous_command);
    const double u = r.cast<double>();
    if (!std::isfinite(u))
      throw py::value_error("smasim: the controller returned " + std::to_string(u) + " at t = " +
                            std::to_string(t) + " s; a command must be a finite number [degC]");
    return u;
  } catch (py::error_already_set&) {
    if (!error_sink_->error) error_sink_->error = std::current_exception();
  } catch (py::cast_error&) {
    if (!error_sink_->error)
      error_sink_->error = std::make_exception_ptr(py::type_error(
          "smasim: the controller must return a number (the command u [degC]) at t = " + std::to_string(t) + " s"));
  } catch (py::builtin_exception&) {
    if (!error_sink_->error) error_sink_->error = std::current_exception();
  }
  // The driver ends the run here as failed; smasim.run raises the stored error.
  throw std::runtime_error("the Python controller raised an exception at t = " + std::to_string(t) + " s");
}

}  // namespace smasim::python
