/// Regression, stage simulate (regression_simulate.h; design in regression.h).

#include "validation/regression_simulate.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "models/input_profile.h"
#include "models/kinetics.h"
#include "simulation/simulation.h"
#include "validation/isobaric_fast.h"
#include "validation/regression_import.h"
#include "validation/regression_support.h"

namespace smasim::validation {

namespace fs = std::filesystem;
using io::Quantity;
using namespace detail;

// ============================================================ simulate ===

std::string_view to_string(StressInput s) {
  return s == StressInput::measured ? "measured" : "nominal";
}

TestInitialPhase initial_phase_of(const io::MeasuredTest& test) {
  switch (test.initial_phase) {
    case io::InitialPhaseChoice::from_cold:
      return {models::InitialPhaseRule::from_cold, "dataset description: initial_phase = \"from_cold\""};
    case io::InitialPhaseChoice::from_hot:
      return {models::InitialPhaseRule::from_hot, "dataset description: initial_phase = \"from_hot\""};
    case io::InitialPhaseChoice::from_data: break;
  }
  const std::vector<double>& temperature = test.column(Quantity::temperature);
  const std::vector<ThermalBranch> branches = thermal_branches(temperature);
  if (branches.empty()) return {models::InitialPhaseRule::from_cold, "from the data: no rows, from_cold"};
  const ThermalBranch& b = branches.front();
  const bool cooling = !b.heating;
  return {cooling ? models::InitialPhaseRule::from_hot : models::InitialPhaseRule::from_cold,
          std::string("from the data: the first temperature change (rows ") + std::to_string(b.first) + "-" +
              std::to_string(b.last) + ", " + fixed(temperature[b.first], 1) + " -> " +
              fixed(temperature[b.last], 1) + " degC) " +
              (cooling ? "cools: from_hot (cooled from fully austenitic)"
                       : "heats: from_cold (heated from fully martensitic)")};
}

std::string isobaric_start_note(const models::PlantParameters& p, models::KineticsVariant variant,
                                models::InitialPhaseRule rule, double temperature0_c, double sigma0_mpa,
                                double xi0) {
  const auto kinetics = models::make_kinetics(p.material, variant);
  const std::string name(models::to_string(rule));
  if (rule == models::InitialPhaseRule::from_cold && xi0 < 1.0) {
    const double tau_a = kinetics->tau_austenite(temperature0_c, sigma0_mpa);
    return "the first row (T = " + fixed(temperature0_c, 2) + " degC) has tau_A = " + fixed(tau_a, 2) + " degC " +
           (tau_a >= p.material.austenite_finish_c
                ? ">= A_f = " + fixed(p.material.austenite_finish_c, 2) + " degC: the test starts austenitic"
                : "inside the A band: the test starts at the " + name + " fraction") +
           ", xi = " + general(xi0);
  }
  if (rule == models::InitialPhaseRule::from_hot && xi0 > 0.0) {
    const double tau_m = kinetics->tau_martensite(temperature0_c, sigma0_mpa);
    return "the first row (T = " + fixed(temperature0_c, 2) + " degC) has tau_M = " + fixed(tau_m, 2) + " degC " +
           (tau_m <= p.material.martensite_finish_c
                ? "<= M_f = " + fixed(p.material.martensite_finish_c, 2) + " degC: the test starts martensitic"
                : "inside the M band: the test starts at the " + name + " fraction") +
           ", xi = " + general(xi0);
  }
  return "";
}

IsobaricSimulation simulate_isobaric(const io::MeasuredTest& test, const models::PlantParameters& p,
                                     const RegressionOptions& options) {
  const std::size_t n = test.rows();
  const std::vector<double>& temperature = test.column(Quantity::temperature);
  IsobaricSimulation s;
  s.pseudo_time_s.resize(n);
  std::iota(s.pseudo_time_s.begin(), s.pseudo_time_s.end(), 0.0);

  simulation::Scenario scenario;
  scenario.name = test.name;
  scenario.kind = simulation::ScenarioKind::material_point;
  scenario.parameters = p;
  scenario.variants = {options.variant};
  scenario.temperature_c = models::InputProfile(s.pseudo_time_s, temperature, models::Interpolation::linear);
  // The stress input and its note: one definition for the IDA path and the
  // closed-form one (validation/isobaric_fast.h).
  IsobaricStress stress = isobaric_stress(test, options.stress);
  scenario.sigma_mpa = options.stress == StressInput::measured
                           ? models::InputProfile(s.pseudo_time_s, stress.sigma_mpa, models::Interpolation::linear)
                           : models::InputProfile::constant(stress.used_mpa);
  s.stress_used_mpa = stress.used_mpa;
  s.stress_note = std::move(stress.note);
  scenario.t_end_s = static_cast<double>(n - 1);
  scenario.output_interval_s = 1.0;
  scenario.solver = options.solver;
  const TestInitialPhase phase = initial_phase_of(test);
  scenario.initial.rule = phase.rule;
  s.initial_phase_rule = phase.rule;
  s.initial_phase_source = phase.source;

  const simulation::SimulationResult r = simulation::simulate(scenario, options.variant);
  s.temperature_c.assign(n, kNaN);
  s.sigma_mpa.assign(n, kNaN);
  s.xi.assign(n, kNaN);
  s.strain_model.assign(n, kNaN);
  for (std::size_t i = 0; i < r.t.size(); ++i) {
    if (r.row_kind[i] != static_cast<int>(solver::RowKind::output)) continue;
    const double k = std::round(r.t[i]);
    if (std::abs(r.t[i] - k) > 1e-6 || k < 0 || k >= static_cast<double>(n)) continue;  // failure row
    const auto row = static_cast<std::size_t>(k);
    s.temperature_c[row] = r.temperature[i];
    s.sigma_mpa[row] = r.sigma[i];
    s.xi[row] = r.xi[i];
    s.strain_model[row] = r.strain[i];
  }
  s.driver = r.driver;
  s.process_changes = r.changes.size();
  if (s.driver.completed &&
      std::any_of(s.strain_model.begin(), s.strain_model.end(), [](double v) { return !std::isfinite(v); })) {
    s.driver.completed = false;
    s.driver.message = "internal: a data row got no output row from the driver";
  }
  s.initial_state_attributes = simulation::initial_state_attributes(r);
  s.initial_xi = r.initial.xi;
  s.start_note = isobaric_start_note(p, options.variant, phase.rule, temperature.front(),
                                     scenario.sigma_mpa.value(0.0), r.initial.xi);
  return s;
}

}  // namespace smasim::validation
