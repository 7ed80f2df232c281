#pragma once
/// One HDF5 file per study (ARCHITECTURE.md, "Output (HDF5)"), written and
/// read through the HDF5 C API. The layout, readable without smasim by
/// h5dump, h5py, HDFView and MATLAB's h5read:
///
///     /                          attributes: smasim_version, git_revision,
///                                scenario (full text), created (ISO-8601
///                                UTC), each FileHeader::attributes entry
///                                (string), each numeric_attributes entry
///                                (scalar float64, full precision: rtol,
///                                atol, step), status ("incomplete" |
///                                "complete" | "failed"), failure_message
///                                (when failed)
///     /inputs/<name>             one per FileHeader::inputs entry, in order:
///                                scalar variable-length UTF-8 string dataset
///                                holding the input's full text ("" when
///                                only its digest is kept); attributes role,
///                                source (path or "embedded:data/..."),
///                                content ("full text" | "size and sha256
///                                only"), size_bytes (uint64), sha256 (hex)
///     /<run.path>/               one group per run (intermediate groups are
///                                plain groups); attributes: status
///                                ("incomplete" while being written, then
///                                "complete" | "failed"), failure_message
///                                (when failed), each RunRecord::attributes,
///                                and each metric as a float64 attribute
///        <channel>               1-D float64, chunked, shuffle + deflate 4,
///                                string attribute `units`
///        events                  compound table, one row per EventRow, fields
///                                t, indicator, from, to, xi_before,
///                                xi_after, memory_after: float64 and fixed-
///                                length NUL-terminated UTF-8 strings (32
///                                bytes, widened in steps of 8 when a name is
///                                longer, so none is ever truncated);
///                                present even with 0 rows
///        stats/<name>            scalar float64 per Scalar, attribute `units`
///        metrics/<name>          likewise
///
/// Every string attribute is a variable-length UTF-8 string (h5py reads it
/// as `str`; no 64 KiB attribute limit on the scenario text).
///
/// Crash safety (io/output_file.h): the file is written under a unique,
/// locked temporary name beside the final one and renamed by
/// Hdf5Writer::finish() after fsync, so a file at the final path is always
/// complete, and an existing final path that is not a regular file is never
/// replaced. A writer destroyed without finish() (an exception unwinding
/// through the study) closes the file, marks it failed and renames it to
/// `<final>.failed.h5`, keeping what was computed (never over a non-regular
/// file; app/ checks beforehand that it is no input either). When HDF5
/// cannot even close the file (a full disk), the temporary is removed
/// instead: nothing is left at either name. SIGINT, SIGTERM and SIGHUP
/// remove the temporary; after SIGKILL only the temporary is left, and the
/// next writer to the same final path removes it.
///
/// Errors: every HDF5 call is checked. HDF5's automatic error printing is
/// switched off for the duration of each call into this module (and restored
/// afterwards: no process-wide setting is changed) and its error stack is
/// folded into an Hdf5Error naming the file and the object.
///
/// Neither class is thread-safe (nor is the serial HDF5 library).

#include <cstddef>
#include <filesystem>
#include <span>
#include <map>
#include <memory>
#include <utility>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "io/run_record.h"

namespace smasim::io {

/// Any failure of the HDF5 layer. `what()` names the file (the path passed
/// by the caller, or the temporary it is written under) and the object (an
/// HDF5 path such as "/minor_isobaric/original/theta"), then says what
/// failed and, when HDF5 reported it, why.
class Hdf5Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Chunk length of every channel dataset [elements] (32 KiB of float64).
/// Shorter channels get one chunk of their own length; empty ones a chunk of
/// this length (the datasets are extensible, maximum size unlimited).
inline constexpr std::size_t kChannelChunkElements = 4096;

/// Deflate (zlib) level of the channel datasets.
inline constexpr unsigned kChannelDeflateLevel = 4;

/// A column of strings (a table of cases: status, message).
struct TextColumn {
  std::string name;
  std::vector<std::string> values;
};

/// One column of a streamed table (Hdf5Writer::begin_run).
struct ChannelSpec {
  std::string name;   ///< dataset name, as Channel::name
  std::string units;  ///< as Channel::units
  /// false: the dataset is left out when its table got no row (as
  /// simulation::to_record leaves out an empty trajectory channel).
  bool kept_when_empty = true;
};

class RunStream;

/// Writes one study file. Move-only; owns the open file.
///
/// Usage:
///
///     auto out = Hdf5Writer::create("study.h5", header);
///     for (...) out.write_run(record);   // failed runs too
///     out.finish();                      // only now does study.h5 exist
class Hdf5Writer {
 public:
  /// Creates the file under a temporary name `temporary_path()` (an
  /// io::OutputFile in the same directory, so the final rename is atomic)
  /// and writes the file attributes, with status "incomplete".
  /// An existing file at `final_path` is left untouched until finish()
  /// replaces it.
  /// Throws Hdf5Error (a run-time failure: io::check_outputs refuses bad
  /// output paths before anything is created) naming `final_path` when it
  /// exists and is not a regular file (directory, FIFO, device, socket,
  /// symbolic link), when its directory does not exist or is not writable
  /// or the temporary cannot be created there, when a header attribute uses a reserved name (smasim_version,
  /// git_revision, scenario, created, status, failure_message) or is both a
  /// string and a numeric attribute, when two inputs share a name or one is
  /// not a valid member name, or when any string holds a NUL.
  static Hdf5Writer create(const std::filesystem::path& final_path, const FileHeader& header);

