#include "simulation/sweep.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <iomanip>
#include <iostream>
#include <limits>
#include <condition_variable>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <thread>

#include "io/hdf5_file.h"
#include "io/input_error.h"
#include "io/output_file.h"
#include "simulation/parallel_for.h"
#include "simulation/progress.h"
#include "simulation/provenance.h"
#include "simulation/scenario_run.h"
#include "simulation/simulation.h"

namespace smasim::simulation {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// ---------------------------------------------------------------- codec ---

class ByteWriter {
 public:
  void u64(std::uint64_t x) {
    for (int i = 0; i < 8; ++i) out_.push_back(static_cast<char>((x >> (8 * i)) & 0xFF));
  }
  void f64(double x) {
    std::uint64_t bits;
    std::memcpy(&bits, &x, sizeof bits);
    u64(bits);
  }
  void str(std::string_view s) {
    u64(s.size());
    out_.append(s);
  }
  void scalars(const std::vector<io::Scalar>& v) {
    u64(v.size());
    for (const io::Scalar& s : v) {
      str(s.name);
      f64(s.value);
      str(s.units);
    }
  }
  std::string take() { return std::move(out_); }

 private:
  std::string out_;
};

class ByteReader {
 public:
  explicit ByteReader(std::string_view in) : in_(in) {}
  std::uint64_t u64() {
    need(8);
    std::uint64_t x = 0;
    for (int i = 0; i < 8; ++i) x |= std::uint64_t(static_cast<unsigned char>(in_[pos_ + i])) << (8 * i);
    pos_ += 8;
    return x;
  }
  double f64() {
    const std::uint64_t bits = u64();
    double x;
    std::memcpy(&x, &bits, sizeof x);
    return x;
  }
  std::string str() {
    const std::uint64_t n = u64();
    need(n);
    std::string s(in_.substr(pos_, n));
    pos_ += n;
    return s;
  }
  std::size_t count() {
    const std::uint64_t n = u64();
    need(n);  // every element takes at least one byte
    return static_cast<std::size_t>(n);
  }
  std::vector<io::Scalar> scalars() {
    std::vector<io::Scalar> v(count());
    for (io::Scalar& s : v) {
      s.name = str();
      s.value = f64();
      s.units = str();
    }
    return v;
  }
  bool done() const { return pos_ == in_.size(); }

