// Values to and from poise's types (convert.h), with the checks of the MAT readers of
// src/io/records.cc and src/io/observer_file.cc on fields instead of variables.
#include "convert.h"

#include <cctype>
#include <cmath>
#include <limits>

#include "poise/core/error.h"
#include "poise/core/format.h"
#include "poise/observer/observer.h"

namespace poise::octave {
namespace {

const char* kind_name(const Value& v) {
  switch (v.kind) {
    case Value::Kind::kDouble:
      return v.is_complex() ? "a complex array" : "a numeric array";
    case Value::Kind::kLogical:
      return "a logical array";
    case Value::Kind::kChar:
      return "a string";
    case Value::Kind::kCell:
      return "a cell array";
    case Value::Kind::kStruct:
      return "a struct";
  }
  return "a value";
}

std::string dims_string(const Value& v) {
  std::string s;
  for (std::size_t i = 0; i < v.dims.size(); ++i) s += (i ? "×" : "") + std::to_string(v.dims[i]);
  return s;
}

[[noreturn]] void fail(const std::string& where, const std::string& what) {
  throw InvalidArgument(where + ": " + what);
}

const Value* get(const Value& s, const char* name, const std::string& where, bool required,
                 const char* meaning = nullptr) {
  const Value* f = s.field(name);
  if (!f && required)
    fail(where, std::string("missing field '") + name + "'" +
                    (meaning ? std::string(" (") + meaning + ", docs/formats.md)" : ""));
  return f;
}

std::string field_name(const std::string& where, const char* name) {
  return where + ": field '" + name + "'";
}

Matrix matrix_field(const Value& s, const char* name, const std::string& where, bool required,
                    const char* meaning = nullptr) {
  const Value* f = get(s, name, where, required, meaning);
  if (!f) return Matrix();
  return to_matrix(*f, field_name(where, name));
}

std::optional<double> scalar_field(const Value& s, const char* name, const std::string& where,
                                   bool required, const char* meaning = nullptr) {
  const Value* f = get(s, name, where, required, meaning);
  if (!f) return std::nullopt;
  return to_scalar(*f, field_name(where, name));
}

std::vector<std::string> names_field(const Value& s, const char* name, const std::string& where) {
  const Value* f = s.field(name);
  if (!f) return {};
  return to_names(*f, field_name(where, name));
}

std::vector<Channel> channels_from(const std::vector<std::string>& names, const std::string& prefix,
                                   Index n, const std::string& group) {
  if (names.empty()) return make_channels(prefix, n, group);
  std::vector<Channel> c;
  for (const auto& s : names) c.push_back({s, group});
  return c;
}

void names_and_groups(Value& out, const char* side, const std::vector<Channel>& ch) {
  std::vector<std::string> n, g;
  for (const auto& c : ch) n.push_back(c.name), g.push_back(c.group);
  out.set(std::string(side) + "_names", Value::cellstr(n));
  out.set(std::string(side) + "_groups", Value::cellstr(g));
}

std::vector<std::string> names_of(const std::vector<Channel>& ch) {
  std::vector<std::string> n;
  for (const auto& c : ch) n.push_back(c.name);
  return n;
}

// The excited input: a name of [u; d] or a 1-based index (resolve_excited of records.cc).
Index resolve_excited(const std::string& where, const TimeRecord& rec, const std::string& s) {
  const Index m = rec.u.cols() + rec.d.cols();
  std::vector<Channel> in = rec.u_channels;
  in.insert(in.end(), rec.d_channels.begin(), rec.d_channels.end());
  for (size_t i = 0; i < in.size(); ++i)
    if (in[i].name == s) return static_cast<Index>(i);
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end && *end == '\0' && !s.empty()) {
    if (v != std::floor(v) || v < 1 || v > static_cast<double>(m))
      fail(where, "field 'excited': expected a 1-based input index in 1 … " + std::to_string(m) +
                      ", got " + s);
    return static_cast<Index>(v) - 1;
  }
  fail(where, "field 'excited': '" + s + "' names no input of [u; d]");
}

std::string valid_name(const std::string& key) {
  std::string s;
  for (char c : key) s += std::isalnum(static_cast<unsigned char>(c)) || c == '_' ? c : '_';
  if (s.empty() || !std::isalpha(static_cast<unsigned char>(s[0]))) s = "x" + s;
  return s;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Plain values

Matrix to_matrix(const Value& v, const std::string& what) {
  if (v.kind != Value::Kind::kDouble && v.kind != Value::Kind::kLogical)
    throw InvalidArgument(what + ": expected a real matrix, got " + kind_name(v));
  if (v.is_complex()) throw InvalidArgument(what + ": expected real values, got complex");
  if (v.dims.size() != 2)
    throw InvalidArgument(what + ": expected a 2-D array, got " + dims_string(v));
  const Index rows = static_cast<Index>(v.dims[0]), cols = static_cast<Index>(v.dims[1]);
  Matrix m(rows, cols);
  for (Index k = 0; k < rows * cols; ++k) m.data()[k] = v.re[static_cast<size_t>(k)];
  return m;
}

double to_scalar(const Value& v, const std::string& what) {
  const Matrix m = to_matrix(v, what);
  if (m.size() != 1)
    throw InvalidArgument(what + ": expected a scalar, got " + shape_string(m.rows(), m.cols()));
  return m(0, 0);
}

std::string to_string(const Value& v, const std::string& what) {
  if (v.kind != Value::Kind::kChar)
    throw InvalidArgument(what + ": expected a string, got " + kind_name(v));
  return v.text;
}

std::vector<std::string> to_names(const Value& v, const std::string& what) {
  if (v.kind == Value::Kind::kChar) return {v.text};
  if (v.is_empty() && v.kind != Value::Kind::kStruct) return {};
  if (v.kind != Value::Kind::kCell)
    throw InvalidArgument(what + ": expected a cell array of strings, got " + kind_name(v));
  std::vector<std::string> out;
  for (const Value& c : v.cells) {
    if (c.kind != Value::Kind::kChar)
      throw InvalidArgument(what + ": expected a cell array of strings, got " + kind_name(c) +
                            " in it");
    out.push_back(c.text);
  }
  return out;
}

Value from_matrix(const Matrix& m) {
  Value v = Value::matrix(static_cast<size_t>(m.rows()), static_cast<size_t>(m.cols()));
  for (Index k = 0; k < m.size(); ++k) v.re[static_cast<size_t>(k)] = m.data()[k];
  return v;
}

Value from_vector(const Vector& x) { return from_matrix(x); }

Value from_complex(const CVector& x) {
  Value v = Value::array({static_cast<size_t>(x.size()), 1}, true);
  for (Index k = 0; k < x.size(); ++k) {
    v.re[static_cast<size_t>(k)] = x(k).real();
    v.im[static_cast<size_t>(k)] = x(k).imag();
  }
  return v;
}

Value from_stack(const std::vector<CMatrix>& s, Index rows, Index cols) {
  Value v = Value::array({static_cast<size_t>(rows), static_cast<size_t>(cols), s.size()}, true);
  size_t idx = 0;
  for (const CMatrix& g : s)
    for (Index j = 0; j < cols; ++j)
      for (Index i = 0; i < rows; ++i, ++idx) {
        v.re[idx] = g(i, j).real();
        v.im[idx] = g(i, j).imag();
      }
  return v;
}

// ---------------------------------------------------------------------------------------------
// Records

TimeRecord record_from_value(const Value& s, const std::string& where) {
  if (s.kind != Value::Kind::kStruct || s.numel() != 1)
    fail(where, std::string("expected a record struct (fields fs, period, r, u, y, …; "
                            "docs/formats.md), got ") +
                    kind_name(s));
  TimeRecord rec;
  rec.fs_hz = *scalar_field(s, "fs", where, true, "the sample rate in Hz");
  if (auto p = scalar_field(s, "period", where, false)) {
    if (*p < 0 || *p != std::floor(*p))
      fail(where, "field 'period': expected a whole number of samples ≥ 0");
    rec.period = static_cast<Index>(*p);
  }
  rec.u = matrix_field(s, "u", where, true, "N × nu actuator inputs");
  rec.y = matrix_field(s, "y", where, true, "N × ny sensor outputs");
  rec.r = matrix_field(s, "r", where, rec.period > 0,
                       "the N × 1 (or N × nr, one column per reference) excitation, required when "
                       "period > 0");
  rec.z = matrix_field(s, "z", where, false);
  rec.d = matrix_field(s, "d", where, false);
  rec.u_channels = channels_from(names_field(s, "u_names", where), "u", rec.u.cols(), "u");
  rec.y_channels = channels_from(names_field(s, "y_names", where), "y", rec.y.cols(), "y");
  rec.z_channels = channels_from(names_field(s, "z_names", where), "z", rec.z.cols(), "z");
  rec.d_channels = channels_from(names_field(s, "d_names", where), "d", rec.d.cols(), "d");
  const auto check_names = [&](const char* n, const std::vector<Channel>& c, const Matrix& m) {
    if (static_cast<Index>(c.size()) != m.cols())
      fail(where, std::string("field '") + n + "_names': expected " + std::to_string(m.cols()) +
                      " names (one per column of " + n + "), got " + std::to_string(c.size()));
  };
  check_names("u", rec.u_channels, rec.u);
  check_names("y", rec.y_channels, rec.y);
  check_names("z", rec.z_channels, rec.z);
  check_names("d", rec.d_channels, rec.d);
  // The references' names: optional (none for the usual single r).
  for (const std::string& n : names_field(s, "r_names", where)) rec.r_channels.push_back({n, "r"});
  if (!rec.r_channels.empty()) check_names("r", rec.r_channels, rec.r);
  if (const Value* e = s.field("excited"); e && !e->is_empty()) {
    if (e->kind == Value::Kind::kChar) {
      rec.excited = resolve_excited(where, rec, e->text);
    } else {
      const Matrix m = to_matrix(*e, field_name(where, "excited"));
      if (m.size() != 1) fail(where, "field 'excited': expected a scalar index or a name");
      rec.excited = resolve_excited(
          where, rec, format_number(m(0, 0), std::numeric_limits<double>::max_digits10));
    }
  }
  if (const Value* pv = s.field("position"); pv && !pv->is_empty()) {
    const Matrix m = to_matrix(*pv, field_name(where, "position"));
    if (m.size() != 2)
      fail(where,
           "field 'position': expected 2 numbers (x, y in m), got " + std::to_string(m.size()));
    rec.position = std::array<double, 2>{m(0), m(1)};
  }
  if (rec.u.rows() == 0) fail(where, "field 'u': no samples");
  const auto check_rows = [&](const char* name, const Matrix& m) {
    if (m.size() && m.rows() != rec.u.rows())
      fail(where, std::string("field '") + name + "': expected " + std::to_string(rec.u.rows()) +
                      " rows (samples, as u), got " + std::to_string(m.rows()));
  };
  check_rows("y", rec.y);
  check_rows("r", rec.r);
  check_rows("z", rec.z);
  check_rows("d", rec.d);
  try {
    rec.validate();
  } catch (const InvalidArgument& e) {
    fail(where, e.what());
  }
  return rec;
}

Value record_to_value(const TimeRecord& r) {
  Value s = Value::structure();
  s.set("fs", Value::scalar(r.fs_hz));
  s.set("period", Value::scalar(static_cast<double>(r.period)));
  if (r.excited) {
    std::vector<Channel> in = r.u_channels;
    in.insert(in.end(), r.d_channels.begin(), r.d_channels.end());
    const size_t e = static_cast<size_t>(*r.excited);
    s.set("excited", e < in.size() ? Value::string(in[e].name)
                                   : Value::scalar(static_cast<double>(*r.excited + 1)));
  }
  s.set("r", from_matrix(r.r));
  s.set("u", from_matrix(r.u));
  s.set("y", from_matrix(r.y));
  s.set("z", from_matrix(r.z));
  s.set("d", from_matrix(r.d));
  s.set("u_names", Value::cellstr(names_of(r.u_channels)));
  s.set("y_names", Value::cellstr(names_of(r.y_channels)));
  s.set("z_names", Value::cellstr(names_of(r.z_channels)));
  s.set("d_names", Value::cellstr(names_of(r.d_channels)));
  if (!r.r_channels.empty()) s.set("r_names", Value::cellstr(names_of(r.r_channels)));
  if (r.position) {
    Value p = Value::matrix(1, 2);
    p.re = {(*r.position)[0], (*r.position)[1]};
    s.set("position", p);
  }
  return s;
}

// ---------------------------------------------------------------------------------------------
// FRF

Value frf_to_value(const FrfEstimate& e) {
  const FrfData& f = e.frf;
  const Index p = f.num_outputs(), m = f.num_inputs(), K = f.num_frequencies();
  Value s = Value::structure();
  s.set("freq_hz", from_vector(f.freq_hz()));
  s.set("G", from_stack(f.response(), p, m));
  Value bound =
      Value::array({static_cast<size_t>(p), static_cast<size_t>(m), static_cast<size_t>(K)}, false);
  size_t idx = 0;
  for (Index k = 0; k < K; ++k) {
    const Matrix b = f.has_covariance() ? e.bound(k) : Matrix::Zero(p, m);
    for (Index j = 0; j < m; ++j)
      for (Index i = 0; i < p; ++i) bound.re[idx++] = b(i, j);
  }
  s.set("bound", bound);
  s.set("covariance", f.has_covariance() ? from_stack(f.covariance(), p * m, p * m) : Value());
  s.set("periods", Value::scalar(static_cast<double>(e.periods)));
  s.set("level", Value::scalar(e.level));
  s.set("radius_factor", Value::scalar(e.radius_factor));
  s.set("fs", Value::scalar(e.fs_hz));
  names_and_groups(s, "input", f.inputs());
  names_and_groups(s, "output", f.outputs());
  s.set("noise_level", from_matrix(e.noise_level));
  s.set("output_noise_std", from_vector(e.output_noise_std));
  s.set("output_noise_band_hz", from_vector(e.noise_band_hz));
  s.set("warnings", Value::cellstr(e.warnings));
  return s;
}

FrfEstimate frf_from_value(const Value& s, const std::string& where) {
  if (s.kind != Value::Kind::kStruct || s.numel() != 1)
    fail(where, std::string("expected an FRF struct (from poise_frf, or load of `poise frf --out "
                            "frf.mat`), got ") +
                    kind_name(s));
  FrfEstimate est;
  const Vector freq = matrix_field(s, "freq_hz", where, true, "K × 1 frequencies").reshaped();
  const auto in_names = names_field(s, "input_names", where);
  const auto in_groups = names_field(s, "input_groups", where);
  const auto out_names = names_field(s, "output_names", where);
  const auto out_groups = names_field(s, "output_groups", where);
  if (in_names.size() != in_groups.size() || out_names.size() != out_groups.size())
    fail(where, "fields 'input_groups'/'output_groups': expected one group per name");
  std::vector<Channel> ins, outs;
  for (size_t i = 0; i < in_names.size(); ++i) ins.push_back({in_names[i], in_groups[i]});
  for (size_t i = 0; i < out_names.size(); ++i) outs.push_back({out_names[i], out_groups[i]});
  const Index p = static_cast<Index>(outs.size()), m = static_cast<Index>(ins.size()),
              K = freq.size();
  const auto read3c = [&](const char* name, Index d0, Index d1,
                          bool required) -> std::vector<CMatrix> {
    const Value* v = get(s, name, where, required);
    if (!v || (!required && v->is_empty())) return {};
    const size_t k3 = v->dims.size() >= 3 ? v->dims[2] : 1;
    if (v->kind != Value::Kind::kDouble || v->dims.size() > 3 ||
        static_cast<Index>(v->dims[0]) != d0 || static_cast<Index>(v->dims[1]) != d1 ||
        static_cast<Index>(k3) != K)
      fail(where, std::string("field '") + name + "': expected a " + std::to_string(d0) + "×" +
                      std::to_string(d1) + "×" + std::to_string(K) + " array, got " +
                      dims_string(*v));
    std::vector<CMatrix> out;
    for (Index k = 0; k < K; ++k) {
      CMatrix g(d0, d1);
      for (Index j = 0; j < d1; ++j)
        for (Index i = 0; i < d0; ++i) {
          const size_t idx = static_cast<size_t>(i + d0 * j + d0 * d1 * k);
          g(i, j) = Complex(v->re[idx], v->is_complex() ? v->im[idx] : 0.0);
        }
      require_finite(field_name(where, name), g);
      out.push_back(g);
    }
    return out;
  };
  est.frf = FrfData(freq, read3c("G", p, m, true), ins, outs);
  auto cov = read3c("covariance", p * m, p * m, false);
  if (!cov.empty()) est.frf.set_covariance(std::move(cov));
  est.periods = static_cast<Index>(*scalar_field(s, "periods", where, true, "periods averaged"));
  est.level = scalar_field(s, "level", where, false).value_or(0.95);
  est.radius_factor = scalar_field(s, "radius_factor", where, false).value_or(0.0);
  est.fs_hz = scalar_field(s, "fs", where, false).value_or(0.0);
  est.noise_level = matrix_field(s, "noise_level", where, false);
  est.output_noise_std = matrix_field(s, "output_noise_std", where, false).reshaped();
  est.noise_band_hz = matrix_field(s, "output_noise_band_hz", where, false).reshaped();
  if (est.output_noise_std.size() && est.output_noise_std.size() != p)
    fail(where, "field 'output_noise_std': expected " + std::to_string(p) +
                    " entries (one per output), got " +
                    std::to_string(est.output_noise_std.size()));
  if (est.output_noise_std.size() && !(est.output_noise_std.array() >= 0).all())
    fail(where, "field 'output_noise_std': expected entries ≥ 0");
  if (const Value* w = s.field("warnings"))
    est.warnings = to_names(*w, field_name(where, "warnings"));
  return est;
}

// ---------------------------------------------------------------------------------------------
// Models

Value model_to_value(const StandardPlant& model) {
  const StateSpace& sys = model.system();
  Value s = Value::structure();
  s.set("A", from_matrix(sys.A()));
  s.set("B", from_matrix(sys.B()));
  s.set("C", from_matrix(sys.C()));
  s.set("D", from_matrix(sys.D()));
  s.set("Ts", Value::scalar(sys.ts()));
  names_and_groups(s, "input", sys.inputs());
  names_and_groups(s, "output", sys.outputs());
  return s;
}

StandardPlant model_from_value(const Value& s, const std::string& where) {
  if (s.kind != Value::Kind::kStruct || s.numel() != 1)
    fail(where, std::string("expected a model struct (A, B, C, D, input_groups, output_groups; "
                            "from poise_fit or load of `poise fit --out p.mat`), got ") +
                    kind_name(s));
  const Matrix A = matrix_field(s, "A", where, true, "n × n");
  Matrix B = matrix_field(s, "B", where, true, "n × (nu + nd)");
  Matrix C = matrix_field(s, "C", where, true, "(ny + nz) × n");
  const Matrix D = matrix_field(s, "D", where, true, "(ny + nz) × (nu + nd)");
  std::optional<double> ts = scalar_field(s, "Ts", where, false);
  if (!ts) ts = scalar_field(s, "ts", where, false);
  if (A.rows() == 0) {
    B.resize(0, D.cols());
    C.resize(D.rows(), 0);
  }
  const auto channels = [&](const char* side, Index n) {
    const std::string names_var = std::string(side) + "_names",
                      groups_var = std::string(side) + "_groups";
    const auto names = names_field(s, names_var.c_str(), where);
    const auto groups = names_field(s, groups_var.c_str(), where);
    if (groups.empty())
      fail(where, "missing field '" + groups_var +
                      "' (a cell array of 'u'/'d' or 'y'/'z', one per " +
                      (std::string(side) == "input" ? "column of B" : "row of C") + ")");
    if (static_cast<Index>(groups.size()) != n)
      fail(where, "field '" + groups_var + "': expected " + std::to_string(n) + " entries, got " +
                      std::to_string(groups.size()));
    if (!names.empty() && names.size() != groups.size())
      fail(where, "field '" + names_var + "': expected " + std::to_string(n) + " entries, got " +
                      std::to_string(names.size()));
    std::vector<Channel> c;
    for (size_t i = 0; i < groups.size(); ++i)
      c.push_back({names.empty() ? groups[i] + std::to_string(i + 1) : names[i], groups[i]});
    return c;
  };
  const auto in = channels("input", D.cols());
  const auto out = channels("output", D.rows());
  try {
    return StandardPlant(StateSpace(A, B, C, D, ts.value_or(0.0), in, out));
  } catch (const InvalidArgument& e) {
    fail(where, e.what());
  }
}

Vector model_sensor_noise(const Value& s, const std::string& where) {
  const Value* f = s.field("sensor_noise_m");
  if (!f) return Vector();
  const Vector v = to_matrix(*f, field_name(where, "sensor_noise_m")).reshaped();
  if (!(v.array() > 0).all() || !v.allFinite())
    fail(where, "field 'sensor_noise_m': expected σ > 0 (m) per sensor");
  return v;
}

Value modes_to_value(const std::vector<FittedMode>& modes) {
  Value s = Value::struct_array(modes.size(), {"freq_hz", "damping", "b", "c"});
  for (size_t i = 0; i < modes.size(); ++i) {
    s.set("freq_hz", i, Value::scalar(modes[i].freq_hz));
    s.set("damping", i, Value::scalar(modes[i].damping));
    s.set("b", i, from_vector(modes[i].b));
    s.set("c", i, from_vector(modes[i].c));
  }
  return s;
}

Value fit_report_to_value(const FitReport& r) {
  Value s = Value::structure();
  s.set("status", Value::string(fit_status_name(r.status)));
  s.set("message", Value::string(r.message));
  s.set("iterations", Value::scalar(r.iterations));
  s.set("reweight_passes", Value::scalar(r.reweight_passes));
  s.set("cost", Value::scalar(r.cost));
  s.set("initial_cost", Value::scalar(r.initial_cost));
  s.set("rigid_rank", Value::scalar(static_cast<double>(r.rigid_rank)));
  s.set("rigid_singular_values", from_vector(r.rigid_singular_values));
  s.set("rigid_rank_from_data", Value::logical(r.rigid_rank_from_data));
  s.set("rigid_whitened_singular_values", from_vector(r.rigid_whitened_singular_values));
  s.set("rigid_rank_threshold", Value::scalar(r.rigid_rank_threshold));
  s.set("rigid_rank_decision", Value::string(r.rigid_rank_decision));
  s.set("modes", modes_to_value(r.modes));
  s.set("fraction_within_bound", from_matrix(r.fraction_within_bound));
  s.set("max_error_to_bound", from_matrix(r.max_error_to_bound));
  s.set("rms_relative_error", from_matrix(r.rms_relative_error));
  s.set("residual_peaks_hz", from_vector(r.residual_peaks_hz));
  s.set("sensor_noise_m", from_vector(r.sensor_noise_m));
  return s;
}

Value order_to_value(const OrderSearchResult& o) {
  Value s = Value::structure();
  s.set("chosen_modes", Value::scalar(static_cast<double>(o.chosen_modes)));
  s.set("rigid_rank", Value::scalar(static_cast<double>(o.rigid_rank)));
  s.set("rule", Value::string(o.rule));
  s.set("decision", Value::string(o.decision));
  Value band = Value::matrix(1, 2);
  band.re = {o.band_hz[0], o.band_hz[1]};
  s.set("band_hz", band);
  Value t =
      Value::struct_array(o.table.size(), {"num_modes", "status", "normalized_cost", "cost_ratio",
                                           "fraction_within_bound", "freq_hz", "damping",
                                           "physical", "stable", "accepted", "verdict"});
  for (size_t i = 0; i < o.table.size(); ++i) {
    const OrderCandidate& c = o.table[i];
    const size_t k = c.modes.size();
    Value f = Value::matrix(k, 1), z = Value::matrix(k, 1), ph = Value::matrix(k, 1),
          st = Value::matrix(k, 1);
    ph.kind = st.kind = Value::Kind::kLogical;
    for (size_t j = 0; j < k; ++j) {
      f.re[j] = c.modes[j].freq_hz;
      z.re[j] = c.modes[j].damping;
      ph.re[j] = j < c.physical.size() && c.physical[j];
      st.re[j] = j < c.stable.size() && c.stable[j];
    }
    t.set("num_modes", i, Value::scalar(static_cast<double>(c.num_modes)));
    t.set("status", i, Value::string(fit_status_name(c.status)));
    t.set("normalized_cost", i, Value::scalar(c.normalized_cost));
    t.set("cost_ratio", i, Value::scalar(c.cost_ratio));
    t.set("fraction_within_bound", i, Value::scalar(c.fraction_within_bound));
    t.set("freq_hz", i, f);
    t.set("damping", i, z);
    t.set("physical", i, ph);
    t.set("stable", i, st);
    t.set("accepted", i, Value::logical(c.accepted));
    t.set("verdict", i, Value::string(c.verdict));
  }
  s.set("table", t);
  return s;
}

// ---------------------------------------------------------------------------------------------
// Observers

Value observer_to_value(const ObserverDesign& d, const ObserverChannels& ch) {
  POISE_THROW_UNLESS(d.ok(), "observer: the design failed: " + d.message);
  POISE_THROW_UNLESS(d.ts > 0 && d.M.size() > 0, "observer: expected a discrete design (ts > 0)");
  const AugmentedPlant& a = d.plant;
  const StateSpace sys = discrete_observer_system(d);
  const Index n = d.num_states();
  const Matrix IMC = Matrix::Identity(n, n) - d.M * a.Cy;
  const auto or_default = [](const std::vector<Channel>& c, const char* g, Index k) {
    return c.empty() ? make_channels(g, k, g) : c;
  };
  std::vector<std::string> in, in_g, out, out_g;
  for (const auto& c : or_default(ch.u, "u", d.nu())) in.push_back(c.name), in_g.push_back("u");
  for (const auto& c : or_default(ch.y, "y", d.ny())) in.push_back(c.name), in_g.push_back("y");
  for (const auto& c : or_default(ch.z, "z", d.nz()))
    out.push_back(c.name + "_hat"), out_g.push_back("z_hat");
  for (const auto& c : or_default(ch.d, "d", d.nd()))
    out.push_back(c.name + "_hat"), out_g.push_back("d_hat");
  Value s = Value::structure();
  s.set("A", from_matrix(sys.A()));
  s.set("B", from_matrix(sys.B()));
  s.set("C", from_matrix(sys.C()));
  s.set("D", from_matrix(sys.D()));
  s.set("Ts", Value::scalar(d.ts));
  s.set("input_names", Value::cellstr(in));
  s.set("input_groups", Value::cellstr(in_g));
  s.set("output_names", Value::cellstr(out));
  s.set("output_groups", Value::cellstr(out_g));
  s.set("Phi", from_matrix(IMC * d.Ad));
  s.set("Gamma", from_matrix(IMC * d.Bud - d.M * a.Dyu));
  s.set("Ad", from_matrix(d.Ad));
  s.set("Bd", from_matrix(d.Bud));
  s.set("M", from_matrix(d.M));
  s.set("L", from_matrix(d.L));
  s.set("Ac", from_matrix(a.A));
  s.set("Buc", from_matrix(a.Bu));
  s.set("Bwc", from_matrix(a.Bw));
  s.set("Cy", from_matrix(a.Cy));
  s.set("Cz", from_matrix(a.Cz));
  s.set("Cd", from_matrix(a.Cd));
  s.set("Dyu", from_matrix(a.Dyu));
  s.set("Dzu", from_matrix(a.Dzu));
  s.set("nx", Value::scalar(static_cast<double>(a.nx)));
  s.set("na", Value::scalar(static_cast<double>(a.na)));
  s.set("r", Value::scalar(d.tuning.r));
  s.set("q", Value::scalar(d.tuning.q));
  s.set("q_s", Value::scalar(d.tuning.q_s));
  s.set("R", from_matrix(d.tuning.R));
  s.set("disturbance_model", Value::string(d.disturbance.kind));
  s.set("discrete_poles", from_complex(d.discrete_poles));
  return s;
}

ObserverDesign observer_from_value(const Value& s, const std::string& where) {
  if (s.kind != Value::Kind::kStruct || s.numel() != 1)
    fail(where, std::string("expected an observer struct (from poise_design, or load of "
                            "`poise design --out observer.mat`), got ") +
                    kind_name(s));
  ObserverDesign d;
  AugmentedPlant& a = d.plant;
  d.ts = *scalar_field(s, "Ts", where, true, "the sample time in s");
  if (!(d.ts > 0) || !std::isfinite(d.ts))
    fail(where, "field 'Ts': expected a sample time > 0 (s), got " + format_number(d.ts, 6));
  d.Ad = matrix_field(s, "Ad", where, true, "n × n");
  d.Bud = matrix_field(s, "Bd", where, true, "n × nu");
  d.M = matrix_field(s, "M", where, true, "n × ny");
  d.L = matrix_field(s, "L", where, false);
  a.A = matrix_field(s, "Ac", where, false);
  a.Bu = matrix_field(s, "Buc", where, false);
  a.Bw = matrix_field(s, "Bwc", where, false);
  a.Cy = matrix_field(s, "Cy", where, true, "ny × n");
  a.Cz = matrix_field(s, "Cz", where, true, "nz × n");
  a.Cd = matrix_field(s, "Cd", where, true, "nd × n");
  a.Dyu = matrix_field(s, "Dyu", where, true, "ny × nu");
  a.Dzu = matrix_field(s, "Dzu", where, true, "nz × nu");
  const Index n = d.Ad.rows(), nu = d.Bud.cols(), ny = a.Cy.rows(), nz = a.Cz.rows(),
              nd = a.Cd.rows();
  if (a.A.size() == 0) a.A = Matrix::Zero(n, n);
  if (a.Bu.size() == 0) a.Bu = Matrix::Zero(n, nu);
  const auto shape = [&](const char* name, const Matrix& M, Index r, Index c) {
    if (M.rows() != r || M.cols() != c)
      fail(where, std::string("field '") + name + "': expected " + shape_string(r, c) + ", got " +
                      shape_string(M.rows(), M.cols()));
    require_finite(field_name(where, name), M);
  };
  shape("Ad", d.Ad, n, n);
  shape("Ac", a.A, n, n);
  shape("Bd", d.Bud, n, nu);
  shape("Buc", a.Bu, n, nu);
  shape("M", d.M, n, ny);
  shape("Cy", a.Cy, ny, n);
  shape("Cz", a.Cz, nz, n);
  shape("Cd", a.Cd, nd, n);
  shape("Dyu", a.Dyu, ny, nu);
  shape("Dzu", a.Dzu, nz, nu);
  a.na = static_cast<Index>(scalar_field(s, "na", where, false).value_or(0.0));
  a.nx = static_cast<Index>(scalar_field(s, "nx", where, false).value_or(double(n - a.na)));
  d.tuning.r = scalar_field(s, "r", where, false).value_or(0.0);
  d.tuning.q = scalar_field(s, "q", where, false).value_or(0.0);
  d.tuning.q_s = scalar_field(s, "q_s", where, false).value_or(0.0);
  if (const Value* k = s.field("disturbance_model"); k && k->kind == Value::Kind::kChar)
    d.disturbance.kind = k->text;
  d.discrete_poles = (d.Ad - d.Ad * d.M * a.Cy).eigenvalues();
  d.status = ObserverStatus::kSuccess;
  return d;
}

// ---------------------------------------------------------------------------------------------
// JSON

Value from_json(const nlohmann::json& j) {
  using json = nlohmann::json;
  switch (j.type()) {
    case json::value_t::null:
      return Value();
    case json::value_t::boolean:
      return Value::logical(j.get<bool>());
    case json::value_t::number_integer:
    case json::value_t::number_unsigned:
    case json::value_t::number_float:
      // A non-finite number is written as null (nlohmann's dump), which jsondecode reads as [].
      return std::isfinite(j.get<double>()) ? Value::scalar(j.get<double>()) : Value();
    case json::value_t::string:
      return Value::string(j.get<std::string>());
    case json::value_t::object: {
      Value s = Value::structure();
      for (auto it = j.begin(); it != j.end(); ++it) s.set(valid_name(it.key()), from_json(*it));
      return s;
    }
    case json::value_t::array:
      break;
    default:
      return Value();
  }
  const size_t n = j.size();
  if (n == 0) return Value();
  bool numbers = true, bools = true, objects = true, rows = true;
  bool any_number = false;
  size_t row_len = 0;
  for (size_t i = 0; i < n; ++i) {
    const json& e = j[i];
    any_number = any_number || e.is_number();
    numbers = numbers && (e.is_number() || e.is_null());
    bools = bools && e.is_boolean();
    objects = objects && e.is_object();
    bool row = e.is_array() && !e.empty();
    if (row) {
      for (const json& x : e) row = row && (x.is_number() || x.is_null());
      if (i == 0) row_len = e.size();
      row = row && e.size() == row_len;
    }
    rows = rows && row;
  }
  if (numbers && any_number) {
    Value v = Value::matrix(n, 1);
    for (size_t i = 0; i < n; ++i)
      v.re[i] = j[i].is_null() ? std::numeric_limits<double>::quiet_NaN() : j[i].get<double>();
    return v;
  }
  if (bools) {
    Value v = Value::matrix(n, 1);
    v.kind = Value::Kind::kLogical;
    for (size_t i = 0; i < n; ++i) v.re[i] = j[i].get<bool>();
    return v;
  }
  if (rows) {
    Value v = Value::matrix(n, row_len);
    for (size_t i = 0; i < n; ++i)
      for (size_t k = 0; k < row_len; ++k)
        v.re[i + n * k] =
            j[i][k].is_null() ? std::numeric_limits<double>::quiet_NaN() : j[i][k].get<double>();
    return v;
  }
  if (objects) {
    std::vector<std::string> keys;
    for (auto it = j[0].begin(); it != j[0].end(); ++it) keys.push_back(it.key());
    bool same = true;
    for (size_t i = 1; i < n && same; ++i) {
      same = j[i].size() == keys.size();
      size_t k = 0;
      for (auto it = j[i].begin(); same && it != j[i].end(); ++it, ++k) same = it.key() == keys[k];
    }
    if (same) {
      std::vector<std::string> names;
      for (const auto& k : keys) names.push_back(valid_name(k));
      Value s = Value::struct_array(n, names);
      for (size_t i = 0; i < n; ++i)
        for (size_t k = 0; k < keys.size(); ++k) s.set(names[k], i, from_json(j[i][keys[k]]));
      return s;
    }
  }
  Value c = Value::cell(n, 1);
  for (size_t i = 0; i < n; ++i) c.cells[i] = from_json(j[i]);
  return c;
}

}  // namespace poise::octave
