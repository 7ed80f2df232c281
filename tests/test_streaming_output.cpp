// Streamed output (io::RunStream, simulation::stream_scenario) against the
// in-memory path it replaces in `smasim run`, decimation ([output] every),
// failed and abandoned runs, and the memory bound (issue 13 §5).

#include <gtest/gtest.h>

#include <hdf5.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "io/hdf5_file.h"
#include "io/input_error.h"
#include "simulation/metrics.h"
#include "simulation/scenario.h"
#include "simulation/scenario_run.h"
#include "simulation/simulation.h"

namespace fs = std::filesystem;
using namespace smasim;

namespace {

fs::path scratch_directory() {
  return fs::temp_directory_path() / ("smasim_streaming_" + std::to_string(::getpid()));
}

fs::path scratch(const std::string& name) {
  fs::create_directories(scratch_directory());
  return scratch_directory() / name;
}

/// Removes the scratch directory when the tests end.
class ScratchCleanup : public ::testing::Environment {
 public:
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(scratch_directory(), ec);
  }
};
const auto* const cleanup = ::testing::AddGlobalTestEnvironment(new ScratchCleanup);

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

simulation::Scenario shipped(const std::string& name, const std::string& replace_from = {},
                             const std::string& replace_to = {}, const std::string& append = {}) {
  const fs::path path = fs::path(SMASIM_SOURCE_DIR) / "data" / "scenarios" / name;
  std::string text = read_text(path);
  if (!replace_from.empty()) {
    const auto at = text.find(replace_from);
    EXPECT_NE(at, std::string::npos) << replace_from;
    text.replace(at, replace_from.size(), replace_to);
  }
  text += append;
  return simulation::parse_scenario(text, path.string(), path.parent_path());
}

/// Writes the scenario's first variant through the in-memory path
/// (run_scenario + write_run) or the streamed one; returns the file.
fs::path write(const simulation::Scenario& s, bool streamed, const std::string& file) {
  const fs::path out = scratch(file);
  std::ostringstream log;
  io::Hdf5Writer writer = io::Hdf5Writer::create(out, simulation::file_header(s.text, s.solver));
  const std::string path = s.name + "/" + std::string(models::to_string(s.variants.front()));
  if (streamed) {
    (void)simulation::stream_scenario(writer, s, s.variants.front(), path, log);
  } else {
    writer.write_run(simulation::run_scenario(s, s.variants.front(), path, log).record);
  }
  writer.finish();
  return out;
}

io::RunRecord only_run(const fs::path& file) {
  const std::vector<std::string> runs = io::list_runs(file);
  EXPECT_EQ(runs.size(), 1u);
  return io::read_run(file, runs.front());
}

const io::Channel& channel(const io::RunRecord& r, const std::string& name) {
  for (const io::Channel& c : r.channels)
    if (c.name == name) return c;
  throw std::runtime_error("no channel " + name);
}

/// Bit-for-bit equal records (the wall time aside: it is measured).
void expect_same_record(const io::RunRecord& a, const io::RunRecord& b) {
  EXPECT_EQ(a.path, b.path);
  ASSERT_EQ(a.channels.size(), b.channels.size());
  for (std::size_t i = 0; i < a.channels.size(); ++i) {
    SCOPED_TRACE(a.channels[i].name);
    EXPECT_EQ(a.channels[i].name, b.channels[i].name);
    EXPECT_EQ(a.channels[i].units, b.channels[i].units);
    ASSERT_EQ(a.channels[i].values.size(), b.channels[i].values.size());
    for (std::size_t k = 0; k < a.channels[i].values.size(); ++k) {
      const double x = a.channels[i].values[k], y = b.channels[i].values[k];
      if (!(x == y || (std::isnan(x) && std::isnan(y)))) {
        ADD_FAILURE() << "row " << k << ": " << x << " != " << y;
        break;
      }
    }
  }
  ASSERT_EQ(a.events.size(), b.events.size());
  for (std::size_t i = 0; i < a.events.size(); ++i) {
    EXPECT_EQ(a.events[i].t, b.events[i].t);
    EXPECT_EQ(a.events[i].indicator, b.events[i].indicator);
    EXPECT_EQ(a.events[i].from, b.events[i].from);
    EXPECT_EQ(a.events[i].to, b.events[i].to);
    EXPECT_EQ(a.events[i].xi_after, b.events[i].xi_after);
  }
  ASSERT_EQ(a.stats.size(), b.stats.size());
  for (std::size_t i = 0; i < a.stats.size(); ++i) {
    EXPECT_EQ(a.stats[i].name, b.stats[i].name);
    if (a.stats[i].name != "wall_time") {
      EXPECT_EQ(a.stats[i].value, b.stats[i].value) << a.stats[i].name;
    }
  }
  ASSERT_EQ(a.metrics.size(), b.metrics.size());
  for (std::size_t i = 0; i < a.metrics.size(); ++i) {
    EXPECT_EQ(a.metrics[i].name, b.metrics[i].name);
    EXPECT_EQ(a.metrics[i].value, b.metrics[i].value) << a.metrics[i].name;
  }
  EXPECT_EQ(a.attributes, b.attributes);
  EXPECT_EQ(a.failed, b.failed);
  EXPECT_EQ(a.failure_message, b.failure_message);
}

