// Internal JSON helpers of the io layer (nlohmann::json): matrices and channel lists of the
// poise.* files, read back with messages that name the file and the entry; vectors, points and
// FRFs as the arrays of the report data (docs/report.md). Not installed; include only from
// src/io.
#pragma once

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "poise/core/error.h"
#include "poise/core/frf.h"
#include "poise/core/state_space.h"
#include "poise/ident/frf_estimate.h"
#include "poise/io/atomic_file.h"

namespace poise::io_detail {

// Throws InvalidArgument "FILE: what" (the form of every message about a file the io layer
// reads, JSON or MAT).
[[noreturn]] inline void fail(const std::filesystem::path& file, const std::string& what) {
  throw InvalidArgument(file.string() + ": " + what);
}

// ---------------------------------------------------------------------------------------------
// The poise.* files: matrices as arrays of rows, channels as {name, group}

inline nlohmann::json matrix_json(const Matrix& M) {
  nlohmann::json a = nlohmann::json::array();
  for (Index i = 0; i < M.rows(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (Index j = 0; j < M.cols(); ++j) row.push_back(M(i, j));
    a.push_back(row);
  }
  return a;
}

inline Matrix json_matrix(const std::filesystem::path& file, const nlohmann::json& a,
                          const std::string& name) {
  if (!a.is_array()) fail(file, "'" + name + "': expected an array of rows");
  const Index rows = static_cast<Index>(a.size());
  const Index cols = rows ? static_cast<Index>(a[0].size()) : 0;
  Matrix M(rows, cols);
  for (Index i = 0; i < rows; ++i) {
    const nlohmann::json& row = a[static_cast<size_t>(i)];
    if (!row.is_array() || static_cast<Index>(row.size()) != cols)
      fail(file, "'" + name + "': row " + std::to_string(i) + " has the wrong length");
    for (Index j = 0; j < cols; ++j) {
      const nlohmann::json& x = row[static_cast<size_t>(j)];
      if (!x.is_number())
        fail(file, "'" + name + "': entry (" + std::to_string(i) + ", " + std::to_string(j) +
                       ") is not a number");
      M(i, j) = x.get<double>();
    }
  }
  return M;
}

inline nlohmann::json channels_json(const std::vector<Channel>& c) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& x : c) a.push_back({{"name", x.name}, {"group", x.group}});
  return a;
}

inline std::vector<Channel> json_channels(const std::filesystem::path& file,
                                          const nlohmann::json& a, const std::string& name) {
  if (!a.is_array()) fail(file, "'" + name + "': expected an array of {name, group}");
  std::vector<Channel> c;
  for (const auto& x : a)
    c.push_back({x.at("name").get<std::string>(), x.at("group").get<std::string>()});
  return c;
}

inline nlohmann::json parse_json_file(const std::filesystem::path& path) {
  try {
    return nlohmann::json::parse(read_file(path));
  } catch (const nlohmann::json::exception& e) {
    fail(path, std::string("not valid JSON: ") + e.what());
  }
}

// ---------------------------------------------------------------------------------------------
// The report data

inline nlohmann::json to_json(const Vector& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Index i = 0; i < v.size(); ++i) a.push_back(v(i));
  return a;
}

// A plate position [x_m, y_m].
inline nlohmann::json point_json(double x_m, double y_m) {
  return nlohmann::json::array({x_m, y_m});
}

// Every k-th sample, so that at most max_points remain.
inline nlohmann::json decimated(const Vector& v, Index max_points) {
  const Index step = std::max<Index>(1, (v.size() + max_points - 1) / max_points);
  nlohmann::json a = nlohmann::json::array();
  for (Index i = 0; i < v.size(); i += step) a.push_back(v(i));
  return a;
}

// [output][input][freq] arrays of the real and imaginary parts.
inline nlohmann::json frf_parts(const FrfData& f) {
  nlohmann::json re = nlohmann::json::array(), im = nlohmann::json::array();
  for (Index i = 0; i < f.num_outputs(); ++i) {
    nlohmann::json rr = nlohmann::json::array(), ii = nlohmann::json::array();
    for (Index j = 0; j < f.num_inputs(); ++j) {
      const CVector e = f.element(i, j);
      rr.push_back(to_json(e.real()));
      ii.push_back(to_json(e.imag()));
    }
    re.push_back(rr);
    im.push_back(ii);
  }
  return {{"re", re}, {"im", im}};
}

// The report's `frf` section: parts, bound (when the FRF has a covariance), freq_hz, periods,
// input and output names.
inline nlohmann::json frf_section(const FrfEstimate& frf) {
  nlohmann::json F = frf_parts(frf.frf);
  nlohmann::json bound = nlohmann::json::array();
  for (Index i = 0; frf.frf.has_covariance() && i < frf.frf.num_outputs(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (Index j = 0; j < frf.frf.num_inputs(); ++j) {
      Vector b(frf.frf.num_frequencies());
      for (Index k = 0; k < b.size(); ++k) b(k) = frf.bound(k)(i, j);
      row.push_back(to_json(b));
    }
    bound.push_back(row);
  }
  if (frf.frf.has_covariance()) F["bound"] = bound;
  F["freq_hz"] = to_json(frf.frf.freq_hz());
  F["periods"] = frf.periods;
  nlohmann::json ins = nlohmann::json::array(), outs = nlohmann::json::array();
  for (const auto& c : frf.frf.inputs()) ins.push_back(c.name);
  for (const auto& c : frf.frf.outputs()) outs.push_back(c.name);
  F["inputs"] = ins;
  F["outputs"] = outs;
  return F;
}

}  // namespace poise::io_detail
