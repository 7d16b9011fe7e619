// The meander of a moving POI (see scan.h).
#include "poise/stage/scan.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "poise/core/error.h"
#include "poise/core/format.h"

namespace poise {
namespace {

void require(bool ok, const std::string& key, const std::string& expected, double got) {
  if (!ok) throw InvalidArgument(key + ": expected " + expected + ", got " + format_number(got));
}

}  // namespace

void ScanSpec::validate() const {
  for (double v : {x_min_m, x_max_m, y_min_m, y_max_m, speed_m_s}) {
    require(std::isfinite(v), "scan", "finite values", v);
  }
  require(x_max_m > x_min_m, "scan.x_max_m", "> scan.x_min_m = " + format_number(x_min_m), x_max_m);
  require(lines >= 1 && lines <= 100000, "scan.lines", "in [1, 100000]",
          static_cast<double>(lines));
  if (lines >= 2) {
    require(y_max_m > y_min_m, "scan.y_max_m", "> scan.y_min_m = " + format_number(y_min_m),
            y_max_m);
  }
  require(speed_m_s > 0.0, "scan.speed_m_s", "> 0", speed_m_s);
}

ScanPath::ScanPath(const ScanSpec& spec) : spec_(spec) {
  spec_.validate();
  dy_ = spec_.lines >= 2 ? (spec_.y_max_m - spec_.y_min_m) / static_cast<double>(spec_.lines - 1)
                         : 0.0;
  line_s_ = (spec_.x_max_m - spec_.x_min_m) / spec_.speed_m_s;
  turn_s_ = M_PI * 0.5 * dy_ / spec_.speed_m_s;
  duration_ =
      static_cast<double>(spec_.lines) * line_s_ + static_cast<double>(spec_.lines - 1) * turn_s_;
  require(duration_ <= 3600.0, "scan", "a meander of at most an hour", duration_);
}

PlatePoint ScanPath::position(double t) const {
  POISE_THROW_UNLESS(std::isfinite(t), "ScanPath::position: t must be finite");
  t = std::clamp(t, 0.0, duration_);
  const double cycle = line_s_ + turn_s_;
  Index i = static_cast<Index>(std::floor(t / cycle));
  i = std::min(i, spec_.lines - 1);
  double tau = t - static_cast<double>(i) * cycle;
  const bool forward = i % 2 == 0;
  const double y = spec_.y_min_m + static_cast<double>(i) * dy_;
  const double v = spec_.speed_m_s;
  if (tau <= line_s_ || i == spec_.lines - 1) {
    tau = std::min(tau, line_s_);
    return forward ? PlatePoint{spec_.x_min_m + v * tau, y}
                   : PlatePoint{spec_.x_max_m - v * tau, y};
  }
  // The half circle: angle θ = π (τ − line)/turn from the line's end around its centre.
  const double th = M_PI * (tau - line_s_) / turn_s_, radius = 0.5 * dy_;
  const double x_end = forward ? spec_.x_max_m : spec_.x_min_m;
  const double sx = forward ? 1.0 : -1.0;
  return {x_end + sx * radius * std::sin(th), y + radius * (1.0 - std::cos(th))};
}

std::array<double, 4> ScanPath::extent() const {
  const double out = spec_.lines >= 2 ? 0.5 * dy_ : 0.0;
  const double x_lo = spec_.lines >= 3 ? spec_.x_min_m - out : spec_.x_min_m;
  return {x_lo, spec_.x_max_m + out, spec_.y_min_m,
          spec_.lines >= 2 ? spec_.y_max_m : spec_.y_min_m};
}

void ScanPath::check_on_plate(const StageConfig& stage) const {
  const auto e = extent();
  const double hx = 0.5 * stage.length_x_m, hy = 0.5 * stage.length_y_m;
  if (e[0] < -hx || e[1] > hx || e[2] < -hy || e[3] > hy) {
    throw InvalidArgument("scan: the path, with its turnarounds, covers x in [" +
                          format_number(e[0]) + ", " + format_number(e[1]) + "] m, y in [" +
                          format_number(e[2]) + ", " + format_number(e[3]) +
                          "] m, which leaves the " + format_number(stage.length_x_m) + "×" +
                          format_number(stage.length_y_m) + " m plate");
  }
}

Index ScanPath::num_samples(double fs_hz) const {
  POISE_THROW_UNLESS(std::isfinite(fs_hz) && fs_hz > 0.0, "scan: fs_hz: expected > 0");
  return static_cast<Index>(std::floor(duration_ * fs_hz)) + 1;
}

Matrix ScanPath::sample(double fs_hz) const {
  const Index n = num_samples(fs_hz);
  Matrix p(n, 2);
  for (Index k = 0; k < n; ++k) {
    const PlatePoint q = position(static_cast<double>(k) / fs_hz);
    p(k, 0) = q.x_m;
    p(k, 1) = q.y_m;
  }
  return p;
}

}  // namespace poise
