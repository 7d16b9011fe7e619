// Structured frequency-domain fits P1 = M_inv/s² + D and P2 = P1 + Σ modes, by weighted linear
// least squares with rank constraints and, for the poles, variable projection with
// Levenberg–Marquardt. See include/poise/ident/fit.h for the equations and references.
#include "poise/ident/fit.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <sstream>

#include "poise/core/discretize.h"
#include "poise/core/error.h"
#include "poise/core/format.h"

namespace poise {
namespace {

double median_of(const Matrix& a) {
  std::vector<double> v(a.data(), a.data() + a.size());
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

std::string sci(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2g", v);
  return buf;
}

// ---------------------------------------------------------------------------------------------
// The data of a fit.

// The lines used, the (compensated) FRF, the weights.
struct FitData {
  Index p = 0, m = 0;
  std::vector<Index> lines;   // indices into the FRF
  Vector freq_hz;             // K
  std::vector<CMatrix> G;     // K matrices p×m
  CMatrix Gv;                 // K × pm: row k is vec(P̂(f_k))ᵀ (column-major vec)
  Matrix variance;            // K × pm: var(P̂_ij(f_k)) (empty without covariance)
  CMatrix phi_fixed;          // K × 2: the basis functions 1/s² and 1 (or their ZOH forms)
  CVector z;                  // K: s = j2πf, or z = e^{j2πf·ts} with ts > 0
  Vector weight;              // K
  double ts = 0.0;            // > 0: fit the ZOH discretization
  std::vector<Matrix> bound;  // K (empty without covariance)
  Vector emphasis;            // K: (f_1/f_k)², the low-frequency emphasis of the default weight
  Vector mean_variance;       // K: mean_ij var(P̂_ij(f_k)) (empty without covariance)
  bool reweight = false;      // the default weight with model-error reweighting applies
  bool has_covariance() const { return variance.size() > 0; }
  Index num_lines() const { return freq_hz.size(); }
};

std::vector<Index> selected_lines(const FrfData& frf, const FitOptions& opt) {
  std::vector<Index> lines;
  for (Index k = 0; k < frf.num_frequencies(); ++k) {
    const double f = frf.freq_hz()(k);
    if (f <= 0.0) continue;
    if (opt.f_min_hz > 0.0 && f < opt.f_min_hz) continue;
    if (opt.f_max_hz > 0.0 && f > opt.f_max_hz) continue;
    lines.push_back(k);
  }
  return lines;
}

// The first-pass weight of line k (FitOptions::weight).
double first_pass_weight(const FitData& fd, const FitOptions& opt, Index i, Index k) {
  double w;
  if (opt.weight.size() > 0) {
    w = opt.weight(k);
  } else {
    // The relative error (the model error is not known yet).
    const double n2 = fd.G[static_cast<size_t>(i)].squaredNorm();
    w = n2 > 0.0 ? fd.emphasis(i) / n2 : 0.0;
  }
  if (opt.inverse_variance_weight) {
    const double v = fd.mean_variance(i);
    w = v > 0.0 ? w / v : 0.0;
  }
  return w;
}

FitData prepare(const FrfEstimate& est, const FitOptions& opt) {
  opt.validate();
  const FrfData& frf = est.frf;
  POISE_THROW_UNLESS(frf.num_frequencies() > 0, "frf: the FRF estimate has no lines");
  POISE_THROW_UNLESS(opt.weight.size() == 0 || opt.weight.size() == frf.num_frequencies(),
                     "FitOptions.weight: expected " + std::to_string(frf.num_frequencies()) +
                         " entries (one per line), got " + std::to_string(opt.weight.size()));
  POISE_THROW_UNLESS(!opt.inverse_variance_weight || frf.has_covariance(),
                     "FitOptions.inverse_variance_weight: the FRF has no covariance");
  FitData fd;
  fd.p = frf.num_outputs();
  fd.m = frf.num_inputs();
  fd.lines = selected_lines(frf, opt);
  const Index K = static_cast<Index>(fd.lines.size()), pm = fd.p * fd.m;
  POISE_THROW_UNLESS(K >= 2, "FitOptions: fewer than 2 lines with f > 0 in [f_min_hz, f_max_hz]");
  const bool cov = frf.has_covariance();
  fd.reweight =
      opt.weight.size() == 0 && !opt.inverse_variance_weight && cov && opt.reweight_passes > 0;
  fd.ts = opt.sampled_zoh && est.fs_hz > 0.0 ? 1.0 / est.fs_hz : 0.0;
  fd.freq_hz.resize(K);
  fd.weight.resize(K);
  fd.emphasis.resize(K);
  fd.Gv.resize(K, pm);
  fd.phi_fixed.resize(K, 2);
  fd.z.resize(K);
  if (cov) {
    fd.mean_variance.resize(K);
    fd.variance.resize(K, pm);
  }
  const double f1 = frf.freq_hz()(fd.lines[0]);
  const double emphasis =
      opt.emphasis_exponent.value_or(est.input_kind == InputKind::kZeroOrderHold ? 2.0 : 0.0);
  for (Index i = 0; i < K; ++i) {
    const Index k = fd.lines[static_cast<size_t>(i)];
    const double f = frf.freq_hz()(k);
    fd.freq_hz(i) = f;
    const CMatrix& g = frf.at(k);
    require_finite("frf", g);
    fd.G.push_back(g);
    fd.Gv.row(i) = g.reshaped().transpose();
    fd.emphasis(i) = std::pow(f1 / f, emphasis);
    if (cov) {
      const Matrix v = frf.variance(k);
      fd.variance.row(i) = v.reshaped().transpose();
      fd.mean_variance(i) = v.mean();
      fd.bound.push_back(est.bound(k));
    }
    // φ_0 = 1/s², φ_1 = 1; ZOH: φ_0 = T²(z+1)/(2(z−1)²) at z = e^{jωT}.
    fd.phi_fixed(i, 1) = 1.0;
    if (fd.ts > 0.0) {
      const Complex z = std::polar(1.0, 2.0 * M_PI * f * fd.ts);
      fd.z(i) = z;
      fd.phi_fixed(i, 0) = fd.ts * fd.ts * (z + 1.0) / (2.0 * (z - 1.0) * (z - 1.0));
    } else {
      const Complex s(0.0, 2.0 * M_PI * f);
      fd.z(i) = s;
      fd.phi_fixed(i, 0) = 1.0 / (s * s);
    }
    fd.weight(i) = first_pass_weight(fd, opt, i, k);
  }
  POISE_THROW_UNLESS(fd.weight.maxCoeff() > 0.0, "FitOptions.weight: all weights are zero");
  return fd;
}

// ---------------------------------------------------------------------------------------------
// Basis functions and regressors.

struct Pole {
  double w, zeta;  // rad/s, damping ratio
};

// The mode basis function at every line, φ(f_k) = 1/(s² + 2ζωs + ω²), or with ts > 0 its ZOH
// equivalent C (zI − A_d)⁻¹ B_d (ẍ = −ω²x − 2ζωẋ + u, y = x); with @p dphi (K × 2) also its
// derivatives with respect to ln ω and ln ζ. The ZOH derivatives are exact: the Fréchet
// derivative of the exponential is a block of the exponential of [[M, dM], [0, M]] (Van Loan,
// "Computing integrals involving the matrix exponential", IEEE TAC 23(3), 1978,
// doi:10.1109/TAC.1978.1101743).
void mode_basis(const FitData& fd, const Pole& pl, CVector& phi, CMatrix* dphi) {
  const Index K = fd.num_lines();
  const double w = pl.w, zeta = pl.zeta;
  phi.resize(K);
  if (dphi) dphi->resize(K, 2);
  if (fd.ts <= 0.0) {
    for (Index k = 0; k < K; ++k) {
      const Complex s = fd.z(k);
      const Complex f = 1.0 / (s * s + 2.0 * zeta * w * s + w * w);
      phi(k) = f;
      if (dphi) {
        (*dphi)(k, 0) = -(2.0 * zeta * w * s + 2.0 * w * w) * f * f;  // ∂/∂ln ω
        (*dphi)(k, 1) = -(2.0 * zeta * w * s) * f * f;                // ∂/∂ln ζ
      }
    }
    return;
  }
  // exp of the 9×9 block matrix [[M, dM_ω, dM_ζ], [0, M, 0], [0, 0, M]]: top row of blocks
  // (e^M, L(M, dM_ω), L(M, dM_ζ)); M = [[A, B], [0, 0]]·ts.
  const double T = fd.ts;
  Matrix X = Matrix::Zero(9, 9);
  for (Index b = 0; b < 3; ++b) {
    X(3 * b, 3 * b + 1) = T;
    X(3 * b + 1, 3 * b) = -w * w * T;
    X(3 * b + 1, 3 * b + 1) = -2.0 * zeta * w * T;
    X(3 * b + 1, 3 * b + 2) = T;
  }
  X(1, 3) = -2.0 * w * w * T;
  X(1, 4) = -2.0 * zeta * w * T;
  X(1, 7) = -2.0 * zeta * w * T;
  const Matrix E = expm(dphi ? X : Matrix(X.topLeftCorner(3, 3)));
  const Eigen::Matrix2d Ad = E.block(0, 0, 2, 2);
  const Eigen::Vector2d Bd = E.block(0, 2, 2, 1);
  for (Index k = 0; k < K; ++k) {
    const Complex z = fd.z(k);
    // (zI − A_d)⁻¹ by the 2×2 adjugate.
    const Complex a = z - Ad(0, 0), b = -Ad(0, 1), c = -Ad(1, 0), d = z - Ad(1, 1);
    const Complex det = a * d - b * c;
    const Eigen::Matrix2cd inv = (Eigen::Matrix2cd() << d, -b, -c, a).finished() / det;
    const Eigen::Vector2cd x = inv * Bd.cast<Complex>();
    phi(k) = x(0);
    if (!dphi) continue;
    for (Index q = 0; q < 2; ++q) {
      // dφ = e_1ᵀ (zI − A_d)⁻¹ (dA_d x + dB_d).
      const Eigen::Matrix2d dA = E.block(0, 3 + 3 * q, 2, 2);
      const Eigen::Vector2d dB = E.block(0, 5 + 3 * q, 2, 1);
      const Eigen::Vector2cd rhs = dA.cast<Complex>() * x + dB.cast<Complex>();
      (*dphi)(k, q) = inv(0, 0) * rhs(0) + inv(0, 1) * rhs(1);
    }
  }
}

// The complex basis Φ (K × (2 + k)): [1/s², 1, modes]; with @p dphi (K × 2k) the derivatives of
// the mode columns with respect to (ln ω_i, ln ζ_i).
CMatrix basis_matrix(const FitData& fd, const std::vector<Pole>& poles, CMatrix* dphi) {
  const Index K = fd.num_lines(), k = static_cast<Index>(poles.size());
  CMatrix phi(K, 2 + k);
  phi.leftCols(2) = fd.phi_fixed;
  if (dphi) dphi->resize(K, 2 * k);
  CVector col;
  CMatrix dcol;
  for (Index i = 0; i < k; ++i) {
    mode_basis(fd, poles[static_cast<size_t>(i)], col, dphi ? &dcol : nullptr);
    phi.col(2 + i) = col;
    if (dphi) dphi->middleCols(2 * i, 2) = dcol;
  }
  return phi;
}

// Real least-squares rows of a complex K × n matrix X with line weights √w_k: rows 2k and
// 2k + 1 hold √w_k Re X(k, :) and √w_k Im X(k, :).
Matrix stacked(const CMatrix& X, const Vector& sw) {
  Matrix S(2 * X.rows(), X.cols());
  for (Index k = 0; k < X.rows(); ++k) {
    S.row(2 * k) = sw(k) * X.row(k).real();
    S.row(2 * k + 1) = sw(k) * X.row(k).imag();
  }
  return S;
}

// The model at every line, K × pm: Φ Θ.
CMatrix model_values(const CMatrix& phi, const Matrix& theta) {
  return phi * theta.cast<Complex>();
}

// ---------------------------------------------------------------------------------------------
// The linear step for fixed poles. Rows of Θ (L × pm): M_inv, D, residues (vec, column-major).

// The weighted data: Y (2K × pm) and √w.
struct WeightedData {
  Vector sw;
  Matrix Y;
};

WeightedData weighted_data(const FitData& fd, const Vector& weight) {
  WeightedData wd;
  wd.sw = weight.cwiseSqrt();
  wd.Y = stacked(fd.Gv, wd.sw);
  return wd;
}

// The unconstrained solution Θ = A⁺Y by one column-scaled, column-pivoted QR of the small
// regressor A (2K × L) applied to all p·m right-hand sides at once.
struct Projection {
  Matrix A;                               // 2K × L
  Vector scale;                           // column scaling of A
  Eigen::ColPivHouseholderQR<Matrix> qr;  // of A·diag(scale)
  Matrix theta;                           // L × pm
  Matrix residual;                        // 2K × pm: Y − AΘ = P⊥Y
  double cost = 0.0;                      // ‖P⊥Y‖²_F
  bool full_rank = true;
  // P⊥X = X − A A⁺X, the part of X orthogonal to the columns of A.
  Matrix orthogonal(const Matrix& X) const { return X - A * (scale.asDiagonal() * qr.solve(X)); }
  // (AᵀA)⁻¹ = S (A_sᵀA_s)⁻¹ S with A_s Π = QR: (A_sᵀA_s)⁻¹ = Π R⁻¹R⁻ᵀ Πᵀ.
  Matrix gram_inverse() const;
};

Matrix Projection::gram_inverse() const {
  const Index L = A.cols();
  const Matrix R = qr.matrixQR().topRows(L).triangularView<Eigen::Upper>();
  const Matrix Rinv = R.triangularView<Eigen::Upper>().solve(Matrix::Identity(L, L));
  const Matrix Pi = qr.colsPermutation();
  return scale.asDiagonal() * (Pi * Rinv * Rinv.transpose() * Pi.transpose()) * scale.asDiagonal();
}

Projection project(Matrix A, const Matrix& Y) {
  Projection pr;
  const Index L = A.cols();
  // Column scaling for conditioning (1/s² and 1 differ by orders of magnitude).
  pr.scale = A.colwise().norm().transpose();
  for (Index l = 0; l < L; ++l) pr.scale(l) = pr.scale(l) > 0.0 ? 1.0 / pr.scale(l) : 1.0;
  pr.qr.setThreshold(1e-12);
  pr.qr.compute(A * pr.scale.asDiagonal());
  pr.full_rank = pr.qr.rank() == L;
  pr.theta = pr.scale.asDiagonal() * pr.qr.solve(Y);
  pr.residual = Y - A * pr.theta;
  pr.cost = pr.residual.squaredNorm();
  pr.A = std::move(A);
  return pr;
}

// The constrained blocks X_a (p × m, rank ≤ r_a) as factors X_a = C_a B_aᵀ (C_a: p × r_a,
// B_a: m × r_a).
struct BlockFactors {
  std::vector<Matrix> C, B;
};

// Q = Σ_ab G_s,ab ⟨X_a − X*_a, X_b − X*_b⟩_F, the cost above the unconstrained minimum.
double excess_cost(const Matrix& Gs, const std::vector<Matrix>& X0, const BlockFactors& f) {
  const Index nc = Gs.rows();
  Matrix Dl(nc, X0[0].size());
  for (Index a = 0; a < nc; ++a) {
    const size_t ua = static_cast<size_t>(a);
    Dl.row(a) = (f.C[ua] * f.B[ua].transpose() - X0[ua]).reshaped().transpose();
  }
  return (Dl.transpose() * Gs * Dl).trace();
}

// The left factors of all blocks at once for fixed right factors (one ALS half step): ∂Q/∂C_a
// = 0 is Σ_b C_b (G_s,ab B_bᵀ B_a) = Z_a B_a with Z_a = Σ_b G_s,ab X*_b, i.e. C N = T with the
// symmetric N (block (b, a): G_s,ab B_bᵀB_a) and T = [Z_a B_a]_a; solved by a complete
// orthogonal decomposition of N (minimum norm when a block vanishes).
void solve_left_factors(const Matrix& Gs, const std::vector<Matrix>& Z,
                        const std::vector<Matrix>& B, std::vector<Matrix>& C) {
  const size_t nc = B.size();
  std::vector<Index> off(nc + 1, 0);
  for (size_t a = 0; a < nc; ++a) off[a + 1] = off[a] + B[a].cols();
  const Index R = off[nc], rows = Z[0].rows();
  if (R == 0) return;
  Matrix N(R, R), T(rows, R);
  for (size_t a = 0; a < nc; ++a) {
    T.middleCols(off[a], B[a].cols()) = Z[a] * B[a];
    for (size_t b = 0; b < nc; ++b)
      N.block(off[b], off[a], B[b].cols(), B[a].cols()) =
          Gs(static_cast<Index>(a), static_cast<Index>(b)) * (B[b].transpose() * B[a]);
  }
  const Matrix Ct = N.completeOrthogonalDecomposition().solve(Matrix(T.transpose()));
  for (size_t a = 0; a < nc; ++a) C[a] = Ct.middleRows(off[a], B[a].cols()).transpose();
}

// The rank-constrained Θ (rank M_inv = r, residues rank 1) from the unconstrained solution Θ*:
// V(Θ) = V* + tr((Θ − Θ*)ᵀ G (Θ − Θ*)), G = AᵀA. D (row 1) is eliminated (Schur complement
// G_s over the constrained rows), the constrained rows X_a = C_a B_aᵀ start from the truncated
// SVDs of Θ*_a (exact for P1, where there is one block) or from @p warm (the factors of a
// nearby solution, from @p factors of an earlier call), then alternating least squares: all
// C_a for fixed B_a, all B_a for fixed C_a (each an exact joint minimization, so Q decreases
// monotonically; B_a re-orthonormalized by QR), until Q drops by less than 1e-12·(V* + Q) in a
// cycle; then the optimal D for the constrained rows, G_11 D = (AᵀY)_1 − Σ_c G_1c Θ_c.
Matrix constrained_theta(const Projection& pr, const Matrix& Y, Index r, Index p, Index m,
                         const BlockFactors* warm = nullptr, BlockFactors* factors = nullptr) {
  const Matrix& A = pr.A;
  const Index L = A.cols();
  const Matrix G = A.transpose() * A;
  std::vector<Index> c{0};  // constrained rows
  for (Index l = 2; l < L; ++l) c.push_back(l);
  const Index nc = static_cast<Index>(c.size());
  Matrix Gs(nc, nc);
  for (Index a = 0; a < nc; ++a)
    for (Index b = 0; b < nc; ++b) Gs(a, b) = G(c[a], c[b]) - G(c[a], 1) * G(1, c[b]) / G(1, 1);
  std::vector<Matrix> X0, Z(static_cast<size_t>(nc), Matrix::Zero(p, m)), Zt;
  for (Index a = 0; a < nc; ++a) X0.push_back(pr.theta.row(c[a]).reshaped(p, m));
  const bool warm_fits = warm && static_cast<Index>(warm->B.size()) == nc &&
                         warm->B[0].cols() == std::min(r, std::min(p, m));
  BlockFactors f = warm_fits ? *warm : BlockFactors{};
  for (Index a = 0; a < nc && !warm_fits; ++a) {
    const Index ra = std::min(a == 0 ? r : Index(1), std::min(p, m));
    Eigen::JacobiSVD<Matrix> svd(X0[static_cast<size_t>(a)],
                                 Eigen::ComputeThinU | Eigen::ComputeThinV);
    f.C.push_back(svd.matrixU().leftCols(ra) * svd.singularValues().head(ra).asDiagonal());
    f.B.push_back(svd.matrixV().leftCols(ra));
  }
  for (Index a = 0; a < nc; ++a)
    for (Index b = 0; b < nc; ++b)
      Z[static_cast<size_t>(a)] += Gs(a, b) * X0[static_cast<size_t>(b)];
  for (const Matrix& z : Z) Zt.push_back(z.transpose());
  double q = excess_cost(Gs, X0, f);
  for (int it = 0; it < 200 && nc > 1; ++it) {
    solve_left_factors(Gs, Z, f.B, f.C);
    solve_left_factors(Gs, Zt, f.C, f.B);
    for (size_t a = 0; a < f.B.size(); ++a) {
      if (f.B[a].cols() == 0) continue;
      Eigen::HouseholderQR<Matrix> qr(f.B[a]);
      const Index ra = f.B[a].cols();
      const Matrix Rq = qr.matrixQR().topRows(ra).triangularView<Eigen::Upper>();
      f.B[a] = qr.householderQ() * Matrix::Identity(m, ra);
      f.C[a] = f.C[a] * Rq.transpose();
    }
    const double q_next = excess_cost(Gs, X0, f);
    const bool done = q - q_next <= 1e-12 * (pr.cost + q_next);
    q = std::min(q, q_next);
    if (done) break;
  }
  Matrix Th = pr.theta;
  for (Index a = 0; a < nc; ++a) {
    const size_t ua = static_cast<size_t>(a);
    Th.row(c[a]) = (f.C[ua] * f.B[ua].transpose()).reshaped(1, p * m);
  }
  if (factors) *factors = std::move(f);
  Matrix rhs = A.col(1).transpose() * Y;
  for (Index a = 0; a < nc; ++a) rhs -= G(1, c[a]) * Th.row(c[a]);
  Th.row(1) = rhs / G(1, 1);
  return Th;
}

// ---------------------------------------------------------------------------------------------
// The rigid-body rank from the data (FitOptions::rigid_rank).

struct RankDecision {
  Index rank = 0;
  bool from_data = false;
  Vector whitened_sv;
  double threshold = std::numeric_limits<double>::quiet_NaN();
  std::string text;
};

// Row and column scales a_i, b_j with a_i b_j the geometric-mean (log least-squares) fit of the
// positive p × m matrix S: ln a_i = mean_j ln S_ij, ln b_j = mean_i ln S_ij − mean ln S. Scaling
// row i (column j) of S by c scales a_i (b_j) by c and leaves the others unchanged.
void geometric_scales(Matrix S, Vector& a, Vector& b) {
  const double top = S.maxCoeff();
  const double floor = top > 0.0 ? 1e-12 * top : 1.0;
  S = S.cwiseMax(floor).array().log().matrix();
  a = S.rowwise().mean().array().exp().matrix();
  b = (S.colwise().mean().array() - S.mean()).exp().matrix().transpose();
}

// The rule's weight, scale-invariant: the relative first-pass weight of the balanced FRF,
// w_k = (f_1/f_k)² / ‖diag(1/ρ) P̂(f_k) diag(1/γ)‖²_F with ρ, γ the geometric scales of the
// element RMS magnitudes rms_k |P̂_ij(f_k)|.
Vector rank_rule_weight(const FitData& fd) {
  const Index K = fd.num_lines(), p = fd.p, m = fd.m;
  const Matrix rms = (fd.Gv.cwiseAbs2().colwise().mean().cwiseSqrt()).reshaped(p, m);
  Vector rho, gamma;
  geometric_scales(rms, rho, gamma);
  Vector w(K);
  for (Index k = 0; k < K; ++k) {
    const double n2 = (rho.cwiseInverse().asDiagonal() * fd.G[static_cast<size_t>(k)] *
                       gamma.cwiseInverse().asDiagonal())
                          .squaredNorm();
    w(k) = n2 > 0.0 ? fd.emphasis(k) / n2 : 0.0;
  }
  return w;
}

std::string sv_list(const Vector& s) {
  std::string out;
  for (Index i = 0; i < s.size(); ++i) out += (i ? ", " : "") + sci(s(i));
  return out;
}

// The rule of FitOptions::rigid_rank at the poles @p poles (none for P1), in the steps of its
// documentation: the unconstrained solve, the standard errors s_ij of M̂ (sandwich), the
// whitening and the count against κ(√p + √m) (or the gap rule without covariance).
RankDecision rigid_rank_rule(const FitData& fd, const std::vector<Pole>& poles) {
  const Index K = fd.num_lines(), p = fd.p, m = fd.m, pm = p * m;
  const WeightedData wd = weighted_data(fd, rank_rule_weight(fd));
  const CMatrix phi = basis_matrix(fd, poles, nullptr);
  const Projection pr = project(stacked(phi, wd.sw), wd.Y);
  // h = first row of A⁺ = (AᵀA)⁻¹Aᵀ: M̂_ij = h·Y_ij.
  const Index L = pr.A.cols();
  const Matrix e0 = Matrix::Identity(L, L).col(0);
  const Vector h = pr.A * (pr.gram_inverse() * e0);
  // Per-line expected squared error of each element: its variance plus the squared misfit of
  // the unconstrained fit; split equally between the real and the imaginary row.
  const Matrix misfit = (fd.Gv - model_values(phi, pr.theta)).cwiseAbs2();
  Matrix s2 = Matrix::Zero(1, pm);
  for (Index k = 0; k < K; ++k) {
    Matrix e2 = misfit.row(k);
    if (fd.has_covariance()) e2 += fd.variance.row(k);
    s2 += (h(2 * k) * h(2 * k) + h(2 * k + 1) * h(2 * k + 1)) * wd.sw(k) * wd.sw(k) * 0.5 * e2;
  }
  const Matrix s = s2.cwiseSqrt().reshaped(p, m);
  Vector a, b;
  geometric_scales(s, a, b);
  const Matrix M = pr.theta.row(0).reshaped(p, m);
  const Matrix W = a.cwiseInverse().asDiagonal() * M * b.cwiseInverse().asDiagonal();
  RankDecision rd;
  rd.whitened_sv = Eigen::JacobiSVD<Matrix>(W).singularValues();
  const Index n = rd.whitened_sv.size();
  const std::string svs = "whitened singular values " + sv_list(rd.whitened_sv);
  if (fd.has_covariance()) {
    rd.threshold = kRigidRankKappa * (std::sqrt(double(p)) + std::sqrt(double(m)));
    rd.rank = (rd.whitened_sv.array() > rd.threshold).count();
    rd.text = "rank " + std::to_string(rd.rank) + ": " + svs + " against threshold " +
              sci(rd.threshold) + " = " + format_number(kRigidRankKappa) + "·(√" +
              std::to_string(p) + " + √" + std::to_string(m) + ")";
    return rd;
  }
  // Without covariance: the largest relative gap σ_i/σ_{i+1}, when above kRigidRankGap.
  Index best = 0;
  double gap = 0.0;
  for (Index i = 0; i + 1 < n; ++i) {
    const double g = rd.whitened_sv(i + 1) > 0.0 ? rd.whitened_sv(i) / rd.whitened_sv(i + 1)
                                                 : std::numeric_limits<double>::infinity();
    if (g > gap) gap = g, best = i + 1;
  }
  if (gap >= kRigidRankGap) {
    rd.rank = best;
    rd.text = "rank " + std::to_string(rd.rank) + " (no covariance: largest gap " + sci(gap) +
              " ≥ " + sci(kRigidRankGap) + "): " + svs;
  } else {
    rd.rank = std::min<Index>({3, p, m});
    rd.text = "rank " + std::to_string(rd.rank) + " = min(3, p, m) (no covariance and no gap ≥ " +
              sci(kRigidRankGap) + "): " + svs;
  }
  return rd;
}

// The rank to use: FitOptions::rigid_rank when set, else the rule's.
RankDecision decide_rank(const FitData& fd, const FitOptions& opt, const std::vector<Pole>& poles) {
  RankDecision rd = rigid_rank_rule(fd, poles);
  if (!opt.rigid_rank) {
    rd.from_data = true;
    rd.rank = std::min(rd.rank, std::min(fd.p, fd.m));
    return rd;
  }
  rd.text = "rank " + std::to_string(*opt.rigid_rank) + " given (the rule: " + rd.text + ")";
  rd.rank = *opt.rigid_rank;
  return rd;
}

void check_rank_option(const FitOptions& opt, Index p, Index m) {
  if (!opt.rigid_rank) return;
  const Index r = *opt.rigid_rank;
  POISE_THROW_UNLESS(r >= 0 && r <= std::min(p, m),
                     "FitOptions.rigid_rank: expected 0 … min(outputs, inputs) = " +
                         std::to_string(std::min(p, m)) + ", got " + std::to_string(r));
}

// ---------------------------------------------------------------------------------------------
// Reweighting and the report.

// The default weight with the model error of the fit (θ, poles): w_k = (f_1/f_k)² / (σ̄_k² + ē_k²)
// (see FitOptions::weight). Returns the largest relative change against fd.weight in @p change.
Vector model_error_weight(const FitData& fd, const CMatrix& phi, const Matrix& theta,
                          double& change) {
  const Index K = fd.num_lines();
  const double pm = static_cast<double>(fd.p * fd.m);
  const CMatrix model = model_values(phi, theta);
  Vector w(K);
  change = 0.0;
  for (Index k = 0; k < K; ++k) {
    const double e2 = (fd.Gv.row(k) - model.row(k)).squaredNorm() / pm;
    // Floor: a relative error of 1e-10, so that an exact, noise-free line cannot take all weight.
    const double den = std::max(fd.mean_variance(k) + e2, 1e-20 * fd.Gv.row(k).squaredNorm() / pm);
    w(k) = den > 0.0 ? fd.emphasis(k) / den : 0.0;
    const double old = fd.weight(k);
    change =
        std::max(change, old > 0.0 ? std::abs(w(k) - old) / old : (w(k) > 0.0 ? INFINITY : 0.0));
  }
  return w;
}

// Local maxima of the residual ‖P̂ − P‖_F, largest first (at most 5). (Not relative to ‖P̂‖: a
// missing resonance raises P̂ and the residual alike, and a low-order model that fits the low
// frequencies to their noise level has a relative residual that only grows with frequency.)
Vector residual_peaks(const FitData& fd, const Vector& res) {
  const Index K = res.size();
  std::vector<std::pair<double, double>> peaks;
  for (Index k = 1; k + 1 < K; ++k)
    if (res(k) > res(k - 1) && res(k) >= res(k + 1)) peaks.emplace_back(res(k), fd.freq_hz(k));
  std::sort(peaks.begin(), peaks.end(), [](auto& a, auto& b) { return a.first > b.first; });
  const Index np = std::min<Index>(5, static_cast<Index>(peaks.size()));
  Vector out(np);
  for (Index i = 0; i < np; ++i) out(i) = peaks[static_cast<size_t>(i)].second;
  return out;
}

// Per-element figures of the report and the residual peaks.
void fill_report(const FitData& fd, const CMatrix& phi, const Matrix& theta, FitReport& rep) {
  const Index p = fd.p, m = fd.m, K = fd.num_lines();
  const bool with_bound = !fd.bound.empty();
  const CMatrix model = model_values(phi, theta);
  rep.rms_relative_error = Matrix::Zero(p, m);
  if (with_bound) {
    rep.fraction_within_bound = Matrix::Zero(p, m);
    rep.max_error_to_bound = Matrix::Zero(p, m);
  }
  Vector res(K);  // ‖P̂ − P‖_F per line
  for (Index k = 0; k < K; ++k) {
    const CMatrix& g = fd.G[static_cast<size_t>(k)];
    const CMatrix e = g - model.row(k).reshaped(p, m);
    res(k) = e.norm();
    for (Index j = 0; j < m; ++j)
      for (Index i = 0; i < p; ++i) {
        const double ae = std::abs(e(i, j));
        rep.rms_relative_error(i, j) += std::pow(ae / std::max(std::abs(g(i, j)), 1e-300), 2);
        if (with_bound) {
          const double b = fd.bound[static_cast<size_t>(k)](i, j);
          rep.fraction_within_bound(i, j) += ae <= b ? 1.0 : 0.0;
          rep.max_error_to_bound(i, j) =
              std::max(rep.max_error_to_bound(i, j), b > 0.0 ? ae / b : INFINITY);
        }
      }
  }
  rep.rms_relative_error = (rep.rms_relative_error / static_cast<double>(K)).cwiseSqrt();
  if (with_bound) rep.fraction_within_bound /= static_cast<double>(K);
  rep.residual_peaks_hz = residual_peaks(fd, res);
}

std::vector<FittedMode> modes_from(const Matrix& theta, const std::vector<Pole>& poles, Index p,
                                   Index m) {
  std::vector<FittedMode> modes;
  for (size_t i = 0; i < poles.size(); ++i) {
    const Matrix Rm = theta.row(2 + static_cast<Index>(i)).reshaped(p, m);
    Eigen::JacobiSVD<Matrix> svd(Rm, Eigen::ComputeThinU | Eigen::ComputeThinV);
    FittedMode md;
    md.freq_hz = poles[i].w / (2.0 * M_PI);
    md.damping = poles[i].zeta;
    const double s = std::sqrt(svd.singularValues()(0));
    md.c = s * svd.matrixU().col(0);
    md.b = s * svd.matrixV().col(0);
    Index imax;
    md.b.cwiseAbs().maxCoeff(&imax);
    if (md.b(imax) < 0.0) {
      md.b = -md.b;
      md.c = -md.c;
    }
    modes.push_back(md);
  }
  return modes;
}

void set_rank_report(const RankDecision& rd, FitReport& rep) {
  rep.rigid_rank = rd.rank;
  rep.rigid_rank_from_data = rd.from_data;
  rep.rigid_whitened_singular_values = rd.whitened_sv;
  rep.rigid_rank_threshold = rd.threshold;
  rep.rigid_rank_decision = rd.text;
}

// The standard deviations of the modes' ln ω and ln ζ by the sandwich rule of FitReport::modes:
// J_q = −vec(u_q θ_lᵀ + v_l g_qᵀ) (the variable-projection Jacobian of varpro_derivatives, at the
// final Θ), H = JᵀJ, S = JᵀΣ_r J with Σ_r = diag(w_k var P̂_e(f_k)/2), cov x = H⁻¹ S H⁻¹. J is
// formed one element e at a time (a 2K × 2k block), so memory stays O(K·k).
void mode_uncertainty(const FitData& fd, const Projection& pr, const Matrix& theta,
                      const std::vector<Pole>& poles, std::vector<FittedMode>& modes) {
  const Index k = static_cast<Index>(poles.size()), K = fd.num_lines(), pm = fd.p * fd.m;
  if (k == 0 || !fd.has_covariance() || !pr.full_rank) return;
  const Vector sw = fd.weight.cwiseSqrt();
  CMatrix dphi;
  basis_matrix(fd, poles, &dphi);
  const Matrix dA = stacked(dphi, sw);  // 2K × 2k: a_q
  const Matrix R = stacked(fd.Gv, sw) - pr.A * theta;
  const Matrix U = pr.orthogonal(dA);         // u_q
  const Matrix V = pr.A * pr.gram_inverse();  // column l: v_l
  const Matrix G = R.transpose() * dA;        // pm × 2k: column q is g_q
  Matrix H = Matrix::Zero(2 * k, 2 * k), S = Matrix::Zero(2 * k, 2 * k), B(2 * K, 2 * k);
  Vector sig(2 * K);
  for (Index e = 0; e < pm; ++e) {
    for (Index q = 0; q < 2 * k; ++q) {
      const Index l = 2 + q / 2;
      B.col(q) = -(U.col(q) * theta(l, e) + V.col(l) * G(e, q));
    }
    for (Index kk = 0; kk < K; ++kk)
      sig(2 * kk) = sig(2 * kk + 1) = 0.5 * fd.weight(kk) * fd.variance(kk, e);
    H.noalias() += B.transpose() * B;
    S.noalias() += B.transpose() * sig.asDiagonal() * B;
  }
  Eigen::LDLT<Matrix> ldlt(H);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return;
  const Matrix Hi = ldlt.solve(Matrix::Identity(2 * k, 2 * k));
  const Matrix C = Hi * S * Hi;
  for (Index i = 0; i < k && static_cast<size_t>(i) < modes.size(); ++i) {
    const double vw = C(2 * i, 2 * i), vz = C(2 * i + 1, 2 * i + 1);
    if (vw >= 0.0 && std::isfinite(vw))
      modes[static_cast<size_t>(i)].freq_std_hz =
          modes[static_cast<size_t>(i)].freq_hz * std::sqrt(vw);
    if (vz >= 0.0 && std::isfinite(vz))
      modes[static_cast<size_t>(i)].damping_std =
          modes[static_cast<size_t>(i)].damping * std::sqrt(vz);
  }
}

// The warnings of FitReport::warnings.
void fit_warnings(const FitData& fd, FitReport& rep) {
  if (rep.status == FitStatus::kMaxIterations)
    rep.warnings.push_back("the fit stopped at the iteration limit (" +
                           std::to_string(rep.iterations) +
                           " Levenberg–Marquardt steps): the result may not be the optimum");
  if (rep.status == FitStatus::kIllConditioned) rep.warnings.push_back(rep.message);
  if (!fd.bound.empty() && rep.fraction_within_bound.size()) {
    rep.overall_fraction_within_bound = rep.fraction_within_bound.mean();
    const double out = 1.0 - rep.overall_fraction_within_bound;
    if (out > kPoorFitShare) {
      char buf[200];
      std::snprintf(buf, sizeof buf,
                    "the model lies outside the 95 %% bounds on %.0f %% of the (line, element) "
                    "pairs (more than %.0f %%); median relative error %.2g",
                    100.0 * out, 100.0 * kPoorFitShare, median_of(rep.rms_relative_error));
      rep.warnings.push_back(buf);
    }
  }
}

// The model and the report from the final constrained Θ at @p poles.
FitResult finish(const FrfEstimate& est, const FitData& fd, const Projection& pr,
                 const Matrix& theta, const std::vector<Pole>& poles, Index r, FitReport rep) {
  const Index p = fd.p, m = fd.m;
  const CMatrix phi = basis_matrix(fd, poles, nullptr);
  rep.rigid_singular_values =
      Eigen::JacobiSVD<Matrix>(pr.theta.row(0).reshaped(p, m)).singularValues();
  rep.modes = modes_from(theta, poles, p, m);
  mode_uncertainty(fd, pr, theta, poles, rep.modes);
  fill_report(fd, phi, theta, rep);
  fit_warnings(fd, rep);
  // σ of the y outputs (the FRF's outputs are [y; z], y first).
  Index ny = 0;
  for (const Channel& c : est.frf.outputs()) ny += c.group == "y" ? 1 : 0;
  if (est.output_noise_std.size() == static_cast<Index>(est.frf.outputs().size()))
    rep.sensor_noise_m = est.output_noise_std.head(ny);
  FitResult res;
  res.model = realize_modal_model(theta.row(0).reshaped(p, m), r, theta.row(1).reshaped(p, m),
                                  rep.modes, est.frf.inputs(), est.frf.outputs());
  res.report = std::move(rep);
  return res;
}

// ---------------------------------------------------------------------------------------------
// Variable projection for the poles: x = (ln ω_1, ln ζ_1, …, ln ω_k, ln ζ_k).

std::vector<Pole> poles_of(const Vector& x) {
  std::vector<Pole> poles(static_cast<size_t>(x.size() / 2));
  for (size_t i = 0; i < poles.size(); ++i)
    poles[i] = {std::exp(x(2 * static_cast<Index>(i))), std::exp(x(2 * static_cast<Index>(i) + 1))};
  return poles;
}

Vector x_of(const std::vector<Pole>& poles) {
  Vector x(2 * static_cast<Index>(poles.size()));
  for (size_t i = 0; i < poles.size(); ++i) {
    x(2 * static_cast<Index>(i)) = std::log(poles[i].w);
    x(2 * static_cast<Index>(i) + 1) = std::log(poles[i].zeta);
  }
  return x;
}

// The projected cost F(x) = ½‖R(x)‖²_F, R = Y − A(x)Θ(x), at one point, with (after
// varpro_derivatives) its gradient and a Hessian approximation.
struct VarProPoint {
  double cost = INFINITY;
  Vector grad;
  Matrix hess;
  Projection pr;
  Matrix theta;          // unconstrained (r < 0) or rank-constrained Θ
  Matrix R;              // 2K × pm
  BlockFactors factors;  // of the constrained blocks (r ≥ 0)
};

// F at x: the projection and, with r ≥ 0, the rank-constrained Θ (constrained_theta, from the
// factors @p warm of a nearby point when given).
VarProPoint varpro_value(const FitData& fd, const WeightedData& wd, const Vector& x, Index r,
                         const BlockFactors* warm = nullptr) {
  VarProPoint pt;
  if (!x.allFinite()) return pt;
  const CMatrix phi = basis_matrix(fd, poles_of(x), nullptr);
  if (!phi.allFinite()) return pt;
  pt.pr = project(stacked(phi, wd.sw), wd.Y);
  if (r >= 0) {
    pt.theta = constrained_theta(pt.pr, wd.Y, r, fd.p, fd.m, warm, &pt.factors);
    pt.R = wd.Y - pt.pr.A * pt.theta;
  } else {
    pt.theta = pt.pr.theta;
    pt.R = pt.pr.residual;
  }
  pt.cost = 0.5 * pt.R.squaredNorm();
  if (!std::isfinite(pt.cost)) pt.cost = INFINITY;
  return pt;
}

// The gradient of F and, with @p hessian, the Gauss–Newton Hessian, with a_q = ∂A/∂x_q (nonzero
// only in the column l of the pole of x_q) and θ_l row l of Θ.
//
// Unconstrained Θ = A⁺Y: the Golub–Pereyra Jacobian of vec R ([1], eq. (4.3)),
//
//     J_q = −vec(u_q θ_lᵀ + v_l g_qᵀ),  u_q = P⊥a_q,  v_l = A(AᵀA)⁻¹e_l,  g_q = Rᵀa_q;
//
// since u_q ⊥ range A ∋ v_l and AᵀR = 0,
//
//     ∇F_q = −a_qᵀ R θ_lᵀ,   (JᵀJ)_qq' = (u_qᵀu_q')(θ_l·θ_l') + [(AᵀA)⁻¹]_ll' (g_q·g_q'),
//
// O(K·(2 + k)·p·m), without forming J (2K·p·m × 2k). Rank-constrained Θ (the polish): the same
// gradient formula at the fixed constrained Θ, exact at the constrained optimum (Danskin's
// theorem); its Hessian is the unconstrained one at the start of the polish, then secant
// (BFGS) updates (levenberg_marquardt): the projected Gauss–Newton Hessian lets Θ absorb moves
// that the rank-1 residues cannot, and LM with it alone crawls.
void varpro_derivatives(const FitData& fd, const WeightedData& wd, const Vector& x, bool hessian,
                        VarProPoint& pt) {
  const Index k = x.size() / 2;
  CMatrix dphi;
  basis_matrix(fd, poles_of(x), &dphi);
  const Matrix dA = stacked(dphi, wd.sw);   // 2K × 2k: the columns a_q
  const Matrix Gm = dA.transpose() * pt.R;  // row q: g_qᵀ
  pt.grad.resize(2 * k);
  for (Index q = 0; q < 2 * k; ++q) pt.grad(q) = -Gm.row(q).dot(pt.theta.row(2 + q / 2));
  if (!hessian) return;
  const Matrix U = pt.pr.orthogonal(dA);
  const Matrix Ginv = pt.pr.full_rank ? pt.pr.gram_inverse() : Matrix::Zero(2 + k, 2 + k);
  const Matrix UtU = U.transpose() * U, GGt = Gm * Gm.transpose();
  const Matrix TTt = pt.theta * pt.theta.transpose();
  pt.hess.resize(2 * k, 2 * k);
  for (Index q = 0; q < 2 * k; ++q)
    for (Index q2 = 0; q2 < 2 * k; ++q2) {
      const Index l = 2 + q / 2, l2 = 2 + q2 / 2;
      pt.hess(q, q2) = UtU(q, q2) * TTt(l, l2) + Ginv(l, l2) * GGt(q, q2);
    }
  if (!pt.grad.allFinite() || !pt.hess.allFinite()) pt.cost = INFINITY;
}

enum class LmStop {
  kCostTolerance,
  kStepTolerance,
  kGradientTolerance,
  kNoReduction,
  kMaxIterations,
  kFailed
};

struct LmResult {
  Vector x;
  int iterations = 0;  // trial steps (one cost evaluation each)
  LmStop stop = LmStop::kFailed;
  double cost = INFINITY;
};

// The box the poles are kept in: f_1/10 ≤ ω/2π ≤ 10·f_K and 1e-6 ≤ ζ ≤ 10 (a pole outside it
// is not one the lines can determine; without the box, ζ of a pole far from every line drifts
// without bound because the cost no longer depends on it).
struct PoleBox {
  Vector lo, hi;
  PoleBox(const FitData& fd, Index k) : lo(2 * k), hi(2 * k) {
    for (Index i = 0; i < k; ++i) {
      lo(2 * i) = std::log(2.0 * M_PI * fd.freq_hz(0) / 10.0);
      hi(2 * i) = std::log(2.0 * M_PI * fd.freq_hz(fd.num_lines() - 1) * 10.0);
      lo(2 * i + 1) = std::log(1e-6);
      hi(2 * i + 1) = std::log(10.0);
    }
  }
  Vector clamp(const Vector& x) const { return x.cwiseMax(lo).cwiseMin(hi); }
};

// BFGS update of B with the step s and the gradient change y (skipped unless yᵀs > 0, which
// keeps B positive definite).
void bfgs_update(const Vector& s, const Vector& y, Matrix& B) {
  const double ys = y.dot(s);
  if (!(ys > 1e-12 * y.norm() * s.norm())) return;
  const Vector Bs = B * s;
  B += y * y.transpose() / ys - Bs * Bs.transpose() / s.dot(Bs);
}

// Levenberg–Marquardt on F(x) = ½‖R(x)‖², projected on the pole box: trial x' = clamp(x + δ),
// (H + μ diag H) δ = −∇F, accepted when F decreases; the damping μ updated by the gain ratio
// ρ = (F(x) − F(x')) / (−∇Fᵀδ' − ½δ'ᵀHδ'), δ' = x' − x, as in Nielsen (1999): μ ← μ·max(1/3,
// 1 − (2ρ − 1)³) on success, μ ← μν, ν ← 2ν on failure (K. Madsen, H. B. Nielsen, O. Tingleff,
// "Methods for non-linear least squares problems", 2nd ed., DTU 2004, §3.2, with Marquardt's
// scaling diag H). H: Gauss–Newton at every accepted point (r < 0), or Gauss–Newton at the
// start and BFGS updates (r ≥ 0, see varpro_derivatives). Stops when an accepted step reduces F
// by at most tol·F, when ‖δ'‖ ≤ tol·(‖x‖ + tol), when every gradient entry is at most
// tol·√H_qq·‖R‖ (the cosine test of MINPACK), when μ exceeds 1e16 (no step reduces F), or
// after max_iter trial steps.
LmResult levenberg_marquardt(const FitData& fd, const WeightedData& wd, const Vector& x0, Index r,
                             int max_iter, double tol) {
  const PoleBox box(fd, x0.size() / 2);
  LmResult res;
  Vector x = box.clamp(x0);
  VarProPoint pt = varpro_value(fd, wd, x, r);
  if (std::isfinite(pt.cost)) varpro_derivatives(fd, wd, x, true, pt);
  res.x = x;
  res.cost = pt.cost;
  if (!std::isfinite(pt.cost)) return res;
  double mu = 1e-3, nu = 2.0;
  res.stop = LmStop::kMaxIterations;
  while (res.iterations < max_iter) {
    const Vector d = pt.hess.diagonal().cwiseMax(1e-30 * pt.hess.diagonal().maxCoeff());
    if ((pt.grad.array().abs() <= tol * d.array().sqrt() * std::sqrt(2.0 * pt.cost)).all()) {
      res.stop = LmStop::kGradientTolerance;
      break;
    }
    const Matrix Hd = pt.hess + mu * Matrix(d.asDiagonal());
    const Vector xt = box.clamp(x - Hd.ldlt().solve(pt.grad));
    const Vector step = xt - x;
    if (step.norm() <= tol * (x.norm() + tol)) {
      res.stop = LmStop::kStepTolerance;
      break;
    }
    ++res.iterations;
    VarProPoint trial = varpro_value(fd, wd, xt, r, &pt.factors);
    const double predicted = -pt.grad.dot(step) - 0.5 * step.dot(pt.hess * step);
    const double actual = pt.cost - trial.cost;
    if (std::isfinite(trial.cost) && actual > 0.0 && predicted > 0.0) {
      varpro_derivatives(fd, wd, xt, r < 0, trial);
      if (r >= 0) {
        trial.hess = pt.hess;
        bfgs_update(step, trial.grad - pt.grad, trial.hess);
      }
      if (!std::isfinite(trial.cost)) break;
      const double rho = actual / predicted;
      x = xt;
      pt = std::move(trial);
      mu *= std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * std::min(rho, 1.0) - 1.0, 3));
      nu = 2.0;
      if (actual <= tol * (pt.cost + actual)) {
        res.stop = LmStop::kCostTolerance;
        break;
      }
    } else {
      mu *= nu;
      nu *= 2.0;
      if (!(mu < 1e16)) {
        res.stop = LmStop::kNoReduction;
        break;
      }
    }
  }
  res.x = x;
  res.cost = pt.cost;
  return res;
}

// ---------------------------------------------------------------------------------------------
// P2: the steps of fit_modal.

// Start values by a greedy grid search: mode after mode, every interior line of the band (or the
// given frequency) as ω and ζ ∈ {0.003, 0.01, 0.03, 0.1}, the candidate with the least projected
// cost kept. Adding one column a to the projection lowers the cost ‖P⊥Y‖² by
// ‖(P⊥a)ᵀ P⊥Y‖² / ‖P⊥a‖², so all candidates are scored at once from the candidate columns
// (computed once) projected on the current basis: two matrix products per mode.
std::vector<Pole> start_poles(const FitData& fd, const WeightedData& wd, const FitOptions& opt) {
  const Index K = fd.num_lines(), k = opt.num_modes;
  if (opt.initial_damping.size() > 0) {  // both given: no search
    std::vector<Pole> start;
    for (Index i = 0; i < k; ++i)
      start.push_back({2.0 * M_PI * opt.initial_freq_hz(i), opt.initial_damping(i)});
    return start;
  }
  const std::vector<double> zetas = {0.003, 0.01, 0.03, 0.1};
  const bool given = opt.initial_freq_hz.size() > 0;
  std::vector<Pole> cand;
  std::vector<Index> cand_mode;  // with given frequencies: the mode each candidate belongs to
  for (Index i = 0; i < (given ? k : 1); ++i)
    for (Index l = given ? 0 : 1; l < (given ? 1 : K - 1); ++l)
      for (double z : zetas) {
        cand.push_back({2.0 * M_PI * (given ? opt.initial_freq_hz(i) : fd.freq_hz(l)), z});
        cand_mode.push_back(i);
      }
  CMatrix phi_c(K, static_cast<Index>(cand.size()));
  CVector col;
  for (size_t c = 0; c < cand.size(); ++c) {
    mode_basis(fd, cand[c], col, nullptr);
    phi_c.col(static_cast<Index>(c)) = col;
  }
  const Matrix C = stacked(phi_c, wd.sw);
  const Vector cnorm2 = C.colwise().squaredNorm().transpose();
  std::vector<Pole> start;
  for (Index i = 0; i < k; ++i) {
    const Projection pr = project(stacked(basis_matrix(fd, start, nullptr), wd.sw), wd.Y);
    const Matrix Cp = pr.orthogonal(C);
    const Vector den = Cp.colwise().squaredNorm().transpose();
    const Vector gain = (Cp.transpose() * pr.residual).rowwise().squaredNorm();
    double best = -1.0;
    Pole best_p{2.0 * M_PI * fd.freq_hz(K - 1), 0.02};
    for (Index c = 0; c < C.cols(); ++c) {
      const Pole& pc = cand[static_cast<size_t>(c)];
      if (given && cand_mode[static_cast<size_t>(c)] != i) continue;
      bool clash = den(c) <= 1e-12 * cnorm2(c);  // (numerically) in the span already
      for (const auto& pl : start) clash |= std::abs(pl.w - pc.w) < 1e-9 * pl.w;
      if (clash) continue;
      const double g = gain(c) / den(c);
      if (g > best) best = g, best_p = pc;
    }
    start.push_back(best_p);
  }
  return start;
}

std::vector<Pole> sorted_by_frequency(const std::vector<Pole>& poles) {
  std::vector<Pole> s = poles;
  std::sort(s.begin(), s.end(), [](const Pole& a, const Pole& b) { return a.w < b.w; });
  return s;
}

// The state of a P2 fit between its steps.
struct ModalState {
  std::vector<Pole> poles;
  WeightedData wd;     // data and weights of the current pass
  int iterations = 0;  // LM trial steps, all runs
};

// Unconstrained variable-projection LM from @p st.poles at the current weights, at most
// @p max_iter trial steps.
LmStop refine_poles(const FitData& fd, const FitOptions& opt, int max_iter, ModalState& st) {
  const LmResult lm = levenberg_marquardt(fd, st.wd, x_of(st.poles), -1, max_iter, opt.tolerance);
  st.iterations += lm.iterations;
  if (std::isfinite(lm.cost)) st.poles = poles_of(lm.x);
  return lm.stop;
}

// The rank-constrained Θ at @p poles and the weights of @p wd (and its projection).
Matrix constrained_at(const FitData& fd, const WeightedData& wd, const std::vector<Pole>& poles,
                      Index r, Projection& pr) {
  pr = project(stacked(basis_matrix(fd, poles, nullptr), wd.sw), wd.Y);
  return constrained_theta(pr, wd.Y, r, fd.p, fd.m);
}

// V = ‖Y − AΘ‖² with the rank constraints at @p poles.
double constrained_cost(const FitData& fd, const WeightedData& wd, const std::vector<Pole>& poles,
                        Index r) {
  Projection pr;
  const Matrix theta = constrained_at(fd, wd, poles, r, pr);
  return (wd.Y - pr.A * theta).squaredNorm();
}

// Model-error reweighting (FitOptions::weight): per pass the weight from the constrained model
// at the current poles, w_k = (f_1/f_k)² / (σ̄_k² + ē_k²), then the unconstrained LM again from
// those poles with at most max_iterations/5 steps (the passes continue one minimization; the
// polish that follows runs the full max_iterations); stops when no weight changes by more than
// reweight_tolerance. Returns the passes done.
int reweight_modal(FitData& fd, const FitOptions& opt, Index r, ModalState& st) {
  int passes = 0;
  for (int pass = 0; fd.reweight && pass < opt.reweight_passes; ++pass) {
    Projection pr;
    const Matrix theta = constrained_at(fd, st.wd, st.poles, r, pr);
    double change = 0.0;
    Vector w = model_error_weight(fd, basis_matrix(fd, st.poles, nullptr), theta, change);
    if (change < opt.reweight_tolerance) break;
    fd.weight = std::move(w);
    st.wd = weighted_data(fd, fd.weight);
    refine_poles(fd, opt, std::max(5, opt.max_iterations / 5), st);
    ++passes;
  }
  return passes;
}

// Status and message of a P2 fit from the stop of its final (polish) LM.
void modal_status(LmStop stop, int passes, FitReport& rep) {
  switch (stop) {
    case LmStop::kCostTolerance:
    case LmStop::kStepTolerance:
    case LmStop::kGradientTolerance:
    case LmStop::kNoReduction:
      rep.status = FitStatus::kConverged;
      rep.message = std::string("Levenberg–Marquardt converged (") +
                    (stop == LmStop::kCostTolerance       ? "cost"
                     : stop == LmStop::kStepTolerance     ? "step"
                     : stop == LmStop::kGradientTolerance ? "gradient"
                                                          : "no further reduction") +
                    ")";
      break;
    case LmStop::kMaxIterations:
      rep.status = FitStatus::kMaxIterations;
      rep.message = "Levenberg–Marquardt reached max_iterations; best result returned";
      break;
    case LmStop::kFailed:
      rep.status = FitStatus::kFailed;
      rep.message = "Levenberg–Marquardt could not evaluate the cost at the start values";
  }
  if (passes > 0) rep.message += ", " + std::to_string(passes) + " model-error reweighting passes";
}

}  // namespace

