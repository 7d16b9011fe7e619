/// @file
/// Structured low-order parametric models fitted to a non-parametric FRF (eq. (15) of the paper,
/// docs/method.md §3).
///
///     P1(s) = M_inv / s² + D
///     P2(s) = M_inv / s² + D + Σ_{i=1}^{k} c_i b_iᵀ / (s² + 2 ζ_i ω_i s + ω_i²)
///
/// with M_inv, D ∈ ℝ^{p×m} (p = ny + nz outputs, m = nu + nd inputs), rank M_inv = r (the
/// number of rigid-body modes), and rank-1 real residues c_i b_iᵀ.
///
/// Cost (weighted least squares in the frequency domain, over the lines f_k of the FRF):
///
///     V(θ) = Σ_k w_k ‖P̂(f_k) − P(j 2π f_k; θ)‖²_F.
///
/// The default weight is a 1/f² low-frequency emphasis over the expected squared error of each
/// line, its noise variance plus the model error of the previous pass (iteratively reweighted
/// least squares, see FitOptions::weight): lines that the low-order structure cannot follow
/// then keep a bounded share of the cost.
///
/// The weight is common to all elements at a line, so for fixed poles the linear parameters
/// (M_inv, D, residues) solve one real least-squares problem with a shared regressor matrix, and
/// the rank constraints reduce to truncated SVDs of the unconstrained solution (exact for P1;
/// for P2 by block-coordinate descent over the constrained blocks after eliminating D, until
/// the blocks stop moving).
///
/// P2 (variable projection [1]): the 2k nonlinear parameters x = (ln ω_i, ln ζ_i) are found by
/// Levenberg–Marquardt on the cost with the linear parameters projected out, F(x) =
/// ½‖P⊥(x) Y‖² (unconstrained residues), with the analytic Golub–Pereyra Jacobian ([1] §4; the
/// gradient and JᵀJ are formed from the small factors without the 2K·p·m × 2k Jacobian, and the
/// ZOH basis derivatives are exact, from the Fréchet derivative of the matrix exponential). For
/// fixed poles the linear problem is one QR of the 2K × (2 + k) regressor applied to all p·m
/// right-hand sides. Start values come from a greedy grid search at the FRF lines (mode after
/// mode: every interior line of the band as the frequency, ζ ∈ {0.003, 0.01, 0.03, 0.1}; the
/// projected cost of every candidate from one product with the current residual, the best
/// kept). The reweighting passes run the unconstrained LM from the previous poles; a final LM
/// pass polishes with the rank constraints in the projection (gradient exact at fixed
/// constrained Θ, Danskin's theorem). Cost: O(K·(2 + k)·p·m) per LM step; on the default
/// stage's FRF (150 lines, 5×5) a fit of up to 6 modes takes milliseconds (docs/benchmarks.md).
///
/// Rigid-body rank (FitOptions::rigid_rank unset): from the unconstrained linear solve of the
/// fitted structure (P1; for P2 at the poles of the first LM pass), with a weight of its own
/// that is invariant to channel scaling (the first-pass relative weight of the balanced FRF,
/// diag(1/ρ) P̂ diag(1/γ), ρ_i γ_j the geometric-mean fit of rms_k |P̂_ij(f_k)|):
///
///   1. the standard error s_ij of each entry of the full-rank estimate M̂ by the least-squares
///      sandwich, M̂_ij = Σ_k h_kᵀ y_k,ij, s_ij² = Σ_k ‖h_k‖² (var P̂_ij(f_k) + |e_ij(f_k)|²)/2,
///      with h the M-row of the (weighted) pseudo-inverse and e the misfit of the unconstrained
///      fit at the line: the model error of the low-order structure counts as noise, not as
///      rank;
///   2. whitening, W = diag(1/a) M̂ diag(1/b) with a_i b_j the geometric-mean (log least-squares)
///      fit of s_ij, ln a_i = mean_j ln s_ij, ln b_j = mean_i ln s_ij − mean ln s: W does not
///      change when an output or an input channel is scaled;
///   3. r = the number of singular values of W above κ(√p + √m), κ = kRigidRankKappa = 10 (a
///      p×m matrix of unit-variance noise has its largest singular value near √p + √m).
///
/// Without covariance: r at the largest ratio σ_i/σ_{i+1} of consecutive singular values of W
/// when it is at least kRigidRankGap = 1e3, else min(3, p, m); the report's decision says which.
/// The rule ignores the correlation between the elements of P̂.
///
/// Realization (minimal, states 2r + 2k): M_inv = U Σ Vᵀ (rank r) gives r double integrators
/// q̈ = Σ^{1/2} Vᵀ w, output U Σ^{1/2} q; each mode gives η̈ = −ω² η − 2ζω η̇ + bᵀ w, output
/// c η; D is the feedthrough. Inputs and outputs carry the FRF's channel labels and groups.
///
/// [1] G. H. Golub, V. Pereyra, "Separable nonlinear least squares: the variable projection
///     method and its applications", Inverse Problems 19(2), 2003, doi:10.1088/0266-5611/19/2/201.
/// [2] R. Pintelon, J. Schoukens, System Identification: A Frequency Domain Approach, 2nd ed.,
///     Wiley–IEEE Press, 2012, ch. 9 (frequency-domain LS and the role of weights).
#pragma once

