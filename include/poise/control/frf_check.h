/// @file
/// A discrete controller checked against a measured FRF of the plant (`poise check`,
/// docs/method.md §8, "Loop checks on a measured FRF"): the multivariable Nyquist criterion on
/// the FRF's lines, the modulus margins at the plant input and output, and their worst case over
/// the FRF's 95 % bounds. The check needs no model of the plant inside the measured band; a
/// fitted model, when given, supplies the plant outside it and its open-loop poles.
///
/// Sign convention (as every poise controller): u = K_yu y with the feedback's minus inside K,
/// so the loop broken at the plant input is L_i = −K_yu P_uy and at the output L_o = −P_uy K_yu.
///
/// Nyquist criterion (discrete time). With P_uy strictly proper,
///     det(zI − A_cl) = det(zI − A_P) det(zI − A_K) det(I + L(z)),
/// so along a closed contour the counterclockwise winding W of det(I + L) about the origin is
/// (closed-loop zeros inside) − (open-loop poles inside), and the number of closed-loop poles
/// outside is Z = N_ol − W, N_ol the open-loop poles outside. The contour is the unit circle
/// indented outward around z = 1, z(θ) = (1 + ε(θ)) e^{jθ} with ε(θ) = ε₀ (1 − θ/θ₁)² below the
/// lowest line θ₁ (ε₀ = min(FrfCheckOptions::indentation, θ₁/4)) and ε = 0 from there on: the
/// open-loop poles at z = 1 — the rigid-body double integrators, a controller's integrators —
/// lie inside it and are counted as stable. An open-loop pole is outside when its modulus
/// exceeds the contour's radius at its angle by more than circle_tolerance: a multiple pole at
/// z = 1 (the integrators of an observer-based controller) splits by eps^(1/k) in floating
/// point and stays inside the indentation. Real systems give det(I + L(z̄)) =
/// conj det(I + L(z)), so the winding is computed on the upper half, θ ∈ [0, π], and mirrored:
/// W = Δarg/π.
///
/// Where det(I + L) comes from along the contour:
///   - on the FRF's lines, P̂_uy(f) (the measured plant; the contour is within ε of them);
///   - between 0 and the lowest line and between the highest line and fs/2, the model's sampled
///     P_uy(z) when a model is given; without one the plant's mass line: the lowest (highest)
///     line's response times h(z)/h(z_edge) with h(z) = (z + 1)/(z − 1)², the ZOH equivalent of
///     1/s². Without a model, resonances above the band are not seen, and the plant is assumed
///     to have no poles outside the unit circle.
/// The phase is unwrapped point to point; segments from a model are refined until no step exceeds
/// π/8. A step between two measured lines (or at a junction) larger than 3π/4 leaves the winding
/// unresolved: the lines are too sparse there for the criterion, and the check says so.
///
/// Modulus margins on the lines: min_f σ_min(I + L_i) and min_f σ_min(I + L_o) with their
/// frequencies, and the output direction (LoopStability::output_direction). Worst case over the
/// bounds: every element of the plant within its 95 % disc, |ΔP_ij| ≤ r_ij; then
/// ‖ΔP‖₂ ≤ ‖ |ΔP| ‖₂ ≤ ‖R‖₂ (R = [r_ij], monotonicity of the spectral norm on non-negative
/// matrices), and the larger of two lower bounds holds: by Weyl's inequality for singular
/// values
///     σ_min(I − K (P̂ + ΔP)) ≥ σ_min(I − K P̂) − ‖K‖₂ ‖R‖₂,
/// and, from I − K(P̂ + ΔP) = (I − K P̂)(I − Q ΔP) with Q = (I − K P̂)⁻¹ K,
///     σ_min(I − K (P̂ + ΔP)) ≥ σ_min(I − K P̂) (1 − ‖Q‖₂ ‖R‖₂)
/// (tight where the loop gain is high and ‖K‖ large); the same at the output with
/// I − (P̂ + ΔP)K = (I − ΔP Q)(I − P̂ K). The bound is clamped at 0. When it stays above 0 on
/// every line, no plant inside the bounds changes the winding on the lines.
#pragma once

#include <string>
#include <vector>