  Hdf5Writer(Hdf5Writer&&) noexcept;
  /// Abandons (see the destructor) the file this writer held, if any.
  Hdf5Writer& operator=(Hdf5Writer&&) noexcept;
  Hdf5Writer(const Hdf5Writer&) = delete;
  Hdf5Writer& operator=(const Hdf5Writer&) = delete;

  /// Without a successful finish(): closes the file with status "failed"
  /// and failure_message "abandoned: run did not finish" and renames it to
  /// `final_path` + ".failed.h5" (unless that is a non-regular file). Never
  /// throws; if the rename fails, the temporary file is left where it is;
  /// if HDF5 cannot close the file, it is removed.
  ~Hdf5Writer();

  /// Writes `run` as the group `run.path` (relative to the root; a leading
  /// '/' is accepted), creating intermediate groups.
  /// Preconditions, checked before anything is written (a violation throws
  /// and leaves the file as it was): `run.path` has no empty, "." or ".."
  /// component and no group or dataset exists there yet (writing the same
  /// path twice is an error); channel names are unique, not empty, contain
  /// no '/', and are not "events", "stats" or "metrics"; scalar names are
  /// unique within stats and within metrics; run.attributes does not use
  /// "status" or "failure_message"; no string holds a NUL. Channels need not
  /// be of equal length (a failed run may stop between channels' updates).
  /// A run with `failed` set is written with status "failed" and its
  /// failure_message, and makes the file's status "failed".
  /// If HDF5 fails part-way, the group is left marked "failed" (best
  /// effort), the file's status will be "failed", and Hdf5Error is thrown.
  void write_run(const RunRecord& run);
  /// As write_run, but a failed run does not make the file "failed" (a
  /// sweep: the file is complete when every case is recorded, failed ones
  /// included; each case's own status says how it ended).
  void write_run_keeping_file_status(const RunRecord& run);

  /// Writes 1-D columns into the group `group_path` (created with its
  /// intermediate groups if missing): each numeric column as a channel is
  /// written (float64, chunked, compressed, `units`), each text column as a
  /// 1-D variable-length UTF-8 string dataset; `attributes` become string
  /// attributes of the group. Column names follow the channel rules (not
  /// empty, no '/', unique in the group, no existing member).
  void write_columns(std::string_view group_path, const std::vector<Channel>& numeric,
                     const std::vector<TextColumn>& text,
                     const std::map<std::string, std::string>& attributes = {});

  /// Starts the run group `run_path` whose channels are written as rows
  /// arrive (RunStream::append), so that a long run needs memory for one
  /// chunk per channel, not for its whole record. `tables` are groups of
  /// channels of equal length (a closed loop: the trajectory's rows and the
  /// samples' rows); their datasets are created in the order given, as
  /// write_run creates a record's channels. The preconditions on the path
  /// and the channel names are write_run's, checked before anything is
  /// written. While the stream is open the writer accepts nothing else
  /// (write_run, write_columns, flush, finish throw). `keep_file_status`:
  /// as write_run_keeping_file_status.
  RunStream begin_run(std::string_view run_path, std::vector<std::vector<ChannelSpec>> tables,
                      bool keep_file_status = false);

  /// Pushes everything written so far from HDF5's buffers to the operating
  /// system, so that a reader (or a post-mortem) sees it.
  void flush();

  /// Sets the file's status to "complete", or to "failed" with
  /// failure_message "<path>: <message>" of the first failed run; closes
  /// the file, syncs it to disk and renames it to `final_path` (replacing a
  /// regular file there). Afterwards the writer is spent: write_run, flush
  /// and finish throw. If closing fails, the destructor removes the
  /// temporary; if syncing or renaming fails, it is removed at once; either
  /// way Hdf5Error says why (e.g. "No space left on device") and nothing is
  /// at `final_path`.
  void finish();

  /// The path the file will have after finish().
  const std::filesystem::path& final_path() const;
  /// The path the file has while being written.
  const std::filesystem::path& temporary_path() const;

 
  struct State;  ///< opaque (hdf5_file.cpp)

