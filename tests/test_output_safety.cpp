// An output never destroys anything (issue 10 §1, io/output_file.h): through
// the smasim binary, every command refuses an output that is, or resolves to,
// one of its inputs, and an existing output that is not a regular file; every
// output is written under a unique, locked temporary and renamed when
// complete; signals remove the temporaries, a SIGKILLed run's temporary is
// removed by the next run; a full disk gives exit 1, no crash, no file.
// Through the io API: the same for io::OutputFile and io::check_outputs.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/mount.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "io/hdf5_file.h"
#include "io/input_error.h"
#include "io/output_file.h"

using namespace smasim;
namespace fs = std::filesystem;

namespace {

const fs::path kSource = SMASIM_SOURCE_DIR;
const fs::path kSynthetic = kSource / "data/measured/synthetic_isobaric";

/// A fresh directory per test, removed afterwards.
class OutputSafety : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("smasim_outsafe_" + std::string(info->name()) + "_" +
                                        std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  /// The names in `dir` (default: the test's directory), sorted.
  std::vector<std::string> names(const fs::path& dir = {}) const {
    std::vector<std::string> out;
    for (const auto& e : fs::directory_iterator(dir.empty() ? dir_ : dir)) out.push_back(e.path().filename().string());
    std::sort(out.begin(), out.end());
    return out;
  }
  fs::path write(const std::string& name, const std::string& text) const {
    std::ofstream(dir_ / name, std::ios::binary) << text;
    return dir_ / name;
  }

  fs::path dir_;
};

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

struct Outcome {
  int status;  ///< exit code, or -signal
  std::string err;
};

/// Starts `smasim args…`, stdout to /dev/null, stderr to `err_file`;
/// `before_exec` runs in the child (limits, signal dispositions).
pid_t spawn(const std::vector<std::string>& args, const fs::path& err_file,
            const std::function<void()>& before_exec = {}) {
  const pid_t pid = fork();
  if (pid == 0) {
    if (before_exec) before_exec();
    std::vector<std::string> copy = args;
    std::string binary = SMASIM_BINARY;
    std::vector<char*> argv{binary.data()};
    for (std::string& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    const int out = ::open("/dev/null", O_WRONLY);
    const int err = ::open(err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(out, 1);
    ::dup2(err, 2);
    ::execv(SMASIM_BINARY, argv.data());
    _exit(127);
  }
  return pid;
}

int wait_for(pid_t pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
}

/// Runs smasim to completion; stderr goes to a file outside `dir`.
Outcome smasim(const std::vector<std::string>& args, const std::function<void()>& before_exec = {}) {
  const fs::path err = fs::temp_directory_path() / ("smasim_outsafe_err_" + std::to_string(::getpid()));
  const int status = wait_for(spawn(args, err, before_exec));
  Outcome o{status, read(err)};
  fs::remove(err);
  return o;
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

/// A scenario in `dir` that names `params.toml` and `gains.toml` beside it.
fs::path closed_loop_scenario(const fs::path& dir) {
  fs::copy_file(kSource / "data/params/default.toml", dir / "params.toml");
  fs::copy_file(kSource / "data/gains/default.toml", dir / "gains.toml");
  std::string text = read(kSource / "data/scenarios/step_tdc.toml");
  for (auto [from, to] : {std::pair<std::string, std::string>{"parameters = \"default\"", "parameters = \"params.toml\""},
                          {"gains = \"default\"", "gains = \"gains.toml\""}}) {
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
  }
  std::ofstream(dir / "s.toml", std::ios::binary) << text;
  return dir / "s.toml";
}

/// The temporaries of `final_path` in its directory.
std::vector<std::string> temporaries_of(const fs::path& final_path) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(final_path.parent_path()))
    if (io::is_temporary_name_for(final_path, e.path().filename().string())) out.push_back(e.path().filename().string());
  return out;
}

/// Waits (polling, no time limit asserted) until `final_path` has a
/// temporary or the child has exited; true if a temporary appeared.
bool wait_for_temporary(const fs::path& final_path, pid_t child) {
  for (int i = 0; i < 20000; ++i) {
    if (!temporaries_of(final_path).empty()) return true;
    int status = 0;
    if (::waitpid(child, &status, WNOHANG) == child) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return false;
}

// ============================================ outputs that are inputs ===

TEST_F(OutputSafety, RunRefusesEveryFileTheScenarioNamesAsOutput) {
  const fs::path scenario = closed_loop_scenario(dir_);
  const std::vector<std::string> before = names();
  for (const char* input : {"params.toml", "gains.toml", "s.toml"}) {
    const std::string original = read(dir_ / input);
    const Outcome o = smasim({"run", scenario.string(), "-o", (dir_ / input).string(), "-q"});
    EXPECT_EQ(o.status, 2) << input << ": " << o.err;
    EXPECT_TRUE(contains(o.err, (dir_ / input).string() + ": this output is the input")) << o.err;
    EXPECT_EQ(read(dir_ / input), original) << input;
    EXPECT_EQ(names(), before) << "nothing created";
  }
}

TEST_F(OutputSafety, SymbolicLinkHardLinkAndDotDotFormsOfAnInputAreRefused) {
  const fs::path scenario = closed_loop_scenario(dir_);
  fs::create_directory(dir_ / "sub");
  fs::create_symlink(dir_ / "params.toml", dir_ / "sub" / "link.h5");
  fs::create_hard_link(dir_ / "gains.toml", dir_ / "sub" / "hard.h5");
  const std::string params = read(dir_ / "params.toml"), gains = read(dir_ / "gains.toml");
  for (const fs::path& out : {dir_ / "sub" / "link.h5", dir_ / "sub" / "hard.h5", dir_ / "sub" / ".." / "params.toml",
                              dir_ / "sub" / ".." / "sub" / ".." / "s.toml"}) {
    const Outcome o = smasim({"run", scenario.string(), "-o", out.string(), "-q"});
    EXPECT_EQ(o.status, 2) << out << ": " << o.err;
    EXPECT_TRUE(contains(o.err, out.string() + ": this output is the input")) << o.err;
  }
  EXPECT_EQ(read(dir_ / "params.toml"), params);
  EXPECT_EQ(read(dir_ / "gains.toml"), gains);
  EXPECT_TRUE(fs::is_symlink(dir_ / "sub" / "link.h5"));
  EXPECT_EQ(fs::hard_link_count(dir_ / "gains.toml"), 2u);
}

TEST_F(OutputSafety, CompareRefusesItsDataFilesAndDescriptionAsOutput) {
  fs::copy(kSynthetic, dir_ / "data");
  const fs::path bare = dir_ / "data" / "isobaric_50MPa.txt", description = dir_ / "data" / "dataset.toml";
  const std::string bare_text = read(bare), description_text = read(description);
  // compare d.txt -o d.txt
  Outcome o = smasim({"compare", bare.string(), "-o", bare.string(), "--no-plots"});
  EXPECT_EQ(o.status, 2) << o.err;
  EXPECT_TRUE(contains(o.err, bare.string() + ": this output is the input " + bare.string())) << o.err;
  // A data file named inside a description, and the description itself.
  for (const fs::path& out : {dir_ / "data" / "isobaric_200MPa.txt", description}) {
    const std::string text = read(out);
    o = smasim({"compare", description.string(), "-o", out.string(), "--no-plots"});
    EXPECT_EQ(o.status, 2) << out << ": " << o.err;
    EXPECT_TRUE(contains(o.err, out.string() + ": this output is the input")) << o.err;
    EXPECT_EQ(read(out), text);
  }
  // The parameter file, and a PNG that would land on a data file.
  o = smasim({"compare", bare.string(), "--params", (dir_ / "data" / "true_parameters.toml").string(), "-o",
              (dir_ / "data" / "true_parameters.toml").string(), "--no-plots"});
  EXPECT_EQ(o.status, 2) << o.err;
  fs::copy_file(bare, dir_ / "data" / "c_overlay.png");
  o = smasim({"compare", (dir_ / "data" / "c_overlay.png").string(), "-o", (dir_ / "data" / "c.h5").string()});
  EXPECT_EQ(o.status, 2) << o.err;
  EXPECT_TRUE(contains(o.err, "c_overlay.png: this output is the input")) << o.err;
  EXPECT_FALSE(fs::exists(dir_ / "data" / "c.h5"));
  EXPECT_EQ(read(bare), bare_text);
  EXPECT_EQ(read(description), description_text);
}

TEST_F(OutputSafety, FitRefusesParamsOutOnItsInputs) {
  fs::copy_file(kSynthetic / "isobaric_50MPa.txt", dir_ / "d.txt");
  fs::copy_file(kSource / "data/fit/default.toml", dir_ / "fit.toml");
  fs::copy_file(kSource / "data/params/default.toml", dir_ / "start.toml");
  for (const char* victim : {"d.txt", "fit.toml", "start.toml"}) {
    const std::string text = read(dir_ / victim);
    const Outcome o = smasim({"fit", (dir_ / "d.txt").string(), "--fit", (dir_ / "fit.toml").string(), "--params",
                              (dir_ / "start.toml").string(), "-o", (dir_ / "f.h5").string(), "--params-out",
                              (dir_ / victim).string(), "--no-plots"});
    EXPECT_EQ(o.status, 2) << victim << ": " << o.err;
    EXPECT_TRUE(contains(o.err, (dir_ / victim).string() + ": this output is the input")) << o.err;
    EXPECT_EQ(read(dir_ / victim), text);
  }
  // -o and --params-out on one file.
  const Outcome o = smasim({"fit", (dir_ / "d.txt").string(), "--fit", (dir_ / "fit.toml").string(), "-o",
                            (dir_ / "same").string(), "--params-out", (dir_ / "same").string(), "--no-plots"});
  EXPECT_EQ(o.status, 2) << o.err;
  EXPECT_TRUE(contains(o.err, "two outputs cannot share a file")) << o.err;
  EXPECT_FALSE(fs::exists(dir_ / "f.h5"));
}

TEST_F(OutputSafety, NonConvergedFitLeavesParamsOutUntouched) {
  fs::copy_file(kSynthetic / "isobaric_50MPa.txt", dir_ / "d.txt");
  std::string spec = read(kSource / "data/fit/default.toml");
  const std::string key = "max_iterations = 200";
  ASSERT_NE(spec.find(key), std::string::npos);
  spec.replace(spec.find(key), key.size(), "max_iterations = 1");
  write("fit.toml", spec);
  write("fitted.toml", "# the user's own file\n");
  const Outcome o = smasim({"fit", (dir_ / "d.txt").string(), "--fit", (dir_ / "fit.toml").string(), "-o",
                            (dir_ / "f.h5").string(), "--params-out", (dir_ / "fitted.toml").string(), "--no-plots"});
  EXPECT_EQ(o.status, 1) << o.err;
  EXPECT_EQ(read(dir_ / "fitted.toml"), "# the user's own file\n");
  EXPECT_EQ(io::read_file_status(dir_ / "f.h5"), "failed");
  EXPECT_NE(io::read_run(dir_ / "f.h5", "fit").attributes.at("parameters_out").find("[material]"), std::string::npos);
}

// ====================================== outputs that are not regular ===

TEST_F(OutputSafety, FifoDeviceDirectoryAndSocketAreNeverReplaced) {
  const std::string scenario = (kSource / "data/scenarios/minor_actuator.toml").string();
  ASSERT_EQ(::mkfifo((dir_ / "fifo.h5").c_str(), 0644), 0);
  fs::create_directory(dir_ / "dir.h5");
  ASSERT_EQ(::mkfifo((dir_ / "sibling.h5.failed.h5").c_str(), 0644), 0);  // where a failed writer keeps its data
  std::vector<fs::path> outputs{dir_ / "fifo.h5", dir_ / "dir.h5", dir_ / "sibling.h5"};
  const bool have_device = ::mknod((dir_ / "null.h5").c_str(), S_IFCHR | 0644, makedev(1, 3)) == 0;
  if (have_device) outputs.push_back(dir_ / "null.h5");
  else std::cerr << "mknod not permitted: the device case is not tested\n";
  fs::create_symlink(dir_ / "elsewhere.h5", dir_ / "dangling.h5");
  outputs.push_back(dir_ / "dangling.h5");
  const std::vector<std::string> before = names();
  for (const fs::path& out : outputs) {
    const Outcome o = smasim({"run", scenario, "-o", out.string(), "-q"});
    EXPECT_EQ(o.status, 2) << out << ": " << o.err;
    EXPECT_TRUE(contains(o.err, "exists and is")) << o.err;
  }
  EXPECT_EQ(names(), before);
  EXPECT_TRUE(fs::is_fifo(dir_ / "fifo.h5"));
  EXPECT_TRUE(fs::is_directory(dir_ / "dir.h5"));
  if (have_device) {
    EXPECT_TRUE(fs::is_character_file(dir_ / "null.h5"));
  }
  EXPECT_FALSE(fs::exists(dir_ / "elsewhere.h5"));
  // Directory commands: an existing PNG or table name that is a FIFO.
  fs::create_directory(dir_ / "study");
  ASSERT_EQ(::mkfifo((dir_ / "study" / "table1.txt").c_str(), 0644), 0);
  const Outcome o = smasim({"paper", "--no-plots", "-o", (dir_ / "study").string()});
  EXPECT_EQ(o.status, 2) << o.err;
  EXPECT_TRUE(contains(o.err, (dir_ / "study" / "table1.txt").string() + ": exists and is a FIFO")) << o.err;
  EXPECT_EQ(names(dir_ / "study"), std::vector<std::string>{"table1.txt"});
}

TEST_F(OutputSafety, OutputFileRefusesNonRegularPathsWithoutOpeningThem) {
  ASSERT_EQ(::mkfifo((dir_ / "fifo").c_str(), 0644), 0);
  fs::create_directory(dir_ / "dir");
  fs::create_symlink(dir_ / "target", dir_ / "link");
  for (const char* name : {"fifo", "dir", "link"}) {
    // A FIFO opened for writing would block here: the refusal must come
    // first. check_outputs refuses these as bad input before a command
    // creates anything; found by create, they are a failure at run time.
    EXPECT_THROW(io::OutputFile::create(dir_ / name), io::OutputError) << name;
    EXPECT_THROW(io::write_text_file(dir_ / name, "x"), io::OutputError) << name;
  }
  EXPECT_TRUE(fs::is_fifo(dir_ / "fifo"));
  EXPECT_FALSE(fs::exists(dir_ / "target"));
  EXPECT_EQ(names(), (std::vector<std::string>{"dir", "fifo", "link"}));
  // A path that becomes a FIFO while the temporary is written is not
  // replaced either; that is a failure at run time (exit 1), not bad input.
  io::OutputFile out = io::OutputFile::create(dir_ / "late");
  out.write("data");
  ASSERT_EQ(::mkfifo((dir_ / "late").c_str(), 0644), 0);
  EXPECT_THROW(out.commit(), io::OutputError);
  EXPECT_TRUE(fs::is_fifo(dir_ / "late"));
  EXPECT_TRUE(temporaries_of(dir_ / "late").empty());
}

TEST_F(OutputSafety, ACreateThatFailsAfterTheChecksIsARunTimeFailureNotBadInput) {
  // check_outputs passed these paths (exit 2 is only for what it finds);
  // then, as for `smasim paper`'s table1.txt after paper.h5 exists, the
  // directory went away or became a file, or the path a directory. That is
  // an OutputError (exit 1), never io::InputError (exit 2).
  fs::create_directory(dir_ / "gone");
  fs::create_directory(dir_ / "plain");
  const std::vector<fs::path> outputs{dir_ / "gone" / "table1.txt", dir_ / "plain" / "table1.txt",
                                      dir_ / "now_a_directory.txt"};
  io::check_outputs(outputs, {});
  fs::remove(dir_ / "gone");
  fs::remove(dir_ / "plain");
  write("plain", "x");  // a file where a directory is expected: ENOTDIR
  fs::create_directory(dir_ / "now_a_directory.txt");
  for (const fs::path& out : outputs) {
    try {
      io::write_text_file(out, "row\n");
      ADD_FAILURE() << "no error for " << out;
    } catch (const io::OutputError& e) {
      EXPECT_TRUE(contains(e.what(), out.string())) << e.what();
    } catch (const std::exception& e) {
      ADD_FAILURE() << out << ": not an OutputError: " << e.what();
    }
    try {
      io::Hdf5Writer::create(out, {});
      ADD_FAILURE() << "no error for " << out;
    } catch (const io::Hdf5Error& e) {
      EXPECT_TRUE(contains(e.what(), out.string())) << e.what();
    } catch (const std::exception& e) {
      ADD_FAILURE() << out << ": not an Hdf5Error: " << e.what();
    }
  }
  EXPECT_EQ(names(), (std::vector<std::string>{"now_a_directory.txt", "plain"}));
}

TEST_F(OutputSafety, CheckOutputsListsEveryProblemNamingBothPaths) {
  write("in.toml", "x");
  fs::create_symlink(dir_ / "in.toml", dir_ / "via_link");
  try {
    io::check_outputs({dir_ / "via_link", dir_ / "sub" / ".." / "in.toml", dir_ / "missing" / "x.h5",
                       dir_ / "a.h5", dir_ / "." / "a.h5", dir_ / ".."},
                      {dir_ / "in.toml"});
    FAIL() << "no InputError";
  } catch (const io::InputError& e) {
    const std::string m = e.what();
    EXPECT_TRUE(contains(m, (dir_ / "via_link").string() + ": this output is the input " + (dir_ / "in.toml").string())) << m;
    EXPECT_TRUE(contains(m, (dir_ / "sub" / ".." / "in.toml").string() + ": this output is the input")) << m;
    EXPECT_TRUE(contains(m, (dir_ / "missing" / "x.h5").string() + ": directory")) << m;
    EXPECT_TRUE(contains(m, "two outputs cannot share a file")) << m;
    EXPECT_TRUE(contains(m, "an output path must name a file")) << m;
  }
  // A directory that is to be created is fine when the command creates it.
  EXPECT_NO_THROW(io::check_outputs({dir_ / "new" / "deeper" / "x.h5"}, {}, true));
  // An input that does not exist yet is still compared by path.
  EXPECT_THROW(io::check_outputs({dir_ / "absent.toml"}, {dir_ / "." / "absent.toml"}), io::InputError);
}

// ========================================= temporaries: names, locks ===

TEST_F(OutputSafety, TemporaryNamesFitNameMaxForTheLongestLegalName) {
  // 255 bytes is NAME_MAX; "<name>.partial-<pid>" did not fit.
  const fs::path long_ascii = dir_ / (std::string(250, 'a') + ".h5");
  std::string utf8;  // 2-byte characters: the kept prefix must not split one
  while (utf8.size() < 248) utf8 += "\xc3\xa9";
  const fs::path long_utf8 = dir_ / (utf8 + ".txt");
  ASSERT_LE(long_utf8.filename().string().size(), 255u);
  for (const fs::path& p : {long_ascii, long_utf8}) {
    io::OutputFile out = io::OutputFile::create(p);
    const std::string name = out.temporary_path().filename().string();
    EXPECT_LE(name.size(), 64u) << name;
    EXPECT_TRUE(io::is_temporary_name_for(p, name));
    EXPECT_FALSE(io::is_temporary_name_for(dir_ / "other", name));
    const std::string kept = name.substr(0, name.find('.'));
    EXPECT_TRUE(kept.size() % 2 == 0 || p == long_ascii) << "a UTF-8 character was split";
    out.write("complete");
    out.commit();
    EXPECT_EQ(read(p), "complete");
  }
  const Outcome o = smasim({"run", (kSource / "data/scenarios/minor_actuator.toml").string(), "-o",
                            (dir_ / (std::string(240, 'r') + ".h5")).string(), "-q"});
  EXPECT_EQ(o.status, 0) << o.err;
  EXPECT_EQ(io::read_file_status(dir_ / (std::string(240, 'r') + ".h5")), "complete");
}

TEST_F(OutputSafety, TwoWritersToOnePathDoNotDisturbEachOther) {
  const fs::path path = dir_ / "out.txt";
  io::OutputFile first = io::OutputFile::create(path);
  first.write("first");
  // The second writer's clean-up must not take the first one's live temporary.
  io::OutputFile second = io::OutputFile::create(path);
  EXPECT_NE(first.temporary_path(), second.temporary_path());
  EXPECT_TRUE(fs::exists(first.temporary_path()));
  EXPECT_TRUE(io::remove_stale_temporaries(path).empty());
  second.write("second");
  second.commit();
  EXPECT_EQ(read(path), "second");
  first.commit();
  EXPECT_EQ(read(path), "first");
  EXPECT_EQ(names(), std::vector<std::string>{"out.txt"});

  // Two smasim processes, one output, at the same time: both complete.
  const std::string scenario = (kSource / "data/scenarios/minor_actuator.toml").string();
  const fs::path out = dir_ / "both.h5";
  const pid_t a = spawn({"run", scenario, "-o", out.string(), "-q"}, "/dev/null");
  const pid_t b = spawn({"run", scenario, "-o", out.string(), "-q"}, "/dev/null");
  EXPECT_EQ(wait_for(a), 0);
  EXPECT_EQ(wait_for(b), 0);
  EXPECT_EQ(io::read_file_status(out), "complete");
  EXPECT_EQ(names(), (std::vector<std::string>{"both.h5", "out.txt"}));
}

TEST_F(OutputSafety, TheHdf5WritersTemporaryIsLockedWhileHdf5HasItOpen) {
  // HDF5 opens the temporary itself (flock is off for it); the OFD lock of
  // io::OutputFile must still be held, so that no clean-up removes it.
  const fs::path path = dir_ / "study.h5";
  io::Hdf5Writer writer = io::Hdf5Writer::create(path, {});
  const int fd = ::open(writer.temporary_path().c_str(), O_RDWR);
  ASSERT_GE(fd, 0);
  struct flock lock {};
  lock.l_type = F_WRLCK;
  lock.l_whence = SEEK_SET;
  EXPECT_EQ(::fcntl(fd, F_OFD_SETLK, &lock), -1);
  EXPECT_TRUE(errno == EAGAIN || errno == EACCES) << std::strerror(errno);
  ::close(fd);
  EXPECT_TRUE(io::remove_stale_temporaries(path).empty());
  writer.finish();
  EXPECT_EQ(io::read_file_status(path), "complete");
  EXPECT_EQ(names(), std::vector<std::string>{"study.h5"});
}

// An abandoned writer keeps what it computed as <final>.failed.h5; when
// that name cannot be used (here a FIFO stands there: the library used
// directly, without the command line's check_outputs), the data stays under
// its temporary name instead of being deleted with the writer.
TEST_F(OutputSafety, AnAbandonedFileThatCannotBeKeptAsFailedStaysUnderItsTemporaryName) {
  const fs::path path = dir_ / "study.h5";
  ASSERT_EQ(::mkfifo((dir_ / "study.h5.failed.h5").c_str(), 0600), 0);
  std::string temporary;
  {
    io::Hdf5Writer writer = io::Hdf5Writer::create(path, {});
    temporary = writer.temporary_path().filename().string();
    io::RunRecord run;
    run.path = "kept";
    run.channels = {{"t", "s", {0.0, 1.0}}};
    writer.write_run(run);
  }  // destroyed without finish()
  std::vector<std::string> expected{"study.h5.failed.h5", temporary};
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(names(), expected);
  EXPECT_TRUE(fs::is_fifo(dir_ / "study.h5.failed.h5")) << "the FIFO was replaced";
  EXPECT_EQ(io::read_run(dir_ / temporary, "kept").channels.at(0).values, (std::vector<double>{0.0, 1.0}));
}

// ============================================================ signals ===

TEST_F(OutputSafety, SigintSigtermSighupRemoveTheTemporariesAndKillAsUsual) {
  for (const int sig : {SIGINT, SIGTERM, SIGHUP}) {
    int pipe_fds[2];
    ASSERT_EQ(::pipe(pipe_fds), 0);
    const fs::path path = dir_ / "out.txt";
    const pid_t child = fork();
    if (child == 0) {
      io::OutputFile text = io::OutputFile::create(path);
      io::Hdf5Writer h5 = io::Hdf5Writer::create(dir_ / "out.h5", {});
      text.write("being written");
      (void)!::write(pipe_fds[1], "r", 1);
      for (;;) ::pause();
    }
    char ready = 0;
    ASSERT_EQ(::read(pipe_fds[0], &ready, 1), 1);
    ::close(pipe_fds[0]);
    ::close(pipe_fds[1]);
    EXPECT_EQ(temporaries_of(path).size(), 1u);
    EXPECT_EQ(temporaries_of(dir_ / "out.h5").size(), 1u);
    ::kill(child, sig);
    EXPECT_EQ(wait_for(child), -sig) << "re-raised: the usual status";
    EXPECT_TRUE(names().empty()) << "signal " << sig << " left " << (names().empty() ? "" : names().front());
  }
}

TEST_F(OutputSafety, SignalsRemoveTemporariesCreatedOnEveryThread) {
  // Temporaries created on several threads at once (the fit runs a thread
  // pool): the handler may run on any thread while another is between
  // creating its temporary and registering it. Every round, a child keeps
  // four threads creating and discarding temporaries and is sent SIGTERM at
  // a moment it cannot choose; nothing may be left behind.
  constexpr int kThreads = 4;
  for (int round = 0; round < 40; ++round) {
    int pipe_fds[2];
    ASSERT_EQ(::pipe(pipe_fds), 0);
    const pid_t child = fork();
    if (child == 0) {
      std::vector<std::thread> threads;
      for (int k = 0; k < kThreads; ++k)
        threads.emplace_back([&, k] {
          const fs::path path = dir_ / ("t" + std::to_string(k) + ".txt");
          for (;;) {
            io::OutputFile f = io::OutputFile::create(path);
            f.write("x");
          }
        });
      (void)!::write(pipe_fds[1], "r", 1);
      for (std::thread& t : threads) t.join();
      _exit(0);
    }
    char ready = 0;
    ASSERT_EQ(::read(pipe_fds[0], &ready, 1), 1);
    ::close(pipe_fds[0]);
    ::close(pipe_fds[1]);
    std::this_thread::sleep_for(std::chrono::microseconds(200 * (round % 10)));
    ::kill(child, SIGTERM);
    ASSERT_EQ(wait_for(child), -SIGTERM);
    ASSERT_TRUE(names().empty()) << "round " << round << " left " << names().front();
  }
}

/// A run that lasts a few tenths of a second, long enough to be caught
/// while its output is a temporary.
std::vector<std::string> a_run_to(const fs::path& out) {
  return {"run", (kSource / "data/scenarios/minor_actuator.toml").string(), "-o", out.string(), "-q"};
}

TEST_F(OutputSafety, SigtermDuringARunLeavesNoTemporary) {
  const fs::path out = dir_ / "out.h5";
  const pid_t pid = spawn(a_run_to(out), "/dev/null");
  ASSERT_TRUE(wait_for_temporary(out, pid)) << "the run ended before its output existed";
  ::kill(pid, SIGTERM);
  EXPECT_EQ(wait_for(pid), -SIGTERM);
  EXPECT_TRUE(names().empty()) << names().front();
}

TEST_F(OutputSafety, ASigkilledRunsTemporaryIsRemovedByTheNextRun) {
  const fs::path out = dir_ / "out.h5";
  const pid_t pid = spawn(a_run_to(out), "/dev/null");
  ASSERT_TRUE(wait_for_temporary(out, pid)) << "the run ended before its output existed";
  ::kill(pid, SIGKILL);
  EXPECT_EQ(wait_for(pid), -SIGKILL);
  ASSERT_EQ(temporaries_of(out).size(), 1u);
  EXPECT_EQ(smasim(a_run_to(out)).status, 0);
  EXPECT_EQ(names(), std::vector<std::string>{"out.h5"});

  // Through the API: a child dies holding a temporary; the next writer of
  // the same path removes it, and reports it.
  const fs::path text = dir_ / "t.txt";
  const pid_t child = fork();
  if (child == 0) {
    io::OutputFile f = io::OutputFile::create(text);
    f.write("half");
    ::raise(SIGKILL);
  }
  EXPECT_EQ(wait_for(child), -SIGKILL);
  ASSERT_EQ(temporaries_of(text).size(), 1u);
  const std::vector<fs::path> removed = io::remove_stale_temporaries(text);
  ASSERT_EQ(removed.size(), 1u);
  EXPECT_TRUE(io::is_temporary_name_for(text, removed.front().filename().string()));
  EXPECT_TRUE(temporaries_of(text).empty());
}

// ========================================================== full disk ===

/// In the child: files may grow to `bytes` only, and writing past that is
/// an EFBIG error instead of SIGXFSZ, as on a full disk.
std::function<void()> file_size_limit(rlim_t bytes) {
  return [bytes] {
    ::signal(SIGXFSZ, SIG_IGN);
    const struct rlimit limit{bytes, bytes};
    ::setrlimit(RLIMIT_FSIZE, &limit);
  };
}

TEST_F(OutputSafety, AWriteFailureGivesExitOneNoCrashAndNoFile) {
  const std::string scenario = (kSource / "data/scenarios/minor_actuator.toml").string();
  const Outcome o = smasim({"run", scenario, "-o", (dir_ / "out.h5").string(), "-q"}, file_size_limit(16 * 1024));
  EXPECT_EQ(o.status, 1) << "before: a segfault at exit (-11); " << o.err;
  EXPECT_TRUE(contains(o.err, "File too large")) << o.err;
  EXPECT_TRUE(names().empty()) << names().front();

  // A text output through the API, in a child under the same limit.
  const pid_t child = fork();
  if (child == 0) {
    file_size_limit(1024)();
    try {
      io::write_text_file(dir_ / "big.txt", std::string(4096, 'x'));
    } catch (const io::OutputError& e) {
      _exit(std::string(e.what()).find("File too large") != std::string::npos ? 1 : 3);
    }
    _exit(0);
  }
  EXPECT_EQ(wait_for(child), 1);
  EXPECT_TRUE(names().empty());
}

TEST_F(OutputSafety, AFullDiskGivesExitOneNoCrashAndNoFile) {
  const fs::path mount_point = dir_ / "tiny";
  fs::create_directory(mount_point);
  if (::geteuid() != 0 || ::mount("tmpfs", mount_point.c_str(), "tmpfs", 0, "size=64k") != 0)
    GTEST_SKIP() << "cannot mount a small tmpfs here (needs root and mount permission)";
  const std::string scenario = (kSource / "data/scenarios/minor_actuator.toml").string();
  const Outcome run = smasim({"run", scenario, "-o", (mount_point / "out.h5").string(), "-q"});
  EXPECT_EQ(run.status, 1) << "before: a segfault at exit (-11); " << run.err;
  EXPECT_TRUE(contains(run.err, "No space left on device")) << run.err;
  EXPECT_TRUE(names(mount_point).empty()) << names(mount_point).front();
  const Outcome paper = smasim({"paper", "--no-plots", "-o", mount_point.string()});
  EXPECT_EQ(paper.status, 1) << paper.err;
  EXPECT_TRUE(contains(paper.err, "No space left on device")) << paper.err;
  EXPECT_TRUE(names(mount_point).empty()) << names(mount_point).front();
  ::umount(mount_point.c_str());
}

// ============================================================== plots ===

TEST_F(OutputSafety, PlotScriptsSaveAtomicallyAndCleanUp) {
  if (std::system("/usr/bin/python3 -c 'import matplotlib, h5py' >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "/usr/bin/python3 with matplotlib is not available";
  // A temporary left by a killed writer of x.png (made by the C++ side: the
  // naming and locking are shared).
  const pid_t child = fork();
  if (child == 0) {
    io::OutputFile f = io::OutputFile::create(dir_ / "x.png");
    ::raise(SIGKILL);
  }
  EXPECT_EQ(wait_for(child), -SIGKILL);
  ASSERT_EQ(temporaries_of(dir_ / "x.png").size(), 1u);
  ASSERT_EQ(::mkfifo((dir_ / "fifo.png").c_str(), 0644), 0);
  const std::string script =
      "import sys; sys.path.insert(0, '" + (kSource / "validation/plots").string() + "')\n"
      "import matplotlib; matplotlib.use('Agg')\n"
      "import matplotlib.pyplot as plt, safe_save\n"
      "d = sys.argv[1]\n"
      "fig = plt.figure(); fig.gca().plot([0, 1])\n"
      "safe_save.save(fig, d + '/x.png', dpi=20)\n"
      "try:\n"
      "    safe_save.save(fig, d + '/fifo.png', dpi=20); sys.exit('FIFO replaced')\n"
      "except OSError:\n"
      "    pass\n"
      "real = fig.savefig\n"
      "def interrupted(f, **kw):\n"
      "    real(f, **kw); raise KeyboardInterrupt\n"
      "fig.savefig = interrupted\n"
      "try:\n"
      "    safe_save.save(fig, d + '/y.png', dpi=20); sys.exit('not interrupted')\n"
      "except KeyboardInterrupt:\n"
      "    pass\n";
  const fs::path script_file = fs::temp_directory_path() / ("smasim_outsafe_" + std::to_string(::getpid()) + ".py");
  std::ofstream(script_file) << script;
  EXPECT_EQ(std::system(("/usr/bin/python3 " + script_file.string() + " " + dir_.string()).c_str()), 0);
  fs::remove(script_file);
  EXPECT_EQ(names(), (std::vector<std::string>{"fifo.png", "x.png"}));
  EXPECT_TRUE(fs::is_fifo(dir_ / "fifo.png"));
  EXPECT_EQ(read(dir_ / "x.png").substr(1, 3), "PNG");
}

}  // namespace