/// The chunk length of a 1-D dataset.
hsize_t chunk_of(const fs::path& file, const std::string& dataset) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const hid_t d = H5Dopen2(f, dataset.c_str(), H5P_DEFAULT);
  const hid_t plist = H5Dget_create_plist(d);
  hsize_t chunk = 0;
  const int rank = H5Pget_chunk(plist, 1, &chunk);
  H5Pclose(plist);
  H5Dclose(d);
  H5Fclose(f);
  return rank == 1 ? chunk : 0;
}

}  // namespace

// ------------------------------------------------------------ RunStream ---

TEST(RunStream, BuffersAtMostOneChunkAndWritesWhatWriteRunWrites) {
  // Two tables of different lengths, more than three chunks, not a multiple.
  const std::size_t n = 3 * io::kChannelChunkElements + 17, m = n / 3;
  io::RunRecord expected;
  expected.path = "study/run";
  expected.channels = {{"t", "s", {}}, {"y", "m", {}}, {"t_sample", "s", {}}};
  for (std::size_t i = 0; i < n; ++i) {
    expected.channels[0].values.push_back(0.5 * static_cast<double>(i));
    expected.channels[1].values.push_back(std::sin(0.01 * static_cast<double>(i)));
  }
  for (std::size_t i = 0; i < m; ++i) expected.channels[2].values.push_back(1.5 * static_cast<double>(i));
  expected.events = {{1.0, "tau_A", "none", "MA", 0.9, 0.9, 0.9}};
  expected.stats = {{"steps", 12, "1"}};
  expected.metrics = {{"t_settle", 3.5, "s"}};
  expected.attributes = {{"variant", "modified"}};

  const fs::path in_memory = scratch("run_memory.h5"), streamed = scratch("run_streamed.h5");
  {
    io::Hdf5Writer w = io::Hdf5Writer::create(in_memory, {});
    w.write_run(expected);
    w.finish();
  }
  {
    io::Hdf5Writer w = io::Hdf5Writer::create(streamed, {});
    io::RunStream s = w.begin_run("study/run", {{{"t", "s"}, {"y", "m"}}, {{"t_sample", "s"}}});
    // Nothing else may be written while the stream is open.
    EXPECT_THROW(w.write_run(io::RunRecord{.path = "other"}), io::Hdf5Error);
    EXPECT_THROW(w.finish(), io::Hdf5Error);
    std::size_t most_buffered = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double row[] = {expected.channels[0].values[i], expected.channels[1].values[i]};
      s.append(0, row);
      if (i < m) s.append(1, std::span<const double>(&expected.channels[2].values[i], 1));
      most_buffered = std::max({most_buffered, s.buffered_rows(0), s.buffered_rows(1)});
      ASSERT_LE(s.buffered_rows(0), io::kChannelChunkElements);
    }
    EXPECT_EQ(most_buffered, io::kChannelChunkElements - 1);  // a full chunk is written at once
    EXPECT_EQ(s.rows(0), n);
    EXPECT_EQ(s.buffered_rows(0), n % io::kChannelChunkElements);
    EXPECT_THROW(s.append(0, std::vector<double>{1.0}), io::Hdf5Error);  // wrong width
    EXPECT_THROW(s.append(2, std::vector<double>{1.0}), io::Hdf5Error);  // no such table
    io::RunRecord rest = expected;
    rest.channels.clear();
    s.finish(rest);
    w.finish();
  }
  expect_same_record(only_run(in_memory), only_run(streamed));
  EXPECT_EQ(chunk_of(streamed, "/study/run/t"), chunk_of(in_memory, "/study/run/t"));
  EXPECT_EQ(io::read_file_status(streamed), "complete");
}

