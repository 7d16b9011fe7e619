#include "poise/io/report.h"

#include <string_view>

#include "poise/core/error.h"
#include "poise/io/atomic_file.h"

// Generated at build time by report/embed.mjs (report/CMakeLists.txt).
namespace poise::report_assets {
std::string report_template();
}

namespace poise {
namespace {

using nlohmann::json;

constexpr std::string_view kDataMarker = "@POISE_DATA@";

std::string type_name(const json& j) { return j.type_name(); }

// A numeric array of exactly n entries (null stands for NaN, as nlohmann::json writes it).
void require_numbers(const json& j, std::size_t n, const std::string& where) {
  POISE_THROW_UNLESS(j.is_array(), where + ": expected an array of " + std::to_string(n) +
                                       " numbers, got " + type_name(j));
  POISE_THROW_UNLESS(j.size() == n, where + ": expected " + std::to_string(n) + " numbers, got " +
                                        std::to_string(j.size()));
  for (std::size_t k = 0; k < n; ++k)
    POISE_THROW_UNLESS(
        j[k].is_number() || j[k].is_null(),
        where + "[" + std::to_string(k) + "]: expected a number, got " + type_name(j[k]));
}

std::size_t require_array(const json& j, const std::string& where) {
  POISE_THROW_UNLESS(j.is_array(), where + ": expected an array, got " + type_name(j));
  return j.size();
}

// [outputs][inputs][lines] of numbers.
void require_cube(const json& j, std::size_t no, std::size_t ni, std::size_t nf,
                  const std::string& where) {
  POISE_THROW_UNLESS(j.is_array() && j.size() == no,
                     where + ": expected an array of " + std::to_string(no) + " outputs, got " +
                         (j.is_array() ? std::to_string(j.size()) + " entries" : type_name(j)));
  for (std::size_t i = 0; i < no; ++i) {
    const std::string wi = where + "[" + std::to_string(i) + "]";
    POISE_THROW_UNLESS(j[i].is_array() && j[i].size() == ni,
                       wi + ": expected an array of " + std::to_string(ni) + " inputs");
    for (std::size_t k = 0; k < ni; ++k)
      require_numbers(j[i][k], nf, wi + "[" + std::to_string(k) + "]");
  }
}

const json& member(const json& obj, const char* key, const std::string& where) {
  POISE_THROW_UNLESS(obj.contains(key), where + "." + key + ": missing");
  return obj.at(key);
}

}  // namespace

void validate_report_data(const json& data) {
  POISE_THROW_UNLESS(data.is_object(),
                     "report data: expected a JSON object, got " + type_name(data));
  if (data.contains("title"))
    POISE_THROW_UNLESS(data["title"].is_string(),
                       "title: expected a string, got " + type_name(data["title"]));
  for (const char* key :
       {"stage", "excitation", "frf", "models", "error_response", "error_response_measured",
        "tradeoff", "time_domain", "metrics", "settings", "moving"}) {
    if (data.contains(key))
      POISE_THROW_UNLESS(data[key].is_object(),
                         std::string(key) + ": expected an object, got " + type_name(data[key]));
  }
  std::size_t no = 0, ni = 0;
  if (data.contains("frf")) {
    const json& f = data["frf"];
    const std::size_t nf = require_array(member(f, "freq_hz", "frf"), "frf.freq_hz");
    require_numbers(f["freq_hz"], nf, "frf.freq_hz");
    no = require_array(member(f, "outputs", "frf"), "frf.outputs");
    ni = require_array(member(f, "inputs", "frf"), "frf.inputs");
    require_cube(member(f, "re", "frf"), no, ni, nf, "frf.re");
    require_cube(member(f, "im", "frf"), no, ni, nf, "frf.im");
    if (f.contains("bound")) require_cube(f["bound"], no, ni, nf, "frf.bound");
  }
  if (data.contains("models")) {
    const json& m = data["models"];
    const std::size_t nf = require_array(member(m, "freq_hz", "models"), "models.freq_hz");
    require_numbers(m["freq_hz"], nf, "models.freq_hz");
    for (const auto& [name, model] : m.items()) {
      if (name == "freq_hz") continue;
      const std::string where = "models." + name;
      POISE_THROW_UNLESS(m[name].is_object(), where + ": expected an object");
      if (!data.contains("frf")) {  // sizes from the model itself
        const json& re = member(m[name], "re", where);
        no = require_array(re, where + ".re");
        ni = no ? require_array(re[0], where + ".re[0]") : 0;
      }
      require_cube(member(m[name], "re", where), no, ni, nf, where + ".re");
      require_cube(member(m[name], "im", where), no, ni, nf, where + ".im");
    }
  }
}

std::string render_report(const json& data) {
  validate_report_data(data);
  // Invalid UTF-8 in a string is replaced rather than aborting the report.
  const std::string text = data.dump(-1, ' ', false, json::error_handler_t::replace);
  std::string page = report_assets::report_template();
  const std::size_t at = page.find(kDataMarker);
  if (at == std::string::npos)
    throw std::logic_error("report template: data marker missing (report/embed.mjs)");
  std::string embedded;
  embedded.reserve(text.size() + text.size() / 64);
  // '<' only occurs inside JSON strings, where \u003c means the same character; without it the
  // text could close the <script> element ("</script>") or open a comment ("<!--").
  for (char c : text) {
    if (c == '<')
      embedded += "\\u003c";
    else
      embedded += c;
  }
  page.replace(at, kDataMarker.size(), embedded);
  return page;
}

void write_report(const json& data, const std::filesystem::path& out_html) {
  write_file_atomic(out_html, render_report(data));
}

json read_report_data(const std::filesystem::path& path) {
  const std::string text = read_file(path);
  json data;
  try {
    data = json::parse(text);
  } catch (const json::parse_error& e) {
    throw InvalidArgument(path.string() + ": not valid JSON (" + e.what() + ")");
  }
  try {
    validate_report_data(data);
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(path.string() + ": " + e.what());
  }
  return data;
}

}  // namespace poise