void FitOptions::validate() const {
  POISE_THROW_UNLESS(num_modes >= 0,
                     "FitOptions.num_modes: expected ≥ 0, got " + std::to_string(num_modes));
  for (Index k = 0; k < weight.size(); ++k)
    POISE_THROW_UNLESS(std::isfinite(weight(k)) && weight(k) >= 0.0,
                       "FitOptions.weight: entry " + std::to_string(k) + " must be finite and ≥ 0");
  POISE_THROW_UNLESS(max_iterations > 0, "FitOptions.max_iterations: expected > 0");
  POISE_THROW_UNLESS(reweight_passes >= 0, "FitOptions.reweight_passes: expected ≥ 0, got " +
                                               std::to_string(reweight_passes));
  POISE_THROW_UNLESS(reweight_tolerance > 0.0, "FitOptions.reweight_tolerance: expected > 0, got " +
                                                   format_number(reweight_tolerance));
  POISE_THROW_UNLESS(tolerance > 0.0, "FitOptions.tolerance: expected > 0");
  POISE_THROW_UNLESS(!emphasis_exponent || (std::isfinite(*emphasis_exponent) &&
                                            *emphasis_exponent >= 0.0 && *emphasis_exponent <= 4.0),
                     "FitOptions.emphasis_exponent: expected in [0, 4], got " +
                         format_number(emphasis_exponent.value_or(0.0)));
  POISE_THROW_UNLESS(initial_freq_hz.size() == 0 || initial_freq_hz.size() == num_modes,
                     "FitOptions.initial_freq_hz: expected " + std::to_string(num_modes) +
                         " entries (num_modes), got " + std::to_string(initial_freq_hz.size()));
  for (Index k = 0; k < initial_freq_hz.size(); ++k)
    POISE_THROW_UNLESS(initial_freq_hz(k) > 0.0, "FitOptions.initial_freq_hz: entries must be > 0");
  POISE_THROW_UNLESS(
      initial_damping.size() == 0 || initial_damping.size() == initial_freq_hz.size(),
      "FitOptions.initial_damping: expected " + std::to_string(initial_freq_hz.size()) +
          " entries (as initial_freq_hz), got " + std::to_string(initial_damping.size()));
  for (Index k = 0; k < initial_damping.size(); ++k)
    POISE_THROW_UNLESS(initial_damping(k) > 0.0 && initial_damping(k) < 1.0,
                       "FitOptions.initial_damping: entries must lie in (0, 1)");
}

