// The hysteresis scenarios (MODEL.md §6, paper Figs. 3–4) end to end: the
// numbers MODEL.md's independent implementation found, the algebraic
// constraints at every row, continuity of the modified model, the original
// model's jumps, and the HDF5 file read back with and without smasim.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "io/hdf5_file.h"
#include "models/wire_actuator.h"
#include "simulation/embedded_data.h"
#include "validation/hysteresis_study.h"
#include "simulation/simulation.h"

using namespace smasim;
using simulation::SimulationResult;
namespace fs = std::filesystem;

namespace {

SimulationResult run(const std::string& scenario, models::KineticsVariant variant) {
  const simulation::Scenario s = simulation::embedded_scenario(scenario);
  SimulationResult r = simulation::simulate(s, variant);
  EXPECT_TRUE(r.driver.completed) << r.driver.message;
  return r;
}

/// Largest |F4| (MPa) and |F5| over the rows of an actuator run (MODEL.md §1.6).
std::pair<double, double> actuator_constraint_residuals(const SimulationResult& r) {
  const models::WireActuator plant(models::PlantParameters{}, r.variant);
  double f4 = 0, f5 = 0;
  for (std::size_t i = 0; i < r.t.size(); ++i) {
    models::KineticsState k;
    k.process = static_cast<models::TransformationProcess>(r.process[i]);
    k.xi_m = k.xi_a = k.xi_hold = r.memory[i];
    f4 = std::max(f4, std::abs(r.sigma[i] - plant.constitutive_stress(r.theta[i], r.temperature[i], r.xi[i])));
    f5 = std::max(f5, std::abs(r.xi[i] - plant.kinetics().branch(k, r.temperature[i], r.sigma[i]).xi));
  }
  return {f4, f5};
}

std::string run_command(const std::string& command, int* status) {
  std::string output;
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  char buffer[4096];
  while (pipe && fgets(buffer, sizeof buffer, pipe)) output += buffer;
  const int rc = pipe ? pclose(pipe) : -1;
  *status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  return output;
}

}  // namespace

TEST(MajorLoop, TransformationTemperaturesAndStrokeAsMODEL6) {
  const SimulationResult r = run("major_loop", models::KineticsVariant::modified);
  ASSERT_EQ(r.changes.size(), 4u);  // MODEL.md §6: 4 events in all
  const validation::MajorLoopSummary s = validation::summarize_major_loop(r);
  EXPECT_NEAR(s.ma_start_c, 45.4, 0.05);
  EXPECT_NEAR(s.ma_end_c, 63.9, 0.05);
  EXPECT_NEAR(s.am_start_c, 44.1, 0.05);
  EXPECT_NEAR(s.am_end_c, 27.8, 0.05);
  EXPECT_NEAR(s.stroke_deg, 113.9, 0.05);
  // ξ = 0 at the end of M→A (σ ≈ 206 MPa there), 1 at the end of A→M.
  EXPECT_NEAR(r.changes[1].xi_after, 0.0, 1e-12);
  EXPECT_NEAR(r.changes[3].xi_after, 1.0, 1e-12);
}

TEST(HysteresisScenarios, AlgebraicConstraintsHoldAtEveryRow) {
  for (const char* name : {"major_loop", "minor_actuator"}) {
    for (const auto variant : {models::KineticsVariant::modified, models::KineticsVariant::original}) {
      const SimulationResult r = run(name, variant);
      const auto [f4, f5] = actuator_constraint_residuals(r);
      // Both hold to IDA's tolerances (rtol 1e-8 in these scenarios): F4
      // (linear in y) to the Newton tolerance in the weighted norm, about
      // rtol·|σ| with |σ| ≤ 250 MPa; F5 (nonlinear) to the interpolation
      // error of the dense output, about rtol.
      const double rtol = simulation::embedded_scenario(name).solver.relative_tolerance;
      EXPECT_LT(f4, 10.0 * rtol * 250.0) << name;
      EXPECT_LT(f5, 10.0 * rtol) << name;
    }
  }
}

