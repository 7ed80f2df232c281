#include "io/output_file.h"

#include "io/input_error.h"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <pthread.h>
#include <time.h>
#include <unistd.h>

#include <array>
#include <optional>
#include <atomic>
#include <cerrno>
#include <climits>
#include <cstdint>
#include <cstring>
#include <mutex>
#include <system_error>
#include <utility>

namespace smasim::io {
namespace {

namespace fs = std::filesystem;

constexpr std::size_t kNameBytesKept = 32;    ///< of the final name, in the temporary's name
constexpr std::string_view kSuffix = ".partial";
constexpr std::size_t kRandomChars = 6;

// ------------------------------------------------------ signal registry ---
//
// The one process-wide state of smasim (STYLE: signal handling is the
// unavoidable exception). A fixed table, so that the handler neither
// allocates nor locks: each slot holds a directory descriptor (>= 0 while
// the slot is live) and a temporary's name in that directory.

constexpr int kSlots = 64;

struct Slot {
  std::atomic<bool> claimed{false};
  std::atomic<int> directory_fd{-1};
  char name[NAME_MAX + 1] = {};
};

Slot g_slots[kSlots];
std::once_flag g_handlers_installed;

// Temporaries may be created on any thread (the fit runs a thread pool),
// and a process-directed signal runs the handler on any thread that does not
// block it. Blocking the signals in the creating thread alone (SignalsBlocked)
// does not stop the handler from running on another thread while this one is
// between creating its file and registering it, and leaving that file behind.
// So creation and handler exclude each other through two lock-free atomics
// (sequentially consistent, Dekker-style): a creator counts itself in
// g_creations_in_progress, then looks at g_dying; the handler sets g_dying,
// then waits until no creation is in progress before it walks the table.
// Either the creator sees g_dying (and creates nothing: the process is about
// to end) or the handler sees the creator and waits for its registration.
// The creator's own thread never runs the handler meanwhile (its signals are
// blocked), so the wait cannot deadlock. This needs nothing from the threads
// that create no temporaries (no mask at pool creation), and keeps the
// handler async-signal-safe (atomics, nanosleep, unlinkat, raise).
std::atomic<int> g_creations_in_progress{0};
std::atomic<bool> g_dying{false};

static_assert(std::atomic<int>::is_always_lock_free, "the signal handler needs lock-free atomics");
static_assert(std::atomic<bool>::is_always_lock_free, "the signal handler needs lock-free atomics");

extern "C" void remove_temporaries_and_reraise(int signal_number) {
  const int saved_errno = errno;
  g_dying.store(true);
  while (g_creations_in_progress.load() > 0) {
    struct timespec pause_100us {0, 100'000};
    (void)::nanosleep(&pause_100us, nullptr);
  }
  for (Slot& slot : g_slots) {
    const int dir = slot.directory_fd.load(std::memory_order_acquire);
    if (dir >= 0) (void)::unlinkat(dir, slot.name, 0);  // async-signal-safe
  }
  errno = saved_errno;
  // SA_RESETHAND restored the default action: the signal, raised again,
  // ends the process with the status the caller expects (128 + n).
  (void)::raise(signal_number);
}

void install_handlers() {
  for (const int signal_number : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction current {};
    if (::sigaction(signal_number, nullptr, &current) != 0) continue;
    // Leave alone a signal someone else handles or ignores (nohup).
    if ((current.sa_flags & SA_SIGINFO) || current.sa_handler != SIG_DFL) continue;
    struct sigaction action {};
    action.sa_handler = remove_temporaries_and_reraise;
    sigfillset(&action.sa_mask);
    action.sa_flags = SA_RESETHAND;
    (void)::sigaction(signal_number, &action, nullptr);
  }
}

/// Blocks SIGINT, SIGTERM and SIGHUP for its lifetime (in this thread).
class SignalsBlocked {
 public:
  SignalsBlocked() noexcept {
    sigset_t set;
    sigemptyset(&set);
    for (const int s : {SIGINT, SIGTERM, SIGHUP}) sigaddset(&set, s);
    blocked_ = ::pthread_sigmask(SIG_BLOCK, &set, &saved_) == 0;
  }
  ~SignalsBlocked() {
    if (blocked_) (void)::pthread_sigmask(SIG_SETMASK, &saved_, nullptr);
  }
  SignalsBlocked(const SignalsBlocked&) = delete;
  SignalsBlocked& operator=(const SignalsBlocked&) = delete;

 private:
  sigset_t saved_{};
  bool blocked_ = false;
};

/// Counts a creation of a temporary as in progress for its lifetime (see
/// g_creations_in_progress); construct it with the signals blocked. If a
/// signal is being handled, creates nothing and waits for the handler to end
/// the process.
class CreationInProgress {
 public:
  CreationInProgress() noexcept {
    g_creations_in_progress.fetch_add(1);
    if (g_dying.load()) {
      g_creations_in_progress.fetch_sub(1);
      // The handler re-raises its signal with the default action, which ends
      // the process; this thread keeps its signals blocked until then.
      for (;;) ::pause();
    }
  }
  ~CreationInProgress() { g_creations_in_progress.fetch_sub(1); }
  CreationInProgress(const CreationInProgress&) = delete;
  CreationInProgress& operator=(const CreationInProgress&) = delete;
};

/// Registers (directory_fd, name) for removal by a signal; -1 if the table
/// is full (the file is then only cleaned by the next run).
int register_temporary(int directory_fd, const std::string& name) {
  std::call_once(g_handlers_installed, install_handlers);
  if (name.size() > NAME_MAX) return -1;
  for (int i = 0; i < kSlots; ++i) {
    bool expected = false;
    if (!g_slots[i].claimed.compare_exchange_strong(expected, true)) continue;
    std::memcpy(g_slots[i].name, name.c_str(), name.size() + 1);
    g_slots[i].directory_fd.store(directory_fd, std::memory_order_release);
    return i;
  }
  return -1;
}

void unregister_temporary(int slot) noexcept {
  if (slot < 0) return;
  g_slots[slot].directory_fd.store(-1, std::memory_order_release);
  g_slots[slot].claimed.store(false, std::memory_order_release);
}

// ---------------------------------------------------------------- names ---

/// FNV-1a, 64 bits: tiny, fully specified, and the same in safe_save.py.
std::uint64_t fnv1a64(std::string_view bytes) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (const unsigned char c : bytes) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  return h;
}

std::string errno_text(int error) { return std::strerror(error); }

fs::path directory_of(const fs::path& p) {
  return p.parent_path().empty() ? fs::path(".") : p.parent_path();
}

bool names_no_file(const fs::path& p) {
  const fs::path name = p.filename();
  return name.empty() || name == "." || name == "..";
}

/// Takes an exclusive OFD lock on the whole file; errno on failure.
int lock_whole_file(int fd) {
  struct flock lock {};
  lock.l_type = F_WRLCK;
  lock.l_whence = SEEK_SET;
  lock.l_start = 0;
  lock.l_len = 0;  // to the end, however long the file grows
  return ::fcntl(fd, F_OFD_SETLK, &lock) == 0 ? 0 : errno;
}

/// A name of 6 random characters from [A-Za-z0-9] (getrandom: no seed, no
/// state, different in every process).
std::string random_chars() {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789";
  unsigned char bytes[kRandomChars];
  std::size_t got = 0;
  while (got < sizeof bytes) {
    const ssize_t n = ::getrandom(bytes + got, sizeof bytes - got, 0);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw OutputError(std::string("cannot draw a random temporary name: ") + errno_text(errno));
    }
    got += static_cast<std::size_t>(n);
  }
  std::string out;
  for (const unsigned char b : bytes) out += kAlphabet[b % (sizeof kAlphabet - 1)];
  return out;
}

/// What kind of thing st is, for messages.
std::string kind_of(const struct stat& st) {
  if (S_ISDIR(st.st_mode)) return "a directory";
  if (S_ISFIFO(st.st_mode)) return "a FIFO (named pipe)";
  if (S_ISCHR(st.st_mode)) return "a character device";
  if (S_ISBLK(st.st_mode)) return "a block device";
  if (S_ISSOCK(st.st_mode)) return "a socket";
  if (S_ISLNK(st.st_mode)) return "a symbolic link";
  return "not a regular file";
}

std::string not_regular_message(const fs::path& path, const struct stat& st) {
  if (S_ISLNK(st.st_mode)) {
    std::error_code ec;
    const fs::path target = fs::read_symlink(path, ec);
    return "exists and is a symbolic link" + (ec ? std::string{} : " to " + target.string()) +
           "; smasim neither writes through nor replaces a link: remove it or choose another "
           "output path";
  }
  return "exists and is " + kind_of(st) +
         "; smasim replaces only regular files: remove it or choose another output path";
}

/// The absolute, `..`- and link-free form of p (its existing part
/// resolved); p itself when even that fails.
fs::path resolved(const fs::path& p) {
  std::error_code ec;
  fs::path r = fs::weakly_canonical(fs::absolute(p, ec), ec);
  return ec ? p.lexically_normal() : r;
}

void remove_stale_in(int directory_fd, const fs::path& final_path, std::vector<fs::path>* removed) {
  const int scan_fd = ::openat(directory_fd, ".", O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (scan_fd < 0) return;
  DIR* dir = ::fdopendir(scan_fd);
  if (dir == nullptr) {
    ::close(scan_fd);
    return;
  }
  std::vector<std::string> candidates;
  while (const dirent* entry = ::readdir(dir))
    if (is_temporary_name_for(final_path, entry->d_name)) candidates.emplace_back(entry->d_name);
  ::closedir(dir);
  for (const std::string& name : candidates) {
    // O_NONBLOCK: a FIFO someone named like a temporary must not block us;
    // O_NOFOLLOW: nor may a link lead elsewhere.
    const int fd = ::openat(directory_fd, name.c_str(), O_RDWR | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) continue;
    struct stat st {};
    // A live writer holds the lock: its temporary is not stale.
    if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && lock_whole_file(fd) == 0 &&
        ::unlinkat(directory_fd, name.c_str(), 0) == 0 && removed)
      removed->push_back(directory_of(final_path) / name);
    ::close(fd);  // releases the lock
  }
}

int open_directory(const fs::path& final_path) {
  const fs::path dir = directory_of(final_path);
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) {
    const int error = errno;
    throw OutputError(final_path.string() + ": cannot open its directory '" + dir.string() +
                      "': " + errno_text(error));
  }
  return fd;
}

}  // namespace

