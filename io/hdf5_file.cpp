#include "io/hdf5_file.h"

#include "io/hdf5_quiet.h"
#include "io/output_file.h"

#include <fcntl.h>
#include <hdf5.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>
#include <set>
#include <system_error>
#include <utility>

namespace smasim::io {
namespace {

using detail::QuietHdf5;

namespace fs = std::filesystem;

constexpr const char* kStatus = "status";
constexpr const char* kFailureMessage = "failure_message";
constexpr const char* kUnits = "units";
constexpr const char* kEvents = "events";
constexpr const char* kStats = "stats";
constexpr const char* kMetrics = "metrics";
constexpr const char* kComplete = "complete";
constexpr const char* kFailed = "failed";
constexpr const char* kIncomplete = "incomplete";
constexpr const char* kAbandoned = "abandoned: run did not finish";
constexpr const char* kRunDidNotFinish = "run did not finish";
constexpr const char* kInputs = "inputs";
constexpr const char* kFullText = "full text";
constexpr const char* kDigestOnly = "size and sha256 only";

/// The event table's string fields are at least this wide [bytes, with NUL].
constexpr std::size_t kMinEventStringBytes = 32;

// ---------------------------------------------------------------- errors ---

/// Where an HDF5 operation happens, for messages: the file (for a writer the
/// final path and the temporary it is written under) and the HDF5 path of
/// the object.
struct Place {
  std::string file;
  std::string object = "/";

  Place at(std::string_view name) const {
    Place p{file, object};
    if (p.object.empty() || p.object.back() != '/') p.object += '/';
    p.object += name;
    return p;
  }
};

/// One line per entry of HDF5's error stack, outermost (the API call) first.
herr_t collect_error(unsigned /*n*/, const H5E_error2_t* err, void* out) noexcept {
  // A C callback: nothing may propagate out of it.
  try {
    auto& lines = *static_cast<std::vector<std::string>*>(out);
    std::string line = err->func_name ? err->func_name : "?";
    line += ": ";
    line += err->desc ? err->desc : "(no description)";
    lines.push_back(std::move(line));
    return 0;
  } catch (...) {
    return -1;
  }
}

/// HDF5's own account of the last failure (the API function and the
/// innermost cause, which carries errno for file errors), then clears the
/// stack so the next error starts afresh.
std::string take_hdf5_detail() {
  std::vector<std::string> lines;
  if (H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD, collect_error, &lines) < 0) lines.clear();
  (void)H5Eclear2(H5E_DEFAULT);  // failure to clear only risks a stale line later
  if (lines.empty()) return {};
  if (lines.size() == 1) return lines.front();
  return lines.front() + "; " + lines.back();
}

[[noreturn]] void fail(const Place& p, std::string_view what) {
  std::string message = "HDF5 file '" + p.file + "', object '" + p.object + "': ";
  message += what;
  const std::string detail = take_hdf5_detail();
  if (!detail.empty()) message += " (" + detail + ")";
  throw Hdf5Error(message);
}

/// A caller's mistake detected before HDF5 is asked: same message shape.
[[noreturn]] void refuse(const Place& p, std::string_view what) {
  throw Hdf5Error("HDF5 file '" + p.file + "', object '" + p.object + "': " + std::string(what));
}

void check(herr_t rc, const Place& p, std::string_view what) {
  if (rc < 0) fail(p, what);
}

/// htri_t → bool, failing on the negative "error" value.
bool check_tri(htri_t rc, const Place& p, std::string_view what) {
  if (rc < 0) fail(p, what);
  return rc > 0;
}


// --------------------------------------------------------------- handles ---

/// Owns one hid_t and its matching close function.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);

  Handle() noexcept = default;
  Handle(hid_t id, Closer closer) noexcept : id_(id), closer_(closer) {}
  Handle(Handle&& other) noexcept
      : id_(std::exchange(other.id_, H5I_INVALID_HID)), closer_(other.closer_) {}
  Handle& operator=(Handle&& other) noexcept {
    if (this != &other) {
      reset();
      id_ = std::exchange(other.id_, H5I_INVALID_HID);
      closer_ = other.closer_;
    }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() { reset(); }

  hid_t get() const noexcept { return id_; }
  bool valid() const noexcept { return id_ >= 0; }

  /// Checked close, used on success paths for every object we wrote to:
  /// closing a dataset or file is where HDF5 flushes its caches, so that is
  /// where a full disk shows up. The handle is released even if it fails.
  void close(const Place& p, std::string_view what) {
    const hid_t id = std::exchange(id_, H5I_INVALID_HID);
    if (id >= 0) check(closer_(id), p, what);
  }

 private:
  void reset() noexcept {
    // Unchecked on purpose: reached only while unwinding from an error that
    // is already being reported, or for in-memory objects (types, spaces,
    // property lists) whose close only frees memory.
    if (id_ >= 0) (void)closer_(id_);
    id_ = H5I_INVALID_HID;
  }

  hid_t id_ = H5I_INVALID_HID;
  Closer closer_ = nullptr;
};

Handle own(hid_t id, Handle::Closer closer, const Place& p, std::string_view what) {
  if (id < 0) fail(p, what);
  return Handle(id, closer);
}

Handle scalar_space(const Place& p) {
  return own(H5Screate(H5S_SCALAR), H5Sclose, p, "cannot create a scalar dataspace");
}

/// Variable-length UTF-8 string: what h5py writes for `str` and reads back
/// as `str`, and free of the 64 KiB attribute-size limit.
Handle vlen_string_type(const Place& p) {
  Handle t = own(H5Tcopy(H5T_C_S1), H5Tclose, p, "cannot create a string type");
  check(H5Tset_size(t.get(), H5T_VARIABLE), p, "cannot make the string type variable-length");
  check(H5Tset_cset(t.get(), H5T_CSET_UTF8), p, "cannot set the string type to UTF-8");
  return t;
}

Handle fixed_string_type(std::size_t bytes, const Place& p) {
  Handle t = own(H5Tcopy(H5T_C_S1), H5Tclose, p, "cannot create a string type");
  check(H5Tset_size(t.get(), bytes), p, "cannot set the string size");
  check(H5Tset_strpad(t.get(), H5T_STR_NULLTERM), p, "cannot set the string padding");
  check(H5Tset_cset(t.get(), H5T_CSET_UTF8), p, "cannot set the string type to UTF-8");
  return t;
}

Handle file_access_plist(const Place& p) {
  Handle fapl = own(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, p, "cannot create a file-access list");
  // STRONG: closing the file closes everything in it, so once H5Fclose
  // returns the file on disk is complete and may be renamed.
  check(H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_STRONG), p, "cannot set the file-close degree");
  return fapl;
}

/// For the writer's temporary: HDF5's own flock(2) is not needed (nobody
/// else opens the temporary; io/output_file.h's OFD lock guards it), and on
/// NFS, where flock is emulated with fcntl locks, it would conflict with
/// that lock.
Handle temporary_file_access_plist(const Place& p) {
  Handle fapl = file_access_plist(p);
  check(H5Pset_file_locking(fapl.get(), false, true), p, "cannot turn HDF5's file locking off");
  return fapl;
}

/// Groups remember the order their members were created in, so channels
/// read back in the order they were written.
Handle create_group(hid_t parent, const std::string& name, const Place& p) {
  Handle gcpl = own(H5Pcreate(H5P_GROUP_CREATE), H5Pclose, p, "cannot create a group-creation list");
  check(H5Pset_link_creation_order(gcpl.get(), H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED), p,
        "cannot enable creation-order tracking");
  return own(H5Gcreate2(parent, name.c_str(), H5P_DEFAULT, gcpl.get(), H5P_DEFAULT), H5Gclose, p,
             "cannot create group");
}

Handle open_group(hid_t parent, const std::string& name, const Place& p) {
  return own(H5Gopen2(parent, name.c_str(), H5P_DEFAULT), H5Gclose, p, "cannot open group");
}

// ------------------------------------------------------------ attributes ---

void set_string_attribute(hid_t object, const Place& p, const std::string& name,
                          const std::string& value) {
  const std::string what = "attribute '" + name + "'";
  // Replacing (status goes incomplete → complete) is delete + create: the
  // new value may need a different heap size.
  if (check_tri(H5Aexists(object, name.c_str()), p, "cannot look up " + what))
    check(H5Adelete(object, name.c_str()), p, "cannot replace " + what);
  Handle type = vlen_string_type(p);
  Handle space = scalar_space(p);
  Handle attr = own(H5Acreate2(object, name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT),
                    H5Aclose, p, "cannot create " + what);
  const char* data = value.c_str();
  check(H5Awrite(attr.get(), type.get(), &data), p, "cannot write " + what);
  attr.close(p, "cannot close " + what);
}

