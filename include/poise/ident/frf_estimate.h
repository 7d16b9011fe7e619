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
/// 1e-6 of its largest line; with several columns, of their sum); every experiment must excite
/// the same lines. The periodic estimator takes one record per input of [u; d] whatever r holds:
/// a record with several excited inputs is one column of the stack; several inputs excited
/// together in fewer records than inputs is the multi-reference LPM's case (estimate_frf_lpm).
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
/// Steady state (estimate_frf, FrfOptions::settle). The periodic estimator assumes that the
/// records are in steady state after the transient periods; a lightly damped mode (a time
/// constant 1/(ζω) of a sizable part of a period) leaves a decaying transient whose leakage
/// biases P̂ and inflates the noise estimates. With x the outputs after t dropped periods and
/// P ≥ 3 periods left, the change between the first two kept periods against the change
/// between the last two, channel by channel,
///
///     ρ_i = Σ_n (x_i(N + n) − x_i(n))² / Σ_n (x_i((P−1)N + n) − x_i((P−2)N + n))²,
///
/// is near 1 for noise alone (an F(N, N) ratio: log ρ has standard deviation about 2/√N) and
/// 1/a² for a transient that decays by a per period. A record is settled when max_i ρ_i ≤
/// ρ_max = max(2, exp(6.2/√N)) (above the 99.9 % point of noise alone for every N). While a
/// record is not settled and more than 2 periods are left, one more period is dropped; the
/// number dropped is FrfEstimate::transient_periods and a warning names it. With 2 periods or
/// fewer left the check cannot run, and a record that was still settling at 3 gets a warning.
///
/// One period (estimate_frf with one period after the transient). Without a second period there
/// is no period-to-period scatter; the noise covariance then comes from the lines the excitation
/// leaves free ([1], the odd and random-odd multisines: their non-excited lines hold noise and
/// nonlinear distortion only). With V(j) = [Y; Z; U; D](j) the one-period spectrum (the same
/// 2/N amplitude scaling) on a non-excited bin j, the covariance of the spectrum on an excited
/// line k is interpolated from its n_f nearest free bins F(k) (FrfOptions::free_lines, half below
/// and half above k where there are so many, as flat as a local average),
///
///     Ĉ(k) = 1/n_f Σ_{j ∈ F(k)} V(j) V(j)ᴴ,
///
/// which is then propagated exactly as Ĉ_e above (with P = 1, W̄_e(k) the one period's spectrum).
/// Ĉ(k) has n_f complex degrees of freedom, so the radius factor is that of P = n_f + 1 periods.
/// It assumes a noise spectrum that is smooth over the few bins of F(k); a transient that has not
/// died out leaks onto the free bins as well and widens the bounds there rather than biasing
/// them. A record set whose excitation leaves fewer than ⌊L/2⌋ free bins between its lowest and
/// highest of L excited lines (a full multisine) is refused by name: record ≥ 2 periods, or
/// excite an odd or random-odd multisine. The sensor noise (output_noise_std) of one period is
/// the level on the free bins of [fs/4, fs/2) itself, σ̂² = Σ_e Σ_k |X_e(k)|² / (N·n_b·n_e),
/// which a deterministic response on those bins (nonlinear distortion) would bias upwards.
///
/// Output kinds. A record's y and z channels may measure the displacement, the velocity or the
/// acceleration (TimeRecord::y_kinds, z_kinds). The estimators return the FRF in displacement per
/// force: the rows of a velocity or acceleration output are divided by jω or (jω)² at each line
/// (to_displacement). For sampled data this is exact for the samples of a signal with no content
/// above fs/2 (the sensor's anti-aliasing filter; the DTFT of the samples of ẋ is then jω times
/// that of the samples of x on |ω| < π fs): the sensor measures the derivative itself, not a
/// difference of samples, so no discrete differentiator (1 − z⁻¹)/Ts is inverted. The ZOH basis
/// of the fit then describes the sampled displacement, as for a displacement sensor.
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

/// Where the variance of an FRF estimate comes from.
enum class FrfVarianceSource {
  kPeriods,          ///< the period-to-period scatter (periodic records, ≥ 2 periods)
  kFreeLines,        ///< one period: the non-excited lines next to each excited line
  kLocalPolynomial,  ///< the residuals of the Local Polynomial Method
  kGiven,            ///< read from a file (covariance or bounds of an FRF measured elsewhere)
  kNone,             ///< no variance (an FRF file without covariance or bounds)
};

/// "periods", "free_lines", "local_polynomial", "given" or "none".
const char* frf_variance_source_name(FrfVarianceSource source);
/// Parses frf_variance_source_name's words; throws InvalidArgument naming @p what otherwise.
FrfVarianceSource parse_frf_variance_source(const std::string& word, const std::string& what);

