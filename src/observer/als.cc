// Autocovariance least squares and the portmanteau whiteness test (poise/observer/als.h).
#include "poise/observer/als.h"

#include <algorithm>
#include <boost/math/distributions/chi_squared.hpp>
#include <cmath>
#include <string>

#include "internal/process_noise.h"
#include "poise/core/error.h"
#include "poise/linalg/lyapunov.h"
#include "poise/linalg/nnls.h"

namespace poise {
namespace {

void require_discrete(const ObserverDesign& d, const char* who) {
  POISE_THROW_UNLESS(d.ok() && d.ts > 0 && d.M.size() > 0,
                     std::string(who) + ": needs a successful discrete observer design");
}

// The innovation blocks must share one width, ny.
Index common_width(const std::vector<Matrix>& blocks, const char* who) {
  POISE_THROW_UNLESS(!blocks.empty(), std::string(who) + ": no innovations given");
  const Index ny = blocks.front().cols();
  for (size_t i = 0; i < blocks.size(); ++i) {
    POISE_THROW_UNLESS(blocks[i].cols() == ny && ny > 0,
                       std::string(who) + ": innovations of record " + std::to_string(i + 1) +
                           " have " + std::to_string(blocks[i].cols()) + " channels, expected " +
                           std::to_string(ny));
    require_finite(std::string(who) + ": innovations of record " + std::to_string(i + 1),
                   blocks[i]);
  }
  return ny;
}

// The block without its column means.
Matrix centred(const Matrix& e) { return e.rowwise() - e.colwise().mean(); }

// Σ_{k=j}^{N−1} e(k) e(k−j)ᵀ.
Matrix lagged_product(const Matrix& e, Index j) {
  const Index N = e.rows();
  return e.bottomRows(N - j).transpose() * e.topRows(N - j);
}

// Qd of the process noise Qn = Bw Q Bwᵀ + q_s Bu Buᵀ over Ts, as design_observer forms it.
Matrix van_loan(const ObserverDesign& d, const Matrix& Q, double q_s) {
  return observer_internal::van_loan(
             d.plant.A, observer_internal::process_noise_intensity(d.plant, Q, q_s), d.ts)
      .Qd;
}

Matrix design_q(const ObserverDesign& d) { return d.tuning.q_matrix(d.plant.Bw.cols()); }

// The stationary covariance of the prediction error ε(k+1) = Ā ε(k) + w(k) − Ad M v(k):
// P = Ā P Āᵀ + Qd + Ad M Rd Mᵀ Adᵀ.
Matrix prediction_covariance(const ObserverDesign& d, const Matrix& Abar, const Matrix& Qd,
                             const Matrix& Rd) {
  const Matrix AM = d.Ad * d.M;
  const Matrix S = Qd + AM * Rd * AM.transpose();
  return solve_discrete_lyapunov(Abar, 0.5 * (S + S.transpose()));
}

// The autocovariances C₀ … C_{L−1} of the innovations for the noise (Qd, Rd) (file comment of
// als.h), stacked as L blocks of ny×ny.
std::vector<Matrix> model_autocovariances(const ObserverDesign& d, const Matrix& Abar,
                                          const Matrix& Qd, const Matrix& Rd, Index L) {
  const Matrix& C = d.plant.Cy;
  const Matrix AM = d.Ad * d.M;
  const Matrix P = prediction_covariance(d, Abar, Qd, Rd);
  std::vector<Matrix> out;
  out.push_back(C * P * C.transpose() + Rd);
  Matrix G = P * C.transpose();  // Āʲ P C̃yᵀ
  Matrix H = AM * Rd;            // Āʲ⁻¹ Ad M Rd
  for (Index j = 1; j < L; ++j) {
    G = Abar * G;
    if (j > 1) H = Abar * H;
    out.push_back(C * G - C * H);
  }
  return out;
}

// The equations' entries of a stack of autocovariances, each channel scaled by 1/s: the upper
// triangle of C₀, then every entry of C₁ … C_{L−1}.
Vector stacked(const std::vector<Matrix>& Cs, const Vector& s) {
  const Index ny = s.size(), L = static_cast<Index>(Cs.size());
  Vector v(ny * (ny + 1) / 2 + (L - 1) * ny * ny);
  Index k = 0;
  for (Index a = 0; a < ny; ++a)
    for (Index b = a; b < ny; ++b) v(k++) = Cs[0](a, b) / (s(a) * s(b));
  for (Index j = 1; j < L; ++j)
    for (Index b = 0; b < ny; ++b)
      for (Index a = 0; a < ny; ++a) v(k++) = Cs[static_cast<size_t>(j)](a, b) / (s(a) * s(b));
  return v;
}

}  // namespace

void AlsOptions::validate() const {
  POISE_THROW_UNLESS(lags >= 2, "als: lags must be ≥ 2, got " + std::to_string(lags));
  POISE_THROW_UNLESS(whiteness_lags >= 1,
                     "als: whiteness_lags must be ≥ 1, got " + std::to_string(whiteness_lags));
  POISE_THROW_UNLESS(level > 0 && level < 1,
                     "als: level must lie in (0, 1), got " + std::to_string(level));
}

Matrix observer_innovations(const ObserverDesign& d, const Matrix& u, const Matrix& y,
                            Matrix* z_hat) {
  require_discrete(d, "observer_innovations");
  const AugmentedPlant& a = d.plant;
  const Index n = d.num_states(), nu = d.nu(), ny = d.ny(), N = u.rows();
  require_shape("observer_innovations: u", u, -1, nu);
  require_shape("observer_innovations: y", y, N, ny);
  require_finite("observer_innovations: u", u);
  require_finite("observer_innovations: y", y);
  const Matrix ut = u.transpose(), yt = y.transpose();
  Matrix e(ny, N), zt(z_hat ? d.nz() : 0, z_hat ? N : 0);
  Vector xpred = Vector::Zero(n), xhat(n), uprev = Vector::Zero(nu);
  for (Index k = 0; k < N; ++k) {
    e.col(k) = yt.col(k) - a.Cy * xpred - a.Dyu * uprev;
    xhat = xpred + d.M * e.col(k);
    if (z_hat) zt.col(k) = a.Cz * xhat + a.Dzu * uprev;
    xpred = d.Ad * xhat + d.Bud * ut.col(k);
    uprev = ut.col(k);
  }
  if (z_hat) *z_hat = zt.transpose();
  return e.transpose();
}

Matrix discrete_process_noise(const ObserverDesign& d, const ObserverTuning& tuning) {
  require_discrete(d, "discrete_process_noise");
  const Index nw = d.plant.Bw.cols();
  const Matrix Q = tuning.q_matrix(nw);
  require_shape("discrete_process_noise: Q", Q, nw, nw);
  return van_loan(d, Q, tuning.q_s);
}

AlsEstimate estimate_noise_als(const ObserverDesign& d, const std::vector<Matrix>& innovations,
                               const AlsOptions& o, const std::vector<Index>& groups) {
  o.validate();
  require_discrete(d, "estimate_noise_als");
  const Index ny = common_width(innovations, "estimate_noise_als");
  POISE_THROW_UNLESS(ny == d.ny(), "estimate_noise_als: innovations have " + std::to_string(ny) +
                                       " channels, the observer " + std::to_string(d.ny()) +
                                       " sensors");
  POISE_THROW_UNLESS(groups.empty() || groups.size() == innovations.size(),
                     "estimate_noise_als: groups: expected one per record (" +
                         std::to_string(innovations.size()) + "), got " +
                         std::to_string(groups.size()));
  Index G = 1;
  for (const Index g : groups) {
    POISE_THROW_UNLESS(g >= 0 && g < static_cast<Index>(innovations.size()),
                       "estimate_noise_als: groups: " + std::to_string(g) + " is out of range");
    G = std::max(G, g + 1);
  }
  const Index L = o.lags, n = d.num_states();
  // The sample autocovariances, pooled over the records of each group.
  std::vector<std::vector<Matrix>> Ch(
      static_cast<size_t>(G), std::vector<Matrix>(static_cast<size_t>(L), Matrix::Zero(ny, ny)));
  Matrix count = Matrix::Zero(G, L);
  AlsEstimate est;
  est.lags = L;
  for (size_t i = 0; i < innovations.size(); ++i) {
    POISE_THROW_UNLESS(innovations[i].rows() >= 2 * L,
                       "estimate_noise_als: record " + std::to_string(i + 1) + " has " +
                           std::to_string(innovations[i].rows()) +
                           " innovation samples, fewer than " + "2L = " + std::to_string(2 * L));
    const Index g = groups.empty() ? 0 : groups[i];
    const Matrix e = centred(innovations[i]);
    for (Index j = 0; j < L; ++j) {
      Ch[static_cast<size_t>(g)][static_cast<size_t>(j)] += lagged_product(e, j);
      count(g, j) += static_cast<double>(e.rows() - j);
    }
    est.samples += e.rows();
  }
  Matrix C0all = Matrix::Zero(ny, ny);
  for (Index g = 0; g < G; ++g) {
    POISE_THROW_UNLESS(count(g, 0) > 0,
                       "estimate_noise_als: groups: group " + std::to_string(g) + " has no record");
    C0all += Ch[static_cast<size_t>(g)][0];
    for (Index j = 0; j < L; ++j) Ch[static_cast<size_t>(g)][static_cast<size_t>(j)] /= count(g, j);
  }
  const Vector s = (C0all.diagonal() / count.col(0).sum()).cwiseSqrt();
  for (Index a = 0; a < ny; ++a)
    POISE_THROW_UNLESS(s(a) > 0, "estimate_noise_als: the innovations of sensor " +
                                     std::to_string(a + 1) + " are constant");

  // The regressor: one column per unknown (θ_q of each group, q_s, ρ₁ … ρ_ny); the rows of a
  // group weighted by √(its samples), so that every equation has about the same scatter.
  const Matrix Abar = d.Ad * (Matrix::Identity(n, n) - d.M * d.plant.Cy);
  const Matrix Qw = van_loan(d, design_q(d), 0.0);
  const Matrix Qs = van_loan(d, Matrix::Zero(d.plant.Bw.cols(), d.plant.Bw.cols()), 1.0);
  const Matrix Z = Matrix::Zero(ny, ny);
  const Vector col_q = stacked(model_autocovariances(d, Abar, Qw, Z, L), s);
  const Vector col_s = stacked(model_autocovariances(d, Abar, Qs, Z, L), s);
  std::vector<Vector> col_r;
  for (Index i = 0; i < ny; ++i) {
    Matrix Ei = Matrix::Zero(ny, ny);
    Ei(i, i) = 1.0;
    col_r.push_back(stacked(model_autocovariances(d, Abar, Matrix::Zero(n, n), Ei, L), s));
  }
  const Index m = col_q.size(), p = G + 1 + ny;
  Matrix A = Matrix::Zero(G * m, p);
  Vector b(G * m);
  for (Index g = 0; g < G; ++g) {
    const double w = std::sqrt(count(g, 0));
    b.segment(g * m, m) = w * stacked(Ch[static_cast<size_t>(g)], s);
    A.block(g * m, g, m, 1) = w * col_q;
    A.block(g * m, G, m, 1) = w * col_s;
    for (Index i = 0; i < ny; ++i)
      A.block(g * m, G + 1 + i, m, 1) = w * col_r[static_cast<size_t>(i)];
  }
  // Columns scaled to unit norm: the rank test and the solver see comparable columns.
  Vector c(p);
  for (Index k = 0; k < p; ++k) c(k) = A.col(k).norm();
  if ((c.array() <= 0).any()) {
    est.message = "an unknown has no effect on the innovations' autocovariances";
    return est;
  }
  const Matrix As = A * c.cwiseInverse().asDiagonal();
  Eigen::JacobiSVD<Matrix> svd(As);
  const Vector sv = svd.singularValues();
  est.condition = sv(0) / sv(p - 1);
  est.identifiable = sv(p - 1) > 1e-8 * sv(0);
  if (!est.identifiable) {
    est.message = "the structure (q, q_s and one variance per sensor) is not identifiable from " +
                  std::to_string(L) + " lags: the regressor's condition number is " +
                  std::to_string(est.condition);
    return est;
  }
  const NnlsResult sol = nonnegative_least_squares(As, b);
  const Vector theta = sol.x.cwiseQuotient(c);
  est.relative_residual = sol.residual / b.norm();
  const double dof = static_cast<double>(std::max<Index>(1, b.size() - p));
  const Matrix cov = (sol.residual * sol.residual / dof) * (As.transpose() * As).inverse();
  est.group_q = theta.head(G) * d.tuning.q;
  for (Index g = 0; g < G; ++g)
    est.group_q_resolved.push_back(theta(g) > 2.0 * std::sqrt(std::max(0.0, cov(g, g))) / c(g));
  est.q_scale = theta(0);
  est.q_scale_std_error = std::sqrt(std::max(0.0, cov(0, 0))) / c(0);
  est.q_resolved = est.group_q_resolved[0];
  est.q = est.q_scale * d.tuning.q;
  est.Q = est.q_scale * design_q(d);
  est.q_s = theta(G);
  est.sensor_variance = theta.tail(ny);
  est.sigma_m = est.sensor_variance.cwiseSqrt();
  est.R = Matrix(est.sensor_variance.asDiagonal()) * d.ts;
  return est;
}

ObserverTuning als_tuning(const ObserverDesign& d, const AlsEstimate& est) {
  POISE_THROW_UNLESS(est.identifiable && est.sensor_variance.size() == d.ny(),
                     "als_tuning: needs an identifiable ALS estimate of this observer's noise");
  ObserverTuning t = d.tuning;
  // A variance held at zero by the constraint would make R singular: it is raised to 1e-4 of
  // the largest (the sensor is then trusted most, as the estimate says).
  const double floor = 1e-4 * est.sensor_variance.maxCoeff();
  POISE_THROW_UNLESS(floor > 0, "als_tuning: every sensor variance was estimated as 0");
  t.R = Matrix(est.sensor_variance.cwiseMax(floor).asDiagonal()) * d.ts;
  // The actuator noise keeps the rigid-body modes reachable (observer.h): an estimate below
  // 1e-4 of the design's is raised to that.
  t.q_s = std::max(est.q_s, 1e-4 * d.tuning.q_s);
  if (est.q_resolved) {
    t.Q = est.Q;
    t.q = est.q;
  }
  return t;
}

WhitenessTest whiteness_test(const std::vector<Matrix>& innovations, const AlsOptions& o) {
  o.validate();
  const Index ny = common_width(innovations, "whiteness_test");
  const Index h = o.whiteness_lags;
  WhitenessTest w;
  w.lags = h;
  Index shortest = 0;
  for (size_t i = 0; i < innovations.size(); ++i) {
    const Index N = innovations[i].rows();
    POISE_THROW_UNLESS(N > h + 1, "whiteness_test: record " + std::to_string(i + 1) + " has " +
                                      std::to_string(N) +
                                      " samples, needs more than h + 1 = " + std::to_string(h + 1));
    const Matrix e = centred(innovations[i]);
    const double Nd = static_cast<double>(N);
    const Matrix C0 = lagged_product(e, 0) / Nd;
    Eigen::LDLT<Matrix> ldlt(C0);
    POISE_THROW_UNLESS(
        ldlt.info() == Eigen::Success && ldlt.isPositive() && (ldlt.vectorD().array() > 0).all(),
        "whiteness_test: the innovations of record " + std::to_string(i + 1) +
            " have a singular covariance (a constant or repeated channel)");
    for (Index k = 1; k <= h; ++k) {
      const Matrix Ck = lagged_product(e, k) / Nd;
      const Matrix X = ldlt.solve(Ck);              // C₀⁻¹ C_k
      const Matrix Y = ldlt.solve(Ck.transpose());  // C₀⁻¹ C_kᵀ
      w.statistic += Nd * Nd * (Y * X).trace() / (Nd - static_cast<double>(k));
      for (Index a = 0; a < ny; ++a)
        w.max_autocorrelation = std::max(w.max_autocorrelation, std::abs(Ck(a, a) / C0(a, a)));
    }
    w.dof += ny * ny * h;
    w.samples += N;
    shortest = shortest == 0 ? N : std::min(shortest, N);
  }
  const boost::math::chi_squared dist(static_cast<double>(w.dof));
  w.p = boost::math::cdf(boost::math::complement(dist, std::max(0.0, w.statistic)));
  w.white = w.p >= 1.0 - o.level;
  w.band = 1.96 / std::sqrt(static_cast<double>(shortest));
  return w;
}

Matrix observer_error_covariance(const ObserverDesign& d, const Matrix& Qd, const Matrix& Rd) {
  require_discrete(d, "observer_error_covariance");
  const Index n = d.num_states(), ny = d.ny();
  require_shape("observer_error_covariance: Qd", Qd, n, n);
  require_shape("observer_error_covariance: Rd", Rd, ny, ny);
  const Matrix IMC = Matrix::Identity(n, n) - d.M * d.plant.Cy;
  const Matrix P = prediction_covariance(d, d.Ad * IMC, Qd, Rd);
  Matrix Pp = IMC * P * IMC.transpose() + d.M * Rd * d.M.transpose();
  return 0.5 * (Pp + Pp.transpose());
}

Vector predicted_error_std(const ObserverDesign& d, const AlsEstimate& est) {
  POISE_THROW_UNLESS(est.identifiable && est.sensor_variance.size() == d.ny(),
                     "predicted_error_std: needs an identifiable ALS estimate of this "
                     "observer's noise");
  const Matrix Qd = van_loan(d, est.Q, est.q_s);
  const Matrix Pp = observer_error_covariance(d, Qd, Matrix(est.sensor_variance.asDiagonal()));
  return (d.plant.Cz * Pp * d.plant.Cz.transpose()).diagonal().cwiseMax(0.0).cwiseSqrt();
}

}  // namespace poise