 private:
  void need(std::uint64_t n) const {
    if (n > in_.size() - pos_) throw std::runtime_error("case record: truncated");
  }
  std::string_view in_;
  std::size_t pos_ = 0;
};

void encode_run(ByteWriter& w, const io::RunRecord& r) {
  w.str(r.path);
  w.u64(r.channels.size());
  for (const io::Channel& c : r.channels) {
    w.str(c.name);
    w.str(c.units);
    w.u64(c.values.size());
    for (double x : c.values) w.f64(x);
  }
  w.u64(r.events.size());
  for (const io::EventRow& e : r.events) {
    w.f64(e.t);
    w.str(e.indicator);
    w.str(e.from);
    w.str(e.to);
    w.f64(e.xi_before);
    w.f64(e.xi_after);
    w.f64(e.memory_after);
  }
  w.scalars(r.stats);
  w.scalars(r.metrics);
  w.u64(r.attributes.size());
  for (const auto& [k, v] : r.attributes) {
    w.str(k);
    w.str(v);
  }
  w.u64(r.failed ? 1 : 0);
  w.str(r.failure_message);
}

io::RunRecord decode_run(ByteReader& in) {
  io::RunRecord r;
  r.path = in.str();
  r.channels.resize(in.count());
  for (io::Channel& c : r.channels) {
    c.name = in.str();
    c.units = in.str();
    c.values.resize(in.count());
    for (double& x : c.values) x = in.f64();
  }
  r.events.resize(in.count());
  for (io::EventRow& e : r.events) {
    e.t = in.f64();
    e.indicator = in.str();
    e.from = in.str();
    e.to = in.str();
    e.xi_before = in.f64();
    e.xi_after = in.f64();
    e.memory_after = in.f64();
  }
  r.stats = in.scalars();
  r.metrics = in.scalars();
  for (std::size_t n = in.count(); n > 0; --n) {
    std::string k = in.str();
    r.attributes[k] = in.str();
  }
  r.failed = in.u64() != 0;
  r.failure_message = in.str();
  return r;
}

constexpr std::uint64_t kCaseMagic = 0x31534143534d53ULL;  // "SMSCAS1"

// ------------------------------------------------------------- metrics ---

/// An open-loop run has no MODEL.md §4 metrics: its final, least and
/// greatest angle, temperature and martensite fraction (stress and strain
/// for a material point) and its number of process changes stand in.
std::vector<io::Scalar> open_loop_metrics(const io::RunRecord& r) {
  std::vector<io::Scalar> m;
  for (const char* name : {"theta_deg", "T", "xi", "sigma", "strain"}) {
    const auto it = std::find_if(r.channels.begin(), r.channels.end(),
                                 [&](const io::Channel& c) { return c.name == name; });
    if (it == r.channels.end() || it->values.empty()) continue;
    const auto [lo, hi] = std::minmax_element(it->values.begin(), it->values.end());
    m.push_back({std::string(name) + "_final", it->values.back(), it->units});
    m.push_back({std::string(name) + "_min", *lo, it->units});
    m.push_back({std::string(name) + "_max", *hi, it->units});
  }
  m.push_back({"process_changes", static_cast<double>(r.events.size()), "1"});
  return m;
}

std::string case_group(const SweepDefinition& d, std::size_t index) {
  const std::size_t width = std::to_string(d.cases > 0 ? d.cases - 1 : 0).size();
  std::string k = std::to_string(index);
  return "runs/case_" + std::string(width > k.size() ? width - k.size() : 0, '0') + k;
}

// ------------------------------------------------------------- journal ---

/// FNV-1a 64 over a record's payload: catches a torn or overwritten tail.
std::uint64_t fnv1a64(std::string_view bytes) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : bytes) h = (h ^ c) * 0x100000001b3ULL;
  return h;
}

std::string header_text(const SweepDefinition& d) {
  return "smasim sweep journal 1\ndigest " + d.digest + "\ncases " + std::to_string(d.cases) + "\nend\n";
}

[[noreturn]] void fail_io(const fs::path& path, const std::string& what) {
  throw io::OutputError(path.string() + ": " + what + ": " + std::strerror(errno));
}

/// Writes `bytes` at `offset` (pwrite: the descriptor's own position is
/// never used, so a resumed journal is appended at the end of its last
/// good record whatever was read before).
void write_all(int fd, std::uint64_t offset, std::string_view bytes, const fs::path& path) {
  while (!bytes.empty()) {
    const ssize_t n = ::pwrite(fd, bytes.data(), bytes.size(), static_cast<off_t>(offset));
    if (n < 0) {
      if (errno == EINTR) continue;
      fail_io(path, "cannot append to the journal");
    }
    bytes.remove_prefix(static_cast<std::size_t>(n));
    offset += static_cast<std::uint64_t>(n);
  }
}

bool read_exact(int fd, std::uint64_t offset, std::size_t n, std::string& out) {
  out.resize(n);
  std::size_t got = 0;
  while (got < n) {
    const ssize_t r = ::pread(fd, out.data() + got, n - got, static_cast<off_t>(offset + got));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return false;
    got += static_cast<std::size_t>(r);
  }
  return true;
}

}  // namespace

std::string encode_case(const CaseResult& r) {
  ByteWriter w;
  w.u64(kCaseMagic);
  w.u64(r.index);
  w.u64(r.completed ? 1 : 0);
  w.str(r.message);
  w.u64(r.warnings.size());
  for (const std::string& s : r.warnings) w.str(s);
  w.scalars(r.metrics);
  w.scalars(r.stats);
  w.f64(r.wall_time_s);
  w.u64(r.runs.size());
  for (const io::RunRecord& run : r.runs) encode_run(w, run);
  return w.take();
}

