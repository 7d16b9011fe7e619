// The values that cross between Octave or MATLAB and poise's functions, in neither API's types:
// a numeric (real or complex), logical or char array, a cell array, or a struct (array). Each
// API has one thin conversion file (oct_gateway.cc: octave_value, mex_gateway.cc: mxArray); the
// functions themselves (functions.cc) see only these values and poise's types.
//
// Arrays are column-major with their dimensions, as in both APIs: element (i, j, k) of a
// d0 × d1 × d2 array is at i + d0·(j + d1·k).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace poise::octave {

struct Value {
  enum class Kind { kDouble, kLogical, kChar, kCell, kStruct };
  Kind kind = Kind::kDouble;
  /// At least two dimensions (an empty double is 0 × 0).
  std::vector<std::size_t> dims = {0, 0};
  /// kDouble and kLogical: the real parts (logical as 0/1), numel entries.
  std::vector<double> re;
  /// kDouble: the imaginary parts, numel entries, or empty for a real array.
  std::vector<double> im;
  /// kChar: the characters of a row (a char matrix arrives as a cell of its rows).
  std::string text;
  /// kCell: the elements, column-major.
  std::vector<Value> cells;
  /// kStruct: the field names, and numel × fields values, element e's field f at
  /// f + fields·e.
  std::vector<std::string> field_names;
  std::vector<Value> field_values;

  std::size_t numel() const {
    std::size_t n = 1;
    for (std::size_t d : dims) n *= d;
    return n;
  }
  bool is_complex() const { return kind == Kind::kDouble && !im.empty(); }
  bool is_empty() const { return numel() == 0; }

  // Construction.
  static Value matrix(std::size_t rows, std::size_t cols);          ///< a real rows × cols zero
  static Value array(std::vector<std::size_t> dims, bool complex);  ///< zeros
  static Value scalar(double v);
  static Value logical(bool v);
  static Value string(const std::string& s);
  static Value cell(std::size_t rows, std::size_t cols);
  static Value cellstr(const std::vector<std::string>& s);  ///< a column cell of strings
  static Value structure();                                 ///< a 1 × 1 struct, no fields
  /// A struct array of @p n elements (n × 1) with the given fields, all empty.
  static Value struct_array(std::size_t n, const std::vector<std::string>& names);

  // Structs: the field of element @p e, nullptr when there is no such field.
  const Value* field(const std::string& name, std::size_t e = 0) const;
  /// Sets (adds) field @p name of a 1 × 1 struct.
  void set(const std::string& name, Value v);
  /// Sets field @p name of element @p e of a struct array (the field must exist).
  void set(const std::string& name, std::size_t e, Value v);
};

/// What a call returns: its outputs, or an error with an identifier ("poise:InvalidArgument")
/// and the library's message.
struct CallResult {
  std::vector<Value> outputs;
  std::string error_id;  ///< empty: success
  std::string error_message;
};

/// Runs the function @p name ("frf", "fit", "design", "auto", "observer_run", "read_record",
/// "write_record", "simulate") on @p args. Never throws: every error, the library's and a
/// caller's, comes back in the result with its identifier.
CallResult call(const std::string& name, const std::vector<Value>& args, int nargout);

}  // namespace poise::octave