/// A scalar double attribute (metrics mirrored on their run group, so that
/// `h5dump -a` and `group.attrs` show them without opening datasets).
/// A scalar numeric attribute, replacing one of the same name: stored as
/// `file_type`, written from `*value` of `memory_type`.
void set_scalar_attribute(hid_t object, const Place& p, const std::string& name, hid_t file_type,
                          hid_t memory_type, const void* value) {
  const std::string what = "attribute '" + name + "'";
  if (check_tri(H5Aexists(object, name.c_str()), p, "cannot look up " + what))
    check(H5Adelete(object, name.c_str()), p, "cannot replace " + what);
  Handle space = scalar_space(p);
  Handle attr = own(H5Acreate2(object, name.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT),
                    H5Aclose, p, "cannot create " + what);
  check(H5Awrite(attr.get(), memory_type, value), p, "cannot write " + what);
  attr.close(p, "cannot close " + what);
}

void set_double_attribute(hid_t object, const Place& p, const std::string& name, double value) {
  set_scalar_attribute(object, p, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &value);
}

void set_uint64_attribute(hid_t object, const Place& p, const std::string& name, std::uint64_t value) {
  set_scalar_attribute(object, p, name, H5T_STD_U64LE, H5T_NATIVE_UINT64, &value);
}

/// A scalar variable-length UTF-8 string dataset (an input's text: a
/// dataset, not an attribute, so h5py shows it as a member of /inputs).
void write_text_dataset(hid_t group, const Place& p, const std::string& name, const std::string& text) {
  Handle type = vlen_string_type(p);
  Handle space = scalar_space(p);
  Handle dataset = own(H5Dcreate2(group, name.c_str(), type.get(), space.get(), H5P_DEFAULT,
                                  H5P_DEFAULT, H5P_DEFAULT),
                       H5Dclose, p, "cannot create dataset");
  const char* data = text.c_str();
  check(H5Dwrite(dataset.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, &data), p,
        "cannot write dataset");
  dataset.close(p, "cannot close dataset");
}

/// Frees a string HDF5 allocated for a variable-length read.
struct Hdf5Free {
  void operator()(char* s) const noexcept { (void)H5free_memory(s); }  // nothing to do if it fails
};

/// The value of an open attribute if it is one string (fixed or variable
/// length), nullopt for any other type or shape.
std::optional<std::string> read_string(hid_t attr, const Place& p, const std::string& what) {
  Handle type = own(H5Aget_type(attr), H5Tclose, p, "cannot get the type of " + what);
  const H5T_class_t cls = H5Tget_class(type.get());
  if (cls == H5T_NO_CLASS) fail(p, "cannot get the type class of " + what);
  if (cls != H5T_STRING) return std::nullopt;
  Handle space = own(H5Aget_space(attr), H5Sclose, p, "cannot get the dataspace of " + what);
  const hssize_t points = H5Sget_simple_extent_npoints(space.get());
  if (points < 0) fail(p, "cannot get the size of " + what);
  if (points != 1) return std::nullopt;
  // The file's own string type as memory type: strings have no byte order,
  // and keeping its character set avoids a conversion HDF5 would refuse.
  Handle memtype = own(H5Tcopy(type.get()), H5Tclose, p, "cannot copy the type of " + what);
  if (check_tri(H5Tis_variable_str(type.get()), p, "cannot inspect the type of " + what)) {
    char* raw = nullptr;
    check(H5Aread(attr, memtype.get(), &raw), p, "cannot read " + what);
    const std::unique_ptr<char, Hdf5Free> owned(raw);
    return std::string(raw ? raw : "");
  }
  const std::size_t size = H5Tget_size(type.get());
  if (size == 0) fail(p, "cannot get the string size of " + what);
  std::vector<char> buffer(size + 1, '\0');
  check(H5Aread(attr, memtype.get(), buffer.data()), p, "cannot read " + what);
  std::string value(buffer.data(), strnlen(buffer.data(), size));
  if (H5Tget_strpad(type.get()) == H5T_STR_SPACEPAD) {
    const auto end = value.find_last_not_of(' ');
    value.erase(end == std::string::npos ? 0 : end + 1);
  }
  return value;
}

std::optional<std::string> read_string_attribute(hid_t object, const Place& p, const std::string& name) {
  const std::string what = "attribute '" + name + "'";
  if (!check_tri(H5Aexists(object, name.c_str()), p, "cannot look up " + what)) return std::nullopt;
  Handle attr = own(H5Aopen(object, name.c_str(), H5P_DEFAULT), H5Aclose, p, "cannot open " + what);
  return read_string(attr.get(), p, what);
}

herr_t collect_attribute_name(hid_t, const char* name, const H5A_info_t*, void* out) noexcept {
  try {
    static_cast<std::vector<std::string>*>(out)->emplace_back(name);
    return 0;
  } catch (...) {
    return -1;
  }
}

/// Every string attribute of `object` whose name is not in `skip`.
std::map<std::string, std::string> read_string_attributes(hid_t object, const Place& p,
                                                          const std::set<std::string>& skip) {
  std::vector<std::string> names;
  hsize_t index = 0;
  check(H5Aiterate2(object, H5_INDEX_NAME, H5_ITER_INC, &index, collect_attribute_name, &names), p,
        "cannot list attributes");
  std::map<std::string, std::string> out;
  for (const std::string& name : names) {
    if (skip.count(name)) continue;
    if (auto value = read_string_attribute(object, p, name)) out.emplace(name, std::move(*value));
  }
  return out;
}

/// Every scalar floating-point attribute of `object` whose name is not in
/// `skip`, read as float64.
std::map<std::string, double> read_double_attributes(hid_t object, const Place& p,
                                                     const std::set<std::string>& skip) {
  std::vector<std::string> names;
  hsize_t index = 0;
  check(H5Aiterate2(object, H5_INDEX_NAME, H5_ITER_INC, &index, collect_attribute_name, &names), p,
        "cannot list attributes");
  std::map<std::string, double> out;
  for (const std::string& name : names) {
    if (skip.count(name)) continue;
    const std::string what = "attribute '" + name + "'";
    Handle attr = own(H5Aopen(object, name.c_str(), H5P_DEFAULT), H5Aclose, p, "cannot open " + what);
    Handle type = own(H5Aget_type(attr.get()), H5Tclose, p, "cannot get the type of " + what);
    if (H5Tget_class(type.get()) != H5T_FLOAT) continue;
    Handle space = own(H5Aget_space(attr.get()), H5Sclose, p, "cannot get the dataspace of " + what);
    if (H5Sget_simple_extent_npoints(space.get()) != 1) continue;
    double value = 0.0;
    check(H5Aread(attr.get(), H5T_NATIVE_DOUBLE, &value), p, "cannot read " + what);
    out.emplace(name, value);
  }
  return out;
}

/// A scalar unsigned integer attribute; nullopt if absent.
std::optional<std::uint64_t> read_uint64_attribute(hid_t object, const Place& p, const std::string& name) {
  const std::string what = "attribute '" + name + "'";
  if (!check_tri(H5Aexists(object, name.c_str()), p, "cannot look up " + what)) return std::nullopt;
  Handle attr = own(H5Aopen(object, name.c_str(), H5P_DEFAULT), H5Aclose, p, "cannot open " + what);
  Handle type = own(H5Aget_type(attr.get()), H5Tclose, p, "cannot get the type of " + what);
  if (H5Tget_class(type.get()) != H5T_INTEGER) return std::nullopt;
  std::uint64_t value = 0;
  check(H5Aread(attr.get(), H5T_NATIVE_UINT64, &value), p, "cannot read " + what);
  return value;
}

/// The value of a scalar string dataset (fixed or variable length).
std::string read_text_dataset(hid_t group, const std::string& name, const Place& p) {
  Handle dataset = own(H5Dopen2(group, name.c_str(), H5P_DEFAULT), H5Dclose, p, "cannot open dataset");
  Handle type = own(H5Dget_type(dataset.get()), H5Tclose, p, "cannot get the dataset's type");
  if (H5Tget_class(type.get()) != H5T_STRING) refuse(p, "is not a string dataset");
  Handle space = own(H5Dget_space(dataset.get()), H5Sclose, p, "cannot get dataspace");
  if (H5Sget_simple_extent_npoints(space.get()) != 1) refuse(p, "is not a scalar string dataset");
  Handle memtype = own(H5Tcopy(type.get()), H5Tclose, p, "cannot copy the dataset's type");
  if (check_tri(H5Tis_variable_str(type.get()), p, "cannot inspect the dataset's type")) {
    char* raw = nullptr;
    check(H5Dread(dataset.get(), memtype.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, &raw), p,
          "cannot read dataset");
    const std::unique_ptr<char, Hdf5Free> owned(raw);
    return std::string(raw ? raw : "");
  }
  const std::size_t size = H5Tget_size(type.get());
  if (size == 0) fail(p, "cannot get the string size of the dataset");
  std::vector<char> buffer(size + 1, '\0');
  check(H5Dread(dataset.get(), memtype.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buffer.data()), p,
        "cannot read dataset");
  return std::string(buffer.data(), strnlen(buffer.data(), size));
}

// ----------------------------------------------------------------- links ---

