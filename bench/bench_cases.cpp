#include "bench/bench_cases.h"

#include <filesystem>

#include "simulation/parameter_file.h"
#include "io/toml_support.h"
#include "simulation/embedded_data.h"

namespace smasim::bench {

validation::StudyCase bench_case(const std::string& scenario, bool stiff) {
  validation::StudyCase c{.label = scenario + (stiff ? "_stiff" : "") + "/modified",
                          .scenario = simulation::embedded_scenario(scenario),
                          .variant = models::KineticsVariant::modified};
  if (stiff) {
    const std::filesystem::path file = std::filesystem::path(SMASIM_SOURCE_DIR) / "data" / "params" / "stiff.toml";
    c.scenario.parameters_text = io::read_input_file(file);
    c.scenario.parameters = simulation::parse_parameters(c.scenario.parameters_text, file.string());
    c.scenario.parameters_source = file.string();
  }
  return c;
}

validation::StudyCase with_solver(validation::StudyCase c, const std::string& solver, double rtol) {
  c.scenario.solver = validation::sweep_settings(c.scenario, solver, rtol);
  return c;
}

simulation::ClosedLoopResult reference_run(const validation::StudyCase& c) {
  return validation::run_case(validation::reference_scenario(c, 1e-12, 1e-14), c.variant);
}

}  // namespace smasim::bench