/// Options of the periodic estimator.
struct FrfOptions {
  Index transient_periods = 0;  ///< periods dropped at the start of every record
  double level = 0.95;          ///< confidence level of the bounds, in (0, 1)
  /// Relative threshold that decides which bins of the excitation r are excited lines.
  double line_threshold = 1e-6;
  /// One period only: the free (non-excited) bins n_f whose spectra give the noise covariance
  /// of each excited line (file comment, "One period"); ≥ 2.
  Index free_lines = 6;
  /// Drop more leading periods while the records' outputs show a transient that has not died
  /// out (periodic estimator; file comment, "Steady state"): transient_periods is then the
  /// least number dropped. FrfEstimate::transient_periods says how many were.
  bool settle = true;
  /// Throws InvalidArgument naming the field when an option is out of range.
  void validate() const;
};

/// Options of the Local Polynomial Method.
struct LpmOptions {
  /// n: the window holds the 2n+1 bins k−n … k+n. 0: automatic, max(6, the smallest n with
  /// q = 2n+1 − (n_r+1)(R+1) ≥ 6) for the largest reference count n_r of a record (6 for one
  /// reference and R = 2; 7 for two, 9 for three). A given n is used as given.
  Index half_width = 0;
  Index degree = 2;       ///< R: polynomial degree of the local FRF and transient models
  double f_min_hz = 0.0;  ///< band of the returned lines (0 / ≤ 0: from the first usable bin)
  double f_max_hz = 0.0;  ///< (≤ 0: up to fs/2)
  Index step = 1;         ///< return every step-th bin of the band (of those with power)
  /// At most this many lines (the step is raised so that the lines with power fit); 0: no
  /// limit.
  Index max_lines = 0;
  double level = 0.95;  ///< confidence level of the bounds, in (0, 1)
  /// Lines are returned only where every reference of every record has power: |R_j(k)|² at
  /// least power_threshold times the largest window-averaged |R_j|² (the mean over 2n+1 bins) of
  /// that reference column. In (0, 1).
  double power_threshold = 1e-6;
  /// Throws InvalidArgument naming the field when an option is out of range.
  void validate() const;
};