#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "poise/core/standard_plant.h"
#include "poise/ident/frf_estimate.h"

namespace poise {

/// κ of the rigid-body rank rule: whitened singular values above κ(√p + √m) count.
inline constexpr double kRigidRankKappa = 10.0;
/// The rank rule without covariance: the least ratio of consecutive whitened singular values
/// that counts as a gap.
inline constexpr double kRigidRankGap = 1e3;

/// A fit whose model lies outside the 95 % bounds on more than this share of the (line,
/// element) pairs gets a warning (FitReport::warnings).
inline constexpr double kPoorFitShare = 0.5;

/// Options of the parametric fits.
struct FitOptions {
  /// k: flexible modes in the model (fit_modal requires k ≥ 1; fit_rigid_compliance ignores it).
  Index num_modes = 0;
  /// r = rank of M_inv (the number of rigid-body modes), 0 … min(p, m). Unset: chosen from the
  /// data by the rule of the file comment (whitened singular values of the unconstrained M̂
  /// against κ(√p + √m)); FitReport::rigid_rank_decision says what it found.
  std::optional<Index> rigid_rank;
  /// Per-line weight w_k (size = number of lines of the FRF), ≥ 0. Empty: the default weight,
  /// a low-frequency emphasis (f_1/f_k)² (1 at the lowest fitted line f_1) over the expected
  /// squared error of the line:
  ///
  ///     w_k = (f_1/f_k)² / (σ̄_k² + ē_k²),   σ̄_k² = mean_ij var(P̂_ij(f_k)),
  ///     ē_k² = mean_ij |P̂_ij(f_k) − P_ij(f_k; θ)|²  of the previous pass,
  ///
  /// when the FRF has a covariance (else, and in the first pass, σ̄_k² + ē_k² is replaced by
  /// ‖P̂(f_k)‖²_F: the relative error). The model-error term ē_k² is what makes the weight
  /// right for a low-order model: lines where the structure cannot follow the data (P1 at and
  /// above the first resonance, P2 near the next modes) are weighted by their own misfit instead
  /// of pulling M_inv and D away from the low-frequency lines, which are then fitted down to
  /// their noise level. (On the default stage, 1–150 Hz: P1's relative error against the true
  /// FRF below 5 Hz drops from 2e-4 with the relative weight to 5e-6, P2's from 1e-4 to 2e-6,
  /// and P2 stays on the first resonance; docs/identification.md.) See reweight_passes.
  Vector weight;
  /// Passes of the model-error reweighting of the default weight after the first (relative
  /// weight) fit; 0: the relative weight only. Used only with the default weight, an FRF with
  /// covariance and inverse_variance_weight off. P2: the passes restart Levenberg–Marquardt
  /// from the previous poles (no new grid search).
  int reweight_passes = 10;
  /// The reweighting stops when no weight would change by more than this (relative) fraction.
  double reweight_tolerance = 0.05;
  /// Multiply the weight (the given one, or the relative default without reweighting) by the
  /// inverse of the element-averaged FRF variance, 1 / mean_ij var(P̂_ij(f_k)) (requires the
  /// covariance).
  bool inverse_variance_weight = false;
  /// Exponent a of the default weight's low-frequency emphasis (f_1/f_k)^a (FitOptions::weight);
  /// 0: none, every line by its expected error alone. Unset: 2 when the FRF's inputs are held
  /// by a controller (FrfEstimate::input_kind zoh: the observer's model, whose low-frequency
  /// lines matter most), 0 when they are measured forces (a modal test: every mode by its own
  /// lines; with the emphasis a 1–1000 Hz modal FRF weights its upper modes 10⁶ below the
  /// lowest line and the refinement loses them, docs/identification.md "Real data").
  std::optional<double> emphasis_exponent;
  /// Only lines with f_min_hz ≤ f ≤ f_max_hz take part (≤ 0: no limit).
  double f_min_hz = 0.0;
  double f_max_hz = 0.0;  ///< upper end of the band (Hz; ≤ 0: no limit)
  /// Fit the zero-order-hold discretization of the continuous model (at FrfEstimate::fs_hz,
  /// when > 0) to the data instead of the continuous model itself. An FRF measured between the
  /// sampled applied input and the sampled output of a continuous plant behind a zero-order hold
  /// is the FRF of the ZOH-discretized plant (for 1/s² it differs from the continuous one by
  /// e^{−jωTs/2}·(1 − (ωTs)²/24 + …)); for fixed poles ZOH discretization is linear in M_inv, D
  /// and the residues, so the fit stays separable: the basis functions 1/s², 1 and
  /// 1/(s² + 2ζωs + ω²) are replaced by their ZOH equivalents T²(z+1)/(2(z−1)²), 1 and
  /// C(zI − A_d)⁻¹B_d at z = e^{jωTs}. The returned model is the continuous one (its ZOH
  /// discretization, as used by a discrete observer, matches the data). The report compares in
  /// the same (sampled) domain. false: fit the continuous model directly.
  bool sampled_zoh = true;
  /// Start values of the mode frequencies (Hz), k entries; empty: found at the FRF peaks.
  Vector initial_freq_hz;
  /// Start values of the modes' damping ratios, k entries with initial_freq_hz (each in
  /// (0, 1)); empty: the best of ζ ∈ {0.003, 0.01, 0.03, 0.1} at each start frequency.
  Vector initial_damping;
  /// Levenberg–Marquardt trial steps per LM run (one cost and Jacobian evaluation each).
  int max_iterations = 100;
  double tolerance = 1e-10;  ///< relative reduction of the cost below which LM stops
  /// Throws InvalidArgument naming the field when an option is out of range.
  void validate() const;
};

/// How the fit ended.
enum class FitStatus {
  kConverged,       ///< linear solution (P1), or LM met a tolerance or cannot reduce the cost
  kMaxIterations,   ///< LM stopped at max_iterations; the result is the best found
  kIllConditioned,  ///< the regressor matrix is numerically rank deficient (too few lines,
                    ///< or coinciding poles); the result is a minimum-norm solution
  kFailed,          ///< LM could not evaluate the cost at the start values, or a pole is
                    ///< not finite and positive
};

/// The word files use for @p status: "converged", "max_iterations", "ill_conditioned" or
/// "failed".
const char* fit_status_name(FitStatus status);

/// A fitted flexible mode.
struct FittedMode {
  double freq_hz = 0.0;  ///< undamped natural frequency ω/2π
  double damping = 0.0;  ///< ζ
  Vector c;              ///< output shape (p), scaled so that ‖c‖ = ‖b‖
  Vector b;              ///< input shape (m)
  /// Standard deviations of freq_hz and damping from the FRF's covariance (see
  /// FitReport::modes); NaN when not available (no covariance, or a singular Jacobian).
  double freq_std_hz = std::numeric_limits<double>::quiet_NaN();
  double damping_std = std::numeric_limits<double>::quiet_NaN();  ///< σ of ζ
};

/// What a fit reports.
struct FitReport {
  FitStatus status = FitStatus::kConverged;  ///< how the fit ended
  std::string message;                       ///< one line: the method and how it ended
  int iterations = 0;                        ///< LM trial steps over all LM runs (0 for P1)
  double cost = 0.0;          ///< V(θ) at the result (with the rank constraints, final weights)
  double initial_cost = 0.0;  ///< V at the start values (P2) or the cost of P1, first-pass weights
  int reweight_passes = 0;    ///< model-error reweighting passes done (FitOptions::reweight_passes)
  Index rigid_rank = 0;       ///< r, the rank of M_inv in the model
  /// All singular values of the unconstrained M_inv estimate of the final fit.
  Vector rigid_singular_values;
  /// true: rigid_rank was chosen from the data (FitOptions::rigid_rank unset); false: given.
  bool rigid_rank_from_data = false;
  /// The singular values of the whitened M̂ of the rank rule, largest first (computed also
  /// when the rank is given).
  Vector rigid_whitened_singular_values;
  /// The rule's threshold κ(√p + √m); NaN without covariance (the gap rule).
  double rigid_rank_threshold = 0.0;
  /// One line: the rank, the whitened singular values and the threshold, e.g. "rank 2:
  /// whitened singular values 3.1e+06, 2.2e+06, 0.9 against threshold 35 = 10·(√3 + √3)".
  std::string rigid_rank_decision;
  /// k modes, by increasing frequency. Their standard deviations come from the FRF's
  /// covariance by the sandwich rule at the optimum of the weighted cost: with J the Jacobian of
  /// the weighted residual r (2K·p·m real entries) with respect to x = (ln ω_i, ln ζ_i), the
  /// linear parameters projected out (variable projection), and Σ_r = diag(w_k var P̂_ij(f_k)/2)
  /// the residual's covariance, cov x = (JᵀJ)⁻¹ JᵀΣ_r J (JᵀJ)⁻¹, σ_f = f σ_ln ω, σ_ζ = ζ σ_ln ζ
  /// (first order; the rank constraints on the residues are not counted, which makes the
  /// figures slightly conservative). Checked by Monte Carlo (fit_test.cc).
  std::vector<FittedMode> modes;
  /// Warnings a user must see (also in the CLI, the model file and the summary): the fit ended
  /// at the iteration limit, or the model lies outside the 95 % bounds on more than
  /// kPoorFitShare of the (line, element) pairs.
  std::vector<std::string> warnings;
  /// Share of all (line, element) pairs within the 95 % radius (0 without covariance).
  double overall_fraction_within_bound = 0.0;
  /// Per element (p × m), over the lines used in the fit: the fraction of lines where
  /// |P̂_ij − P_ij| ≤ 95 % radius, the largest ratio |P̂_ij − P_ij| / radius, and the RMS
  /// relative error |P̂_ij − P_ij| / |P̂_ij|. The bound figures are empty without covariance.
  Matrix fraction_within_bound;
  Matrix max_error_to_bound;  ///< the largest |P̂_ij − P_ij| / radius (p × m)
  Matrix rms_relative_error;  ///< the RMS of |P̂_ij − P_ij| / |P̂_ij| (p × m)
  /// An aid to choose the number of modes: frequencies (Hz) of the largest local maxima of the
  /// residual ‖P̂(f_k) − P(f_k)‖_F of this fit over the interior lines, largest first (at most
  /// 5). A model that lacks a resonance in the band has its largest peak there.
  Vector residual_peaks_hz;
  /// The sensor noise σ of every y output of the FRF (FrfEstimate::output_noise_std, per
  /// sample, in the output's unit), carried with the model so that an observer design can
  /// shape R from it; empty when the FRF has no noise estimate.
  Vector sensor_noise_m;
};

/// A fitted model and its report.
struct FitResult {
  StandardPlant model;  ///< the continuous model, realized as in the file comment
  FitReport report;     ///< how the fit went and how well the model fits
};

/// P1 = M_inv/s² + D by weighted linear least squares, rank M_inv = r by truncated SVD (exact
/// for the common per-line weight); r from the data unless FitOptions::rigid_rank is set. Throws
/// InvalidArgument for bad options or an FRF without inputs in group "u" / outputs in group "y".
FitResult fit_rigid_compliance(const FrfEstimate& frf, const FitOptions& options = {});

/// P2 = P1 + k resonant modes by variable projection (see the file comment).
FitResult fit_modal(const FrfEstimate& frf, const FitOptions& options);

/// The structured model with the poles fixed at @p modes (their freq_hz and damping; the shapes
/// are ignored): one linear solve with the rank constraints (the fixed-pole step of fit_modal),
/// no pole refinement. Used to compare rigid-body ranks at given poles. @p modes may be empty
/// (then this is fit_rigid_compliance without reweighting).
FitResult fit_at_poles(const FrfEstimate& frf, const FitOptions& options,
                       const std::vector<FittedMode>& modes);

/// The realization described in the file comment, from the fitted parameters: M_inv (p×m, its
/// rank-r part used), D (p×m) and the modes; channels from @p inputs and @p outputs.
StandardPlant realize_modal_model(const Matrix& M_inv, Index rigid_rank, const Matrix& D,
                                  const std::vector<FittedMode>& modes,
                                  const std::vector<Channel>& inputs,
                                  const std::vector<Channel>& outputs);

}  // namespace poise
