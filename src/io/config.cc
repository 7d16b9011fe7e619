// The full configuration file (see poise/io/config.h).
#include "poise/io/config.h"

#include <functional>
#include <map>
#include <sstream>

#include "poise/core/format.h"
#include "poise/io/atomic_file.h"
#include "poise/io/stage_config.h"
#include "poise/pipeline/scan.h"
#include "toml_util.h"

namespace poise {
namespace {

using io_detail::Reader;
using Setter =
    std::function<void(const Reader&, const toml::node&, const std::string&, DemoOptions&)>;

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
        {"seed",
         Setter([](const Reader& r, const toml::node& n, const std::string& k, DemoOptions& o) {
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

using ScanSetter =
    std::function<void(const Reader&, const toml::node&, const std::string&, ScanOptions&)>;

ScanSetter scan_num(double ScanOptions::*f) {
  return [f](const Reader& r, const toml::node& n, const std::string& k, ScanOptions& o) {
    o.*f = r.number(n, k);
  };
}
ScanSetter path_num(double ScanSpec::*f) {
  return [f](const Reader& r, const toml::node& n, const std::string& k, ScanOptions& o) {
    o.path.*f = r.number(n, k);
  };
}
ScanSetter scan_count(Index ScanOptions::*f) {
  return [f](const Reader& r, const toml::node& n, const std::string& k, ScanOptions& o) {
    o.*f = r.integer(n, k);
  };
}

const std::map<std::string, ScanSetter>& scan_schema() {
  static const std::map<std::string, ScanSetter> s = {
      {"x_min_m", path_num(&ScanSpec::x_min_m)},
      {"x_max_m", path_num(&ScanSpec::x_max_m)},
      {"y_min_m", path_num(&ScanSpec::y_min_m)},
      {"y_max_m", path_num(&ScanSpec::y_max_m)},
      {"speed_m_s", path_num(&ScanSpec::speed_m_s)},
      {"lines", ScanSetter([](const Reader& r, const toml::node& n, const std::string& k,
                              ScanOptions& o) { o.path.lines = r.integer(n, k); })},
      {"grid_x", scan_count(&ScanOptions::grid_x)},
      {"grid_y", scan_count(&ScanOptions::grid_y)},
      {"schedule_spacing_m", scan_num(&ScanOptions::schedule_spacing_m)},
      {"hood_force_n", scan_num(&ScanOptions::hood_force_n)},
      {"max_speed_m_s", scan_num(&ScanOptions::max_speed_m_s)},
      {"transient_s", scan_num(&ScanOptions::transient_s)}};
  return s;
}

// Parses every section into @p o (and [scan] into @p scan), then validates both.
void parse_config(const std::string& text, const std::string& source_name, DemoOptions& o,
                  ScanOptions& scan) {
  const toml::table root = io_detail::parse_toml(text, source_name);
  const Reader reader(source_name);
  const auto other = [&](const std::string& section, const toml::node& node) {
    if (section == "scan") {
      const toml::table* table = node.as_table();
      if (!table)
        reader.fail(section, "expected a section [scan], got " + io_detail::type_name(node));
      for (auto&& [key_name, value] : *table) {
        const std::string key(key_name.str());
        const auto kt = scan_schema().find(key);
        if (kt == scan_schema().end())
          throw InvalidArgument(source_name + ": unknown key scan." + key);
        kt->second(reader, value, "scan." + key, scan);
      }
      return true;
    }
    const auto it = schema().find(section);
    if (it == schema().end()) return false;
    const toml::table* table = node.as_table();
    if (!table)
      reader.fail(section,
                  "expected a section [" + section + "], got " + io_detail::type_name(node));
    for (auto&& [key_name, value] : *table) {
      const std::string key(key_name.str());
      const auto kt = it->second.find(key);
      if (kt == it->second.end())
        throw InvalidArgument(source_name + ": unknown key " + section + "." + key);
      kt->second(reader, value, section + "." + key, o);
    }
    return true;
  };
  io_detail::apply_stage_sections(root, source_name, o.stage, other);
  scan.base = o;
  try {
    o.validate();
    scan.validate();
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(source_name + ": " + e.what());
  }
}

}  // namespace

DemoOptions config_from_toml(const std::string& text, const std::string& source_name) {
  DemoOptions o;
  ScanOptions scan;
  parse_config(text, source_name, o, scan);
  return o;
}

ScanOptions scan_config_from_toml(const std::string& text, const std::string& source_name) {
  DemoOptions o;
  ScanOptions scan;
  parse_config(text, source_name, o, scan);
  return scan;
}

ScanOptions scan_config_from_file(const std::string& path) {
  return scan_config_from_toml(read_file(path), path);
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
    << "f0_hz = " << format_exact(o.f0_hz)
    << "               # multisine resolution: one period is fs/f0 samples\n"
    << "f_min_hz = " << format_exact(o.f_min_hz) << "            # lowest excited line (Hz)\n"
    << "f_max_hz = " << format_exact(o.f_max_hz) << "          # highest excited line (Hz)\n"
    << "excitation_rms_n = " << format_exact(o.excitation_rms_n)
    << "    # RMS force of the multisine at each input (N)\n"
    << "transient_periods = " << o.transient_periods
    << "   # periods simulated and dropped before measuring\n"
    << "periods = " << o.periods << "             # measured periods P per experiment (>= 2)\n"
    << "sensor_noise_m = " << format_exact(o.sensor_noise_m)
    << "   # white noise sigma of every sensor per sample (m)\n"
    << "seed = " << o.seed << "                # random phases and noise\n\n";
  s << "[observer]\n"
    << "q = " << format_exact(o.q)
    << "                   # intensity of the disturbance random walk (N^2/s)\n"
    << "q_s = " << format_exact(o.q_s)
    << "              # actuator force noise intensity (N^2 s), > 0 for a stabilizing gain\n"
    << "r_min = " << format_exact(o.r_min)
    << "            # r sweep: smallest sensor noise intensity (m^2 s)\n"
    << "r_max = " << format_exact(o.r_max) << "            # r sweep: largest (m^2 s)\n"
    << "r_points = " << o.r_points << "            # r sweep: log-spaced values (>= 2)\n\n";
  s << "[time_domain]\n"
    << "disturbance_n = " << format_exact(o.disturbance_n)
    << "       # amplitude of the constant, 10 Hz and 140 Hz disturbances (N)\n"
    << "run_s = " << format_exact(o.run_s) << "               # length of each run (s)\n"
    << "transient_s = " << format_exact(o.transient_s) << "       # left out of the metrics (s)\n"
    << "window_s = " << format_exact(o.window_s)
    << "         # MA/MSD window, an exposure time (s)\n\n";
  const ScanOptions sc;
  s << "[scan]                # poise scan: the POI and the hood moving over the wafer\n"
    << "x_min_m = " << format_exact(sc.path.x_min_m)
    << "           # scanned area (m, plate coordinates)\n"
    << "x_max_m = " << format_exact(sc.path.x_max_m)
    << "            # (the turnarounds reach half a line spacing beyond x)\n"
    << "y_min_m = " << format_exact(sc.path.y_min_m) << "           # the first scan line\n"
    << "y_max_m = " << format_exact(sc.path.y_max_m) << "            # the last scan line\n"
    << "lines = " << sc.path.lines
    << "             # scan lines along x, joined by half-circle turnarounds\n"
    << "speed_m_s = " << format_exact(sc.path.speed_m_s)
    << "        # constant speed along the path (m/s)\n"
    << "grid_x = " << sc.grid_x
    << "            # identified positions along x over the path's extent\n"
    << "grid_y = " << sc.grid_y << "            # identified positions along y\n"
    << "schedule_spacing_m = " << format_exact(sc.schedule_spacing_m)
    << "  # grid of the scheduled observer's designs (m)\n"
    << "hood_force_n = " << format_exact(sc.hood_force_n)
    << "      # constant force of the moving hood (N)\n"
    << "max_speed_m_s = " << format_exact(sc.max_speed_m_s)
    << "     # speed of the stability check along the scan (m/s)\n"
    << "transient_s = " << format_exact(sc.transient_s)
    << "     # left out of the scan's metrics (s)\n";
  return s.str();
}

}  // namespace poise
