// Tests of io/hdf5_file.h: round trip of RunRecord and FileHeader, the file
// and run status, the write-to-temporary-then-rename protocol (finish,
// abandon, kill), errors that name the path, no HDF5 noise on stderr and no
// leaked HDF5 handles, and that h5dump (no smasim involved) reads the files.

#include "io/hdf5_file.h"
#include "io/input_error.h"
#include "io/output_file.h"

#include <gtest/gtest.h>
#include <hdf5.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <regex>
#include <string>
#include <vector>

namespace smasim::io {
namespace {

namespace fs = std::filesystem;

/// A fresh directory per test, removed afterwards; also checks that no test
/// leaves an HDF5 object open (the writer and reader must close everything
/// on every path, error paths included).
class Hdf5FileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("smasim_test_hdf5_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    EXPECT_EQ(H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL), 0) << "HDF5 objects left open";
    std::error_code ec;
    fs::permissions(dir_, fs::perms::owner_all, fs::perm_options::add, ec);
    fs::remove_all(dir_, ec);
  }
  fs::path file(const std::string& name) const { return dir_ / name; }

  fs::path dir_;
};

FileHeader sample_header() {
  FileHeader h;
  h.smasim_version = "0.1.0";
  h.git_revision = "abcdef123456";
  h.scenario_text = "[plant]\nparams = \"data/params/paper.toml\"\n# ünïcödé °C\n";
  h.attributes = {{"solver", "ida"}, {"rtol", "1e-8"}, {"atol", "1e-10"}};
  return h;
}

RunRecord sample_run(const std::string& path) {
  RunRecord r;
  r.path = path;
  const std::size_t long_length = 3 * kChannelChunkElements + 17;  // several chunks, last one partial
  Channel t{"t", "s", {}};
  Channel theta{"theta", "rad", {}};
  for (std::size_t i = 0; i < long_length; ++i) {
    t.values.push_back(1e-3 * static_cast<double>(i));
    theta.values.push_back(std::sin(1e-3 * static_cast<double>(i)));
  }
  r.channels.push_back(std::move(t));
  r.channels.push_back(std::move(theta));
  r.channels.push_back({"T", "degC", {20.0, 20.5, 21.25}});                    // shorter than a chunk
  r.channels.push_back({"measured", "rad", {}});                               // empty
  r.channels.push_back({"xi", "1", {0.0, -0.0, 1e-300, NAN, INFINITY, 1.0}});  // bit-exact specials
  r.events.push_back({0.125, "A_s", "hold", "reverse", 1.0, 1.0, 1.0});
  r.events.push_back({0.5, "sample", "reverse", "reverse", 0.75, 0.75, 1.0});
  r.events.push_back({0.75, "an_indicator_name_longer_than_thirty_two_bytes", "reverse", "hold", 0.25,
                      0.25, 0.25});
  r.stats = {{"steps", 1234.0, "1"}, {"residual_evaluations", 5678.0, "1"}, {"wall_time", 0.0123, "s"}};
  r.metrics = {{"rms_error", 0.0042, "rad"}, {"overshoot", 3.5, "%"}};
  r.attributes = {{"model", "original"}, {"controller", "tdc"}};
  return r;
}

void expect_same_bits(double a, double b) {
  if (std::isnan(a)) {
    EXPECT_TRUE(std::isnan(b));
  } else {
    EXPECT_EQ(a, b);
    EXPECT_EQ(std::signbit(a), std::signbit(b));
  }
}

void expect_equal(const RunRecord& a, const RunRecord& b) {
  EXPECT_EQ(a.path, b.path);
  ASSERT_EQ(a.channels.size(), b.channels.size());
  for (std::size_t i = 0; i < a.channels.size(); ++i) {
    SCOPED_TRACE(a.channels[i].name);
    EXPECT_EQ(a.channels[i].name, b.channels[i].name);  // order kept too
    EXPECT_EQ(a.channels[i].units, b.channels[i].units);
    ASSERT_EQ(a.channels[i].values.size(), b.channels[i].values.size());
    for (std::size_t k = 0; k < a.channels[i].values.size(); ++k)
      expect_same_bits(a.channels[i].values[k], b.channels[i].values[k]);
  }
  ASSERT_EQ(a.events.size(), b.events.size());
  for (std::size_t i = 0; i < a.events.size(); ++i) {
    EXPECT_EQ(a.events[i].t, b.events[i].t);
    EXPECT_EQ(a.events[i].indicator, b.events[i].indicator);
    EXPECT_EQ(a.events[i].from, b.events[i].from);
    EXPECT_EQ(a.events[i].to, b.events[i].to);
    EXPECT_EQ(a.events[i].xi_before, b.events[i].xi_before);
    EXPECT_EQ(a.events[i].xi_after, b.events[i].xi_after);
    EXPECT_EQ(a.events[i].memory_after, b.events[i].memory_after);
  }
  const auto expect_scalars = [](const std::vector<Scalar>& x, const std::vector<Scalar>& y) {
    ASSERT_EQ(x.size(), y.size());
    for (std::size_t i = 0; i < x.size(); ++i) {
      EXPECT_EQ(x[i].name, y[i].name);
      EXPECT_EQ(x[i].value, y[i].value);
      EXPECT_EQ(x[i].units, y[i].units);
    }
  };
  expect_scalars(a.stats, b.stats);
  expect_scalars(a.metrics, b.metrics);
  EXPECT_EQ(a.attributes, b.attributes);
  EXPECT_EQ(a.failed, b.failed);
  EXPECT_EQ(a.failure_message, b.failure_message);
}

/// Runs a shell command, returning its exit status and standard output.
int run_command(const std::string& command, std::string& output) {
  output.clear();
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return -1;
  char buffer[4096];
  std::size_t n = 0;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) output.append(buffer, n);
  return ::pclose(pipe);
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Hdf5Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "no Hdf5Error thrown";
  return {};
}

