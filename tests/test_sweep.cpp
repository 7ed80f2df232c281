// smasim sweep (simulation/sweep_design.h, simulation/sweep.h): the designs
// enumerate and draw the cases they document; a sweep's results equal
// individual `smasim run`s of its cases bit for bit, for any number of
// threads (and MPI ranks); a sweep killed by SIGKILL resumes from its journal
// without redoing or losing a case; a failed case is recorded and the sweep
// goes on; bad sweep files are refused naming the file and the key.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "io/hdf5_file.h"
#include "io/input_error.h"
#include "simulation/scenario_run.h"
#include "simulation/sweep.h"
#include "simulation/sweep_design.h"

namespace {

namespace fs = std::filesystem;
using namespace smasim;

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("smasim_test_sweep_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void write(const fs::path& p, const std::string& text) {
  std::ofstream(p) << text;
}

const std::string kBase = std::string(SMASIM_SOURCE_DIR) + "/data/scenarios/step_tdc.toml";

/// A sweep over the shipped TDC step, shortened to `t_end` seconds.
std::string sweep_text(const std::string& design, const std::string& vary, double t_end = 5.0,
                       const std::string& set = "") {
  return "scenario = \"" + kBase + "\"\n[set]\nscenario.t_end = " + std::to_string(t_end) + "\n" + set + "[design]\n" +
         design + "\n" + vary;
}

/// The whole case records in a journal: after its text header ("…end\n"),
/// records of a 16-byte frame (magic, length), the payload and an 8-byte
/// checksum (simulation/sweep.cpp). A torn last record is not counted.
std::size_t journal_records(const fs::path& journal) {
  std::ifstream in(journal, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::size_t at = bytes.find("\nend\n");
  if (at == std::string::npos) return 0;
  at += 5;
  std::size_t n = 0;
  while (at + 16 <= bytes.size()) {
    std::uint64_t length = 0;
    for (int i = 7; i >= 0; --i) length = (length << 8) | static_cast<unsigned char>(bytes[at + 8 + i]);
    if (bytes.compare(at, 7, "SMSCAS1") != 0 || at + 16 + length + 8 > bytes.size()) break;
    at += 16 + length + 8;
    ++n;
  }
  return n;
}

/// Runs a shell command; its exit status, and its stdout in `out`.
int run(const std::string& command, std::string* out = nullptr) {
  FILE* pipe = ::popen(command.c_str(), "r");
  std::string text;
  char buffer[4096];
  while (std::size_t n = std::fread(buffer, 1, sizeof buffer, pipe)) text.append(buffer, n);
  const int status = ::pclose(pipe);
  if (out) *out = text;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string sweep_command(const fs::path& sweep, const fs::path& out, const std::string& extra = "") {
  return std::string(SMASIM_BINARY) + " sweep '" + sweep.string() + "' -o '" + out.string() + "' " + extra + " 2>&1";
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

/// Every column of /cases and its sub-groups equal bit for bit, but the
/// wall times (the one thing a rerun changes).
void expect_same_table(const fs::path& a, const fs::path& b) {
  const io::Hdf5Reader ra(a), rb(b);
  for (const char* group : {"cases", "cases/inputs", "cases/metrics", "cases/stats"}) {
    const auto [na, ta] = ra.columns(group);
    const auto [nb, tb] = rb.columns(group);
    ASSERT_EQ(na.size(), nb.size()) << group;
    ASSERT_EQ(ta.size(), tb.size()) << group;
    for (std::size_t i = 0; i < na.size(); ++i) {
      ASSERT_EQ(na[i].name, nb[i].name);
      if (na[i].name == "wall_time") continue;
      ASSERT_EQ(na[i].values.size(), nb[i].values.size()) << na[i].name;
      for (std::size_t k = 0; k < na[i].values.size(); ++k)
        EXPECT_TRUE(same_bits(na[i].values[k], nb[i].values[k]))
            << group << "/" << na[i].name << "[" << k << "]: " << na[i].values[k] << " vs " << nb[i].values[k];
    }
    for (std::size_t i = 0; i < ta.size(); ++i) {
      EXPECT_EQ(ta[i].name, tb[i].name);
      EXPECT_EQ(ta[i].values, tb[i].values) << group << "/" << ta[i].name;
    }
  }
}

std::vector<double> column(const fs::path& file, const std::string& group, const std::string& name) {
  for (const io::Channel& c : io::Hdf5Reader(file).columns(group).first)
    if (c.name == name) return c.values;
  ADD_FAILURE() << file << ": no column " << group << "/" << name;
  return {};
}

std::vector<std::string> text_column(const fs::path& file, const std::string& group, const std::string& name) {
  for (const io::TextColumn& c : io::Hdf5Reader(file).columns(group).second)
    if (c.name == name) return c.values;
  ADD_FAILURE() << file << ": no text column " << group << "/" << name;
  return {};
}

// ------------------------------------------------------------- designs ---

TEST(SweepDesign, GridEnumeratesEveryCombinationWithTheFirstAxisSlowest) {
  const fs::path dir = fresh_dir("grid");
  write(dir / "s.toml", sweep_text("kind = \"grid\"",
                                   "[[vary]]\nkey = \"gains.tdc.omega_n\"\nvalues = [2.0, 3.0, 4.0]\n"
                                   "[[vary]]\nkey = \"scenario.controller.law\"\nvalues = [\"tdc\", \"smcte_bl\"]\n"));
  const simulation::SweepDefinition d = simulation::load_sweep(dir / "s.toml");
  ASSERT_EQ(d.cases, 6u);
  for (std::size_t k = 0; k < 6; ++k) {
    const simulation::SweepCase c = simulation::sweep_case(d, k);
    const simulation::Scenario s = simulation::case_scenario(d, c);
    const simulation::ClosedLoopSettings settings = simulation::closed_loop_settings(s);
    EXPECT_EQ(settings.gains.omega_n, 2.0 + static_cast<double>(k / 2)) << k;
    EXPECT_EQ(s.controller->law, k % 2 == 0 ? "tdc" : "smcte_bl") << k;
    EXPECT_EQ(s.t_end_s, 5.0);  // [set] reaches every case
    // Keys not varied keep the base's values (data/gains/default.toml).
    EXPECT_EQ(settings.gains.b_hat, 700.0);
    EXPECT_EQ(settings.gains.phi, 300.0);
  }
}

TEST(SweepDesign, OneAtATimeMovesOneKeyFromTheBase) {
  const fs::path dir = fresh_dir("oat");
  write(dir / "s.toml", sweep_text("kind = \"one_at_a_time\"",
                                   "[[vary]]\nkey = \"parameters.wire.h\"\nvalues = [90.0, 110.0]\n"
                                   "[[vary]]\nkey = \"parameters.rig.K\"\nvalues = [40.0, 45.0, 60.0]\n"));
  const simulation::SweepDefinition d = simulation::load_sweep(dir / "s.toml");
  ASSERT_EQ(d.cases, 6u);
  const double h[] = {100, 90, 110, 100, 100, 100}, k_spring[] = {50, 50, 50, 40, 45, 60};
  for (std::size_t k = 0; k < 6; ++k) {
    const simulation::Scenario s = simulation::case_scenario(d, simulation::sweep_case(d, k));
    EXPECT_EQ(s.parameters.wire.heat_transfer_coefficient, h[k]) << k;
    EXPECT_EQ(s.parameters.rig.spring_stiffness, k_spring[k]) << k;
    // Every other parameter is the base's, bit for bit.
    EXPECT_EQ(s.parameters.material.austenite_start_c, d.base.parameters.material.austenite_start_c);
  }
}

TEST(SweepDesign, MonteCarloDrawsLieInTheirRangesAndDoNotDependOnTheSampleCount) {
  const fs::path dir = fresh_dir("mc");
  const std::string vary =
      "[[vary]]\nkey = \"parameters.wire.h\"\ndistribution = \"uniform\"\nrelative = 0.1\n"
      "[[vary]]\nkey = \"parameters.wire.r_e\"\ndistribution = \"log_uniform\"\nlow = 10.0\nhigh = 1000.0\n"
      "[[vary]]\nkey = \"parameters.rig.K\"\ndistribution = \"normal\"\nmean = 50.0\nstd = 5.0\nlow = 45.0\n"
      "[[vary]]\nkey = \"scenario.controller.sensor.seed\"\ndistribution = \"seed\"\n";
  const std::size_t n = 400;
  write(dir / "big.toml", sweep_text("kind = \"monte_carlo\"\nsamples = " + std::to_string(n) + "\nseed = 7", vary));
  write(dir / "small.toml", sweep_text("kind = \"monte_carlo\"\nsamples = 10\nseed = 7", vary));
  write(dir / "other.toml", sweep_text("kind = \"monte_carlo\"\nsamples = 10\nseed = 8", vary));
  const simulation::SweepDefinition big = simulation::load_sweep(dir / "big.toml");
  const simulation::SweepDefinition small = simulation::load_sweep(dir / "small.toml");
  const simulation::SweepDefinition other = simulation::load_sweep(dir / "other.toml");
  ASSERT_EQ(big.cases, n);
  double sum_h = 0, sum_log_r = 0, sum_k = 0, sum_k2 = 0;
  std::set<std::int64_t> seeds;
  for (std::size_t k = 0; k < n; ++k) {
    const auto in = simulation::sweep_case_inputs(big, k);
    const double h = in[0]->as_floating(), r = in[1]->as_floating(), kk = in[2]->as_floating();
    EXPECT_TRUE(h >= 90.0 && h <= 110.0) << h;
    EXPECT_TRUE(r >= 10.0 && r <= 1000.0) << r;
    EXPECT_GE(kk, 45.0);
    const std::int64_t seed = in[3]->as_integer();
    EXPECT_TRUE(seed >= 1 && seed <= 4294967295LL);
    seeds.insert(seed);
    sum_h += h;
    sum_log_r += std::log10(r);
    sum_k += kk;
    sum_k2 += kk * kk;
    if (k < 10) {
      const auto s = simulation::sweep_case_inputs(small, k);
      for (std::size_t a = 0; a < 4; ++a) EXPECT_EQ(simulation::toml_text(*s[a]), simulation::toml_text(*in[a])) << k << " " << a;
      EXPECT_NE(simulation::toml_text(*simulation::sweep_case_inputs(other, k)[0]), simulation::toml_text(*in[0]));
    }
  }
  EXPECT_EQ(seeds.size(), n);
  // Means within 4 standard errors: uniform on [90, 110] (σ = 20/√12),
  // log10 uniform on [1, 3] (σ = 2/√12); the normal truncated below at
  // mean − σ has mean μ + σ φ(1)/(1 − Φ(−1)) = 50 + 5·0.2420/0.8413 = 51.438.
  const double se = 1.0 / std::sqrt(static_cast<double>(n));
  EXPECT_NEAR(sum_h / n, 100.0, 4 * 20 / std::sqrt(12.0) * se);
  EXPECT_NEAR(sum_log_r / n, 2.0, 4 * 2 / std::sqrt(12.0) * se);
  EXPECT_NEAR(sum_k / n, 51.438, 4 * 5 * se);
}

TEST(SweepDesign, ShippedExamplesAreValidSweeps) {
  // data/sweeps/README.md's table: file, design, cases.
  const std::string dir = std::string(SMASIM_SOURCE_DIR) + "/data/sweeps/";
  const simulation::SweepDefinition map = simulation::load_sweep(dir + "tdc_gain_map.toml");
  EXPECT_EQ(map.design, simulation::SweepDesignKind::grid);
  EXPECT_EQ(map.cases, 20u);
  const simulation::SweepDefinition oat = simulation::load_sweep(dir + "settling_sensitivity.toml");
  EXPECT_EQ(oat.design, simulation::SweepDesignKind::one_at_a_time);
  EXPECT_EQ(oat.cases, 25u);
  const simulation::SweepDefinition mc = simulation::load_sweep(dir + "smcte_bl_robustness.toml");
  EXPECT_EQ(mc.design, simulation::SweepDesignKind::monte_carlo);
  EXPECT_EQ(mc.cases, 32u);
  // ±10 %: every drawn parameter within 10 % of the default plant's.
  for (std::size_t k = 0; k < mc.cases; ++k) {
    const simulation::Scenario s = simulation::case_scenario(mc, simulation::sweep_case(mc, k));
    EXPECT_EQ(s.controller->law, "smcte_bl");
    for (const auto& [value, base] : {std::pair{s.parameters.wire.heat_transfer_coefficient, 100.0},
                                      std::pair{s.parameters.rig.spring_stiffness, 50.0},
                                      std::pair{s.parameters.material.youngs_modulus_mpa, 26.3e3}})
      EXPECT_LE(std::abs(value / base - 1.0), 0.1 + 1e-12) << k;
  }
}

// -------------------------------------------------------------- bad input ---

TEST(SweepBadInput, ProblemsNameTheFileTheKeyAndWhatIsAllowed) {
  const fs::path dir = fresh_dir("bad");
  struct Case {
    std::string text;
    std::vector<std::string> expected;
  };
  const std::string grid = "kind = \"grid\"";
  const std::vector<Case> cases{
      {sweep_text(grid, "[[vary]]\nkey = \"parameters.wire.hh\"\nvalues = [1.0]\n"),
       {"vary[0].key", "names no plant parameter", "[wire] has", "diameter"}},
      {sweep_text(grid, "[[vary]]\nkey = \"temperature\"\nvalues = [1.0]\n"),
       {"vary[0].key", "must be scenario.<key>, parameters.<table>.<key> or gains.<table>.<key>"}},
      {sweep_text("kind = \"latin\"", "[[vary]]\nkey = \"scenario.t_end\"\nvalues = [1.0]\n"),
       {"design.kind", "must be one of \"grid\", \"one_at_a_time\", \"monte_carlo\""}},
      {sweep_text(grid, "[[vary]]\nkey = \"scenario.controller.period\"\nvalues = [0.05, -1.0]\n"),
       {"case 1 (scenario.controller.period = -1.0)", "is not a valid scenario", "controller.period", "must be in"}},
      {sweep_text(grid, "[[vary]]\nkey = \"scenario.controller.gainz\"\nvalues = [1]\n"),
       {"case 0", "controller.gainz: unknown key; allowed here:"}},
      {sweep_text("kind = \"monte_carlo\"\nsamples = 4\nseed = 1",
                  "[[vary]]\nkey = \"scenario.controller.sensor.noise_std\"\ndistribution = \"uniform\"\nrelative = 0.1\n"
                  "[[vary]]\nkey = \"parameters.rig.K\"\ndistribution = \"normal\"\nmean = 1.0\nstd = 0.0\n"),
       {"vary[0].relative", "noise_std", "vary[1].std", "must be in (0"}},
      {sweep_text(grid, "[[vary]]\nkey = \"parameters.rig.K\"\nvalues = [1.0]\n[[vary]]\nkey = \"parameters.rig.K\"\n"
                        "values = [2.0]\n"),
       {"vary[1].key", "is varied twice"}},
      {sweep_text("kind = \"monte_carlo\"\nsamples = 0\nseed = 1",
                  "[[vary]]\nkey = \"parameters.rig.K\"\ndistribution = \"seed\"\nlow = 2.0\n"),
       {"design.samples", "must be an integer in [1, 100000]"}},
      {sweep_text(grid, "[[vary]]\nkey = \"scenario.t_end\"\nvalues = [1.0]\n[[vary]]\nkey = \"scenario.output.interval\"\n"
                        "values = [1.0]\n") + "[output]\ntrajectory = true\n",
       {"output.trajectory: unknown key; allowed here: trajectories"}},
      // A case's rows are kept in memory while it runs: at most 1e7 (the
      // 1e6 s case is 2e7 samples), refused before anything runs.
      {sweep_text(grid, "[[vary]]\nkey = \"scenario.controller.period\"\nvalues = [0.05]\n", 1e6),
       {"case 0 (scenario.controller.period = ", "controller.period: the run stores 20000000 samples",
        "a sweep case keeps its rows in memory, at most 1e7",
        "`smasim run`, which streams", "[output] every = 3 or more"}},
      {"scenario = \"missing.toml\"\n[design]\nkind = \"grid\"\n[[vary]]\nkey = \"scenario.t_end\"\nvalues = [1.0]\n",
       {"scenario: names a scenario that cannot be used", "missing.toml"}},
  };
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const fs::path file = dir / ("bad_" + std::to_string(i) + ".toml");
    write(file, cases[i].text);
    try {
      (void)simulation::load_sweep(file);
      ADD_FAILURE() << "accepted: " << cases[i].text;
    } catch (const io::InputError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(file.string() + ": "), std::string::npos) << what;
      for (const std::string& x : cases[i].expected) EXPECT_NE(what.find(x), std::string::npos) << x << "\nin: " << what;
    }
  }
  // The command: exit 2, and no output, no journal.
  std::string out;
  EXPECT_EQ(run(sweep_command(dir / "bad_0.toml", dir / "out.h5"), &out), 2) << out;
  EXPECT_NE(out.find("smasim: bad input"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir / "out.h5"));
  EXPECT_FALSE(fs::exists(dir / "out.h5.journal"));
}

// ------------------------------------------------------------- results ---

TEST(Sweep, CasesEqualIndividualRunsAndAnyNumberOfThreadsGivesTheSameBits) {
  const fs::path dir = fresh_dir("runs");
  write(dir / "s.toml", sweep_text("kind = \"grid\"",
                                   "[[vary]]\nkey = \"gains.tdc.omega_n\"\nvalues = [2.75, 3.5]\n"
                                   "[[vary]]\nkey = \"scenario.controller.law\"\nvalues = [\"tdc\", \"relay\"]\n"
                                   "[[vary]]\nkey = \"parameters.wire.h\"\nvalues = [90.0]\n"));
  std::string out;
  ASSERT_EQ(run(sweep_command(dir / "s.toml", dir / "t1.h5", "--threads 1 -q"), &out), 0) << out;
  ASSERT_EQ(run(sweep_command(dir / "s.toml", dir / "t2.h5", "--threads 2 -q"), &out), 0) << out;
  expect_same_table(dir / "t1.h5", dir / "t2.h5");
  EXPECT_EQ(io::read_file_status(dir / "t2.h5"), "complete");
  EXPECT_FALSE(fs::exists(dir / "t2.h5.journal"));

  const simulation::SweepDefinition d = simulation::load_sweep(dir / "s.toml");
  ASSERT_EQ(d.cases, 4u);
  const io::Hdf5Reader table(dir / "t2.h5");
  const auto metrics = table.columns("cases/metrics").first;
  const auto stats = table.columns("cases/stats").first;
  ASSERT_EQ(metrics.size(), 10u);  // MODEL.md §4 on the measured and the true angle
  for (std::size_t k = 0; k < d.cases; ++k) {
    const fs::path scenario = simulation::export_case(d, k, dir / ("case" + std::to_string(k)));
    const fs::path single = dir / ("case" + std::to_string(k) + ".h5");
    ASSERT_EQ(run(std::string(SMASIM_BINARY) + " run '" + scenario.string() + "' -o '" + single.string() + "' -q 2>&1",
                  &out),
              0)
        << out;
    const io::RunRecord r = io::read_run(single, "step_tdc/modified");
    ASSERT_EQ(r.metrics.size(), metrics.size());
    for (const io::Scalar& m : r.metrics) {
      const auto it = std::find_if(metrics.begin(), metrics.end(), [&](const io::Channel& c) { return c.name == m.name; });
      ASSERT_NE(it, metrics.end()) << m.name;
      EXPECT_TRUE(same_bits(it->values[k], m.value)) << "case " << k << " " << m.name << ": " << it->values[k]
                                                     << " vs " << m.value;
    }
    for (const io::Scalar& x : r.stats) {
      if (x.name == "wall_time") continue;
      const auto it = std::find_if(stats.begin(), stats.end(), [&](const io::Channel& c) { return c.name == x.name; });
      ASSERT_NE(it, stats.end()) << x.name;
      EXPECT_TRUE(same_bits(it->values[k], x.value)) << "case " << k << " " << x.name;
    }
  }
  // The law matters: the relay's switching differs from TDC's smooth command.
  const std::vector<double> error = column(dir / "t2.h5", "cases/metrics", "true_mean_error");
  EXPECT_NE(error[0], error[1]);
}

TEST(Sweep, FailedCaseIsRecordedWithItsMessageAndTheSweepGoesOn) {
  const fs::path dir = fresh_dir("failed");
  write(dir / "s.toml", sweep_text("kind = \"grid\"",
                                   "[[vary]]\nkey = \"scenario.solver.max_evaluations\"\nvalues = [300, 100000000]\n"
                                   "[output]\ntrajectories = true\n"));
  std::string out;
  EXPECT_EQ(run(sweep_command(dir / "s.toml", dir / "o.h5", "--threads 2"), &out), 1) << out;
  EXPECT_NE(out.find("1 of 2 cases failed"), std::string::npos) << out;
  const std::vector<std::string> status = text_column(dir / "o.h5", "cases", "status");
  const std::vector<std::string> message = text_column(dir / "o.h5", "cases", "message");
  EXPECT_EQ(status, (std::vector<std::string>{"failed", "complete"}));
  EXPECT_NE(message[0].find("solver.max_evaluations"), std::string::npos) << message[0];
  EXPECT_EQ(message[1], "");
  const std::vector<double> t_settle = column(dir / "o.h5", "cases/metrics", "t_settle");
  EXPECT_TRUE(std::isnan(t_settle[0]));  // a failed run has no result
  EXPECT_TRUE(std::isfinite(t_settle[1]));
  // The file is complete (every case is recorded); each trajectory keeps its own status.
  EXPECT_EQ(io::read_file_status(dir / "o.h5"), "complete");
  EXPECT_TRUE(io::read_run(dir / "o.h5", "runs/case_0/modified").failed);
  const io::RunRecord ok = io::read_run(dir / "o.h5", "runs/case_1/modified");
  EXPECT_FALSE(ok.failed);
  const auto t = std::find_if(ok.channels.begin(), ok.channels.end(), [](const io::Channel& c) { return c.name == "t_sample"; });
  ASSERT_NE(t, ok.channels.end());
  ASSERT_EQ(t->values.size(), 100u);  // 5 s at 20 Hz: t = 0, 0.05, ..., 4.95
  EXPECT_EQ(t->values.front(), 0.0);
  EXPECT_NEAR(t->values.back(), 4.95, 1e-12);
}

TEST(Sweep, ResumesAfterSigkillWithoutRedoingOrLosingACase) {
  const fs::path dir = fresh_dir("resume");
  write(dir / "s.toml", sweep_text("kind = \"grid\"", "[[vary]]\nkey = \"gains.tdc.omega_n\"\n"
                                                       "values = [2.0, 2.25, 2.5, 2.75, 3.0, 3.25, 3.5, 3.75, 4.0, 4.25, "
                                                       "4.5, 4.75, 5.0, 5.25, 5.5, 5.75]\n",
                                   10.0));
  std::string out;
  ASSERT_EQ(run(sweep_command(dir / "s.toml", dir / "whole.h5", "--threads 2 -q"), &out), 0) << out;

  const fs::path killed = dir / "killed.h5";
  const fs::path journal = simulation::journal_path(killed);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    const std::string sweep = (dir / "s.toml").string(), output = killed.string();
    ::execl(SMASIM_BINARY, SMASIM_BINARY, "sweep", sweep.c_str(), "-o", output.c_str(), "--threads", "1", "-q",
            static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // Kill it once the journal holds a few cases (each record is about 1 kB).
  bool journaled = false;
  for (int i = 0; i < 20000 && !journaled; ++i) {
    std::error_code ec;
    journaled = fs::exists(journal) && fs::file_size(journal, ec) > 3000;
    if (!journaled) ::usleep(1000);
  }
  ::kill(child, SIGKILL);
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(journaled);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the sweep finished before it could be killed";
  EXPECT_FALSE(fs::exists(killed));  // no output that looks finished
  ASSERT_TRUE(fs::exists(journal));
  // Every case written when the process died is resumed, synced or not
  // (the journal's syncs are batched: a kill of the process loses no
  // written record; only a crash of the machine can lose the last 0.2 s).
  const std::size_t written = journal_records(journal);
  EXPECT_GE(written, 2u);
  // A record torn by the kill (here: appended by hand) is dropped.
  std::ofstream(journal, std::ios::app | std::ios::binary) << "SMSCAS1 torn";

  ASSERT_EQ(run(sweep_command(dir / "s.toml", killed, "--threads 2"), &out), 0) << out;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(out, m, std::regex("16 cases, ([0-9]+) from the journal, ([0-9]+) run now"))) << out;
  const int resumed = std::stoi(m[1]), ran = std::stoi(m[2]);
  EXPECT_EQ(static_cast<std::size_t>(resumed), written);
  EXPECT_EQ(resumed + ran, 16);  // none redone, none lost
  EXPECT_FALSE(fs::exists(journal));
  const std::vector<double> index = column(killed, "cases", "index");
  ASSERT_EQ(index.size(), 16u);
  for (std::size_t k = 0; k < 16; ++k) EXPECT_EQ(index[k], static_cast<double>(k));
  expect_same_table(dir / "whole.h5", killed);
}

TEST(Sweep, AJournalOfAnotherDefinitionIsRefusedUnlessRestarted) {
  const fs::path dir = fresh_dir("digest");
  write(dir / "s.toml", sweep_text("kind = \"grid\"", "[[vary]]\nkey = \"gains.tdc.omega_n\"\nvalues = [3.0]\n", 2.0));
  write(dir / "o.h5.journal", "smasim sweep journal 1\ndigest 0000\ncases 1\nend\n");
  std::string out;
  EXPECT_EQ(run(sweep_command(dir / "s.toml", dir / "o.h5"), &out), 2) << out;
  EXPECT_NE(out.find("written for another definition"), std::string::npos) << out;
  EXPECT_NE(out.find("--restart"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir / "o.h5"));
  EXPECT_EQ(run(sweep_command(dir / "s.toml", dir / "o.h5", "--restart -q"), &out), 0) << out;
  EXPECT_EQ(io::read_file_status(dir / "o.h5"), "complete");
}

TEST(Sweep, ATornJournalHeaderStartsAfresh) {
  // A kill between the journal's ftruncate and its fsync leaves a prefix of
  // the header (or nothing): no case is in it, so the sweep starts afresh
  // instead of calling it another definition's.
  const fs::path dir = fresh_dir("torn_header");
  write(dir / "s.toml", sweep_text("kind = \"grid\"", "[[vary]]\nkey = \"gains.tdc.omega_n\"\nvalues = [3.0]\n", 2.0));
  const simulation::SweepDefinition d = simulation::load_sweep(dir / "s.toml");
  const std::string header = "smasim sweep journal 1\ndigest " + d.digest + "\ncases 1\nend\n";
  for (const std::size_t length : {std::size_t{0}, std::size_t{7}, std::size_t{40}, header.size() - 1}) {
    const fs::path out = dir / ("o" + std::to_string(length) + ".h5");
    write(simulation::journal_path(out), header.substr(0, length));
    ASSERT_EQ(fs::file_size(simulation::journal_path(out)), length);
    std::string text;
    EXPECT_EQ(run(sweep_command(dir / "s.toml", out), &text), 0) << "prefix of " << length << " bytes:\n" << text;
    EXPECT_NE(text.find("1 cases, 0 from the journal, 1 run now"), std::string::npos) << text;
    EXPECT_EQ(io::read_file_status(out), "complete");
    EXPECT_FALSE(fs::exists(simulation::journal_path(out)));
  }
  // A header that is not a prefix of this definition's is still refused.
  write(dir / "x.h5.journal", header.substr(0, 30) + "X");
  std::string text;
  EXPECT_EQ(run(sweep_command(dir / "s.toml", dir / "x.h5"), &text), 2) << text;
  EXPECT_NE(text.find("written for another definition"), std::string::npos) << text;
}

#ifdef SMASIM_TEST_MPI
/// `mpirun` for two ranks on this machine, bounded by `timeout` so that a
/// hang fails the test instead of stalling it. As root Open MPI needs
/// --allow-run-as-root; two ranks on fewer cores need --oversubscribe.
/// Open MPI leaves its own allocations at MPI_Finalize, which
/// LeakSanitizer (scripts/sanitize.sh) would report as smasim's: leak
/// checking is off for the ranks only.
std::string mpirun(int seconds) {
  return "ASAN_OPTIONS=\"${ASAN_OPTIONS}:detect_leaks=0\" timeout -k 5 " + std::to_string(seconds) + " " +
         std::string(SMASIM_MPIEXEC) + " --allow-run-as-root --oversubscribe ";
}

/// One rank's program and arguments (an MPMD part: `-n 1 PROGRAM ARGS`).
std::string rank_part(const std::string& command) { return "-n 1 " + command; }

std::size_t occurrences(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}
#endif

TEST(SweepMpi, ErrorsBeforeTheCasesEndEveryRankWithoutAHang) {
#ifndef SMASIM_TEST_MPI
  GTEST_SKIP() << "built without MPI";
#else
  const fs::path dir = fresh_dir("mpi_errors");
  const std::string good = sweep_text("kind = \"grid\"", "[[vary]]\nkey = \"gains.tdc.omega_n\"\nvalues = [3.0, 3.5]\n", 1.0);
  write(dir / "good.toml", good);
  write(dir / "other.toml", sweep_text("kind = \"grid\"", "[[vary]]\nkey = \"gains.tdc.omega_n\"\nvalues = [3.0, 4.0]\n", 1.0));
  write(dir / "bad.toml", sweep_text("kind = \"grid\"", "[[vary]]\nkey = \"gains.tdc.omega_nn\"\nvalues = [3.0]\n", 1.0));
  const std::string bad_key = "names no gain: [tdc] has b_hat, omega_n, zeta";
  struct Case {
    std::string name, rank0, rank1;  ///< each rank's sweep file
    std::string expected;            ///< in the output
  };
  for (const Case& c : std::vector<Case>{
           {"a bad sweep file on every rank", "bad.toml", "bad.toml", bad_key},
           {"a bad sweep file on rank 0 alone", "bad.toml", "good.toml", bad_key},
           {"a bad sweep file on rank 1 alone", "good.toml", "bad.toml", "rank 1: "},
           {"ranks that loaded different definitions", "good.toml", "other.toml", "loaded another sweep definition"},
       }) {
    const fs::path out = dir / "out.h5";
    const auto part = [&](const std::string& sweep) { return rank_part(sweep_command(dir / sweep, out, "-q")); };
    const auto start = std::chrono::steady_clock::now();
    std::string text;
    const int status = run(mpirun(60) + part(c.rank0) + " : " + part(c.rank1) + " 2>&1", &text);
    const double wall = seconds_since(start);
    EXPECT_EQ(status, 2) << c.name << " (124: timed out, a rank hung)\n" << text;
    EXPECT_LT(wall, 30.0) << c.name;
    EXPECT_NE(text.find(c.expected), std::string::npos) << c.name << "\n" << text;
    EXPECT_EQ(occurrences(text, "smasim: bad input"), 1u) << c.name << ": printed once, by rank 0\n" << text;
    EXPECT_FALSE(fs::exists(out)) << c.name;
    EXPECT_FALSE(fs::exists(simulation::journal_path(out))) << c.name;
    if (c.rank0 == c.rank1) {
      EXPECT_EQ(occurrences(text, bad_key), 1u) << c.name << ": the same error once\n" << text;
    }
  }
#endif
}

TEST(SweepMpi, AFailureOnRankZeroDuringTheCasesAbortsTheJobAndTheJournalResumes) {
#ifndef SMASIM_TEST_MPI
  GTEST_SKIP() << "built without MPI";
#else
  // A full disk on rank 0 while the cases run: RLIMIT_FSIZE (ulimit -f, in
  // 512-byte blocks in sh) stops the journal's growth with EFBIG (SIGXFSZ
  // ignored). The job must end at once, naming the rank and the case,
  // leave no output and a journal that a second run completes.
  const fs::path dir = fresh_dir("mpi_abort");
  write(dir / "s.toml", sweep_text("kind = \"grid\"", "[[vary]]\nkey = \"gains.tdc.omega_n\"\n"
                                   "values = [2.0, 2.25, 2.5, 2.75, 3.0, 3.25, 3.5, 3.75, 4.0, 4.25, 4.5, 4.75]\n",
                                   1.0));
  const fs::path out = dir / "out.h5";
  const std::string command = sweep_command(dir / "s.toml", out, "-q");
  const std::string limited = "sh -c \"trap '' XFSZ; ulimit -f 8; exec " + std::string(SMASIM_BINARY) + " sweep '" +
                              (dir / "s.toml").string() + "' -o '" + out.string() + "' -q\"";
  const auto start = std::chrono::steady_clock::now();
  std::string text;
  // Open MPI's shared-memory transport sizes its files with ftruncate,
  // which the limit refuses too: TCP on loopback instead.
  const int status =
      run(mpirun(60) + "--mca btl self,tcp " + rank_part(limited) + " : " + rank_part(command) + " 2>&1", &text);
  EXPECT_NE(status, 0) << text;
  EXPECT_NE(status, 124) << "timed out: a rank hung\n" << text;
  EXPECT_LT(seconds_since(start), 30.0);
  EXPECT_TRUE(std::regex_search(text, std::regex("smasim: sweep: rank 0, case [0-9]+: .*cannot append to the journal")))
      << text;
  EXPECT_FALSE(fs::exists(out));
  ASSERT_TRUE(fs::exists(simulation::journal_path(out)));
  const auto journaled = fs::file_size(simulation::journal_path(out));
  EXPECT_GT(journaled, 0u);
  EXPECT_LE(journaled, 8u * 512u);

  // The same command without the limit continues from the journal.
  ASSERT_EQ(run(mpirun(120) + "-n 2 " + sweep_command(dir / "s.toml", out), &text), 0) << text;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(text, m, std::regex("12 cases, ([0-9]+) from the journal, ([0-9]+) run now"))) << text;
  EXPECT_GE(std::stoi(m[1]), 1);
  EXPECT_EQ(std::stoi(m[1]) + std::stoi(m[2]), 12);
  EXPECT_EQ(io::read_file_status(out), "complete");
#endif
}

TEST(SweepMpi, AFailureOnAWorkerRankAbortsTheJobAndTheJournalResumes) {
#ifndef SMASIM_TEST_MPI
  GTEST_SKIP() << "built without MPI";
#else
  // Rank 1 fails outside a case after one (work()'s error path, reached
  // through the testing aid of simulation/mpi/sweep_mpi.h): it must print
  // its rank and the case, end the job at once (rank 0 included, which is
  // busy coordinating and running cases), and leave the journal with the
  // cases finished so far, which the same command then completes.
  const fs::path dir = fresh_dir("mpi_worker_abort");
  write(dir / "s.toml", sweep_text("kind = \"grid\"", "[[vary]]\nkey = \"gains.tdc.omega_n\"\n"
                                   "values = [2.0, 2.25, 2.5, 2.75, 3.0, 3.25, 3.5, 3.75, 4.0, 4.25, 4.5, 4.75]\n",
                                   1.0));
  const fs::path out = dir / "out.h5";
  const std::string command = sweep_command(dir / "s.toml", out, "-q");
  const auto start = std::chrono::steady_clock::now();
  std::string text;
  const int status = run(mpirun(60) + rank_part(command) + " : " +
                             rank_part("env SMASIM_SWEEP_TEST_WORKER_FAILS_AFTER=1 " + command),
                         &text);
  EXPECT_NE(status, 0) << text;
  EXPECT_NE(status, 124) << "timed out: a rank hung\n" << text;
  EXPECT_LT(seconds_since(start), 30.0);
  EXPECT_TRUE(std::regex_search(
      text, std::regex("smasim: sweep: rank 1, case [0-9]+: injected failure \\(SMASIM_SWEEP_TEST_WORKER_FAILS_AFTER = 1\\)")))
      << text;
  EXPECT_NE(text.find("ending every rank (MPI_Abort); run the same command again"), std::string::npos) << text;
  EXPECT_FALSE(fs::exists(out));
  ASSERT_TRUE(fs::exists(simulation::journal_path(out)));
  // Rank 1's first result reached rank 0 with its request for a second case.
  const std::size_t journaled = journal_records(simulation::journal_path(out));
  EXPECT_GE(journaled, 1u);

  ASSERT_EQ(run(mpirun(120) + "-n 2 " + sweep_command(dir / "s.toml", out), &text), 0) << text;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(text, m, std::regex("12 cases, ([0-9]+) from the journal, ([0-9]+) run now"))) << text;
  EXPECT_EQ(static_cast<std::size_t>(std::stoi(m[1])), journaled);
  EXPECT_EQ(std::stoi(m[1]) + std::stoi(m[2]), 12);
  EXPECT_EQ(io::read_file_status(out), "complete");
  const std::vector<double> index = column(out, "cases", "index");
  ASSERT_EQ(index.size(), 12u);
  for (std::size_t k = 0; k < 12; ++k) EXPECT_EQ(index[k], static_cast<double>(k));
#endif
}

