/// @file
/// The virtual prototype wafer stage: a free-floating flexible plate (FE model, modal
/// truncation), its rigid-body geometry, the standard plant P̃ of eq. (10) and a decoupled
/// rigid-body feedback controller.
///
/// Modal model (eq. (8), docs/method.md §2): with mass-normalized mode shapes φ_i (rigid modes
/// first),
///
///     q̈_i + 2 ζ_i ω_i q̇_i + ω_i² q_i = φ_i(actuators)ᵀ u + φ_i(disturbance) d,
///     y_j = Σ_i φ_i(sensor_j) q_i,   z = Σ_i φ_i(poi) q_i,
///
/// so P(s) = Σ_rigid c_i b_iᵀ/s² + Σ_flex c_i b_iᵀ/(s² + 2ζ_iω_i s + ω_i²). State order:
/// (q_1, q̇_1, q_2, q̇_2, …), one 2×2 block per mode.
#pragma once

#include <optional>
#include <span>
#include <string>

#include "poise/core/standard_plant.h"
#include "poise/core/state_space.h"
#include "poise/core/types.h"
#include "poise/stage/plate_fe.h"
#include "poise/stage/stage_config.h"

namespace poise {

/// The shape of one rigid-body loop's controller, the stage's structure (Stage::
/// dof_controller_continuous gives the formula): PI, lead, second-order low-pass (ζ = 0.7) and
/// an optional notch, the gain set by |C P(jω_c)| = 1 on P = 1/(m s²).
struct DofControllerShape {
  double bandwidth_hz = 30.0;     ///< crossover f_c on the rigid body (Hz)
  double integrator_ratio = 0.1;  ///< PI corner f_i = ratio · f_c
  double lead_ratio = 16.0;       ///< lead zero f_c/√ratio, pole f_c·√ratio (≥ 1)
  double lowpass_ratio = 10.0;    ///< low-pass corner = ratio · f_c
  double notch_hz = 0.0;          ///< notch (ζ 0.02 over 0.4) at this frequency; 0: none
  /// The configuration's bandwidth and ratios, no notch.
  static DofControllerShape from_config(const StageConfig& config);
  /// Throws InvalidArgument naming the member (at the sample rate @p fs_hz: the low-pass and
  /// the notch below fs/2).
  void validate(double fs_hz) const;
};

/// The discrete controller of @p shape for a rigid body of mass (or inertia) @p modal_mass at
/// @p fs_hz (Tustin with pre-warping at ω_c), SISO: what Stage::dof_controller builds from the
/// configuration. Throws InvalidArgument for a bad shape, mass or rate.
StateSpace discrete_dof_controller(const DofControllerShape& shape, double modal_mass,
                                   double fs_hz);

/// Gain and phase margins of the three decoupled rigid-body loops (z, Rx, Ry), each loop
/// L_j(z) = C_j(z) · [S P_d(z) A]_jj evaluated on the sampled flexible plant (all retained
/// modes, ZOH, with the computational delay when configured), the other loops open.
/// gain_margin_db: −20 log₁₀|L| at the phase crossings (∠L = −180° mod 360°), the smallest;
/// +inf when there is none. phase_margin_deg: 180° + ∠L at the gain crossings (|L| = 1), the
/// smallest; crossover_hz: the lowest gain crossing. closed_loop_stable: every eigenvalue of
/// the complete sampled MIMO closed loop lies strictly inside the unit circle;
/// spectral_radius: the largest eigenvalue modulus.
struct LoopMargins {
  Vector gain_margin_db;            ///< 3: z, Rx, Ry
  Vector phase_margin_deg;          ///< 3
  Vector crossover_hz;              ///< 3
  bool closed_loop_stable = false;  ///< spectral_radius < 1
  double spectral_radius = 0.0;     ///< largest eigenvalue modulus of the sampled closed loop
};

/// The stage: built once from a StageConfig (FE assembly, eigen-solve, modal model), then
/// immutable.
class Stage {
 public:
  /// Validates @p config (InvalidArgument naming the key), assembles and solves the FE model.
  /// Throws ComputationError when the modal solution fails (status and message).
  explicit Stage(const StageConfig& config);

  /// The validated configuration.
  const StageConfig& config() const { return config_; }
  /// The assembled FE model of the plate.
  const PlateModel& plate() const { return plate_; }

  /// Number of actuators nu.
  Index nu() const { return static_cast<Index>(config_.actuators.size()); }
  /// Number of sensors ny.
  Index ny() const { return static_cast<Index>(config_.sensors.size()); }
  /// Number of retained flexible modes (config().num_flexible_modes).
  Index num_flexible_modes() const { return omega_.size() - num_rigid_; }
  /// 3 (heave, roll, pitch).
  Index num_rigid_modes() const { return num_rigid_; }
  /// Flexible natural frequencies (Hz), ascending.
  Vector modes_hz() const;
  /// Natural angular frequencies of all modes (rad/s), rigid (0) first.
  const Vector& omega_rad_s() const { return omega_; }
  /// Damping ratios of all modes, rigid (0) first.
  const Vector& damping() const { return zeta_; }