TEST_F(Hdf5FileTest, RoundTripsHeaderAndRuns) {
  const fs::path path = file("study.h5");
  const RunRecord first = sample_run("minor_isobaric/original");
  RunRecord second = sample_run("/minor_isobaric/modified");  // leading '/' accepted
  second.events.clear();                                      // empty table still written
  second.stats.clear();
  second.metrics.clear();
  second.attributes.clear();
  {
    auto writer = Hdf5Writer::create(path, sample_header());
    writer.write_run(first);
    writer.write_run(second);
    writer.finish();
  }
  const FileHeader header = read_header(path);
  EXPECT_EQ(header.smasim_version, "0.1.0");
  EXPECT_EQ(header.git_revision, "abcdef123456");
  EXPECT_EQ(header.scenario_text, sample_header().scenario_text);
  EXPECT_EQ(header.attributes, sample_header().attributes);
  EXPECT_EQ(read_file_status(path), "complete");
  EXPECT_FALSE(read_file_attribute(path, "failure_message").has_value());
  const auto created = read_file_attribute(path, "created");
  ASSERT_TRUE(created.has_value());
  EXPECT_TRUE(std::regex_match(*created, std::regex(R"(\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ)"))) << *created;

  EXPECT_EQ(list_runs(path), (std::vector<std::string>{"minor_isobaric/modified", "minor_isobaric/original"}));
  expect_equal(read_run(path, "minor_isobaric/original"), first);
  second.path = "minor_isobaric/modified";
  expect_equal(read_run(path, "/minor_isobaric/modified"), second);

  // One reader for many reads gives the same.
  const Hdf5Reader reader(path);
  EXPECT_EQ(reader.status(), "complete");
  expect_equal(reader.run("minor_isobaric/original"), first);
}

TEST_F(Hdf5FileTest, EmptyRunWritesEmptyTablesAndGroups) {
  const fs::path path = file("empty.h5");
  RunRecord empty;
  empty.path = "nothing";
  auto writer = Hdf5Writer::create(path, {});
  writer.write_run(empty);
  writer.finish();
  expect_equal(read_run(path, "nothing"), empty);
  // The table and groups exist (0 rows) for readers that index them blindly.
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  EXPECT_GT(H5Lexists(f, "/nothing/events", H5P_DEFAULT), 0);
  EXPECT_GT(H5Lexists(f, "/nothing/stats", H5P_DEFAULT), 0);
  EXPECT_GT(H5Lexists(f, "/nothing/metrics", H5P_DEFAULT), 0);
  const hid_t events = H5Dopen2(f, "/nothing/events", H5P_DEFAULT);
  ASSERT_GE(events, 0);
  const hid_t space = H5Dget_space(events);
  EXPECT_EQ(H5Sget_simple_extent_npoints(space), 0);
  H5Sclose(space);
  H5Dclose(events);
  H5Fclose(f);
}

