/// Regression on actuator tests (regression_actuator.h).

#include "validation/regression_actuator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <numbers>

#include "io/hdf5_file.h"
#include "io/input_error.h"
#include "io/mat_file.h"
#include "io/output_file.h"
#include "io/toml_support.h"
#include "simulation/provenance.h"
#include "simulation/simulation.h"
#include "validation/regression_import.h"
#include "validation/regression_support.h"

namespace smasim::validation {

namespace fs = std::filesystem;
using namespace detail;
using io::ActuatorQuantity;

namespace {

/// The rest window of rest_offset is at most this fraction of the test.
constexpr double kMaxRestFraction = 0.1;

double median_step(const std::vector<double>& t) {
  std::vector<double> d;
  for (std::size_t i = 1; i < t.size(); ++i) d.push_back(t[i] - t[i - 1]);
  if (d.empty()) return 1.0;
  std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
  return d[d.size() / 2];
}

bool output_suits_load(ActuatorQuantity q, models::LoadKind load) {
  return (q == ActuatorQuantity::angle) == (load == models::LoadKind::rotary);
}

/// Linear interpolation of (t, v) at `at` (held at the ends; t increasing).
std::vector<double> interpolate(const std::vector<double>& t, const std::vector<double>& v,
                                const std::vector<double>& at) {
  std::vector<double> out(at.size(), kNaN);
  if (t.empty()) return out;
  std::size_t k = 0;
  for (std::size_t i = 0; i < at.size(); ++i) {
    const double x = at[i];
    while (k + 1 < t.size() && t[k + 1] <= x) ++k;
    if (k + 1 == t.size() || x <= t[k]) {
      out[i] = v[k];
    } else {
      const double w = (x - t[k]) / (t[k + 1] - t[k]);
      out[i] = v[k] + w * (v[k + 1] - v[k]);
    }
  }
  return out;
}

}  // namespace

PiecewiseInput piecewise_input(const io::ActuatorTest& test, double tolerance) {
  const io::SignalDescription& d = test.source.input;
  const std::vector<double>& ts = test.input.time_s;
  const std::vector<double>& us = test.input.values;
  const double t0 = test.time_s.front(), t_end = test.time_s.back() - t0;
  // Samples that act on [t0, t_end]: from the last one at or before t0.
  std::size_t first = 0;
  while (first + 1 < ts.size() && ts[first + 1] <= t0) ++first;
  std::size_t last = first;
  while (last + 1 < ts.size() && ts[last + 1] - t0 < t_end) ++last;
  PiecewiseInput p;
  p.samples = last - first + 1;
  double largest = 0.0;
  for (std::size_t k = first; k <= last; ++k) largest = std::max(largest, std::abs(us[k]));
  const double allowed = tolerance * largest;
  // The Joule energy of a held piece is exact with the mean of d or P
  // (power ∝ d, = P) or the RMS of V, I (power ∝ u²; R_e does not depend
  // on the temperature, MODEL.md §1.3).
  const bool squared = d.quantity != ActuatorQuantity::pwm_duty && d.quantity != ActuatorQuantity::power;
  auto start_of = [&](std::size_t k) { return std::max(ts[k] - t0, 0.0); };
  auto end_of = [&](std::size_t k) { return k == last ? std::max(t_end, start_of(k)) : ts[k + 1] - t0; };
  if (d.interpolation == io::Interpolation::previous) {
    p.interpolation = models::Interpolation::constant;
    for (std::size_t i = first; i <= last;) {
      double lo = us[i], hi = us[i];
      std::size_t j = i;
      while (j + 1 <= last && std::max(hi, us[j + 1]) - std::min(lo, us[j + 1]) <= allowed) {
        ++j;
        lo = std::min(lo, us[j]);
        hi = std::max(hi, us[j]);
      }
      double sum = 0.0, duration = 0.0;
      for (std::size_t k = i; k <= j; ++k) {
        const double w = end_of(k) - start_of(k);
        sum += w * (squared ? us[k] * us[k] : us[k]);
        duration += w;
      }
      double value = duration > 0 ? sum / duration : us[i];
      if (squared && duration > 0) value = std::copysign(std::sqrt(value), us[i]);
      if (lo == hi) value = lo;  // exactly the held samples, no round-off
      for (std::size_t k = i; k <= j; ++k) p.max_deviation = std::max(p.max_deviation, std::abs(us[k] - value));
      p.times_s.push_back(start_of(i));
      p.values.push_back(value);
      i = j + 1;
    }
    return p;
  }
  // Linear: keep a sample unless every sample between its neighbours stays
  // within the tolerance of the chord (greedy, at most kMaxChord samples).
  constexpr std::size_t kMaxChord = 2000;
  p.interpolation = models::Interpolation::linear;
  std::size_t i = first;
  p.times_s.push_back(start_of(i));
  p.values.push_back(us[i]);
  while (i < last) {
    std::size_t j = i + 1;
    while (j + 1 <= last && j + 1 - i <= kMaxChord) {
      const std::size_t c = j + 1;
      bool ok = true;
      for (std::size_t k = i + 1; k < c && ok; ++k) {
        const double w = (ts[k] - ts[i]) / (ts[c] - ts[i]);
        ok = std::abs(us[i] + w * (us[c] - us[i]) - us[k]) <= allowed;
      }
      if (!ok) break;
      j = c;
    }
    for (std::size_t k = i + 1; k < j; ++k) {
      const double w = (ts[k] - ts[i]) / (ts[j] - ts[i]);
      p.max_deviation = std::max(p.max_deviation, std::abs(us[i] + w * (us[j] - us[i]) - us[k]));
    }
    p.times_s.push_back(ts[j] - t0);
    p.values.push_back(us[j]);
    i = j;
  }
  return p;
}

ActuatorTestStart actuator_start(const io::ActuatorTest& test, const models::PlantParameters& p) {
  ActuatorTestStart s;
  const io::StartDescription& d = test.source.start;
  if (d.temperature_c) {
    s.temperature_c = *d.temperature_c;
    s.temperature_source = "dataset description: start.temperature_c";
  } else if (test.temperature_on_time_base && !test.temperature_on_time_base->empty()) {
    s.temperature_c = test.temperature_on_time_base->front();
    s.temperature_source = "the first measured temperature";
  } else {
    s.temperature_c = p.rig.ambient_temperature_c;
    s.temperature_source = kStartFromAmbient;
  }
  switch (d.phase) {
    case io::StartPhase::from_cold: s.phase.rule = models::InitialPhaseRule::from_cold; break;
    case io::StartPhase::from_hot: s.phase.rule = models::InitialPhaseRule::from_hot; break;
    case io::StartPhase::given:
      s.phase.rule = models::InitialPhaseRule::given;
      s.phase.xi = d.xi;
      break;
  }
  s.phase_source = d.phase_given ? "dataset description: " + d.source + " = \"" + io::to_string(d.phase) + "\""
                                 : std::string("default: from_cold (at rest at the start temperature)");
  return s;
}

void require_actuator_tests(const io::ActuatorDataset& data, const models::PlantParameters& p) {
  std::vector<std::string> problems;
  for (const io::ActuatorTest& t : data.tests) {
    const io::SignalDescription& o = t.source.output;
    if (!output_suits_load(o.quantity, p.load.kind))
      problems.push_back(io::input_problem(
          data.description.source, "tests." + t.name + ".output.quantity",
          "\"" + io::to_string(o.quantity) + "\" does not suit the parameter file's " +
              models::to_string(p.load.kind) + " load (the rotary load's output is an angle, a linear or "
              "dead-weight load's a displacement)"));
  }
  if (!problems.empty()) throw io::InputError(io::join(problems));
}

ActuatorSimulation simulate_actuator_test(const io::ActuatorTest& test, const models::PlantParameters& p,
                                          const ActuatorOptions& options) {
  const auto wall0 = std::chrono::steady_clock::now();
  ActuatorSimulation s;
  const double t0 = test.time_s.front();
  s.time_s.reserve(test.time_s.size());
  for (double t : test.time_s) s.time_s.push_back(t - t0);
  s.input_profile = piecewise_input(test, options.input_tolerance);
  s.start = actuator_start(test, p);

  simulation::Scenario sc;
  sc.name = test.name;
  sc.kind = simulation::ScenarioKind::actuator;
  sc.parameters = p;
  // The start temperature is the run's ambient (the rig rests there).
  sc.parameters.rig.ambient_temperature_c = s.start.temperature_c;
  sc.variants = {options.variant};
  sc.drive = models::ThermalDrive::voltage;
  const io::SignalDescription& in = test.source.input;
  switch (in.quantity) {
    case ActuatorQuantity::pwm_duty:
      sc.electrical = {.quantity = models::ElectricalQuantity::duty_cycle,
                       .supply_voltage = in.supply_voltage_v.value_or(0.0)};
      sc.drive_table = "pwm";
      break;
    case ActuatorQuantity::current:
      sc.electrical = {.quantity = models::ElectricalQuantity::current};
      sc.drive_table = "current";
      break;
    case ActuatorQuantity::power: {
      // A measured Joule power P [W] drives the plant as a duty cycle d = P/(1 W)
      // of a supply V_s = sqrt(R_e · 1 W): the plant's duty-cycle power
      // d V_s²/R_e is then P exactly, linear in the input as P is (so a
      // piecewise-linear P stays exact too), and the wire's voltage sqrt(d) V_s
      // = sqrt(P R_e). R_e = r_e L_w of these parameters (a fitted r_e moves it).
      const double resistance = models::derive(p).electrical_resistance;
      sc.electrical = {.quantity = models::ElectricalQuantity::duty_cycle, .supply_voltage = std::sqrt(resistance)};
      sc.drive_table = "power";
      break;
    }
    default: sc.drive_table = "voltage"; break;
  }
  sc.voltage = models::InputProfile(s.input_profile.times_s, s.input_profile.values, s.input_profile.interpolation);
  sc.t_end_s = s.time_s.back();
  sc.output_interval_s = median_step(s.time_s);
  sc.solver = options.solver;
  sc.solver.max_evaluations = std::min<long>(
      sc.solver.max_evaluations,
      static_cast<long>(options.max_evaluations_per_sample * static_cast<double>(s.time_s.size())) + 10000);
  sc.initial = s.start.phase;

  const simulation::SimulationResult r = simulation::simulate(sc, options.variant);
  std::vector<double> t, q, T, sigma, xi;
  for (std::size_t i = 0; i < r.t.size(); ++i) {
    if (r.row_kind[i] != static_cast<int>(solver::RowKind::output)) continue;
    if (!t.empty() && !(r.t[i] > t.back())) continue;
    t.push_back(r.t[i]);
    q.push_back(r.theta[i]);
    T.push_back(r.temperature[i]);
    sigma.push_back(r.sigma[i]);
    xi.push_back(r.xi[i]);
  }
  s.output_model = interpolate(t, q, s.time_s);
  s.temperature_c = interpolate(t, T, s.time_s);
  s.sigma_mpa = interpolate(t, sigma, s.time_s);
  s.xi = interpolate(t, xi, s.time_s);
  s.input.reserve(s.time_s.size());
  for (double x : s.time_s) s.input.push_back(sc.voltage.value(x));
  s.driver = r.driver;
  if (!s.driver.completed || t.empty()) {
    // Rows past the last one reached are not the model's.
    const double reached = t.empty() ? -1.0 : t.back();
    for (std::size_t i = 0; i < s.time_s.size(); ++i)
      if (s.time_s[i] > reached + 1e-12) s.output_model[i] = s.temperature_c[i] = s.sigma_mpa[i] = s.xi[i] = kNaN;
    if (s.driver.completed) {
      s.driver.completed = false;
      s.driver.message = "internal: the driver returned no output row";
    }
  }
  s.process_changes = r.changes.size();
  s.initial_state_attributes = simulation::initial_state_attributes(r);
  s.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return s;
}

double rest_offset(const io::ActuatorTest& test, std::string* method) {
  const double t0 = test.time_s.front(), duration = test.time_s.back() - t0;
  double rise = test.time_s.back();
  for (std::size_t k = 0; k < test.input.values.size(); ++k)
    if (test.input.values[k] != 0.0) {
      rise = test.input.time_s[k];
      break;
    }
  const double window_end = t0 + std::min(rise - t0, kMaxRestFraction * duration);
  double sum = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < test.time_s.size(); ++i) {
    if (i > 0 && !(test.time_s[i] < window_end)) break;
    sum += test.output_on_time_base[i];
    ++n;
  }
  if (method)
    *method = "the mean measured output at rest before the input first rises (" + std::to_string(n) +
              " samples, t < " + fixed(window_end - t0, 3) + " s)";
  return sum / static_cast<double>(n);
}

