// The API-neutral value (value.h): construction and struct fields.
#include "value.h"

#include <stdexcept>
#include <utility>

namespace poise::octave {

Value Value::matrix(std::size_t rows, std::size_t cols) { return array({rows, cols}, false); }

Value Value::array(std::vector<std::size_t> dims, bool complex) {
  Value v;
  v.kind = Kind::kDouble;
  v.dims = std::move(dims);
  while (v.dims.size() < 2) v.dims.push_back(1);
  v.re.assign(v.numel(), 0.0);
  if (complex) v.im.assign(v.numel(), 0.0);
  return v;
}

Value Value::scalar(double x) {
  Value v = matrix(1, 1);
  v.re[0] = x;
  return v;
}

Value Value::logical(bool b) {
  Value v = matrix(1, 1);
  v.kind = Kind::kLogical;
  v.re[0] = b ? 1.0 : 0.0;
  return v;
}

Value Value::string(const std::string& s) {
  Value v;
  v.kind = Kind::kChar;
  v.dims = {s.empty() ? 0u : 1u, s.size()};
  v.text = s;
  return v;
}

Value Value::cell(std::size_t rows, std::size_t cols) {
  Value v;
  v.kind = Kind::kCell;
  v.dims = {rows, cols};
  v.cells.resize(rows * cols);
  return v;
}

Value Value::cellstr(const std::vector<std::string>& s) {
  Value v = cell(s.size(), s.empty() ? 0 : 1);
  for (std::size_t i = 0; i < s.size(); ++i) v.cells[i] = string(s[i]);
  return v;
}

Value Value::structure() {
  Value v;
  v.kind = Kind::kStruct;
  v.dims = {1, 1};
  return v;
}

Value Value::struct_array(std::size_t n, const std::vector<std::string>& names) {
  Value v;
  v.kind = Kind::kStruct;
  v.dims = {n, 1};
  v.field_names = names;
  v.field_values.resize(n * names.size());
  return v;
}

const Value* Value::field(const std::string& name, std::size_t e) const {
  if (kind != Kind::kStruct || e >= numel()) return nullptr;
  for (std::size_t f = 0; f < field_names.size(); ++f)
    if (field_names[f] == name) return &field_values[f + field_names.size() * e];
  return nullptr;
}

void Value::set(const std::string& name, Value v) {
  for (std::size_t f = 0; f < field_names.size(); ++f)
    if (field_names[f] == name) {
      field_values[f] = std::move(v);
      return;
    }
  field_names.push_back(name);
  field_values.push_back(std::move(v));
}

void Value::set(const std::string& name, std::size_t e, Value v) {
  for (std::size_t f = 0; f < field_names.size(); ++f)
    if (field_names[f] == name) {
      field_values[f + field_names.size() * e] = std::move(v);
      return;
    }
  throw std::logic_error("struct array: no field " + name);
}

}  // namespace poise::octave