  /// Mass m (kg) from the FE mass matrix: φ_heaveᵀ M φ_heave with φ_heave = 1.
  double mass_kg() const { return mass_; }
  /// Roll inertia Jx about the centre (kg·m²) from the FE mass matrix.
  double inertia_x_kg_m2() const { return inertia_x_; }
  /// Pitch inertia Jy about the centre (kg·m²) from the FE mass matrix.
  double inertia_y_kg_m2() const { return inertia_y_; }
  /// diag(m, Jx, Jy): the rigid-body mass matrix in (z, Rx, Ry).
  Matrix rigid_mass_matrix() const;

  /// Mass-normalized mode shape @p mode (0-based, rigid modes first) at @p p (m per √kg).
  /// Throws InvalidArgument for a mode index out of range or a point off the plate.
  double mode_shape_at(Index mode, PlatePoint p) const;
  /// All retained mode shapes at @p p (length num_rigid + num_flexible).
  Vector mode_shapes_at(PlatePoint p) const;
  /// The same into @p out (num_rigid + num_flexible entries), without allocating: from the
  /// element's own shape functions, as a moving point of a scan needs them every sample.
  /// Throws InvalidArgument for a wrong size or a point off the plate.
  void mode_shapes_at(PlatePoint p, std::span<double> out) const;

  /// The continuous modal standard plant with inputs [u (nu actuator forces, N);
  /// d (1 force at config().disturbance, N)] and outputs [y (ny sensor positions, m);
  /// z (1 out-of-plane position at config().poi, m)], channel groups "u", "d", "y", "z",
  /// names u1.., d1, y1.., z1. @p num_flexible keeps only the first flexible modes
  /// (default: all retained). No feedthrough (D = 0).
  StandardPlant standard_plant(std::optional<Index> num_flexible = std::nullopt) const;
  /// The same with the disturbance and the POI at other places (the moving hood).
  StandardPlant standard_plant_at(PlatePoint disturbance, PlatePoint poi,
                                  std::optional<Index> num_flexible = std::nullopt) const;

  /// nz×ny (1×ny) rigid-body map from sensors to the POI, eq. (4): ẑ_RB = T y, with
  /// T = [1, y_poi, −x_poi] · sensor_to_dof().
  Matrix rigid_body_T() const;
  /// 3×ny: y → (z, Rx, Ry), the least-squares inverse of the sensor geometry
  /// G_y = [1, y_j, −x_j] (ny×3): S = (G_yᵀ G_y)⁻¹ G_yᵀ.
  Matrix sensor_to_dof() const;
  /// nu×3: (Fz, Tx, Ty) → actuator forces, the minimum-norm inverse of the actuator geometry
  /// G_u = [1, y_j, −x_j]ᵀ (3×nu, forces → generalized forces): A = G_uᵀ (G_u G_uᵀ)⁻¹.
  Matrix dof_to_actuator() const;

  /// The per-DOF controller C_j (continuous, SISO, j = 0 z, 1 Rx, 2 Ry):
  ///     C_j(s) = k_j (1 + ω_i/s) (1 + s/ω_z)/(1 + s/ω_p) · ω_lp²/(s² + 2·0.7 ω_lp s + ω_lp²)
  /// with ω_c = 2π bandwidth_hz, ω_i = integrator_ratio ω_c, ω_z = ω_c/√lead_ratio,
  /// ω_p = ω_c √lead_ratio, ω_lp = lowpass_ratio ω_c, and k_j such that |C_j P_j(jω_c)| = 1
  /// on the rigid-body plant P_j = 1/(m_j s²); times the notch
  ///     N_j(s) = (s² + 2·0.02 ω_n s + ω_n²)/(s² + 2·0.4 ω_n s + ω_n²)   (−26 dB at ω_n)
  /// when notch_hz()(j) > 0 (see StageConfig::auto_notch).
  StateSpace dof_controller_continuous(Index dof) const;
  /// The notch frequency of each loop (z, Rx, Ry) in Hz, 0 where there is none.
  const Vector& notch_hz() const { return notch_hz_; }
  /// The shape of loop @p dof: the configuration's bandwidth and ratios with its notch.
  DofControllerShape dof_controller_shape(Index dof) const;
  /// The same discretized at ts = 1/fs_hz (Tustin with pre-warping at ω_c), SISO.
  StateSpace dof_controller(Index dof) const;
  /// The complete discrete controller (ts = 1/fs_hz): input e = r − y (ny), output u (nu),
  /// u = A · diag(C_j) · S e. Without the computational delay (that one is applied by the
  /// simulation and included in margins()).
  StateSpace controller() const;
  /// Margins of the three loops on the flexible sampled plant (see LoopMargins).
  LoopMargins margins() const;

 private:
  StageConfig config_;
  PlateModel plate_;
  Index num_rigid_ = 0;
  Vector omega_, zeta_;
  Matrix shapes_;    // nodal mode shapes, n_dofs × n_modes
  Matrix shapes_t_;  // the same transposed: column = one nodal dof over the modes
  double mass_ = 0.0, inertia_x_ = 0.0, inertia_y_ = 0.0;
  Vector notch_hz_ = Vector::Zero(3);
};

}  // namespace poise
