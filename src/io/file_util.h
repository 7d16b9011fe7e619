// Internal helpers of the io layer shared by its file formats: MAT-file reading and writing
// through matio (MatReader, MatWriter) with error messages that name the file and the
// variable; the JSON helpers are in json_util.h. Not installed; include only from src/io.
#pragma once

#include <matio.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "json_util.h"  // fail
#include "mat_check.h"
#include "poise/core/error.h"
#include "poise/core/format.h"
#include "poise/core/state_space.h"
#include "poise/io/atomic_file.h"
#include "poise/io/records.h"  // MatVersion

namespace poise::io_detail {

using json = nlohmann::json;  // for the file formats, which write JSON beside MAT
namespace fs = std::filesystem;

inline std::string lower_ext(const fs::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return std::tolower(c); });
  return e;
}

// ---------------------------------------------------------------------------------------------
// MAT reading

struct MatCloser {
  void operator()(mat_t* m) const {
    if (m) Mat_Close(m);
  }
};
struct VarFree {
  void operator()(matvar_t* v) const {
    if (v) Mat_VarFree(v);
  }
};
using MatPtr = std::unique_ptr<mat_t, MatCloser>;
using VarPtr = std::unique_ptr<matvar_t, VarFree>;

template <typename T>
inline void copy_numeric(const void* data, size_t n, double* out) {
  const T* p = static_cast<const T*>(data);
  for (size_t i = 0; i < n; ++i) out[i] = static_cast<double>(p[i]);
}

inline bool is_numeric(const matvar_t* v) {
  switch (v->class_type) {
    case MAT_C_DOUBLE:
    case MAT_C_SINGLE:
    case MAT_C_INT8:
    case MAT_C_UINT8:
    case MAT_C_INT16:
    case MAT_C_UINT16:
    case MAT_C_INT32:
    case MAT_C_UINT32:
    case MAT_C_INT64:
    case MAT_C_UINT64:
      return true;
    default:
      return false;
  }
}

// A real 2-D numeric variable as a Matrix (column-major, as MATLAB stores it).
inline Matrix to_matrix(const fs::path& file, const std::string& name, const matvar_t* v) {
  if (!is_numeric(v)) fail(file, "variable '" + name + "': expected a numeric array");
  if (v->isComplex) fail(file, "variable '" + name + "': expected real values, got complex");
  if (v->rank != 2)
    fail(file,
         "variable '" + name + "': expected a 2-D array, got rank " + std::to_string(v->rank));
  const Index rows = static_cast<Index>(v->dims[0]), cols = static_cast<Index>(v->dims[1]);
  Matrix M(rows, cols);
  const size_t n = static_cast<size_t>(rows * cols);
  if (n == 0) return M;
  if (!v->data) fail(file, "variable '" + name + "': no data");
  if (static_cast<size_t>(v->nbytes) / std::max<size_t>(1, Mat_SizeOf(v->data_type)) < n)
    fail(file, "variable '" + name + "': holds fewer values than its dimensions " +
                   shape_string(rows, cols) + " declare");
  switch (v->data_type) {
    case MAT_T_DOUBLE:
      copy_numeric<double>(v->data, n, M.data());
      break;
    case MAT_T_SINGLE:
      copy_numeric<float>(v->data, n, M.data());
      break;
    case MAT_T_INT8:
      copy_numeric<int8_t>(v->data, n, M.data());
      break;
    case MAT_T_UINT8:
      copy_numeric<uint8_t>(v->data, n, M.data());
      break;
    case MAT_T_INT16:
      copy_numeric<int16_t>(v->data, n, M.data());
      break;
    case MAT_T_UINT16:
      copy_numeric<uint16_t>(v->data, n, M.data());
      break;
    case MAT_T_INT32:
      copy_numeric<int32_t>(v->data, n, M.data());
      break;
    case MAT_T_UINT32:
      copy_numeric<uint32_t>(v->data, n, M.data());
      break;
    case MAT_T_INT64:
      copy_numeric<int64_t>(v->data, n, M.data());
      break;
    case MAT_T_UINT64:
      copy_numeric<uint64_t>(v->data, n, M.data());
      break;
    default:
      fail(file, "variable '" + name + "': unsupported numeric storage type");
  }
  for (Index i = 0; i < M.size(); ++i)
    if (!std::isfinite(M.data()[i]))
      fail(file, "variable '" + name + "': entry " + std::to_string(i + 1) +
                     " is not finite (NaN or Inf)");
  return M;
}

