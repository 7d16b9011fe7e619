// The full configuration file (see poise/io/config.h).
#include "poise/io/config.h"

#include <charconv>
#include <functional>
#include <map>
#include <sstream>

#include "poise/io/atomic_file.h"
#include "poise/io/stage_config.h"
#include "toml_util.h"

namespace poise {
namespace {

using io_detail::Reader;
using Setter = std::function<void(const Reader&, const toml::node&, const std::string&, DemoOptions&)>;

Setter num(double DemoOptions::*f) {
  return [f](const Reader& r, const toml::node& n, const std::string& k, DemoOptions& o) {
    o.*f = r.number(n, k);
  };
}
Setter count(Index DemoOptions::*f) {
  return [f](const Reader& r, const toml::node& n, const std::string& k, DemoOptions& o) {
    o.*f = r.integer(n, k);
  };
}

const std::map<std::string, std::map<std::string, Setter>>& schema() {
  static const std::map<std::string, std::map<std::string, Setter>> s = {
      {"identification",
       {{"f0_hz", num(&DemoOptions::f0_hz)},
        {"f_min_hz", num(&DemoOptions::f_min_hz)},
        {"f_max_hz", num(&DemoOptions::f_max_hz)},
        {"excitation_rms_n", num(&DemoOptions::excitation_rms_n)},
        {"transient_periods", count(&DemoOptions::transient_periods)},
        {"periods", count(&DemoOptions::periods)},
        {"sensor_noise_m", num(&DemoOptions::sensor_noise_m)},
        {"seed", Setter([](const Reader& r, const toml::node& n, const std::string& k, DemoOptions& o) {
           const int v = r.integer(n, k);
           if (v < 0) r.fail(k, "expected an integer ≥ 0");
           o.seed = static_cast<std::uint64_t>(v);
         })}}},
      {"observer",
       {{"q", num(&DemoOptions::q)},
        {"q_s", num(&DemoOptions::q_s)},
        {"r_min", num(&DemoOptions::r_min)},
        {"r_max", num(&DemoOptions::r_max)},
        {"r_points", count(&DemoOptions::r_points)}}},
      {"time_domain",
       {{"disturbance_n", num(&DemoOptions::disturbance_n)},
        {"run_s", num(&DemoOptions::run_s)},
        {"transient_s", num(&DemoOptions::transient_s)},
        {"window_s", num(&DemoOptions::window_s)}}}};
  return s;
}

std::string fmt(double v) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

}  // namespace

DemoOptions config_from_toml(const std::string& text, const std::string& source_name) {
  const toml::table root = io_detail::parse_toml(text, source_name);
  const Reader reader(source_name);
  DemoOptions o;
  const auto other = [&](const std::string& section, const toml::node& node) {
    const auto it = schema().find(section);
    if (it == schema().end()) return false;
    const toml::table* table = node.as_table();
    if (!table) reader.fail(section, "expected a section [" + section + "], got " + io_detail::type_name(node));
    for (auto&& [key_name, value] : *table) {
      const std::string key(key_name.str());
      const auto kt = it->second.find(key);
      if (kt == it->second.end()) throw InvalidArgument(source_name + ": unknown key " + section + "." + key);
      kt->second(reader, value, section + "." + key, o);
    }
    return true;
  };
  io_detail::apply_stage_sections(root, source_name, o.stage, other);
  try {
    o.validate();
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(source_name + ": " + e.what());
  }
  return o;
}

DemoOptions config_from_file(const std::string& path) {
  return config_from_toml(read_file(path), path);
}

std::string config_to_toml(const DemoOptions& o) {
  std::ostringstream s;
  s << "# poise configuration: the stage, and how `poise demo` identifies it, designs the\n"
       "# observers and validates them. SI units. Every key is optional; missing keys take the\n"
       "# defaults printed here (`poise config`). Unknown keys are refused by name.\n\n";
  s << stage_config_to_toml(o.stage) << "\n";
  s << "[identification]\n"
    << "f0_hz = " << fmt(o.f0_hz) << "               # multisine resolution: one period is fs/f0 samples\n"
    << "f_min_hz = " << fmt(o.f_min_hz) << "            # lowest excited line (Hz)\n"
    << "f_max_hz = " << fmt(o.f_max_hz) << "          # highest excited line (Hz)\n"
    << "excitation_rms_n = " << fmt(o.excitation_rms_n) << "    # RMS force of the multisine at each input (N)\n"
    << "transient_periods = " << o.transient_periods << "   # periods simulated and dropped before measuring\n"
    << "periods = " << o.periods << "             # measured periods P per experiment (>= 2)\n"
    << "sensor_noise_m = " << fmt(o.sensor_noise_m) << "   # white noise sigma of every sensor per sample (m)\n"
    << "seed = " << o.seed << "                # random phases and noise\n\n";
  s << "[observer]\n"
    << "q = " << fmt(o.q) << "                   # intensity of the disturbance random walk (N^2/s)\n"
    << "q_s = " << fmt(o.q_s) << "              # actuator force noise intensity (N^2 s), > 0 for a stabilizing gain\n"
    << "r_min = " << fmt(o.r_min) << "            # r sweep: smallest sensor noise intensity (m^2 s)\n"
    << "r_max = " << fmt(o.r_max) << "            # r sweep: largest (m^2 s)\n"
    << "r_points = " << o.r_points << "            # r sweep: log-spaced values (>= 2)\n\n";
  s << "[time_domain]\n"
    << "disturbance_n = " << fmt(o.disturbance_n) << "       # amplitude of the constant, 10 Hz and 140 Hz disturbances (N)\n"
    << "run_s = " << fmt(o.run_s) << "               # length of each run (s)\n"
    << "transient_s = " << fmt(o.transient_s) << "       # left out of the metrics (s)\n"
    << "window_s = " << fmt(o.window_s) << "         # MA/MSD window, an exposure time (s)\n";
  return s.str();
}

}  // namespace poise
