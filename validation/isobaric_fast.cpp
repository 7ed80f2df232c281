#include "validation/isobaric_fast.h"

#include <ceres/jet.h>

#include <cmath>
#include <iomanip>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

#include "io/input_error.h"
#include "io/toml_support.h"
#include "models/isobaric_path_impl.h"
#include "validation/regression_simulate.h"
#include "validation/regression_support.h"

namespace smasim::validation {

namespace {

using Quantity = io::Quantity;
using Jet = ceres::Jet<double, models::kMaterialConstantCount>;

using detail::fixed;
using detail::general;
using detail::mean;

std::vector<double> row_times(std::size_t n) {
  std::vector<double> t(n);
  std::iota(t.begin(), t.end(), 0.0);
  return t;
}

}  // namespace

IsobaricStress isobaric_stress(const io::MeasuredTest& test, StressInput stress) {
  // The one definition of the driving stress: simulate_isobaric (the IDA
  // path) and the closed-form path both take it from here.
  IsobaricStress s;
  const std::size_t n = test.rows();
  if (stress == StressInput::measured) {
    if (!test.has(Quantity::stress))
      throw io::InputError(io::input_problem(test.source, "", "stress input \"measured\" needs a stress column"));
    s.sigma_mpa = test.column(Quantity::stress);
    s.used_mpa = mean(s.sigma_mpa);
    s.note = "measured, row by row (mean " + fixed(s.used_mpa, 2) + " MPa)";
  } else if (test.nominal_stress_mpa) {
    s.used_mpa = *test.nominal_stress_mpa;
    s.sigma_mpa.assign(n, s.used_mpa);
    s.note = "nominal " + general(s.used_mpa) + " MPa (nominal_stress_mpa)";
  } else {
    s.used_mpa = mean(test.column(Quantity::stress));
    s.sigma_mpa.assign(n, s.used_mpa);
    s.note = "nominal = mean of the stress column, " + fixed(s.used_mpa, 2) + " MPa (no nominal_stress_mpa given)";
  }
  return s;
}

IsobaricSimulation simulate_isobaric_fast(const io::MeasuredTest& test, const models::PlantParameters& p,
                                          const RegressionOptions& options) {
  const std::size_t n = test.rows();
  const std::vector<double>& temperature = test.column(Quantity::temperature);
  IsobaricStress stress = isobaric_stress(test, options.stress);
  IsobaricSimulation s;
  s.pseudo_time_s = row_times(n);
  // The initial phase as simulate_isobaric takes it: from the test itself.
  const TestInitialPhase tested = initial_phase_of(test);
  const models::InitialPhase phase{.rule = tested.rule};
  s.initial_phase_rule = tested.rule;
  s.initial_phase_source = tested.source;
  const models::IsobaricPath<double> path = models::isobaric_path(
      {s.pseudo_time_s, temperature, stress.sigma_mpa}, p, options.variant, phase);
  s.temperature_c = temperature;
  s.sigma_mpa = stress.sigma_mpa;
  s.xi = path.xi;
  s.strain_model = path.strain;
  s.stress_used_mpa = stress.used_mpa;
  s.stress_note = std::move(stress.note);
  s.initial_xi = path.initial.xi;
  s.process_changes = path.changes.size();
  s.driver.completed = true;
  s.driver.t_reached = n == 0 ? 0.0 : static_cast<double>(n - 1);
  s.driver.statistics.events = path.changes.size();
  s.initial_state_attributes["initial_phase_rule"] = std::string(models::to_string(phase.rule));
  s.initial_state_attributes["initial_history"] = std::string(models::to_string(path.initial.history));
  s.initial_state_attributes["initial_xi"] = io::format_float(path.initial.xi);
  s.initial_state_attributes["initial_process"] = std::string(models::to_string(path.start_state.process));
  s.initial_state_attributes["initial_memory"] = io::format_float(models::active_memory(path.start_state));
  s.start_note = isobaric_start_note(p, options.variant, phase.rule, temperature.front(), s.sigma_mpa.front(),
                                     path.initial.xi);
  return s;
}

namespace {

/// The closed-form path in forward-mode Jets over the nine material
/// constants, each row handed to sink(k, ξ, ε) (what both entry points
/// below share); returns the process changes.
template <class Sink>
std::vector<models::ProcessChange> visit_jet_path(const io::MeasuredTest& test, const models::PlantParameters& p,
                                                  const RegressionOptions& options, Sink&& sink) {
  constexpr std::size_t nc = models::kMaterialConstantCount;
  const std::vector<double> times = row_times(test.rows());
  const IsobaricStress stress = isobaric_stress(test, options.stress);
  const models::MaterialConstants<double> c = models::material_constants(p.material);
  models::MaterialConstants<Jet> cj;
  for (std::size_t j = 0; j < nc; ++j) cj[j] = Jet(c[j], static_cast<int>(j));
  return models::isobaric_path_visit<Jet>({times, test.column(Quantity::temperature), stress.sigma_mpa}, p, cj,
                                          options.variant, {.rule = initial_phase_of(test).rule},
                                          std::forward<Sink>(sink))
      .changes;
}

}  // namespace

IsobaricStrainJacobian isobaric_strain_jacobian(const io::MeasuredTest& test,
                                                const models::PlantParameters& p,
                                                const RegressionOptions& options) {
  constexpr std::size_t m = models::kMaterialConstantCount;
  const std::size_t n = test.rows();
  IsobaricStrainJacobian r;
  r.strain.resize(n);
  r.xi.resize(n);
  r.dstrain.resize(n * m);
  r.changes = visit_jet_path(test, p, options, [&](std::size_t k, const Jet& xi, const Jet& e) {
    r.strain[k] = e.a;
    r.xi[k] = xi.a;
    for (std::size_t j = 0; j < m; ++j) r.dstrain[k * m + j] = e.v[static_cast<int>(j)];
  });
  return r;
}

void isobaric_strain_and_jacobian(const io::MeasuredTest& test, const models::PlantParameters& p,
                                  const RegressionOptions& options, std::span<const double> chain,
                                  std::size_t unknowns, std::span<double> strain, std::span<double> jacobian) {
  constexpr std::size_t nc = models::kMaterialConstantCount;
  const std::size_t n = test.rows();
  if (chain.size() != nc * unknowns || strain.size() != n || jacobian.size() != n * unknowns)
    throw std::invalid_argument("isobaric_strain_and_jacobian: sizes do not match (chain " +
                                std::to_string(chain.size()) + ", strain " + std::to_string(strain.size()) +
                                ", jacobian " + std::to_string(jacobian.size()) + " for " + std::to_string(n) +
                                " rows and " + std::to_string(unknowns) + " unknowns)");
  (void)visit_jet_path(test, p, options, [&](std::size_t k, const Jet&, const Jet& e) {
    strain[k] = e.a;
    for (std::size_t j = 0; j < unknowns; ++j) {
      double sum = 0.0;
      for (std::size_t q = 0; q < nc; ++q) sum += e.v[static_cast<int>(q)] * chain[q * unknowns + j];
      jacobian[k * unknowns + j] = sum;
    }
  });
}

}  // namespace smasim::validation

namespace smasim::models {
template IsobaricPath<ceres::Jet<double, kMaterialConstantCount>>
isobaric_path<ceres::Jet<double, kMaterialConstantCount>>(const IsobaricRows&, const PlantParameters&,
                                                          const MaterialConstants<ceres::Jet<double, kMaterialConstantCount>>&,
                                                          KineticsVariant, const InitialPhase&);
}  // namespace smasim::models