herr_t collect_hard_link(hid_t, const char* name, const H5L_info_t* info, void* out) noexcept {
  try {
    // Soft and external links may dangle or leave the file: not ours.
    if (info->type == H5L_TYPE_HARD) static_cast<std::vector<std::string>*>(out)->emplace_back(name);
    return 0;
  } catch (...) {
    return -1;
  }
}

/// Names of the members of `group`, in creation order when the group
/// tracks it (smasim's do), else in name order.
std::vector<std::string> member_names(hid_t group, const Place& p) {
  Handle gcpl = own(H5Gget_create_plist(group), H5Pclose, p, "cannot get the group's creation list");
  unsigned order_flags = 0;
  check(H5Pget_link_creation_order(gcpl.get(), &order_flags), p, "cannot get the group's link order");
  const H5_index_t index_type =
      (order_flags & H5P_CRT_ORDER_INDEXED) ? H5_INDEX_CRT_ORDER : H5_INDEX_NAME;
  std::vector<std::string> names;
  hsize_t index = 0;
  check(H5Literate(group, index_type, H5_ITER_INC, &index, collect_hard_link, &names), p,
        "cannot list the group's members");
  return names;
}

H5I_type_t object_type(hid_t parent, const std::string& name, const Place& p) {
  Handle object = own(H5Oopen(parent, name.c_str(), H5P_DEFAULT), H5Oclose, p, "cannot open object");
  const H5I_type_t type = H5Iget_type(object.get());
  if (type == H5I_BADID) fail(p, "cannot get the object's type");
  return type;
}

bool link_exists(hid_t parent, const std::string& name, const Place& p) {
  return check_tri(H5Lexists(parent, name.c_str(), H5P_DEFAULT), p, "cannot look up link");
}

// ------------------------------------------------------------ validation ---

bool valid_member_name(std::string_view name) {
  return !name.empty() && name != "." && name != ".." && name.find('/') == std::string_view::npos &&
         name.find('\0') == std::string_view::npos;
}

void require_text(std::string_view text, const Place& p, std::string_view what) {
  if (text.find('\0') != std::string_view::npos)
    refuse(p, std::string(what) + " contains a NUL character, which HDF5 strings cannot hold");
}

/// "a/b/c" (a leading '/' accepted) → {"a","b","c"}; refuses empty, "."
/// and ".." components.
std::vector<std::string> split_run_path(std::string_view path, const std::string& file) {
  const Place where{file, "/" + std::string(path)};
  std::size_t start = path.find_first_not_of('/');
  if (start == std::string_view::npos) refuse(where, "run path is empty");
  std::vector<std::string> parts;
  while (start <= path.size()) {
    std::size_t end = path.find('/', start);
    if (end == std::string_view::npos) end = path.size();
    const std::string_view part = path.substr(start, end - start);
    if (!valid_member_name(part))
      refuse(where, "run path '" + std::string(path) + "' has an empty, '.', '..' or NUL-holding component");
    parts.emplace_back(part);
    start = end + 1;
  }
  return parts;
}

std::string join(const std::vector<std::string>& parts) {
  std::string out;
  for (const auto& part : parts) {
    if (!out.empty()) out += '/';
    out += part;
  }
  return out;
}

void validate_scalars(const std::vector<Scalar>& scalars, const Place& p) {
  std::set<std::string> seen;
  for (const Scalar& s : scalars) {
    if (!valid_member_name(s.name)) refuse(p, "scalar name '" + s.name + "' is empty or holds '/' or NUL");
    if (!seen.insert(s.name).second) refuse(p, "scalar '" + s.name + "' appears twice");
    require_text(s.units, p.at(s.name), "units");
  }
}

void validate_run(const RunRecord& run, const Place& p) {
  static const std::set<std::string> reserved_members{kEvents, kStats, kMetrics};
  std::set<std::string> seen;
  for (const Channel& c : run.channels) {
    if (!valid_member_name(c.name))
      refuse(p, "channel name '" + c.name + "' is empty, '.', '..' or holds '/' or NUL");
    if (reserved_members.count(c.name)) refuse(p, "channel name '" + c.name + "' is reserved");
    if (!seen.insert(c.name).second) refuse(p, "channel '" + c.name + "' appears twice");
    require_text(c.units, p.at(c.name), "units");
  }
  for (const EventRow& e : run.events) {
    require_text(e.indicator, p.at(kEvents), "an event's indicator");
    require_text(e.from, p.at(kEvents), "an event's 'from'");
    require_text(e.to, p.at(kEvents), "an event's 'to'");
  }
  validate_scalars(run.stats, p.at(kStats));
  validate_scalars(run.metrics, p.at(kMetrics));
  for (const auto& [key, value] : run.attributes) {
    if (key.empty() || key == kStatus || key == kFailureMessage)
      refuse(p, "run attribute name '" + key + "' is empty or reserved");
    for (const Scalar& m : run.metrics)
      if (m.name == key) refuse(p, "run attribute '" + key + "' has the name of a metric");
    require_text(key, p, "an attribute name");
    require_text(value, p, "attribute '" + key + "'");
  }
  require_text(run.failure_message, p, "failure_message");
}

// --------------------------------------------------------------- writing ---

std::string iso8601_utc_now() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm utc{};
  if (gmtime_r(&now, &utc) == nullptr) return "unknown";
  char text[32];
  const std::size_t n = std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &utc);
  return n ? std::string(text, n) : std::string("unknown");
}

void write_channel(hid_t group, const Place& group_place, const Channel& c) {
  const Place p = group_place.at(c.name);
  const hsize_t length = c.values.size();
  // Unlimited maximum: the chunk may then be longer than the data (needed
  // for length 0), and a later streaming writer can extend in place.
  const hsize_t max_length = H5S_UNLIMITED;
  Handle space = own(H5Screate_simple(1, &length, &max_length), H5Sclose, p, "cannot create dataspace");
  const hsize_t chunk =
      length == 0 ? hsize_t{kChannelChunkElements} : std::min<hsize_t>(length, kChannelChunkElements);
  Handle dcpl = own(H5Pcreate(H5P_DATASET_CREATE), H5Pclose, p, "cannot create a dataset-creation list");
  check(H5Pset_chunk(dcpl.get(), 1, &chunk), p, "cannot set chunking");
  // Byte shuffling first roughly doubles deflate's ratio on smooth doubles.
  check(H5Pset_shuffle(dcpl.get()), p, "cannot set the shuffle filter");
  check(H5Pset_deflate(dcpl.get(), kChannelDeflateLevel), p, "cannot set deflate compression");
  Handle dataset = own(H5Dcreate2(group, c.name.c_str(), H5T_IEEE_F64LE, space.get(), H5P_DEFAULT,
                                  dcpl.get(), H5P_DEFAULT),
                       H5Dclose, p, "cannot create dataset");
  if (length > 0)
    check(H5Dwrite(dataset.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, c.values.data()), p,
          "cannot write dataset");
  set_string_attribute(dataset.get(), p, kUnits, c.units);
  dataset.close(p, "cannot close dataset");
}

