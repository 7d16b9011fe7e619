// Internal helpers of the io layer: vectors and FRFs as the JSON arrays of the report data
// (docs/report.md). Not installed; include only from src/io.
#pragma once

#include <algorithm>

#include <nlohmann/json.hpp>

#include "poise/core/frf.h"
#include "poise/ident/frf_estimate.h"

namespace poise::io_detail {

inline nlohmann::json to_json(const Vector& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Index i = 0; i < v.size(); ++i) a.push_back(v(i));
  return a;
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

// The report's `frf` section: parts, bound, freq_hz, periods, input and output names.
inline nlohmann::json frf_section(const FrfEstimate& frf) {
  nlohmann::json F = frf_parts(frf.frf);
  nlohmann::json bound = nlohmann::json::array();
  for (Index i = 0; i < frf.frf.num_outputs(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (Index j = 0; j < frf.frf.num_inputs(); ++j) {
      Vector b(frf.frf.num_frequencies());
      for (Index k = 0; k < b.size(); ++k) b(k) = frf.bound(k)(i, j);
      row.push_back(to_json(b));
    }
    bound.push_back(row);
  }
  F["bound"] = bound;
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
