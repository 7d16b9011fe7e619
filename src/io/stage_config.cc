// The stage configuration file in TOML (see poise/io/stage_config.h).
#include "poise/io/stage_config.h"

#include <toml++/toml.h>

#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>

#include "poise/core/error.h"
#include "poise/core/format.h"
#include "poise/io/atomic_file.h"
#include "toml_util.h"

namespace poise {
namespace {

using io_detail::Reader;
using io_detail::type_name;

using Setter =
    std::function<void(const Reader&, const toml::node&, const std::string&, StageConfig&)>;

const std::map<std::string, std::map<std::string, Setter>>& schema() {
  static const std::map<std::string, std::map<std::string, Setter>> s = [] {
    std::map<std::string, std::map<std::string, Setter>> m;
    auto num = [](double StageConfig::*f) {
      return Setter([f](const Reader& r, const toml::node& n, const std::string& k,
                        StageConfig& c) { c.*f = r.number(n, k); });
    };
    auto integer = [](int StageConfig::*f) {
      return Setter([f](const Reader& r, const toml::node& n, const std::string& k,
                        StageConfig& c) { c.*f = r.integer(n, k); });
    };
    auto boolean = [](bool StageConfig::*f) {
      return Setter([f](const Reader& r, const toml::node& n, const std::string& k,
                        StageConfig& c) { c.*f = r.boolean(n, k); });
    };
    auto point = [](PlatePoint StageConfig::*f) {
      return Setter([f](const Reader& r, const toml::node& n, const std::string& k,
                        StageConfig& c) { c.*f = r.point(n, k); });
    };
    auto points = [](std::vector<PlatePoint> StageConfig::*f) {
      return Setter([f](const Reader& r, const toml::node& n, const std::string& k,
                        StageConfig& c) { c.*f = r.points(n, k); });
    };
    m["plate"] = {{"length_x_m", num(&StageConfig::length_x_m)},
                  {"length_y_m", num(&StageConfig::length_y_m)},
                  {"thickness_m", num(&StageConfig::thickness_m)},
                  {"youngs_modulus_pa", num(&StageConfig::youngs_modulus_pa)},
                  {"poisson_ratio", num(&StageConfig::poisson_ratio)},
                  {"density_kg_m3", num(&StageConfig::density_kg_m3)},
                  {"rotary_inertia", boolean(&StageConfig::rotary_inertia)}};
    m["mesh"] = {{"elements_x", integer(&StageConfig::elements_x)},
                 {"elements_y", integer(&StageConfig::elements_y)}};
    m["modes"] = {
        {"num_flexible_modes", integer(&StageConfig::num_flexible_modes)},
        {"damping_ratio", num(&StageConfig::damping_ratio)},
        {"damping_per_mode", Setter([](const Reader& r, const toml::node& n, const std::string& k,
                                       StageConfig& c) { c.damping_per_mode = r.numbers(n, k); })}};
    m["geometry"] = {{"actuators", points(&StageConfig::actuators)},
                     {"sensors", points(&StageConfig::sensors)},
                     {"poi", point(&StageConfig::poi)},
                     {"disturbance", point(&StageConfig::disturbance)}};
    m["control"] = {{"fs_hz", num(&StageConfig::fs_hz)},
                    {"bandwidth_hz", num(&StageConfig::bandwidth_hz)},
                    {"computational_delay", boolean(&StageConfig::computational_delay)},
                    {"integrator_ratio", num(&StageConfig::integrator_ratio)},
                    {"lead_ratio", num(&StageConfig::lead_ratio)},
                    {"lowpass_ratio", num(&StageConfig::lowpass_ratio)},
                    {"auto_notch", boolean(&StageConfig::auto_notch)},
                    {"notch_threshold", num(&StageConfig::notch_threshold)}};
    return m;
  }();
  return s;
}

// Numbers in the shortest form that reads back exactly. TOML would need a decimal point to keep
// a value a float on re-reading, but integers are accepted for every number key, so "10000" is
// fine as it is.
std::string toml_point(PlatePoint p) {
  return "[" + format_exact(p.x_m) + ", " + format_exact(p.y_m) + "]";
}

std::string toml_points(const std::vector<PlatePoint>& pts) {
  std::string s = "[";
  for (std::size_t i = 0; i < pts.size(); ++i) s += (i ? ", " : "") + toml_point(pts[i]);
  return s + "]";
}

}  // namespace

namespace io_detail {

toml::table parse_toml(const std::string& text, const std::string& source_name) {
  try {
    return toml::parse(text, source_name);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << source_name << ":" << e.source().begin.line << ":" << e.source().begin.column << ": "
       << e.description();
    throw InvalidArgument(os.str());
  }
}

void apply_stage_sections(const toml::table& root, const std::string& source_name,
                          StageConfig& config, const OtherSection& other) {
  const Reader reader(source_name);
  const auto& sch = schema();
  for (auto&& [section_key, node] : root) {
    const std::string section(section_key.str());
    const auto it = sch.find(section);
    if (it == sch.end()) {
      if (other && other(section, node)) continue;
      throw InvalidArgument(
          source_name + ": unknown " +
          std::string(node.is_table() ? "section [" + section + "]" : "key " + section));
    }
    const toml::table* table = node.as_table();
    if (!table)
      reader.fail(section, "expected a section [" + section + "], got " + type_name(node));
    for (auto&& [key_name, value] : *table) {
      const std::string key(key_name.str());
      const auto kt = it->second.find(key);
      if (kt == it->second.end()) {
        throw InvalidArgument(source_name + ": unknown key " + section + "." + key);
      }
      kt->second(reader, value, section + "." + key, config);
    }
  }
  try {
    config.validate();
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(source_name + ": " + e.what());
  }
}

}  // namespace io_detail

StageConfig stage_config_from_toml(const std::string& text, const std::string& source_name) {
  StageConfig config = default_stage_config();
  io_detail::apply_stage_sections(io_detail::parse_toml(text, source_name), source_name, config,
                                  {});
  return config;
}

StageConfig stage_config_from_file(const std::string& path) {
  return stage_config_from_toml(read_file(path), path);
}

std::string stage_config_to_toml(const StageConfig& c) {
  std::ostringstream o;
  o << "# poise stage configuration: an equivalent homogeneous plate (Kirchhoff, BFS elements),\n"
       "# its modes, the actuator/sensor geometry and the rigid-body feedback. Coordinates in\n"
       "# metres from the plate centre; every key is optional (missing keys take the "
       "defaults).\n\n";
  o << "[plate]\n"
    << "length_x_m = " << format_exact(c.length_x_m) << "          # side along x (m)\n"
    << "length_y_m = " << format_exact(c.length_y_m) << "          # side along y (m)\n"
    << "thickness_m = " << format_exact(c.thickness_m) << "        # thickness h (m)\n"
    << "youngs_modulus_pa = " << format_exact(c.youngs_modulus_pa)
    << "  # equivalent E (Pa): D = E h^3 / (12 (1 - nu^2))\n"
    << "poisson_ratio = " << format_exact(c.poisson_ratio) << "       # nu, in (-1, 0.5)\n"
    << "density_kg_m3 = " << format_exact(c.density_kg_m3)
    << "       # equivalent density (kg/m^3)\n"
    << "rotary_inertia = " << (c.rotary_inertia ? "true" : "false")
    << "     # rho h^3/12 rotary inertia in the mass matrix\n\n";
  o << "[mesh]\n"
    << "elements_x = " << c.elements_x << "  # BFS elements along x (>= 2)\n"
    << "elements_y = " << c.elements_y << "  # BFS elements along y (>= 2)\n\n";
  o << "[modes]\n"
    << "num_flexible_modes = " << c.num_flexible_modes << "  # flexible modes retained\n"
    << "damping_ratio = " << format_exact(c.damping_ratio)
    << "      # modal damping of every flexible mode\n"
    << "damping_per_mode = [";
  for (std::size_t i = 0; i < c.damping_per_mode.size(); ++i) {
    o << (i ? ", " : "") << format_exact(c.damping_per_mode[i]);
  }
  o << "]  # overrides for the first flexible modes\n\n";
  o << "[geometry]\n"
    << "actuators = " << toml_points(c.actuators) << "  # force actuators [x_m, y_m] (>= 3)\n"
    << "sensors = " << toml_points(c.sensors) << "  # position sensors [x_m, y_m] (>= 3)\n"
    << "poi = " << toml_point(c.poi) << "  # point of interest (output z)\n"
    << "disturbance = " << toml_point(c.disturbance)
    << "  # where the disturbance force d acts\n\n";
  o << "[control]\n"
    << "fs_hz = " << format_exact(c.fs_hz) << "              # sample rate (Hz)\n"
    << "bandwidth_hz = " << format_exact(c.bandwidth_hz)
    << "          # crossover of each rigid-body loop (Hz)\n"
    << "computational_delay = " << (c.computational_delay ? "true" : "false")
    << "  # apply the controller output one sample late\n"
    << "integrator_ratio = " << format_exact(c.integrator_ratio)
    << "     # integrator corner / bandwidth\n"
    << "lead_ratio = " << format_exact(c.lead_ratio) << "            # lead pole / lead zero\n"
    << "lowpass_ratio = " << format_exact(c.lowpass_ratio)
    << "         # 2nd-order low-pass / bandwidth\n"
    << "auto_notch = " << (c.auto_notch ? "true" : "false")
    << "         # notch the most dangerous resonance of each loop\n"
    << "notch_threshold = " << format_exact(c.notch_threshold)
    << "      # estimated peak loop gain that calls for a notch\n";
  return o.str();
}

}  // namespace poise
