// The sampled closed loop on the IDA plant (MODEL.md §2–4, §6): the
// operating point and gain sensitivity MODEL.md's independent
// implementation found, anti-windup on the plant, the sensor's effect on
// the metrics, and the paper command's file layout.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "io/hdf5_file.h"
#include "io/input_error.h"
#include "simulation/closed_loop.h"
#include "simulation/embedded_data.h"
#include "simulation/gains_file.h"
#include "simulation/scenario_run.h"
#include "validation/paper_study.h"

#include <sstream>

using namespace smasim;
using simulation::ClosedLoopResult;
using simulation::ClosedLoopSettings;
using simulation::ControlLaw;
namespace fs = std::filesystem;

namespace {

ClosedLoopResult step(ClosedLoopSettings s) {
  ClosedLoopResult r =
      simulation::simulate_closed_loop(models::PlantParameters{}, models::KineticsVariant::modified, s);
  EXPECT_TRUE(r.trajectory.driver.completed) << r.trajectory.driver.message;
  return r;
}

ClosedLoopSettings tdc(double b_hat, double omega_n) {
  ClosedLoopSettings s;
  s.law = ControlLaw::tdc;
  s.gains.b_hat = b_hat;
  s.gains.zeta = 1.0;
  s.gains.omega_n = omega_n;
  return s;
}

}  // namespace

TEST(ClosedLoop, TdcAtTheMODEL6GainsSettlesInAboutThreeSeconds) {
  // MODEL.md §6: ω_n = 2.75, b̂ = 350 settles in 3.1 s with ≈ 60 process
  // changes; b̂ = 300 in 15.9 s (the inert gap makes it that sensitive).
  const ClosedLoopResult fast = step(tdc(350.0, 2.75));
  ASSERT_TRUE(fast.measured_metrics.settled);
  EXPECT_NEAR(fast.measured_metrics.t_settle_s, 3.1, 0.3);
  EXPECT_NEAR(static_cast<double>(fast.trajectory.changes.size()), 60.0, 15.0);
  const ClosedLoopResult slow = step(tdc(300.0, 2.75));
  ASSERT_TRUE(slow.measured_metrics.settled);
  EXPECT_NEAR(slow.measured_metrics.t_settle_s, 15.9, 1.5);
  // The operating point sits on the heating branch: T ≈ 57.4 °C, ξ ≈ 0.29,
  // σ ≈ 190 MPa at 80° (MODEL.md §6), a few seconds after settling.
  const auto& tr = fast.trajectory;
  std::size_t i = 0;
  while (i < tr.t.size() && tr.t[i] < 6.0) ++i;
  EXPECT_NEAR(tr.xi[i], 0.29, 0.03);
  EXPECT_NEAR(tr.sigma[i], 190.0, 5.0);
}

TEST(ClosedLoop, CommandsStayInsideTheirClampsAndTheVoltageBelowVmax) {
  for (ControlLaw law : {ControlLaw::tdc, ControlLaw::smcte, ControlLaw::relay, ControlLaw::pid_tdc}) {
    ClosedLoopSettings s = tdc(350.0, 2.75);
    s.law = law;
    s.t_end_s = 20.0;
    const ClosedLoopResult r = step(s);
    for (double u : r.u) {
      EXPECT_GE(u, 0.0);
      EXPECT_LE(u, r.u_max);
    }
    for (double v : r.voltage) {
      EXPECT_GE(v, 0.0);
      EXPECT_LE(v, 4.0 + 1e-12);
    }
    // The samples are exactly t_k = kL.
    for (std::size_t k = 0; k < r.t_sample.size(); ++k) EXPECT_NEAR(r.t_sample[k], 0.05 * k, 1e-9);
  }
}

TEST(ClosedLoop, AntiWindupReducesTheOvershootAfterASaturatedTransient) {
  // The parallel PID's proportional kick saturates the inner loop at 4 V
  // for the first second or two; without back-calculation its integrator
  // winds up and the angle overshoots further.
  ClosedLoopSettings s = tdc(350.0, 2.75);
  s.law = ControlLaw::pid_tdc;
  s.t_end_s = 30.0;
  auto peak = [](const ClosedLoopResult& r) {
    return *std::max_element(r.theta_true_deg.begin(), r.theta_true_deg.end()) - 80.0;
  };
  s.anti_windup = true;
  const ClosedLoopResult with = step(s);
  s.anti_windup = false;
  const ClosedLoopResult without = step(s);
  EXPECT_LT(peak(with), peak(without));
  EXPECT_GT(peak(without) - peak(with), 0.5);  // a real difference, in degrees
}