inline std::string to_string_var(const fs::path& file, const std::string& name, const matvar_t* v) {
  if (v->class_type != MAT_C_CHAR) fail(file, "variable '" + name + "': expected a string");
  const size_t n =
      static_cast<size_t>(v->nbytes) / std::max<size_t>(1, static_cast<size_t>(v->data_size));
  std::string s;
  if (!v->data) return s;
  if (v->data_size == 2) {
    const uint16_t* p = static_cast<const uint16_t*>(v->data);
    for (size_t i = 0; i < n; ++i) s.push_back(static_cast<char>(p[i] & 0x7f));
  } else if (v->data_size == 4) {
    const uint32_t* p = static_cast<const uint32_t*>(v->data);
    for (size_t i = 0; i < n; ++i) s.push_back(static_cast<char>(p[i] & 0x7f));
  } else {
    s.assign(static_cast<const char*>(v->data), n);
  }
  return s;
}

inline std::vector<std::string> to_names(const fs::path& file, const std::string& name,
                                         matvar_t* v) {
  std::vector<std::string> out;
  if (v->class_type == MAT_C_CHAR) {  // a char matrix: one name per row
    const Index rows = static_cast<Index>(v->dims[0]), cols = static_cast<Index>(v->dims[1]);
    const std::string all = to_string_var(file, name, v);
    if (all.size() < static_cast<size_t>(rows * cols))
      fail(file, "variable '" + name + "': holds fewer characters than its dimensions declare");
    for (Index r = 0; r < rows; ++r) {
      std::string s;
      for (Index c = 0; c < cols; ++c) s.push_back(all[static_cast<size_t>(r + rows * c)]);
      while (!s.empty() && s.back() == ' ') s.pop_back();
      out.push_back(s);
    }
    return out;
  }
  if (v->class_type != MAT_C_CELL)
    fail(file, "variable '" + name + "': expected a cell array of strings");
  if (v->rank != 2) fail(file, "variable '" + name + "': expected a 2-D cell array");
  const size_t n = static_cast<size_t>(v->dims[0] * v->dims[1]);
  if (!v->data || static_cast<size_t>(v->nbytes) / sizeof(matvar_t*) < n)
    fail(file, "variable '" + name + "': holds fewer cells than its dimensions declare");
  for (size_t i = 0; i < n; ++i) {
    matvar_t* c = Mat_VarGetCell(v, static_cast<int>(i));
    if (!c) fail(file, "variable '" + name + "': cell " + std::to_string(i + 1) + " is empty");
    out.push_back(to_string_var(file, name + "{" + std::to_string(i + 1) + "}", c));
  }
  return out;
}

// "12.3 MB"-style sizes for messages.
inline std::string byte_string(double bytes) {
  if (bytes >= 1e9) return format_number(bytes / 1e9, 3) + " GB";
  if (bytes >= 1e6) return format_number(bytes / 1e6, 3) + " MB";
  if (bytes >= 1e3) return format_number(bytes / 1e3, 3) + " kB";
  return format_number(bytes, 3) + " bytes";
}

// The largest variable a MAT file may hold, in bytes of decoded data: POISE_MAX_VARIABLE_MB
// (MiB) from the environment, default 1024 (docs/hardening.md).
inline double mat_variable_cap_bytes() {
  const char* env = std::getenv("POISE_MAX_VARIABLE_MB");
  double mb = 1024.0;
  if (env && *env) {
    char* end = nullptr;
    const double v = std::strtod(env, &end);
    if (end && *end == '\0' && std::isfinite(v) && v > 0) mb = v;
  }
  return mb * 1024.0 * 1024.0;
}