// ---------------------------------------------------------- public names ---

std::string temporary_name_prefix(const fs::path& final_path) {
  const std::string name = final_path.filename().string();
  std::size_t keep = std::min(name.size(), kNameBytesKept);
  // Never split a UTF-8 character: back off over continuation bytes.
  while (keep > 0 && keep < name.size() && (static_cast<unsigned char>(name[keep]) & 0xC0) == 0x80) --keep;
  char hash[17];
  std::snprintf(hash, sizeof hash, "%016llx", static_cast<unsigned long long>(fnv1a64(name)));
  return name.substr(0, keep) + "." + hash + ".";
}

bool is_temporary_name_for(const fs::path& final_path, std::string_view name) {
  const std::string prefix = temporary_name_prefix(final_path);
  return name.size() == prefix.size() + kRandomChars + kSuffix.size() && name.starts_with(prefix) &&
         name.ends_with(kSuffix);
}

std::vector<fs::path> remove_stale_temporaries(const fs::path& final_path) {
  std::vector<fs::path> removed;
  if (names_no_file(final_path)) return removed;
  const int dir = ::open(directory_of(final_path).c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir < 0) return removed;
  try {
    remove_stale_in(dir, final_path, &removed);
  } catch (...) {
    // Only allocation can throw here; what was removed is reported.
  }
  ::close(dir);
  return removed;
}