TEST(MinorLoops, ModifiedModelIsContinuousAtEveryProcessChange) {
  for (const char* name : {"minor_isobaric", "minor_actuator"}) {
    const SimulationResult r = run(name, models::KineticsVariant::modified);
    ASSERT_GE(r.changes.size(), 6u) << name;  // reversals inside both bands
    for (const models::ProcessChange& c : r.changes)
      EXPECT_LE(std::abs(c.xi_after - c.xi_before), 1e-9) << name << " at t = " << c.t;
    // Continuity also along the trajectory: the before/after rows of every
    // change carry the same ξ.
    for (std::size_t i = 1; i < r.t.size(); ++i) {
      if (r.row_kind[i] == static_cast<int>(solver::RowKind::after_event)) {
        EXPECT_LE(std::abs(r.xi[i] - r.xi[i - 1]), 1e-9) << name << " at t = " << r.t[i];
      }
    }
  }
}

// The original model's jumps in the isobaric minor loop (MODEL.md §6 (a),
// data/scenarios/minor_isobaric.toml) in closed form, from MODEL.md §1.4–1.5
// alone. At constant σ = σ_0 the effective temperatures are T − σ/C, so with
// a_A = π/(A_f − A_s), a_M = π/(M_s − M_f), u_A(T) = a_A (T − σ/C_A − A_s),
// u_M(T) = a_M (T − σ/C_M − M_f), and the branches of §1.4:
//   t = 0…10 s, 20 → 53 °C, heating from ξ = 1: MA from τ_A = A_s with
//     ξ_M = ξ at the start of this heating = 1, so ξ(53) = (1 + cos u_A(53))/2.
//   t = 10…20 s, 53 → 50 °C, cooling: MA needs heating, AM needs τ_M ≤ M_s
//     (53 − 150/8 = 34.25 > 18.4): none, ξ_hold = ξ(53).
//   t = 20 s, re-heating at 50 °C: MA is admissible at once (τ_A = 39.13 in
//     the band) and its memory is ξ at the start of this heating, ξ_M = ξ(53),
//     with no continuity correction, so ξ drops from ξ(53) to
//     ξ(53)(1 + cos u_A(50))/2: a jump of ξ(53)(1 − cos u_A(50))/2 ≈ 0.106.
//   t = 30…40 s, 58 → 32 °C, cooling: MA stops; AM from τ_M = M_s with
//     ξ_A = ξ at the start of this cooling = ξ(58) = ξ(53)(1 + cos u_A(58))/2
//     (continuous, since the cooling branch equals ξ_A at τ_M = M_s), so
//     ξ(32) = (1 + ξ_A)/2 + (1 − ξ_A)/2 cos u_M(32).
//   t = 40…50 s, 32 → 35 °C, heating below the A band: none, ξ_hold = ξ(32).
//   t = 50 s, re-cooling at 35 °C (τ_M = 16.25 in the band): AM with
//     ξ_A = ξ(32), ξ jumps from ξ(32) to (1 + ξ(32))/2 + (1 − ξ(32))/2 cos u_M(35).
// Both jumps happen at breakpoints, where the prescribed T is exact, so the
// simulation reproduces them to round-off whatever the tolerances.
namespace {

struct OriginalIsobaricJumps {
  double reheat_xi_before, reheat_xi_after;  // t = 20 s
  double recool_xi_before, recool_xi_after;  // t = 50 s
};

OriginalIsobaricJumps original_isobaric_jumps_closed_form() {
  const models::MaterialParameters m = models::PlantParameters{}.material;
  const double sigma = models::PlantParameters{}.rig.preload_stress_mpa;  // the scenario's 150 MPa
  const double pi = std::acos(-1.0);
  const double a_a = pi / (m.austenite_finish_c - m.austenite_start_c);
  const double a_m = pi / (m.martensite_start_c - m.martensite_finish_c);
  auto u_a = [&](double T) { return a_a * (T - sigma / m.stress_influence_a_mpa_per_c - m.austenite_start_c); };
  auto u_m = [&](double T) { return a_m * (T - sigma / m.stress_influence_m_mpa_per_c - m.martensite_finish_c); };
  auto cooling = [&](double T, double xi_a) { return 0.5 * (1 + xi_a) + 0.5 * (1 - xi_a) * std::cos(u_m(T)); };
  const double xi_53 = 0.5 * (1 + std::cos(u_a(53.0)));
  const double xi_58 = 0.5 * xi_53 * (1 + std::cos(u_a(58.0)));
  const double xi_32 = cooling(32.0, xi_58);
  return {xi_53, 0.5 * xi_53 * (1 + std::cos(u_a(50.0))), xi_32, cooling(35.0, xi_32)};
}

}  // namespace

