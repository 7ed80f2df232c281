/// Tests of io/toml_support: what read_input_file refuses (missing files,
/// directories, devices, FIFOs, files above the size limit) and that it
/// reads regular files whole, including /proc files that report size 0; the
/// size and line-length limits of parse_toml (its UTF-8 check is tested in
/// test_utf8.cpp).

#include "io/toml_support.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "io/input_error.h"

namespace smasim::io {
namespace {

namespace fs = std::filesystem;

/// A fresh directory, removed with everything in it.
class TempDir {
 public:
  TempDir() : path_(fs::temp_directory_path() / ("smasim_toml_support_" + std::to_string(::getpid()))) {
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

/// The message of the InputError that reading `path` throws ("" if none).
std::string refusal(const fs::path& path, std::size_t max_bytes = kMaxTomlFileBytes) {
  try {
    read_input_file(path, max_bytes);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(ReadInputFile, ReadsARegularFileWholeWithEveryByte) {
  TempDir dir;
  const char raw[] = "a = 1\n\0\xff\r\nlast line without newline";
  const std::string text(raw, sizeof raw - 1);  // the NUL inside too
  std::ofstream(dir.path() / "f.toml", std::ios::binary) << text;
  EXPECT_EQ(read_input_file(dir.path() / "f.toml"), text);
  std::ofstream(dir.path() / "empty.toml");
  EXPECT_EQ(read_input_file(dir.path() / "empty.toml"), "");
}

TEST(ReadInputFile, RefusesMissingFilesAndDirectories) {
  TempDir dir;
  EXPECT_EQ(refusal(dir.path() / "none.toml"), (dir.path() / "none.toml").string() + ": cannot be read: no such file");
  EXPECT_EQ(refusal(dir.path() / "none" / "x.toml"),
            (dir.path() / "none" / "x.toml").string() + ": cannot be read: no such file");
  EXPECT_EQ(refusal(dir.path()), dir.path().string() + ": cannot be read: is a directory");
}

TEST(ReadInputFile, RefusesDevicesWhichNeverEnd) {
  EXPECT_EQ(refusal("/dev/zero"), "/dev/zero: cannot be read: not a regular file (character device)");
  EXPECT_EQ(refusal("/dev/urandom"), "/dev/urandom: cannot be read: not a regular file (character device)");
  EXPECT_EQ(refusal("/dev/null"), "/dev/null: cannot be read: not a regular file (character device)");
}

TEST(ReadInputFile, RefusesAFifoWithoutWaitingForAWriter) {
  // Opening a FIFO for reading blocks until someone writes: this test would
  // hang (and time out) if read_input_file opened it.
  TempDir dir;
  const fs::path fifo = dir.path() / "in.fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_EQ(refusal(fifo), fifo.string() + ": cannot be read: not a regular file (FIFO)");
}

TEST(ReadInputFile, FollowsSymbolicLinksToWhatTheyName) {
  TempDir dir;
  std::ofstream(dir.path() / "real.toml") << "x = 1\n";
  fs::create_symlink(dir.path() / "real.toml", dir.path() / "link.toml");
  fs::create_symlink("/dev/zero", dir.path() / "zero.toml");
  EXPECT_EQ(read_input_file(dir.path() / "link.toml"), "x = 1\n");
  EXPECT_EQ(refusal(dir.path() / "zero.toml"),
            (dir.path() / "zero.toml").string() + ": cannot be read: not a regular file (character device)");
}

TEST(ReadInputFile, RefusesFilesAboveTheLimitWithoutReadingThem) {
  TempDir dir;
  const fs::path big = dir.path() / "big.toml";
  std::ofstream(big).put('#');
  // Sparse: 4 MiB + 1 byte cost no disk, and are refused from their size.
  fs::resize_file(big, kMaxTomlFileBytes + 1);
  EXPECT_EQ(refusal(big), big.string() + ": cannot be read: at most 4194304 bytes (4 MiB) allowed, got 4194305 bytes");
  // A caller's own limit, and the limit itself is allowed.
  const fs::path eleven = dir.path() / "eleven.toml";
  std::ofstream(eleven) << "0123456789\n";
  EXPECT_EQ(refusal(eleven, 10), eleven.string() + ": cannot be read: at most 10 bytes allowed, got 11 bytes");
  EXPECT_EQ(read_input_file(eleven, 11), "0123456789\n");
}

TEST(ReadInputFile, ReadsProcFilesThatReportSizeZeroAndStillHoldsTheLimit) {
  // /proc files are regular files of size 0 whose text appears when read:
  // the limit must hold on what is read, not only on the reported size.
  struct stat st {};
  ASSERT_EQ(::stat("/proc/self/status", &st), 0);
  ASSERT_EQ(st.st_size, 0);
  EXPECT_NE(read_input_file("/proc/self/status").find("Name:"), std::string::npos);
  EXPECT_EQ(refusal("/proc/self/status", 8), "/proc/self/status: cannot be read: at most 8 bytes allowed, got more");
}

/// The message of the InputError that parsing `text` throws ("" if none).
std::string parse_refusal(const std::string& text) {
  try {
    parse_toml(text, "in.toml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(ParseToml, RefusesLinesLongerThanTheLimitAndAcceptsTheLimit) {
  // A comment line of exactly kMaxTomlLineBytes bytes (without its '\n'),
  // then one byte more, on line 2.
  const std::string at_limit = "# " + std::string(kMaxTomlLineBytes - 2, 'x');
  EXPECT_EQ(parse_refusal("a = 1\n" + at_limit + "\nb = 2\n"), "");
  EXPECT_EQ(parse_refusal("a = 1\n" + at_limit + "x\nb = 2\n"),
            "in.toml: line 2: at most 16384 bytes (16 KiB) a line allowed (toml11 is slow on long lines; "
            "write long arrays over several lines), got 16385 bytes");
  // The last line counts too, with or without a final newline.
  EXPECT_NE(parse_refusal("a = 1\n" + at_limit + "x"), "");
  // The same numbers over several lines are fine.
  std::string array = "v = [\n";
  for (int i = 0; i < 5000; ++i) array += "  " + std::to_string(i) + ".5,\n";
  EXPECT_EQ(parse_refusal(array + "]\n"), "");
}

TEST(ParseToml, RefusesTextAboveTheSizeLimit) {
  // As read_input_file does for files; parse_toml also gets text from elsewhere.
  std::string text;
  while (text.size() <= kMaxTomlFileBytes) text += "# a comment line of some length, again and again\n";
  EXPECT_EQ(parse_refusal(text), "in.toml: at most 4194304 bytes (4 MiB) of TOML allowed, got " +
                                     std::to_string(text.size()) + " bytes");
}

}  // namespace
}  // namespace smasim::io