TEST(ClosedLoop, IpdPidEqualsTdcOnThePlantWhileTheClampIsInactive) {
  // MODEL.md §3: summing TDC's increments gives the I-PD PID; on the plant
  // the sequences agree until a clamp first acts.
  ClosedLoopSettings s = tdc(350.0, 2.75);
  s.t_end_s = 20.0;
  const ClosedLoopResult t = step(s);
  s.law = ControlLaw::pid_tdc;
  s.pid_form = controllers::PidForm::i_pd;
  const ClosedLoopResult p = step(s);
  std::size_t compared = 0;
  for (std::size_t k = 0; k < t.u.size(); ++k) {
    if (t.u[k] <= 0.0 || t.u[k] >= t.u_max || p.u[k] <= 0.0 || p.u[k] >= p.u_max) break;
    EXPECT_NEAR(p.u[k], t.u[k], 1e-8 * std::max(1.0, std::abs(t.u[k]))) << "sample " << k;
    ++compared;
  }
  EXPECT_GT(compared, 100u);
}

TEST(ClosedLoop, NoiseIsSeededAndReproducible) {
  ClosedLoopSettings s = tdc(350.0, 2.75);
  s.t_end_s = 10.0;
  s.sensor.noise_std_deg = 0.05;
  s.sensor.seed = 42;
  const ClosedLoopResult a = step(s), b = step(s);
  EXPECT_EQ(a.measured_deg, b.measured_deg);
  EXPECT_EQ(a.trajectory.theta, b.trajectory.theta);
  s.sensor.seed = 43;
  EXPECT_NE(step(s).measured_deg, a.measured_deg);
}

TEST(GainsFile, DefaultGainsAreTheTunedOnesAndBadFilesAreRejected) {
  // The embedded gains are the committed file's (which tests/test_tuning_study.cpp
  // regenerates with `smasim tune`), ζ = 1 as the tuning fixes it.
  const simulation::ControllerGains g = simulation::default_gains();
  const simulation::ControllerGains committed =
      simulation::load_gains(fs::path(SMASIM_SOURCE_DIR) / "data/gains/default.toml");
  EXPECT_EQ(g.b_hat, committed.b_hat);
  EXPECT_EQ(g.zeta, 1.0);
  EXPECT_EQ(g.zeta, committed.zeta);
  EXPECT_EQ(g.omega_n, committed.omega_n);
  EXPECT_EQ(g.phi, committed.phi);
  EXPECT_THROW(simulation::parse_gains("[tdc]\nb_hat = 1\nzeta = 0.5\nomega_n = 2\n[smcte]\nphi = 1\n", "g.toml"),
               io::InputError);
  try {
    simulation::parse_gains("[tdc]\nb_hat = -1\nzeta = 1\nomega_n = 2\nkp = 3\n", "g.toml");
    FAIL();
  } catch (const io::InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("g.toml: tdc.b_hat:"), std::string::npos) << m;
    EXPECT_NE(m.find("g.toml: tdc.kp: unknown key"), std::string::npos) << m;
    EXPECT_NE(m.find("g.toml: smcte: table is required"), std::string::npos) << m;
  }
  // What gains_to_toml writes reads back.
  const simulation::ControllerGains back =
      simulation::parse_gains(simulation::gains_to_toml(g, "round trip"), "rt.toml");
  EXPECT_EQ(back.b_hat, g.b_hat);
  EXPECT_EQ(back.omega_n, g.omega_n);
  EXPECT_EQ(back.phi, g.phi);
}

