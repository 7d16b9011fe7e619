#include "poise/core/frf.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "poise/core/error.h"

extern "C" void dgebal_(const char* job, const int* n, double* a, const int* lda, int* ilo,
                        int* ihi, double* scale, int* info, std::size_t);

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
    POISE_THROW_UNLESS(freq_hz_(k) >= 0.0,
                       "freq_hz: expected frequencies ≥ 0, got " + std::to_string(freq_hz_(k)));
    if (k > 0)
      POISE_THROW_UNLESS(
          freq_hz_(k) > freq_hz_(k - 1),
          "freq_hz: expected strictly increasing frequencies at index " + std::to_string(k));
  }
  const Index p = response_.empty() ? static_cast<Index>(outputs.size()) : response_[0].rows();
  const Index m = response_.empty() ? static_cast<Index>(inputs.size()) : response_[0].cols();
  for (size_t k = 0; k < response_.size(); ++k) {
    if (response_[k].rows() != p || response_[k].cols() != m)
      throw InvalidArgument("response[" + std::to_string(k) + "]: expected " + shape_string(p, m) +
                            ", got " + shape_string(response_[k].rows(), response_[k].cols()));
  }
  inputs_ = inputs.empty() ? make_channels("u", m) : std::move(inputs);
  outputs_ = outputs.empty() ? make_channels("y", p) : std::move(outputs);
  POISE_THROW_UNLESS(
      static_cast<Index>(inputs_.size()) == m,
      "inputs: expected " + std::to_string(m) + " channels, got " + std::to_string(inputs_.size()));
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

// Frequencies solved together, one per SIMD lane. The shifted Hessenberg matrices sI − H of
// all lanes share H, so every operation of the elimination is the same on each lane, including
// the pivot choice (a per-lane select): the lanes never interact. Lane vectors are GCC/Clang
// vector extensions (8 doubles: one AVX-512 register, two AVX2 registers; the compiler splits
// them on narrower targets). A complex lane vector is a pair (re, im) of them ("split" storage),
// so every row update is a plain fused multiply–add on whole registers.
constexpr int kLanes = 8;
using Lanes = double __attribute__((vector_size(kLanes * sizeof(double))));
using Mask = std::int64_t __attribute__((vector_size(kLanes * sizeof(std::int64_t))));

struct CLanes {
  Lanes re, im;
};

inline Lanes splat(double x) { return Lanes{} + x; }
inline Lanes abs(Lanes x) { return x < 0.0 ? -x : x; }

// Work arrays of the batched solve, allocated once per call (none per frequency).
struct HessenbergBatch {
  Index n = 0, m = 0;
  std::vector<Index> row_offset;  // start of row k of the packed upper triangle U
  std::vector<CLanes> U;          // rows of U; row k holds columns k..n−1
  std::vector<CLanes> X;          // right-hand sides, then solutions; entry (i, c) at c·n + i
  std::vector<CLanes> cur;        // the row being eliminated, entry j at j
  std::vector<CLanes> cur_rhs;    // its right-hand side, entry c at c
  std::vector<CLanes> inv_diag;   // U(i, i)⁻¹
  HessenbergBatch(Index n_, Index m_)
      : n(n_),
        m(m_),
        row_offset(static_cast<size_t>(n_)),
        X(static_cast<size_t>(n_ * m_)),
        cur(static_cast<size_t>(n_)),
        cur_rhs(static_cast<size_t>(m_)),
        inv_diag(static_cast<size_t>(n_)) {
    Index off = 0;
    for (Index k = 0; k < n; ++k) {
      row_offset[static_cast<size_t>(k)] = off;
      off += n - k;
    }
    U.resize(static_cast<size_t>(off));
  }
  CLanes* u_row(Index k) { return U.data() + row_offset[static_cast<size_t>(k)] - k; }
  CLanes* x_col(Index c) { return X.data() + c * n; }
};

// Back substitution X(i, c) = (Y(i, c) − Σ_{j>i} U(i, j) X(j, c)) · U(i, i)⁻¹ for kC right-hand
// sides c0..c0+kC−1 at once: each U(i, j) is loaded once for all of them and the kC
// accumulators stay in registers.
template <int kC>
void back_substitute(HessenbergBatch& b, Index c0) {
  const Index n = b.n;
  CLanes* x[kC];
  for (int c = 0; c < kC; ++c) x[c] = b.x_col(c0 + c);
  for (Index i = n - 1; i >= 0; --i) {
    const CLanes* ui = b.u_row(i);
    Lanes ar[kC], ai[kC];
    for (int c = 0; c < kC; ++c) {
      ar[c] = x[c][i].re;
      ai[c] = x[c][i].im;
    }
    for (Index j = i + 1; j < n; ++j) {
      const Lanes ur = ui[j].re, uim = ui[j].im;
      for (int c = 0; c < kC; ++c) {
        const Lanes xr = x[c][j].re, xi = x[c][j].im;
        ar[c] -= ur * xr - uim * xi;
        ai[c] -= ur * xi + uim * xr;
      }
    }
    const CLanes d = b.inv_diag[static_cast<size_t>(i)];
    for (int c = 0; c < kC; ++c) {
      x[c][i].re = ar[c] * d.re - ai[c] * d.im;
      x[c][i].im = ar[c] * d.im + ai[c] * d.re;
    }
  }
}