TEST_F(Hdf5FileTest, FailedRunMarksRunAndFile) {
  const fs::path path = file("study.h5");
  RunRecord bad = sample_run("step/relay");
  bad.channels[1].values.resize(10);  // stopped part-way: channels of unequal length are kept as they are
  bad.failed = true;
  bad.failure_message = "IDA failed at t = 0.42 s: error test failed repeatedly";
  auto writer = Hdf5Writer::create(path, sample_header());
  writer.write_run(sample_run("step/tdc"));
  writer.write_run(bad);
  RunRecord later_bad = sample_run("step/pid");
  later_bad.failed = true;
  later_bad.failure_message = "second failure";
  writer.write_run(later_bad);
  writer.finish();

  EXPECT_EQ(read_file_status(path), "failed");
  EXPECT_EQ(read_file_attribute(path, "failure_message"), "step/relay: " + bad.failure_message);  // the first
  EXPECT_EQ(list_runs(path), (std::vector<std::string>{"step/pid", "step/relay", "step/tdc"}));
  expect_equal(read_run(path, "step/relay"), bad);
  EXPECT_FALSE(read_run(path, "step/tdc").failed);
}

TEST_F(Hdf5FileTest, FinalPathAppearsOnlyAtFinish) {
  const fs::path path = file("study.h5");
  auto writer = Hdf5Writer::create(path, sample_header());
  // A unique temporary beside the final file (io/output_file.h's naming).
  const fs::path expected_temp = writer.temporary_path();
  EXPECT_EQ(expected_temp.parent_path(), path.parent_path());
  EXPECT_TRUE(is_temporary_name_for(path, expected_temp.filename().string())) << expected_temp;
  EXPECT_EQ(writer.final_path(), path);
  EXPECT_TRUE(fs::exists(expected_temp));
  EXPECT_FALSE(fs::exists(path));
  writer.write_run(sample_run("a"));
  writer.flush();
  EXPECT_FALSE(fs::exists(path));
  writer.finish();
  EXPECT_TRUE(fs::exists(path));
  EXPECT_FALSE(fs::exists(expected_temp));
  EXPECT_EQ(read_file_status(path), "complete");

  // Spent: nothing more may be written.
  EXPECT_NE(error_of([&] { writer.write_run(sample_run("b")); }).find("already finished"), std::string::npos);
  EXPECT_NE(error_of([&] { writer.finish(); }).find("already finished"), std::string::npos);
  EXPECT_NE(error_of([&] { writer.flush(); }).find("already finished"), std::string::npos);
}

TEST_F(Hdf5FileTest, FinishReplacesAnOlderFileAtomically) {
  const fs::path path = file("study.h5");
  { std::ofstream(path) << "old results"; }
  auto writer = Hdf5Writer::create(path, sample_header());
  writer.write_run(sample_run("a"));
  { std::ifstream in(path); std::string text; std::getline(in, text); EXPECT_EQ(text, "old results"); }
  writer.finish();
  EXPECT_EQ(list_runs(path), std::vector<std::string>{"a"});
}

TEST_F(Hdf5FileTest, AbandonedWriterLeavesFailedFileWithTheData) {
  const fs::path path = file("study.h5");
  fs::path temp;
  try {
    auto writer = Hdf5Writer::create(path, sample_header());
    temp = writer.temporary_path();
    writer.write_run(sample_run("done"));
    throw std::runtime_error("the study crashed");  // unwinds through the writer
  } catch (const std::runtime_error&) {
  }
  fs::path failed = path;
  failed += ".failed.h5";
  EXPECT_FALSE(fs::exists(path));
  EXPECT_FALSE(fs::exists(temp));
  ASSERT_TRUE(fs::exists(failed));
  EXPECT_EQ(read_file_status(failed), "failed");
  EXPECT_EQ(read_file_attribute(failed, "failure_message"), "abandoned: run did not finish");
  expect_equal(read_run(failed, "done"), sample_run("done"));
}