void write_scalars(hid_t run_group, const Place& run_place, const char* name,
                   const std::vector<Scalar>& scalars) {
  const Place p = run_place.at(name);
  Handle group = create_group(run_group, name, p);
  for (const Scalar& s : scalars) {
    const Place sp = p.at(s.name);
    Handle space = scalar_space(sp);
    Handle dataset = own(H5Dcreate2(group.get(), s.name.c_str(), H5T_IEEE_F64LE, space.get(),
                                    H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                         H5Dclose, sp, "cannot create dataset");
    check(H5Dwrite(dataset.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, &s.value), sp,
          "cannot write dataset");
    set_string_attribute(dataset.get(), sp, kUnits, s.units);
    dataset.close(sp, "cannot close dataset");
  }
  group.close(p, "cannot close group");
}

/// Byte layout of one events row, the same in memory and in the file:
/// t | indicator | from | to | xi_before | xi_after | memory_after.
struct EventLayout {
  std::size_t indicator_bytes, from_bytes, to_bytes;

  std::size_t indicator() const { return 8; }
  std::size_t from() const { return indicator() + indicator_bytes; }
  std::size_t to() const { return from() + from_bytes; }
  std::size_t xi_before() const { return to() + to_bytes; }
  std::size_t xi_after() const { return xi_before() + 8; }
  std::size_t memory_after() const { return xi_after() + 8; }
  std::size_t size() const { return memory_after() + 8; }
};

Handle event_type(const EventLayout& layout, hid_t double_type, const Place& p) {
  Handle type = own(H5Tcreate(H5T_COMPOUND, layout.size()), H5Tclose, p, "cannot create the event type");
  Handle indicator = fixed_string_type(layout.indicator_bytes, p);
  Handle from = fixed_string_type(layout.from_bytes, p);
  Handle to = fixed_string_type(layout.to_bytes, p);
  const auto insert = [&](const char* name, std::size_t offset, hid_t member) {
    check(H5Tinsert(type.get(), name, offset, member), p, std::string("cannot add event field ") + name);
  };
  insert("t", 0, double_type);
  insert("indicator", layout.indicator(), indicator.get());
  insert("from", layout.from(), from.get());
  insert("to", layout.to(), to.get());
  insert("xi_before", layout.xi_before(), double_type);
  insert("xi_after", layout.xi_after(), double_type);
  insert("memory_after", layout.memory_after(), double_type);
  return type;
}

void write_events(hid_t run_group, const Place& run_place, const std::vector<EventRow>& events) {
  const Place p = run_place.at(kEvents);
  // One width for all three string fields, wide enough for the longest
  // name so nothing is truncated; a multiple of 8 keeps the doubles aligned.
  std::size_t longest = 0;
  for (const EventRow& e : events)
    longest = std::max({longest, e.indicator.size(), e.from.size(), e.to.size()});
  const std::size_t width = (std::max(kMinEventStringBytes, longest + 1) + 7) / 8 * 8;
  const EventLayout layout{width, width, width};

  std::vector<unsigned char> rows(events.size() * layout.size(), 0);  // zero = NUL padding
  for (std::size_t i = 0; i < events.size(); ++i) {
    unsigned char* row = rows.data() + i * layout.size();
    const EventRow& e = events[i];
    std::memcpy(row, &e.t, 8);
    std::memcpy(row + layout.indicator(), e.indicator.data(), e.indicator.size());
    std::memcpy(row + layout.from(), e.from.data(), e.from.size());
    std::memcpy(row + layout.to(), e.to.data(), e.to.size());
    std::memcpy(row + layout.xi_before(), &e.xi_before, 8);
    std::memcpy(row + layout.xi_after(), &e.xi_after, 8);
    std::memcpy(row + layout.memory_after(), &e.memory_after, 8);
  }

  Handle file_type = event_type(layout, H5T_IEEE_F64LE, p);
  Handle memory_type = event_type(layout, H5T_NATIVE_DOUBLE, p);
  const hsize_t count = events.size();
  Handle space = own(H5Screate_simple(1, &count, nullptr), H5Sclose, p, "cannot create dataspace");
  Handle dataset = own(H5Dcreate2(run_group, kEvents, file_type.get(), space.get(), H5P_DEFAULT,
                                  H5P_DEFAULT, H5P_DEFAULT),
                       H5Dclose, p, "cannot create dataset");
  if (count > 0)
    check(H5Dwrite(dataset.get(), memory_type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, rows.data()), p,
          "cannot write dataset");
  dataset.close(p, "cannot close dataset");
}

/// Everything of a run after its channels (write_run, RunStream::finish):
/// events, stats, metrics, attributes, and last the status; closes the group.
void write_run_rest(Handle& group, const Place& p, const RunRecord& run) {
  write_events(group.get(), p, run.events);
  write_scalars(group.get(), p, kStats, run.stats);
  write_scalars(group.get(), p, kMetrics, run.metrics);
  for (const auto& [key, value] : run.attributes) set_string_attribute(group.get(), p, key, value);
  for (const Scalar& m : run.metrics) set_double_attribute(group.get(), p, m.name, m.value);
  if (run.failed) set_string_attribute(group.get(), p, kFailureMessage, run.failure_message);
  set_string_attribute(group.get(), p, kStatus, run.failed ? kFailed : kComplete);
  group.close(p, "cannot close group");
}

/// Refuses, before anything is created, a run path that is taken or runs
/// through something that is not a group.
void require_free_run_path(hid_t file, const std::vector<std::string>& parts, const Place& run_place) {
  Place p{run_place.file, "/"};
  Handle parent = open_group(file, "/", p);
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (!link_exists(parent.get(), parts[i], p)) return;  // nothing below exists either
    p = p.at(parts[i]);
    if (i + 1 == parts.size()) {
      bool is_run = false;
      if (object_type(parent.get(), parts[i], p) == H5I_GROUP)
        is_run = read_string_attribute(open_group(parent.get(), parts[i], p).get(), p, kStatus).has_value();
      refuse(p, is_run ? "a run was already written at this path"
                       : "an object already exists at this path");
    }
    if (object_type(parent.get(), parts[i], p) != H5I_GROUP)
      refuse(p, "is not a group, so run '" + run_place.object + "' cannot be created below it");
    parent = open_group(parent.get(), parts[i], p);
  }
}

Handle create_run_group(hid_t file, const std::vector<std::string>& parts, const Place& run_place) {
  Place p{run_place.file, "/"};
  Handle parent = open_group(file, "/", p);
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    const bool exists = link_exists(parent.get(), parts[i], p);
    p = p.at(parts[i]);
    parent = exists ? open_group(parent.get(), parts[i], p) : create_group(parent.get(), parts[i], p);
  }
  return create_group(parent.get(), parts.back(), run_place);
}

void validate_header(const FileHeader& header, const Place& p) {
  static const std::set<std::string> reserved{"smasim_version", "git_revision", "scenario",
                                              "created",        kStatus,        kFailureMessage};
  require_text(header.smasim_version, p, "smasim_version");
  require_text(header.git_revision, p, "git_revision");
  require_text(header.scenario_text, p, "the scenario text");
  for (const auto& [key, value] : header.attributes) {
    if (key.empty() || reserved.count(key)) refuse(p, "file attribute name '" + key + "' is empty or reserved");
    require_text(key, p, "a file attribute name");
    require_text(value, p, "file attribute '" + key + "'");
  }
  for (const auto& [key, value] : header.numeric_attributes) {
    if (key.empty() || reserved.count(key)) refuse(p, "file attribute name '" + key + "' is empty or reserved");
    if (header.attributes.count(key))
      refuse(p, "file attribute '" + key + "' is given both as text and as a number");
    require_text(key, p, "a file attribute name");
  }
  std::set<std::string> names;
  for (const InputFile& input : header.inputs) {
    const Place ip = p.at(kInputs).at(input.name);
    if (!valid_member_name(input.name)) refuse(ip, "input name '" + input.name + "' is empty or holds '/' or NUL");
    if (!names.insert(input.name).second) refuse(ip, "input '" + input.name + "' appears twice");
    require_text(input.role, ip, "the input's role");
    require_text(input.source, ip, "the input's source");
    require_text(input.sha256, ip, "the input's sha256");
    require_text(input.text, ip, "the input's text");
    if (!input.text_stored && !input.text.empty()) refuse(ip, "an input without stored text has text");
  }
}

/// /inputs: one scalar string dataset per input, in the order given.
void write_inputs(hid_t file, const Place& root, const std::vector<InputFile>& inputs) {
  if (inputs.empty()) return;
  const Place gp = root.at(kInputs);
  Handle group = create_group(file, kInputs, gp);
  for (const InputFile& input : inputs) {
    const Place ip = gp.at(input.name);
    write_text_dataset(group.get(), ip, input.name, input.text);
    Handle dataset = own(H5Dopen2(group.get(), input.name.c_str(), H5P_DEFAULT), H5Dclose, ip,
                         "cannot open dataset");
    set_string_attribute(dataset.get(), ip, "role", input.role);
    set_string_attribute(dataset.get(), ip, "source", input.source);
    set_string_attribute(dataset.get(), ip, "content", input.text_stored ? kFullText : kDigestOnly);
    set_uint64_attribute(dataset.get(), ip, "size_bytes", input.size_bytes);
    set_string_attribute(dataset.get(), ip, "sha256", input.sha256);
    dataset.close(ip, "cannot close dataset");
  }
  group.close(gp, "cannot close group");
}

/// Reads back what write_inputs wrote; empty when the file has no /inputs.
std::vector<InputFile> read_inputs(hid_t file, const Place& root) {
  std::vector<InputFile> out;
  if (!link_exists(file, kInputs, root)) return out;
  const Place gp = root.at(kInputs);
  if (object_type(file, kInputs, gp) != H5I_GROUP) return out;
  Handle group = open_group(file, kInputs, gp);
  for (const std::string& member : member_names(group.get(), gp)) {
    const Place ip = gp.at(member);
    if (object_type(group.get(), member, ip) != H5I_DATASET) continue;
    InputFile input;
    input.name = member;
    input.text = read_text_dataset(group.get(), member, ip);
    Handle dataset = own(H5Dopen2(group.get(), member.c_str(), H5P_DEFAULT), H5Dclose, ip,
                         "cannot open dataset");
    input.role = read_string_attribute(dataset.get(), ip, "role").value_or("");
    input.source = read_string_attribute(dataset.get(), ip, "source").value_or("");
    input.text_stored = read_string_attribute(dataset.get(), ip, "content").value_or(kFullText) != kDigestOnly;
    input.size_bytes = read_uint64_attribute(dataset.get(), ip, "size_bytes").value_or(0);
    input.sha256 = read_string_attribute(dataset.get(), ip, "sha256").value_or("");
    out.push_back(std::move(input));
  }
  return out;
}

// --------------------------------------------------------------- reading ---

