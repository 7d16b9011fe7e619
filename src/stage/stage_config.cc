#include "poise/stage/stage_config.h"

#include <cmath>
#include <sstream>
#include <string>

#include "poise/core/error.h"
#include "poise/core/format.h"

namespace poise {
namespace {

void require_positive(const std::string& key, double v) {
  if (!(std::isfinite(v) && v > 0.0)) {
    throw InvalidArgument(key + ": expected > 0, got " + format_number(v));
  }
}

void require_min_int(const std::string& key, int v, int min) {
  if (v < min) {
    throw InvalidArgument(key + ": expected ≥ " + std::to_string(min) + ", got " +
                          std::to_string(v));
  }
}

void require_damping(const std::string& key, double v) {
  if (!(std::isfinite(v) && v >= 0.0 && v < 1.0)) {
    throw InvalidArgument(key + ": expected in [0, 1), got " + format_number(v));
  }
}

std::string point_string(PlatePoint p) {
  return "(" + format_number(p.x_m) + ", " + format_number(p.y_m) + ")";
}

void require_on_plate(const std::string& key, PlatePoint p, double lx, double ly) {
  const double tol = 1e-12 * std::max(lx, ly);
  const bool finite = std::isfinite(p.x_m) && std::isfinite(p.y_m);
  if (!finite || std::abs(p.x_m) > 0.5 * lx + tol || std::abs(p.y_m) > 0.5 * ly + tol) {
    throw InvalidArgument(key + ": " + point_string(p) + " is off the " + format_number(lx) + "×" +
                          format_number(ly) + " m plate");
  }
}

// Rigid-body geometry rows [1, y, −x]; the points must span heave, roll and pitch.
void require_spanning(const std::string& key, const std::vector<PlatePoint>& points, double lx,
                      double ly) {
  if (points.size() < 3) {
    throw InvalidArgument(key + ": expected at least 3, got " + std::to_string(points.size()));
  }
  for (std::size_t i = 0; i < points.size(); ++i) {
    require_on_plate(key + "[" + std::to_string(i) + "]", points[i], lx, ly);
  }
  Matrix G(static_cast<Index>(points.size()), 3);
  const double scale = std::max(lx, ly);
  for (std::size_t i = 0; i < points.size(); ++i) {
    G.row(static_cast<Index>(i)) << 1.0, points[i].y_m / scale, -points[i].x_m / scale;
  }
  Eigen::JacobiSVD<Matrix> svd(G);
  const Vector s = svd.singularValues();
  if (s(2) <= 1e-6 * s(0)) {
    throw InvalidArgument(key +
                          ": the points lie on one line and cannot determine heave, roll "
                          "and pitch");
  }
}

}  // namespace

double StageConfig::damping_of_mode(Index i) const {
  if (i >= 0 && i < static_cast<Index>(damping_per_mode.size())) {
    return damping_per_mode[static_cast<std::size_t>(i)];
  }
  return damping_ratio;
}

void StageConfig::validate() const {
  require_positive("plate.length_x_m", length_x_m);
  require_positive("plate.length_y_m", length_y_m);
  require_positive("plate.thickness_m", thickness_m);
  require_positive("plate.youngs_modulus_pa", youngs_modulus_pa);
  if (!(std::isfinite(poisson_ratio) && poisson_ratio > -1.0 && poisson_ratio < 0.5)) {
    throw InvalidArgument("plate.poisson_ratio: expected in (-1, 0.5), got " +
                          format_number(poisson_ratio));
  }
  require_positive("plate.density_kg_m3", density_kg_m3);
  require_min_int("mesh.elements_x", elements_x, 2);
  require_min_int("mesh.elements_y", elements_y, 2);
  if (static_cast<long long>(elements_x) * elements_y > 40000) {
    throw InvalidArgument("mesh: expected elements_x·elements_y ≤ 40000, got " +
                          std::to_string(static_cast<long long>(elements_x) * elements_y));
  }
  require_min_int("modes.num_flexible_modes", num_flexible_modes, 1);
  const long long dofs = 4LL * (elements_x + 1) * (elements_y + 1);
  if (num_flexible_modes + 3 > dofs / 2) {
    throw InvalidArgument("modes.num_flexible_modes: expected ≤ " + std::to_string(dofs / 2 - 3) +
                          " for a " + std::to_string(elements_x) + "×" +
                          std::to_string(elements_y) + " mesh, got " +
                          std::to_string(num_flexible_modes));
  }
  require_damping("modes.damping_ratio", damping_ratio);
  if (static_cast<int>(damping_per_mode.size()) > num_flexible_modes) {
    throw InvalidArgument("modes.damping_per_mode: expected at most num_flexible_modes = " +
                          std::to_string(num_flexible_modes) + " entries, got " +
                          std::to_string(damping_per_mode.size()));
  }
  for (std::size_t i = 0; i < damping_per_mode.size(); ++i) {
    require_damping("modes.damping_per_mode[" + std::to_string(i) + "]", damping_per_mode[i]);
  }
  require_spanning("geometry.actuators", actuators, length_x_m, length_y_m);
  require_spanning("geometry.sensors", sensors, length_x_m, length_y_m);
  require_on_plate("geometry.poi", poi, length_x_m, length_y_m);
  require_on_plate("geometry.disturbance", disturbance, length_x_m, length_y_m);
  require_positive("control.fs_hz", fs_hz);
  require_positive("control.bandwidth_hz", bandwidth_hz);
  if (bandwidth_hz * lowpass_ratio >= 0.5 * fs_hz) {
    throw InvalidArgument(
        "control.bandwidth_hz: expected bandwidth_hz·lowpass_ratio below the "
        "Nyquist frequency " +
        format_number(0.5 * fs_hz) + " Hz, got " + format_number(bandwidth_hz * lowpass_ratio) +
        " Hz");
  }
  require_positive("control.integrator_ratio", integrator_ratio);
  if (!(std::isfinite(lead_ratio) && lead_ratio >= 1.0)) {
    throw InvalidArgument("control.lead_ratio: expected ≥ 1, got " + format_number(lead_ratio));
  }
  require_positive("control.lowpass_ratio", lowpass_ratio);
}

StageConfig default_stage_config() { return StageConfig{}; }

}  // namespace poise
