// Multisine design: line set, amplitude spectrum, phases, inverse FFT, crest-factor reduction.
// See include/poise/ident/multisine.h for the equations and references.
#include "poise/ident/multisine.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>
#include <unsupported/Eigen/FFT>
#include <vector>

#include "poise/core/error.h"
#include "poise/core/format.h"

namespace poise {
namespace {

// Uniform on [0, 1) from 53 random bits: independent of the standard library's distribution
// implementation, so a seed gives the same multisine everywhere.
double uniform01(std::mt19937_64& gen) { return static_cast<double>(gen() >> 11) * 0x1.0p-53; }

double interpolate_table(const std::vector<std::pair<double, double>>& table, double f) {
  if (f <= table.front().first) return table.front().second;
  if (f >= table.back().first) return table.back().second;
  for (size_t i = 1; i < table.size(); ++i) {
    if (f <= table[i].first) {
      const auto& [f0, a0] = table[i - 1];
      const auto& [f1, a1] = table[i];
      return a0 + (a1 - a0) * (f - f0) / (f1 - f0);
    }
  }
  return table.back().second;
}

// One period from the line amplitudes and phases by an inverse FFT: X(k_l) = N·A_l/2·e^{jφ_l}
// and its Hermitian mirror give r(n) = Σ A_l cos(2π k_l n/N + φ_l).
Vector synthesize(Index N, const std::vector<Index>& bins, const Vector& amp, const Vector& phase,
                  Eigen::FFT<double>& fft) {
  std::vector<Complex> X(static_cast<size_t>(N), Complex(0.0, 0.0));
  for (size_t l = 0; l < bins.size(); ++l) {
    const Complex c = std::polar(0.5 * static_cast<double>(N) * amp(static_cast<Index>(l)),
                                 phase(static_cast<Index>(l)));
    X[static_cast<size_t>(bins[l])] = c;
    X[static_cast<size_t>(N - bins[l])] = std::conj(c);
  }
  std::vector<double> x;
  fft.inv(x, X);
  return Eigen::Map<Vector>(x.data(), N);
}

double crest(const Vector& x) {
  const double rms = std::sqrt(x.squaredNorm() / static_cast<double>(x.size()));
  return rms > 0.0 ? x.cwiseAbs().maxCoeff() / rms : 0.0;
}

}  // namespace

Index MultisineSpec::period() const { return static_cast<Index>(std::llround(fs_hz / f0_hz)); }

void MultisineSpec::validate() const {
  POISE_THROW_UNLESS(
      std::isfinite(fs_hz) && fs_hz > 0.0,
      "MultisineSpec.fs_hz: expected a finite value > 0, got " + format_number(fs_hz));
  POISE_THROW_UNLESS(
      std::isfinite(f0_hz) && f0_hz > 0.0,
      "MultisineSpec.f0_hz: expected a finite value > 0, got " + format_number(f0_hz));
  const double ratio = fs_hz / f0_hz;
  POISE_THROW_UNLESS(std::abs(ratio - std::round(ratio)) <= 1e-9 * ratio && ratio >= 4.0,
                     "MultisineSpec.f0_hz: fs/f0 must be an integer period ≥ 4 samples, got " +
                         format_number(ratio));
  POISE_THROW_UNLESS(std::isfinite(f_min_hz) && f_min_hz > 0.0,
                     "MultisineSpec.f_min_hz: expected > 0, got " + format_number(f_min_hz));
  POISE_THROW_UNLESS(std::isfinite(f_max_hz) && f_max_hz >= f_min_hz && f_max_hz < fs_hz / 2.0,
                     "MultisineSpec.f_max_hz: expected f_min ≤ f_max < fs/2 = " +
                         format_number(fs_hz / 2.0) + ", got " + format_number(f_max_hz));
  const Index N = period();
  const Index k_lo = std::max<Index>(1, static_cast<Index>(std::ceil(f_min_hz / f0_hz - 1e-9)));
  const Index k_hi =
      std::min<Index>((N - 1) / 2, static_cast<Index>(std::floor(f_max_hz / f0_hz + 1e-9)));
  POISE_THROW_UNLESS(k_hi >= k_lo,
                     "MultisineSpec: no DFT bin (multiple of f0 = " + format_number(f0_hz) +
                         " Hz) in the band [" + format_number(f_min_hz) + ", " +
                         format_number(f_max_hz) + "] Hz");
  POISE_THROW_UNLESS(high_frequency_ratio > 0.0 && high_frequency_ratio <= 1.0,
                     "MultisineSpec.high_frequency_ratio: expected in (0, 1], got " +
                         format_number(high_frequency_ratio));
  for (size_t i = 0; i < amplitude_table.size(); ++i) {
    const auto& [f, a] = amplitude_table[i];
    POISE_THROW_UNLESS(std::isfinite(f) && std::isfinite(a) && a >= 0.0,
                       "MultisineSpec.amplitude_table: row " + std::to_string(i) +
                           " must hold a finite frequency and an amplitude ≥ 0");
    POISE_THROW_UNLESS(i == 0 || f > amplitude_table[i - 1].first,
                       "MultisineSpec.amplitude_table: frequencies must increase strictly (row " +
                           std::to_string(i) + ")");
  }
  POISE_THROW_UNLESS(std::isfinite(rms) && rms > 0.0,
                     "MultisineSpec.rms: expected > 0, got " + format_number(rms));
  POISE_THROW_UNLESS(!peak || (std::isfinite(*peak) && *peak > 0.0),
                     "MultisineSpec.peak: expected > 0, got " + (peak ? format_number(*peak) : ""));
  POISE_THROW_UNLESS(crest_iterations >= 0, "MultisineSpec.crest_iterations: expected ≥ 0, got " +
                                                std::to_string(crest_iterations));
}

Matrix Multisine::repeat(Index periods) const {
  POISE_THROW_UNLESS(periods >= 1,
                     "Multisine::repeat: periods must be ≥ 1, got " + std::to_string(periods));
  return signal.replicate(periods, 1);
}

Multisine design_multisine(const MultisineSpec& spec) {
  spec.validate();
  const Index N = spec.period();
  const Index k_lo =
      std::max<Index>(1, static_cast<Index>(std::ceil(spec.f_min_hz / spec.f0_hz - 1e-9)));
  const Index k_hi = std::min<Index>(
      (N - 1) / 2, static_cast<Index>(std::floor(spec.f_max_hz / spec.f0_hz + 1e-9)));
  std::mt19937_64 gen(spec.seed);

  // Line set.
  std::vector<Index> bins;
  for (Index k = k_lo; k <= k_hi; ++k) {
    if (spec.lines == LineSet::kAll || (k % 2 == 1)) bins.push_back(k);
  }
  if (spec.lines == LineSet::kRandomOdd) {
    // In every group of three consecutive odd lines one, chosen at random, is left out.
    std::vector<Index> kept;
    for (size_t g = 0; g < bins.size(); g += 3) {
      const size_t len = std::min<size_t>(3, bins.size() - g);
      const size_t drop =
          len == 3 ? static_cast<size_t>(uniform01(gen) * 3.0) : len;  // keep short tails
      for (size_t i = 0; i < len; ++i)
        if (i != drop) kept.push_back(bins[g + i]);
    }
    bins = kept;
  }
  POISE_THROW_UNLESS(!bins.empty(),
                     "MultisineSpec: the line set leaves no excited line in the band");
  const Index L = static_cast<Index>(bins.size());

  Multisine ms;
  ms.fs_hz = spec.fs_hz;
  ms.period = N;
  ms.line_bins = bins;
  ms.line_freq_hz.resize(L);
  ms.amplitudes.resize(L);
  ms.phases.resize(L);
  for (Index l = 0; l < L; ++l) {
    const double f = static_cast<double>(bins[static_cast<size_t>(l)]) * spec.f0_hz;
    ms.line_freq_hz(l) = f;
    double a = 1.0;
    if (!spec.amplitude_table.empty()) {
      a = interpolate_table(spec.amplitude_table, f);
    } else if (spec.linear_low_frequency_emphasis && spec.f_max_hz > spec.f_min_hz) {
      a = 1.0 -
          (1.0 - spec.high_frequency_ratio) * (f - spec.f_min_hz) / (spec.f_max_hz - spec.f_min_hz);
    }
    ms.amplitudes(l) = a;
  }
  POISE_THROW_UNLESS(ms.amplitudes.maxCoeff() > 0.0,
                     "MultisineSpec.amplitude_table: every excited line has amplitude 0");
  for (Index l = 0; l < L; ++l) {
    if (spec.phase == PhaseKind::kRandom) {
      ms.phases(l) = 2.0 * M_PI * uniform01(gen);
    } else {
      const double ll = static_cast<double>(l);
      ms.phases(l) = -M_PI * ll * (ll + 1.0) / static_cast<double>(L);
    }
  }

  Eigen::FFT<double> fft;
  Vector x = synthesize(N, bins, ms.amplitudes, ms.phases, fft);

  // Crest-factor reduction by time/frequency swapping: clip, keep the line phases, restore
  // the amplitudes. The best iterate is kept.
  if (spec.crest_iterations > 0) {
    double best = crest(x);
    Vector best_phase = ms.phases;
    Vector cur = x;
    for (int it = 0; it < spec.crest_iterations; ++it) {
      const double rms = std::sqrt(cur.squaredNorm() / static_cast<double>(N));
      const double peak = cur.cwiseAbs().maxCoeff();
      // Clip halfway between the RMS-based target (crest 1.4) and the current peak.
      const double level = std::max(1.4 * rms, 0.5 * (peak + 1.4 * rms));
      std::vector<double> clipped(static_cast<size_t>(N));
      for (Index n = 0; n < N; ++n)
        clipped[static_cast<size_t>(n)] = std::clamp(cur(n), -level, level);
      std::vector<Complex> X;
      fft.fwd(X, clipped);
      Vector phase(L);
      for (Index l = 0; l < L; ++l)
        phase(l) = std::arg(X[static_cast<size_t>(bins[static_cast<size_t>(l)])]);
      cur = synthesize(N, bins, ms.amplitudes, phase, fft);
      const double c = crest(cur);
      if (c < best) {
        best = c;
        best_phase = phase;
        x = cur;
      }
    }
    ms.phases = best_phase;
  }

  // Scaling to the RMS or the peak.
  const double rms = std::sqrt(x.squaredNorm() / static_cast<double>(N));
  const double peak = x.cwiseAbs().maxCoeff();
  const double scale = spec.peak ? *spec.peak / peak : spec.rms / rms;
  ms.signal = scale * x;
  ms.amplitudes *= scale;
  ms.crest_factor = peak / rms;
  return ms;
}

}  // namespace poise