ActuatorErrorMetrics actuator_error_metrics(const std::vector<double>& residual, double range) {
  ActuatorErrorMetrics m;
  double sum = 0.0;
  for (double r : residual) {
    sum += r * r;
    m.max_error = std::isfinite(r) && std::isfinite(m.max_error) ? std::max(m.max_error, std::abs(r)) : kNaN;
  }
  m.rows = residual.size();
  m.rmse = residual.empty() ? kNaN : std::sqrt(sum / static_cast<double>(residual.size()));
  m.nrmse = range > 0 ? m.rmse / range : kNaN;
  return m;
}

ActuatorComparison compare_actuator_test(const io::ActuatorTest& test, const models::PlantParameters& p,
                                         const ActuatorOptions& options, std::optional<double> offset,
                                         std::string offset_method) {
  ActuatorComparison c;
  c.name = test.name;
  c.description = test.description;
  c.simulation = simulate_actuator_test(test, p, options);
  c.quantity = io::to_string(test.source.output.quantity);
  c.units = io::si_unit(test.source.output.quantity);
  c.measured = test.output_on_time_base;
  if (offset) {
    c.offset = *offset;
    c.offset_method = offset_method.empty() ? "given" : offset_method;
  } else {
    c.offset = rest_offset(test, &c.offset_method);
  }
  const std::size_t n = c.measured.size();
  c.simulated.resize(n);
  c.residual.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    c.simulated[i] = c.simulation.output_model[i] + c.offset;
    c.residual[i] = c.simulated[i] - c.measured[i];
  }
  const auto [lo, hi] = std::minmax_element(c.measured.begin(), c.measured.end());
  c.range = *hi - *lo;
  c.error = actuator_error_metrics(c.residual, c.range);
  simulation::InputList digests;
  std::vector<fs::path> files{test.source.input.file, test.source.output.file};
  if (test.source.temperature) files.push_back(test.source.temperature->file);
  for (const fs::path& f : files) digests.add_digest("data", "measured_data", f);
  for (const io::InputFile& f : digests.files()) c.file_hashes.emplace_back(f.source, f.sha256);
  return c;
}

