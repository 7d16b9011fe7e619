/// @file
/// The scan trajectory of a moving point of interest: in a scanner the point of exposure and
/// the immersion hood sweep over the wafer as the stage moves under them. The path ρ(t) is a
/// meander of scan lines along x at constant speed, joined by semicircular turnarounds at the
/// same speed, so the velocity is continuous and its magnitude constant:
///
///     line i (i = 0 … L−1):  y = y_min + i Δy,  Δy = (y_max − y_min)/(L − 1),
///                            x from x_min to x_max (i even) or back (i odd);
///     turnaround:            a half circle of radius Δy/2 beyond the line's end, centred at
///                            (x_end, y_i + Δy/2), taking π Δy/(2v).
///
/// Only the relative position of the hood and the POI on the plate moves; the plate's own
/// out-of-plane dynamics and its feedback are those of the stage (the in-plane motion of the
/// stage is not modelled).
#pragma once

#include <array>

#include "poise/core/types.h"
#include "poise/stage/stage_config.h"

namespace poise {

/// The meander (TOML section [scan]).
struct ScanSpec {
  /// @var x_min_m
  /// Lower x bound of the scanned area (the wafer), m, in plate coordinates.
  /// @var x_max_m
  /// Upper x bound of the scanned area (m).
  /// @var y_min_m
  /// Lower y bound of the scanned area (m): the first scan line.
  /// @var y_max_m
  /// Upper y bound of the scanned area (m): the last scan line when lines ≥ 2.
  double x_min_m = -0.15, x_max_m = 0.15, y_min_m = -0.15, y_max_m = 0.15;
  Index lines = 7;          ///< scan lines along x (≥ 1; 1: one line at y_min)
  double speed_m_s = 0.25;  ///< constant speed along the path (> 0)
  /// Throws InvalidArgument naming the key ("scan.lines: expected ≥ 1, got 0").
  void validate() const;
  /// Field-wise equality.
  bool operator==(const ScanSpec&) const = default;
};

/// The path of a ScanSpec, immutable.
class ScanPath {
 public:
  /// Validates @p spec.
  explicit ScanPath(const ScanSpec& spec);
  /// The validated spec.
  const ScanSpec& spec() const { return spec_; }
  /// Total time of the meander (s).
  double duration_s() const { return duration_; }
  /// The line spacing Δy (m; 0 for one line).
  double line_spacing_m() const { return dy_; }
  /// ρ(t); t is clamped to [0, duration_s()]. Throws InvalidArgument for a t that is not finite.
  PlatePoint position(double t) const;
  /// The bounding box of the path including the turnarounds: {x_min, x_max, y_min, y_max}.
  std::array<double, 4> extent() const;
  /// Throws InvalidArgument when the path (with its turnarounds) leaves the plate of @p stage.
  void check_on_plate(const StageConfig& stage) const;
  /// Samples ρ(k/fs) for k = 0 … N−1, N = num_samples(fs): an N×2 matrix [x y] (m).
  Matrix sample(double fs_hz) const;
  /// N = ⌊duration_s() · fs_hz⌋ + 1; throws InvalidArgument unless fs_hz is finite and > 0.
  Index num_samples(double fs_hz) const;

 private:
  ScanSpec spec_;
  double dy_ = 0.0, line_s_ = 0.0, turn_s_ = 0.0, duration_ = 0.0;
};

}  // namespace poise