TEST(RunStream, AShortRunIsWrittenExactlyAsWriteRunWritesIt) {
  // Fewer rows than a chunk: the datasets are made at finish, one chunk of
  // their own length; an empty table's channels not kept when empty are absent.
  const fs::path file = scratch("short.h5");
  {
    io::Hdf5Writer w = io::Hdf5Writer::create(file, {});
    io::RunStream s = w.begin_run("r", {{{"t", "s", true}, {"V", "V", false}}, {{"t_sample", "s", true}, {"x", "m", false}}});
    for (int i = 0; i < 10; ++i) {
      const double row[] = {double(i), 2.0 * i};
      s.append(0, row);
    }
    s.finish({});
    w.finish();
  }
  const io::RunRecord r = only_run(file);
  ASSERT_EQ(r.channels.size(), 3u);  // t, V, t_sample (empty, kept); x (empty) left out
  EXPECT_EQ(r.channels[1].values, (std::vector<double>{0, 2, 4, 6, 8, 10, 12, 14, 16, 18}));
  EXPECT_TRUE(r.channels[2].values.empty());
  EXPECT_EQ(chunk_of(file, "/r/t"), 10u);
  EXPECT_EQ(chunk_of(file, "/r/t_sample"), io::kChannelChunkElements);
}

TEST(RunStream, AnAbandonedRunKeepsItsRowsUnderTheFailedNameOnly) {
  // An exception unwinding through a run: no file at the final name, the
  // rows computed so far (written and buffered) in <final>.failed.h5, run
  // and file marked failed.
  const fs::path file = scratch("abandoned.h5");
  fs::path failed = file;
  failed += ".failed.h5";
  const std::size_t n = 2 * io::kChannelChunkElements + 100;
  try {
    io::Hdf5Writer w = io::Hdf5Writer::create(file, {});
    io::RunStream s = w.begin_run("scenario/modified", {{{"t", "s"}}});
    for (std::size_t i = 0; i < n; ++i) {
      const double t = static_cast<double>(i);
      s.append(0, std::span<const double>(&t, 1));
      if (i == io::kChannelChunkElements + 1) {
        // Mid-run: only the temporary exists.
        EXPECT_FALSE(fs::exists(file));
        EXPECT_FALSE(fs::exists(failed));
      }
    }
    throw std::runtime_error("the run stopped");
  } catch (const std::runtime_error&) {
  }
  EXPECT_FALSE(fs::exists(file));
  ASSERT_TRUE(fs::exists(failed));
  EXPECT_EQ(io::read_file_status(failed), "failed");
  const io::RunRecord r = io::read_run(failed, "scenario/modified");
  EXPECT_TRUE(r.failed);
  EXPECT_EQ(r.failure_message, "run did not finish");
  ASSERT_EQ(r.channels.size(), 1u);
  ASSERT_EQ(r.channels[0].values.size(), n);
  EXPECT_EQ(r.channels[0].values.back(), static_cast<double>(n - 1));
}

// ---------------------------------------------- streamed = in memory ---

TEST(StreamedRun, EqualsTheInMemoryRunOnShippedScenarios) {
  struct Case {
    std::string file, from, to;
  };
  // Open loop with events (actuator, material point, linear load with PWM),
  // and a closed loop longer than a chunk (5000 samples).
  for (const Case& c : std::vector<Case>{{"minor_actuator.toml", "", ""},
                                          {"minor_isobaric.toml", "", ""},
                                          {"linear_pwm_step.toml", "", ""},
                                          {"step_tdc.toml", "t_end = 100.0", "t_end = 250.0"}}) {
    SCOPED_TRACE(c.file);
    const simulation::Scenario s = shipped(c.file, c.from, c.to);
    const fs::path a = write(s, false, "memory_" + c.file + ".h5"), b = write(s, true, "streamed_" + c.file + ".h5");
    const io::RunRecord ra = only_run(a), rb = only_run(b);
    expect_same_record(ra, rb);
    EXPECT_EQ(io::read_file_status(b), "complete");
    for (const io::Channel& ch : ra.channels)
      EXPECT_EQ(chunk_of(a, "/" + ra.path + "/" + ch.name), chunk_of(b, "/" + rb.path + "/" + ch.name)) << ch.name;
  }
}