StandardPlant realize_modal_model(const Matrix& M_inv, Index rigid_rank, const Matrix& D,
                                  const std::vector<FittedMode>& modes,
                                  const std::vector<Channel>& inputs,
                                  const std::vector<Channel>& outputs) {
  const Index p = M_inv.rows(), m = M_inv.cols();
  require_shape("D", D, p, m);
  POISE_THROW_UNLESS(
      static_cast<Index>(inputs.size()) == m && static_cast<Index>(outputs.size()) == p,
      "realize_modal_model: expected " + std::to_string(m) + " input and " + std::to_string(p) +
          " output channels");
  POISE_THROW_UNLESS(rigid_rank >= 0 && rigid_rank <= std::min(p, m),
                     "rigid_rank: expected 0 … " + std::to_string(std::min(p, m)));
  const Index r = rigid_rank, k = static_cast<Index>(modes.size()), n = 2 * r + 2 * k;
  Matrix A = Matrix::Zero(n, n), B = Matrix::Zero(n, m), C = Matrix::Zero(p, n);
  if (r > 0) {
    Eigen::JacobiSVD<Matrix> svd(M_inv, Eigen::ComputeThinU | Eigen::ComputeThinV);
    for (Index i = 0; i < r; ++i) {
      const double s = std::sqrt(svd.singularValues()(i));
      A(2 * i, 2 * i + 1) = 1.0;
      B.row(2 * i + 1) = s * svd.matrixV().col(i).transpose();
      C.col(2 * i) = s * svd.matrixU().col(i);
    }
  }
  for (Index i = 0; i < k; ++i) {
    const FittedMode& md = modes[static_cast<size_t>(i)];
    require_shape("mode.b", md.b, m, 1);
    require_shape("mode.c", md.c, p, 1);
    const double w = 2.0 * M_PI * md.freq_hz;
    const Index o = 2 * r + 2 * i;
    A(o, o + 1) = 1.0;
    A(o + 1, o) = -w * w;
    A(o + 1, o + 1) = -2.0 * md.damping * w;
    B.row(o + 1) = md.b.transpose();
    C.col(o) = md.c;
  }
  return StandardPlant(StateSpace(A, B, C, D, 0.0, inputs, outputs));
}