io::RunRecord to_record(const ActuatorComparison& c, const std::string& group_path) {
  const ActuatorSimulation& s = c.simulation;
  io::RunRecord rec;
  rec.path = group_path;
  rec.channels = {
      {"t", "s (from the test's first sample)", s.time_s},
      {"input", c.simulation.input_profile.interpolation == models::Interpolation::constant
                    ? "SI (the piecewise input the plant is driven by: duty 1, V, A or W)"
                    : "SI (the piecewise-linear input: V, A or W)",
       s.input},
      {"output_measured", c.units, c.measured},
      {"output_simulated", c.units + " (model + offset)", c.simulated},
      {"output_model", c.units + " (0 at the start)", s.output_model},
      {"residual", c.units + " (simulated - measured)", c.residual},
      {"T", "degC", s.temperature_c},
      {"sigma", "MPa", s.sigma_mpa},
      {"xi", "1", s.xi},
  };
  rec.metrics = {{"rmse", c.error.rmse, c.units},
                 {"max_error", c.error.max_error, c.units},
                 {"nrmse", c.error.nrmse, "1"},
                 {"range", c.range, c.units},
                 {"offset", c.offset, c.units},
                 {"start_temperature", s.start.temperature_c, "degC"},
                 {"input_pieces", static_cast<double>(s.input_profile.times_s.size()), "1"},
                 {"input_samples", static_cast<double>(s.input_profile.samples), "1"},
                 {"input_max_deviation", s.input_profile.max_deviation, "SI input unit"},
                 {"process_changes", static_cast<double>(s.process_changes), "1"},
                 {"wall_time", s.wall_time_s, "s"}};
  for (const solver::StatisticRow& st : solver::rows(s.driver.statistics)) rec.stats.push_back({st.name, st.value, st.units});
  rec.attributes["units"] = c.units;
  rec.attributes["name"] = c.name;
  rec.attributes["kind"] = "actuator";
  rec.attributes["description"] = c.description;
  rec.attributes["output_quantity"] = c.quantity;
  rec.attributes["offset_method"] = c.offset_method;
  rec.attributes["metrics"] = "rmse, max_error in `units` (SI); nrmse = rmse / the measured output's range";
  rec.attributes["start_temperature_source"] = s.start.temperature_source + " (also the run's ambient)";
  rec.attributes["initial_phase_source"] = s.start.phase_source;
  rec.attributes.insert(s.initial_state_attributes.begin(), s.initial_state_attributes.end());
  rec.attributes["input_profile"] =
      std::to_string(s.input_profile.times_s.size()) + " pieces for " + std::to_string(s.input_profile.samples) +
      " samples (" + (s.input_profile.interpolation == models::Interpolation::constant ? "held" : "linear") +
      "; largest deviation from a sample " + general(s.input_profile.max_deviation, 3) + ")";
  std::string files;
  for (const auto& [path, sha] : c.file_hashes) {
    files += (files.empty() ? "" : "; ") + path + " sha256 " + sha;
    rec.attributes["sha256_" + fs::path(path).filename().string()] = sha;
  }
  rec.attributes["data_files"] = files;
  rec.failed = !s.driver.completed;
  rec.failure_message = s.driver.message;
  return rec;
}

