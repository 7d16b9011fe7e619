/// @file
/// Periodic multisine excitation for frequency-response measurements (docs/method.md §3).
///
/// A multisine is one period of N = fs/f0 samples
///
///     r(n) = Σ_l A_l cos(2π k_l n / N + φ_l),   n = 0 … N−1,
///
/// with excited DFT bins k_l (frequencies f_l = k_l·f0), amplitudes A_l and phases φ_l. Its DFT
/// is non-zero on the bins k_l only (and their mirror images N − k_l), so a linear system driven
/// by it in steady state responds on those lines only: the other lines carry noise and
/// nonlinear distortion alone.
///
/// References:
///  [1] R. Pintelon, J. Schoukens, System Identification: A Frequency Domain Approach, 2nd ed.,
///      Wiley–IEEE Press, 2012, ch. 2 (multisines, random-odd line sets) and §5.
///  [2] M. Schroeder, "Synthesis of low-peak-factor signals and binary sequences with low
///      autocorrelation", IEEE Trans. Inf. Theory 16(1), 1970, doi:10.1109/TIT.1970.1054411.
///  [3] E. Van der Ouderaa, J. Schoukens, J. Renneboog, "Peak factor minimization using a
///      time-frequency domain swapping algorithm", IEEE Trans. Instrum. Meas. 37(1), 1988,
///      doi:10.1109/19.2684.
#pragma once

#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

#include "poise/core/types.h"

namespace poise {

/// Which DFT bins in the band [f_min, f_max] are excited.
enum class LineSet {
  kAll,        ///< every bin k with f_min ≤ k·f0 ≤ f_max
  kOdd,        ///< odd bins only (even lines then reveal even nonlinear distortions)
  kRandomOdd,  ///< odd bins, with one bin chosen at random in each group of three consecutive
               ///< odd bins left out (detection lines for odd distortions), [1] §2.6
};

/// How the phases are chosen.
enum class PhaseKind {
  kRandom,     ///< independent, uniform on [0, 2π) from the seeded generator
  kSchroeder,  ///< φ_l = −π l (l + 1) / L for line l = 0 … L−1 of L lines [2] (flat amplitudes
               ///< give a low crest factor; exact for equal amplitudes)
};

/// The design of a multisine: band, resolution, amplitude spectrum, phases and scaling.
///
/// Amplitude spectrum (before scaling), evaluated at each excited line f_l:
///  - with an @ref amplitude_table "amplitude_table": piecewise-linear interpolation of the
///    (frequency, amplitude) table in Hz (constant beyond its ends); the table takes precedence
///    over the emphasis;
///  - with @ref linear_low_frequency_emphasis (default): amplitude decreasing linearly in
///    frequency from 1 at f_min to @ref high_frequency_ratio at f_max,
///        A(f) = 1 − (1 − ρ)·(f − f_min)/(f_max − f_min),   ρ = high_frequency_ratio,
///    the paper's "linear weighting ... emphasis on the lower end of the spectrum";
///  - otherwise flat, A(f) = 1.
///
/// Scaling: the whole signal is multiplied so that its RMS equals @ref rms, or, when @ref peak
/// is set, so that max |r(n)| equals peak.
struct MultisineSpec {
  double fs_hz = 10000.0;   ///< sample rate (Hz)
  double f0_hz = 1.0;       ///< frequency resolution (Hz); the period N = fs/f0 must be an integer
  double f_min_hz = 1.0;    ///< lowest excited frequency (Hz), > 0
  double f_max_hz = 150.0;  ///< highest excited frequency (Hz), < fs/2
  LineSet lines = LineSet::kAll;         ///< which bins of the band are excited
  PhaseKind phase = PhaseKind::kRandom;  ///< how the phases are chosen
  std::uint64_t seed = 1;  ///< seed of the random phases and of the random-odd line choice
  bool linear_low_frequency_emphasis = true;  ///< amplitude falling linearly from f_min to f_max
  double high_frequency_ratio = 0.1;  ///< ρ in the linear emphasis: A(f_max)/A(f_min), in (0, 1]
  std::vector<std::pair<double, double>> amplitude_table;  ///< optional (Hz, amplitude) pairs
  double rms = 1.0;            ///< target RMS of the signal (used unless @ref peak is set)
  std::optional<double> peak;  ///< target peak |r| (overrides rms when set)
  /// Crest-factor minimization: iterations of the time/frequency swapping algorithm [3]: clip
  /// the time signal at a level that shrinks each iteration, take its DFT, keep the phases on
  /// the excited lines and restore the designed amplitudes (energy only on the lines is kept
  /// exactly). The best iterate (lowest crest factor) is returned. 0: no minimization.
  int crest_iterations = 0;

  /// Period in samples, N = fs/f0 (after validate()).
  Index period() const;
  /// Throws InvalidArgument naming the field when a value is out of range: fs, f0 ≤ 0 or not
  /// finite; fs/f0 not an integer (to 1e-9 relative); band empty, f_min ≤ 0 or f_max ≥ fs/2;
  /// no bin in the band; ρ outside (0, 1]; a table with non-increasing frequencies or
  /// negative amplitudes; rms or peak ≤ 0; crest_iterations < 0.
  void validate() const;
};

/// A designed multisine: one period and its line content.
struct Multisine {
  Vector signal;                 ///< one period, N samples
  Vector line_freq_hz;           ///< excited frequencies f_l = k_l·f0 (Hz), increasing, L entries
  std::vector<Index> line_bins;  ///< excited DFT bins k_l, 1 ≤ k_l < N/2
  Vector amplitudes;             ///< A_l after scaling, so r(n) = Σ A_l cos(2π k_l n/N + φ_l)
  Vector phases;                 ///< φ_l (rad)
  double fs_hz = 0.0;            ///< sample rate (Hz)
  Index period = 0;              ///< N
  double crest_factor = 0.0;     ///< max |r| / rms(r)

  /// @p periods periods back to back: (periods·N) × 1. Throws unless periods ≥ 1.
  Matrix repeat(Index periods) const;
};

/// Designs the multisine of @p spec (validated first).
///
/// Method: the complex line amplitudes (A_l/2)·e^{jφ_l} are placed on bins k_l of an N-point
/// spectrum (Hermitian mirror on N − k_l) and transformed with an inverse FFT (Eigen's FFT,
/// kissfft back end), which is exact to rounding; then scaled (see MultisineSpec).
Multisine design_multisine(const MultisineSpec& spec);

}  // namespace poise
