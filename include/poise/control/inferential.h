/// @file
/// Inferential control (docs/method.md §8): the rigid-body feedback loop closed on the observer's
/// estimate ẑ of the point of interest instead of on the sensors' rigid-body coordinates, after
/// Oomen et al., "Inferential motion control: identification and robust control framework for
/// positioning an unmeasurable point of interest", IEEE Trans. Control Syst. Technol. 23(4), 2015.
///
/// Structure. The conventional loop measures the rigid-body coordinates m = S y (heave, roll,
/// pitch at the plate centre; S = sensor_to_dof) and drives each to its setpoint with its SISO
/// controller C_j: u = A · diag(C_j) · (r_dof − m). The POI height of a rigid plate is
/// g m with g = [1, y_poi, −x_poi], so ẑ_RB = g S y = T y. The inferential loop keeps roll and
/// pitch on the sensors and replaces the heave coordinate by the one that makes the three
/// coordinates span the estimated POI height:
///
///     m_heave = ẑ − g₂ (S y)_roll − g₃ (S y)_pitch,   m_roll = (S y)_roll,   m_pitch = (S
///     y)_pitch,
///
/// so that g m = ẑ: the heave controller now holds ẑ at the POI setpoint r_z, with r_dof =
/// [r_z, 0, 0] in both loops. The controllers keep their tuning.
///
/// Timing (as the observer runs everywhere in poise): at sample k the controller reads y(k),
/// steps the current estimator with the input u(k−1) it applied over the last interval,
/// forms the errors and computes u_c(k); the applied input is u(k) = u_c(k), or u_c(k−1) with the
/// stage's computational delay. The whole controller is one discrete system K with
///
///     inputs [y(k) (ny); r_z(k); a_ref(k) (with feedforward only)],  outputs [u(k) (nu); ẑ(k)],
///     state ξ = [x̂(k−1) (observer); x_f, x_g (the low-passes); x_c (the three DOF controllers);
///     u(k−1);
///                u_c(k−1) (delay only)],
///
/// where the conventional K has no observer state and outputs ẑ_RB = T y.
///
/// Setpoint feedforward (docs/method.md §8). With InferentialOptions::acceleration_feedforward
/// = k_a (nu entries, from acceleration_feedforward_gain) the controller has a further input,
/// the reference acceleration a_ref of the POI, and adds u_ff = k_a a_ref to u_c(k). From a
/// rigid-body model, k_a = A M e₀ with M = (S M_inv A)⁻¹ the mass matrix of the controlled
/// coordinates, so that the model's rigid body follows [a_ref, 0, 0] without feedback. a_ref(k)
/// is the caller's: the acceleration of the reference profile at the centre of the interval over
/// which u(k) is held, t_k + (½ + d) Ts with d = 1 with the computational delay and 0 without
/// (run_inferential does so; feedforward_time_shift_s gives the shift). The profile is known
/// ahead, so the shift costs nothing, and the feedback then sees only what the model misses.
///
/// Stability on the true plant. With a reduced-order model in the observer the separation
/// principle does not hold, so each loop is checked on the true sampled plant P (all retained
/// modes, ZOH): the closed-loop poles (all |λ| < 1), and the modulus margin
///     min_ω σ_min(I + L(e^{jωTs})),   L = −K_yu P_uy  (the loop broken at the plant input),
/// the smallest distance of the MIMO loop to −1; 1/σ_min(I + L) is the largest gain of the input
/// sensitivity (I + L)⁻¹.
#pragma once

#include <string>
#include <vector>

#include "poise/core/standard_plant.h"
#include "poise/core/state_space.h"
#include "poise/observer/observer.h"
#include "poise/stage/simulate.h"
#include "poise/stage/stage.h"

