#pragma once
/// Every file smasim writes goes through this module, so that an output
/// never destroys anything (issue 10 §1):
///
/// - check_outputs(), called by app/ before anything is created, refuses an
///   output that is, or resolves to (symbolic link, hard link, `..`), an
///   input of the command, an existing output path that is not a regular
///   file (directory, FIFO, device, socket, symbolic link: never followed,
///   never replaced), and two outputs that are the same file.
/// - OutputFile writes under a unique temporary name in the target directory
///   (mkstemp, O_EXCL: unique across processes, PID namespaces and hosts on
///   shared storage) and renames it into place only when complete, after
///   fsync; the directory is synced after the rename.
/// - The temporary's name is `<up to 32 bytes of the final name>.<16 hex
///   digits: FNV-1a 64 of the final name>.<6 random characters>.partial`,
///   at most 64 bytes, so it fits NAME_MAX for any legal final name.
/// - While it is written the temporary holds an open-file-description lock
///   (fcntl F_OFD_SETLK, F_WRLCK). Creating an OutputFile first removes every
///   temporary of the same final name whose lock it can take: those were
///   left by a process that died by SIGKILL (a live writer holds its lock,
///   so two writers to one path never disturb each other). HDF5 1.10 locks
///   the files it opens with flock(2), which on Linux does not interact with
///   fcntl locks on a local file system; on NFS flock is emulated with fcntl
///   locks and would conflict, so the HDF5 writer turns HDF5's own locking
///   off for its temporary (which nobody else opens).
/// - SIGINT, SIGTERM and SIGHUP remove every live temporary, then the signal
///   is raised again with its default action, so the exit status is the
///   usual one. This needs the one piece of process-wide state in smasim: a
///   fixed table of (directory fd, name) entries that the async-signal-safe
///   handler walks with unlinkat(2). The handlers are installed on first use
///   and only for signals whose disposition is the default (a SIGHUP ignored
///   under nohup stays ignored). Temporaries may be created on any thread:
///   the handler, whichever thread it runs on, waits for creations in
///   progress to be registered, and no creation starts once it runs
///   (output_file.cpp, g_creations_in_progress).
/// - A failed write (ENOSPC, EFBIG, EIO, …) throws OutputError naming the
///   file and errno's message; the temporary is removed by the destructor and
///   nothing appears at the final path.
///
/// validation/plots/safe_save.py writes the PNGs with the same naming,
/// locking and rename protocol, so that this module also cleans up after a
/// killed plot script.

#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace smasim::io {

/// A failure while writing or committing an output (a full disk, an I/O
/// error, a rename that fails): a run-time failure, exit status 1.
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Refuses, with one io::InputError listing every problem (exit 2), outputs
/// that must not be written:
/// - an output that is an input: the same path after resolving `.`, `..` and
///   symbolic links, or the same file (st_dev, st_ino: a hard link); the
///   message names both paths;
/// - an existing output that is not a regular file, or is a symbolic link
///   (lstat: never followed);
/// - an output whose directory exists but is not a directory or is not
///   writable, or (unless `directories_may_be_created`) does not exist (then
///   its nearest existing ancestor must be a writable directory);
/// - two outputs that are the same file, or an output path naming no file.
/// Inputs that do not exist are compared by path only.
void check_outputs(const std::vector<std::filesystem::path>& outputs,
                   const std::vector<std::filesystem::path>& inputs,
                   bool directories_may_be_created = false);

/// The temporary-name prefix for `final_path`'s file name: `<up to 32 bytes
/// of the name, cut at a UTF-8 character boundary>.<16 hex digits>.`.
std::string temporary_name_prefix(const std::filesystem::path& final_path);
/// True if `name` (a file name, no directory) is a temporary of
/// `final_path` (as written by OutputFile or safe_save.py).
bool is_temporary_name_for(const std::filesystem::path& final_path, std::string_view name);

/// Removes the temporaries of `final_path` left by dead writers (those whose
/// lock can be taken); returns their paths. Never throws; a temporary that
/// cannot be removed is left and not returned.
std::vector<std::filesystem::path> remove_stale_temporaries(const std::filesystem::path& final_path);

/// One output being written. Move-only. Usage:
///
///     OutputFile out = OutputFile::create("dir/table1.txt");
///     out.write(text);           // or: let a library write temporary_path()
///     out.commit();              // only now does dir/table1.txt exist
///
/// Destroyed without commit(): the temporary is removed.
class OutputFile {
 public:
  /// Removes stale temporaries of `final_path` (remove_stale_temporaries),
  /// then creates a fresh, empty, locked temporary beside it and registers
  /// it for removal on SIGINT/SIGTERM/SIGHUP.
  /// Throws OutputError (a run-time failure, exit 1) if `final_path` names
  /// no file or exists and is not a regular file (lstat), or the temporary
  /// cannot be created (its directory cannot be opened; ENOENT, EACCES,
  /// EROFS, ENOSPC, EIO, …). Never io::InputError: bad output paths are
  /// refused by check_outputs before a command creates anything; a create
  /// that fails afterwards may come after other outputs of the command exist
  /// (`smasim paper`: table1.txt after paper.h5), so it is not bad input.
  static OutputFile create(const std::filesystem::path& final_path);

  /// Holds no file (a placeholder to move a created one into).
  OutputFile() = default;
  OutputFile(OutputFile&& other) noexcept;
  OutputFile& operator=(OutputFile&& other) noexcept;
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;
  /// Removes the temporary unless it was committed or kept.
  ~OutputFile();

  /// Appends `bytes` to the temporary (looping over short writes). Throws
  /// OutputError naming the final path and errno's message (ENOSPC: "No
  /// space left on device").
  void write(std::string_view bytes);

  /// fsyncs the temporary, renames it to final_path() (refusing, with
  /// OutputError, a final path that has meanwhile become something other
  /// than a regular file: a run-time failure, exit 1) and syncs the directory. The temporary is removed
  /// on failure. Afterwards the object is spent.
  void commit();
  /// As commit(), to `other` instead, which must be in the same directory
  /// (the HDF5 writer keeps an abandoned file as `<final>.failed.h5`). On
  /// failure the temporary is left where it is (it holds data worth keeping:
  /// neither the destructor nor a signal removes it, only the stale clean-up
  /// of a later run to the same path) and an error names both paths.
  void commit_as(const std::filesystem::path& other);
  /// Removes the temporary now (idempotent, never throws).
  void discard() noexcept;

  const std::filesystem::path& final_path() const { return final_path_; }
  /// Where the data is while it is written (in final_path()'s directory).
  const std::filesystem::path& temporary_path() const { return temporary_path_; }
  /// The temporary's descriptor (open for writing, holds the lock).
  int descriptor() const { return fd_; }

 private:
  void rename_to(const std::filesystem::path& target, bool remove_on_failure);
  void release() noexcept;

  std::filesystem::path final_path_;
  std::filesystem::path temporary_path_;
  std::string temporary_name_;
  int directory_fd_ = -1;
  int fd_ = -1;
  int registry_slot_ = -1;
};

/// Writes `text` to `path` atomically: OutputFile::create, write, commit.
void write_text_file(const std::filesystem::path& path, std::string_view text);

}  // namespace smasim::io
