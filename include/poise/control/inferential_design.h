/// @file
/// A controller designed for the inferential loop (docs/method.md §8, "The designed loop"): the
/// three rigid-body controllers, in the stage's structure (DofControllerShape: PI, lead,
/// low-pass and the baseline's notches), retuned with the observer in the loop on the observer's
/// own model to a stated specification; and a d̂ compensation sized so that it keeps the margins.
///
/// Specification (InferentialDesignSpec). The loop is closed on the model the observer was
/// designed on, sampled (ZOH) at the controllers' rate: P_yu, P_zu (and P_yd, P_zd) of its plant
/// states (the disturbance-model states are left out: u does not reach them). The hood force
/// is taken as its rigid-body effect, the actuator forces w = A g_dᵀ at the plant input
/// (DesignForce::kRigidBody, the default), so that the POI responds with
///
///     z(f) = P_zu (I − K_yu P_yu)⁻¹ w        (u = K_yu y, the sign inside K),
///
/// or, with DesignForce::kModelDisturbance, as to the model's own d input,
/// z(f) = P_zd + P_zu K_yu (I − P_yu K_yu)⁻¹ P_yd; ρ(f) = |z(f)| / |z_conv(f)| compares a loop
/// with the conventional loop on the same model.
/// The design minimizes ρ(above_hz) subject to
///
///     ρ(target_hz) ≤ target_ratio,   ρ(low_hz) ≤ 1,
///     σ_min(I − K_yu P_yu) ≥ modulus_margin   (plant input) and
///     σ_min(I − P_yu K_yu) ≥ modulus_margin   (plant output) on the margin grid,
///     every closed-loop pole on the model inside the unit circle.
///
/// Method. The three loops share the ratios; each keeps its own notch from the baseline and its
/// mass from the model (the diagonal of (S M_inv A)⁻¹, controlled_mass_matrix), and the
/// crossover f_c is the same in each loop. The parameters p = ln(f_c, integrator_ratio,
/// lead_ratio, lowpass_ratio) are searched within bounds on the penalized cost
///
///     J(p) = ρ(above) + 20 max(0, ρ(target) − target_ratio) + 20 max(0, ρ(low) − 1)
///            + 20 max(0, m − min(m_i, m_o)) + 10 [unstable],
///
/// first on a coarse grid (f_c ∈ {1, 1.15, 1.3, 1.45} × the baseline's, integrator ratio ∈ {0.02,
/// 0.05, 0.1}, lead ratio ∈ {4, 6, 9, 16}, low-pass ratio ∈ {5, 10, 20}), then by Nelder–Mead from
/// the best grid point (Lagarias, Reeds, Wright and Wright, "Convergence properties of the
/// Nelder–Mead simplex method in low dimensions", SIAM J. Optim. 9(1), 1998,
/// doi:10.1137/S1052623496303470). The model holds only the modes of the identified band, so
/// the margin asked of the model (0.45 by default) stands above the 0.4 asked of the plant; the
/// design is then checked on the true plant and on a measured FRF by the caller
/// (loop_stability, check_loop_on_frf).
///
/// d̂ compensation (design_compensation). u_c −= α A g_dᵀ F_d d̂ with F_d a Butterworth low-pass:
/// α = 1 cancels the estimated force and costs the output margin, because d̂ reads the saddle
/// pattern of the sensors (which no rigid-body coordinate sees) as a hood force and turns it into
/// actuator forces. For each corner of compensation_hz the largest α ∈ [0, 1] whose loop keeps
/// compensation_margin on both sides (bisection, 12 steps) is found, and the corner with the
/// smallest ρ(target) is kept.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "poise/control/inferential.h"
#include "poise/observer/observer.h"
#include "poise/stage/stage.h"

