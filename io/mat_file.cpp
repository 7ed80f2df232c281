#include "io/mat_file.h"

#include <hdf5.h>
#include <matio.h>

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <system_error>

#include "io/hdf5_quiet.h"

namespace smasim::io {
namespace {

/// libmatio reports problems by printing them; smasim reports them as
/// InputError with the file and the path, so the library's log is silenced.
void silent_matio_log(int /*log_level*/, char* /*message*/) {}

/// Struct nesting deeper than this is refused by list_contents() (a
/// Simulink log is 2 deep; the limit only bounds recursion on odd files).
constexpr int kMaxListDepth = 32;

/// One variable's data above this are refused before libmatio allocates
/// them (a 1 kHz log of one signal over an hour is 29 MB).
constexpr std::uint64_t kMaxMatVariableBytes = std::uint64_t{1} << 30;

struct VarFree {
  void operator()(matvar_t* v) const { Mat_VarFree(v); }
};
using OwnedVar = std::unique_ptr<matvar_t, VarFree>;

std::string_view class_name(const matvar_t& v) {
  if (v.isLogical) return "logical";
  switch (v.class_type) {
    case MAT_C_EMPTY: return "empty";
    case MAT_C_CELL: return "cell";
    case MAT_C_STRUCT: return "struct";
    case MAT_C_OBJECT: return "object";
    case MAT_C_CHAR: return "char";
    case MAT_C_SPARSE: return "sparse";
    case MAT_C_DOUBLE: return "double";
    case MAT_C_SINGLE: return "single";
    case MAT_C_INT8: return "int8";
    case MAT_C_UINT8: return "uint8";
    case MAT_C_INT16: return "int16";
    case MAT_C_UINT16: return "uint16";
    case MAT_C_INT32: return "int32";
    case MAT_C_UINT32: return "uint32";
    case MAT_C_INT64: return "int64";
    case MAT_C_UINT64: return "uint64";
    case MAT_C_FUNCTION: return "function handle";
    case MAT_C_OPAQUE: return "opaque object";
  }
  return "unknown class";
}

bool is_numeric_class(matio_classes c) {
  switch (c) {
    case MAT_C_DOUBLE: case MAT_C_SINGLE: case MAT_C_INT8: case MAT_C_UINT8:
    case MAT_C_INT16: case MAT_C_UINT16: case MAT_C_INT32: case MAT_C_UINT32:
    case MAT_C_INT64: case MAT_C_UINT64:
      return true;
    default:
      return false;
  }
}

/// Number of elements; nullopt on overflow (a corrupt header).
std::optional<std::size_t> element_count(const matvar_t& v) {
  if (v.rank < 0 || (v.rank > 0 && v.dims == nullptr)) return std::nullopt;
  std::size_t n = 1;
  for (int i = 0; i < v.rank; ++i) {
    const std::size_t d = v.dims[i];
    if (d != 0 && n > std::numeric_limits<std::size_t>::max() / d) return std::nullopt;
    n *= d;
  }
  return n;
}

MatEntry make_entry(const matvar_t& v, std::string path) {
  MatEntry e;
  e.path = std::move(path);
  e.class_name = std::string(class_name(v));
  if (v.dims != nullptr)
    for (int i = 0; i < v.rank; ++i) e.dims.push_back(v.dims[i]);
  e.complex = v.isComplex != 0;
  return e;
}

/// One step of a field path: a field name and an optional 1-based index.
struct PathStep {
  std::string name;
  std::optional<std::size_t> index_1based;
};

/// Parses a field path (syntax checked by check_field_path first).
std::vector<PathStep> parse_field_path(std::string_view path) {
  std::vector<PathStep> steps;
  std::size_t i = 0;
  while (i < path.size()) {
    PathStep s;
    while (i < path.size() && path[i] != '.' && path[i] != '(') s.name += path[i++];
    if (i < path.size() && path[i] == '(') {
      ++i;
      std::size_t k = 0;
      while (i < path.size() && path[i] != ')') k = 10 * k + static_cast<std::size_t>(path[i++] - '0');
      ++i;  // ')'
      s.index_1based = k;
    }
    if (i < path.size() && path[i] == '.') ++i;
    steps.push_back(std::move(s));
  }
  return steps;
}

std::string list_names(const std::vector<std::string>& names) {
  if (names.empty()) return "(none)";
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

std::vector<std::string> field_names(matvar_t& v) {
  std::vector<std::string> out;
  const unsigned n = Mat_VarGetNumberOfFields(&v);
  char* const* names = Mat_VarGetStructFieldnames(&v);
  for (unsigned i = 0; names != nullptr && i < n; ++i)
    if (names[i] != nullptr) out.emplace_back(names[i]);
  return out;
}

/// The first bytes of a file that is not a MAT file, for the message.
std::string file_start(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  char buf[40] = {};
  in.read(buf, sizeof buf);
  const auto n = static_cast<std::size_t>(in.gcount());
  std::string s;
  for (std::size_t i = 0; i < n; ++i) {
    const auto c = static_cast<unsigned char>(buf[i]);
    s += (c >= 0x20 && c < 0x7f) ? static_cast<char>(c) : '.';
  }
  return s;
}

std::uint32_t read_u32(const unsigned char* p, bool swap) {
  std::uint32_t v = 0;
  std::memcpy(&v, p, 4);
  if (swap) v = (v >> 24) | ((v >> 8) & 0xff00u) | ((v << 8) & 0xff0000u) | (v << 24);
  return v;
}

/// libmatio reads a level-5 file whose data end early without a word (the
/// missing values come back as zeros), so the top-level elements are
/// walked here first, tag by tag (8 bytes each, seeking past the data):
/// each tag's byte count must fit in the file. nullopt if they do, else
/// what is wrong. (Compressed elements, MATLAB's default, are checked the
/// same way: a complete element inflates completely.)
std::optional<std::string> check_v5_elements(const std::filesystem::path& path, std::uint64_t size) {
  constexpr std::uint64_t kHeader = 128;
  if (size < kHeader) return "a level-5 header is 128 bytes, the file has " + std::to_string(size);
  std::ifstream in(path, std::ios::binary);
  char endian[2] = {};
  in.seekg(126);
  in.read(endian, 2);
  // Bytes 126-127 are "IM" when written in this machine's byte order.
  const bool swap = !(endian[0] == 'I' && endian[1] == 'M');
  std::uint64_t offset = kHeader;
  std::size_t element = 0;
  while (size - offset >= 8) {
    ++element;
    unsigned char tag[8];
    in.seekg(static_cast<std::streamoff>(offset));
    in.read(reinterpret_cast<char*>(tag), 8);
    if (!in) return "element " + std::to_string(element) + " at byte " + std::to_string(offset) + " cannot be read";
    const std::uint32_t type = read_u32(tag, swap);
    const std::uint64_t nbytes = read_u32(tag + 4, swap);
    if ((type >> 16) != 0)  // a "small data element" cannot be a top-level variable
      return "element " + std::to_string(element) + " at byte " + std::to_string(offset) +
             " has a malformed tag";
    const std::uint64_t end = offset + 8 + nbytes;
    if (end > size)
      return "element " + std::to_string(element) + " at byte " + std::to_string(offset) + " declares " +
             std::to_string(nbytes) + " bytes, but the file ends at byte " + std::to_string(size) +
             " (truncated?)";
    offset = end;
  }
  return std::nullopt;
}

/// The same for a v4 file: 20-byte headers (type MOPT, rows, columns,
/// imaginary flag, name length), the name, then the data.
std::optional<std::string> check_v4_elements(const std::string& bytes) {
  if (bytes.empty()) return "the file is empty";
  std::size_t offset = 0;
  std::size_t element = 0;
  const auto* data = reinterpret_cast<const unsigned char*>(bytes.data());
  while (offset < bytes.size()) {
    ++element;
    if (bytes.size() - offset < 20)
      return "variable " + std::to_string(element) + " at byte " + std::to_string(offset) +
             ": its 20-byte header is cut off (truncated?)";
    std::uint32_t type = read_u32(data + offset, false);
    const bool swap = type > 9999;  // M = 1 (big-endian) read on a little-endian machine
    if (swap) type = read_u32(data + offset, true);
    const std::uint64_t rows = read_u32(data + offset + 4, swap);
    const std::uint64_t cols = read_u32(data + offset + 8, swap);
    const std::uint64_t imag = read_u32(data + offset + 12, swap);
    const std::uint64_t namelen = read_u32(data + offset + 16, swap);
    static constexpr std::uint64_t kSize[] = {8, 4, 4, 2, 2, 1};
    const std::uint32_t precision = (type / 10) % 10;
    if (precision > 5 || imag > 1)
      return "variable " + std::to_string(element) + " at byte " + std::to_string(offset) + " has a malformed header";
    const std::uint64_t end = offset + 20 + namelen + rows * cols * kSize[precision] * (imag + 1);
    if (rows > (1u << 31) || cols > (1u << 31) || end > bytes.size())
      return "variable " + std::to_string(element) + " at byte " + std::to_string(offset) +
             " needs more bytes than the file has (truncated?)";
    offset = static_cast<std::size_t>(end);
  }
  return std::nullopt;
}

template <typename T>
void append_converted(const void* data, std::size_t n, std::vector<double>& out) {
  const T* p = static_cast<const T*>(data);
  for (std::size_t i = 0; i < n; ++i) out.push_back(static_cast<double>(p[i]));
}

}  // namespace

namespace {

/// Bytes of data a variable's header declares (structs and cells summed
/// over their members), saturating.
std::uint64_t declared_bytes(matvar_t& v, int depth) {
  constexpr std::uint64_t kSaturated = std::numeric_limits<std::uint64_t>::max() / 4;
  const auto n = element_count(v);
  if (!n || *n > kSaturated) return kSaturated;
  if (depth > kMaxListDepth) return 0;
  std::uint64_t total = 0;
  auto add = [&](std::uint64_t b) { total = std::min(kSaturated, total + b); };
  if (v.class_type == MAT_C_STRUCT) {
    const unsigned fields = Mat_VarGetNumberOfFields(&v);
    if (v.data == nullptr) return 0;
    for (std::size_t k = 0; k < *n && total < kSaturated; ++k)
      for (unsigned f = 0; f < fields; ++f)
        if (matvar_t* m = Mat_VarGetStructFieldByIndex(&v, f, k)) add(declared_bytes(*m, depth + 1));
  } else if (v.class_type == MAT_C_CELL) {
    if (v.data == nullptr) return 0;
    for (std::size_t k = 0; k < *n && total < kSaturated; ++k)
      if (matvar_t* m = Mat_VarGetCell(&v, static_cast<int>(std::min<std::size_t>(k, INT32_MAX))))
        add(declared_bytes(*m, depth + 1));
  } else if (v.class_type != MAT_C_SPARSE) {
    const std::uint64_t size = Mat_SizeOfClass(v.class_type) * (v.isComplex ? 2u : 1u);
    if (size != 0 && *n > kSaturated / size) return kSaturated;
    add(*n * size);
  }
  return total;
}

}  // namespace

std::string_view to_string(MatVersion v) {
  switch (v) {
    case MatVersion::v4: return "v4";
    case MatVersion::v5: return "v5";
    case MatVersion::v73: return "v7.3";
  }
  return "?";
}

std::size_t MatEntry::numel() const {
  std::size_t n = 1;
  for (auto d : dims) n *= d;
  return n;
}

std::string MatEntry::describe() const {
  std::string s = complex ? "complex " : "";
  s += class_name;
  s += ' ';
  if (dims.empty()) s += "0×0";
  for (std::size_t i = 0; i < dims.size(); ++i) s += (i ? "×" : "") + std::to_string(dims[i]);
  return s;
}

std::string mat_path(std::string_view variable, std::string_view field_path) {
  std::string p(variable);
  if (!field_path.empty()) {
    if (field_path.front() != '(') p += '.';
    p += field_path;
  }
  return p;
}

std::optional<std::string> check_field_path(std::string_view path) {
  if (path.empty()) return std::nullopt;
  std::size_t i = 0;
  while (true) {
    // Only the path's start may be an index alone: "(2).values" is element
    // 2 of a struct-array variable.
    const bool index_of_variable = i == 0 && path[0] == '(';
    if (!index_of_variable && (i >= path.size() || !std::isalpha(static_cast<unsigned char>(path[i]))))
      return "a field name must start with a letter at character " + std::to_string(i + 1);
    while (i < path.size() &&
           (std::isalnum(static_cast<unsigned char>(path[i])) || path[i] == '_'))
      ++i;
    if (i < path.size() && path[i] == '(') {
      const std::size_t open = i++;
      const std::size_t digits = i;
      while (i < path.size() && std::isdigit(static_cast<unsigned char>(path[i]))) ++i;
      if (i == digits || i >= path.size() || path[i] != ')' || i - digits > 9 ||
          std::all_of(path.begin() + static_cast<std::ptrdiff_t>(digits),
                      path.begin() + static_cast<std::ptrdiff_t>(i), [](char c) { return c == '0'; }))
        return "an index must be a positive integer in parentheses, e.g. signals(2), at character " +
               std::to_string(open + 1);
      ++i;
    }
    if (i == path.size()) return std::nullopt;
    if (path[i] != '.')
      return "unexpected '" + std::string(1, path[i]) + "' at character " + std::to_string(i + 1) +
             " (fields are separated by '.')";
    ++i;
  }
}

struct MatFile::Handle {
  mat_t* mat = nullptr;
  ~Handle() {
    if (mat != nullptr) Mat_Close(mat);
  }