// Solves (s_l I − H) X_l = W for the kLanes shifts s_l = s.re[l] + i·s.im[l] at once by
// Gaussian elimination with partial pivoting between adjacent rows (the only rows with
// nonzeros below the diagonal of a Hessenberg matrix; pivots chosen by |re| + |im| as LAPACK's
// izamax), then back substitution: O(n²(1 + m)) per lane. Hn is −H row-major, W is n×m
// row-major. Returns a mask that is nonzero on the lanes that met an exactly zero pivot (s_l an
// eigenvalue of H); their X is undefined.
Mask solve_shifted_hessenberg_batch(const double* Hn, const double* W, CLanes s,
                                    HessenbergBatch& b) {
  const Index n = b.n, m = b.m;
  CLanes* cur = b.cur.data();
  CLanes* crhs = b.cur_rhs.data();
  const Lanes zero = splat(0.0);
  Mask bad = Mask{} == 1;  // all false
  // f = o / p with the zero-pivot lanes flagged and given f = 0.
  const auto ratio = [&](Lanes orr, Lanes oi, Lanes pr, Lanes pi, Lanes& fr, Lanes& fi) {
    const Lanes d = pr * pr + pi * pi;
    const Mask z = d == zero;
    bad |= z;
    const Lanes id = z ? zero : 1.0 / d;
    fr = (orr * pr + oi * pi) * id;
    fi = (oi * pr - orr * pi) * id;
  };
  // The current row starts as row 0 of sI − H.
  for (Index j = 0; j < n; ++j) cur[j] = {splat(Hn[j]), zero};
  cur[0].re += s.re;
  cur[0].im += s.im;
  for (Index c = 0; c < m; ++c) crhs[c] = {splat(W[c]), zero};
  for (Index k = 0; k + 1 < n; ++k) {
    // Pivot candidates: the current row (entry a in column k) and row k+1 of sI − H, whose
    // entry in column k is the real subdiagonal h = −H(k+1, k). The pivot row becomes row k of
    // U; the other one, minus f times the pivot row, the new current row. Row k+1 of sI − H is
    // real except for its diagonal s − H(k+1, k+1).
    const double* hrow = Hn + (k + 1) * n;
    CLanes* uk = b.u_row(k);
    const Lanes h = splat(hrow[k]);
    const Lanes ar = cur[k].re, ai = cur[k].im;
    const Mask swap = abs(h) > abs(ar) + abs(ai);
    const Lanes pr = swap ? h : ar, pi = swap ? zero : ai;
    Lanes fr, fi;
    ratio(swap ? ar : h, swap ? ai : zero, pr, pi, fr, fi);
    uk[k] = {pr, pi};
    {
      const Lanes nr = hrow[k + 1] + s.re, ni = s.im;
      const Lanes cr = cur[k + 1].re, ci = cur[k + 1].im;
      const Lanes qr = swap ? nr : cr, qi = swap ? ni : ci;
      const Lanes orr = swap ? cr : nr, oi = swap ? ci : ni;
      uk[k + 1] = {qr, qi};
      cur[k + 1] = {orr - (fr * qr - fi * qi), oi - (fr * qi + fi * qr)};
    }
    for (Index j = k + 2; j < n; ++j) {
      const Lanes nr = splat(hrow[j]);
      const Lanes cr = cur[j].re, ci = cur[j].im;
      const Lanes qr = swap ? nr : cr, qi = swap ? zero : ci;
      const Lanes orr = swap ? cr : nr, oi = swap ? ci : zero;
      uk[j] = {qr, qi};
      cur[j] = {orr - (fr * qr - fi * qi), oi - (fr * qi + fi * qr)};
    }
    // The right-hand sides follow the same row operation; the pivot's becomes row k of Y.
    const double* wrow = W + (k + 1) * m;
    for (Index c = 0; c < m; ++c) {
      const Lanes nr = splat(wrow[c]);
      const Lanes cr = crhs[c].re, ci = crhs[c].im;
      const Lanes qr = swap ? nr : cr, qi = swap ? zero : ci;
      const Lanes orr = swap ? cr : nr, oi = swap ? ci : zero;
      b.x_col(c)[k] = {qr, qi};
      crhs[c] = {orr - (fr * qr - fi * qi), oi - (fr * qi + fi * qr)};
    }
  }
  b.u_row(n - 1)[n - 1] = cur[n - 1];
  for (Index c = 0; c < m; ++c) b.x_col(c)[n - 1] = crhs[c];
  // U(i, i)⁻¹ once for all right-hand sides.
  for (Index i = 0; i < n; ++i) {
    const CLanes d = b.u_row(i)[i];
    Lanes r, im;
    ratio(splat(1.0), zero, d.re, d.im, r, im);
    b.inv_diag[static_cast<size_t>(i)] = {r, im};
  }
  // Back substitution in chunks of at most 6 right-hand sides (12 accumulator registers).
  for (Index c0 = 0; c0 < m;) {
    const Index left = m - c0;
    const Index chunks = (left + 5) / 6;
    const Index kc = (left + chunks - 1) / chunks;  // balanced chunk size, 1..6
    switch (kc) {
      case 1:
        back_substitute<1>(b, c0);
        break;
      case 2:
        back_substitute<2>(b, c0);
        break;
      case 3:
        back_substitute<3>(b, c0);
        break;
      case 4:
        back_substitute<4>(b, c0);
        break;
      case 5:
        back_substitute<5>(b, c0);
        break;
      default:
        back_substitute<6>(b, c0);
        break;
    }
    c0 += kc;
  }
  return bad;
}

}  // namespace