namespace {

/// The output in the table's unit: mm for a displacement, deg for an angle.
double display(const ActuatorComparison& c, double v) {
  return c.units == "rad" ? v * 180.0 / std::numbers::pi : v * 1e3;
}
const char* display_unit(const ActuatorComparison& c) { return c.units == "rad" ? "deg" : "mm"; }

}  // namespace

void print_actuator_comparison(std::ostream& log, const ActuatorComparison& c) {
  const ActuatorSimulation& s = c.simulation;
  log << c.name << ": " << c.measured.size() << " samples, input " << s.input_profile.times_s.size()
      << " pieces for " << s.input_profile.samples << " samples, start " << fixed(s.start.temperature_c, 2)
      << " degC (" << s.start.temperature_source << "), " << s.start.phase_source << ", "
      << (s.completed() ? "completed" : "FAILED: " + s.driver.message) << ", " << s.process_changes
      << " process changes, " << fixed(s.wall_time_s, 2) << " s\n"
      << "  offset " << fixed(display(c, c.offset), 3) << " " << display_unit(c) << " (" << c.offset_method
      << "); RMSE " << fixed(display(c, c.error.rmse), 3) << " " << display_unit(c) << ", max error "
      << fixed(display(c, c.error.max_error), 3) << " " << display_unit(c) << ", NRMSE "
      << fixed(100 * c.error.nrmse, 2) << " % of the measured range " << fixed(display(c, c.range), 2) << " "
      << display_unit(c) << "\n";
}

