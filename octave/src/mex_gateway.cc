// The MEX function poise_gateway for MATLAB (the R2018a interleaved-complex API: build with
// `mex -R2018a`, or with Octave's `mkoctfile --mex -DMX_HAS_INTERLEAVED_COMPLEX=1
// -DPOISE_MEX_FOR_OCTAVE`, what `mkoctfile --mex -R2018a` does for a single file): mxArray
// to and from the API-neutral values of value.h, and poise's errors as errors with their
// identifiers. The functions are in functions.cc, shared with the oct-file (oct_gateway.cc).
#include <mex.h>

#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "value.h"

#if !MX_HAS_INTERLEAVED_COMPLEX
#error \
    "poise_gateway needs the interleaved-complex API: mex -R2018a (Octave: -DMX_HAS_INTERLEAVED_COMPLEX=1)"
#endif

#if defined(POISE_MEX_FOR_OCTAVE)
// What `mkoctfile --mex -R2018a` links in: Octave takes a MEX file for one on the
// interleaved-complex API when it defines this symbol, and otherwise hands it separate-complex
// arrays (on which mxGetComplexDoubles aborts). MATLAB's `mex -R2018a` needs no such symbol.
extern "C" {
extern const int __mx_has_interleaved_complex__;
const int __mx_has_interleaved_complex__ = 1;
}
#endif

namespace {

using poise::octave::Value;

// An mxArray made by a conversion, destroyed unless handed over.
struct Owned {
  mxArray* p = nullptr;
  ~Owned() {
    if (p) mxDestroyArray(p);
  }
};

std::vector<std::size_t> dims_of(const mxArray* a) {
  const mwSize n = mxGetNumberOfDimensions(a);
  const mwSize* d = mxGetDimensions(a);
  return std::vector<std::size_t>(d, d + n);
}

std::string rtrim(std::string s) {
  s.erase(s.find_last_not_of(' ') + 1);
  return s;
}

Value to_value(const mxArray* a, const std::string& what) {
  Value out;
  if (mxIsChar(a)) {
    const std::size_t rows = mxGetM(a), cols = mxGetN(a);
    const mxChar* c = mxGetChars(a);
    std::vector<std::string> lines(rows);
    for (std::size_t i = 0; i < rows; ++i)
      for (std::size_t j = 0; j < cols; ++j) lines[i] += static_cast<char>(c[i + rows * j]);
    if (rows <= 1) return Value::string(rows ? lines[0] : std::string());
    for (auto& l : lines) l = rtrim(l);
    return Value::cellstr(lines);
  }
  if (mxIsLogical(a)) {
    out.kind = Value::Kind::kLogical;
    out.dims = dims_of(a);
    const mxLogical* l = mxGetLogicals(a);
    out.re.assign(l, l + mxGetNumberOfElements(a));
    return out;
  }
  if (mxIsNumeric(a)) {
    if (!mxIsDouble(a) || mxIsSparse(a)) {
      // Other numeric classes and sparse arrays: as double, full (the MAT readers convert too).
      mxArray* in = const_cast<mxArray*>(a);
      Owned d, f;
      if (mxIsSparse(a)) {
        mexCallMATLAB(1, &f.p, 1, &in, "full");
        in = f.p;
      }
      if (!mxIsDouble(in)) {
        mexCallMATLAB(1, &d.p, 1, &in, "double");
        in = d.p;
      }
      return to_value(in, what);
    }
    out.dims = dims_of(a);
    const std::size_t n = mxGetNumberOfElements(a);
    if (mxIsComplex(a)) {
      const mxComplexDouble* z = mxGetComplexDoubles(a);
      out.re.resize(n);
      out.im.resize(n);
      for (std::size_t i = 0; i < n; ++i) {
        out.re[i] = z[i].real;
        out.im[i] = z[i].imag;
      }
    } else {
      const mxDouble* x = mxGetDoubles(a);
      out.re.assign(x, x + n);
    }
    return out;
  }
  if (mxIsCell(a)) {
    out.kind = Value::Kind::kCell;
    out.dims = dims_of(a);
    for (std::size_t i = 0; i < mxGetNumberOfElements(a); ++i) {
      const mxArray* c = mxGetCell(a, static_cast<mwIndex>(i));
      out.cells.push_back(c ? to_value(c, what + "{" + std::to_string(i + 1) + "}") : Value());
    }
    return out;
  }
  if (mxIsStruct(a)) {
    out.kind = Value::Kind::kStruct;
    out.dims = dims_of(a);
    const int nf = mxGetNumberOfFields(a);
    for (int f = 0; f < nf; ++f) out.field_names.push_back(mxGetFieldNameByNumber(a, f));
    const std::size_t ne = mxGetNumberOfElements(a);
    out.field_values.resize(static_cast<std::size_t>(nf) * ne);
    for (std::size_t e = 0; e < ne; ++e)
      for (int f = 0; f < nf; ++f) {
        const mxArray* v = mxGetFieldByNumber(a, static_cast<mwIndex>(e), f);
        // An object in a struct (the frd of poise_frf's result, the ss of poise_design's) is
        // none of poise's fields and reads as empty.
        if (v && !mxIsClass(v, "function_handle") &&
            (mxIsNumeric(v) || mxIsChar(v) || mxIsLogical(v) || mxIsCell(v) || mxIsStruct(v)))
          out.field_values[static_cast<std::size_t>(f) + nf * e] =
              to_value(v, what + "." + out.field_names[static_cast<std::size_t>(f)]);
      }
    return out;
  }
  throw std::invalid_argument(what + ": expected a number, string, cell or struct, got " +
                              mxGetClassName(a));
}

mxArray* to_mx(const Value& v) {
  std::vector<mwSize> d(v.dims.begin(), v.dims.end());
  const mwSize nd = static_cast<mwSize>(d.size());
  switch (v.kind) {
    case Value::Kind::kDouble: {
      if (v.is_complex()) {
        // complex(re, im) from two real arrays instead of writing the interleaved data of an
        // mxCOMPLEX array: Octave 7.3's MEX layer corrupts its heap when a MEX file fills a
        // complex array it created (mxCreateNumericArray(…, mxCOMPLEX) + mxGetComplexDoubles;
        // the same with `mkoctfile --mex -R2018a`), while reading complex inputs works.
        // complex() is the same call in MATLAB.
        mxArray* parts[2] = {mxCreateNumericArray(nd, d.data(), mxDOUBLE_CLASS, mxREAL),
                             mxCreateNumericArray(nd, d.data(), mxDOUBLE_CLASS, mxREAL)};
        if (!v.re.empty()) {
          std::memcpy(mxGetDoubles(parts[0]), v.re.data(), v.re.size() * sizeof(double));
          std::memcpy(mxGetDoubles(parts[1]), v.im.data(), v.im.size() * sizeof(double));
        }
        mxArray* a = nullptr;
        mexCallMATLAB(1, &a, 2, parts, "complex");
        mxDestroyArray(parts[0]);
        mxDestroyArray(parts[1]);
        return a;
      }
      mxArray* a = mxCreateNumericArray(nd, d.data(), mxDOUBLE_CLASS, mxREAL);
      if (!v.re.empty()) std::memcpy(mxGetDoubles(a), v.re.data(), v.re.size() * sizeof(double));
      return a;
    }
    case Value::Kind::kLogical: {
      mxArray* a = mxCreateLogicalArray(nd, d.data());
      mxLogical* l = mxGetLogicals(a);
      for (std::size_t i = 0; i < v.re.size(); ++i) l[i] = v.re[i] != 0;
      return a;
    }
    case Value::Kind::kChar:
      return mxCreateString(v.text.c_str());
    case Value::Kind::kCell: {
      mxArray* a = mxCreateCellArray(nd, d.data());
      for (std::size_t i = 0; i < v.cells.size(); ++i)
        mxSetCell(a, static_cast<mwIndex>(i), to_mx(v.cells[i]));
      return a;
    }
    case Value::Kind::kStruct: {
      std::vector<const char*> names;
      for (const auto& n : v.field_names) names.push_back(n.c_str());
      const int nf = static_cast<int>(names.size());
      mxArray* a = mxCreateStructArray(nd, d.data(), nf, names.data());
      for (std::size_t e = 0; e < v.numel(); ++e)
        for (int f = 0; f < nf; ++f)
          mxSetFieldByNumber(a, static_cast<mwIndex>(e), f,
                             to_mx(v.field_values[static_cast<std::size_t>(f) + nf * e]));
      return a;
    }
  }
  return mxCreateDoubleMatrix(0, 0, mxREAL);
}

}  // namespace