class MatReader {
 public:
  explicit MatReader(const fs::path& path) : path_(path) {
    require_readable_file(path);                     // no such file, a directory, unreadable
    check_mat_file(path, mat_variable_cap_bytes());  // before matio trusts any size in it
    mat_.reset(Mat_Open(path.string().c_str(), MAT_ACC_RDONLY));
    if (!mat_) fail(path, "not a MAT-file matio can read (v5 or v7.3 expected)");
  }
  // The variable's header first (Mat_VarReadInfo): its declared size is checked against the
  // file and the cap (check_declared_size) before matio allocates and reads the data.
  VarPtr get(const std::string& name, bool required) {
    VarPtr info(Mat_VarReadInfo(mat_.get(), name.c_str()));
    if (!info) {
      if (required) fail(path_, "missing variable '" + name + "'");
      return nullptr;
    }
    check_declared_size(name, info.get());
    VarPtr v(Mat_VarRead(mat_.get(), name.c_str()));
    if (!v) fail(path_, "variable '" + name + "': its data cannot be read (a damaged file?)");
    return v;
  }
  Matrix matrix(const std::string& name, bool required) {
    VarPtr v = get(name, required);
    return v ? to_matrix(path_, name, v.get()) : Matrix();
  }
  std::optional<double> scalar(const std::string& name, bool required) {
    VarPtr v = get(name, required);
    if (!v) return std::nullopt;
    const Matrix m = to_matrix(path_, name, v.get());
    if (m.size() != 1)
      fail(path_,
           "variable '" + name + "': expected a scalar, got " + shape_string(m.rows(), m.cols()));
    return m(0, 0);
  }
  std::vector<std::string> names(const std::string& name) {
    VarPtr v = get(name, false);
    return v ? to_names(path_, name, v.get()) : std::vector<std::string>{};
  }
  const fs::path& path() const { return path_; }

 private:
  // A variable's data cannot be larger than the file (uncompressed), or than deflate's largest
  // expansion of it, 1032:1 (compressed); and never larger than mat_variable_cap_bytes().
  void check_declared_size(const std::string& name, const matvar_t* v) const {
    if (v->rank < 0 || v->rank > 32 || (v->rank > 0 && !v->dims))
      fail(path_, "variable '" + name + "': damaged header (rank " + std::to_string(v->rank) + ")");
    double elems = 1.0;
    for (int i = 0; i < v->rank; ++i) elems *= static_cast<double>(v->dims[i]);
    const double elem_bytes =
        v->class_type == MAT_C_CELL || v->class_type == MAT_C_STRUCT
            ? 8.0
            : static_cast<double>(std::max<size_t>(1, Mat_SizeOfClass(v->class_type)));
    const double bytes = elems * elem_bytes;
    std::error_code ec;
    const double file_bytes = static_cast<double>(fs::file_size(path_, ec));
    const bool compressed = v->compression != MAT_COMPRESSION_NONE;
    const double limit = compressed ? 1032.0 * file_bytes : file_bytes;
    if (!ec && bytes > limit)
      fail(path_, "variable '" + name + "': its header declares " + byte_string(bytes) +
                      (compressed ? " from a compressed file of " : " in a file of ") +
                      byte_string(file_bytes) + ": a damaged file");
    if (bytes > mat_variable_cap_bytes())
      fail(path_, "variable '" + name + "': " + byte_string(bytes) + " is above the cap of " +
                      byte_string(mat_variable_cap_bytes()) +
                      " per variable (set POISE_MAX_VARIABLE_MB to raise it)");
  }

  fs::path path_;
  MatPtr mat_;
};

