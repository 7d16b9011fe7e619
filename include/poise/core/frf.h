/// @file
/// Frequency-response data and the frequency response of state-space systems.
#pragma once

#include <string>
#include <vector>

#include "poise/core/state_space.h"

namespace poise {

/// Frequency-response data: at each frequency f_k (Hz) a complex p×m matrix G(f_k), laid out
/// (outputs × inputs × frequencies) as in python-control, with the input and output channels it
/// belongs to, and optionally the covariance of each element.
///
/// The covariance, when present, is per frequency the (p·m)×(p·m) complex covariance
/// cov(vec G(f_k)) (column-major vec: element (i, j) at index i + p·j). `variance(k)` gives its
/// diagonal as a p×m matrix of real variances.
class FrfData {
 public:
  FrfData() = default;
  /// @p response has one p×m matrix per frequency; @p freq_hz must be finite, ≥ 0 and
  /// strictly increasing. Channels default to u1.. and y1...
  FrfData(Vector freq_hz, std::vector<CMatrix> response, std::vector<Channel> inputs = {},
          std::vector<Channel> outputs = {});

  /// The frequencies f_k (Hz), strictly increasing.
  const Vector& freq_hz() const { return freq_hz_; }
  /// Number of frequencies.
  Index num_frequencies() const { return freq_hz_.size(); }
  /// Number of inputs m.
  Index num_inputs() const { return static_cast<Index>(inputs_.size()); }
  /// Number of outputs p.
  Index num_outputs() const { return static_cast<Index>(outputs_.size()); }
  /// The m input channels, in order.
  const std::vector<Channel>& inputs() const { return inputs_; }
  /// The p output channels, in order.
  const std::vector<Channel>& outputs() const { return outputs_; }

  /// G(f_k), p×m.
  const CMatrix& at(Index k) const { return response_[static_cast<size_t>(k)]; }
  /// G(f_k) for every frequency, one p×m matrix each.
  const std::vector<CMatrix>& response() const { return response_; }
  /// Element (i, j) over all frequencies.
  CVector element(Index i, Index j) const;

  /// True when a covariance was set.
  bool has_covariance() const { return !covariance_.empty(); }
  /// Sets one (p·m)×(p·m) Hermitian covariance per frequency.
  void set_covariance(std::vector<CMatrix> covariance);
  /// cov(vec G(f_k)), (p·m)×(p·m); only when has_covariance().
  const CMatrix& covariance(Index k) const { return covariance_[static_cast<size_t>(k)]; }
  /// One covariance per frequency; empty when there is none.
  const std::vector<CMatrix>& covariance() const { return covariance_; }
  /// Variance of each element at frequency k (p×m, real); throws when there is no covariance.
  Matrix variance(Index k) const;

  /// The data from inputs @p in to outputs @p out (covariance restricted accordingly).
  FrfData subset(const std::vector<Index>& in, const std::vector<Index>& out) const;

 private:
  Vector freq_hz_;
  std::vector<CMatrix> response_;
  std::vector<CMatrix> covariance_;
  std::vector<Channel> inputs_, outputs_;
};

/// Radius factor for a 95 % confidence disc of a circular complex Gaussian estimate whose
/// variance σ² was estimated from @p periods periods: √F₀.₉₅(2, 2(P−1)) scaled so that the
/// disc |G − Ĝ| ≤ factor·σ̂ holds with 95 % probability. For periods ≤ 1 throws.
double confidence_radius_factor(Index periods, double level = 0.95);

/// Frequency response G(jω) = C (jωI − A)⁻¹ B + D (continuous) or C (e^{jωTs}I − A)⁻¹ B + D
/// (discrete) at the frequencies @p freq_hz (Hz).
///
/// Method: A is balanced (LAPACK dgebal, diagonal scaling T by powers of two) and reduced once
/// to upper Hessenberg form H = Qᵀ T⁻¹ A T Q (Householder); per frequency the shifted
/// Hessenberg system (sI − H) X = Qᵀ T⁻¹ B is solved in O(n²·m) by Gaussian elimination with
/// adjacent-row partial pivoting, for 8 frequencies at once (one per SIMD lane), instead of an
/// O(n³) dense LU; then G = (C T Q) X + D. Frequencies at a pole give Inf entries.
FrfData frequency_response(const StateSpace& sys, const Vector& freq_hz);

/// Evaluates @p sys at the frequencies of @p data with the same channel labels as @p sys.
FrfData frequency_response_like(const StateSpace& sys, const FrfData& data);

/// n frequencies logarithmically spaced from @p f_min_hz to @p f_max_hz inclusive.
Vector logspace_hz(double f_min_hz, double f_max_hz, Index n);

}  // namespace poise