std::vector<Scalar> read_scalars(hid_t run_group, const Place& run_place, const char* name) {
  std::vector<Scalar> out;
  if (!link_exists(run_group, name, run_place)) return out;
  const Place p = run_place.at(name);
  Handle group = open_group(run_group, name, p);
  for (const std::string& member : member_names(group.get(), p)) {
    const Place sp = p.at(member);
    if (object_type(group.get(), member, sp) != H5I_DATASET) continue;
    Handle dataset = own(H5Dopen2(group.get(), member.c_str(), H5P_DEFAULT), H5Dclose, sp, "cannot open dataset");
    Handle space = own(H5Dget_space(dataset.get()), H5Sclose, sp, "cannot get dataspace");
    const hssize_t points = H5Sget_simple_extent_npoints(space.get());
    if (points < 0) fail(sp, "cannot get the dataset's size");
    if (points != 1) continue;  // not a scalar: not written by us
    Scalar s{member, 0.0, {}};
    check(H5Dread(dataset.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, &s.value), sp,
          "cannot read dataset as float64");
    s.units = read_string_attribute(dataset.get(), sp, kUnits).value_or("");
    out.push_back(std::move(s));
  }
  return out;
}

/// A 1-D floating-point dataset as a Channel; nullopt for anything else.
std::optional<Channel> read_channel(hid_t group, const std::string& name, const Place& p) {
  Handle dataset = own(H5Dopen2(group, name.c_str(), H5P_DEFAULT), H5Dclose, p, "cannot open dataset");
  Handle type = own(H5Dget_type(dataset.get()), H5Tclose, p, "cannot get the dataset's type");
  const H5T_class_t cls = H5Tget_class(type.get());
  if (cls == H5T_NO_CLASS) fail(p, "cannot get the dataset's type class");
  if (cls != H5T_FLOAT) return std::nullopt;
  Handle space = own(H5Dget_space(dataset.get()), H5Sclose, p, "cannot get dataspace");
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0) fail(p, "cannot get the dataset's rank");
  if (rank != 1) return std::nullopt;
  hsize_t length = 0;
  if (H5Sget_simple_extent_dims(space.get(), &length, nullptr) < 0) fail(p, "cannot get the dataset's length");
  Channel c{name, {}, std::vector<double>(length)};
  if (length > 0)
    check(H5Dread(dataset.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, c.values.data()), p,
          "cannot read dataset");
  c.units = read_string_attribute(dataset.get(), p, kUnits).value_or("");
  return c;
}

/// Width of the fixed-length string field `name` of the compound `type`.
std::size_t string_field_bytes(hid_t type, const char* name, const Place& p) {
  const int index = H5Tget_member_index(type, name);
  if (index < 0) fail(p, std::string("event table has no field '") + name + "'");
  Handle member = own(H5Tget_member_type(type, static_cast<unsigned>(index)), H5Tclose, p,
                      std::string("cannot get the type of event field '") + name + "'");
  if (H5Tget_class(member.get()) != H5T_STRING ||
      check_tri(H5Tis_variable_str(member.get()), p, "cannot inspect an event field"))
    refuse(p, std::string("event field '") + name + "' is not a fixed-length string");
  const std::size_t bytes = H5Tget_size(member.get());
  if (bytes == 0) fail(p, std::string("cannot get the size of event field '") + name + "'");
  return bytes;
}

std::vector<EventRow> read_events(hid_t run_group, const Place& run_place) {
  std::vector<EventRow> out;
  if (!link_exists(run_group, kEvents, run_place)) return out;
  const Place p = run_place.at(kEvents);
  Handle dataset = own(H5Dopen2(run_group, kEvents, H5P_DEFAULT), H5Dclose, p, "cannot open dataset");
  Handle type = own(H5Dget_type(dataset.get()), H5Tclose, p, "cannot get the dataset's type");
  if (H5Tget_class(type.get()) != H5T_COMPOUND) refuse(p, "is not a compound table");
  const EventLayout layout{string_field_bytes(type.get(), "indicator", p),
                           string_field_bytes(type.get(), "from", p), string_field_bytes(type.get(), "to", p)};
  Handle memory_type = event_type(layout, H5T_NATIVE_DOUBLE, p);
  Handle space = own(H5Dget_space(dataset.get()), H5Sclose, p, "cannot get dataspace");
  const hssize_t count = H5Sget_simple_extent_npoints(space.get());
  if (count < 0) fail(p, "cannot get the number of events");
  if (count == 0) return out;
  std::vector<unsigned char> rows(static_cast<std::size_t>(count) * layout.size(), 0);
  // HDF5 matches fields by name, so a file with its fields in another order
  // (or with extra ones) reads as well.
  check(H5Dread(dataset.get(), memory_type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, rows.data()), p,
        "cannot read dataset");
  const auto text = [](const unsigned char* at, std::size_t bytes) {
    const char* s = reinterpret_cast<const char*>(at);
    return std::string(s, strnlen(s, bytes));
  };
  out.reserve(static_cast<std::size_t>(count));
  for (hssize_t i = 0; i < count; ++i) {
    const unsigned char* row = rows.data() + static_cast<std::size_t>(i) * layout.size();
    EventRow e;
    std::memcpy(&e.t, row, 8);
    e.indicator = text(row + layout.indicator(), layout.indicator_bytes);
    e.from = text(row + layout.from(), layout.from_bytes);
    e.to = text(row + layout.to(), layout.to_bytes);
    std::memcpy(&e.xi_before, row + layout.xi_before(), 8);
    std::memcpy(&e.xi_after, row + layout.xi_after(), 8);
    std::memcpy(&e.memory_after, row + layout.memory_after(), 8);
    out.push_back(std::move(e));
  }
  return out;
}


}  // namespace

// ---------------------------------------------------------------- writer ---

struct Hdf5Writer::State {
  fs::path final_path;
  OutputFile output;  ///< the temporary, locked and registered for signals
  Place root;  ///< names the final file and the temporary beside it
  Handle file;
  std::optional<std::string> first_failure;  ///< "<run path>: <message>"
  bool spent = false;                        ///< finish() got as far as the rename
  /// HDF5 failed to close the file (a full disk): its content is not a
  /// readable HDF5 file, so it is removed rather than kept.
  bool close_failed = false;

  /// The open streamed run (begin_run), if any: nothing else may be
  /// written meanwhile, and abandon() ends it first.
  RunStream::Impl* stream = nullptr;
  std::string stream_path;  ///< its run path, for messages

  /// What the destructor does without finish(): keep the data, make the
  /// name and the status say it is not a finished study. Never throws.
  void abandon() noexcept;
  /// Writing run `path` failed with `e`: the file and the group say so
  /// (best effort). Never throws.
  void note_write_failure(const Handle& group, const Place& p, const std::string& path,
                          const std::exception& e) noexcept;
};

/// RunStream::Impl::end_unfinished (defined with it, below).
static void end_unfinished_stream(RunStream::Impl& stream) noexcept;

void Hdf5Writer::State::abandon() noexcept {
  State& s = *this;
  if (s.spent) return;
  if (s.stream) end_unfinished_stream(*s.stream);
  s.spent = true;
  try {
    const QuietHdf5 quiet;
    if (s.file.valid()) {
      try {
        std::string message = kAbandoned;
        if (s.first_failure) message += "; earlier failure: " + *s.first_failure;
        set_string_attribute(s.file.get(), s.root, kStatus, kFailed);
        set_string_attribute(s.file.get(), s.root, kFailureMessage, message);
      } catch (...) {
        // The labels could not be changed; closing and renaming still keep
        // the data and the ".failed.h5" name still tells the truth.
      }
      s.file.close(s.root, "cannot close file");
    }
  } catch (...) {
    s.close_failed = true;
  }
  if (s.close_failed) {
    s.output.discard();  // what HDF5 could not write is not worth a name
    return;
  }
  fs::path failed_path = s.final_path;
  failed_path += ".failed.h5";
  try {
    // Never replaces a non-regular file; if the rename fails the data
    // stays under the temporary name (see OutputFile::commit_as).
    s.output.commit_as(failed_path);
  } catch (...) {
    // Nothing more can be done from a destructor.
  }
}

Hdf5Writer::Hdf5Writer(std::unique_ptr<State> state) : state_(std::move(state)) {}
Hdf5Writer::Hdf5Writer(Hdf5Writer&&) noexcept = default;

Hdf5Writer& Hdf5Writer::operator=(Hdf5Writer&& other) noexcept {
  if (this != &other) {
    if (state_) state_->abandon();
    state_ = std::move(other.state_);
  }
  return *this;
}

Hdf5Writer::~Hdf5Writer() {
  if (state_) state_->abandon();
}

Hdf5Writer::State& Hdf5Writer::live(std::string_view operation) {
  if (!state_) throw Hdf5Error("Hdf5Writer::" + std::string(operation) + ": the writer was moved from");
  if (state_->spent)
    refuse(state_->root, "Hdf5Writer::" + std::string(operation) + ": the file is already finished");
  if (state_->stream)
    refuse(state_->root, "Hdf5Writer::" + std::string(operation) + ": the streamed run '" +
                             state_->stream_path + "' is still open (RunStream::finish first)");
  return *state_;
}