void print_actuator_table(std::ostream& log, const std::vector<ActuatorComparison>& cs) {
  if (cs.empty()) return;
  const char* u = display_unit(cs.front());
  log << "  test            samples  pieces   RMSE [" << u << "]  max [" << u << "]  NRMSE     wall [s]\n";
  for (const ActuatorComparison& c : cs)
    log << "  " << std::left << std::setw(14) << c.name << std::right << std::setw(9) << c.measured.size()
        << std::setw(8) << c.simulation.input_profile.times_s.size() << std::setw(12)
        << fixed(display(c, c.error.rmse), 3) << std::setw(11) << fixed(display(c, c.error.max_error), 3)
        << std::setw(8) << fixed(100 * c.error.nrmse, 2) << " %" << std::setw(10)
        << fixed(c.simulation.wall_time_s, 2) << "\n";
}

bool is_actuator_dataset(const fs::path& path) {
  if (path.extension() != ".toml") return false;
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return false;
  try {
    return is_actuator_description_text(io::read_input_file(path), path.string());
  } catch (const io::InputError&) {
    return false;  // the reader of its kind reports what is wrong
  }
}

bool is_actuator_description_text(const std::string& text, const std::string& source_name) {
  try {
    const io::TomlValue root = io::parse_toml(text, source_name);
    if (!root.is_table()) return false;
    const auto it = root.as_table().find("kind");
    return it != root.as_table().end() && it->second.is_string() && it->second.as_string() == "actuator";
  } catch (const io::InputError&) {
    return false;  // the reader of its kind reports what is wrong
  }
}