void mexFunction(int nlhs, mxArray* plhs[], int nrhs, const mxArray* prhs[]) {
  // mexErrMsgIdAndTxt does not return (in MATLAB it may skip C++ destructors): it is called
  // after every C++ object of the call is gone, with the message kept in static storage.
  static std::string id, message;
  id.clear();
  message.clear();
  {
    poise::octave::CallResult r;
    try {
      if (nrhs < 1 || !mxIsChar(prhs[0]))
        throw std::invalid_argument("poise_gateway: expected a function name first");
      std::vector<Value> in;
      for (int i = 1; i < nrhs; ++i)
        in.push_back(to_value(prhs[i], "argument " + std::to_string(i)));
      r = poise::octave::call(to_value(prhs[0], "function").text, in, nlhs);
    } catch (const std::exception& e) {
      r.error_id = "poise:InvalidArgument";
      r.error_message = e.what();
    }
    if (r.error_id.empty()) {
      const std::size_t n = std::min<std::size_t>(r.outputs.size(), nlhs < 1 ? 1 : nlhs);
      for (std::size_t i = 0; i < n; ++i) plhs[i] = to_mx(r.outputs[i]);
    } else {
      id = r.error_id;
      message = r.error_message;
    }
  }
  if (!id.empty()) mexErrMsgIdAndTxt(id.c_str(), "%s", message.c_str());
}