namespace poise {

/// The hood force in the design's POI response ρ.
enum class DesignForce {
  /// The model's own disturbance input d (the plant's B̃d, D̃yd, D̃zd recovered from the
  /// augmented model with its C_a of full row rank); the rigid-body force when it has none.
  kModelDisturbance,
  kRigidBody,  ///< the rigid-body effect w = A g_dᵀ at the plant input
};

/// What the designed loop must meet on the observer's model (see the file comment).
struct InferentialDesignSpec {
  /// The force of ρ. The default is the rigid-body force: measured on the demo, the model's d
  /// input predicts the plant's 140 Hz ratio better but the search then ends on shapes that do
  /// worse on the plant (docs/method.md §8).
  DesignForce force = DesignForce::kRigidBody;
  double target_hz = 10.0;     ///< f_t: the disturbance frequency to reject (Hz)
  double target_ratio = 0.45;  ///< ρ(f_t) ≤ this (the plant asks 1/2; 0.05 for the model)
  double above_hz = 140.0;     ///< f_h: above the bandwidth, ρ(f_h) is minimized (Hz)
  /// f_low: below f_t the loop rejects at least as the conventional one, ρ(f_low) ≤ 1, so that
  /// the integral action is not traded for the 10 Hz figure (Hz; 0: no such constraint).
  double low_hz = 1.0;
  double modulus_margin = 0.45;  ///< both sides, on the model (the plant asks 0.4)
  Index margin_points = 400;     ///< log-spaced points of the search's margin grid
  Index max_evaluations = 400;   ///< cost evaluations, grid and Nelder–Mead together
  /// The corners (Hz) of the d̂ compensation's low-pass tried by design_compensation.
  std::vector<double> compensation_hz = {20.0, 30.0, 50.0};
  /// The margin (both sides, on the model) the d̂ compensation must keep: the designed loop sits
  /// at modulus_margin already, so the compensation may spend what lies above the plant's 0.4
  /// (its effect, at the saddle pattern below the crossover, is one the model holds).
  double compensation_margin = 0.42;
  /// Throws InvalidArgument naming the setting.
  void validate() const;
};

/// How a design ended.
enum class DesignStatus {
  kMet,     ///< every constraint of the specification holds on the model
  kNotMet,  ///< the best point found misses one; message names it
};

/// The figures of one loop on the observer's model.
struct DesignFigures {
  double target_ratio = 0.0;  ///< ρ(target_hz)
  double above_ratio = 0.0;   ///< ρ(above_hz)
  double low_ratio = 0.0;     ///< ρ(low_hz) (ρ(target_hz) when low_hz is 0)
  LoopStability stability;    ///< poles and both margins on the model (the search's grid)
};

/// The designed rigid-body controllers.
struct InferentialDesign {
  DesignStatus status = DesignStatus::kNotMet;  ///< kMet when the model meets the spec
  std::string message;                          ///< empty when met; else what is missed
  InferentialDesignSpec spec;                   ///< the specification it was designed to
  std::array<DofControllerShape, 3> shapes;     ///< heave, roll, pitch (the notches kept)
  DofFeedback feedback;    ///< the baseline's S, A, g, g_d, delay with the new controllers
  DesignFigures model;     ///< the designed loop on the model
  DesignFigures baseline;  ///< the baseline controllers in the same loop on the model
  Index evaluations = 0;   ///< cost evaluations spent
  bool ok() const { return status == DesignStatus::kMet; }  ///< status == kMet
};

/// The d̂ compensation sized for a loop.
struct CompensationDesign {
  DesignStatus status = DesignStatus::kNotMet;  ///< kMet: some α > 0 keeps the margins
  std::string message;                          ///< empty when met
  InferentialOptions options;  ///< the loop's options with compensate_disturbance, hz and α
  DesignFigures model;         ///< the compensated loop on the model
};

/// The controllers of @p shapes (heave, roll, pitch) on the masses @p masses (3 entries, kg and
/// kg·m²) in the loop @p baseline (its S, A, rows, delay and sample time kept). Throws
/// InvalidArgument for a bad shape or mass.
DofFeedback shaped_feedback(const DofFeedback& baseline,
                            const std::array<DofControllerShape, 3>& shapes, const Vector& masses);

/// ρ and the margins of a loop on the observer's model (see the file comment): @p feedback with
/// @p observer (nullptr: the conventional loop) and @p options, against the conventional loop of
/// @p baseline. Throws as inferential_controller.
DesignFigures design_figures(const DofFeedback& feedback, const DofFeedback& baseline,
                             const ObserverDesign* observer, const InferentialOptions& options,
                             const ObserverDesign& model, const InferentialDesignSpec& spec);

/// Designs the three rigid-body controllers for the loop on ẑ of @p observer (its options
/// @p loop, e.g. the blend) to @p spec, starting from the shapes @p baseline_shapes of the
/// conventional controllers of @p baseline (Stage::dof_controller_shape). The masses are the
/// model's. Throws InvalidArgument for a failed or continuous observer, sizes that do not fit or
/// a bad specification; a design that misses the specification on the model returns kNotMet.
InferentialDesign design_inferential_loop(const DofFeedback& baseline,
                                          const std::array<DofControllerShape, 3>& baseline_shapes,
                                          const ObserverDesign& observer,
                                          const InferentialOptions& loop,
                                          const InferentialDesignSpec& spec = {});

/// Sizes the d̂ compensation of the loop @p feedback (designed or not) with @p observer and
/// @p loop (see the file comment). kNotMet when no α > 0 keeps the margin at any corner (α = 0
/// is then returned, the loop without compensation).
CompensationDesign design_compensation(const DofFeedback& feedback, const DofFeedback& baseline,
                                       const ObserverDesign& observer,
                                       const InferentialOptions& loop,
                                       const InferentialDesignSpec& spec = {});

/// "met" or "not met".
std::string design_status_name(DesignStatus status);

}  // namespace poise