CaseResult decode_case(std::string_view bytes) {
  ByteReader in(bytes);
  if (in.u64() != kCaseMagic) throw std::runtime_error("case record: not a smasim case record");
  CaseResult r;
  r.index = in.u64();
  r.completed = in.u64() != 0;
  r.message = in.str();
  r.warnings.resize(in.count());
  for (std::string& s : r.warnings) s = in.str();
  r.metrics = in.scalars();
  r.stats = in.scalars();
  r.wall_time_s = in.f64();
  r.runs.resize(in.count());
  for (io::RunRecord& run : r.runs) run = decode_run(in);
  if (!in.done()) throw std::runtime_error("case record: trailing bytes");
  return r;
}

fs::path journal_path(const fs::path& out) {
  fs::path p = out;
  p += ".journal";
  return p;
}

CaseResult run_case(const SweepDefinition& d, std::size_t index) {
  const auto start = Clock::now();
  CaseResult out;
  out.index = index;
  try {
    const SweepCase c = sweep_case(d, index);
    const Scenario s = case_scenario(d, c);
    const models::KineticsVariant variant = s.variants.front();
    std::ostringstream log;  // pid_zn's search report: its trials are in the record
    ScenarioRunResult r =
        run_scenario(s, variant, case_group(d, index) + "/" + std::string(models::to_string(variant)), log);
    out.completed = r.completed && !r.record.failed;
    out.message = r.message.empty() ? r.record.failure_message : r.message;
    out.warnings = r.warnings;
    // A failed run's metrics describe the part it ran: not a result.
    if (out.completed) out.metrics = s.controller ? r.record.metrics : open_loop_metrics(r.record);
    out.stats = r.record.stats;
    if (d.trajectories) out.runs.push_back(std::move(r.record));
  } catch (const std::exception& e) {
    out.completed = false;
    out.message = e.what();
  } catch (...) {
    out.completed = false;
    out.message = "an exception that is not a std::exception";
  }
  out.wall_time_s = std::chrono::duration<double>(Clock::now() - start).count();
  return out;
}

bool launched_under_mpi() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"}) {
    const char* v = std::getenv(name);
    if (v && std::atol(v) > 1) return true;
  }
  return false;
}

int launcher_rank() {
  for (const char* name : {"OMPI_COMM_WORLD_RANK", "PMI_RANK", "PMIX_RANK"})
    if (const char* v = std::getenv(name)) return std::atoi(v);
  return 0;
}

// ------------------------------------------------------------- session ---

/// Batched journal syncs (data/sweeps/README.md, "Crash safety"): a record
/// is written (pwrite) when its case finishes, which is all a rerun after
/// the process is killed needs (the written bytes are the kernel's, not
/// the process's); fdatasync, which only a crash of the machine needs, is
/// done by a flusher thread at most kSyncInterval after a record, or at
/// once when kSyncCases records wait, and always before the final file is
/// written. One fdatasync costs ~6 ms under load (measured): per case, it
/// capped the sweep at ~90–175 cases/s.
constexpr auto kSyncInterval = std::chrono::milliseconds(200);
constexpr std::size_t kSyncCases = 256;

struct SweepSession::State {
  const SweepDefinition& d;
  SweepOptions options;
  fs::path journal;
  int fd = -1;
  std::uint64_t end = 0;                               ///< where the next record goes
  std::vector<std::optional<std::uint64_t>> offsets;   ///< per case: its record
  std::size_t resumed = 0, ran = 0, failed = 0;
  std::mutex mutex;
  std::optional<ProgressLine> progress;
  Clock::time_point start = Clock::now();
  // The flusher (guarded by `mutex`): records written but not yet synced,
  // why a sync failed (the next record() or finish() throws it).
  std::size_t unsynced = 0;
  std::string sync_error;
  bool stopping = false;
  std::condition_variable wake;
  std::thread flusher;

  State(const SweepDefinition& def, const SweepOptions& o) : d(def), options(o) {}
  /// A sweep ended by an error keeps its written cases durable too.
  ~State() {
    stop_flusher();
    if (fd >= 0) ::close(fd);
  }
  State(const State&) = delete;
  State& operator=(const State&) = delete;
  void open_journal();
  void scan_journal();
  std::optional<std::string> read_record(std::uint64_t offset);
  void flush_loop();
  /// Stops the flusher after a last sync of what is written. Never throws;
  /// a failed sync is left in sync_error.
  void stop_flusher() noexcept;
};