Hdf5Writer Hdf5Writer::create(const fs::path& final_path, const FileHeader& header) {
  const QuietHdf5 quiet;
  const std::string final_name = final_path.string();
  const std::string cannot = "cannot create HDF5 file '" + final_name + "': ";
  if (final_path.empty() || !final_path.has_filename()) throw Hdf5Error(cannot + "the path names no file");
  const fs::path directory = final_path.parent_path().empty() ? fs::path(".") : final_path.parent_path();
  std::error_code ec;
  if (!fs::is_directory(directory, ec))
    throw Hdf5Error(cannot + "directory '" + directory.string() + "' does not exist or is not a directory");
  if (::access(directory.c_str(), W_OK | X_OK) != 0)
    throw Hdf5Error(cannot + "directory '" + directory.string() + "' is not writable: " + std::strerror(errno));
  validate_header(header, Place{final_name, "/"});

  auto state = std::make_unique<State>();
  state->final_path = final_path;
  try {
    // Every failure to create is a run-time failure (OutputError: see
    // OutputFile::create), reported as this writer's Hdf5Error.
    state->output = OutputFile::create(final_path);
  } catch (const OutputError& e) {
    throw Hdf5Error(cannot + e.what());
  }
  // Messages name the file the user asked for, and where it is being written.
  state->root = Place{final_name + "', being written as '" + state->output.temporary_path().string(), "/"};
  const Place& root = state->root;

  Handle fapl = temporary_file_access_plist(root);
  // TRUNC: the temporary exists (empty, created by OutputFile).
  const hid_t file = H5Fcreate(state->output.temporary_path().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get());
  if (file < 0) fail(root, cannot + "creating the temporary file failed (is the directory writable?)");
  state->file = Handle(file, H5Fclose);
  try {
    set_string_attribute(file, root, "smasim_version", header.smasim_version);
    set_string_attribute(file, root, "git_revision", header.git_revision);
    set_string_attribute(file, root, "scenario", header.scenario_text);
    set_string_attribute(file, root, "created", iso8601_utc_now());
    set_string_attribute(file, root, kStatus, kIncomplete);
    for (const auto& [key, value] : header.attributes) set_string_attribute(file, root, key, value);
    for (const auto& [key, value] : header.numeric_attributes) set_double_attribute(file, root, key, value);
    write_inputs(file, root, header.inputs);
  } catch (...) {
    // Nothing was computed yet: leave no file behind.
    state->file = Handle();
    state->output.discard();
    state->spent = true;
    throw;
  }
  return Hdf5Writer(std::move(state));
}

void Hdf5Writer::write_run(const RunRecord& run) {
  write_run_keeping_file_status(run);
  State& s = live("write_run");
  const std::string path = join(split_run_path(run.path, s.root.file));
  if (run.failed && !s.first_failure) s.first_failure = path + ": " + run.failure_message;
}

void Hdf5Writer::write_columns(std::string_view group_path, const std::vector<Channel>& numeric,
                               const std::vector<TextColumn>& text,
                               const std::map<std::string, std::string>& attributes) {
  const QuietHdf5 quiet;
  State& s = live("write_columns");
  const std::vector<std::string> parts = split_run_path(group_path, s.root.file);
  Place p{s.root.file, "/"};
  Handle group = open_group(s.file.get(), "/", p);
  for (const std::string& part : parts) {
    const bool exists = link_exists(group.get(), part, p);
    p = p.at(part);
    if (exists && object_type(group.get(), part, p) != H5I_GROUP) refuse(p, "is not a group");
    group = exists ? open_group(group.get(), part, p) : create_group(group.get(), part, p);
  }
  std::set<std::string> names;
  const auto check_name = [&](const std::string& name) {
    if (name.empty() || name.find('/') != std::string::npos || !valid_member_name(name))
      refuse(p, "column name '" + name + "' is empty, holds '/' or is '.' or '..'");
    if (!names.insert(name).second || link_exists(group.get(), name, p)) refuse(p.at(name), "exists already");
  };
  for (const Channel& c : numeric) check_name(c.name);
  for (const TextColumn& c : text) {
    check_name(c.name);
    for (const std::string& v : c.values) require_text(v, p.at(c.name), "a value");
  }
  for (const Channel& c : numeric) write_channel(group.get(), p, c);
  for (const TextColumn& c : text) {
    const Place cp = p.at(c.name);
    Handle type = vlen_string_type(cp);
    const hsize_t length = c.values.size();
    Handle space = own(H5Screate_simple(1, &length, nullptr), H5Sclose, cp, "cannot create dataspace");
    Handle dataset = own(H5Dcreate2(group.get(), c.name.c_str(), type.get(), space.get(), H5P_DEFAULT,
                                    H5P_DEFAULT, H5P_DEFAULT),
                         H5Dclose, cp, "cannot create dataset");
    std::vector<const char*> data;
    data.reserve(c.values.size());
    for (const std::string& v : c.values) data.push_back(v.c_str());
    if (length > 0)
      check(H5Dwrite(dataset.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()), cp,
            "cannot write dataset");
    dataset.close(cp, "cannot close dataset");
  }
  for (const auto& [key, value] : attributes) set_string_attribute(group.get(), p, key, value);
  group.close(p, "cannot close group");
}

void Hdf5Writer::write_run_keeping_file_status(const RunRecord& run) {
  const QuietHdf5 quiet;
  State& s = live("write_run");
  const std::vector<std::string> parts = split_run_path(run.path, s.root.file);
  const std::string path = join(parts);
  const Place p = s.root.at(path);
  validate_run(run, p);
  require_free_run_path(s.file.get(), parts, p);

  Handle group = create_run_group(s.file.get(), parts, p);
  try {
    // "incomplete" until the last write: a crash in between leaves a group
    // that says it is unfinished.
    set_string_attribute(group.get(), p, kStatus, kIncomplete);
    for (const Channel& c : run.channels) write_channel(group.get(), p, c);
    write_run_rest(group, p, run);
  } catch (const std::exception& e) {
    s.note_write_failure(group, p, path, e);
    throw;
  }
}

void Hdf5Writer::State::note_write_failure(const Handle& group, const Place& p, const std::string& path,
                                           const std::exception& e) noexcept {
  try {
    if (!first_failure) first_failure = path + ": writing the run failed: " + e.what();
    if (group.valid()) {
      set_string_attribute(group.get(), p, kFailureMessage, std::string("writing the run failed: ") + e.what());
      set_string_attribute(group.get(), p, kStatus, kFailed);
    }
  } catch (...) {
    // Best effort: the group still says "incomplete", which is true.
  }
}

// ---------------------------------------------------------- run streams ---

struct RunStream::Impl {
  struct Table {
    std::vector<ChannelSpec> specs;
    std::vector<std::vector<double>> buffers;  ///< one per channel, at most a chunk
    std::vector<Handle> datasets;              ///< once created
    std::size_t rows = 0;                      ///< appended
    std::size_t written = 0;                   ///< of them in the file
  };

  Hdf5Writer::State* writer = nullptr;  ///< null once finished or ended
  std::string path;
  Place p;
  Handle group;
  bool keep_file_status = false;
  bool created = false;  ///< the datasets exist (a chunk was written)
  /// A write failed: the tables may be out of step, so nothing more is
  /// written (the group says failed; end_unfinished keeps what is there).
  bool broken = false;
  std::vector<Table> tables;

  Table& table_at(std::size_t index, std::string_view operation) {
    if (!writer) refuse(p, "RunStream::" + std::string(operation) + ": the run is already finished");
    if (broken) refuse(p, "RunStream::" + std::string(operation) + ": an earlier write of this run failed");
    if (index >= tables.size())
      refuse(p, "RunStream::" + std::string(operation) + ": no table " + std::to_string(index) + " (the run has " +
                    std::to_string(tables.size()) + ")");
    return tables[index];
  }

  /// Every table's datasets, in begin_run's order, extensible and chunked
  /// as write_channel makes them (a chunk of kChannelChunkElements).
  void create_datasets() {
    for (Table& table : tables) {
      for (const ChannelSpec& spec : table.specs) {
        const Place cp = p.at(spec.name);
        const hsize_t length = 0, max_length = H5S_UNLIMITED, chunk = kChannelChunkElements;
        Handle space = own(H5Screate_simple(1, &length, &max_length), H5Sclose, cp, "cannot create dataspace");
        Handle dcpl = own(H5Pcreate(H5P_DATASET_CREATE), H5Pclose, cp, "cannot create a dataset-creation list");
        check(H5Pset_chunk(dcpl.get(), 1, &chunk), cp, "cannot set chunking");
        check(H5Pset_shuffle(dcpl.get()), cp, "cannot set the shuffle filter");
        check(H5Pset_deflate(dcpl.get(), kChannelDeflateLevel), cp, "cannot set deflate compression");
        // No chunk cache: every chunk is written once, whole (the last one
        // at finish), so caching would only hold up to 1 MiB per dataset
        // (HDF5's default) of chunks already written, memory that grows
        // with the run up to that bound.
        Handle dapl = own(H5Pcreate(H5P_DATASET_ACCESS), H5Pclose, cp, "cannot create a dataset-access list");
        check(H5Pset_chunk_cache(dapl.get(), H5D_CHUNK_CACHE_NSLOTS_DEFAULT, 0, H5D_CHUNK_CACHE_W0_DEFAULT), cp,
              "cannot turn the chunk cache off");
        Handle dataset = own(H5Dcreate2(group.get(), spec.name.c_str(), H5T_IEEE_F64LE, space.get(), H5P_DEFAULT,
                                        dcpl.get(), dapl.get()),
                             H5Dclose, cp, "cannot create dataset");
        set_string_attribute(dataset.get(), cp, kUnits, spec.units);
        table.datasets.push_back(std::move(dataset));
      }
    }
    created = true;
  }