TEST(StreamedRun, AFailedRunIsMarkedFailedWithTheRowsComputedSoFar) {
  // A work bound of 80 % of what the whole closed loop needs: the run
  // fails mid-way (at about 300 s of 400 s). The file is finished (status "failed"), holding the rows
  // up to where it stopped, the same as the in-memory path's.
  simulation::Scenario s = shipped("step_tdc.toml", "t_end = 100.0", "t_end = 400.0");
  const simulation::ScenarioRunResult full = simulation::run_scenario(s, s.variants.front(), "x", std::cerr);
  ASSERT_TRUE(full.completed);
  s.solver.max_evaluations = static_cast<long>(0.8 * static_cast<double>(full.statistics.residual_evaluations +
                                                                         full.statistics.indicator_evaluations));
  const fs::path a = write(s, false, "failed_memory.h5"), b = write(s, true, "failed_streamed.h5");
  EXPECT_EQ(io::read_file_status(b), "failed");
  const io::RunRecord ra = only_run(a), rb = only_run(b);
  ASSERT_TRUE(rb.failed);
  EXPECT_NE(rb.failure_message.find("too much work"), std::string::npos) << rb.failure_message;
  expect_same_record(ra, rb);
  const std::vector<double>& t = channel(rb, "t").values;
  ASSERT_GT(t.size(), io::kChannelChunkElements);  // some chunks were written before it failed
  EXPECT_GT(t.back(), 210.0);
  EXPECT_LT(t.back(), 390.0);
}

// ------------------------------------------------------------ decimation ---

namespace {

/// The rows of `full` a decimation by `every` keeps: every every-th output
/// row (row_kind 0), every event row, and the last.
std::vector<std::size_t> kept_rows(const std::vector<double>& row_kind, std::size_t every) {
  std::vector<std::size_t> kept;
  std::size_t outputs = 0;
  for (std::size_t i = 0; i < row_kind.size(); ++i) {
    const bool event = row_kind[i] != 0.0;
    if (event || outputs % every == 0) kept.push_back(i);
    if (!event) ++outputs;
  }
  if (!row_kind.empty() && (kept.empty() || kept.back() != row_kind.size() - 1)) kept.push_back(row_kind.size() - 1);
  return kept;
}

}  // namespace

TEST(Decimation, KeepsEveryKthRowEveryEventRowAndTheLast) {
  const std::size_t every = 7;
  // An open loop with process changes (its event rows must all stay).
  const simulation::Scenario full = shipped("minor_actuator.toml");
  simulation::Scenario d = full;
  d.output_every = every;
  const fs::path f = write(full, false, "full.h5"), m = write(d, false, "every_memory.h5"),
                 st = write(d, true, "every_streamed.h5");
  const io::RunRecord rf = only_run(f), rm = only_run(m), rs = only_run(st);
  expect_same_record(rm, rs);
  EXPECT_EQ(rs.attributes.at("output_every"), "7");
  EXPECT_EQ(rf.attributes.count("output_every"), 0u);

  const std::vector<std::size_t> kept = kept_rows(channel(rf, "row_kind").values, every);
  std::size_t events = 0;
  for (double k : channel(rf, "row_kind").values) events += k != 0.0;
  ASSERT_GT(events, 0u);
  ASSERT_LT(kept.size(), channel(rf, "t").values.size() / 3);
  for (const io::Channel& c : rf.channels) {
    SCOPED_TRACE(c.name);
    const std::vector<double>& got = channel(rs, c.name).values;
    ASSERT_EQ(got.size(), kept.size());
    for (std::size_t i = 0; i < kept.size(); ++i) ASSERT_EQ(got[i], c.values[kept[i]]) << "kept row " << i;
  }
  // The events table and the statistics do not depend on what is stored.
  EXPECT_EQ(rs.events.size(), rf.events.size());
  EXPECT_EQ(channel(rs, "t").values.front(), 0.0);
  EXPECT_EQ(channel(rs, "t").values.back(), channel(rf, "t").values.back());
}

