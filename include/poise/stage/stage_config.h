/// @file
/// The configuration of the virtual prototype wafer stage: plate, mesh, modes, geometry and
/// feedback. Plain values with defaults; StageConfig::validate() checks them. The TOML form
/// (poise/io/stage_config.h) uses the section and key names given with each field.
#pragma once

#include <vector>

#include "poise/core/types.h"

namespace poise {

/// A point on the plate's mid-plane: origin at the plate centre, x along length_x_m, y along
/// length_y_m, in metres. The plate covers |x| ≤ length_x_m/2, |y| ≤ length_y_m/2.
struct PlatePoint {
  double x_m = 0.0;  ///< x coordinate (m)
  double y_m = 0.0;  ///< y coordinate (m)
  /// Exact equality of both coordinates.
  bool operator==(const PlatePoint&) const = default;
};

/// Everything that defines a Stage. The defaults (default_stage_config()) describe the
/// prototype: a 600 × 600 × 60 mm lightweight stage modelled as an equivalent homogeneous plate
/// of 12.5 kg whose first flexible mode (torsion) lies near 120 Hz.
struct StageConfig {
  // ---- [plate] -----------------------------------------------------------------------------
  /// plate.length_x_m: side along x (m). Default 0.6.
  double length_x_m = 0.6;
  /// plate.length_y_m: side along y (m). Default 0.6.
  double length_y_m = 0.6;
  /// plate.thickness_m: thickness h (m). Default 0.06.
  double thickness_m = 0.06;
  /// plate.youngs_modulus_pa: equivalent Young's modulus E (Pa) of the homogeneous plate that
  /// has the bending stiffness D = E h³ / (12 (1 − ν²)) of the ribbed design. Default 7.0e8.
  double youngs_modulus_pa = 7.0e8;
  /// plate.poisson_ratio: ν, in (−1, 0.5). Default 0.3.
  double poisson_ratio = 0.3;
  /// plate.density_kg_m3: equivalent density ρ (kg/m³), mass = ρ h Lx Ly. Default 580
  /// (12.53 kg).
  double density_kg_m3 = 580.0;
  /// plate.rotary_inertia: include the rotary inertia ρ h³/12 (w_x² + w_y²) in the mass
  /// matrix (Rayleigh plate), so that the roll/pitch inertias equal those of the solid plate,
  /// m (L² + h²)/12. Default true. The classical free-plate reference values assume false.
  bool rotary_inertia = true;

  // ---- [mesh] ------------------------------------------------------------------------------
  /// mesh.elements_x: number of Bogner–Fox–Schmit elements along x (≥ 2). Default 16.
  int elements_x = 16;
  /// mesh.elements_y: number of elements along y (≥ 2). Default 16.
  int elements_y = 16;

  // ---- [modes] -----------------------------------------------------------------------------
  /// modes.num_flexible_modes: flexible modes computed and retained in the modal model (≥ 1).
  /// Default 20 (the default stage reaches beyond 1.5 kHz).
  int num_flexible_modes = 20;
  /// modes.damping_ratio: modal damping ratio ζ of every flexible mode, in [0, 1). Default 0.01.
  double damping_ratio = 0.01;
  /// modes.damping_per_mode: optional overrides ζ_i for the first flexible modes (in order);
  /// the remaining modes take damping_ratio. Default empty.
  std::vector<double> damping_per_mode;

  // ---- [geometry] --------------------------------------------------------------------------
  /// geometry.actuators: out-of-plane force actuators (≥ 3, not all on one line). Default four
  /// near the corners, (±0.25, ±0.25).
  std::vector<PlatePoint> actuators = {{0.25, 0.25}, {-0.25, 0.25}, {-0.25, -0.25}, {0.25, -0.25}};
  /// geometry.sensors: out-of-plane position sensors (≥ 3, not all on one line). Default four
  /// at the edges, 20 mm inside, in a rotationally symmetric pattern off the mid-lines.
  std::vector<PlatePoint> sensors = {{0.28, 0.15}, {-0.15, 0.28}, {-0.28, -0.15}, {0.15, -0.28}};
  /// geometry.poi: the point of interest (an off-centre die). Default (0.12, 0.09), off the
  /// node lines of the first flexible modes.
  PlatePoint poi = {0.12, 0.09};
  /// geometry.disturbance: where the disturbance force d (the immersion hood, and the
  /// identification actuator) acts. Default: the POI.
  PlatePoint disturbance = {0.12, 0.09};

  // ---- [control] ---------------------------------------------------------------------------
  /// control.fs_hz: controller sample rate (Hz). Default 10000.
  double fs_hz = 10000.0;
  /// control.bandwidth_hz: target crossover frequency f_c of each rigid-body loop (Hz).
  /// Default 30.
  double bandwidth_hz = 30.0;
  /// control.computational_delay: apply the controller output one sample late. Default false.
  bool computational_delay = false;
  /// control.integrator_ratio: integrator corner f_i = ratio · f_c. Default 0.1.
  double integrator_ratio = 0.1;
  /// control.lead_ratio: the lead zero sits at f_c/√ratio and its pole at f_c·√ratio (maximum
  /// phase lead at f_c). Default 16 (zero f_c/4, pole 4 f_c, 62° lead).
  double lead_ratio = 16.0;
  /// control.lowpass_ratio: second-order low-pass (ζ = 0.7) at ratio · f_c. Default 10.
  double lowpass_ratio = 10.0;
  /// control.auto_notch: per loop, a notch at the flexible mode whose estimated resonance peak
  /// in the loop gain, |C(jω_i)|/(m_j ω_i²) · |r_i|/(2ζ_i) with r_i the mode's residue relative
  /// to the rigid-body one, is the largest, when that peak exceeds notch_threshold. Default true.
  bool auto_notch = true;
  /// control.notch_threshold: estimated peak loop gain above which a loop gets its notch.
  /// Default 0.3.
  double notch_threshold = 0.3;

  /// Throws InvalidArgument naming the key, what was expected and what came, e.g.
  /// "plate.thickness_m: expected > 0, got -0.01",
  /// "geometry.sensors[2]: (0.4, 0) is off the 0.6×0.6 m plate",
  /// "geometry.sensors: expected at least 3, got 2".
  void validate() const;

  /// The damping ratio of flexible mode @p i (0-based): damping_per_mode[i] if given, else
  /// damping_ratio.
  double damping_of_mode(Index i) const;

  /// Field-wise exact equality.
  bool operator==(const StageConfig&) const = default;
};

/// The default prototype stage (the field defaults above).
StageConfig default_stage_config();

}  // namespace poise