namespace poise {

/// The decoupled rigid-body feedback that the inferential controller is built from.
struct DofFeedback {
  Matrix S;                             ///< 3×ny: sensors → (heave, roll, pitch)
  Matrix A;                             ///< nu×3: DOF forces → actuator forces
  std::vector<StateSpace> controllers;  ///< 3 discrete SISO controllers C_j, sample time ts
  Vector poi_row;                       ///< g = [1, y_poi, −x_poi]: POI height from the DOFs
  /// g_d = [1, y_d, −x_d]: the generalized (heave, roll, pitch) force of a unit hood force
  Vector disturbance_row;
  bool computational_delay = false;      ///< apply u_c(k−1) at sample k
  double ts = 0.0;                       ///< sample time of the controllers (s)
  Index ny() const { return S.cols(); }  ///< sensors
  Index nu() const { return A.rows(); }  ///< actuators
  /// Throws InvalidArgument naming the member when the sizes or sample times do not fit.
  void validate() const;
  /// The feedback of the virtual stage (its geometry, controllers and delay).
  static DofFeedback from_stage(const Stage& stage);
};

/// Variants of the inferential loop (docs/method.md §8).
struct InferentialOptions {
  /// > 0: the estimated deformation δ̂ = ẑ − ẑ_RB enters the heave coordinate through a
  /// second-order Butterworth low-pass F at this corner (Hz), m_heave = (S y)_heave + F δ̂, so that
  /// above it the loop is the conventional one; 0: fully, m_heave = (S y)_heave + δ̂.
  double blend_hz = 0.0;
  /// Also cancel the estimated hood force: u_c −= A g_dᵀ d̂, the actuator forces with the
  /// rigid-body effect of d̂ (a disturbance-observer compensation).
  bool compensate_disturbance = false;
  /// > 0: d̂ is compensated through a second-order Butterworth low-pass at this corner (Hz).
  double compensation_hz = 0.0;
  /// The fraction α of the estimated force that is cancelled, u_c −= α A g_dᵀ F_d d̂ (in
  /// [0, 1]; 1: all of it). A partial cancellation keeps the output-side margin that the full
  /// one trades away (design_compensation, docs/method.md §8).
  double compensation_gain = 1.0;
  /// Setpoint acceleration feedforward k_a (nu entries, acceleration_feedforward_gain): the
  /// controller gets the input a_ref (group "a") and adds k_a a_ref to its actuator commands;
  /// empty: none. It acts outside the loop: the closed-loop poles and margins do not change.
  Vector acceleration_feedforward = Vector();
  /// Throws InvalidArgument naming the setting.
  void validate() const;
};

/// The rigid-body part of a continuous model, M_inv = lim_{s→0} s² P(s) (p × m for a model
/// with p outputs and m inputs), the coefficient of 1/s² in P(s) = M_inv/s² + D + Σ modes of
/// eq. (15). Evaluated at the real point s = σ, σ = 10⁻⁴ ω_min (ω_min the smallest nonzero
/// |pole|, 1 rad/s when every pole is at 0) and at σ/2, (σI − A) solved by LU with full
/// pivoting; the σ² term (the model's static compliance, relative O(10⁻⁸)) is removed by
/// Richardson extrapolation from the two. Throws InvalidArgument for a discrete or non-finite
/// model, or one where s² P(s) does not settle (no double integrator, a 1/s term, a pole near
/// 0: the values at σ and σ/2 differ by more than 10⁻⁶ relative).
Matrix rigid_body_mass_inverse(const StateSpace& model);

/// The acceleration feedforward gain of the loop @p feedback from the rigid-body part @p m_inv
/// (ny × nu, rigid_body_mass_inverse of the model's u → y system): k_a = A M e₀ (nu entries),
/// M = (S M_inv A)⁻¹ (3 × 3) the mass matrix of the controlled coordinates (heave, roll, pitch),
/// e₀ = [1, 0, 0]ᵀ (the setpoint r_dof = [r_z, 0, 0] moves the heave coordinate only). Throws
/// InvalidArgument for sizes that do not fit, or an S M_inv A that is not invertible (a model
/// with rigid-body rank below 3: reciprocal condition number below 10⁻¹⁰).
Vector acceleration_feedforward_gain(const DofFeedback& feedback, const Matrix& m_inv);

/// The same from the model an observer was designed on (its continuous augmented plant, u → y:
/// the disturbance model adds no 1/s² from u).
Vector acceleration_feedforward_gain(const DofFeedback& feedback, const ObserverDesign& design);

/// The mass matrix M = (S M_inv A)⁻¹ (3 × 3) of the controlled coordinates of @p m_inv
/// (ny × nu), in kg and kg·m²; throws as acceleration_feedforward_gain.
Matrix controlled_mass_matrix(const DofFeedback& feedback, const Matrix& m_inv);

/// The time (s) by which the a_ref input leads the sample it is read at: (½ + d) Ts, d = 1 with
/// the computational delay (see the file comment).
double feedforward_time_shift_s(const DofFeedback& feedback);

/// The controller as one discrete system (see the file comment). @p observer == nullptr gives
/// the conventional loop; otherwise the observer's discrete design (ts equal to the feedback's,
/// sizes nu and ny equal, one z) estimates the POI height. Inputs are labelled y1.. (group "y"),
/// r_z ("r") and, with feedforward, a_ref ("a"); outputs u1.. ("u") and z_hat ("z_hat"). Throws
/// InvalidArgument for a failed or continuous design or mismatched sizes.
StateSpace inferential_controller(const DofFeedback& feedback, const ObserverDesign* observer,
                                  const InferentialOptions& options = {});

/// The same without the z_hat output: the system to run on hardware, inputs [y; r_z] (and a_ref
/// with feedforward), output u.
StateSpace inferential_controller_u(const DofFeedback& feedback, const ObserverDesign* observer,
                                    const InferentialOptions& options = {});

/// The closed loop of a sampled true plant (inputs [u; d], outputs [y; z], D = 0, sample time
/// of K) with a controller K from inferential_controller: inputs [d (nd); r_z; a_ref (with
/// feedforward only, group "a"); n (ny, sensor noise added to y)], outputs [z (nz); ẑ; u (nu);
/// y (ny, noisy)].
StateSpace close_inferential_loop(const StateSpace& plant_d, const StateSpace& controller);

/// Stability of one loop on the true plant, and its modulus margins at both loop-breaking points.
///
/// With the controller's sign convention (u = K_yu y, the feedback's minus inside K) the loop
/// broken at the plant input is L_i = −K_yu P_uy (nu × nu) and at the plant output
/// L_o = −P_uy K_yu (ny × ny). σ_min(I + L_i) is the input-side modulus margin (the distance of
/// the MIMO loop to −1 seen by an input disturbance, 1/σ_min the peak of the input sensitivity
/// (I + L_i)⁻¹); σ_min(I + L_o) is the output side's, 1/σ_min the peak of the output
/// sensitivity (I + L_o)⁻¹ that passes sensor noise and output disturbances into the loop.
/// The two differ for a multivariable loop: a direction that the controller does not see (a
/// rank-deficient K_yu) has σ = 1 at the output only.
struct LoopStability {
  bool stable = false;                 ///< every closed-loop pole strictly inside the unit circle
  Index unstable_poles = 0;            ///< closed-loop poles with |λ| ≥ 1
  double max_abs_pole = 0.0;           ///< largest |λ| of the closed loop
  double max_abs_pole_hz = 0.0;        ///< |arg λ|/(2π Ts) of that pole
  double modulus_margin = 0.0;         ///< min over freq_hz of σ_min(I + L_i), the plant input
  double modulus_margin_hz = 0.0;      ///< where it is attained
  double modulus_margin_output = 0.0;  ///< min over freq_hz of σ_min(I + L_o), the output
  double modulus_margin_output_hz = 0.0;  ///< where it is attained
  /// The sensor-space direction (ny entries, unit norm) that the output sensitivity amplifies
  /// most at modulus_margin_output_hz: the left singular vector of I + L_o for its smallest
  /// singular value, with the phase turned so that its largest entry is real and positive.
  CVector output_direction;
  Vector freq_hz;                 ///< the grid of the margins
  Vector sensitivity_max;         ///< σ_max((I + L_i)⁻¹) = 1/σ_min(I + L_i) on freq_hz
  Vector sensitivity_output_max;  ///< σ_max((I + L_o)⁻¹) = 1/σ_min(I + L_o) on freq_hz
  std::string message;            ///< empty when stable; otherwise names the pole
};

/// The modulus margins of a loop from its frequency responses: @p plant (ny × nu, one matrix per
/// frequency) and @p controller (nu × ny, at the same frequencies, the sign convention of
/// LoopStability). Fills the margin members of LoopStability (both sides, their frequencies,
/// the output direction, the sensitivity peaks per frequency) and leaves the pole members as
/// they are. Throws InvalidArgument for sizes that do not fit.
void loop_margins(const std::vector<CMatrix>& plant, const std::vector<CMatrix>& controller,
                  const Vector& freq_hz, LoopStability& stability);

/// The frequency grid of the margin: @p points log-spaced from 0.1 Hz to 0.499/ts, with seven
/// points across each lightly damped resonance (f_i (1 + kζ_i), k = −3..3) of @p modes_hz and
/// @p damping (may be empty), sorted.
Vector margin_grid(double ts, const Vector& modes_hz, const Vector& damping, Index points = 1500);

/// Poles and modulus margins of K on the sampled true plant @p plant_d (see the file comment).
LoopStability loop_stability(const StateSpace& plant_d, const StateSpace& controller,
                             const Vector& freq_hz);

/// The same for any sampled loop: @p plant_uy a discrete plant from u (nu) to y (ny) without
/// feedthrough, @p controller_yu a discrete controller from y to u at the same sample time (u =
/// K y). The closed loop is x⁺ = [A_p + B_p D_K C_p, B_p C_K; B_K C_p, A_K] x. Throws
/// InvalidArgument for sizes or sample times that do not fit.
LoopStability loop_stability_uy(const StateSpace& plant_uy, const StateSpace& controller_yu,
                                const Vector& freq_hz);

/// A smooth third-order (jerk-limited) point-to-point move of height @p height_m over
/// @p duration_s starting at @p start_s: jerk +J, −J, +J over the quarters ¼, ½, ¼ of the move,
/// J = 32 h/T³, so that position, velocity and acceleration are continuous, the velocity is zero
/// at both ends and the peak acceleration is 8h/T². Evaluated at @p t_s.
double third_order_move(double height_m, double start_s, double duration_s, double t_s);

/// The acceleration (m/s²) of third_order_move at @p t_s: piecewise linear, ±J on the quarters.
double third_order_move_acceleration(double height_m, double start_s, double duration_s,
                                     double t_s);

/// One scenario of the comparison: a hood force and, optionally, a setpoint move of the POI.
struct InferentialScenario {
  std::string name;               ///< label in tables and error messages
  DisturbanceSignal disturbance;  ///< the hood force (random walk allowed)
  double move_height_m = 0.0;     ///< 0: the setpoint stays at 0
  /// @var move_start_s
  /// When the move starts (s).
  double move_start_s = 0.0, move_duration_s = 0.0;  ///< duration of the move (s)
};

/// The true POI error e = z − r_z of one loop in one scenario.
struct InferentialRun {
  Vector z_error;      ///< z − r_z, every sample (m)
  Vector z_hat_error;  ///< z − ẑ of the loop's own estimate (m)
  Vector setpoint;     ///< r_z (m)
  double rms_z = 0.0;  ///< RMS of z − r_z after the transient (m)
  /// RMS of ẑ − r_z after the transient (m): the residual as the loop's own estimate shows it,
  /// which is what the feedback acts on (with a model error in the feedforward, this and rms_z
  /// differ by the estimation error).
  double rms_z_hat = 0.0;
  double max_abs_ma = 0.0;  ///< max |MA| of z − r_z after the transient (m)
};

/// Simulates @p loop (from close_inferential_loop) for @p num_samples with sensor noise of σ
/// @p sensor_noise_m on every sensor (seeded), from rest; the metrics leave out @p transient
/// samples and use MA windows of @p window samples. A loop with the a_ref input gets the move's
/// acceleration at t_k + @p feedforward_shift_s (feedforward_time_shift_s of the loop). Throws
/// InvalidArgument for sizes that do not fit.
InferentialRun run_inferential(const StateSpace& loop, const InferentialScenario& scenario,
                               Index num_samples, double sensor_noise_m, std::uint64_t seed,
                               Index transient, Index window, double feedforward_shift_s = 0.0);

}  // namespace poise