TEST(MinorLoops, OriginalModelIsobaricJumpsMatchTheClosedForm) {
  const OriginalIsobaricJumps expected = original_isobaric_jumps_closed_form();
  // The closed form is the "about 0.1" of MODEL.md §6 (a).
  ASSERT_NEAR(expected.reheat_xi_before - expected.reheat_xi_after, 0.106, 0.001);
  const SimulationResult r = run("minor_isobaric", models::KineticsVariant::original);
  std::vector<models::ProcessChange> jumps;
  for (const models::ProcessChange& c : r.changes)
    if (std::abs(c.xi_after - c.xi_before) > 1e-9) jumps.push_back(c);
  ASSERT_EQ(jumps.size(), 2u);  // the re-heating in the A band, the re-cooling in the M band
  EXPECT_EQ(jumps[0].t, 20.0);
  EXPECT_EQ(jumps[0].from, models::TransformationProcess::none);
  EXPECT_EQ(jumps[0].to, models::TransformationProcess::martensite_to_austenite);
  EXPECT_NEAR(jumps[0].xi_before, expected.reheat_xi_before, 1e-9);
  EXPECT_NEAR(jumps[0].xi_after, expected.reheat_xi_after, 1e-9);
  EXPECT_NEAR(jumps[0].xi_before - jumps[0].xi_after,
              expected.reheat_xi_before - expected.reheat_xi_after, 1e-9);
  EXPECT_EQ(jumps[1].t, 50.0);
  EXPECT_EQ(jumps[1].to, models::TransformationProcess::austenite_to_martensite);
  EXPECT_NEAR(jumps[1].xi_before, expected.recool_xi_before, 1e-9);
  EXPECT_NEAR(jumps[1].xi_after, expected.recool_xi_after, 1e-9);
}

TEST(MinorLoops, OriginalModelJumpsAsMODEL6AndEveryJumpIsLogged) {
  // The isobaric jumps are checked exactly above; the actuator's (about
  // 0.02, MODEL.md §6 (b): the spring-coupled stress damps them) have no
  // closed form and keep the band of the independent implementation.
  struct Expected {
    const char* name;
    double reheat_time, low, high;
  };
  const OriginalIsobaricJumps isobaric = original_isobaric_jumps_closed_form();
  const double isobaric_jump = isobaric.reheat_xi_before - isobaric.reheat_xi_after;
  for (const Expected e : {Expected{"minor_isobaric", 20.0, isobaric_jump - 1e-9, isobaric_jump + 1e-9},
                           Expected{"minor_actuator", 20.0, 0.012, 0.035}}) {
    const SimulationResult r = run(e.name, models::KineticsVariant::original);
    const simulation::Scenario s = simulation::embedded_scenario(e.name);
    const io::RunRecord rec = simulation::to_record(r, "x/original");
    bool found_reheat = false;
    int jumps = 0;
    for (const models::ProcessChange& c : r.changes) {
      const double jump = std::abs(c.xi_after - c.xi_before);
      if (jump <= 1e-9) continue;
      ++jumps;
      if (std::abs(c.t - e.reheat_time) < 1e-9) {
        found_reheat = true;
        EXPECT_EQ(c.to, models::TransformationProcess::martensite_to_austenite);
        EXPECT_GT(jump, e.low) << e.name;
        EXPECT_LT(jump, e.high) << e.name;
        EXPECT_LT(c.xi_after, c.xi_before);  // re-heating drops ξ
      }
      // The jump is in the event table with ξ before and after.
      const auto row = std::find_if(rec.events.begin(), rec.events.end(),
                                    [&](const io::EventRow& ev) { return ev.t == c.t; });
      ASSERT_NE(row, rec.events.end());
      EXPECT_EQ(row->xi_before, c.xi_before);
      EXPECT_EQ(row->xi_after, c.xi_after);
      // θ, ω, T are continuous across the jump; σ jumps with ξ (MODEL.md §1.5).
      for (std::size_t i = 1; i < r.t.size(); ++i) {
        if (r.t[i] != c.t || r.row_kind[i] != static_cast<int>(solver::RowKind::after_event)) continue;
        // (A prescribed temperature is reset to its exact breakpoint value.)
        EXPECT_NEAR(r.temperature[i], r.temperature[i - 1], 1e-9);
        if (!r.theta.empty()) {
          EXPECT_EQ(r.theta[i], r.theta[i - 1]);
        }
      }
    }
    EXPECT_TRUE(found_reheat) << e.name;
    EXPECT_GE(jumps, 2) << e.name;  // re-heating in the A band, re-cooling in the M band
  }
}