void SweepSession::State::flush_loop() {
  std::unique_lock lock(mutex);
  while (true) {
    wake.wait_for(lock, kSyncInterval,
                  [&] { return stopping || (unsynced >= kSyncCases && sync_error.empty()); });
    if (unsynced > 0 && sync_error.empty()) {
      const std::size_t covered = unsynced;  // written before this sync starts
      lock.unlock();                          // record() goes on meanwhile
      const int rc = ::fdatasync(fd);
      const int error = errno;
      lock.lock();
      if (rc != 0)
        // std::strerror is not thread-safe; the category message is.
        sync_error = journal.string() + ": cannot sync the journal: " + std::generic_category().message(error);
      else
        unsynced -= covered;
    }
    if (stopping) return;
  }
}

void SweepSession::State::stop_flusher() noexcept {
  {
    std::lock_guard lock(mutex);
    stopping = true;
  }
  wake.notify_one();
  if (flusher.joinable()) flusher.join();
}

std::optional<std::string> SweepSession::State::read_record(std::uint64_t offset) {
  std::string frame;
  if (!read_exact(fd, offset, 16, frame)) return std::nullopt;
  ByteReader head(frame);
  if (head.u64() != kCaseMagic) return std::nullopt;
  const std::uint64_t length = head.u64();
  if (length > (std::uint64_t{1} << 40)) return std::nullopt;
  std::string payload, sum;
  if (!read_exact(fd, offset + 16, static_cast<std::size_t>(length), payload)) return std::nullopt;
  if (!read_exact(fd, offset + 16 + length, 8, sum)) return std::nullopt;
  if (ByteReader(sum).u64() != fnv1a64(payload)) return std::nullopt;
  return payload;
}

void SweepSession::State::open_journal() {
  fd = ::open(journal.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) fail_io(journal, "cannot open the journal");
  // One sweep per output at a time: a second would interleave records.
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    if (errno == EWOULDBLOCK)
      throw io::InputError(journal.string() + ": another smasim sweep is writing this output now (the journal is "
                           "locked): wait for it, or give another -o");
    fail_io(journal, "cannot lock the journal");
  }
  const std::string header = header_text(d);
  struct stat st {};
  if (::fstat(fd, &st) != 0) fail_io(journal, "cannot stat the journal");
  std::string found;
  const bool readable =
      read_exact(fd, 0, std::min<std::size_t>(header.size(), static_cast<std::size_t>(st.st_size)), found);
  // A strict prefix of this definition's header (a kill between the
  // ftruncate and the fsync below) holds no case: start afresh.
  const bool torn_header = readable && found.size() < header.size() && header.compare(0, found.size(), found) == 0;
  if (st.st_size > 0 && !options.restart && !torn_header) {
    if (!readable || found != header) {
      std::string digest = "unknown";
      if (const auto at = found.find("digest "); at != std::string::npos) digest = found.substr(at + 7, 64);
      throw io::InputError(
          journal.string() + ": this journal of an unfinished sweep was written for another definition (digest " +
          digest + ", now " + d.digest + "): the sweep file, its scenario, a file they name or the smasim build "
          "has changed since. Run with --restart to discard its cases and start over, or restore the definition");
    }
    end = header.size();
    scan_journal();
    return;
  }
  if (::ftruncate(fd, 0) != 0) fail_io(journal, "cannot truncate the journal");
  write_all(fd, 0, header, journal);
  if (::fsync(fd) != 0) fail_io(journal, "cannot sync the journal");
  end = header.size();
}

void SweepSession::State::scan_journal() {
  // Records up to the first that is incomplete or damaged (a process
  // killed mid-write): everything after it is cut off and run again.
  while (const auto payload = read_record(end)) {
    const CaseResult r = decode_case(*payload);
    if (r.index < offsets.size() && !offsets[r.index]) {
      offsets[r.index] = end;
      ++resumed;
      failed += r.completed ? 0 : 1;
    }
    end += 16 + payload->size() + 8;
  }
  if (::ftruncate(fd, static_cast<off_t>(end)) != 0) fail_io(journal, "cannot truncate the journal's torn tail");
}