FitResult fit_rigid_compliance(const FrfEstimate& est, const FitOptions& options) {
  FitData fd = prepare(est, options);
  check_rank_option(options, fd.p, fd.m);
  FitReport rep;
  const RankDecision rd = decide_rank(fd, options, {});
  const Index r = rd.rank;
  set_rank_report(rd, rep);
  const CMatrix phi = fd.phi_fixed;
  WeightedData wd = weighted_data(fd, fd.weight);
  Projection pr = project(stacked(phi, wd.sw), wd.Y);
  Matrix theta = constrained_theta(pr, wd.Y, r, fd.p, fd.m);
  rep.initial_cost = (wd.Y - pr.A * theta).squaredNorm();
  // Model-error reweighting (FitOptions::weight): each pass one linear solve.
  for (int pass = 0; fd.reweight && pass < options.reweight_passes; ++pass) {
    double change = 0.0;
    Vector w = model_error_weight(fd, phi, theta, change);
    if (change < options.reweight_tolerance) break;
    fd.weight = std::move(w);
    wd = weighted_data(fd, fd.weight);
    pr = project(stacked(phi, wd.sw), wd.Y);
    theta = constrained_theta(pr, wd.Y, r, fd.p, fd.m);
    ++rep.reweight_passes;
  }
  rep.cost = (wd.Y - pr.A * theta).squaredNorm();
  rep.status = pr.full_rank ? FitStatus::kConverged : FitStatus::kIllConditioned;
  rep.message = pr.full_rank
                    ? "linear least squares, rank-" + std::to_string(r) + " M_inv by truncated SVD"
                    : "the regressor [1/s², 1] is rank deficient on these lines";
  if (rep.reweight_passes > 0)
    rep.message += ", " + std::to_string(rep.reweight_passes) + " model-error reweighting passes";
  return finish(est, fd, pr, theta, {}, r, std::move(rep));
}