  std::string source;
  std::uint64_t file_bytes = 0;

  /// Reads a whole variable (its data included); nullptr if absent.
  /// libmatio allocates what a variable's header declares before reading
  /// it, so a few hundred damaged bytes can ask for gigabytes (found by
  /// tests/fuzz/fuzz_mat_file.cpp); the header is read first and refused
  /// when it declares more than the file could hold.
  OwnedVar read(std::string_view variable) const {
    const detail::QuietHdf5 quiet;  // v7.3 reads go through HDF5
    const std::string name(variable);
    OwnedVar info(Mat_VarReadInfo(mat, name.c_str()));
    if (!info) return nullptr;
    const std::uint64_t declared = declared_bytes(*info, 0);
    // zlib's deflate compresses at most about 1032:1.
    const std::uint64_t holdable = std::min<std::uint64_t>(kMaxMatVariableBytes, 1100 * std::max<std::uint64_t>(file_bytes, 1));
    if (declared > holdable)
      throw InputError(input_problem(
          source, name,
          "declares " + make_entry(*info, name).describe() + " with " + std::to_string(declared) +
              " bytes of data, more than " +
              (holdable == kMaxMatVariableBytes ? std::string("the 1 GiB read from one variable")
                                                : "a file of " + std::to_string(file_bytes) + " bytes can hold") +
              " (damaged file?)"));
    return OwnedVar(Mat_VarRead(mat, name.c_str()));
  }
};

MatFile::MatFile(const std::filesystem::path& path) : path_(path), handle_(std::make_unique<Handle>()) {
  const std::string source = path.string();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec))
    throw InputError(input_problem(source, "", "cannot open MAT file: no such file"));
  if (!std::filesystem::is_regular_file(path, ec))
    throw InputError(input_problem(source, "", "cannot open MAT file: not a regular file"));
  if (!std::ifstream(path, std::ios::binary))
    throw InputError(input_problem(source, "", "cannot open MAT file: not readable"));
  Mat_LogInitFunc("smasim", silent_matio_log);
  handle_->source = source;
  const detail::QuietHdf5 quiet;
  handle_->mat = Mat_Open(source.c_str(), MAT_ACC_RDONLY);
  const auto size = std::filesystem::file_size(path, ec);
  handle_->file_bytes = ec ? 0 : size;
  const auto not_a_mat_file = [&] {
    return InputError(input_problem(
        source, "",
        "not a MATLAB .mat file (v4, v5 or v7.3), got a file of " + std::to_string(ec ? 0 : size) +
            " bytes starting with \"" + file_start(path) + "\""));
  };
  if (handle_->mat == nullptr) throw not_a_mat_file();
  std::optional<std::string> damage;
  switch (version()) {
    case MatVersion::v73: {
      // matio opens the 512-byte header even when HDF5 cannot open the rest.
      const hid_t file = H5Fopen(source.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
      if (file < 0) damage = "HDF5 cannot open the v7.3 file's data (truncated or damaged?)";
      else (void)H5Fclose(file);
      break;
    }
    case MatVersion::v5:
      damage = check_v5_elements(path, ec ? 0 : size);
      break;
    case MatVersion::v4: {
      // A v4 file has no header: libmatio takes anything it cannot place
      // elsewhere for one, even an empty file. v4 files are small (MATLAB 4
      // limits), so they are checked in memory.
      std::ifstream in(path, std::ios::binary);
      const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      if (bytes.empty() || check_v4_elements(bytes)) throw not_a_mat_file();
      break;
    }
  }
  if (damage)
    throw InputError(input_problem(source, "", "damaged MAT file (" + std::string(to_string(version())) + "): " + *damage));
}

MatFile::~MatFile() = default;
MatFile::MatFile(MatFile&&) noexcept = default;
MatFile& MatFile::operator=(MatFile&&) noexcept = default;

MatVersion MatFile::version() const {
  switch (Mat_GetVersion(handle_->mat)) {
    case MAT_FT_MAT73: return MatVersion::v73;
    case MAT_FT_MAT4: return MatVersion::v4;
    default: return MatVersion::v5;
  }
}

std::vector<std::string> MatFile::variables() const {
  const detail::QuietHdf5 quiet;
  std::size_t n = 0;
  // The list is owned by the mat_t (freed by Mat_Close).
  char** dir = Mat_GetDir(handle_->mat, &n);
  std::vector<std::string> out;
  for (std::size_t i = 0; dir != nullptr && i < n; ++i)
    if (dir[i] != nullptr) out.emplace_back(dir[i]);
  return out;
}

namespace {

void list_recursive(matvar_t& v, const std::string& path, int depth, std::vector<MatEntry>& out) {
  out.push_back(make_entry(v, path));
  if (v.class_type != MAT_C_STRUCT || depth >= kMaxListDepth) return;
  const auto n = element_count(v);
  if (!n) return;
  const std::vector<std::string> names = field_names(v);
  for (std::size_t k = 0; k < *n; ++k) {
    const std::string element = *n == 1 ? path : path + "(" + std::to_string(k + 1) + ")";
    for (std::size_t f = 0; f < names.size(); ++f) {
      matvar_t* field = Mat_VarGetStructFieldByIndex(&v, f, k);
      if (field != nullptr) list_recursive(*field, element + "." + names[f], depth + 1, out);
    }
  }
}

}  // namespace

std::vector<MatEntry> MatFile::list_contents() const {
  std::vector<MatEntry> out;
  for (const std::string& name : variables()) {
    OwnedVar v = handle_->read(name);
    if (v) list_recursive(*v, name, 0, out);
  }
  return out;
}

namespace {

/// Walks variable/field_path in `file`; returns the value (owned by `root`).
/// MATLAB's semantics: in `signals(2).values`, (2) picks element 2 of the
/// struct array `signals`, then `.values` is its field; a field of a struct
/// array without an index is refused (it would be ambiguous). InputError
/// naming the first step that does not exist.
matvar_t& resolve(const std::string& source, const std::vector<std::string>& variables,
                  OwnedVar& root, std::string_view variable, std::string_view field_path) {
  const std::string full = mat_path(variable, field_path);
  if (auto bad = check_field_path(field_path))
    throw InputError(input_problem(source, full, "bad field path \"" + std::string(field_path) +
                                                     "\": " + *bad));
  if (!root) {
    const bool listed = std::find(variables.begin(), variables.end(), variable) != variables.end();
    throw InputError(input_problem(
        source, std::string(variable),
        listed ? "variable is listed in the file but could not be read (damaged file?)"
               : "no such variable; the file holds: " + list_names(variables)));
  }
  matvar_t* cur = root.get();
  std::string where(variable);          // MATLAB path of cur
  std::optional<std::size_t> element;   // 1-based element of cur picked by the path
  for (const PathStep& step : parse_field_path(field_path)) {
    if (step.name.empty()) {  // "(k)" at the start: element k of the variable
      element = step.index_1based;
      const auto m = element_count(*cur).value_or(0);
      if (cur->class_type != MAT_C_STRUCT)
        throw InputError(input_problem(
            source, full,
            "index (" + std::to_string(*element) + ") asked of " + where + ", which is not a struct array, got " +
                make_entry(*cur, where).describe()));
      if (*element > m)
        throw InputError(input_problem(
            source, full,
            "index " + std::to_string(*element) + " out of range: " + where + " is a " +
                make_entry(*cur, where).describe() + " array with " + std::to_string(m) + " element" +
                (m == 1 ? "" : "s")));
      continue;
    }
    if (cur->class_type != MAT_C_STRUCT)
      throw InputError(input_problem(
          source, full,
          "field \"" + step.name + "\" asked of " + where + ", which is not a struct, got " +
              make_entry(*cur, where).describe()));
    const auto n = element_count(*cur).value_or(0);
    if (!element && n != 1)
      throw InputError(input_problem(
          source, full,
          where + " is a " + make_entry(*cur, where).describe() + " array; name one element, e.g. " +
              where + "(1)." + step.name));
    const std::vector<std::string> names = field_names(*cur);
    const std::string here = element ? where + "(" + std::to_string(*element) + ")" : where;
    if (std::find(names.begin(), names.end(), step.name) == names.end())
      throw InputError(input_problem(source, full,
                                     "no field \"" + step.name + "\" in " + here +
                                         "; its fields: " + list_names(names)));
    matvar_t* next = Mat_VarGetStructFieldByName(cur, step.name.c_str(), element ? *element - 1 : 0);
    if (next == nullptr)
      throw InputError(input_problem(source, full, "field \"" + step.name + "\" of " + here +
                                                       " could not be read (damaged file?)"));
    where = here + "." + step.name;
    cur = next;
    element = step.index_1based;
    if (element) {
      const auto m = element_count(*cur).value_or(0);
      if (cur->class_type != MAT_C_STRUCT)
        throw InputError(input_problem(
            source, full,
            "index (" + std::to_string(*element) + ") asked of " + where + ", which is not a struct array, got " +
                make_entry(*cur, where).describe() + (is_numeric_class(cur->class_type) ? " (a matrix column is picked with `column`)" : "")));
      if (*element > m)
        throw InputError(input_problem(
            source, full,
            "index " + std::to_string(*element) + " out of range: " + where + " is a " +
                make_entry(*cur, where).describe() + " array with " + std::to_string(m) + " element" +
                (m == 1 ? "" : "s")));
    }
  }
  if (element)
    throw InputError(input_problem(source, full,
                                   "must be a numeric array, got element " + std::to_string(*element) +
                                       " of the struct array " + where + " (name one of its fields)"));
  return *cur;
}

/// The values of a real numeric array, column-major as MATLAB stores them.
std::vector<double> numeric_values(const std::string& source, const std::string& full,
                                   const matvar_t& v) {
  const MatEntry e = make_entry(v, full);
  if (v.class_type == MAT_C_EMPTY || (v.class_type != MAT_C_STRUCT && v.class_type != MAT_C_CELL &&
                                      element_count(v).value_or(1) == 0))
    throw InputError(input_problem(source, full, "must hold at least one value, got an empty " + e.describe() + " array"));
  if (!is_numeric_class(v.class_type))
    throw InputError(input_problem(
        source, full,
        "must be a real numeric array (double, single, integer or logical), got " + e.describe() +
            (v.class_type == MAT_C_STRUCT ? " (name one of its fields)" : "")));
  if (v.isComplex)
    throw InputError(input_problem(source, full, "must be real, got " + e.describe()));
  const auto n = element_count(v);
  if (!n || v.data == nullptr || v.data_size <= 0 ||
      v.nbytes < *n * static_cast<std::size_t>(v.data_size))
    throw InputError(input_problem(source, full, "data of " + e.describe() + " could not be read (damaged file?)"));
  std::vector<double> out;
  out.reserve(*n);
  const auto size = static_cast<std::size_t>(v.data_size);
  auto expect = [&](std::size_t bytes) {
    if (size != bytes)
      throw InputError(input_problem(source, full, "data of " + e.describe() + " has an inconsistent element size (damaged file?)"));
  };
  switch (v.data_type) {
    case MAT_T_DOUBLE: expect(8); append_converted<double>(v.data, *n, out); break;
    case MAT_T_SINGLE: expect(4); append_converted<float>(v.data, *n, out); break;
    case MAT_T_INT8: expect(1); append_converted<std::int8_t>(v.data, *n, out); break;
    case MAT_T_UINT8: expect(1); append_converted<std::uint8_t>(v.data, *n, out); break;
    case MAT_T_INT16: expect(2); append_converted<std::int16_t>(v.data, *n, out); break;
    case MAT_T_UINT16: expect(2); append_converted<std::uint16_t>(v.data, *n, out); break;
    case MAT_T_INT32: expect(4); append_converted<std::int32_t>(v.data, *n, out); break;
    case MAT_T_UINT32: expect(4); append_converted<std::uint32_t>(v.data, *n, out); break;
    case MAT_T_INT64: expect(8); append_converted<std::int64_t>(v.data, *n, out); break;
    case MAT_T_UINT64: expect(8); append_converted<std::uint64_t>(v.data, *n, out); break;
    default:
      throw InputError(input_problem(source, full, "data of " + e.describe() + " has an unsupported storage type (damaged file?)"));
  }
  return out;
}

std::size_t non_singleton_dims(const MatEntry& e) {
  return static_cast<std::size_t>(std::count_if(e.dims.begin(), e.dims.end(), [](std::size_t d) { return d != 1; }));
}

}  // namespace

MatEntry MatFile::entry(std::string_view variable, std::string_view field_path) const {
  OwnedVar root = handle_->read(variable);
  const std::vector<std::string> vars = root ? std::vector<std::string>{} : variables();
  const matvar_t& v = resolve(path_.string(), vars, root, variable, field_path);
  return make_entry(v, mat_path(variable, field_path));
}

std::vector<double> MatFile::vector(std::string_view variable, std::string_view field_path) const {
  const std::string source = path_.string();
  const std::string full = mat_path(variable, field_path);
  OwnedVar root = handle_->read(variable);
  const std::vector<std::string> vars = root ? std::vector<std::string>{} : variables();
  const matvar_t& v = resolve(source, vars, root, variable, field_path);
  std::vector<double> values = numeric_values(source, full, v);
  const MatEntry e = make_entry(v, full);
  if (non_singleton_dims(e) > 1)
    throw InputError(input_problem(
        source, full,
        "must be a vector (n×1 or 1×n), got a " + e.describe() +
            (e.dims.size() == 2 ? " matrix (pick one column)" : " array")));
  return values;
}

std::vector<double> MatFile::column(std::string_view variable, std::string_view field_path,
                                    std::size_t column_1based) const {
  const std::string source = path_.string();
  const std::string full = mat_path(variable, field_path);
  OwnedVar root = handle_->read(variable);
  const std::vector<std::string> vars = root ? std::vector<std::string>{} : variables();
  const matvar_t& v = resolve(source, vars, root, variable, field_path);
  std::vector<double> values = numeric_values(source, full, v);
  const MatEntry e = make_entry(v, full);
  if (non_singleton_dims(e) <= 1) {  // a vector is its own single column
    if (column_1based != 1)
      throw InputError(input_problem(source, full,
                                     "column " + std::to_string(column_1based) +
                                         " out of range: a " + e.describe() + " vector has 1 column"));
    return values;
  }
  if (e.dims.size() != 2)
    throw InputError(input_problem(source, full,
                                   "must be a vector or an n×k matrix, got a " + e.describe() + " array"));
  const std::size_t rows = e.dims[0];
  const std::size_t cols = e.dims[1];
  if (column_1based < 1 || column_1based > cols)
    throw InputError(input_problem(source, full,
                                   "column " + std::to_string(column_1based) + " out of range: a " +
                                       e.describe() + " matrix has " + std::to_string(cols) + " columns"));
  const auto first = values.begin() + static_cast<std::ptrdiff_t>((column_1based - 1) * rows);
  return std::vector<double>(first, first + static_cast<std::ptrdiff_t>(rows));
}

MatSignal MatFile::signal(std::string_view time_variable, std::string_view time_field,
                          std::string_view variable, std::string_view field,
                          std::optional<std::size_t> column_1based) const {
  MatSignal s;
  s.time = vector(time_variable, time_field);
  s.values = column_1based ? column(variable, field, *column_1based) : vector(variable, field);
  if (s.time.size() != s.values.size())
    throw InputError(input_problem(
        path_.string(), mat_path(variable, field),
        "has " + std::to_string(s.values.size()) + " values but its time " +
            mat_path(time_variable, time_field) + " has " + std::to_string(s.time.size()) +
            " (they must have one time per value)"));
  return s;
}

}  // namespace smasim::io
