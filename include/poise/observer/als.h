/// @file
/// Noise from the innovations: autocovariance least squares (ALS) and the whiteness test of an
/// observer's innovations (docs/method.md §7 "Noise from the innovations").
///
/// The designed observer (poise/observer/observer.h) runs as a predictor with the current
/// correction: x̂⁻(k+1) = Ad x̂(k) + Bd u(k), x̂(k) = x̂⁻(k) + M e(k), with the innovations
///
///     e(k) = y(k) − C̃y x̂⁻(k) − D̃yu u(k−1).
///
/// With the model's state x, process noise w(k) (covariance Qd) and white sensor noise v(k)
/// (covariance Rd), the prediction error ε = x − x̂⁻ obeys ε(k+1) = Ā ε(k) + w(k) − Ad M v(k),
/// Ā = Ad (I − M C̃y), whatever the controller does with u (u is known to the observer). So the
/// innovations e = C̃y ε + v are stationary with the autocovariances
///
///     C₀ = C̃y P C̃yᵀ + Rd,   C_j = C̃y Āʲ P C̃yᵀ − C̃y Āʲ⁻¹ Ad M Rd  (j ≥ 1),
///     P = Ā P Āᵀ + Qd + Ad M Rd Mᵀ Adᵀ,
///
/// linear in (Qd, Rd) (Odelson, Rajamani and Rawlings, Automatica 42, 2006). The structure
/// estimated here is the design's: Qd = θ_q·Qd,w + q_s·Qd,s, the disturbance part Qd,w of the
/// design (its Q, through Van Loan's integral) scaled by θ_q ≥ 0, white actuator force noise of
/// intensity q_s ≥ 0 (Qd,s for q_s = 1), and Rd = diag(ρ₁ … ρ_ny), ρ_i ≥ 0 (white, independent
/// sensor noise). q_s is estimated rather than kept: the design's q_s (observer.h, there to keep
/// the rigid-body modes reachable) is white force noise that a stage without it does not have,
/// and a filter designed with it over-corrects at high frequency (negatively correlated
/// innovations at lags 1–5, measured on the built-in stage's own plant). The
/// sample autocovariances Ĉ₀ … Ĉ_{L−1} of the innovations (each record's mean taken out, the
/// records pooled) give one linear equation per entry (the upper triangle of C₀, every entry
/// of C_j, j ≥ 1), each channel scaled by the RMS of its innovations so that no sensor
/// dominates; the nonnegative least-squares solution (poise/linalg/nnls.h) keeps Q and R
/// positive semidefinite. The structure is identifiable when the regressor has full column rank
/// (Odelson et al., Lemma 4); the estimate reports the regressor's condition number and refuses
/// to call an unidentifiable structure an estimate.
///
/// Whiteness: the multivariate portmanteau statistic of Hosking (J. Amer. Statist. Assoc. 75,
/// 1980), Q = N² Σ_{k=1}^{h} tr(Ĉ_kᵀ Ĉ₀⁻¹ Ĉ_k Ĉ₀⁻¹)/(N − k), χ²-distributed with ny²·h degrees
/// of freedom for white innovations (the multivariate Ljung–Box test), summed over independent
/// records. Its p-value is the verdict on the model: a resonance the model lacks, rung by the
/// excitation, leaves correlated innovations.
#pragma once

#include <string>
#include <vector>

#include "poise/observer/observer.h"