// ---------------------------------------------------------------- checks ---

namespace {

/// Whether a file can be created in `dir` for the output `out`: access(2)
/// does not tell (root passes it on /proc, and an NFS or FUSE server may
/// refuse what the mode bits allow), so a probe under the output's own
/// temporary name is created (O_EXCL) and removed at once, with the
/// signals blocked (a SIGKILL in between leaves a temporary the next run
/// cleans, as for any other). The reason when it cannot be; a full disk or
/// an I/O error is not the path's fault: OutputError (exit 1).
std::optional<std::string> cannot_create_in(const fs::path& dir, const fs::path& out) {
  const SignalsBlocked blocked;
  const int dir_fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir_fd < 0) return "cannot open its directory '" + dir.string() + "': " + errno_text(errno);
  const std::string name = temporary_name_prefix(out) + random_chars() + std::string(kSuffix);
  const int fd = ::openat(dir_fd, name.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0600);
  const int error = errno;
  if (fd >= 0) {
    ::close(fd);
    (void)::unlinkat(dir_fd, name.c_str(), 0);
  }
  ::close(dir_fd);
  if (fd >= 0 || error == EEXIST) return std::nullopt;
  if (error == ENOSPC || error == EDQUOT || error == EIO)
    throw OutputError(out.string() + ": cannot create a file in '" + dir.string() + "': " + errno_text(error));
  return "cannot create a file in directory '" + dir.string() + "': " + errno_text(error);
}

}  // namespace