namespace {
std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// The paper study on two threads (`dir`/threads, by the command) equals
/// the serial one (`dir`/serial, in process) bit for bit, wall times aside
/// (each independent run writes its own slot: simulation/parallel_for.h).
void expect_paper_serial_equals_threads(const fs::path& dir) {
  EXPECT_EQ(read_text(dir / "serial" / "table1.txt"), read_text(dir / "threads" / "table1.txt"));
  const fs::path a = dir / "serial" / "paper.h5", b = dir / "threads" / "paper.h5";
  const std::vector<std::string> runs = io::list_runs(a);
  ASSERT_EQ(runs, io::list_runs(b));
  ASSERT_GE(runs.size(), 10u);  // the hysteresis runs, the search, six loops
  for (const std::string& path : runs) {
    SCOPED_TRACE(path);
    const io::RunRecord x = io::read_run(a, path), y = io::read_run(b, path);
    ASSERT_EQ(x.channels.size(), y.channels.size());
    for (std::size_t c = 0; c < x.channels.size(); ++c) {
      EXPECT_EQ(x.channels[c].name, y.channels[c].name);
      EXPECT_EQ(x.channels[c].values, y.channels[c].values) << x.channels[c].name;  // bitwise
    }
    ASSERT_EQ(x.events.size(), y.events.size());
    for (std::size_t e = 0; e < x.events.size(); ++e) {
      EXPECT_EQ(x.events[e].t, y.events[e].t);
      EXPECT_EQ(x.events[e].xi_after, y.events[e].xi_after);
    }
    ASSERT_EQ(x.metrics.size(), y.metrics.size());
    for (std::size_t k = 0; k < x.metrics.size(); ++k) EXPECT_EQ(x.metrics[k].value, y.metrics[k].value) << x.metrics[k].name;
    ASSERT_EQ(x.stats.size(), y.stats.size());
    for (std::size_t k = 0; k < x.stats.size(); ++k) {
      if (x.stats[k].name != "wall_time") {
        EXPECT_EQ(x.stats[k].value, y.stats[k].value) << x.stats[k].name;
      }
    }
    EXPECT_EQ(x.attributes, y.attributes);
  }
}
}  // namespace

TEST(PaperCommand, EveryControllerGroupHoldsItsTrajectoriesAndMetrics) {
  // One study run by the command on two threads, checked here, and
  // compared with a serial run (the study is run twice in all: it is among
  // the suite's dearest tests, under the sanitizers most of all).
  const fs::path root = fs::temp_directory_path() / ("smasim_paper_" + std::to_string(getpid()));
  const fs::path dir = root / "threads";
  fs::remove_all(root);
  const std::string command =
      std::string(SMASIM_BINARY) + " paper --no-plots --threads 2 -o " + dir.string() + " > /dev/null 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0);
  std::ostringstream serial_log;
  ASSERT_EQ(validation::run_paper_study({.output_directory = root / "serial", .plots = false, .threads = 1}, serial_log),
            0)
      << serial_log.str();
  expect_paper_serial_equals_threads(root);
  const fs::path file = dir / "paper.h5";
  EXPECT_EQ(io::read_file_status(file), "complete");
  EXPECT_TRUE(fs::exists(dir / "table1.txt"));
  for (const char* name : {"tdc", "smcte", "smcte_bl", "relay", "pid_zn", "pid_tdc"}) {
    const io::RunRecord r = io::read_run(file, name);
    for (const char* channel : {"t", "theta", "T", "V", "u", "measured"}) {
      const auto it = std::find_if(r.channels.begin(), r.channels.end(),
                                   [&](const io::Channel& c) { return c.name == channel; });
      ASSERT_NE(it, r.channels.end()) << name << "/" << channel;
      EXPECT_FALSE(it->units.empty());
      EXPECT_GT(it->values.size(), 1000u) << name << "/" << channel;
    }
    for (const char* metric : {"t_settle", "mean_error", "delta_error", "delta_error_dot",
                               "chattering", "true_t_settle", "true_delta_error"}) {
      EXPECT_NE(std::find_if(r.metrics.begin(), r.metrics.end(),
                             [&](const io::Scalar& m) { return m.name == metric; }),
                r.metrics.end())
          << name << " " << metric;
    }
  }
  // table1.txt is the file's metrics, formatted: the T_settle row holds each
  // controller's "measured [true]" settling time, in Table 1's order.
  std::ifstream table_file(dir / "table1.txt");
  std::string line, settle_row;
  while (std::getline(table_file, line))
    if (line.rfind("T_settle (s)", 0) == 0) settle_row = line;
  ASSERT_FALSE(settle_row.empty());
  auto metric = [&](const io::RunRecord& r, const std::string& name) {
    for (const io::Scalar& m : r.metrics)
      if (m.name == name) return m.value;
    ADD_FAILURE() << "no metric " << name << " in " << r.path;
    return std::nan("");
  };
  auto seconds = [](double v) {
    if (std::isinf(v)) return std::string(">100");
    char text[32];
    std::snprintf(text, sizeof text, "%.2f", v);
    return std::string(text);
  };
  std::size_t at = 0;
  for (const char* name : {"pid_zn", "tdc", "pid_tdc", "smcte", "smcte_bl", "relay"}) {
    const io::RunRecord r = io::read_run(file, name);
    const std::string cell = seconds(metric(r, "t_settle")) + " [" + seconds(metric(r, "true_t_settle")) + "]";
    const std::size_t found = settle_row.find(cell, at);
    EXPECT_NE(found, std::string::npos) << name << ": " << cell << " not in " << settle_row;
    if (found != std::string::npos) at = found + cell.size();
  }
  // The tdc group is the default-gain TDC step simulated afresh.
  ClosedLoopSettings tdc_settings;
  tdc_settings.gains = simulation::default_gains();
  const ClosedLoopResult fresh = step(tdc_settings);
  const io::RunRecord tdc_group = io::read_run(file, "tdc");
  ASSERT_TRUE(fresh.measured_metrics.settled);
  EXPECT_EQ(metric(tdc_group, "t_settle"), fresh.measured_metrics.t_settle_s);
  EXPECT_EQ(metric(tdc_group, "delta_error"), fresh.measured_metrics.delta_error_deg);
  EXPECT_EQ(metric(tdc_group, "chattering"), static_cast<double>(fresh.measured_metrics.chattering));
  // The metrics are attributes of the group too, for h5dump -a / h5py .attrs.
  const std::string dump = "h5dump -a /tdc/t_settle " + file.string() + " > /dev/null 2>&1";
  EXPECT_EQ(std::system(dump.c_str()), 0);
  fs::remove_all(root);
}

