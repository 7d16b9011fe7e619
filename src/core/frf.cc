#include "poise/core/frf.h"

#include <cmath>
#include <limits>

#include "poise/core/error.h"

namespace poise {

FrfData::FrfData(Vector freq_hz, std::vector<CMatrix> response, std::vector<Channel> inputs,
                 std::vector<Channel> outputs)
    : freq_hz_(std::move(freq_hz)), response_(std::move(response)) {
  POISE_THROW_UNLESS(static_cast<Index>(response_.size()) == freq_hz_.size(),
                     "response: expected one matrix per frequency (" +
                         std::to_string(freq_hz_.size()) + "), got " +
                         std::to_string(response_.size()));
  require_finite("freq_hz", Matrix(freq_hz_));
  for (Index k = 0; k < freq_hz_.size(); ++k) {
    POISE_THROW_UNLESS(freq_hz_(k) >= 0.0, "freq_hz: expected frequencies ≥ 0, got " +
                                               std::to_string(freq_hz_(k)));
    if (k > 0)
      POISE_THROW_UNLESS(freq_hz_(k) > freq_hz_(k - 1),
                         "freq_hz: expected strictly increasing frequencies at index " +
                             std::to_string(k));
  }
  const Index p = response_.empty() ? static_cast<Index>(outputs.size()) : response_[0].rows();
  const Index m = response_.empty() ? static_cast<Index>(inputs.size()) : response_[0].cols();
  for (size_t k = 0; k < response_.size(); ++k) {
    if (response_[k].rows() != p || response_[k].cols() != m)
      throw InvalidArgument("response[" + std::to_string(k) + "]: expected " +
                            shape_string(p, m) + ", got " +
                            shape_string(response_[k].rows(), response_[k].cols()));
  }
  inputs_ = inputs.empty() ? make_channels("u", m) : std::move(inputs);
  outputs_ = outputs.empty() ? make_channels("y", p) : std::move(outputs);
  POISE_THROW_UNLESS(static_cast<Index>(inputs_.size()) == m,
                     "inputs: expected " + std::to_string(m) + " channels, got " +
                         std::to_string(inputs_.size()));
  POISE_THROW_UNLESS(static_cast<Index>(outputs_.size()) == p,
                     "outputs: expected " + std::to_string(p) + " channels, got " +
                         std::to_string(outputs_.size()));
}

CVector FrfData::element(Index i, Index j) const {
  POISE_THROW_UNLESS(i >= 0 && i < num_outputs() && j >= 0 && j < num_inputs(),
                     "element: index (" + std::to_string(i) + ", " + std::to_string(j) +
                         ") out of range for " + shape_string(num_outputs(), num_inputs()));
  CVector e(num_frequencies());
  for (Index k = 0; k < num_frequencies(); ++k) e(k) = response_[static_cast<size_t>(k)](i, j);
  return e;
}

void FrfData::set_covariance(std::vector<CMatrix> covariance) {
  const Index pm = num_outputs() * num_inputs();
  POISE_THROW_UNLESS(static_cast<Index>(covariance.size()) == num_frequencies(),
                     "covariance: expected one matrix per frequency (" +
                         std::to_string(num_frequencies()) + "), got " +
                         std::to_string(covariance.size()));
  for (size_t k = 0; k < covariance.size(); ++k) {
    if (covariance[k].rows() != pm || covariance[k].cols() != pm)
      throw InvalidArgument("covariance[" + std::to_string(k) + "]: expected " +
                            shape_string(pm, pm) + ", got " +
                            shape_string(covariance[k].rows(), covariance[k].cols()));
  }
  covariance_ = std::move(covariance);
}

Matrix FrfData::variance(Index k) const {
  POISE_THROW_UNLESS(has_covariance(), "variance: this FRF carries no covariance");
  const Index p = num_outputs(), m = num_inputs();
  Matrix v(p, m);
  const CMatrix& c = covariance_[static_cast<size_t>(k)];
  for (Index j = 0; j < m; ++j)
    for (Index i = 0; i < p; ++i) v(i, j) = c(i + p * j, i + p * j).real();
  return v;
}

FrfData FrfData::subset(const std::vector<Index>& in, const std::vector<Index>& out) const {
  const Index p = num_outputs();
  std::vector<CMatrix> resp;
  resp.reserve(response_.size());
  std::vector<Channel> ins, outs;
  for (Index j : in) {
    POISE_THROW_UNLESS(j >= 0 && j < num_inputs(), "in: input index out of range");
    ins.push_back(inputs_[static_cast<size_t>(j)]);
  }
  for (Index i : out) {
    POISE_THROW_UNLESS(i >= 0 && i < num_outputs(), "out: output index out of range");
    outs.push_back(outputs_[static_cast<size_t>(i)]);
  }
  const Index ps = static_cast<Index>(out.size()), ms = static_cast<Index>(in.size());
  for (const auto& G : response_) {
    CMatrix g(ps, ms);
    for (Index b = 0; b < ms; ++b)
      for (Index a = 0; a < ps; ++a) g(a, b) = G(out[a], in[b]);
    resp.push_back(std::move(g));
  }
  FrfData result(freq_hz_, std::move(resp), ins, outs);
  if (has_covariance()) {
    std::vector<CMatrix> cov;
    cov.reserve(covariance_.size());
    for (const auto& c : covariance_) {
      CMatrix cs(ps * ms, ps * ms);
      for (Index b2 = 0; b2 < ms; ++b2)
        for (Index a2 = 0; a2 < ps; ++a2)
          for (Index b1 = 0; b1 < ms; ++b1)
            for (Index a1 = 0; a1 < ps; ++a1)
              cs(a1 + ps * b1, a2 + ps * b2) = c(out[a1] + p * in[b1], out[a2] + p * in[b2]);
      cov.push_back(std::move(cs));
    }
    result.set_covariance(std::move(cov));
  }
  return result;
}

double confidence_radius_factor(Index periods, double level) {
  POISE_THROW_UNLESS(periods >= 2, "periods: a variance estimate needs at least 2 periods, got " +
                                       std::to_string(periods));
  POISE_THROW_UNLESS(level > 0.0 && level < 1.0,
                     "level: expected a probability in (0, 1), got " + std::to_string(level));
  // |Ĝ − G|²/σ̂² ~ F(2, ν) with ν = 2(P − 1) for a circular complex Gaussian error whose variance
  // is estimated from P periods. F(2, ν) has the closed-form CDF 1 − (1 + 2x/ν)^(−ν/2), so its
  // quantile is x = ν/2 ((1 − level)^(−2/ν) − 1).
  const double nu = 2.0 * static_cast<double>(periods - 1);
  const double quantile = 0.5 * nu * (std::pow(1.0 - level, -2.0 / nu) - 1.0);
  return std::sqrt(quantile);
}

namespace {

using RowCMatrix = Eigen::Matrix<Complex, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Solves (s I − H) X = W for upper Hessenberg H by Gaussian elimination with partial pivoting
// between adjacent rows (the only rows with nonzeros below the diagonal), O(n²(1 + m)).
// M and X are work arrays (row-major, so each row operation is contiguous). Returns false when
// a pivot is exactly zero (s is an eigenvalue).
bool solve_shifted_hessenberg(const Matrix& H, Complex s, const RowCMatrix& W, RowCMatrix& M,
                              RowCMatrix& X) {
  const Index n = H.rows();
  const Index m = W.cols();
  M = -H.cast<Complex>();
  M.diagonal().array() += s;
  X = W;
  for (Index k = 0; k + 1 < n; ++k) {
    if (std::abs(M(k + 1, k)) > std::abs(M(k, k))) {
      M.row(k).tail(n - k).swap(M.row(k + 1).tail(n - k));
      X.row(k).swap(X.row(k + 1));
    }
    if (M(k, k) == Complex(0.0)) return false;
    const Complex f = M(k + 1, k) / M(k, k);
    if (f != Complex(0.0)) {
      M.row(k + 1).tail(n - k - 1) -= f * M.row(k).tail(n - k - 1);
      X.row(k + 1) -= f * X.row(k);
    }
  }
  for (Index i = n - 1; i >= 0; --i) {
    if (M(i, i) == Complex(0.0)) return false;
    if (i + 1 < n) X.row(i) -= M.row(i).tail(n - i - 1) * X.bottomRows(n - i - 1);
    X.row(i) /= M(i, i);
  }
  (void)m;
  return true;
}

}  // namespace

FrfData frequency_response(const StateSpace& sys, const Vector& freq_hz) {
  const Index n = sys.num_states(), m = sys.num_inputs(), p = sys.num_outputs();
  std::vector<CMatrix> resp;
  resp.reserve(static_cast<size_t>(freq_hz.size()));
  require_finite("freq_hz", Matrix(freq_hz));
  if (n == 0) {
    for (Index k = 0; k < freq_hz.size(); ++k) resp.push_back(sys.D().cast<Complex>());
    return FrfData(freq_hz, std::move(resp), sys.inputs(), sys.outputs());
  }
  // One Hessenberg reduction H = Qᵀ A Q; then G(s) = (C Q)(sI − H)⁻¹(Qᵀ B) + D.
  Eigen::HessenbergDecomposition<Matrix> hess(sys.A());
  const Matrix Q = hess.matrixQ();
  Matrix H = hess.matrixH();
  const RowCMatrix W = (Q.transpose() * sys.B()).cast<Complex>();
  const CMatrix CQ = (sys.C() * Q).cast<Complex>();
  const CMatrix D = sys.D().cast<Complex>();
  RowCMatrix M(n, n), X(n, m);
  const double inf = std::numeric_limits<double>::infinity();
  for (Index k = 0; k < freq_hz.size(); ++k) {
    const double w = 2.0 * M_PI * freq_hz(k);
    const Complex s = sys.is_discrete() ? std::exp(Complex(0.0, w * sys.ts())) : Complex(0.0, w);
    if (solve_shifted_hessenberg(H, s, W, M, X)) {
      resp.push_back(CQ * X + D);
    } else {
      resp.push_back(CMatrix::Constant(p, m, Complex(inf, inf)));
    }
  }
  return FrfData(freq_hz, std::move(resp), sys.inputs(), sys.outputs());
}

FrfData frequency_response_like(const StateSpace& sys, const FrfData& data) {
  return frequency_response(sys, data.freq_hz());
}

Vector logspace_hz(double f_min_hz, double f_max_hz, Index n) {
  POISE_THROW_UNLESS(f_min_hz > 0.0 && f_max_hz > f_min_hz,
                     "logspace_hz: expected 0 < f_min < f_max, got " + std::to_string(f_min_hz) +
                         " and " + std::to_string(f_max_hz));
  POISE_THROW_UNLESS(n >= 2, "logspace_hz: expected at least 2 points, got " + std::to_string(n));
  Vector f(n);
  const double a = std::log10(f_min_hz), b = std::log10(f_max_hz);
  for (Index k = 0; k < n; ++k) f(k) = std::pow(10.0, a + (b - a) * k / static_cast<double>(n - 1));
  f(n - 1) = f_max_hz;
  f(0) = f_min_hz;
  return f;
}

}  // namespace poise