FitResult fit_at_poles(const FrfEstimate& est, const FitOptions& options,
                       const std::vector<FittedMode>& modes) {
  FitOptions opt = options;
  opt.num_modes = 0;
  opt.initial_freq_hz.resize(0);
  opt.initial_damping.resize(0);
  FitData fd = prepare(est, opt);
  check_rank_option(opt, fd.p, fd.m);
  std::vector<Pole> poles;
  for (const FittedMode& md : modes) {
    POISE_THROW_UNLESS(md.freq_hz > 0.0 && md.damping > 0.0 && std::isfinite(md.freq_hz) &&
                           std::isfinite(md.damping),
                       "fit_at_poles: a mode's frequency and damping must be finite and > 0");
    poles.push_back({2.0 * M_PI * md.freq_hz, md.damping});
  }
  poles = sorted_by_frequency(poles);
  FitReport rep;
  const RankDecision rd = decide_rank(fd, opt, poles);
  const Index r = rd.rank;
  set_rank_report(rd, rep);
  const WeightedData wd = weighted_data(fd, fd.weight);
  Projection pr;
  const Matrix theta = constrained_at(fd, wd, poles, r, pr);
  rep.cost = rep.initial_cost = (wd.Y - pr.A * theta).squaredNorm();
  rep.status = pr.full_rank ? FitStatus::kConverged : FitStatus::kIllConditioned;
  rep.message = pr.full_rank ? "linear least squares at fixed poles"
                             : "the regressor is rank deficient at the given poles";
  return finish(est, fd, pr, theta, poles, r, std::move(rep));
}