TEST(Decimation, AClosedLoopKeepsEveryKthSampleAndItsMetricsSeeThemAll) {
  const std::size_t every = 20;
  const simulation::Scenario full = shipped("step_tdc.toml");
  const simulation::Scenario d = shipped("step_tdc.toml", "interval = 0.05", "interval = 0.05\nevery = 20");
  ASSERT_EQ(d.output_every, every);
  const fs::path f = write(full, false, "cl_full.h5"), st = write(d, true, "cl_every.h5");
  const io::RunRecord rf = only_run(f), rs = only_run(st);
  // Metrics (MODEL.md §4) from every sample, not from the stored ones.
  ASSERT_EQ(rs.metrics.size(), rf.metrics.size());
  for (std::size_t i = 0; i < rf.metrics.size(); ++i) EXPECT_EQ(rs.metrics[i].value, rf.metrics[i].value) << rf.metrics[i].name;
  const std::vector<double>& ts_full = channel(rf, "t_sample").values;
  const std::vector<double>& ts = channel(rs, "t_sample").values;
  ASSERT_EQ(ts.size(), (ts_full.size() + every - 1) / every + ((ts_full.size() - 1) % every != 0));
  for (std::size_t i = 0; i + 1 < ts.size(); ++i) EXPECT_EQ(ts[i], ts_full[i * every]);
  EXPECT_EQ(ts.back(), ts_full.back());
  for (const char* name : {"u", "measured", "reference"}) EXPECT_EQ(channel(rs, name).values.size(), ts.size());
  const std::vector<std::size_t> kept = kept_rows(channel(rf, "row_kind").values, every);
  EXPECT_EQ(channel(rs, "theta").values.size(), kept.size());
}

TEST(Decimation, EveryMustBeAPositiveInteger) {
  for (const std::string bad : {"0", "-3", "2.5", "\"4\""}) {
    SCOPED_TRACE(bad);
    try {
      (void)shipped("step_tdc.toml", "interval = 0.05", "interval = 0.05\nevery = " + bad);
      ADD_FAILURE() << "accepted every = " << bad;
    } catch (const io::InputError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("step_tdc.toml"), std::string::npos) << what;
      EXPECT_NE(what.find("output.every: must be an integer in [1, 1000000000]"), std::string::npos) << what;
    }
  }
}

// ----------------------------------------------- rows kept in memory ---

/// Rows whose kind is `output` (not an event row).
std::size_t grid_rows_in(const simulation::SimulationResult& r) {
  return static_cast<std::size_t>(std::count(r.row_kind.begin(), r.row_kind.end(), 0));
}

TEST(RowLimit, TheCountCheckedBeforeARunIsTheRowsItStores) {
  // stored_grid_rows is what require_rows_fit_in_memory compares with its
  // limit: it must be the rows the decimating sink keeps, events aside.
  for (const std::size_t every : {std::size_t{1}, std::size_t{7}, std::size_t{8}}) {
    SCOPED_TRACE(every);
    simulation::Scenario s = shipped("minor_actuator.toml");
    s.output_every = every;
    const simulation::SimulationResult r = simulation::simulate(s, s.variants.front());
    EXPECT_EQ(static_cast<double>(grid_rows_in(r)), simulation::stored_grid_rows(s));
  }
  for (const char* every : {"1", "20", "21"}) {
    SCOPED_TRACE(every);
    const simulation::Scenario s =
        shipped("step_tdc.toml", "interval = 0.05", std::string("interval = 0.05\nevery = ") + every);
    std::ostringstream log;
    const io::RunRecord rec = simulation::run_scenario(s, s.variants.front(), "x", log).record;
    EXPECT_EQ(static_cast<double>(channel(rec, "t_sample").values.size()), simulation::stored_grid_rows(s));
  }
}