int run_compare_actuator(const fs::path& dataset, const fs::path& params, const fs::path& out,
                         const ActuatorOptions& options, bool plots, std::ostream& log) {
  const StartParameters start = read_start_parameters(params);
  const io::ActuatorDataset data =
      io::load_actuator_dataset(dataset, io::actuator_dataset_options_from_environment());
  require_actuator_tests(data, start.values);
  RegressionOptions ro;
  ro.variant = options.variant;
  ro.solver = options.solver;
  io::FileHeader header = regression_header(
      "compare", "# ---- parameters " + (params.empty() ? std::string("(embedded defaults, MODEL.md 5)") : params.string()) +
                     "\n" + start.text + "\n# ---- actuator dataset " + dataset.string() + "\n" + data.description.text,
      ro);
  header.attributes["dataset_kind"] = "actuator";
  header.attributes["input_tolerance"] = general(options.input_tolerance, 6);
  header.inputs = actuator_regression_inputs(data, start);
  io::Hdf5Writer writer = io::Hdf5Writer::create(out, header);
  log << "compare: " << data.tests.size() << " actuator tests of " << dataset.string() << ", parameters "
      << (params.empty() ? std::string("(embedded defaults)") : params.string()) << "\n";
  int status = 0;
  std::vector<ActuatorComparison> all;
  for (const io::ActuatorTest& t : data.tests) {
    ActuatorComparison c = compare_actuator_test(t, start.values, options);
    print_actuator_comparison(log, c);
    if (!c.simulation.completed()) status = 1;
    writer.write_run(to_record(c, "tests/" + t.name));
    all.push_back(std::move(c));
  }
  print_actuator_table(log, all);
  writer.finish();
  log << "wrote " << out.string() << (status ? " (marked failed)" : "") << "\n";
  if (plots) detail::plot(out, log);  // validation/plots/regression.py, the actuator figures
  return status;
}

}  // namespace smasim::validation
