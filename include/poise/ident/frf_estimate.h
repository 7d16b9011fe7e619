/// @file
/// Non-parametric closed-loop FRF estimation from SIMO experiments, with covariance and 95 %
/// bounds (docs/method.md §3).
///
/// Setting. The plant P̃ has inputs w = [u; d] (m = nu + nd) and outputs v = [y; z]
/// (p = ny + nz). Experiment e (e = 1 … m) excites input e with a periodic signal r_e, in
/// closed loop; the record logs the applied inputs u, d and the measured outputs y, z.
///
/// Periodic estimator (estimate_frf). Per experiment, the first transient periods are dropped,
/// every remaining period q = 1 … P is transformed (FFT, N points), and on each excited line k
/// the period spectra W_{e,q}(k) = [Y; Z; U; D] ∈ ℂ^{p+m} give the mean W̄_e and the sample
/// covariance of the mean
///
///     Ĉ_e = 1/(P(P−1)) Σ_q (W_{e,q} − W̄_e)(W_{e,q} − W̄_e)ᴴ.
///
/// Stacking the experiments as columns, Ŷ = [Ȳ_1 … Ȳ_m] (p×m) and Û = [Ū_1 … Ū_m] (m×m),
///
///     P̂(k) = Ŷ Û⁻¹.
///
/// Noise enters Ŷ and Û (the controller feeds the sensor noise back into u), so the covariance
/// is propagated to first order, δP = (δY − P̂ δU) Û⁻¹: with T = [I_p, −P̂] and v_e the e-th row
/// of Û⁻¹,
///
///     cov(vec P̂) = Σ_e (v_eᵀ v̄_e) ⊗ (T Ĉ_e Tᴴ)
///
/// (experiments independent). The 95 % disc of element (i, j) has radius
/// confidence_radius_factor(P)·σ̂_ij (the F(2, 2(P−1)) factor of a circular complex Gaussian
/// whose variance is estimated from P periods). [1] §2.5, §7.2.
///
/// The excited lines are found from the excitation r of each record (bins where |R(k)| exceeds
/// 1e-6 of its largest line); every experiment must excite the same lines.
///
/// Output noise (estimate_frf). The period-to-period scatter of the outputs away from the excited
/// lines also gives the sensor noise σ_i of every output channel (per sample, in the output's
/// unit). In closed loop the measured y is the sensor noise filtered by the output sensitivity,
/// S·n, plus the response to process noise; at high frequency S → 1 and the plant's response to
/// force noise rolls off (1/s²), so the scatter in the upper half of the Nyquist band is the white
/// sensor noise itself. With X_{e,q}(k) the un-normalized DFT Σ_n x(n) e^{−j2πkn/N} of period q
/// of a channel in experiment e and X̄_e(k) its mean over the P periods, white noise of variance
/// σ² per sample gives E Σ_q |X_{e,q}(k) − X̄_e(k)|² = (P−1)·N·σ² on every bin; pooling over the
/// n_b bins k of [fs/4, fs/2) (excited lines, DC and Nyquist excluded) and the n_e experiments,
///
///     σ̂_i² = Σ_e Σ_k Σ_q |X_{e,q}(k) − X̄_e(k)|² / ((P−1)·N·n_b·n_e).
///
/// The scatter, not |X|², is used so that the periodic response (leakage of a transient aside)
/// cancels; a deterministic part on a non-excited bin does not bias σ̂. The relative standard
/// deviation of σ̂² is √(1/((P−1)·n_b·n_e)) (2(P−1)·n_b·n_e real degrees of freedom). σ̂ is
/// biased where the loop gain is not small in the band (|S| ≠ 1) or where process noise (e.g.
/// force noise on a lightly damped high mode) reaches the output there; the noise reported is
/// then that of the output, not of the sensor alone.
///
/// Local Polynomial Method (estimate_frf_lpm) for records that are not periodic: see there.
///
/// [1] R. Pintelon, J. Schoukens, System Identification: A Frequency Domain Approach, 2nd ed.,
///     Wiley–IEEE Press, 2012.
/// [2] R. Pintelon, J. Schoukens, G. Vandersteen, K. Barbé, "Estimation of nonparametric noise
///     and FRF models for multivariable systems — Part I: Theory", Mech. Syst. Signal Process.
///     24(3), 2010, doi:10.1016/j.ymssp.2009.08.009.
#pragma once

#include <string>
#include <vector>

#include "poise/core/frf.h"
#include "poise/core/time_record.h"

