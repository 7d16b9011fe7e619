// Internal helpers of the io layer's TOML files (toml++): typed reading with messages that name
// the file and the key, and the stage sections shared by the stage and the full configuration.
// Not installed; include only from src/io.
#pragma once

#include <toml++/toml.h>

#include <functional>
#include <string>
#include <vector>

#include "poise/core/error.h"
#include "poise/stage/stage_config.h"

namespace poise::io_detail {

inline std::string type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::string:
      return "string";
    case toml::node_type::integer:
      return "integer";
    case toml::node_type::floating_point:
      return "float";
    case toml::node_type::boolean:
      return "boolean";
    case toml::node_type::array:
      return "array";
    case toml::node_type::table:
      return "table";
    default:
      return "date/time";
  }
}

class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw InvalidArgument(source_ + ": " + key + ": " + what);
  }

  double number(const toml::node& n, const std::string& key) const {
    if (auto v = n.as_floating_point()) return v->get();
    if (auto v = n.as_integer()) return static_cast<double>(v->get());
    fail(key, "expected a number, got " + type_name(n));
  }
  int integer(const toml::node& n, const std::string& key) const {
    if (auto v = n.as_integer()) {
      const auto x = v->get();
      if (x < -1000000000 || x > 1000000000) fail(key, "integer out of range");
      return static_cast<int>(x);
    }
    fail(key, "expected an integer, got " + type_name(n));
  }
  bool boolean(const toml::node& n, const std::string& key) const {
    if (auto v = n.as_boolean()) return v->get();
    fail(key, "expected true or false, got " + type_name(n));
  }
  PlatePoint point(const toml::node& n, const std::string& key) const {
    const toml::array* a = n.as_array();
    if (!a || a->size() != 2) fail(key, "expected [x_m, y_m], got " + type_name(n));
    return {number(*a->get(0), key + "[0]"), number(*a->get(1), key + "[1]")};
  }
  // An array whose every element @p read converts, each named key[i] in errors.
  template <class Read>
  auto elements(const toml::node& n, const std::string& key, const std::string& what,
                Read read) const {
    const toml::array* a = n.as_array();
    if (!a) fail(key, "expected an array of " + what + ", got " + type_name(n));
    std::vector<decltype(read(n, key))> out;
    for (std::size_t i = 0; i < a->size(); ++i)
      out.push_back(read(*a->get(i), key + "[" + std::to_string(i) + "]"));
    return out;
  }
  std::vector<PlatePoint> points(const toml::node& n, const std::string& key) const {
    return elements(n, key, "[x_m, y_m] points",
                    [this](const toml::node& e, const std::string& k) { return point(e, k); });
  }
  std::vector<double> numbers(const toml::node& n, const std::string& key) const {
    return elements(n, key, "numbers",
                    [this](const toml::node& e, const std::string& k) { return number(e, k); });
  }
  const std::string& source() const { return source_; }

 private:
  std::string source_;
};

/// Parses TOML text; a syntax error becomes an InvalidArgument "source:line:column: what".
toml::table parse_toml(const std::string& text, const std::string& source_name);

/// Handles a top-level entry that is not a stage section; returns false when it is unknown.
using OtherSection = std::function<bool(const std::string& section, const toml::node& node)>;

/// Applies the stage sections ([plate], [mesh], [modes], [geometry], [control]) of @p root to
/// @p config, hands every other entry to @p other, refuses unknown ones by name, and validates.
void apply_stage_sections(const toml::table& root, const std::string& source_name,
                          StageConfig& config, const OtherSection& other);

}  // namespace poise::io_detail