TEST(RowLimit, ARunKeptInMemoryBeyondTheLimitIsRefusedWithTheWaysAroundIt) {
  // A small limit injected (the real one, 1e7, is checked below without a run).
  simulation::Scenario s = shipped("minor_actuator.toml");
  const double rows = simulation::stored_grid_rows(s);
  ASSERT_GT(rows, 100.0);
  EXPECT_NO_THROW(simulation::require_rows_fit_in_memory(s, "this test", rows));
  try {
    simulation::require_rows_fit_in_memory(s, "this test", rows - 1.0);
    ADD_FAILURE() << "accepted " << rows << " rows with a limit of " << rows - 1.0;
  } catch (const io::InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("minor_actuator.toml: output.interval: the run stores " +
                        std::to_string(static_cast<long long>(rows)) + " output rows"),
              std::string::npos)
        << what;
    EXPECT_NE(what.find("; this test keeps its rows in memory, at most " + std::to_string(static_cast<long long>(rows - 1.0))),
              std::string::npos)
        << what;
    EXPECT_NE(what.find("`smasim run`, which streams"), std::string::npos) << what;
    EXPECT_NE(what.find("[output] every = 2 or more"), std::string::npos) << what;
  }
  // The `every` the message names is enough.
  s.output_every = 2;
  EXPECT_NO_THROW(simulation::require_rows_fit_in_memory(s, "this test", rows - 1.0));

  // The real limit: a 1e6 s closed loop at 20 Hz is 2e7 samples. The file
  // limit (1e8) accepts it for `smasim run`; a run kept in memory refuses
  // it before it starts, naming the limit and the `every` that fits.
  const simulation::Scenario long_loop = shipped("step_tdc.toml", "t_end = 100.0", "t_end = 1e6");
  ASSERT_EQ(long_loop.t_end_s, 1e6);
  try {
    std::ostringstream log;
    (void)simulation::run_scenario(long_loop, long_loop.variants.front(), "x", log);
    ADD_FAILURE() << "2e7 samples accepted";
  } catch (const io::InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("controller.period: the run stores 20000000 samples"), std::string::npos) << what;
    EXPECT_NE(what.find("this command (the Python package, a sweep or a study) keeps its rows in memory, at most 1e7"),
              std::string::npos)
        << what;
    EXPECT_NE(what.find("every = 3 or more"), std::string::npos) << what;
  }
  // The open-loop path of every in-memory caller (studies, Python, sweeps).
  simulation::Scenario long_open = shipped("major_loop.toml");
  long_open.t_end_s = 1e6;
  long_open.output_interval_s = 0.05;
  EXPECT_THROW((void)simulation::simulate(long_open, long_open.variants.front()), io::InputError);
}

// ------------------------------------------------- metrics as they come ---

TEST(StepMetricsAccumulator, EqualsTheWholeRecordAlgorithmAtEveryLength) {
  // The whole-record algorithm MODEL.md §4 describes, written out directly,
  // against the accumulator fed one sample at a time, on a noisy step whose
  // window (2 s) holds a part of the record at every length.
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.4);
  const double r = 80.0, window = 2.0;
  std::vector<double> t, e, u;
  simulation::StepMetricsAccumulator acc(r, window);
  for (int k = 0; k < 400; ++k) {
    t.push_back(0.05 * k);
    e.push_back(r * std::exp(-0.3 * t.back()) + (k > 200 ? noise(rng) : 3.0 * noise(rng)));
    u.push_back(std::round(10.0 * e.back()) / 10.0);
    acc.add(t.back(), e.back(), u.back());
    // Reference, from the whole record so far.
    const std::size_t n = t.size();
    std::size_t first_inside = n;
    while (first_inside > 0 && std::abs(e[first_inside - 1]) <= 0.02 * r) --first_inside;
    std::size_t begin = 0;
    while (t[begin] < t[n - 1] - window) ++begin;
    double sum = 0, e_min = e[begin], e_max = e[begin], rate_min = INFINITY, rate_max = -INFINITY, last_d = 0;
    std::size_t chattering = 0;
    for (std::size_t i = begin; i < n; ++i) {
      sum += e[i];
      e_min = std::min(e_min, e[i]);
      e_max = std::max(e_max, e[i]);
      if (i == 0) continue;
      const double rate = (e[i] - e[i - 1]) / (t[i] - t[i - 1]);
      rate_min = std::min(rate_min, rate);
      rate_max = std::max(rate_max, rate);
      const double d = u[i] - u[i - 1];
      if (d == 0) continue;
      if (last_d != 0 && (d > 0) != (last_d > 0)) ++chattering;
      last_d = d;
    }
    const simulation::StepMetrics m = acc.result();
    ASSERT_EQ(m.settled, first_inside < n) << k;
    if (m.settled) {
      ASSERT_EQ(m.t_settle_s, t[first_inside]) << k;
    }
    ASSERT_EQ(m.window_samples, n - begin) << k;
    ASSERT_EQ(m.mean_error_deg, sum / static_cast<double>(n - begin)) << k;
    ASSERT_EQ(m.delta_error_deg, e_max - e_min) << k;
    ASSERT_EQ(m.delta_error_dot_deg_per_s, rate_max >= rate_min ? rate_max - rate_min : 0.0) << k;
    ASSERT_EQ(m.chattering, chattering) << k;
  }
  const simulation::StepMetrics whole = simulation::step_metrics(t, e, u, r, window);
  EXPECT_EQ(whole.mean_error_deg, acc.result().mean_error_deg);
  EXPECT_TRUE(whole.settled);
}