TEST(HysteresisCommand, WritesACompleteFileReadableWithAndWithoutSmasim) {
  const fs::path dir = fs::temp_directory_path() / ("smasim_hysteresis_" + std::to_string(getpid()));
  fs::remove_all(dir);
  int status = 0;
  const std::string out = run_command(std::string(SMASIM_BINARY) + " hysteresis --no-plots -o " + dir.string(), &status);
  ASSERT_EQ(status, 0) << out;
  const fs::path file = dir / "hysteresis.h5";
  ASSERT_TRUE(fs::exists(file));
  EXPECT_EQ(io::read_file_status(file), "complete");
  const std::vector<std::string> runs = io::list_runs(file);
  for (const char* expected : {"major_loop/modified", "minor_isobaric/modified",
                               "minor_isobaric/original", "minor_actuator/modified",
                               "minor_actuator/original"}) {
    EXPECT_NE(std::find(runs.begin(), runs.end(), expected), runs.end()) << expected;
  }
  // What the file holds is what a fresh simulation gives.
  const io::RunRecord major = io::read_run(file, "major_loop/modified");
  const SimulationResult r = run("major_loop", models::KineticsVariant::modified);
  const io::RunRecord expected = simulation::to_record(r, "major_loop/modified");
  ASSERT_EQ(major.channels.size(), expected.channels.size());
  for (std::size_t i = 0; i < major.channels.size(); ++i) {
    EXPECT_EQ(major.channels[i].name, expected.channels[i].name);
    EXPECT_FALSE(major.channels[i].units.empty()) << major.channels[i].name;
    EXPECT_EQ(major.channels[i].values, expected.channels[i].values) << major.channels[i].name;
  }
  ASSERT_EQ(major.events.size(), 4u);
  EXPECT_EQ(major.events[0].from, "none");
  EXPECT_EQ(major.events[0].to, "MA");
  EXPECT_EQ(major.events[0].indicator, "tau_A-A_s");
  EXPECT_FALSE(major.metrics.empty());

  // h5dump, a reader that knows nothing of smasim.
  const std::string dump = run_command("h5dump -a /major_loop/modified/theta/units " + file.string(), &status);
  EXPECT_EQ(status, 0) << dump;
  EXPECT_NE(dump.find("\"rad\""), std::string::npos) << dump;

  // h5py, as a researcher's script would read it.
  if (std::system("/usr/bin/python3 -c 'import h5py' >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "/usr/bin/python3 with h5py is missing (scripts/setup.sh installs python3-h5py)";
  const std::string script =
      "import h5py, sys\n"
      "f = h5py.File(sys.argv[1], 'r')\n"
      "g = f['minor_isobaric/original']\n"
      "ev = g['events'][()]\n"
      "jumps = [abs(a - b) for a, b in zip(ev['xi_after'], ev['xi_before']) if abs(a - b) > 1e-9]\n"
      "print(f.attrs['status'], g['xi'].attrs['units'], len(g['t']), len(jumps), round(max(jumps), 3))\n";
  const fs::path py = dir / "read.py";
  std::ofstream(py) << script;
  const std::string read = run_command("/usr/bin/python3 " + py.string() + " " + file.string(), &status);
  EXPECT_EQ(status, 0) << read;
  // What h5py reads is the run: its row count, its two jumps, the larger
  // the closed form's 0.106 (MinorLoops tests above).
  const SimulationResult original = run("minor_isobaric", models::KineticsVariant::original);
  EXPECT_EQ(read, "complete 1 " + std::to_string(original.t.size()) + " 2 0.106\n");
  fs::remove_all(dir);
}

TEST(RunCommand, BadScenarioExitsTwoAndLeavesNoOutput) {
  const fs::path dir = fs::temp_directory_path() / ("smasim_bad_" + std::to_string(getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "bad.toml") << "name = \"bad\"\nt_end = -1\n[voltage]\ntimes = [0]\nvalues = [9]\n";
  int status = 0;
  const std::string out = run_command(std::string(SMASIM_BINARY) + " run " + (dir / "bad.toml").string() +
                                          " -o " + (dir / "out.h5").string(), &status);
  EXPECT_EQ(status, 2) << out;
  EXPECT_NE(out.find("bad.toml: t_end:"), std::string::npos) << out;
  EXPECT_NE(out.find("bad.toml: voltage.values[0]:"), std::string::npos) << out;
  for (const auto& entry : fs::directory_iterator(dir))
    EXPECT_EQ(entry.path().extension(), ".toml") << "left behind: " << entry.path();
  // An output directory that does not exist: exit 2, named.
  const std::string out2 = run_command(std::string(SMASIM_BINARY) + " run " + SMASIM_SOURCE_DIR +
                                           "/data/scenarios/major_loop.toml -o /nonexistent/dir/x.h5", &status);
  EXPECT_EQ(status, 2) << out2;
  EXPECT_NE(out2.find("/nonexistent/dir/x.h5"), std::string::npos) << out2;
  fs::remove_all(dir);
}

TEST(RunCommand, VersionNamesTheRevision) {
  int status = 0;
  const std::string out = run_command(std::string(SMASIM_BINARY) + " --version", &status);
  EXPECT_EQ(status, 0);
  EXPECT_EQ(out.rfind("smasim 0.1.0 (git ", 0), 0u) << out;
}

TEST(RunCommand, SolverFailureKeepsWhatWasComputedInAFileMarkedFailed) {
  const fs::path dir = fs::temp_directory_path() / ("smasim_fail_" + std::to_string(getpid()));
  fs::create_directories(dir);
  // Too little work allowed per output interval: IDA gives up mid-run.
  std::ofstream(dir / "starved.toml") << "name = \"starved\"\nt_end = 200.0\n"
                                         "[voltage]\ntimes = [0, 100, 200]\nvalues = [0, 4, 0]\n"
                                         "[output]\ninterval = 10.0\n"
                                         "[solver]\nmax_steps = 40\n";
  int status = 0;
  const fs::path out = dir / "out.h5";
  const std::string text = run_command(std::string(SMASIM_BINARY) + " run " +
                                           (dir / "starved.toml").string() + " -o " + out.string(), &status);
  EXPECT_EQ(status, 1) << text;
  EXPECT_NE(text.find("IDA_TOO_MUCH_WORK"), std::string::npos) << text;
  ASSERT_TRUE(fs::exists(out)) << text;
  EXPECT_EQ(io::read_file_status(out), "failed");
  const io::RunRecord rec = io::read_run(out, "starved/modified");
  EXPECT_TRUE(rec.failed);
  EXPECT_NE(rec.failure_message.find("IDA failed at t = "), std::string::npos) << rec.failure_message;
  ASSERT_FALSE(rec.channels.empty());
  EXPECT_GT(rec.channels.front().values.size(), 1u);  // the rows before the failure are kept
  fs::remove_all(dir);
}