/// A non-parametric FRF estimate with its uncertainty.
struct FrfEstimate {
  /// P̂ on the excited lines: inputs [u; d], outputs [y; z] with their channel labels and
  /// groups, the (p·m)×(p·m) covariance of vec P̂ per line.
  FrfData frf;
  /// Number of periods averaged (periodic estimator), or the residual degrees of freedom
  /// q = 2n+1 − (n_r+1)(R+1) of the local models plus 1 (LPM; n_r the largest reference count
  /// of a record), i.e. the P of the radius factor.
  Index periods = 0;
  /// Leading periods dropped from every record (periodic estimator): FrfOptions::transient_periods,
  /// or more when FrfOptions::settle found the records still settling.
  Index transient_periods = 0;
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
  /// Where the covariance comes from (file comment): the period-to-period scatter, the free
  /// lines of one period, the LPM residuals, a file.
  FrfVarianceSource variance_source = FrfVarianceSource::kPeriods;
  /// The inputs [u; d] of the records: held by the controller (ZOH; the fit's basis is then the
  /// ZOH equivalent at fs_hz) or measured (continuous basis). FitOptions::sampled_zoh follows it
  /// in `poise fit` and `poise auto`.
  InputKind input_kind = InputKind::kZeroOrderHold;
  /// What each output measured before the conversion to displacement (p entries in the order of
  /// frf.outputs(); empty: displacements). frf is in displacement per force either way.
  std::vector<OutputKind> output_kinds;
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
/// r (N_s × 1; N_s × nr: the excited lines from the sum of its columns), u (N_s × nu), y
/// (N_s × ny), optional z (N_s × nz) and d (N_s × nd; all-zero columns allowed, missing d means
/// nd = 0), a whole number of periods, and (optionally) the 0-based index `excited` of the
/// excited input. All records must share fs, N, the channel counts, the channel labels, the
/// output kinds and the input kind. The number of records must equal m = nu + nd so that Û is
/// square. At least transient_periods + 1 periods per record; with exactly one after the
/// transient the variance comes from the free lines (file comment, "One period").
///
/// Throws InvalidArgument naming the record (its TimeRecord::source, the file, when set) and
/// field for inconsistent records; a singular
/// Û on a line (an input never excited) throws ComputationError naming the line.
FrfEstimate estimate_frf(const std::vector<TimeRecord>& experiments,
                         const FrfOptions& options = {});

/// Converts @p est to displacement per force: the row of every output i whose kind[i] is a
/// velocity is divided by jω_k, of an acceleration by (jω_k)² = −ω_k², at every line k, and the
/// covariance with it (cov ← S cov Sᴴ, S the diagonal of those factors over vec P̂); sets
/// est.output_kinds = @p kinds. @p kinds has p entries. Throws InvalidArgument when the sizes
/// differ, when est was converted already (output_kinds not all displacements), or when a
/// line at 0 Hz would be divided by zero.
void to_displacement(FrfEstimate& est, const std::vector<OutputKind>& kinds);

/// Local Polynomial Method for non-periodic (e.g. random-noise) excitation [2], with one or
/// several references per record.
///
/// References. The references of record e are the columns of its r that are not identically
/// zero, R_{e,1} … R_{e,n_e} (a zero column, e.g. a shaker that was off, is ignored); the
/// references of all records together must number m = nu + nd (one record per input with one
/// reference each, or one record in which all inputs are excited by independent signals, or any
/// mix). The references must be independent signals (e.g. the generator signals of shakers
/// driven by independent noise); the measured inputs u, d are among the modelled signals. The
/// measured forces themselves may serve as references (r = u) when their noise is small: their
/// noise then biases P̂ as in the H1 estimator.
///
/// Local model. Per record and each bin k of the band, the signals W = [y; z; u; d] (n_w of
/// them) are modelled on the window k + s, s = −n … n, as ([2])
///
///     W(k+s) = Σ_{j=1}^{n_e} Σ_{t=0}^{R} g_{jt} s^t · R_{e,j}(k+s) + Σ_{t=0}^{R} τ_t s^t + V(k+s),
///
/// (the second sum the leakage/transient term), solved by least squares with the same
/// n_par = (n_e+1)(R+1) regressors K (2n+1 × n_par) for every signal. g_{j0} is the
/// reference-to-signal FRF of reference j, the n_w-vector w_j (a column of G_W, n_w × n_e);
/// the residuals E (2n+1 × n_w) give the noise covariance Ĉ_V = (EᴴE)ᵀ/q with
/// q = 2n+1 − n_par degrees of freedom, and the columns of one record are correlated,
///
///     E[δw_j δw_lᴴ] = [(KᴴK)⁻¹]_{j0,l0} · Ĉ_V
///
/// (j0 the column of g_{j0} in K), while those of different records are independent.
///
/// Stacking. The columns w_j of all records, in record order and within a record in the order
/// of its references, are stacked as Ŷ = [y-part] (p × m) and Û = [u-part] (m × m), and
/// P̂ = Ŷ Û⁻¹. To first order δP = T δW Û⁻¹ with T = [I_p, −P̂], so with a_j = (row j of Û⁻¹)ᵀ
///
///     cov(vec P̂) = Σ_e Σ_{j,l ∈ record e} [(KᴴK)⁻¹]_{j0,l0} (a_j a_lᴴ) ⊗ (T Ĉ_V,e Tᴴ),
///
/// which for one reference per record is the periodic estimator's formula. Working through the
/// references avoids the bias of using the noisy (closed-loop) inputs as regressors.
///
/// Window. half_width 0 (the default) chooses n = max(6, smallest n with q ≥ 6) for the largest
/// n_e, so that several references keep as many residual degrees of freedom as one; the radius
/// factor is that of q + 1 periods with q of that largest n_e (records with fewer references
/// have more degrees of freedom: their bounds are then slightly conservative). A given n with
/// q < 1 is refused naming n, R and the reference count.
///
/// Only lines where every reference of every record has power are returned
/// (LpmOptions::power_threshold); a band without such a line is refused. The sensor noise
/// output_noise_std comes from the residual covariance of the same local models on (up to 512
/// evenly spread) bins of [fs/4, fs/2): for white noise of variance σ² the amplitude spectrum
/// 2X/N has E|V|² = 4σ²/N, so σ̂² = N/4 · mean_k Ĉ_V,ii(k) (with the regressors of the
/// references that have power there, the polynomial alone where none has).
///
/// All records must have the same length, fs and channels; `period` and `excited` are ignored.
/// Throws InvalidArgument naming the records and their reference counts when the references do
/// not number m, naming a record whose r has no reference (every column zero) or a reference
/// without power below Nyquist, and for q < 1.
FrfEstimate estimate_frf_lpm(const std::vector<TimeRecord>& experiments,
                             const LpmOptions& options = {});

/// The half-width n that LpmOptions::half_width = 0 chooses for records with at most
/// @p references references and polynomial degree @p degree: max(6, the smallest n with
/// 2n+1 − (references+1)(degree+1) ≥ 6). Throws InvalidArgument for references < 1 or
/// degree < 0.
Index lpm_half_width(Index references, Index degree);

/// The columns of @p record's r that are not identically zero (its references, for
/// estimate_frf_lpm), in order.
std::vector<Index> reference_columns(const TimeRecord& record);

}  // namespace poise
