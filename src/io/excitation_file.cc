#include "poise/io/excitation_file.h"

#include <cmath>
#include <string>
#include <vector>

#include "json_util.h"
#include "poise/io/atomic_file.h"

namespace poise {

using io_detail::fail;
using json = nlohmann::json;

void save_excitation_json(const std::filesystem::path& path, const Multisine& ms) {
  const auto vec = [](const Vector& v) {
    return std::vector<double>(v.data(), v.data() + v.size());
  };
  json j;
  j["format"] = "poise.excitation";
  j["version"] = 1;
  j["fs_hz"] = ms.fs_hz;
  j["period"] = ms.period;
  j["crest_factor"] = ms.crest_factor;
  j["line_bins"] = ms.line_bins;
  j["line_freq_hz"] = vec(ms.line_freq_hz);
  j["amplitudes"] = vec(ms.amplitudes);
  j["phases"] = vec(ms.phases);
  j["signal"] = vec(ms.signal);
  write_file_atomic(path, j.dump() + "\n");
}

Multisine load_excitation_json(const std::filesystem::path& path) {
  const json j = io_detail::parse_json_file(path);
  if (!j.is_object() || j.value("format", "") != "poise.excitation")
    fail(path, "'format': expected \"poise.excitation\" (written by poise excite)");
  Multisine ms;
  try {
    ms.fs_hz = j.at("fs_hz").get<double>();
    ms.period = j.at("period").get<Index>();
    ms.crest_factor = j.value("crest_factor", 0.0);
    ms.line_bins = j.at("line_bins").get<std::vector<Index>>();
    const auto sig = j.at("signal").get<std::vector<double>>();
    ms.signal = Eigen::Map<const Vector>(sig.data(), static_cast<Index>(sig.size()));
    const auto f = j.at("line_freq_hz").get<std::vector<double>>();
    ms.line_freq_hz = Eigen::Map<const Vector>(f.data(), static_cast<Index>(f.size()));
    for (const char* key : {"amplitudes", "phases"}) {
      if (!j.contains(key)) continue;
      const auto v = j.at(key).get<std::vector<double>>();
      (std::string(key) == "amplitudes" ? ms.amplitudes : ms.phases) =
          Eigen::Map<const Vector>(v.data(), static_cast<Index>(v.size()));
    }
  } catch (const json::exception& e) {
    fail(path, std::string("malformed excitation: ") + e.what());
  }
  if (!(std::isfinite(ms.fs_hz) && ms.fs_hz > 0)) fail(path, "'fs_hz': expected a rate > 0 (Hz)");
  if (ms.period < 4) fail(path, "'period': expected at least 4 samples");
  if (ms.signal.size() != ms.period)
    fail(path, "'signal': must hold one period ('period' = " + std::to_string(ms.period) +
                   " samples), got " + std::to_string(ms.signal.size()));
  if (!ms.signal.allFinite()) fail(path, "'signal': expected finite samples");
  if (ms.line_bins.empty() || ms.line_bins.size() != static_cast<size_t>(ms.line_freq_hz.size()))
    fail(path,
         "'line_bins' and 'line_freq_hz': expected as many bins as frequencies, at least one");
  for (const Index k : ms.line_bins)
    if (k < 1 || 2 * k >= ms.period)
      fail(path, "'line_bins': bin " + std::to_string(k) + " outside 1 … period/2 − 1");
  return ms;
}

}  // namespace poise
