#include "simulation/rerun.h"

#include <algorithm>

#include "io/hdf5_file.h"
#include "io/input_error.h"
#include "io/input_record.h"
#include "simulation/parameter_file.h"
#include "simulation/provenance.h"

namespace smasim::simulation {

namespace {

[[noreturn]] void refuse(const std::filesystem::path& path, const std::string& what) {
  throw io::InputError(io::input_problem(path.string(), "", what));
}

const io::InputFile* find_input(const std::vector<io::InputFile>& inputs, const std::string& role,
                                const std::string& source) {
  const auto it = std::find_if(inputs.begin(), inputs.end(), [&](const io::InputFile& f) {
    return f.role == role && (source.empty() || f.source == source);
  });
  return it == inputs.end() ? nullptr : &*it;
}

}  // namespace

RecordedRun load_recorded_run(const std::filesystem::path& path) {
  io::FileHeader header;
  try {
    header = io::read_header(path);
  } catch (const io::Hdf5Error& e) {
    refuse(path, std::string("cannot be read as a smasim output: ") + e.what());
  }
  const auto command = header.attributes.find("command");
  if (command == header.attributes.end() || command->second != kRunCommand)
    refuse(path, "was not written by `smasim run` (file attribute command is " +
                     (command == header.attributes.end() ? std::string("absent")
                                                         : "\"" + command->second + "\"") +
                     "): rerun reproduces `smasim run` outputs only");
  for (const io::InputFile& f : header.inputs)
    if (f.text_stored && io::sha256_hex(f.text) != f.sha256)
      refuse(path, "/inputs/" + f.name + ": the stored text does not match its recorded sha256 " + f.sha256);
  const io::InputFile* scenario = find_input(header.inputs, "scenario", "");
  if (!scenario)
    refuse(path, "holds no stored scenario (/inputs/scenario): it was written before smasim stored its "
                 "inputs, so it cannot be rerun");

  RecordedRun out;
  // Every file the scenario names comes from the stored copies, never from disk.
  const ScenarioFileReader stored = [&](const std::string& source) {
    for (const char* role : {"parameters", "gains"})
      if (const io::InputFile* f = find_input(header.inputs, role, source)) return f->text;
    throw io::InputError(io::input_problem(path.string(), "inputs",
                                           "holds no stored copy of '" + source + "', which the scenario names"));
  };
  const std::filesystem::path base = std::filesystem::path(scenario->source).parent_path();
  try {
    out.scenario = parse_scenario(scenario->text, scenario->source, base, stored);
  } catch (const io::InputError& e) {
    refuse(path, std::string("the stored scenario cannot be used:\n") + e.what());
  }

  if (const io::InputFile* resolved = find_input(header.inputs, "resolved_parameters", "")) {
    models::PlantParameters recorded;
    try {
      recorded = simulation::parse_parameters(resolved->text, path.string() + ":/inputs/" + resolved->name);
    } catch (const io::InputError& e) {
      refuse(path, std::string("the stored resolved parameters cannot be used:\n") + e.what());
    }
    // to_toml writes the shortest exact form: equal texts, equal values.
    if (simulation::to_toml(recorded) != simulation::to_toml(out.scenario.parameters)) {
      out.warnings.push_back("this binary resolves other plant parameters than the recorded "
                             "resolved_parameters (changed defaults?); using the recorded ones");
      out.scenario.parameters = recorded;
    }
  }

  const auto differs = [&](const std::string& what, const std::string& recorded, const std::string& now) {
    if (recorded != now)
      out.warnings.push_back(what + " differs: the file was written by " + (recorded.empty() ? "(none)" : recorded) +
                             ", this is " + now + "; the numbers may differ");
  };
  differs("smasim version", header.smasim_version, SMASIM_VERSION);
  differs("git revision", header.git_revision, SMASIM_GIT_REVISION);
  const auto build = header.attributes.find("build");
  differs("build", build == header.attributes.end() ? "" : build->second, build_description());
  return out;
}

}  // namespace smasim::simulation