namespace poise {

/// The innovations e(k) of @p design's discrete observer on a record: u (N×nu, u(k) applied over
/// [t_k, t_k+1)), y (N×ny); N×ny, with u(−1) = 0 and x̂⁻(0) = 0. @p z_hat (optional) receives the
/// same pass's ẑ(k) = C̃z x̂(k) + D̃zu u(k−1) (N×nz), the estimate ObserverRuntime::run gives.
/// Throws InvalidArgument for a continuous or failed design and for sizes that do not match.
Matrix observer_innovations(const ObserverDesign& design, const Matrix& u, const Matrix& y,
                            Matrix* z_hat = nullptr);

/// Options of estimate_noise_als and whiteness_test.
struct AlsOptions {
  Index lags = 50;            ///< L: the autocovariances C₀ … C_{L−1} fitted, ≥ 2
  Index whiteness_lags = 20;  ///< h: the lags of the portmanteau test, ≥ 1
  double level = 0.95;        ///< the whiteness test passes when p ≥ 1 − level
  /// Throws InvalidArgument naming the option when one is out of range.
  void validate() const;
};

/// What ALS found.
struct AlsEstimate {
  bool identifiable = false;  ///< the regressor has full column rank (the estimate is unique)
  std::string message;        ///< why not, when not identifiable
  /// θ_q ≥ 0: the estimated disturbance intensity over the design's (Q = θ_q·Q_design).
  double q_scale = 0.0;
  double q = 0.0;  ///< θ_q·q of the design (N²/s): the random-walk intensity for Q = q·I
  Matrix Q;        ///< θ_q·Q_design (nw×nw)
  /// The standard error of θ_q from the least-squares fit (its residual taken as independent
  /// scatter, an approximation: neighbouring lags are correlated).
  double q_scale_std_error = 0.0;
  /// The disturbance part is resolved: θ_q > 2 × its standard error (else the records do not
  /// show the disturbance, and θ_q says only that it is small).
  bool q_resolved = false;
  /// θ_q·q of every record group (N²/s; one entry without groups), and whether the records
  /// resolve it (as q_resolved).
  Vector group_q;
  std::vector<bool> group_q_resolved;  ///< see group_q
  double q_s = 0.0;                    ///< the actuator force noise intensity (N²·s), ≥ 0
  Vector sensor_variance;  ///< ρ_i = Rd(i, i) (m²): the sensor noise variance per sample
  Vector sigma_m;          ///< √ρ_i (m)
  Matrix R;           ///< the continuous intensity diag(ρ_i)·Ts (m²·s) of ObserverTuning::R
  Index lags = 0;     ///< L used
  Index samples = 0;  ///< innovation samples used, over all records
  double condition = 0.0;  ///< condition number of the column-scaled regressor
  /// ‖residual‖/‖data‖ of the least-squares fit of the scaled autocovariances (a model that
  /// explains the data leaves the sampling scatter only).
  double relative_residual = 0.0;
};

/// ALS on @p innovations (one N_i×ny block per record, already without the records' transients)
/// of @p design's observer (file comment). @p groups (empty: one group) gives each record a
/// group 0 … G−1 with a disturbance intensity θ_q of its own (records in operation and records
/// of an actuator experiment, which carry no disturbance of operation), q_s and R shared; each
/// group's autocovariances are pooled over its records and its equations weighted by √(its
/// samples). AlsEstimate::q and its kin are group 0's, group_q every group's. Throws
/// InvalidArgument for a continuous or failed design, blocks of the wrong width, a record
/// shorter than 2L samples, or none, and groups of the wrong count or with an empty group.
AlsEstimate estimate_noise_als(const ObserverDesign& design, const std::vector<Matrix>& innovations,
                               const AlsOptions& options = {},
                               const std::vector<Index>& groups = {});

/// The tuning of @p design with the noise of @p est: Q = est.Q and R = est.R when the
/// disturbance is resolved; when it is not, Q stays the design's (the records do not inform it,
/// and a zero Q leaves the disturbance integrators without a stabilizing filter). R is the
/// estimate's (a variance held at 0 raised to 1e-4 of the largest), q_s the estimate's but at
/// least 1e-4 of the design's (the rigid-body modes stay reachable).
ObserverTuning als_tuning(const ObserverDesign& design, const AlsEstimate& est);

/// The result of the portmanteau test.
struct WhitenessTest {
  double statistic = 0.0;  ///< Q, summed over the records
  Index dof = 0;           ///< ny²·h per record, summed
  double p = 1.0;          ///< P(χ²_dof ≥ Q)
  Index lags = 0;          ///< h
  Index samples = 0;       ///< samples over all records
  bool white = false;      ///< p ≥ 1 − level
  /// The largest |normalized autocorrelation| of one channel over lags 1 … h, the largest of
  /// the records, against its 95 % band 1.96/√N of white noise (band, for the shortest record).
  double max_autocorrelation = 0.0, band = 0.0;  ///< see above
};

/// The portmanteau test of @p innovations (one block per record, each N_i×ny with N_i > h + 1).
/// Throws InvalidArgument for blocks of different widths, too short, or none.
WhitenessTest whiteness_test(const std::vector<Matrix>& innovations,
                             const AlsOptions& options = {});

/// The a-posteriori error covariance E[(x − x̂)(x − x̂)ᵀ] of @p design's discrete observer when
/// the model is right and the noise has the covariances @p Qd (n×n) and @p Rd (ny×ny), which need
/// not be those it was designed for: the stationary solution of the prediction error's
/// recursion, P⁺ = (I − M C̃y) P (I − M C̃y)ᵀ + M Rd Mᵀ.
Matrix observer_error_covariance(const ObserverDesign& design, const Matrix& Qd, const Matrix& Rd);

/// The process-noise covariance Qd of @p design's discrete model for @p tuning's Q and q_s
/// (Van Loan's integral over Ts, as design_observer forms it).
Matrix discrete_process_noise(const ObserverDesign& design, const ObserverTuning& tuning);

/// The predicted standard deviation of each e_ẑ = z − ẑ of @p design under the noise of @p est
/// (observer_error_covariance with Qd for est.Q and est.q_s, Rd = diag(ρ)): √diag(C̃z
/// P⁺ C̃zᵀ) (m), without the noise of a sensor that measures z.
Vector predicted_error_std(const ObserverDesign& design, const AlsEstimate& est);

}  // namespace poise