TEST(ClosedLoopScenario, AntiWindupAndPidFormAreScenarioOptions) {
  // Each option reaches the closed loop: a scenario run with it is the
  // settings-level run with it (sample for sample), and switching it
  // changes the response by more than round-off.
  const simulation::Scenario base = simulation::embedded_scenario("step_tdc");
  std::ostringstream log;
  const auto tdc_run = simulation::run_scenario(base, models::KineticsVariant::modified, "step/tdc", log);
  ASSERT_TRUE(tdc_run.completed) << tdc_run.message;
  simulation::Scenario s = base;
  s.controller->law = "pid_tdc";
  s.t_end_s = 30.0;
  auto samples = [](const io::RunRecord& r) {
    const auto it = std::find_if(r.channels.begin(), r.channels.end(),
                                 [](const io::Channel& c) { return c.name == "theta_sample_deg"; });
    EXPECT_NE(it, r.channels.end()) << r.path;
    return it == r.channels.end() ? std::vector<double>{} : it->values;
  };
  auto peak = [](const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); };
  // The base scenario's settings (solver, sensor, gains) with the two
  // options set here, not through the scenario.
  ClosedLoopSettings settings = simulation::closed_loop_settings(base);
  settings.law = ControlLaw::pid_tdc;
  settings.t_end_s = 30.0;
  struct Case {
    bool anti_windup;
    const char* pid_form;
  };
  std::vector<std::vector<double>> runs;
  for (const Case c : {Case{true, "parallel"}, Case{false, "parallel"}, Case{true, "i_pd"}}) {
    s.controller->anti_windup = c.anti_windup;
    s.controller->pid_form = c.pid_form;
    const auto run = simulation::run_scenario(s, models::KineticsVariant::modified, "x", log);
    ASSERT_TRUE(run.completed) << run.message;
    EXPECT_EQ(run.record.attributes.at("anti_windup"), c.anti_windup ? "on" : "off");
    settings.anti_windup = c.anti_windup;
    settings.pid_form = std::string(c.pid_form) == "i_pd" ? controllers::PidForm::i_pd : controllers::PidForm::parallel;
    std::vector<double> direct = step(settings).theta_true_deg;
    EXPECT_EQ(samples(run.record), direct) << c.anti_windup << " " << c.pid_form;
    runs.push_back(std::move(direct));
  }
  // Anti-windup off: the saturated start winds the integrator up and the
  // angle overshoots further (ClosedLoop.AntiWindupReduces… on the settings).
  EXPECT_GT(peak(runs[1]) - peak(runs[0]), 0.5);
  // I-PD has no proportional kick at the step (MODEL.md §3): a different
  // response from the first sample on which the kick acts.
  EXPECT_GT(std::abs(peak(runs[2]) - peak(runs[0])), 0.1);
}