  /// Appends the buffered rows of `table` to its datasets.
  void write_buffered(Table& table) {
    const std::size_t n = table.buffers.empty() ? 0 : table.buffers.front().size();
    if (n == 0) return;
    if (!created) create_datasets();
    const hsize_t start = table.written, count = n, extent = table.written + n;
    for (std::size_t c = 0; c < table.specs.size(); ++c) {
      const Place cp = p.at(table.specs[c].name);
      const hid_t dataset = table.datasets[c].get();
      check(H5Dset_extent(dataset, &extent), cp, "cannot extend dataset");
      Handle file_space = own(H5Dget_space(dataset), H5Sclose, cp, "cannot get dataspace");
      check(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, &start, nullptr, &count, nullptr), cp,
            "cannot select the rows to write");
      Handle memory_space = own(H5Screate_simple(1, &count, nullptr), H5Sclose, cp, "cannot create dataspace");
      check(H5Dwrite(dataset, H5T_NATIVE_DOUBLE, memory_space.get(), file_space.get(), H5P_DEFAULT,
                     table.buffers[c].data()),
            cp, "cannot write dataset");
      table.buffers[c].clear();
    }
    table.written += n;
  }

  /// The channels as write_run leaves them: written, closed, and an empty
  /// table's channels that are not kept when empty absent.
  void write_channels() {
    if (!created) {
      // A short run: exactly write_run's datasets (one chunk of their length).
      for (Table& table : tables)
        for (std::size_t c = 0; c < table.specs.size(); ++c) {
          const ChannelSpec& spec = table.specs[c];
          if (table.rows == 0 && !spec.kept_when_empty) continue;
          write_channel(group.get(), p, Channel{spec.name, spec.units, std::move(table.buffers[c])});
        }
      return;
    }
    for (Table& table : tables) {
      write_buffered(table);
      for (std::size_t c = 0; c < table.specs.size(); ++c) {
        const Place cp = p.at(table.specs[c].name);
        table.datasets[c].close(cp, "cannot close dataset");
        if (table.rows == 0 && !table.specs[c].kept_when_empty)
          check(H5Ldelete(group.get(), table.specs[c].name.c_str(), H5P_DEFAULT), cp, "cannot remove empty dataset");
      }
    }
  }

  void failed(const std::exception& e) noexcept {
    broken = true;
    if (writer) writer->note_write_failure(group, p, path, e);
  }

  void detach() noexcept {
    if (writer) writer->stream = nullptr;
    writer = nullptr;
  }

  /// Without finish(): keep the rows, say the run did not finish. Never throws.
  void end_unfinished() noexcept {
    if (!writer) return;
    const QuietHdf5 quiet;
    try {
      if (writer->file.valid() && group.valid() && !broken) {
        for (Table& table : tables) write_buffered(table);
        set_string_attribute(group.get(), p, kFailureMessage, kRunDidNotFinish);
        set_string_attribute(group.get(), p, kStatus, kFailed);
      }
    } catch (...) {
      // Best effort: the group says "incomplete" (or failed), which is true.
    }
    try {
      if (!writer->first_failure) writer->first_failure = path + ": " + kRunDidNotFinish;
    } catch (...) {
    }
    for (Table& table : tables) table.datasets.clear();
    group = Handle();
    detach();
  }
};

static void end_unfinished_stream(RunStream::Impl& stream) noexcept { stream.end_unfinished(); }

RunStream::RunStream(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
RunStream::RunStream(RunStream&&) noexcept = default;
RunStream::~RunStream() {
  if (impl_) impl_->end_unfinished();
}

RunStream Hdf5Writer::begin_run(std::string_view run_path, std::vector<std::vector<ChannelSpec>> tables,
                                bool keep_file_status) {
  const QuietHdf5 quiet;
  State& s = live("begin_run");
  const std::vector<std::string> parts = split_run_path(run_path, s.root.file);
  auto impl = std::make_unique<RunStream::Impl>();
  impl->path = join(parts);
  impl->p = s.root.at(impl->path);
  impl->keep_file_status = keep_file_status;
  RunRecord names;  // the channel rules of write_run, on every table's names
  for (std::vector<ChannelSpec>& specs : tables) {
    for (const ChannelSpec& spec : specs) names.channels.push_back({spec.name, spec.units, {}});
    RunStream::Impl::Table table;
    table.buffers.resize(specs.size());
    for (auto& buffer : table.buffers) buffer.reserve(kChannelChunkElements);
    table.specs = std::move(specs);
    impl->tables.push_back(std::move(table));
  }
  validate_run(names, impl->p);
  require_free_run_path(s.file.get(), parts, impl->p);
  impl->group = create_run_group(s.file.get(), parts, impl->p);
  try {
    set_string_attribute(impl->group.get(), impl->p, kStatus, kIncomplete);
  } catch (const std::exception& e) {
    s.note_write_failure(impl->group, impl->p, impl->path, e);
    throw;
  }
  impl->writer = &s;
  s.stream = impl.get();
  s.stream_path = impl->path;
  return RunStream(std::move(impl));
}

void RunStream::append(std::size_t table_index, std::span<const double> row) {
  if (!impl_) throw Hdf5Error("RunStream::append: the stream was moved from");
  const QuietHdf5 quiet;
  Impl::Table& table = impl_->table_at(table_index, "append");
  if (row.size() != table.specs.size())
    refuse(impl_->p, "RunStream::append: a row of table " + std::to_string(table_index) + " has " +
                         std::to_string(table.specs.size()) + " values, got " + std::to_string(row.size()));
  // The whole row or none (as SimulationResult::append): a push_back that
  // throws mid-row takes back the values before it, so that the buffers
  // written at an abandonment stay of equal length.
  std::size_t c = 0;
  try {
    for (; c < row.size(); ++c) table.buffers[c].push_back(row[c]);
  } catch (...) {
    while (c-- > 0) table.buffers[c].pop_back();
    throw;
  }
  ++table.rows;
  if (table.rows - table.written < kChannelChunkElements) return;
  try {
    impl_->write_buffered(table);
  } catch (const std::exception& e) {
    impl_->failed(e);
    throw;
  }
}

std::size_t RunStream::rows(std::size_t table) const {
  if (!impl_ || table >= impl_->tables.size()) return 0;
  return impl_->tables[table].rows;
}

std::size_t RunStream::buffered_rows(std::size_t table) const {
  if (!impl_ || table >= impl_->tables.size()) return 0;
  const Impl::Table& t = impl_->tables[table];
  return t.buffers.empty() ? 0 : t.buffers.front().size();
}

void RunStream::finish(const RunRecord& rest) {
  if (!impl_) throw Hdf5Error("RunStream::finish: the stream was moved from");
  const QuietHdf5 quiet;
  Impl& s = *impl_;
  if (!s.writer) refuse(s.p, "RunStream::finish: the run is already finished");
  if (s.broken) refuse(s.p, "RunStream::finish: an earlier write of this run failed");
  if (!rest.channels.empty()) refuse(s.p, "RunStream::finish: the channels are streamed, the rest has none");
  if (!rest.path.empty() && join(split_run_path(rest.path, s.p.file)) != s.path)
    refuse(s.p, "RunStream::finish: the rest is of run '" + rest.path + "'");
  validate_run(rest, s.p);
  try {
    s.write_channels();
    write_run_rest(s.group, s.p, rest);
  } catch (const std::exception& e) {
    s.failed(e);
    for (Impl::Table& table : s.tables) table.datasets.clear();
    s.group = Handle();
    s.detach();
    throw;
  }
  if (rest.failed && !s.keep_file_status && !s.writer->first_failure)
    s.writer->first_failure = s.path + ": " + rest.failure_message;
  s.detach();
}

void Hdf5Writer::flush() {
  const QuietHdf5 quiet;
  State& s = live("flush");
  check(H5Fflush(s.file.get(), H5F_SCOPE_GLOBAL), s.root, "cannot flush file");
}

void Hdf5Writer::finish() {
  const QuietHdf5 quiet;
  State& s = live("finish");
  if (s.first_failure) {
    set_string_attribute(s.file.get(), s.root, kFailureMessage, *s.first_failure);
    set_string_attribute(s.file.get(), s.root, kStatus, kFailed);
  } else {
    set_string_attribute(s.file.get(), s.root, kStatus, kComplete);
  }
  check(H5Fflush(s.file.get(), H5F_SCOPE_GLOBAL), s.root, "cannot flush file");
  try {
    s.file.close(s.root, "cannot close file");
  } catch (...) {
    s.close_failed = true;  // the destructor removes the unreadable temporary
    throw;
  }
  // Sync, then rename (OutputFile::commit): if either fails, the data may
  // not be on disk, the temporary is removed and nothing is at the final path.
  s.spent = true;
  try {
    s.output.commit();
  } catch (const OutputError& e) {
    throw Hdf5Error(std::string("cannot finish HDF5 file '") + s.final_path.string() + "': " + e.what());
  }
}

const fs::path& Hdf5Writer::final_path() const {
  if (!state_) throw Hdf5Error("Hdf5Writer::final_path: the writer was moved from");
  return state_->final_path;
}

const fs::path& Hdf5Writer::temporary_path() const {
  if (!state_) throw Hdf5Error("Hdf5Writer::temporary_path: the writer was moved from");
  return state_->output.temporary_path();
}

// ---------------------------------------------------------------- reader ---

struct Hdf5Reader::State {
  fs::path path;
  Place root;
  Handle file;
};

Hdf5Reader::Hdf5Reader(const fs::path& path) : state_(std::make_unique<State>()) {
  const QuietHdf5 quiet;
  state_->path = path;
  state_->root = Place{path.string(), "/"};
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) refuse(state_->root, "cannot open: no such file");
  Handle fapl = file_access_plist(state_->root);
  state_->file = own(H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl.get()), H5Fclose, state_->root,
                     "cannot open as an HDF5 file");
}