 private:
  explicit Hdf5Writer(std::unique_ptr<State> state);
  State& live(std::string_view operation);
  std::unique_ptr<State> state_;
};

/// A run group being written row by row (Hdf5Writer::begin_run). The
/// datasets are those write_run writes, with the same content, names,
/// units, types, filters and, for a run of at most kChannelChunkElements
/// rows per table, the same chunking: each table's rows are buffered until
/// a chunk is full, and the datasets are created when the first chunk is
/// written (with chunks of kChannelChunkElements) or, for a short run, by
/// finish() exactly as write_run would. A longer table's last chunk is
/// partial, as write_run's is. So at most kChannelChunkElements rows per
/// table are ever held (buffered_rows()).
///
/// Crash safety is the writer's: the group says "incomplete" while rows
/// arrive; finish() writes the rest of the record and the status. A stream
/// destroyed without finish() (an exception unwinding through the run)
/// writes its buffered rows, marks the group "failed" with failure_message
/// "run did not finish" and makes the file "failed"; the writer, if it is
/// then abandoned too, keeps the file as `<final>.failed.h5`. Move-only;
/// it must not outlive its writer (a writer destroyed first ends the
/// stream as above before it closes the file).
class RunStream {
 public:
  RunStream(RunStream&&) noexcept;
  RunStream& operator=(RunStream&&) = delete;
  RunStream(const RunStream&) = delete;
  RunStream& operator=(const RunStream&) = delete;
  ~RunStream();

  /// Appends one row to table `table`: one value per channel, in the order
  /// of begin_run's specs. Throws Hdf5Error for a wrong table or width, or
  /// when HDF5 fails (the group is then marked failed).
  void append(std::size_t table, std::span<const double> row);
  /// Rows appended to `table` so far (written or buffered).
  std::size_t rows(std::size_t table) const;
  /// Rows of `table` held in memory, not yet written: at most
  /// kChannelChunkElements.
  std::size_t buffered_rows(std::size_t table) const;

  /// Writes the buffered rows and the rest of the record as write_run
  /// would: `rest.events`, `stats`, `metrics`, `attributes`, `failed` and
  /// `failure_message` (`rest.channels` must be empty, `rest.path` empty or
  /// the stream's path), then the status. Afterwards the stream is spent
  /// and the writer accepts other runs.
  void finish(const RunRecord& rest);

  struct Impl;  ///< opaque (hdf5_file.cpp)

 private:
  friend class Hdf5Writer;
  explicit RunStream(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// Reads study files, smasim's own and any with the same layout. Holds the
/// file open read-only. Every method throws Hdf5Error naming the file and
/// the object on failure.
class Hdf5Reader {
 public:
  /// Opens `path` read-only; throws Hdf5Error if it does not exist or is
  /// not an HDF5 file.
  explicit Hdf5Reader(const std::filesystem::path& path);
  Hdf5Reader(Hdf5Reader&&) noexcept;
  Hdf5Reader& operator=(Hdf5Reader&&) noexcept;
  Hdf5Reader(const Hdf5Reader&) = delete;
  Hdf5Reader& operator=(const Hdf5Reader&) = delete;
  ~Hdf5Reader();

  /// smasim_version, git_revision, scenario, every other string file
  /// attribute except created, status and failure_message (which
  /// file_attribute() reads), every scalar floating-point file attribute
  /// (numeric_attributes) and /inputs, so that it equals the FileHeader
  /// written.
  FileHeader header() const;
  /// The file's `status` attribute: "complete", "failed" or "incomplete".
  std::string status() const;
  /// Any string attribute of the root group (e.g. "created",
  /// "failure_message"); nullopt if absent or not a string.
  std::optional<std::string> file_attribute(std::string_view name) const;
  /// Paths (no leading '/') of every group with a `status` attribute, i.e.
  /// of every run, including runs marked failed or left "incomplete";
  /// sorted.
  std::vector<std::string> runs() const;
  /// Reads back what write_run wrote: channels (every 1-D floating-point
  /// dataset of the group except `events`, in the order written when the
  /// group tracks creation order), events, stats, metrics, attributes.
  /// `failed` is true unless the status is "complete"; for a status other
  /// than "complete"/"failed" (a run interrupted while being written),
  /// failure_message says so.
  RunRecord run(std::string_view run_path) const;
  /// What write_columns wrote into `group_path`: its 1-D float datasets
  /// (with units) and its 1-D variable-length string datasets, each in the
  /// order written; other members are skipped.
  std::pair<std::vector<Channel>, std::vector<TextColumn>> columns(std::string_view group_path) const;

  const std::filesystem::path& path() const;

 private:
  struct State;
  const State& state() const;
  std::unique_ptr<State> state_;
};

/// Hdf5Reader(path).header().
FileHeader read_header(const std::filesystem::path& path);
/// Hdf5Reader(path).status().
std::string read_file_status(const std::filesystem::path& path);
/// Hdf5Reader(path).file_attribute(name).
std::optional<std::string> read_file_attribute(const std::filesystem::path& path,
                                               std::string_view name);
/// Hdf5Reader(path).runs().
std::vector<std::string> list_runs(const std::filesystem::path& path);
/// Hdf5Reader(path).run(run_path).
RunRecord read_run(const std::filesystem::path& path, std::string_view run_path);

}  // namespace smasim::io