SweepSession::SweepSession(const SweepDefinition& d, const SweepOptions& options)
    : state_(std::make_unique<State>(d, options)) {
  State& s = *state_;
  s.journal = journal_path(options.output);
  s.offsets.resize(d.cases);
  s.open_journal();
  try {
    s.flusher = std::thread([&s] { s.flush_loop(); });
  } catch (const std::system_error&) {
    // No thread to spare: record() syncs each record itself.
  }
  if (!options.quiet && options.progress && ::isatty(STDERR_FILENO))
    s.progress.emplace(std::cerr, "sweep", d.cases, s.resumed);
}

SweepSession::~SweepSession() = default;

std::vector<std::size_t> SweepSession::pending() const {
  std::vector<std::size_t> out;
  for (std::size_t k = 0; k < state_->offsets.size(); ++k)
    if (!state_->offsets[k]) out.push_back(k);
  return out;
}

void SweepSession::record(const CaseResult& r) {
  State& s = *state_;
  const std::string payload = encode_case(r);
  ByteWriter frame;
  frame.u64(kCaseMagic);
  frame.u64(payload.size());
  std::string bytes = frame.take() + payload;
  ByteWriter sum;
  sum.u64(fnv1a64(payload));
  bytes += sum.take();
  std::unique_lock lock(s.mutex);
  if (!s.sync_error.empty()) throw io::OutputError(s.sync_error);
  if (r.index >= s.offsets.size() || s.offsets[r.index]) return;  // never twice
  // Written: a rerun after this process is killed finds it. Synced (made
  // safe from a crash of the machine) by the flusher within kSyncInterval.
  write_all(s.fd, s.end, bytes, s.journal);
  if (!s.flusher.joinable() && ::fdatasync(s.fd) != 0) fail_io(s.journal, "cannot sync the journal");
  if (s.flusher.joinable() && ++s.unsynced >= kSyncCases) s.wake.notify_one();
  s.offsets[r.index] = s.end;
  s.end += bytes.size();
  ++s.ran;
  s.failed += r.completed ? 0 : 1;
  if (s.progress) s.progress->update(s.resumed + s.ran, s.failed);
}

