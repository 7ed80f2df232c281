// `smasim tune` (validation/tuning_study.h, paper §4.2): the committed
// data/gains/default.toml is what the current code produces, the selection
// rule picks what its documentation says from the map it writes, and the
// map holds what a fresh simulation gives.
//
// The full study is 142 closed-loop runs of 100 s (about 12 s of CPU on one
// core, measured at 29e4b56); it runs once, through the binary, in one test
// (ctest runs every TEST in its own process, so a shared fixture would run
// it once per test).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include <unistd.h>

#include "io/hdf5_file.h"
#include "simulation/closed_loop.h"
#include "simulation/gains_file.h"
#include "validation/tuning_study.h"

using namespace smasim;
namespace fs = std::filesystem;

namespace {

const fs::path kCommittedGains = fs::path(SMASIM_SOURCE_DIR) / "data/gains/default.toml";

std::string run_command(const std::string& command, int* status) {
  std::string output;
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  char buffer[4096];
  while (pipe && fgets(buffer, sizeof buffer, pipe)) output += buffer;
  const int rc = pipe ? pclose(pipe) : -1;
  *status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  return output;
}

const io::Channel& channel(const io::RunRecord& r, const std::string& name) {
  const auto it = std::find_if(r.channels.begin(), r.channels.end(),
                               [&](const io::Channel& c) { return c.name == name; });
  if (it == r.channels.end()) throw std::runtime_error("no channel " + name + " in " + r.path);
  return *it;
}

double metric(const io::RunRecord& r, const std::string& name) {
  for (const io::Scalar& s : r.metrics)
    if (s.name == name) return s.value;
  throw std::runtime_error("no metric " + name + " in " + r.path);
}

// Grid values, so equality is exact: a model change that moves the tuned
// gains by one grid cell fails here, and data/gains/default.toml must then be
// regenerated (its header says how).
void expect_the_committed_gains(const fs::path& dir) {
  const simulation::ControllerGains fresh = simulation::load_gains(dir / "gains.toml");
  const simulation::ControllerGains committed = simulation::load_gains(kCommittedGains);
  EXPECT_EQ(fresh.b_hat, committed.b_hat);
  EXPECT_EQ(fresh.zeta, committed.zeta);
  EXPECT_EQ(fresh.omega_n, committed.omega_n);
  EXPECT_EQ(fresh.phi, committed.phi);
  // The binary's embedded copy is the committed file.
  const simulation::ControllerGains embedded = simulation::default_gains();
  EXPECT_EQ(embedded.b_hat, committed.b_hat);
  EXPECT_EQ(embedded.omega_n, committed.omega_n);
  EXPECT_EQ(embedded.phi, committed.phi);
  // The header of what it wrote names the command and the revision.
  std::ifstream in(dir / "gains.toml");
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_NE(text.str().find("# Produced by: smasim tune -o " + dir.string()), std::string::npos) << text.str();
  EXPECT_NE(text.str().find("(git "), std::string::npos) << text.str();
}

// tuning_study.h's rule, re-applied here to the map the command wrote: among
// the settled runs with overshoot ≤ 5 % of 80°, the gains whose worst
// settling time over themselves and their four grid neighbours is least;
// then the first (thinnest) Φ whose SMCTE-BL settling time is within 10 %
// of TDC's.
void expect_the_documented_choice(const fs::path& dir) {
  const fs::path file = dir / "tune.h5";
  EXPECT_EQ(io::read_file_status(file), "complete");
  const io::RunRecord map = io::read_run(file, "tdc_map");
  const validation::TuningGrid grid;
  const std::vector<double>& b = channel(map, "b_hat").values;
  const std::vector<double>& w = channel(map, "omega_n").values;
  const std::vector<double>& ts = channel(map, "t_settle").values;
  const std::vector<double>& overshoot = channel(map, "overshoot").values;
  const std::vector<double>& settled = channel(map, "settled").values;
  const std::size_t nb = grid.b_hat.size(), nw = grid.omega_n.size();
  ASSERT_EQ(b.size(), nb * nw);
  for (std::size_t ib = 0; ib < nb; ++ib) {
    for (std::size_t iw = 0; iw < nw; ++iw) {
      ASSERT_EQ(b[ib * nw + iw], grid.b_hat[ib]);
      ASSERT_EQ(w[ib * nw + iw], grid.omega_n[iw]);
      // An unsettled run is recorded as never settling.
      if (settled[ib * nw + iw] == 0.0) {
        EXPECT_TRUE(std::isinf(ts[ib * nw + iw]));
      }
    }
  }
  std::size_t best = b.size();
  double best_score = INFINITY;
  for (std::size_t ib = 0; ib < nb; ++ib)
    for (std::size_t iw = 0; iw < nw; ++iw) {
      const std::size_t i = ib * nw + iw;
      if (settled[i] == 0.0 || overshoot[i] > 0.05 * 80.0) continue;
      double score = ts[i];
      if (ib > 0) score = std::max(score, ts[i - nw]);
      if (ib + 1 < nb) score = std::max(score, ts[i + nw]);
      if (iw > 0) score = std::max(score, ts[i - 1]);
      if (iw + 1 < nw) score = std::max(score, ts[i + 1]);
      if (score < best_score) best_score = score, best = i;
    }
  ASSERT_LT(best, b.size()) << "no admissible gains in the map";
  EXPECT_EQ(metric(map, "chosen_b_hat"), b[best]);
  EXPECT_EQ(metric(map, "chosen_omega_n"), w[best]);
  EXPECT_EQ(metric(map, "chosen_t_settle"), ts[best]);
  // The choice is not on a knife edge: more than one grid point settles.
  EXPECT_GT(std::count(settled.begin(), settled.end(), 1.0), 10);

  const io::RunRecord phi = io::read_run(file, "smcte_bl_phi");
  const std::vector<double>& phis = channel(phi, "phi").values;
  const std::vector<double>& phi_ts = channel(phi, "t_settle").values;
  ASSERT_EQ(phis, grid.phi);
  ASSERT_EQ(phi_ts.size(), grid.phi.size());
  double expected_phi = grid.phi.back();
  for (std::size_t k = 0; k < phis.size(); ++k)
    if (phi_ts[k] <= 1.1 * ts[best]) {
      expected_phi = phis[k];
      break;
    }
  EXPECT_EQ(metric(phi, "chosen_phi"), expected_phi);
}

// The map's entry for the chosen gains is what simulate_closed_loop gives
// for them now (the map is a record of runs, not of a stale computation).
void expect_the_map_to_hold_fresh_runs(const fs::path& dir) {
  const io::RunRecord map = io::read_run(dir / "tune.h5", "tdc_map");
  simulation::ClosedLoopSettings s;
  s.law = simulation::ControlLaw::tdc;
  s.gains.b_hat = metric(map, "chosen_b_hat");
  s.gains.zeta = 1.0;
  s.gains.omega_n = metric(map, "chosen_omega_n");
  const simulation::ClosedLoopResult r =
      simulation::simulate_closed_loop(models::PlantParameters{}, models::KineticsVariant::modified, s);
  ASSERT_TRUE(r.trajectory.driver.completed) << r.trajectory.driver.message;
  ASSERT_TRUE(r.measured_metrics.settled);
  EXPECT_EQ(r.measured_metrics.t_settle_s, metric(map, "chosen_t_settle"));
  const double peak = *std::max_element(r.theta_true_deg.begin(), r.theta_true_deg.end());
  EXPECT_LE(peak - 80.0, 0.05 * 80.0);
}

}  // namespace