void check_outputs(const std::vector<fs::path>& outputs, const std::vector<fs::path>& inputs,
                   bool directories_may_be_created) {
  struct Input {
    fs::path path, resolved;
    bool exists = false;
    struct stat st {};
  };
  std::vector<Input> in;
  for (const fs::path& p : inputs) {
    if (p.empty()) continue;
    Input i{p, resolved(p)};
    i.exists = ::stat(p.c_str(), &i.st) == 0;  // inputs are read through links
    in.push_back(std::move(i));
  }

  std::vector<std::string> problems;
  std::vector<Input> seen_outputs;
  for (const fs::path& out : outputs) {
    const std::string source = out.string();
    if (out.empty() || names_no_file(out)) {
      problems.push_back(input_problem(source.empty() ? "(empty path)" : source, "",
                                       "an output path must name a file"));
      continue;
    }
    Input o{out, resolved(out)};
    struct stat link_st {};
    const bool present = ::lstat(out.c_str(), &link_st) == 0;
    o.exists = present && ::stat(out.c_str(), &o.st) == 0;

    bool is_input = false;
    for (const Input& i : in) {
      const bool same_file = o.exists && i.exists && o.st.st_dev == i.st.st_dev && o.st.st_ino == i.st.st_ino;
      if (same_file || o.resolved == i.resolved) {
        problems.push_back(input_problem(
            source, "",
            "this output is the input " + i.path.string() +
                (o.resolved == i.resolved ? std::string{} : " (the same file: a hard link)") +
                "; writing it would destroy that input: choose another output path"));
        is_input = true;
        break;
      }
    }
    if (!is_input && present && !S_ISREG(link_st.st_mode))
      problems.push_back(input_problem(source, "", not_regular_message(out, link_st)));

    for (const Input& other : seen_outputs) {
      const bool same_file = o.exists && other.exists && o.st.st_dev == other.st.st_dev &&
                             o.st.st_ino == other.st.st_ino;
      if (same_file || o.resolved == other.resolved)
        problems.push_back(input_problem(source, "", "is also the output " + other.path.string() +
                                                         "; two outputs cannot share a file"));
    }

    // The directory: the nearest existing ancestor must be a directory.
    fs::path dir = directory_of(out);
    bool missing = false;
    struct stat dir_st {};
    bool found = true;
    while (::stat(dir.c_str(), &dir_st) != 0) {
      missing = true;
      const fs::path up = directory_of(dir);
      if (up == dir) {
        found = false;
        break;
      }
      dir = up;
    }
    if (missing && !directories_may_be_created)
      problems.push_back(input_problem(source, "", "directory '" + directory_of(out).string() +
                                                       "' does not exist"));
    else if (!found)
      problems.push_back(input_problem(source, "", "no part of its directory exists"));
    else if (!S_ISDIR(dir_st.st_mode))
      problems.push_back(input_problem(source, "", "'" + dir.string() + "' is not a directory"));
    else if (::access(dir.c_str(), W_OK | X_OK) != 0)
      problems.push_back(input_problem(source, "", "directory '" + dir.string() +
                                                       "' is not writable: " + errno_text(errno)));
    else if (const auto why = missing ? std::nullopt : cannot_create_in(dir, out))
      problems.push_back(input_problem(source, "", *why));

    seen_outputs.push_back(std::move(o));
  }
  if (!problems.empty()) {
    std::string message;
    for (const std::string& line : problems) message += (message.empty() ? "" : "\n") + line;
    throw InputError(message);
  }
}