FitResult fit_modal(const FrfEstimate& est, const FitOptions& options) {
  POISE_THROW_UNLESS(
      options.num_modes >= 1,
      "FitOptions.num_modes: fit_modal needs ≥ 1 mode, got " + std::to_string(options.num_modes));
  FitData fd = prepare(est, options);
  check_rank_option(options, fd.p, fd.m);
  const Index k = options.num_modes, K = fd.num_lines();
  POISE_THROW_UNLESS(2 * K >= 2 + k + 2 * k, "FitOptions: too few lines (" + std::to_string(K) +
                                                 ") for " + std::to_string(k) + " modes");
  FitReport rep;
  // 1. Start values (greedy grid search) and the unconstrained LM at the first-pass weights.
  ModalState st;
  st.wd = weighted_data(fd, fd.weight);
  const std::vector<Pole> start = start_poles(fd, st.wd, options);
  st.poles = start;
  refine_poles(fd, options, options.max_iterations, st);
  // 2. The rigid-body rank at those poles (rigid_rank_rule); V at the start values.
  const RankDecision rd = decide_rank(fd, options, st.poles);
  const Index r = rd.rank;
  set_rank_report(rd, rep);
  rep.initial_cost = constrained_cost(fd, st.wd, start, r);
  // 3. Model-error reweighting passes.
  rep.reweight_passes = reweight_modal(fd, options, r, st);
  // 4. Polish: LM with the rank constraints inside the projection; modes by frequency.
  const LmResult polish = levenberg_marquardt(fd, st.wd, x_of(sorted_by_frequency(st.poles)), r,
                                              options.max_iterations, options.tolerance);
  st.iterations += polish.iterations;
  if (std::isfinite(polish.cost)) st.poles = poles_of(polish.x);
  st.poles = sorted_by_frequency(st.poles);
  Projection pr;
  const Matrix theta = constrained_at(fd, st.wd, st.poles, r, pr);
  rep.iterations = st.iterations;
  rep.cost = (st.wd.Y - pr.A * theta).squaredNorm();
  modal_status(polish.stop, rep.reweight_passes, rep);
  if (!pr.full_rank) {
    rep.status = FitStatus::kIllConditioned;
    rep.message = "the regressor is rank deficient at the fitted poles (coinciding modes?)";
  }
  for (const auto& pl : st.poles)
    if (!(pl.w > 0.0) || !std::isfinite(pl.w)) rep.status = FitStatus::kFailed;
  return finish(est, fd, pr, theta, st.poles, r, std::move(rep));
}

const char* fit_status_name(FitStatus status) {
  switch (status) {
    case FitStatus::kConverged:
      return "converged";
    case FitStatus::kMaxIterations:
      return "max_iterations";
    case FitStatus::kIllConditioned:
      return "ill_conditioned";
    case FitStatus::kFailed:
      return "failed";
  }
  return "unknown";
}

}  // namespace poise