FrfData frequency_response(const StateSpace& sys, const Vector& freq_hz) {
  const Index n = sys.num_states(), m = sys.num_inputs(), p = sys.num_outputs();
  const Index nf = freq_hz.size();
  std::vector<CMatrix> resp;
  resp.reserve(static_cast<size_t>(nf));
  require_finite("freq_hz", Matrix(freq_hz));
  if (n == 0) {
    for (Index k = 0; k < nf; ++k) resp.push_back(sys.D().cast<Complex>());
    return FrfData(freq_hz, std::move(resp), sys.inputs(), sys.outputs());
  }
  // Balancing first (LAPACK dgebal, scaling only): A_b = T⁻¹ A T with T diagonal, powers of
  // two. The Householder reduction is backward stable in norm only; on a realization whose
  // state units differ by decades (SI units of a flexible stage) the unbalanced reduction can
  // lose every digit of the response, the balanced one is as accurate as a dense solve
  // (test FrequencyResponse.BadlyScaledSystemAsAccurateAsDenseSolve).
  Matrix Ab = sys.A();
  Vector t = Vector::Ones(n);
  {
    const int ni = static_cast<int>(n);
    int ilo = 0, ihi = 0, info = 0;
    // dgebal leaves SCALE unwritten for the rows and columns it does not touch (e.g. the
    // zero rows of a rigid-body double integrator): start from ones, and keep the balanced
    // matrix only when it is T⁻¹ A T for the scaling reported.
    Vector scale = Vector::Ones(n);
    dgebal_("S", &ni, Ab.data(), &ni, &ilo, &ihi, scale.data(), &info, 1);
    const bool consistent =
        info == 0 && scale.allFinite() && (scale.array() > 0.0).all() &&
        (Ab - scale.cwiseInverse().asDiagonal() * sys.A() * scale.asDiagonal())
                .cwiseAbs()
                .maxCoeff() <=
            1e-12 * std::max(Ab.cwiseAbs().maxCoeff(), std::numeric_limits<double>::min());
    if (consistent) {
      t = scale;
    } else {
      Ab = sys.A();
    }
  }
  // One Hessenberg reduction H = Qᵀ A_b Q; then G(s) = (C T Q)(sI − H)⁻¹(Qᵀ T⁻¹ B) + D.
  using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  Eigen::HessenbergDecomposition<Matrix> hess(Ab);
  const Matrix Q = hess.matrixQ();
  const RowMatrix Hn = -Matrix(hess.matrixH());
  const RowMatrix W = Q.transpose() * (t.cwiseInverse().asDiagonal() * sys.B());
  const Matrix CQ = (sys.C() * t.asDiagonal()) * Q;
  const Matrix& D = sys.D();
  HessenbergBatch batch(n, m);
  constexpr Index L = kLanes;
  const double inf = std::numeric_limits<double>::infinity();
  for (Index k0 = 0; k0 < nf; k0 += L) {
    const Index nl = std::min(L, nf - k0);  // the last batch repeats its last frequency
    CLanes s;
    for (Index l = 0; l < L; ++l) {
      const double w = 2.0 * M_PI * freq_hz(k0 + std::min(l, nl - 1));
      const Complex z = sys.is_discrete() ? std::exp(Complex(0.0, w * sys.ts())) : Complex(0.0, w);
      s.re[l] = z.real();
      s.im[l] = z.imag();
    }
    const Mask bad = solve_shifted_hessenberg_batch(Hn.data(), W.data(), s, batch);
    // G = (C T Q) X + D on all lanes: a real matrix times split-complex X.
    for (Index l = 0; l < nl; ++l) resp.emplace_back(p, m);
    for (Index c = 0; c < m; ++c) {
      const CLanes* xc = batch.x_col(c);
      for (Index r = 0; r < p; ++r) {
        Lanes gr = splat(D(r, c)), gi = splat(0.0);
        for (Index j = 0; j < n; ++j) {
          const double cq = CQ(r, j);
          gr += cq * xc[j].re;
          gi += cq * xc[j].im;
        }
        for (Index l = 0; l < nl; ++l)
          resp[static_cast<size_t>(k0 + l)](r, c) =
              bad[l] ? Complex(inf, inf) : Complex(gr[l], gi[l]);
      }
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
