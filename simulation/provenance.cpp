#include "simulation/provenance.h"

#include <boost/version.hpp>
#include <hdf5.h>
#include <sundials/sundials_config.h>

#include <Eigen/Core>

#include <algorithm>

#include "io/input_record.h"
#include "simulation/parameter_file.h"
#include "io/toml_support.h"
#include "simulation/embedded_data.h"
#include "simulation/gains_file.h"
#include "simulation/simulation.h"

namespace smasim::simulation {

void InputList::add(io::InputFile f) {
  const auto same = [&](const io::InputFile& g) {
    return g.role == f.role && g.source == f.source && g.sha256 == f.sha256;
  };
  if (std::any_of(files_.begin(), files_.end(), same)) return;
  const std::string base = f.name;
  for (int k = 2; std::any_of(files_.begin(), files_.end(), [&](const io::InputFile& g) { return g.name == f.name; });
       ++k)
    f.name = base + "_" + std::to_string(k);
  files_.push_back(std::move(f));
}

void InputList::add_text(const std::string& name, const std::string& role, const std::string& source,
                         const std::string& text) {
  add(io::text_input(name, role, source, text));
}

void InputList::add_digest(const std::string& name, const std::string& role,
                           const std::filesystem::path& path) {
  add(io::digest_input(name, role, path));
}

void InputList::add_scenario(const Scenario& s, const std::string& suffix) {
  add_text("scenario" + suffix, "scenario", s.source, s.text);
  if (s.parameters_source != "default")
    add_text("parameters" + suffix, "parameters", s.parameters_source, s.parameters_text);
  if (s.controller) {
    const ControllerSpec& c = *s.controller;
    if (!c.gains_text.empty()) add_text("gains" + suffix, "gains", c.gains_source, c.gains_text);
    else if (c.gains == "default") add_text("gains" + suffix, "gains", kEmbeddedDefaultGains, embedded_text("gains/default"));
    else add_text("gains" + suffix, "gains", c.gains, io::read_input_file(c.gains));  // a spec built in code
  }
}

void InputList::add_resolved_parameters(const models::PlantParameters& p, const std::string& used_by) {
  io::InputFile f = io::text_input("resolved_parameters", "resolved_parameters", "resolved for " + used_by,
                                   simulation::to_toml(p, "resolved", "every plant parameter used, defaults included"));
  // One copy of a set that several scenarios use; its source names them all.
  for (io::InputFile& g : files_) {
    if (g.role == f.role && g.sha256 == f.sha256) {
      g.source += ", " + used_by;
      return;
    }
  }
  add(std::move(f));
}

io::FileHeader run_file_header(const Scenario& s) {
  io::FileHeader h = file_header(s.text, s.solver);
  h.attributes["command"] = kRunCommand;
  InputList inputs;
  inputs.add_scenario(s);
  inputs.add_resolved_parameters(s.parameters, "scenario " + s.name);
  h.inputs = inputs.files();
  return h;
}

void add_study_scenarios(InputList& inputs, const std::vector<Scenario>& scenarios) {
  for (const Scenario& s : scenarios) inputs.add_scenario(s, "_" + s.name);
  for (const Scenario& s : scenarios) inputs.add_resolved_parameters(s.parameters, "scenario " + s.name);
}

std::string build_description() {
  std::string compiler =
#if defined(__clang__)
      "clang " __clang_version__;
#elif defined(__GNUC__)
      "gcc " __VERSION__;
#else
      "unknown compiler";
#endif
  return compiler + ", build type " + SMASIM_BUILD_TYPE + ", SUNDIALS " + SUNDIALS_VERSION + ", HDF5 " +
         std::to_string(H5_VERS_MAJOR) + "." + std::to_string(H5_VERS_MINOR) + "." + std::to_string(H5_VERS_RELEASE) +
         ", Boost " + std::to_string(BOOST_VERSION / 100000) + "." +
         std::to_string(BOOST_VERSION / 100 % 1000) + "." + std::to_string(BOOST_VERSION % 100) + ", Eigen " +
         std::to_string(EIGEN_WORLD_VERSION) + "." + std::to_string(EIGEN_MAJOR_VERSION) + "." +
         std::to_string(EIGEN_MINOR_VERSION);
}

}  // namespace smasim::simulation