namespace poise {

/// Options of the periodic estimator.
struct FrfOptions {
  Index transient_periods = 0;  ///< periods dropped at the start of every record
  double level = 0.95;          ///< confidence level of the bounds, in (0, 1)
  /// Relative threshold that decides which bins of the excitation r are excited lines.
  double line_threshold = 1e-6;
  /// Throws InvalidArgument naming the field when an option is out of range.
  void validate() const;
};

/// Options of the Local Polynomial Method.
struct LpmOptions {
  Index half_width = 6;   ///< n: the window holds the 2n+1 bins k−n … k+n
  Index degree = 2;       ///< R: polynomial degree of the local FRF and transient models
  double f_min_hz = 0.0;  ///< band of the returned lines (0 / ≤ 0: from the first usable bin)
  double f_max_hz = 0.0;  ///< (≤ 0: up to fs/2)
  Index step = 1;         ///< return every step-th bin of the band
  double level = 0.95;    ///< confidence level of the bounds, in (0, 1)
  /// Throws InvalidArgument naming the field when an option is out of range.
  void validate() const;
};

/// A non-parametric FRF estimate with its uncertainty.
struct FrfEstimate {
  /// P̂ on the excited lines: inputs [u; d], outputs [y; z] with their channel labels and
  /// groups, the (p·m)×(p·m) covariance of vec P̂ per line.
  FrfData frf;
  /// Number of periods averaged (periodic estimator), or the residual degrees of freedom
  /// q = 2n+1 − 2(R+1) of the local models plus 1 (LPM), i.e. the P of the radius factor.
  Index periods = 0;
  double fs_hz = 0.0;   ///< sample rate of the records (Hz)
  double level = 0.95;  ///< confidence level of the bounds
  /// factor in radius = factor·σ̂ (confidence_radius_factor(periods, level)).
  double radius_factor = 0.0;
  /// Diagnostic, p × m: RMS over the non-excited bins 1 … 2·k_max (k_max the highest excited
  /// bin) of the period-averaged output spectra |V̄_i(k)| in experiment j, divided by the RMS of
  /// the same output over the excited lines (0 when there is no such bin). Much larger than
  /// 1/√(P·SNR) indicates nonlinear distortion or leakage (a transient). Empty for the LPM.
  Matrix noise_level;
  /// Sensor noise σ̂ of every output, p entries in the order of frf.outputs() ([y; z]), per
  /// sample in the output's unit: the white level of the period-to-period scatter on the
  /// non-excited bins of [fs/4, fs/2), pooled over all experiments (file comment, "Output
  /// noise"). Empty when not estimated (LPM; no free bin in the band).
  Vector output_noise_std;
  /// Lowest and highest frequency (Hz) of the bins output_noise_std was pooled over (2 entries;
  /// empty when not estimated).
  Vector noise_band_hz;
  /// Non-fatal findings, e.g. "experiment 2 (u2): periods 1–2 differ 12× more than the last
  /// two: the transient has not died out".
  std::vector<std::string> warnings;

  /// The radius of the confidence disc of every element at line @p k (p × m):
  /// radius_factor·√var(P̂_ij(f_k)).
  Matrix bound(Index k) const;
};

/// The periodic closed-loop estimator described in the file comment.
///
/// @p experiments: one record per input of [u; d], each with period N > 0, fs_hz, excitation
/// r (N_s × 1), u (N_s × nu), y (N_s × ny), optional z (N_s × nz) and d (N_s × nd; all-zero
/// columns allowed, missing d means nd = 0), a whole number of periods, and (optionally) the
/// 0-based index `excited` of the excited input. All records must share fs, N, the channel
/// counts and the channel labels. The number of records must equal m = nu + nd so that Û is
/// square. At least transient_periods + 2 periods per record.
///
/// Throws InvalidArgument naming the record and field for inconsistent records; a singular
/// Û on a line (an input never excited) throws ComputationError naming the line.
FrfEstimate estimate_frf(const std::vector<TimeRecord>& experiments,
                         const FrfOptions& options = {});

/// Local Polynomial Method for non-periodic (e.g. random-noise) excitation [2].
///
/// Per experiment e with reference r_e and each bin k of the band, the signals W = [y; z; u; d]
/// are modelled on the window k + s, s = −n … n, as
///
///     W(k+s) = Σ_{t=0}^{R} g_t s^t · R_e(k+s) + Σ_{t=0}^{R} τ_t s^t + V(k+s),
///
/// (the second sum the leakage/transient term), solved by least squares (the same 2(R+1)
/// regressors for every signal). g_0 is the reference-to-signal FRF G_We(k); the residuals give
/// the noise covariance Ĉ_V = VᴴV/q with q = 2n+1 − 2(R+1) degrees of freedom, and
/// cov(G_We) = Ĉ_V·[(KᴴK)⁻¹]_00. The columns G_We are then stacked and solved and the
/// covariance propagated exactly as in the periodic estimator (P̂ = Ŷ Û⁻¹). Working through the
/// reference avoids the bias of using the noisy closed-loop inputs as regressors.
///
/// All records must have the same length, fs and channels; `period` is ignored.
/// Requires q ≥ 1.
FrfEstimate estimate_frf_lpm(const std::vector<TimeRecord>& experiments,
                             const LpmOptions& options = {});

}  // namespace poise