TEST(SweepMpi, ACaseThatFailsInTheSimulationIsRecordedNotAborted) {
#ifndef SMASIM_TEST_MPI
  GTEST_SKIP() << "built without MPI";
#else
  const fs::path dir = fresh_dir("mpi_failed_case");
  write(dir / "s.toml", sweep_text("kind = \"grid\"",
                                   "[[vary]]\nkey = \"scenario.solver.max_evaluations\"\nvalues = [300, 100000000, 300]\n",
                                   2.0));
  std::string text;
  EXPECT_EQ(run(mpirun(120) + "-n 2 " + sweep_command(dir / "s.toml", dir / "o.h5"), &text), 1) << text;
  EXPECT_NE(text.find("2 of 3 cases failed"), std::string::npos) << text;
  EXPECT_EQ(text_column(dir / "o.h5", "cases", "status"), (std::vector<std::string>{"failed", "complete", "failed"}));
  EXPECT_EQ(io::read_file_status(dir / "o.h5"), "complete");
#endif
}

TEST(SweepWithoutMpi, AnMpiLauncherGetsAClearMessageOnce) {
#ifdef SMASIM_TEST_MPI
  GTEST_SKIP() << "built with MPI (configure with -DSMASIM_WITH_MPI=OFF to run this)";
#else
  // What mpirun -n 2 sets for each process (simulation::launched_under_mpi):
  // every process refuses with exit 2, and only rank 0 prints why.
  const fs::path dir = fresh_dir("no_mpi");
  write(dir / "s.toml", sweep_text("kind = \"grid\"", "[[vary]]\nkey = \"gains.tdc.omega_n\"\nvalues = [3.0]\n", 1.0));
  for (const int rank : {0, 1}) {
    std::string text;
    EXPECT_EQ(run("OMPI_COMM_WORLD_SIZE=2 OMPI_COMM_WORLD_RANK=" + std::to_string(rank) + " " +
                      sweep_command(dir / "s.toml", dir / "o.h5"),
                  &text),
              2)
        << text;
    if (rank == 0) {
      EXPECT_NE(text.find("built without MPI"), std::string::npos) << text;
      EXPECT_NE(text.find("--threads N"), std::string::npos) << text;
    } else {
      EXPECT_EQ(text, "") << "rank 1 prints nothing";
    }
    EXPECT_FALSE(fs::exists(dir / "o.h5"));
    EXPECT_FALSE(fs::exists(dir / "o.h5.journal"));
  }
#endif
}

TEST(SweepMpi, TwoRanksGiveTheThreadedRunsBits) {
#ifndef SMASIM_TEST_MPI
  GTEST_SKIP() << "built without MPI";
#else
  const fs::path dir = fresh_dir("mpi");
  write(dir / "s.toml", sweep_text("kind = \"monte_carlo\"\nsamples = 6\nseed = 3",
                                   "[[vary]]\nkey = \"parameters.wire.h\"\ndistribution = \"uniform\"\nrelative = 0.1\n"
                                   "[[vary]]\nkey = \"scenario.controller.sensor.seed\"\ndistribution = \"seed\"\n",
                                   5.0, "scenario.controller.sensor.noise_std = 0.05\n"));
  std::string out;
  ASSERT_EQ(run(sweep_command(dir / "s.toml", dir / "threads.h5", "--threads 1 -q"), &out), 0) << out;
  ASSERT_EQ(run(mpirun(120) + "-n 2 " + sweep_command(dir / "s.toml", dir / "ranks.h5", "-q"), &out), 0) << out;
  expect_same_table(dir / "threads.h5", dir / "ranks.h5");
#endif
}

}  // namespace
