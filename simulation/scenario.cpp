#include "simulation/scenario.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <optional>
#include <set>

#include "simulation/parameter_file.h"
#include "io/toml_support.h"
#include "io/toml_table_reader.h"
#include "models/kinetics.h"
#include "models/liang_kinetics.h"
#include "solver/integrator_registry.h"
#include "simulation/closed_loop.h"
#include "simulation/gains_file.h"

namespace smasim::simulation {

namespace {

using io::TableReader;
using io::TomlValue;

/// The least gap between two breakpoints after `t_before` [s]: closer ones
/// are faster than the integrators (models/input_profile.h) or the driver
/// (solver::time_resolution, set by t_end) resolve, so the input between
/// them would be skipped: ill-posed.
double least_breakpoint_gap(double t_before, double t_end_s) {
  return std::max(models::minimum_breakpoint_spacing(t_before),
                  2.0 * solver::time_resolution({.t_end = t_end_s}));
}

constexpr const char* kBreakpointGapRule =
    "(1e-9 max(1 s, |t|) and 2e-12 max(1 s, t_end)): the input between them would be faster than "
    "the solver resolves";

/// A material point stops at the breakpoints of both its profiles: a
/// temperature and a stress breakpoint that differ by less than the least
/// gap are as ill-posed as two in one profile (equal times are one stop).
void check_breakpoints_apart(const models::InputProfile& temperature, const models::InputProfile& stress,
                             double t_end_s, const std::string& source, std::vector<std::string>& problems) {
  const std::vector<double>& tt = temperature.times();
  const std::vector<double>& ts = stress.times();
  for (std::size_t j = 0; j < ts.size(); ++j) {
    // Both lists increase: only the temperature breakpoints either side of
    // ts[j] can be too close.
    const auto above = std::lower_bound(tt.begin(), tt.end(), ts[j]);
    const std::size_t first = above == tt.begin() ? 0 : static_cast<std::size_t>(above - tt.begin()) - 1;
    const std::size_t last = std::min(tt.size(), static_cast<std::size_t>(above - tt.begin()) + 1);
    for (std::size_t i = first; i < last; ++i) {
      const double earlier = std::min(tt[i], ts[j]);
      const double gap = std::abs(tt[i] - ts[j]);
      if (gap == 0.0 || gap >= least_breakpoint_gap(earlier, t_end_s)) continue;
      problems.push_back(io::input_problem(
          source, "stress.times[" + std::to_string(j) + "]",
          "must be equal to temperature.times[" + std::to_string(i) + "] or at least " +
              io::format_float(least_breakpoint_gap(earlier, t_end_s)) + " s from it " +
              kBreakpointGapRule + "; got " + io::format_float(ts[j]) + " and " + io::format_float(tt[i])));
    }
  }
}

/// A [voltage], [temperature] or [stress] table.
std::optional<models::InputProfile> read_profile(const TomlValue& root, const std::string& table,
                                                 std::string_view unit, double low, double high,
                                                 double t_end_s, const std::string& source,
                                                 std::vector<std::string>& problems) {
  const TomlValue& t = root.as_table().at(table);
  if (!t.is_table()) {
    problems.push_back(io::input_problem(source, table, "must be a table, got " + io::describe(t)));
    return std::nullopt;
  }
  TableReader r(t, table, source, problems);
  if (table == "pwm")
    r.reject_unknown({"times", "values", "interpolation", "supply", "mode", "frequency"});
  else
    r.reject_unknown({"times", "values", "interpolation"});
  const auto times = r.numbers("times", "s", 0.0, 1e9);
  const auto values = r.numbers("values", unit, low, high);
  const auto interpolation = r.choice("interpolation", {"linear", "constant"}, false);
  bool increasing = true;
  for (std::size_t k = 1; times && k < times->size(); ++k) {
    const double gap = (*times)[k] - (*times)[k - 1];
    const double least = least_breakpoint_gap((*times)[k - 1], t_end_s);
    if (!((*times)[k] > (*times)[k - 1])) {
      r.problem("times[" + std::to_string(k) + "]",
                "times must increase strictly, got " + io::format_float((*times)[k]) + " after " +
                    io::format_float((*times)[k - 1]));
      increasing = false;
    } else if (gap < least) {
      r.problem("times[" + std::to_string(k) + "]",
                "must be at least " + io::format_float(least) + " s after times[" + std::to_string(k - 1) +
                    "] " + kBreakpointGapRule + "; got " + io::format_float((*times)[k]) + " after " +
                    io::format_float((*times)[k - 1]));
      increasing = false;
    }
  }
  if (!times || !values || !increasing) return std::nullopt;
  if (times->size() != values->size()) {
    r.problem("values", "must have as many entries as times (" + std::to_string(times->size()) +
                            "), got " + std::to_string(values->size()));
    return std::nullopt;
  }
  return models::InputProfile(*times, *values,
                              interpolation.value_or("linear") == "constant"
                                  ? models::Interpolation::constant
                                  : models::Interpolation::linear);
}

/// At most this many switching edges a switched [pwm] may make (2 per
/// period): each is a breakpoint the driver stops at.
constexpr double kMaxPwmEdges = 1e7;

/// [voltage], [current] or [pwm] (data/scenarios/README.md, "Electrical
/// drives"). Every drive is bounded by rig.V_max through the power it gives:
/// I ≤ V_max/R_e, and a duty cycle's RMS voltage sqrt(d) V_s ≤ V_max.
void read_electrical_drive(const TomlValue& root, const std::string& table, bool t_end_known, Scenario& s,
                           const std::string& source, std::vector<std::string>& problems) {
  const double v_max = s.parameters.rig.max_voltage;
  const double resistance = models::derive(s.parameters).electrical_resistance;
  s.drive_table = table;
  if (table == "voltage") {
    if (auto p = read_profile(root, table, "V", 0.0, v_max, s.t_end_s, source, problems)) s.voltage = *p;
    return;
  }
  if (table == "current") {
    s.electrical.quantity = models::ElectricalQuantity::current;
    // The same bound as a voltage: I R_e ≤ V_max.
    if (auto p = read_profile(root, table, "A", 0.0, v_max / resistance, s.t_end_s, source, problems))
      s.voltage = *p;
    return;
  }
  const auto profile = read_profile(root, table, "1", 0.0, 1.0, s.t_end_s, source, problems);
  const TomlValue& t = root.as_table().at(table);
  if (!t.is_table()) return;  // read_profile said so
  TableReader r(t, table, source, problems);
  const auto supply = r.number("supply", "V", 0.0, 1e4, true, true);
  const auto mode = r.choice("mode", {"mean_power", "switched"}, false);
  const bool switched = mode.value_or("mean_power") == "switched";
  const auto frequency = r.number("frequency", "Hz", 0.0, 1e9, switched, true);
  if (r.has("frequency") && !switched)
    r.problem("frequency", "is used only with mode = \"switched\" (mean_power heats with d V_s^2/R_e)");
  if (!profile || !supply) return;
  const double highest_duty = *std::max_element(profile->values().begin(), profile->values().end());
  if (highest_duty * *supply * *supply > v_max * v_max)
    r.problem("values", "the RMS wire voltage sqrt(d) supply must be at most rig.V_max = " +
                            io::format_float(v_max) + " V: d at most " +
                            io::format_float(v_max * v_max / (*supply * *supply)) + " with supply " +
                            io::format_float(*supply) + " V, got " + io::format_float(highest_duty));
  s.electrical = {.quantity = models::ElectricalQuantity::duty_cycle, .supply_voltage = *supply};
  s.voltage = *profile;
  if (!switched || !frequency || !t_end_known) return;
  if (2.0 * *frequency * s.t_end_s > kMaxPwmEdges) {
    r.problem("frequency", "makes " + io::format_float(2.0 * *frequency * s.t_end_s) +
                               " switching edges over t_end, at most 1e7 (each is a breakpoint); at most " +
                               io::format_float(kMaxPwmEdges / (2.0 * s.t_end_s)) + " Hz, got " +
                               io::format_float(*frequency));
    return;
  }
  // Switched: the wire sees 0 or V_s, with a breakpoint at every edge.
  s.voltage = models::switched_pwm(*profile, *supply, *frequency, s.t_end_s);
  s.electrical = {};
}

/// Where a setting's value came from.
enum class Origin { defaulted, given, invalid };

Origin origin(const TableReader& r, const std::string& key, const std::optional<double>& value) {
  return value ? Origin::given : r.has(key) ? Origin::invalid : Origin::defaulted;
}

/// The work limits of scenario.h (data/scenarios/README.md, "Work limits"):
/// `value` [s] at `key` makes something happen t_end / value times, at most
/// `max_count` (a power of ten) times. `allowed` starts the message, `what`
/// names the count. A value that was itself invalid is not checked again.
void require_at_most(std::vector<std::string>& problems, const std::string& source,
                     const std::string& key, double value, Origin from, double t_end, double max_count,
                     const std::string& allowed, const std::string& what) {
  // The same division as in the message, so that the value it prints is accepted.
  if (from == Origin::invalid || value >= t_end / max_count) return;
  const std::string count = "1e" + std::to_string(static_cast<int>(std::lround(std::log10(max_count))));
  problems.push_back(io::input_problem(
      source, key,
      allowed + " at least t_end/" + count + " = " + io::format_float(t_end / max_count) + " s (at most " +
          count + " " + what + "), got " + io::format_float(value) +
          (from == Origin::given ? "" : " (the default, too small for t_end = " + io::format_float(t_end) + " s)")));
}

/// The [initial] table (data/scenarios/README.md): `phase`, or `xi` with an
/// optional `history`. An explicit ξ must agree with the phase the initial
/// state forces: austenite above the A band, martensite below the M band.
void read_initial(const TomlValue& table, Scenario& s, const std::string& source,
                  std::vector<std::string>& problems) {
  TableReader r(table, "initial", source, problems);
  r.reject_unknown({"phase", "xi", "history"});
  if (r.has("phase") && r.has("xi")) {
    r.problem("xi", "give either phase or xi, not both");
    return;
  }
  if (r.has("history") && !r.has("xi")) {
    r.problem("history", "only with an explicit xi (phase = \"from_cold\" and \"from_hot\" imply "
                         "their history)");
    return;
  }
  using models::InitialPhaseRule;
  if (auto phase = r.choice("phase", {"from_cold", "from_hot"}, false))
    s.initial.rule = *phase == "from_hot" ? InitialPhaseRule::from_hot : InitialPhaseRule::from_cold;
  if (!r.has("xi")) return;
  const auto xi = r.number("xi", "1", 0.0, 1.0, false);
  const auto history = r.choice("history", {"rest", "heating", "cooling"}, false);
  if (!xi || (r.has("history") && !history)) return;
  s.initial.rule = InitialPhaseRule::given;
  s.initial.xi = *xi;
  s.initial.history = history.value_or("rest") == "heating"   ? models::InitialHistory::heating
                      : history.value_or("rest") == "cooling" ? models::InitialHistory::cooling
                                                              : models::InitialHistory::rest;
  const auto& m = s.parameters.material;
  const models::LiangKinetics kinetics(m, models::KineticsVariant::modified);  // τ_A, τ_M only
  const double temperature = initial_temperature_c(s), sigma = initial_stress_mpa(s);
  const double tau_a = kinetics.tau_austenite(temperature, sigma);
  const double tau_m = kinetics.tau_martensite(temperature, sigma);
  const std::string where = "the run starts at T = " + io::format_float(temperature) +
                            " degC, sigma = " + io::format_float(sigma) + " MPa";
  if (tau_a >= m.austenite_finish_c && *xi != 0.0)
    r.problem("xi", "must be 0 there: " + where + ", tau_A = " + io::format_float(tau_a) +
                        " degC >= A_f = " + io::format_float(m.austenite_finish_c) +
                        " degC (above the A band the wire is austenite), got " + io::format_float(*xi));
  else if (tau_m <= m.martensite_finish_c && *xi != 1.0)
    r.problem("xi", "must be 1 there: " + where + ", tau_M = " + io::format_float(tau_m) +
                        " degC <= M_f = " + io::format_float(m.martensite_finish_c) +
                        " degC (below the M band the wire is martensite), got " + io::format_float(*xi));
}

/// [solver] name and method: the names the integrator registry knows
/// (solver/integrator_registry.h), and a method only where the named
/// integrator offers methods, one of them.
void read_integrator_choice(TableReader& r, SolverSettings& solver) {
  if (auto name = r.text("name", false)) {
    if (solver::find_integrator(*name))
      solver.name = *name;
    else
      r.problem("name", "must be one of " + solver::integrator_name_list() + ", got \"" + *name + "\"");
  }
  const auto method = r.text("method", false);
  if (!method) return;
  const solver::IntegratorEntry& entry = solver::integrator_entry(solver.name);
  std::string allowed;
  for (const solver::IntegratorMethod& m : entry.methods) allowed += (allowed.empty() ? "\"" : ", \"") + m.name + "\"";
  if (entry.methods.empty())
    r.problem("method", "is not used by integrator \"" + solver.name +
                            "\" (it has no methods), got \"" + *method + "\"");
  else if (std::none_of(entry.methods.begin(), entry.methods.end(),
                        [&](const solver::IntegratorMethod& m) { return m.name == *method; }))
    r.problem("method", "must be one of " + allowed + " for integrator \"" + solver.name + "\", got \"" +
                            *method + "\"");
  else
    solver.method = *method;
}

}  // namespace

double initial_temperature_c(const Scenario& s) {
  const bool prescribed = s.kind == ScenarioKind::material_point ||
                          s.drive == models::ThermalDrive::prescribed_temperature;
  return prescribed ? s.temperature_c.value(0.0) : s.parameters.rig.ambient_temperature_c;
}

double initial_stress_mpa(const Scenario& s) {
  return s.kind == ScenarioKind::material_point ? s.sigma_mpa.value(0.0)
                                                : models::preload_stress_mpa(s.parameters);
}

Scenario parse_scenario(const std::string& text, const std::string& source_name,
                        const std::filesystem::path& base_directory,
                        const ScenarioFileReader& read_file) {
  const auto read = [&](const std::string& source) {
    return read_file ? read_file(source) : io::read_input_file(source);
  };
  const TomlValue root = io::parse_toml(text, source_name);
  std::vector<std::string> problems;
  TableReader top(root, "", source_name, problems);
  top.reject_unknown({"name", "description", "kind", "variants", "parameters", "t_end", "voltage",
                      "current", "pwm", "temperature", "stress", "controller", "output", "solver", "events",
                      "initial"});

  Scenario s;
  s.source = source_name;
  s.text = text;
  if (auto name = top.text("name", true)) {
    const bool ok = !name->empty() && std::all_of(name->begin(), name->end(), [](char c) {
      return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
    });
    if (!ok)
      top.problem("name", "must be letters, digits and '_' (it names an HDF5 group), got \"" + *name + "\"");
    else if (*name == "inputs")
      // The group /inputs holds the texts of the inputs (README, "Output layout").
      top.problem("name", "must not be \"inputs\" (the output file's group of stored inputs)");
    else
      s.name = *name;
  }
  s.description = top.text("description", false).value_or("");
  const bool kind_given = top.has("kind");
  const auto kind = top.choice("kind", {"actuator", "material_point"}, false);
  const bool kind_known = kind.has_value() || !kind_given;
  s.kind = kind.value_or("actuator") == "material_point" ? ScenarioKind::material_point
                                                         : ScenarioKind::actuator;
  if (auto variants = top.strings("variants", models::kinetics_names)) {
    s.variants.clear();
    for (const auto& v : *variants) s.variants.push_back(models::kinetics_from_string(v));
  }
  const auto t_end = top.number("t_end", "s", 0.0, 1e9, true, true);
  if (t_end) s.t_end_s = *t_end;

  s.parameters_source = top.text("parameters", false).value_or("default");
  if (s.parameters_source != "default") {
    std::filesystem::path p = s.parameters_source;
    if (p.is_relative()) p = base_directory / p;
    try {
      s.parameters_text = read(p.string());
      s.parameters = simulation::parse_parameters(s.parameters_text, p.string());
      s.parameters_source = p.string();
    } catch (const io::InputError& e) {
      top.problem("parameters", std::string("names a parameter file that cannot be used:\n") + e.what());
    }
  }

  const bool has_current = top.has("current"), has_pwm = top.has("pwm");
  const bool has_voltage = top.has("voltage") || has_current || has_pwm;
  const bool has_temperature = top.has("temperature");
  const bool has_stress = top.has("stress"), has_controller = top.has("controller");
  if (!kind_known) {
    // The rules between tables depend on the kind; with a bad kind they
    // would only add false problems.
  } else if (s.kind == ScenarioKind::actuator) {
    if (int(top.has("voltage")) + int(has_current) + int(has_pwm) + int(has_temperature) +
            int(has_controller) != 1)
      top.problem("voltage", "an actuator scenario needs exactly one of [voltage], [current], [pwm], "
                             "[temperature] and [controller]");
    if (has_stress) top.problem("stress", "only a material_point scenario has a [stress] table");
  } else {
    if (has_voltage) {
      const std::string table = has_current ? "current" : has_pwm ? "pwm" : "voltage";
      top.problem(table, "a material_point scenario has no [" + table + "] table");
    }
    if (has_controller) top.problem("controller", "a material_point scenario has no [controller] table");
    if (!has_temperature) top.problem("temperature", "a material_point scenario needs [temperature]");
    if (!has_stress) top.problem("stress", "a material_point scenario needs [stress]");
  }
  if (has_voltage) {
    s.drive = models::ThermalDrive::voltage;
    read_electrical_drive(root, has_current ? "current" : has_pwm ? "pwm" : "voltage", t_end.has_value(), s,
                          source_name, problems);
  }
  if (has_temperature) {
    s.drive = models::ThermalDrive::prescribed_temperature;
    if (auto p = read_profile(root, "temperature", "degC", -273.15, 1000.0, s.t_end_s, source_name, problems))
      s.temperature_c = *p;
  }
  if (has_stress) {
    if (auto p = read_profile(root, "stress", "MPa", 0.0, 2000.0, s.t_end_s, source_name, problems)) {
      s.sigma_mpa = *p;
      if (has_temperature) check_breakpoints_apart(s.temperature_c, s.sigma_mpa, s.t_end_s, source_name, problems);
    }
  }

  // Where the settings of the work limits came from (checked at the end).
  Origin period_origin = Origin::defaulted, interval_origin = Origin::defaulted;
  Origin step_origin = Origin::defaulted;
  bool max_evaluations_given = false;  // solver.max_evaluations (for the message)
  auto sub_table = [&](const std::string& key) -> const TomlValue* {
    if (!top.has(key)) return nullptr;
    const TomlValue& t = root.as_table().at(key);
    if (!t.is_table()) {
      top.problem(key, "must be a table, got " + io::describe(t));
      return nullptr;
    }
    return &t;
  };
  if (has_controller && s.kind == ScenarioKind::actuator) {
    if (const TomlValue* t = sub_table("controller")) {
      TableReader r(*t, "controller", source_name, problems);
      r.reject_unknown({"law", "reference", "reference_m", "period", "gains", "pid_form", "anti_windup",
                        "sensor"});
      ControllerSpec c;
      // The rotary load's loop runs on the angle in degrees, a linear
      // load's on the displacement in metres (simulation/closed_loop.h);
      // each refuses the other's keys by name.
      const models::LoadKind load = s.parameters.load.kind;
      const bool angle = loop_output(load) == LoopOutput::angle_deg;
      const std::string load_says =
          std::string("the parameters' load.type is \"") + models::to_string(load) + "\"";
      auto refuse = [&](TableReader& reader, const std::string& key, const std::string& instead) {
        if (!reader.has(key)) return false;
        reader.problem(key, std::string(angle ? "is a linear load's key (in metres); "
                                              : "is the rotary load's key (in degrees); ") +
                                load_says + ": use " + instead);
        return true;
      };
      if (auto v = r.choice("law", scenario_control_law_names, true)) {
        c.law = *v;
        if (!angle && c.law == "pid_zn")
          r.problem("law", "pid_zn's ultimate-gain search is set up for the rotary load's angle; " + load_says +
                               ": use tdc, smcte, smcte_bl, relay or pid_tdc");
      }
      // The settling band of MODEL.md §4 is 2 % of the reference: a zero
      // step has no settling time.
      if (angle) {
        refuse(r, "reference_m", "reference [deg], in (0, 180]");
        if (auto v = r.number("reference", "deg", 0.0, 180.0, false, true)) c.reference_deg = *v;
      } else {
        // No default: an angle's 80° has no counterpart on a slider.
        if (!refuse(r, "reference", "reference_m [m], in (0, 1]"))
          if (auto v = r.number("reference_m", "m", 0.0, 1.0, true, true)) c.reference_m = *v;
      }
      const auto period = r.number("period", "s", 0.0, 1.0, false, true);
      if (period) c.period_s = *period;
      period_origin = origin(r, "period", period);
      if (auto v = r.choice("pid_form", {"parallel", "i_pd"}, false)) c.pid_form = *v;
      if (auto v = r.boolean("anti_windup", false)) c.anti_windup = *v;
      if (auto v = r.text("gains", false)) {
        c.gains = *v;
        if (c.gains != "default") {
          std::filesystem::path g = c.gains;
          if (g.is_relative()) g = base_directory / g;
          c.gains = g.string();
        }
      }
      // Read and checked now, not when the run starts: a bad gain file is
      // bad input and must be refused before any output exists; and the
      // run uses, and its output stores, exactly this text. The embedded
      // default is the binary's unless a reader supplies another (smasim
      // rerun: the stored copy).
      c.gains_source = c.gains == "default" ? std::string(kEmbeddedDefaultGains) : c.gains;
      if (!angle && c.gains == "default")
        r.problem("gains", "the default gains are per degree, for the rotary load's angle; " + load_says +
                               ": name a gain file per metre ([tdc] b_hat_m, zeta, omega_n and [smcte] "
                               "phi_m; data/gains/linear_pwm.toml)");
      else if (c.gains != "default" || read_file) {
        try {
          c.gains_text = read(c.gains_source);
          (void)parse_gains(c.gains_text, c.gains_source, loop_output(load));
        } catch (const io::InputError& e) {
          r.problem("gains", std::string("names a gain file that cannot be used:\n") + e.what());
        }
      }
      if (r.has("sensor")) {
        const TomlValue& sensor = t->as_table().at("sensor");
        if (!sensor.is_table()) {
          r.problem("sensor", "must be a table, got " + io::describe(sensor));
        } else {
          TableReader sr(sensor, "controller.sensor", source_name, problems);
          sr.reject_unknown({"resolution", "noise_std", "resolution_m", "noise_std_m", "seed"});
          if (angle) {
            refuse(sr, "resolution_m", "resolution [deg], in [0, 10]");
            refuse(sr, "noise_std_m", "noise_std [deg], in [0, 10]");
            if (auto v = sr.number("resolution", "deg", 0.0, 10.0, false)) c.sensor_resolution_deg = *v;
            if (auto v = sr.number("noise_std", "deg", 0.0, 10.0, false)) c.sensor_noise_std_deg = *v;
          } else {
            refuse(sr, "resolution", "resolution_m [m], in [0, 0.01]");
            refuse(sr, "noise_std", "noise_std_m [m], in [0, 0.01]");
            if (auto v = sr.number("resolution_m", "m", 0.0, 0.01, false)) c.sensor_resolution_m = *v;
            if (auto v = sr.number("noise_std_m", "m", 0.0, 0.01, false)) c.sensor_noise_std_m = *v;
          }
          if (auto v = sr.integer("seed", 0, 4294967295L, false)) c.sensor_seed = *v;
        }
      }
      s.controller = c;
    }
  }
  if (const TomlValue* t = sub_table("output")) {
    TableReader r(*t, "output", source_name, problems);
    r.reject_unknown({"interval", "every"});
    // Checked against t_end only when t_end itself was read.
    const auto interval = r.number("interval", "s", 0.0, t_end ? s.t_end_s : 1e9, false, true);
    if (interval) s.output_interval_s = *interval;
    interval_origin = origin(r, "interval", interval);
    // Decimation of the stored rows (simulation::DecimatingSink): a count, so
    // an integer; 1e9 is more rows than any run may have.
    if (auto every = r.integer("every", 1, 1000000000L, false)) s.output_every = static_cast<std::size_t>(*every);
  } else if (t_end) {
    s.output_interval_s = std::min(s.output_interval_s, s.t_end_s);
  }
  if (const TomlValue* t = sub_table("solver")) {
    TableReader r(*t, "solver", source_name, problems);
    r.reject_unknown({"name", "method", "rtol", "atol", "max_steps", "max_step", "step", "double_crossings",
                      "max_evaluations"});
    read_integrator_choice(r, s.solver);
    if (auto v = r.choice("double_crossings", {"locate", "warn", "off"}, false))
      s.solver.double_crossings = *v == "locate" ? solver::DoubleCrossingCheck::locate
                                  : *v == "warn" ? solver::DoubleCrossingCheck::warn
                                                 : solver::DoubleCrossingCheck::off;
    const auto step = r.number("step", "s", 0.0, 10.0, false, true);
    if (step) s.solver.fixed_step_s = *step;
    step_origin = origin(r, "step", step);
    if (auto v = r.number("rtol", "1", 1e-14, 1e-2, false)) s.solver.relative_tolerance = *v;
    if (auto v = r.number("atol", "1", 0.0, 1.0, false, true)) s.solver.absolute_tolerance = *v;
    if (auto v = r.integer("max_steps", 1, 100000000, false)) s.solver.max_steps = *v;
    if (auto v = r.number("max_step", "s", 0.0, 1e9, false)) s.solver.max_step_s = *v;
    if (auto v = r.integer("max_evaluations", 1, 1000000000000L, false)) {
      s.solver.max_evaluations = *v;
      max_evaluations_given = true;
    }
  }
  if (const TomlValue* t = sub_table("events")) {
    TableReader r(*t, "events", source_name, problems);
    r.reject_unknown({"max_events_in_window", "window"});
    if (auto v = r.integer("max_events_in_window", 1, 1000000, false))
      s.chattering.max_events = static_cast<int>(*v);
    if (auto v = r.number("window", "s", 0.0, 1e9, false, true)) s.chattering.window_s = *v;
  }

  if (const TomlValue* t = sub_table("initial")) read_initial(*t, s, source_name, problems);

  if (s.controller && s.t_end_s < s.controller->period_s)
    top.problem("t_end", "must cover at least one control period");
  if (t_end) {
    // On the values in effect, defaults included: t_end = 1e9 s with the
    // default 0.05 s interval would be 2e10 rows. Checked only for what
    // the run uses; a closed loop writes a row per sample, not per interval.
    if (s.controller) {
      require_at_most(problems, source_name, "controller.period", s.controller->period_s,
                      period_origin, s.t_end_s, kMaxOutputRows, "must be",
                      "samples, one output row each");
    } else {
      require_at_most(problems, source_name, "output.interval", s.output_interval_s,
                      interval_origin, s.t_end_s, kMaxOutputRows, "must be", "output rows");
    }
    const solver::IntegratorCapabilities& can = solver::integrator_entry(s.solver.name).capabilities;
    if (can.fixed_step) {
      require_at_most(problems, source_name, "solver.step", s.solver.fixed_step_s, step_origin,
                      s.t_end_s, kMaxForcedSteps, "must be", s.solver.name + " steps");
      // The work the step forces, known before the run: refused here rather
      // than found after hours at the driver's evaluation limit.
      const double least_evaluations = can.evaluations_per_step * (s.t_end_s / s.solver.fixed_step_s);
      // (One problem per key: a step already over kMaxForcedSteps says so.)
      if (step_origin != Origin::invalid && s.solver.fixed_step_s >= s.t_end_s / kMaxForcedSteps &&
          least_evaluations > static_cast<double>(s.solver.max_evaluations))
        problems.push_back(io::input_problem(
            source_name, "solver.step",
            s.solver.name + " at step " + io::format_float(s.solver.fixed_step_s) + " s over t_end = " +
                io::format_float(s.t_end_s) + " s needs at least " + io::format_float(least_evaluations) +
                " right-hand-side evaluations (" + std::to_string(can.evaluations_per_step) +
                " per step), more than solver.max_evaluations = " +
                io::format_float(static_cast<double>(s.solver.max_evaluations)) +
                (max_evaluations_given ? "" : " (the default)") +
                ": raise max_evaluations (at most 1e12) or the step"));
    }
    if (s.solver.max_step_s > 0.0)
      require_at_most(problems, source_name, "solver.max_step", s.solver.max_step_s, Origin::given, s.t_end_s,
                      kMaxForcedSteps, "must be 0 (no limit) or", "steps");
  }
  if (!problems.empty()) throw io::InputError(io::join(problems));
  return s;
}

Scenario load_scenario(const std::filesystem::path& path) {
  return parse_scenario(io::read_input_file(path), path.string(), path.parent_path());
}

}  // namespace smasim::simulation
