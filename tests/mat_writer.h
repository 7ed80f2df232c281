#pragma once
/// Writes small MATLAB .mat files with libmatio for the import tests
/// (test_mat_file.cpp, test_actuator_dataset.cpp): plain arrays, char and
/// cell values, complex arrays, and Simulink's "Structure with time"
/// logging layout (var.time, var.signals.values, var.signals(k).values,
/// var.blockName), in v5 (optionally compressed, as MATLAB's -v7 is) or
/// v7.3 (HDF5). Every matio call is checked; a failure fails the test.

#include <gtest/gtest.h>
#include <matio.h>

#include <complex>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

namespace smasim::test {

/// One value to store: built by the factory functions below, owned until
/// written or placed into a struct.
class MatValue {
 public:
  explicit MatValue(matvar_t* v) : v_(v) { EXPECT_NE(v, nullptr) << "Mat_VarCreate failed"; }
  MatValue(MatValue&& o) noexcept : v_(o.v_) { o.v_ = nullptr; }
  MatValue& operator=(MatValue&&) = delete;
  MatValue(const MatValue&) = delete;
  ~MatValue() {
    if (v_) Mat_VarFree(v_);
  }
  /// Gives up ownership (to a struct or to Mat_VarWrite's caller).
  matvar_t* release() {
    matvar_t* v = v_;
    v_ = nullptr;
    return v;
  }
  matvar_t* get() const { return v_; }

 private:
  matvar_t* v_;
};

/// A rows×cols double array from column-major `data`.
inline MatValue mat_double(const std::string& name, std::size_t rows, std::size_t cols,
                           const std::vector<double>& data) {
  EXPECT_EQ(rows * cols, data.size());
  std::size_t dims[2] = {rows, cols};
  return MatValue(Mat_VarCreate(name.c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims,
                                const_cast<double*>(data.data()), 0));
}
/// An n×1 column.
inline MatValue mat_column(const std::string& name, const std::vector<double>& data) {
  return mat_double(name, data.size(), 1, data);
}
inline MatValue mat_single_column(const std::string& name, const std::vector<float>& data) {
  std::size_t dims[2] = {data.size(), 1};
  return MatValue(Mat_VarCreate(name.c_str(), MAT_C_SINGLE, MAT_T_SINGLE, 2, dims,
                                const_cast<float*>(data.data()), 0));
}
inline MatValue mat_int16_column(const std::string& name, const std::vector<std::int16_t>& data) {
  std::size_t dims[2] = {data.size(), 1};
  return MatValue(Mat_VarCreate(name.c_str(), MAT_C_INT16, MAT_T_INT16, 2, dims,
                                const_cast<std::int16_t*>(data.data()), 0));
}
inline MatValue mat_empty(const std::string& name) {
  std::size_t dims[2] = {0, 0};
  return MatValue(Mat_VarCreate(name.c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, nullptr, 0));
}
inline MatValue mat_complex_column(const std::string& name, const std::vector<double>& re,
                                   const std::vector<double>& im) {
  std::size_t dims[2] = {re.size(), 1};
  mat_complex_split_t z{const_cast<double*>(re.data()), const_cast<double*>(im.data())};
  return MatValue(Mat_VarCreate(name.c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, &z, MAT_F_COMPLEX));
}
inline MatValue mat_char(const std::string& name, const std::string& text) {
  std::size_t dims[2] = {1, text.size()};
  return MatValue(Mat_VarCreate(name.c_str(), MAT_C_CHAR, MAT_T_UINT8, 2, dims,
                                const_cast<char*>(text.data()), 0));
}
/// A 1×n cell of doubles (a cell is not numeric, whatever it holds).
inline MatValue mat_cell(const std::string& name, const std::vector<double>& each) {
  std::size_t dims[2] = {1, each.size()};
  MatValue cell(Mat_VarCreate(name.c_str(), MAT_C_CELL, MAT_T_CELL, 2, dims, nullptr, 0));
  for (std::size_t i = 0; i < each.size(); ++i)
    Mat_VarSetCell(cell.get(), static_cast<int>(i), mat_column("", {each[i]}).release());
  return cell;
}

/// A 1×n struct array with `fields`; set its members with set().
class MatStruct {
 public:
  MatStruct(const std::string& name, const std::vector<std::string>& fields, std::size_t n = 1) {
    std::vector<const char*> names;
    for (const auto& f : fields) names.push_back(f.c_str());
    names.push_back(nullptr);  // matio's list of field names ends with a null
    std::size_t dims[2] = {1, n};
    v_ = Mat_VarCreateStruct2(name.c_str(), 2, dims, names.data());
    EXPECT_NE(v_, nullptr) << "Mat_VarCreateStruct2 failed";
  }
  MatStruct(MatStruct&& o) noexcept : v_(o.v_) { o.v_ = nullptr; }
  MatStruct(const MatStruct&) = delete;
  ~MatStruct() {
    if (v_) Mat_VarFree(v_);
  }
  /// Sets field `field` of element `index` (0-based).
  MatStruct& set(const std::string& field, MatValue value, std::size_t index = 0) {
    return place(field, value.release(), index);
  }
  MatStruct& set(const std::string& field, MatStruct value, std::size_t index = 0) {
    return place(field, value.release(), index);
  }
  MatValue value() { return MatValue(release()); }
  matvar_t* release() {
    matvar_t* v = v_;
    v_ = nullptr;
    return v;
  }