#include "poise/control/inferential.h"
#include "poise/core/standard_plant.h"
#include "poise/core/state_space.h"
#include "poise/ident/frf_estimate.h"

namespace poise {

/// Settings of check_loop_on_frf.
struct FrfCheckOptions {
  double indentation = 1e-4;  ///< ε₀: the radius of the indentation around z = 1
  /// An open-loop pole is outside when its modulus exceeds the contour's radius at its angle by
  /// more than this; poles inside the contour with |λ| ≥ 1 − tolerance are "on the circle".
  /// Must be below indentation.
  double circle_tolerance = 1e-9;
  Index segment_points = 200;  ///< starting points of each segment taken from the model
  /// The output direction is reported (FrfLoopCheck::direction_reported) when the output
  /// margin is below this.
  double direction_below = 0.5;
  std::string frf_name = "FRF";                ///< names the FRF in error messages (its file)
  std::string controller_name = "controller";  ///< names the controller in error messages
  /// Throws InvalidArgument naming the setting.
  void validate() const;
};

/// The verdict and the figures of one loop check on an FRF (see the file comment).
struct FrfLoopCheck {
  bool stable = false;                  ///< resolved and no closed-loop pole outside the contour
  bool resolved = false;                ///< the winding was determined (no ambiguous phase step)
  Index winding = 0;                    ///< W: counterclockwise encirclements of 0 by det(I + L)
  Index controller_unstable_poles = 0;  ///< the controller's poles with |λ| > 1 + tolerance
  Index plant_unstable_poles = 0;       ///< the model's (0 without a model, assumed)
  Index circle_poles = 0;               ///< open-loop poles on the unit circle (counted inside)
  Index closed_loop_unstable = 0;       ///< Z = N_ol − W (meaningful when resolved)
  /// Largest phase step of det(I + L) between neighbouring points on the lines (rad).
  double largest_step_rad = 0.0;
  double largest_step_hz = 0.0;  ///< where that step occurs (Hz)
  /// "model" or "mass line": what the plant is outside the measured band.
  std::string outside_band;
  double band_low_hz = 0.0;   ///< the FRF's lowest line (Hz)
  double band_high_hz = 0.0;  ///< the FRF's highest line (Hz)
  /// The margins on the FRF's lines (pole members unset: the verdict is above).
  LoopStability margins;
  bool has_bounds = false;  ///< the FRF had a covariance, so the worst case below is computed
  /// min over the lines of the worst-case σ_min(I + L_i) over the bounds.
  double worst_input = 0.0;
  double worst_input_hz = 0.0;  ///< where it is attained (Hz)
  /// min over the lines of the worst-case σ_min(I + L_o) over the bounds.
  double worst_output = 0.0;
  double worst_output_hz = 0.0;     ///< where it is attained (Hz)
  Vector worst_sigma_input;         ///< per line: the worst-case lower bound of σ_min(I + L_i)
  Vector worst_sigma_output;        ///< per line: the worst-case lower bound of σ_min(I + L_o)
  bool direction_reported = false;  ///< output margin below FrfCheckOptions::direction_below
  std::vector<std::string> notes;   ///< how the out-of-band plant and the circle poles were taken
  std::string message;              ///< the verdict in words
};

/// Checks the discrete @p controller (inputs group "y", outputs group "u", possibly more
/// inputs such as r_z, which are ignored) against the measured plant in @p frf (inputs group
/// "u" among [u; d], outputs group "y" among [y; z]), with the sampled @p model (may be null;
/// a continuous StandardPlant as poise fit writes, discretized with a ZOH at the controller's
/// rate) outside the band. An FRF of measured inputs (InputKind::kMeasured, continuous) is
/// turned into the ZOH equivalent on its lines by the hold's factor (1 − e^{−jωTs})/(jωTs)
/// (aliasing neglected). Throws InvalidArgument naming the FRF and the controller (the names in
/// @p options) when the channel counts, the sample rates or the groups do not fit, or a line
/// lies at or above the controller's Nyquist frequency.
FrfLoopCheck check_loop_on_frf(const FrfEstimate& frf, const StateSpace& controller,
                               const StandardPlant* model, const FrfCheckOptions& options = {});

}  // namespace poise
