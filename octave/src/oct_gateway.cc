// The oct-file poise_gateway: octave_value to and from the API-neutral values of value.h, and
// poise's errors as Octave errors with their identifiers. The functions are in functions.cc;
// the .m files of octave/inst call this gateway and carry the help texts.
#include <octave/oct-map.h>
#include <octave/oct.h>
#include <octave/ov-struct.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "value.h"

namespace {

using poise::octave::Value;

std::vector<std::size_t> dims_of(const dim_vector& d) {
  std::vector<std::size_t> out;
  for (int i = 0; i < d.ndims(); ++i) out.push_back(static_cast<std::size_t>(d(i)));
  return out;
}

dim_vector dim_vector_of(const std::vector<std::size_t>& d) {
  dim_vector out;
  out.resize(static_cast<int>(d.size()));
  for (std::size_t i = 0; i < d.size(); ++i)
    out(static_cast<int>(i)) = static_cast<octave_idx_type>(d[i]);
  return out;
}

std::string rtrim(std::string s) {
  s.erase(s.find_last_not_of(' ') + 1);
  return s;
}

Value field_value(const octave_value& v);

Value to_value(const octave_value& v, const std::string& what) {
  Value out;
  if (v.is_string()) {
    const charMatrix m = v.char_matrix_value();
    if (m.rows() <= 1) return Value::string(m.rows() ? m.row_as_string(0) : std::string());
    std::vector<std::string> rows;
    for (octave_idx_type i = 0; i < m.rows(); ++i) rows.push_back(rtrim(m.row_as_string(i)));
    return Value::cellstr(rows);
  }
  if (v.islogical()) {
    const boolNDArray a = v.bool_array_value();
    out.kind = Value::Kind::kLogical;
    out.dims = dims_of(a.dims());
    out.re.assign(a.data(), a.data() + a.numel());
    return out;
  }
  if (v.isnumeric()) {
    out.dims = dims_of(v.dims());
    if (v.iscomplex()) {
      const ComplexNDArray a = v.complex_array_value();
      out.re.resize(static_cast<std::size_t>(a.numel()));
      out.im.resize(out.re.size());
      for (octave_idx_type i = 0; i < a.numel(); ++i) {
        out.re[static_cast<std::size_t>(i)] = a(i).real();
        out.im[static_cast<std::size_t>(i)] = a(i).imag();
      }
    } else {
      const NDArray a = v.array_value();
      out.re.assign(a.data(), a.data() + a.numel());
    }
    return out;
  }
  if (v.iscell()) {
    const Cell c = v.cell_value();
    out.kind = Value::Kind::kCell;
    out.dims = dims_of(c.dims());
    for (octave_idx_type i = 0; i < c.numel(); ++i)
      out.cells.push_back(to_value(c(i), what + "{" + std::to_string(i + 1) + "}"));
    return out;
  }
  if (v.isstruct()) {
    const octave_map m = v.map_value();
    out.kind = Value::Kind::kStruct;
    out.dims = dims_of(m.dims());
    const string_vector keys = m.fieldnames();
    for (octave_idx_type f = 0; f < keys.numel(); ++f) out.field_names.push_back(keys(f));
    const std::size_t nf = out.field_names.size();
    out.field_values.resize(nf * static_cast<std::size_t>(m.numel()));
    for (std::size_t f = 0; f < nf; ++f) {
      const Cell c = m.contents(out.field_names[f]);
      for (octave_idx_type e = 0; e < c.numel(); ++e)
        out.field_values[f + nf * static_cast<std::size_t>(e)] = field_value(c(e));
    }
    return out;
  }
  throw std::invalid_argument(what + ": expected a number, string, cell or struct, got " +
                              v.class_name());
}

// A struct's field: an object in it (the frd of poise_frf's result, the ss of poise_design's)
// is none of poise's fields and reads as empty.
Value field_value(const octave_value& v) {
  if (v.isobject() || v.is_classdef_object() || v.is_function_handle()) return Value();
  return to_value(v, "field");
}

octave_value to_octave(const Value& v) {
  const dim_vector dv = dim_vector_of(v.dims);
  switch (v.kind) {
    case Value::Kind::kDouble: {
      if (v.is_complex()) {
        ComplexNDArray a(dv);
        for (octave_idx_type i = 0; i < a.numel(); ++i)
          a(i) = Complex(v.re[static_cast<std::size_t>(i)], v.im[static_cast<std::size_t>(i)]);
        return a;
      }
      NDArray a(dv);
      for (octave_idx_type i = 0; i < a.numel(); ++i) a(i) = v.re[static_cast<std::size_t>(i)];
      return a;
    }
    case Value::Kind::kLogical: {
      boolNDArray a(dv);
      for (octave_idx_type i = 0; i < a.numel(); ++i) a(i) = v.re[static_cast<std::size_t>(i)] != 0;
      return a;
    }
    case Value::Kind::kChar:
      return octave_value(v.text);
    case Value::Kind::kCell: {
      Cell c(dv);
      for (octave_idx_type i = 0; i < c.numel(); ++i)
        c(i) = to_octave(v.cells[static_cast<std::size_t>(i)]);
      return c;
    }
    case Value::Kind::kStruct: {
      const std::size_t nf = v.field_names.size();
      if (v.numel() == 1) {
        octave_scalar_map m;
        for (std::size_t f = 0; f < nf; ++f)
          m.assign(v.field_names[f], to_octave(v.field_values[f]));
        return m;
      }
      octave_map m(dv);
      for (std::size_t f = 0; f < nf; ++f) {
        Cell c(dv);
        for (octave_idx_type e = 0; e < c.numel(); ++e)
          c(e) = to_octave(v.field_values[f + nf * static_cast<std::size_t>(e)]);
        m.setfield(v.field_names[f], c);
      }
      return m;
    }
  }
  return octave_value();
}

}  // namespace

DEFUN_DLD(poise_gateway, args, nargout,
          "-*- texinfo -*-\n"
          "@deftypefn {} {[@dots{}] =} poise_gateway (@var{function}, @dots{})\n"
          "The compiled part of the poise package; call poise_frf, poise_fit, poise_design,\n"
          "poise_auto, poise_observer_run, poise_simulate, poise_read_record or\n"
          "poise_write_record instead.\n"
          "@end deftypefn") {
  std::string id, message;
  octave_value_list out;
  {
    poise::octave::CallResult r;
    try {
      if (args.length() < 1 || !args(0).is_string())
        throw std::invalid_argument("poise_gateway: expected a function name first");
      std::vector<Value> in;
      for (int i = 1; i < args.length(); ++i)
        in.push_back(to_value(args(i), "argument " + std::to_string(i)));
      r = poise::octave::call(args(0).string_value(), in, nargout);
    } catch (const std::exception& e) {
      r.error_id = "poise:InvalidArgument";
      r.error_message = e.what();
    }
    if (r.error_id.empty()) {
      for (const Value& v : r.outputs) out.append(to_octave(v));
    } else {
      id = r.error_id;
      message = r.error_message;
    }
  }
  if (!id.empty()) error_with_id(id.c_str(), "%s", message.c_str());
  return out;
}