 private:
  MatStruct& place(const std::string& field, matvar_t* value, std::size_t index) {
    // matio hands back the member it replaces (none here: members start empty).
    if (matvar_t* old = Mat_VarSetStructFieldByName(v_, field.c_str(), index, value)) Mat_VarFree(old);
    return *this;
  }
  matvar_t* v_ = nullptr;
};

/// Simulink's "Structure with time" of one signal: name.time (n×1),
/// name.signals.values (n×k), .dimensions, .label, name.blockName.
inline MatValue simulink_structure_with_time(const std::string& name, const std::vector<double>& time,
                                             const std::vector<double>& values, std::size_t width = 1) {
  MatStruct signals("signals", {"values", "dimensions", "label"});
  signals.set("values", mat_double("values", time.size(), width, values))
      .set("dimensions", mat_column("dimensions", {static_cast<double>(width)}))
      .set("label", mat_char("label", ""));
  MatStruct s(name, {"time", "signals", "blockName"});
  s.set("time", mat_column("time", time)).set("signals", std::move(signals))
      .set("blockName", mat_char("blockName", "model/" + name));
  return s.value();
}

/// The layout of a multi-signal log: name.time and name.signals(k).values,
/// with a char label per signal unless `labels` is false. (libmatio 1.5.23
/// writes a compressed v5 struct array with char members that it cannot
/// read back, tbeu/matio#251, a writer bug: MATLAB's own compressed files
/// read correctly, see the shared dataset's test. The compressed tests
/// write struct arrays without labels.)
inline MatValue simulink_multi_signal(const std::string& name, const std::vector<double>& time,
                                      const std::vector<std::vector<double>>& each, bool labels = true) {
  MatStruct signals("signals", labels ? std::vector<std::string>{"values", "dimensions", "label"}
                                      : std::vector<std::string>{"values", "dimensions"},
                    each.size());
  for (std::size_t k = 0; k < each.size(); ++k) {
    signals.set("values", mat_column("values", each[k]), k)
        .set("dimensions", mat_column("dimensions", {1.0}), k);
    if (labels) signals.set("label", mat_char("label", "signal" + std::to_string(k + 1)), k);
  }
  MatStruct s(name, {"time", "signals", "blockName"});
  s.set("time", mat_column("time", time)).set("signals", std::move(signals))
      .set("blockName", mat_char("blockName", "model/" + name));
  return s.value();
}

/// The file formats the tests write.
struct MatFormat {
  mat_ft version;
  matio_compression compression;
  const char* name;  ///< for test names
};
inline const std::vector<MatFormat>& mat_formats() {
  static const std::vector<MatFormat> f{{MAT_FT_MAT5, MAT_COMPRESSION_NONE, "v5"},
                                        {MAT_FT_MAT5, MAT_COMPRESSION_ZLIB, "v5_compressed"},
                                        {MAT_FT_MAT73, MAT_COMPRESSION_NONE, "v73"}};
  return f;
}

/// Writes `values` into a new file at `path` in `format`.
inline void write_mat_file(const std::filesystem::path& path, const MatFormat& format,
                           std::vector<MatValue> values) {
  std::filesystem::remove(path);
  mat_t* mat = Mat_CreateVer(path.string().c_str(), nullptr, format.version);
  ASSERT_NE(mat, nullptr) << "Mat_CreateVer " << path;
  for (MatValue& v : values)
    EXPECT_EQ(Mat_VarWrite(mat, v.get(), format.compression), 0) << "Mat_VarWrite " << v.get()->name;
  EXPECT_EQ(Mat_Close(mat), 0);
}

}  // namespace smasim::test