// ------------------------------------------------------------ OutputFile ---

// Every failure here is an OutputError (exit 1): check_outputs has judged
// every output path before the command created anything (that is where bad
// output paths are bad input, exit 2), so what goes wrong now happens at run
// time, possibly after other outputs of the command exist (paper.h5 before
// table1.txt): a directory made unwritable, removed or replaced meanwhile.
OutputFile OutputFile::create(const fs::path& final_path) {
  if (names_no_file(final_path))
    throw OutputError(final_path.string() + ": an output path must name a file");
  OutputFile out;
  out.final_path_ = final_path;
  out.directory_fd_ = open_directory(final_path);
  const std::string final_name = final_path.filename().string();

  struct stat st {};
  if (::fstatat(out.directory_fd_, final_name.c_str(), &st, AT_SYMLINK_NOFOLLOW) == 0 && !S_ISREG(st.st_mode))
    throw OutputError(final_path.string() + ": " + not_regular_message(final_path, st));

  remove_stale_in(out.directory_fd_, final_path, nullptr);

  const std::string prefix = temporary_name_prefix(final_path);
  std::call_once(g_handlers_installed, install_handlers);
  for (int attempt = 0; attempt < 100; ++attempt) {
    const std::string name = prefix + random_chars() + std::string(kSuffix);
    // No signal handled between creating the file and registering it for
    // removal: not on this thread (blocked), nor on any other (the handler
    // waits for creations in progress).
    const SignalsBlocked blocked;
    const CreationInProgress in_progress;
    // 0666 & ~umask, as any other program's output (HDF5 creates so too).
    const int fd = ::openat(out.directory_fd_, name.c_str(),
                            O_RDWR | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
    if (fd < 0) {
      if (errno == EEXIST) continue;
      const int error = errno;
      throw OutputError(final_path.string() + ": cannot create a temporary file in '" +
                        directory_of(final_path).string() + "': " + errno_text(error));
    }
    const int lock_error = lock_whole_file(fd);
    struct stat by_fd {}, by_name {};
    // Between open and lock a cleaner may have taken the fresh file for a
    // stale one: then it is (or will be) gone, and we start again.
    const bool still_ours = ::fstat(fd, &by_fd) == 0 &&
                            ::fstatat(out.directory_fd_, name.c_str(), &by_name, AT_SYMLINK_NOFOLLOW) == 0 &&
                            by_fd.st_dev == by_name.st_dev && by_fd.st_ino == by_name.st_ino;
    if (lock_error == EAGAIN || lock_error == EACCES || !still_ours) {
      ::close(fd);
      continue;
    }
    // Other lock errors (a file system without locks): write unlocked; only
    // the clean-up after a SIGKILL is lost.
    out.fd_ = fd;
    out.temporary_name_ = name;
    out.temporary_path_ = directory_of(final_path) / name;
    out.registry_slot_ = register_temporary(out.directory_fd_, name);
    return out;
  }
  throw OutputError(final_path.string() + ": cannot create a temporary file in '" +
                    directory_of(final_path).string() + "' (100 names taken)");
}

OutputFile::OutputFile(OutputFile&& other) noexcept
    : final_path_(std::move(other.final_path_)),
      temporary_path_(std::move(other.temporary_path_)),
      temporary_name_(std::move(other.temporary_name_)),
      directory_fd_(std::exchange(other.directory_fd_, -1)),
      fd_(std::exchange(other.fd_, -1)),
      registry_slot_(std::exchange(other.registry_slot_, -1)) {
  other.temporary_name_.clear();  // the moved-from object owns no file
}

OutputFile& OutputFile::operator=(OutputFile&& other) noexcept {
  if (this != &other) {
    discard();
    release();
    final_path_ = std::move(other.final_path_);
    temporary_path_ = std::move(other.temporary_path_);
    temporary_name_ = std::move(other.temporary_name_);
    directory_fd_ = std::exchange(other.directory_fd_, -1);
    fd_ = std::exchange(other.fd_, -1);
    registry_slot_ = std::exchange(other.registry_slot_, -1);
    other.temporary_name_.clear();
  }
  return *this;
}

OutputFile::~OutputFile() {
  discard();
  release();
}

void OutputFile::release() noexcept {
  unregister_temporary(std::exchange(registry_slot_, -1));
  if (fd_ >= 0) ::close(std::exchange(fd_, -1));
  if (directory_fd_ >= 0) ::close(std::exchange(directory_fd_, -1));
}

void OutputFile::discard() noexcept {
  if (temporary_name_.empty() || directory_fd_ < 0) return;
  (void)::unlinkat(directory_fd_, temporary_name_.c_str(), 0);  // nothing more to do if it fails
  temporary_name_.clear();
  release();
}

void OutputFile::write(std::string_view bytes) {
  if (fd_ < 0) throw OutputError(final_path_.string() + ": write after commit or discard");
  while (!bytes.empty()) {
    const ssize_t n = ::write(fd_, bytes.data(), bytes.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      const int error = errno;
      throw OutputError("cannot write '" + final_path_.string() + "' (temporary '" +
                        temporary_path_.string() + "'): " + errno_text(error));
    }
    bytes.remove_prefix(static_cast<std::size_t>(n));
  }
}

void OutputFile::rename_to(const fs::path& target, bool remove_on_failure) {
  if (fd_ < 0 || temporary_name_.empty())
    throw OutputError(final_path_.string() + ": commit after commit or discard");
  const std::string target_name = target.filename().string();
  try {
    // The data must be on disk before the name: else a power cut could leave
    // a complete-looking name on an empty file.
    if (::fsync(fd_) != 0) {
      const int error = errno;
      throw OutputError("cannot sync '" + temporary_path_.string() + "' to disk: " + errno_text(error));
    }
    struct stat st {};
    // Checked before the command started (check_outputs); a path that has
    // become non-regular since is a failure at run time (exit 1), not input.
    if (::fstatat(directory_fd_, target_name.c_str(), &st, AT_SYMLINK_NOFOLLOW) == 0 && !S_ISREG(st.st_mode))
      throw OutputError(target.string() + ": " + not_regular_message(target, st));
    if (::renameat(directory_fd_, temporary_name_.c_str(), directory_fd_, target_name.c_str()) != 0) {
      const int error = errno;
      throw OutputError("cannot rename '" + temporary_path_.string() + "' to '" + target.string() +
                        "': " + errno_text(error));
    }
  } catch (...) {
    if (remove_on_failure) {
      discard();
    } else {
      // The data is worth keeping: the temporary stays (no destructor or
      // signal handler removes it) until a later run to the same path
      // finds it unlocked and cleans it up.
      temporary_name_.clear();
      release();
    }
    throw;
  }
  temporary_name_.clear();
  // Make the rename itself durable; a directory that cannot be synced
  // (EINVAL on some file systems) does not make the output less complete.
  (void)::fsync(directory_fd_);
  release();
}

void OutputFile::commit() { rename_to(final_path_, true); }

void OutputFile::commit_as(const fs::path& other) {
  if (directory_of(other).lexically_normal() != directory_of(final_path_).lexically_normal())
    throw OutputError("cannot keep '" + final_path_.string() + "' as '" + other.string() +
                      "': not in the same directory");
  rename_to(other, false);
}

void write_text_file(const fs::path& path, std::string_view text) {
  OutputFile out = OutputFile::create(path);
  out.write(text);
  out.commit();
}

}  // namespace smasim::io