TEST(TuneCommand, RegeneratesTheCommittedGainsByItsDocumentedRule) {
  const fs::path dir = fs::temp_directory_path() / ("smasim_tune_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  int status = -1;
  const std::string output = run_command(std::string(SMASIM_BINARY) + " tune --no-plots -o " + dir.string(), &status);
  ASSERT_EQ(status, 0) << output;
  {
    SCOPED_TRACE("gains.toml against data/gains/default.toml");
    expect_the_committed_gains(dir);
  }
  {
    SCOPED_TRACE("the choice from tune.h5's map");
    expect_the_documented_choice(dir);
  }
  {
    SCOPED_TRACE("the map against a fresh run");
    expect_the_map_to_hold_fresh_runs(dir);
  }
  if (std::system("/usr/bin/python3 -c 'import matplotlib, h5py' >/dev/null 2>&1") == 0) {
    // `smasim plot` re-draws the study's figure from tune.h5 (`smasim tune`
    // draws through the same path).
    const std::string drawn =
        run_command(std::string(SMASIM_BINARY) + " plot " + (dir / "tune.h5").string() + " -o " +
                        (dir / "figures").string(),
                    &status);
    ASSERT_EQ(status, 0) << drawn;
    ASSERT_TRUE(fs::exists(dir / "figures" / "tune.png")) << drawn;
    EXPECT_GT(fs::file_size(dir / "figures" / "tune.png"), 1000u);
  }
  fs::remove_all(dir);
}