// ---------------------------------------------------------- memory bound ---

namespace {

/// Peak RSS [KiB] of a child process that streams the closed-loop TDC step
/// (dopri5: cheap per sample) over `t_end_s` into a file.
long child_peak_rss_kib(double t_end_s, const fs::path& out) {
  const simulation::Scenario s = shipped(
      "step_tdc.toml", "t_end = 100.0",
      "t_end = " + std::to_string(t_end_s) + "\n[solver]\nname = \"dopri5\"\nrtol = 1e-6\natol = 1e-8");
  const pid_t pid = ::fork();
  if (pid == 0) {
    int code = 0;
    try {
      io::Hdf5Writer writer = io::Hdf5Writer::create(out, simulation::file_header(s.text, s.solver));
      std::ostringstream log;
      const auto r = simulation::stream_scenario(writer, s, s.variants.front(), "r", log);
      writer.finish();
      code = r.completed ? 0 : 3;
    } catch (...) {
      code = 4;
    }
    ::_exit(code);
  }
  int status = 0;
  struct rusage usage {};
  if (::wait4(pid, &status, 0, &usage) != pid) return -1;
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "child status " << status;
  return usage.ru_maxrss;
}

}  // namespace

// AddressSanitizer keeps freed blocks in its quarantine (256 MB by default)
// before reusing them, so under it peak RSS grows with everything allocated
// and freed: it measures the sanitizer, not the run.
#if defined(__SANITIZE_ADDRESS__)
#define SMASIM_UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define SMASIM_UNDER_ASAN 1
#endif
#endif

TEST(StreamedRun, PeakMemoryDoesNotGrowWithTheLengthOfTheRun) {
#ifdef SMASIM_UNDER_ASAN
  GTEST_SKIP() << "peak RSS under AddressSanitizer includes its quarantine of freed blocks";
#endif
  // 20 times the samples (4 000 → 80 000, 1.4 MB → 29 MB of rows in memory
  // at 180 B a row, twice that in the in-memory record's channels): the
  // streamed run's peak RSS grows by less than 8 MB (measured: about 1 MB;
  // generous for the allocator's noise).
  const long short_run = child_peak_rss_kib(200.0, scratch("rss_short.h5"));
  const long long_run = child_peak_rss_kib(4000.0, scratch("rss_long.h5"));
  ASSERT_GT(short_run, 0);
  ASSERT_GT(long_run, 0);
  EXPECT_LT(long_run - short_run, 8 * 1024) << short_run << " KiB vs " << long_run << " KiB";
  std::cout << "peak RSS: " << short_run << " KiB at t_end = 200 s, " << long_run << " KiB at 4000 s\n";
  const io::RunRecord r = io::read_run(scratch("rss_long.h5"), "r");
  EXPECT_FALSE(r.failed);
  EXPECT_EQ(channel(r, "t").values.back(), 4000.0);
  EXPECT_EQ(channel(r, "t_sample").values.size(), 80000u);
}