TEST_F(Hdf5FileTest, MoveAssignmentAbandonsTheFileItReplaces) {
  auto writer = Hdf5Writer::create(file("one.h5"), {});
  writer = Hdf5Writer::create(file("two.h5"), {});
  EXPECT_TRUE(fs::exists(file("one.h5.failed.h5")));
  Hdf5Writer moved = std::move(writer);
  moved.finish();
  EXPECT_TRUE(fs::exists(file("two.h5")));
  EXPECT_NE(error_of([&] { writer.finish(); }).find("moved from"), std::string::npos);  // NOLINT(bugprone-use-after-move)
}

TEST_F(Hdf5FileTest, KilledWriterLeavesOnlyThePartialFileWithFlushedData) {
  // A SIGKILL runs no destructor: the temporary is all there is. After
  // flush() it holds the runs written so far; a byte copy stands in for it.
  const fs::path path = file("study.h5");
  auto writer = Hdf5Writer::create(path, sample_header());
  writer.write_run(sample_run("done"));
  writer.flush();
  const fs::path snapshot = file("snapshot.h5");
  fs::copy_file(writer.temporary_path(), snapshot);
  EXPECT_EQ(read_file_status(snapshot), "incomplete");
  expect_equal(read_run(snapshot, "done"), sample_run("done"));
  writer.finish();
}

TEST_F(Hdf5FileTest, ErrorsNameThePathAndPrintNothing) {
  const auto before = [] {
    H5E_auto2_t func = nullptr;
    void* data = nullptr;
    H5Eget_auto2(H5E_DEFAULT, &func, &data);
    return func;
  }();
  ::testing::internal::CaptureStderr();

  const fs::path missing = file("no_such_dir") / "study.h5";
  std::string message = error_of([&] { Hdf5Writer::create(missing, {}); });
  EXPECT_NE(message.find(missing.string()), std::string::npos) << message;
  EXPECT_NE(message.find("does not exist"), std::string::npos) << message;

  { std::ofstream(file("plain")) << "x"; }
  const fs::path under_file = file("plain") / "study.h5";
  message = error_of([&] { Hdf5Writer::create(under_file, {}); });
  EXPECT_NE(message.find(under_file.string()), std::string::npos) << message;

  // A directory this process cannot write to. root may write anywhere in a
  // chmod-ed directory, but not in /proc.
  fs::path read_only_dir = file("read_only");
  fs::create_directories(read_only_dir);
  fs::permissions(read_only_dir, fs::perms::owner_read | fs::perms::owner_exec);
  if (::geteuid() == 0) read_only_dir = "/proc";
  const fs::path unwritable = read_only_dir / "smasim_study.h5";
  // Where the temporary cannot be created for a reason of the path (root in
  // /proc: ENOENT), the path is bad input: io::InputError, as for a FIFO.
  try {
    Hdf5Writer::create(unwritable, {});
    ADD_FAILURE() << "no error for " << unwritable;
  } catch (const Hdf5Error& e) {
    message = e.what();
  } catch (const InputError& e) {
    message = e.what();
  }
  EXPECT_NE(message.find(unwritable.string()), std::string::npos) << message;
  EXPECT_FALSE(fs::exists(unwritable));

  // Reading: missing file, a file that is not HDF5, a run that is not there.
  message = error_of([&] { read_file_status(file("absent.h5")); });
  EXPECT_NE(message.find(file("absent.h5").string()), std::string::npos) << message;
  message = error_of([&] { read_header(file("plain")); });
  EXPECT_NE(message.find(file("plain").string()), std::string::npos) << message;
  {
    auto writer = Hdf5Writer::create(file("study.h5"), {});
    writer.write_run(sample_run("a/b"));
    writer.finish();
  }
  message = error_of([&] { read_run(file("study.h5"), "a/c"); });
  EXPECT_NE(message.find(file("study.h5").string()), std::string::npos) << message;
  EXPECT_NE(message.find("'/a/c'"), std::string::npos) << message;
  message = error_of([&] { read_run(file("study.h5"), "a"); });  // a group, but not a run
  EXPECT_NE(message.find("not a run"), std::string::npos) << message;

  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "") << "HDF5 printed its error stack";
  H5E_auto2_t after = nullptr;
  void* data = nullptr;
  H5Eget_auto2(H5E_DEFAULT, &after, &data);
  EXPECT_EQ(after, before) << "the caller's HDF5 error-printing setting was not restored";
}