SweepSummary SweepSession::finish() {
  State& s = *state_;
  const SweepDefinition& d = s.d;
  if (s.progress) s.progress->done();
  // Every record on disk before the final file is built from them (and
  // the journal removed).
  s.stop_flusher();
  if (!s.sync_error.empty()) throw io::OutputError(s.sync_error);
  for (std::size_t k = 0; k < d.cases; ++k)
    if (!s.offsets[k]) throw std::logic_error("sweep: case " + std::to_string(k) + " is not in the journal");
  const auto load = [&](std::size_t k) {
    const auto payload = s.read_record(*s.offsets[k]);
    if (!payload) throw io::OutputError(s.journal.string() + ": case " + std::to_string(k) + "'s record cannot be read back");
    return decode_case(*payload);
  };

  // The table, in case order.
  std::vector<double> index(d.cases), wall(d.cases);
  std::vector<std::string> status(d.cases), message(d.cases);
  std::vector<io::Channel> metrics, stats;
  const auto put = [&](std::vector<io::Channel>& columns, const io::Scalar& x, std::size_t k) {
    auto it = std::find_if(columns.begin(), columns.end(), [&](const io::Channel& c) { return c.name == x.name; });
    if (it == columns.end()) {
      columns.push_back({x.name, x.units, std::vector<double>(d.cases, std::numeric_limits<double>::quiet_NaN())});
      it = columns.end() - 1;
    }
    it->values[k] = x.value;
  };
  std::size_t failed = 0;
  std::string first_failure;
  for (std::size_t k = 0; k < d.cases; ++k) {
    const CaseResult r = load(k);
    index[k] = static_cast<double>(k);
    status[k] = r.completed ? "complete" : "failed";
    message[k] = r.message;
    wall[k] = r.wall_time_s;
    if (!r.completed && failed++ == 0) first_failure = "case " + std::to_string(k) + ": " + r.message;
    for (const io::Scalar& x : r.metrics) put(metrics, x, k);
    for (const io::Scalar& x : r.stats) put(stats, x, k);
  }
  std::vector<io::Channel> numeric_inputs;
  std::vector<io::TextColumn> text_inputs;
  std::map<std::string, std::string> input_attributes;
  std::vector<std::vector<std::optional<io::TomlValue>>> case_values(d.cases);
  for (std::size_t k = 0; k < d.cases; ++k) case_values[k] = sweep_case_inputs(d, k);
  for (std::size_t a = 0; a < d.axes.size(); ++a) {
    const SweepAxis& axis = d.axes[a];
    std::vector<std::optional<io::TomlValue>> values(d.cases);
    bool numeric = true;
    for (std::size_t k = 0; k < d.cases; ++k) {
      values[k] = case_values[k][a] ? case_values[k][a] : axis.base;
      numeric = numeric && (!values[k] || values[k]->is_floating() || values[k]->is_integer());
    }
    if (numeric) {
      io::Channel col{axis.key, "as in the scenario, parameter or gain file", {}};
      for (const auto& v : values)
        col.values.push_back(!v ? std::numeric_limits<double>::quiet_NaN()
                             : v->is_floating() ? v->as_floating()
                                                : static_cast<double>(v->as_integer()));
      numeric_inputs.push_back(std::move(col));
    } else {
      io::TextColumn col{axis.key, {}};
      for (const auto& v : values) col.values.push_back(v ? toml_text(*v) : "");
      text_inputs.push_back(std::move(col));
    }
  }

  io::FileHeader header = file_header(d.base.text, d.base.solver);
  header.attributes["command"] = "sweep";
  header.attributes["design"] = std::string(to_string(d.design));
  header.attributes["sweep_digest"] = d.digest;
  if (!d.description.empty()) header.attributes["description"] = d.description;
  header.numeric_attributes["cases"] = static_cast<double>(d.cases);
  header.numeric_attributes["failed_cases"] = static_cast<double>(failed);
  if (d.design == SweepDesignKind::monte_carlo) header.numeric_attributes["seed"] = static_cast<double>(d.seed);
  InputList inputs;
  inputs.add_text("sweep", "sweep", d.source, d.text);
  inputs.add_scenario(d.base);
  for (const auto& [source, text] : d.files)  // files a scenario-key axis names
    if (source != d.parameters_source && source != d.gains_source) inputs.add_text("case_file", "file", source, text);
  inputs.add_resolved_parameters(d.base.parameters, "the base scenario " + d.base.name);
  header.inputs = inputs.files();

  io::Hdf5Writer writer = io::Hdf5Writer::create(s.options.output, header);
  std::map<std::string, std::string> table_attributes{
      {"description", "one row per case: its inputs, status, message, metrics and integrator statistics"}};
  if (!first_failure.empty()) table_attributes["first_failure"] = first_failure;
  writer.write_columns("cases", {{"index", "1", index}, {"wall_time", "s", wall}},
                       {{"status", status}, {"message", message}}, table_attributes);
  writer.write_columns("cases/inputs", numeric_inputs, text_inputs);
  writer.write_columns("cases/metrics", metrics, {});
  writer.write_columns("cases/stats", stats, {});
  if (d.trajectories)
    for (std::size_t k = 0; k < d.cases; ++k)
      for (const io::RunRecord& run : load(k).runs) writer.write_run_keeping_file_status(run);
  writer.finish();
  ::close(s.fd);
  s.fd = -1;
  std::error_code ignored;
  fs::remove(s.journal, ignored);

  return {.cases = d.cases, .resumed = s.resumed, .ran = s.ran, .failed = failed,
          .wall_time_s = std::chrono::duration<double>(Clock::now() - s.start).count()};
}

SweepSummary run_sweep(const SweepDefinition& d, const SweepOptions& options) {
  SweepSession session(d, options);
  const std::vector<std::size_t> pending = session.pending();
  // run_case never throws; a journal that cannot be written stops the
  // sweep (no further case starts) and is rethrown here.
  parallel_for(pending.size(), static_cast<unsigned>(std::max(options.threads, 1)),
               [&](std::size_t i) { session.record(run_case(d, pending[i])); });
  return session.finish();
}

}  // namespace smasim::simulation