Hdf5Reader::Hdf5Reader(Hdf5Reader&&) noexcept = default;
Hdf5Reader& Hdf5Reader::operator=(Hdf5Reader&&) noexcept = default;

Hdf5Reader::~Hdf5Reader() {
  const QuietHdf5 quiet;
  state_.reset();  // read-only: closing cannot lose data, so its result does not matter
}

const Hdf5Reader::State& Hdf5Reader::state() const {
  if (!state_) throw Hdf5Error("Hdf5Reader: the reader was moved from");
  return *state_;
}

const fs::path& Hdf5Reader::path() const { return state().path; }

FileHeader Hdf5Reader::header() const {
  const State& s = state();
  const QuietHdf5 quiet;
  const Place& p = s.root;
  Handle root = open_group(s.file.get(), "/", p);
  FileHeader h;
  h.smasim_version = read_string_attribute(root.get(), p, "smasim_version").value_or("");
  h.git_revision = read_string_attribute(root.get(), p, "git_revision").value_or("");
  h.scenario_text = read_string_attribute(root.get(), p, "scenario").value_or("");
  h.attributes = read_string_attributes(
      root.get(), p,
      {"smasim_version", "git_revision", "scenario", "created", kStatus, kFailureMessage});
  h.numeric_attributes = read_double_attributes(root.get(), p, {});
  h.inputs = read_inputs(s.file.get(), p);
  return h;
}

std::optional<std::string> Hdf5Reader::file_attribute(std::string_view name) const {
  const State& s = state();
  const QuietHdf5 quiet;
  const Place& p = s.root;
  Handle root = open_group(s.file.get(), "/", p);
  return read_string_attribute(root.get(), p, std::string(name));
}

std::string Hdf5Reader::status() const {
  const State& s = state();
  auto status = file_attribute(kStatus);
  if (!status) refuse(s.root, "has no string attribute 'status': not a smasim study file");
  return *status;
}

std::vector<std::string> Hdf5Reader::runs() const {
  const State& s = state();
  const QuietHdf5 quiet;
  const Place& p = s.root;
  std::vector<std::string> links;
  // H5Lvisit visits every object once, even with several links to it.
  check(H5Lvisit(s.file.get(), H5_INDEX_NAME, H5_ITER_INC, collect_hard_link, &links), p,
        "cannot walk the file's groups");
  std::vector<std::string> runs;
  for (const std::string& link : links) {
    const Place lp = p.at(link);
    if (object_type(s.file.get(), link, lp) != H5I_GROUP) continue;
    Handle group = open_group(s.file.get(), link, lp);
    if (check_tri(H5Aexists(group.get(), kStatus), lp, "cannot look up attribute 'status'"))
      runs.push_back(link);
  }
  std::sort(runs.begin(), runs.end());
  return runs;
}

std::pair<std::vector<Channel>, std::vector<TextColumn>> Hdf5Reader::columns(std::string_view group_path) const {
  const State& s = state();
  const QuietHdf5 quiet;
  const std::string path = join(split_run_path(group_path, s.root.file));
  const Place p = s.root.at(path);
  Handle group = open_group(s.file.get(), path, p);
  std::pair<std::vector<Channel>, std::vector<TextColumn>> out;
  for (const std::string& member : member_names(group.get(), p)) {
    const Place mp = p.at(member);
    if (object_type(group.get(), member, mp) != H5I_DATASET) continue;
    if (auto channel = read_channel(group.get(), member, mp)) {
      out.first.push_back(std::move(*channel));
      continue;
    }
    Handle dataset = own(H5Dopen2(group.get(), member.c_str(), H5P_DEFAULT), H5Dclose, mp, "cannot open dataset");
    Handle type = own(H5Dget_type(dataset.get()), H5Tclose, mp, "cannot get the dataset's type");
    if (H5Tget_class(type.get()) != H5T_STRING || !check_tri(H5Tis_variable_str(type.get()), mp, "cannot inspect"))
      continue;
    Handle space = own(H5Dget_space(dataset.get()), H5Sclose, mp, "cannot get dataspace");
    if (H5Sget_simple_extent_ndims(space.get()) != 1) continue;
    hsize_t length = 0;
    if (H5Sget_simple_extent_dims(space.get(), &length, nullptr) < 0) fail(mp, "cannot get the dataset's length");
    std::vector<char*> data(length, nullptr);
    Handle memtype = vlen_string_type(mp);
    if (length > 0)
      check(H5Dread(dataset.get(), memtype.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()), mp,
            "cannot read dataset");
    TextColumn c{member, {}};
    for (char* v : data) {
      c.values.emplace_back(v ? v : "");
      if (v) (void)H5free_memory(v);
    }
    out.second.push_back(std::move(c));
  }
  return out;
}

RunRecord Hdf5Reader::run(std::string_view run_path) const {
  const State& s = state();
  const QuietHdf5 quiet;
  const std::vector<std::string> parts = split_run_path(run_path, s.root.file);
  RunRecord r;
  r.path = join(parts);
  const Place p = s.root.at(r.path);
  {
    // Walk down so a missing run is reported as such, not as HDF5's stack.
    Place walk = s.root;
    Handle parent = open_group(s.file.get(), "/", walk);
    for (const std::string& part : parts) {
      if (!link_exists(parent.get(), part, walk)) refuse(p, "no such run in the file");
      walk = walk.at(part);
      if (object_type(parent.get(), part, walk) != H5I_GROUP) refuse(p, "is not a group, so not a run");
      parent = open_group(parent.get(), part, walk);
    }
  }
  Handle group = open_group(s.file.get(), r.path, p);
  const auto status = read_string_attribute(group.get(), p, kStatus);
  if (!status) refuse(p, "has no string attribute 'status': not a run");
  const auto message = read_string_attribute(group.get(), p, kFailureMessage);
  r.failed = *status != kComplete;
  if (*status == kFailed) {
    r.failure_message = message.value_or("");
  } else if (r.failed) {
    r.failure_message = "run status is '" + *status + "' (writing stopped before the run was complete)";
    if (message) r.failure_message += ": " + *message;
  }
  r.attributes = read_string_attributes(group.get(), p, {kStatus, kFailureMessage});

  for (const std::string& member : member_names(group.get(), p)) {
    if (member == kEvents) continue;
    const Place mp = p.at(member);
    if (object_type(group.get(), member, mp) != H5I_DATASET) continue;  // stats, metrics, nested runs
    if (auto channel = read_channel(group.get(), member, mp)) r.channels.push_back(std::move(*channel));
  }
  r.events = read_events(group.get(), p);
  r.stats = read_scalars(group.get(), p, kStats);
  r.metrics = read_scalars(group.get(), p, kMetrics);
  return r;
}

// ------------------------------------------------------- free functions ---

FileHeader read_header(const fs::path& path) { return Hdf5Reader(path).header(); }
std::string read_file_status(const fs::path& path) { return Hdf5Reader(path).status(); }
std::optional<std::string> read_file_attribute(const fs::path& path, std::string_view name) {
  return Hdf5Reader(path).file_attribute(name);
}
std::vector<std::string> list_runs(const fs::path& path) { return Hdf5Reader(path).runs(); }
RunRecord read_run(const fs::path& path, std::string_view run_path) {
  return Hdf5Reader(path).run(run_path);
}

}  // namespace smasim::io