TEST_F(Hdf5FileTest, RefusesBadRunsBeforeWritingAnything) {
  const fs::path path = file("study.h5");
  auto writer = Hdf5Writer::create(path, {});
  writer.write_run(sample_run("sweep/a"));

  std::string message = error_of([&] { writer.write_run(sample_run("sweep/a")); });
  EXPECT_NE(message.find("'/sweep/a'"), std::string::npos) << message;
  EXPECT_NE(message.find("already written"), std::string::npos) << message;
  EXPECT_NE(error_of([&] { writer.write_run(sample_run("sweep/a/t/x")); }).find("not a group"),
            std::string::npos);

  const auto refused = [&](RunRecord r) { return !error_of([&] { writer.write_run(r); }).empty(); };
  RunRecord r = sample_run("sweep/b");
  r.channels.push_back({"events", "1", {}});
  EXPECT_TRUE(refused(r));
  r = sample_run("sweep/b");
  r.channels.push_back({"theta", "rad", {}});
  EXPECT_TRUE(refused(r));
  r = sample_run("sweep/b");
  r.channels.push_back({"a/b", "1", {}});
  EXPECT_TRUE(refused(r));
  r = sample_run("sweep/b");
  r.attributes["status"] = "complete";
  EXPECT_TRUE(refused(r));
  r = sample_run("sweep/b");
  r.stats.push_back(r.stats.front());
  EXPECT_TRUE(refused(r));
  r = sample_run("sweep/b");
  r.events[0].indicator = std::string("nul\0inside", 10);
  EXPECT_TRUE(refused(r));
  for (const char* bad_path : {"", "/", "sweep//b", "sweep/b/", "sweep/./b", "sweep/../b"}) {
    SCOPED_TRACE(bad_path);
    EXPECT_TRUE(refused(sample_run(bad_path)));
  }
  FileHeader reserved_header;
  reserved_header.attributes["status"] = "?";
  EXPECT_NE(error_of([&] { Hdf5Writer::create(file("x.h5"), reserved_header); }).find("reserved"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(file("x.h5")));

  // None of that touched the file: still one run, still complete.
  writer.finish();
  EXPECT_EQ(list_runs(path), std::vector<std::string>{"sweep/a"});
  EXPECT_EQ(read_file_status(path), "complete");
}

TEST_F(Hdf5FileTest, H5dumpReadsTheFileWithoutSmasim) {
  std::string output;
  if (run_command("command -v h5dump", output) != 0) GTEST_SKIP() << "h5dump not installed (hdf5-tools)";
  const fs::path path = file("study.h5");
  {
    auto writer = Hdf5Writer::create(path, sample_header());
    writer.write_run(sample_run("minor_isobaric/original"));
    writer.finish();
  }
  const std::string quoted = "'" + path.string() + "'";

  ASSERT_EQ(run_command("h5dump -a /status " + quoted, output), 0) << output;
  EXPECT_NE(output.find("\"complete\""), std::string::npos) << output;

  ASSERT_EQ(run_command("h5dump -a /minor_isobaric/original/theta/units " + quoted, output), 0) << output;
  EXPECT_NE(output.find("\"rad\""), std::string::npos) << output;

  ASSERT_EQ(run_command("h5dump -a /minor_isobaric/original/stats/wall_time/units " + quoted, output), 0)
      << output;
  EXPECT_NE(output.find("\"s\""), std::string::npos) << output;

  // Header and storage properties: chunked, compressed, units beside each.
  ASSERT_EQ(run_command("h5dump -H -p " + quoted, output), 0) << output;
  for (const char* expected : {"ATTRIBUTE \"status\"", "ATTRIBUTE \"units\"", "ATTRIBUTE \"scenario\"",
                               "DATASET \"theta\"", "DATASET \"events\"", "GROUP \"stats\"",
                               "GROUP \"metrics\"", "CHUNKED", "DEFLATE", "LEVEL 4", "SHUFFLE",
                               "\"indicator\"", "\"memory_after\""})
    EXPECT_NE(output.find(expected), std::string::npos) << "missing " << expected;

  // The event table's strings, read by the tool.
  ASSERT_EQ(run_command("h5dump -d /minor_isobaric/original/events " + quoted, output), 0) << output;
  EXPECT_NE(output.find("an_indicator_name_longer_than_thirty_two_bytes"), std::string::npos) << output;
}

}  // namespace
}  // namespace smasim::io