class MatWriter {
 public:
  MatWriter(const fs::path& tmp, MatVersion v) : path_(tmp) {
    mat_.reset(Mat_CreateVer(tmp.string().c_str(), nullptr,
                             v == MatVersion::kV73 ? MAT_FT_MAT73 : MAT_FT_MAT5));
    if (!mat_) throw std::runtime_error(tmp.string() + ": cannot create the MAT-file");
  }
  void matrix(const std::string& name, const Matrix& M) {
    size_t dims[2] = {static_cast<size_t>(M.rows()), static_cast<size_t>(M.cols())};
    Matrix copy = M;
    write(Mat_VarCreate(name.c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, copy.data(),
                        MAT_F_DONT_COPY_DATA),
          name);
  }
  void scalar(const std::string& name, double v) { matrix(name, Matrix::Constant(1, 1, v)); }
  void array3(const std::string& name, std::vector<double> data, size_t d0, size_t d1, size_t d2) {
    size_t dims[3] = {d0, d1, d2};
    write(Mat_VarCreate(name.c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 3, dims, data.data(),
                        MAT_F_DONT_COPY_DATA),
          name);
  }
  void complex3(const std::string& name, std::vector<double> re, std::vector<double> im, size_t d0,
                size_t d1, size_t d2) {
    size_t dims[3] = {d0, d1, d2};
    mat_complex_split_t z{re.data(), im.data()};
    write(Mat_VarCreate(name.c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 3, dims, &z,
                        MAT_F_DONT_COPY_DATA | MAT_F_COMPLEX),
          name);
  }
  void string(const std::string& name, const std::string& s) {
    size_t dims[2] = {1, s.size()};
    std::string copy = s;
    write(Mat_VarCreate(name.c_str(), MAT_C_CHAR, MAT_T_UTF8, 2, dims, copy.data(),
                        MAT_F_DONT_COPY_DATA),
          name);
  }
  void names(const std::string& name, const std::vector<std::string>& items) {
    size_t dims[2] = {1, items.size()};
    matvar_t* cell = Mat_VarCreate(name.c_str(), MAT_C_CELL, MAT_T_CELL, 2, dims, nullptr, 0);
    std::vector<std::string> store = items;
    for (size_t i = 0; i < store.size(); ++i) {
      size_t sd[2] = {1, store[i].size()};
      matvar_t* c =
          Mat_VarCreate(nullptr, MAT_C_CHAR, MAT_T_UTF8, 2, sd, store[i].data(), 0);  // copied
      Mat_VarSetCell(cell, static_cast<int>(i), c);
    }
    write(cell, name);
  }

 private:
  void write(matvar_t* v, const std::string& name) {
    if (!v) throw std::runtime_error(path_.string() + ": cannot create variable '" + name + "'");
    const int err = Mat_VarWrite(mat_.get(), v, MAT_COMPRESSION_NONE);
    Mat_VarFree(v);
    if (err) throw std::runtime_error(path_.string() + ": cannot write variable '" + name + "'");
  }
  fs::path path_;
  MatPtr mat_;
};

inline std::vector<std::string> names_of(const std::vector<Channel>& c) {
  std::vector<std::string> s;
  for (const auto& x : c) s.push_back(x.name);
  return s;
}
inline std::vector<std::string> groups_of(const std::vector<Channel>& c) {
  std::vector<std::string> s;
  for (const auto& x : c) s.push_back(x.group);
  return s;
}

// A labelled system as MATLAB's ss variables: A, B, C, D, Ts and the channels' names and
// groups (input_names, input_groups, output_names, output_groups).
inline void write_state_space(MatWriter& w, const StateSpace& s) {
  w.matrix("A", s.A());
  w.matrix("B", s.B());
  w.matrix("C", s.C());
  w.matrix("D", s.D());
  w.scalar("Ts", s.ts());
  w.names("input_names", names_of(s.inputs()));
  w.names("input_groups", groups_of(s.inputs()));
  w.names("output_names", names_of(s.outputs()));
  w.names("output_groups", groups_of(s.outputs()));
}

inline std::vector<Channel> labels_or_default(const std::vector<Channel>& c,
                                              const std::string& prefix, Index n) {
  return c.empty() ? make_channels(prefix, n, prefix) : c;
}

// Drops a line at 0 Hz (the first, as freq_hz increases) from an FRF measured elsewhere, with a
// warning: the models' rigid-body terms 1/s² have their poles there, and a velocity or
// acceleration cannot be converted to a displacement at 0 Hz.
inline void drop_zero_hz_line(FrfEstimate& est) {
  const FrfData& f = est.frf;
  if (f.num_frequencies() == 0 || f.freq_hz()(0) > 0.0) return;
  const Index K = f.num_frequencies() - 1;
  std::vector<CMatrix> G(f.response().begin() + 1, f.response().end());
  FrfData out(f.freq_hz().tail(K), std::move(G), f.inputs(), f.outputs());
  if (f.has_covariance())
    out.set_covariance(std::vector<CMatrix>(f.covariance().begin() + 1, f.covariance().end()));
  est.frf = std::move(out);
  est.warnings.push_back(
      "the line at 0 Hz was dropped (the models have their rigid-body poles there)");
}

}  // namespace poise::io_detail
