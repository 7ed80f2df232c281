// The compiled part of the `smasim` Python package (pybind11): plant
// parameters, scenarios, runs and the studies of validation/, bound to the
// C++ functions the command line uses, so a run from Python and `smasim
// run` compute and write the same numbers. The Python layer
// (python/smasim/__init__.py) adds the numpy views, the scenario builder and
// the docstrings users read. Every call into the simulator releases the GIL.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <filesystem>
#include <map>
#include <optional>
#include <sstream>

#include "io/hdf5_file.h"
#include "io/input_error.h"
#include "io/input_record.h"
#include "io/toml_support.h"
#include "io/output_file.h"
#include "simulation/parameter_file.h"
#include "models/kinetics.h"
#include "python_controller.h"
#include "records.h"
#include "simulation/closed_loop.h"
#include "simulation/embedded_data.h"
#include "simulation/gains_file.h"
#include "simulation/provenance.h"
#include "simulation/scenario.h"
#include "simulation/scenario_run.h"
#include "simulation/simulation.h"

namespace py = pybind11;
namespace fs = std::filesystem;

namespace smasim::python {
void bind_studies(py::module_& m);
}

namespace {

using namespace smasim;
using python::Run;
using python::RunFile;

/// Refuses parameters the CLI would refuse, with its messages (the TOML
/// round trip is exact: simulation/parameter_file.h).
void check_parameters(const models::PlantParameters& p) {
  (void)simulation::parse_parameters(simulation::to_toml(p), "smasim.Parameters");
}

py::array_t<double> to_array(const std::vector<double>& v) {
  return py::array_t<double>(static_cast<py::ssize_t>(v.size()), v.data());
}

Run run_one(const simulation::Scenario& s, models::KineticsVariant variant, const py::object& controller) {
  Run out;
  out.variant = std::string(models::to_string(variant));
  const std::string path = s.name + "/" + out.variant;
  if (controller.is_none()) {
    std::ostringstream log;
    simulation::ScenarioRunResult r;
    {
      py::gil_scoped_release release;
      r = simulation::run_scenario(s, variant, path, log);
    }
    out.record = std::move(r.record);
    out.completed = r.completed;
    out.message = r.message;
    out.warnings = r.warnings;
    out.log = log.str();
    return out;
  }
  // A Python law in the loop: run_scenario's closed-loop branch with the
  // controller hook (simulation/closed_loop.h, custom_controller).
  if (py::hasattr(controller, "reset")) controller.attr("reset")();
  simulation::ClosedLoopSettings settings = simulation::closed_loop_settings(s);
  python::CallbackError error;
  PyObject* callable = controller.ptr();
  settings.custom_controller = [callable, &error](const controllers::SamplingOptions& o) {
    return std::make_unique<python::PythonController>(callable, o, &error);
  };
  simulation::ClosedLoopResult r;
  try {
    py::gil_scoped_release release;
    r = simulation::simulate_closed_loop(s.parameters, variant, settings);
  } catch (...) {
    // A run ended by the callable's exception at its first sample has no
    // samples to compute metrics from: the callable's error is the cause.
    if (error.error) std::rethrow_exception(error.error);
    throw;
  }
  if (error.error) std::rethrow_exception(error.error);
  out.record = simulation::to_record(r, settings, path);
  out.record.attributes["controller"] = "python";
  out.completed = r.trajectory.driver.completed;
  out.message = r.trajectory.driver.message;
  out.warnings = r.trajectory.driver.warnings;
  return out;
}

RunFile run(const simulation::Scenario& s, const py::object& controller) {
  simulation::check_runnable(s);
  // The package keeps every run in memory (Run.record); the CLI's
  // `smasim run` streams instead.
  simulation::require_rows_fit_in_memory(s, "smasim.run");
  if (!controller.is_none()) {
    if (!s.controller)
      throw py::value_error("smasim.run: controller= needs a closed-loop scenario (a [controller] table); " +
                            s.source + " has none");
    if (!PyCallable_Check(controller.ptr()))
      throw py::type_error("smasim.run: controller must be callable as f(measured_deg, t_s, previous_u) -> u");
  }
  RunFile out{s, {}};
  for (const models::KineticsVariant v : s.variants) out.runs.push_back(run_one(s, v, controller));
  return out;
}

/// Writes `f` as `smasim run` writes its file (same header, same groups).
void write_hdf5(const RunFile& f, const fs::path& out) {
  std::vector<fs::path> inputs;
  if (fs::exists(f.scenario.source)) inputs.emplace_back(f.scenario.source);
  if (f.scenario.parameters_source != "default") inputs.emplace_back(f.scenario.parameters_source);
  fs::path failed = out;
  failed += ".failed.h5";
  io::check_outputs({out, failed}, inputs);
  py::gil_scoped_release release;
  io::Hdf5Writer writer = io::Hdf5Writer::create(out, simulation::run_file_header(f.scenario));
  for (const Run& r : f.runs) writer.write_run(r.record);
  writer.finish();
}

simulation::Scenario scenario_from_text(const std::string& text, const std::string& source,
                                        const fs::path& base, const std::map<std::string, std::string>& files) {
  simulation::ScenarioFileReader reader;
  if (!files.empty())
    reader = [files](const std::string& path) {
      const auto it = files.find(path);
      if (it != files.end()) return it->second;
      // A reader is asked for the default gains too (simulation/scenario.h).
      if (path == simulation::kEmbeddedDefaultGains) return simulation::embedded_text("gains/default");
      return io::read_input_file(path);
    };
  simulation::Scenario s = simulation::parse_scenario(text, source, base, reader);
  simulation::check_runnable(s);
  return s;
}

py::dict scalars(const std::vector<io::Scalar>& v) {
  py::dict d;
  for (const io::Scalar& s : v) d[py::str(s.name)] = s.value;
  return d;
}
py::dict scalar_units(const std::vector<io::Scalar>& v) {
  py::dict d;
  for (const io::Scalar& s : v) d[py::str(s.name)] = s.units;
  return d;
}

template <class Struct>
void field(py::class_<Struct>& c, const char* name, double Struct::*member, const char* doc) {
  c.def_readwrite(name, member, doc);
}

void bind_parameters(py::module_& m) {
  using models::MaterialParameters, models::WireParameters, models::RigParameters, models::PlantParameters;
  py::class_<MaterialParameters> mat(m, "MaterialParameters",
                                     "Liang-Rogers material constants (MODEL.md 1.2, 1.4); keys as in [material] of a parameter file.");
  field(mat, "E", &MaterialParameters::youngs_modulus_mpa, "martensite Young's modulus E [MPa]");
  field(mat, "eps_L", &MaterialParameters::max_recoverable_strain, "maximum recoverable strain eps_L [-]");
  field(mat, "Theta", &MaterialParameters::thermal_coefficient_mpa_per_c, "thermoelastic coefficient Theta [MPa/degC]");
  field(mat, "M_f", &MaterialParameters::martensite_finish_c, "martensite finish temperature M_f [degC]");
  field(mat, "M_s", &MaterialParameters::martensite_start_c, "martensite start temperature M_s [degC]");
  field(mat, "A_s", &MaterialParameters::austenite_start_c, "austenite start temperature A_s [degC]");
  field(mat, "A_f", &MaterialParameters::austenite_finish_c, "austenite finish temperature A_f [degC]");
  field(mat, "C_M", &MaterialParameters::stress_influence_m_mpa_per_c, "stress influence on M_s, M_f, C_M [MPa/degC]");
  field(mat, "C_A", &MaterialParameters::stress_influence_a_mpa_per_c, "stress influence on A_s, A_f, C_A [MPa/degC]");

  py::class_<WireParameters> wire(m, "WireParameters", "The wire (MODEL.md 1.3); keys as in [wire] of a parameter file.");
  field(wire, "diameter", &WireParameters::diameter, "wire diameter d_w [m]");
  field(wire, "length", &WireParameters::length, "wire length L_w [m]");
  field(wire, "density", &WireParameters::density, "mass density rho_w [kg/m^3]");
  field(wire, "c_p", &WireParameters::specific_heat, "specific heat c_p [J/(kg K)]");
  field(wire, "r_e", &WireParameters::resistance_per_length, "electrical resistance per length r_e [Ohm/m]");
  field(wire, "h", &WireParameters::heat_transfer_coefficient, "convective heat transfer coefficient h [W/(m^2 K)]");
  field(wire, "H", &WireParameters::latent_heat, "latent heat H [J/kg]; 0 is the paper's linear thermal model");

  py::class_<RigParameters> rig(m, "RigParameters", "The rig (MODEL.md 1.1, 2); keys as in [rig] of a parameter file.");
  field(rig, "R", &RigParameters::pulley_radius, "pulley radius R [m]");
  field(rig, "K", &RigParameters::spring_stiffness, "bias spring stiffness K [N/m]");
  field(rig, "sigma_0", &RigParameters::preload_stress_mpa, "preload stress at theta = 0, sigma_0 [MPa]");
  field(rig, "J", &RigParameters::inertia, "rotor inertia J [kg m^2]");
  field(rig, "rho", &RigParameters::damping, "viscous damping rho [N m s/rad]");
  field(rig, "T_amb", &RigParameters::ambient_temperature_c, "ambient (and initial) temperature T_amb [degC]");
  field(rig, "V_max", &RigParameters::max_voltage, "largest supply voltage V_max [V]");

  py::class_<PlantParameters>(m, "_Parameters")
      .def(py::init<>())
      .def_readwrite("material", &PlantParameters::material)
      .def_readwrite("wire", &PlantParameters::wire)
      .def_readwrite("rig", &PlantParameters::rig)
      .def("to_toml", [](const PlantParameters& p, const std::string& name,
                         const std::string& description) { return simulation::to_toml(p, name, description); },
           py::arg("name") = "", py::arg("description") = "")
      .def("validate", &check_parameters)
      .def("copy", [](const PlantParameters& p) { return p; })
      .def("__eq__", [](const PlantParameters& a, const PlantParameters& b) { return simulation::to_toml(a) == simulation::to_toml(b); });
  m.def("_load_parameters", [](const fs::path& path) { return simulation::load_parameters(path); });
  m.def("_parse_parameters", &simulation::parse_parameters, py::arg("text"), py::arg("source"));
}

void bind_scenario(py::module_& m) {
  using simulation::Scenario;
  py::class_<Scenario>(m, "_Scenario")
      .def_readonly("name", &Scenario::name)
      .def_readonly("description", &Scenario::description)
      .def_readonly("source", &Scenario::source)
      .def_readonly("text", &Scenario::text)
      .def_readonly("parameters", &Scenario::parameters)
      .def_readonly("parameters_source", &Scenario::parameters_source)
      .def_readonly("t_end", &Scenario::t_end_s)
      .def_readonly("output_interval", &Scenario::output_interval_s)
      .def_property_readonly("kind", [](const Scenario& s) {
        return s.kind == simulation::ScenarioKind::actuator ? "actuator" : "material_point";
      })
      .def_property_readonly("variants", [](const Scenario& s) {
        std::vector<std::string> v;
        for (auto k : s.variants) v.emplace_back(models::to_string(k));
        return v;
      })
      .def_property_readonly("solver", [](const Scenario& s) {
        return py::dict(py::arg("name") = s.solver.name, py::arg("method") = s.solver.method,
                        py::arg("rtol") = s.solver.relative_tolerance, py::arg("atol") = s.solver.absolute_tolerance,
                        py::arg("max_steps") = s.solver.max_steps, py::arg("max_step") = s.solver.max_step_s,
                        py::arg("step") = s.solver.fixed_step_s);
      })
      .def_property_readonly("controller", [](const Scenario& s) -> py::object {
        if (!s.controller) return py::none();
        const auto& c = *s.controller;
        // The loop's output and everything measured on it are in its load's
        // unit: deg on the rotary load, m on a linear one (closed_loop.h).
        const simulation::LoopOutput output = simulation::loop_output(s.parameters.load.kind);
        const bool rotary = output == simulation::LoopOutput::angle_deg;
        return py::dict(py::arg("law") = c.law, py::arg("output_unit") = simulation::output_unit(output),
                        py::arg("reference") = rotary ? c.reference_deg : c.reference_m,
                        py::arg("sensor_resolution") = rotary ? c.sensor_resolution_deg : c.sensor_resolution_m,
                        py::arg("sensor_noise_std") = rotary ? c.sensor_noise_std_deg : c.sensor_noise_std_m,
                        py::arg("period") = c.period_s, py::arg("gains") = c.gains,
                        py::arg("gains_source") = c.gains_source, py::arg("gains_text") = c.gains_text);
      });
  m.def("_load_scenario", [](const fs::path& path) {
    simulation::Scenario s = simulation::load_scenario(path);
    simulation::check_runnable(s);
    return s;
  });
  m.def("_parse_scenario", &scenario_from_text, py::arg("text"), py::arg("source"), py::arg("base_directory"),
        py::arg("files"));
}

void bind_runs(py::module_& m) {
  py::class_<Run>(m, "_Run")
      .def_property_readonly("path", [](const Run& r) { return r.record.path; })
      .def_readonly("variant", &Run::variant)
      .def_readonly("completed", &Run::completed)
      .def_readonly("message", &Run::message)
      .def_readonly("warnings", &Run::warnings)
      .def_readonly("log", &Run::log)
      .def_property_readonly("failed", [](const Run& r) { return r.record.failed; })
      .def_property_readonly("failure_message", [](const Run& r) { return r.record.failure_message; })
      .def_property_readonly("channel_names", [](const Run& r) {
        std::vector<std::string> v;
        for (const auto& c : r.record.channels) v.push_back(c.name);
        return v;
      })
      .def("channel", [](const Run& r, const std::string& name) {
        for (const auto& c : r.record.channels)
          if (c.name == name) return to_array(c.values);
        throw py::key_error(name);
      })
      .def_property_readonly("units", [](const Run& r) {
        py::dict d;
        for (const auto& c : r.record.channels) d[py::str(c.name)] = c.units;
        return d;
      })
      .def_property_readonly("events", [](const Run& r) {
        py::list rows;
        for (const io::EventRow& e : r.record.events)
          rows.append(py::make_tuple(e.t, e.indicator, e.from, e.to, e.xi_before, e.xi_after, e.memory_after));
        return rows;
      })
      .def_property_readonly("stats", [](const Run& r) { return scalars(r.record.stats); })
      .def_property_readonly("stats_units", [](const Run& r) { return scalar_units(r.record.stats); })
      .def_property_readonly("metrics", [](const Run& r) { return scalars(r.record.metrics); })
      .def_property_readonly("metrics_units", [](const Run& r) { return scalar_units(r.record.metrics); })
      .def_property_readonly("attributes", [](const Run& r) { return r.record.attributes; });

  py::class_<RunFile>(m, "_RunFile")
      .def_readonly("scenario", &RunFile::scenario)
      .def_readonly("runs", &RunFile::runs)
      .def("to_hdf5", &write_hdf5, py::arg("path"));

  m.def("_run", &run, py::arg("scenario"), py::arg("controller"));
  m.def("version", &simulation::version_string, "smasim's version and git revision, as `smasim --version` prints");
}

}  // namespace

PYBIND11_MODULE(_smasim, m) {
  m.doc() = "smasim's compiled core; use the `smasim` package.";
  py::register_exception<io::InputError>(m, "InputError", PyExc_ValueError);
  bind_parameters(m);
  bind_scenario(m);
  bind_runs(m);
  smasim::python::bind_studies(m);
}
