// ALS and the whiteness test on records drawn from the model itself (known Qd and Rd), and the
// NNLS solver they use.
#include "poise/observer/als.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "poise/core/error.h"
#include "poise/linalg/nnls.h"
#include "test_plant.h"

namespace poise {
namespace {

// A square root of a positive semidefinite matrix (its eigen decomposition).
Matrix psd_root(const Matrix& S) {
  Eigen::SelfAdjointEigenSolver<Matrix> es(0.5 * (S + S.transpose()));
  return es.eigenvectors() * es.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal();
}

// N samples of the augmented model of @p truth driven by white process noise of covariance Qd
// (random walk q, actuator noise q_s), a white multisine-like input u and white sensor noise
// with σ per sensor: the u and y of a record.
struct Drawn {
  Matrix u, y, z;
};
Drawn draw(const ObserverDesign& truth, const Matrix& Qd, const Vector& sigma, Index N,
           unsigned seed) {
  std::mt19937_64 gen(seed);
  std::normal_distribution<double> nd;
  const Index n = truth.num_states(), nu = truth.nu(), ny = truth.ny();
  const Matrix W = psd_root(Qd);
  Drawn r{Matrix(N, nu), Matrix(N, ny), Matrix(N, truth.nz())};
  Vector x = Vector::Zero(n), w(n), uprev = Vector::Zero(nu);
  for (Index k = 0; k < N; ++k) {
    Vector v(ny);
    for (Index i = 0; i < ny; ++i) v(i) = sigma(i) * nd(gen);
    r.y.row(k) = (truth.plant.Cy * x + truth.plant.Dyu * uprev + v).transpose();
    r.z.row(k) = (truth.plant.Cz * x + truth.plant.Dzu * uprev).transpose();
    for (Index i = 0; i < nu; ++i)
      r.u(k, i) = 0.05 * std::sin(2 * M_PI * (7.0 + 13 * i) * k * 1e-4);
    for (Index i = 0; i < n; ++i) w(i) = nd(gen);
    x = truth.Ad * x + truth.Bud * r.u.row(k).transpose() + W * w;
    uprev = r.u.row(k).transpose();
  }
  return r;
}

ObserverDesign design_at(double q, double r) {
  ObserverTuning t;
  t.q = q;
  t.r = r;
  return observer(test_plant(), DisturbanceModel::integrator(1), t, 1e-4);
}

TEST(Nnls, MatchesTheUnconstrainedSolutionInsideAndHoldsTheBound) {
  Matrix A(4, 2);
  A << 1, 0, 0, 1, 1, 1, 2, -1;
  const Vector x_in = (Vector(2) << 0.5, 2.0).finished();
  const NnlsResult in = nonnegative_least_squares(A, A * x_in);
  EXPECT_NEAR(in.x(0), 0.5, 1e-12);
  EXPECT_NEAR(in.x(1), 2.0, 1e-12);
  // b = A·(−1, 1): the minimizer over x ≥ 0 has x₀ = 0, x₁ the 1-D least squares.
  const Vector b = A * (Vector(2) << -1.0, 1.0).finished();
  const NnlsResult out = nonnegative_least_squares(A, b);
  EXPECT_EQ(out.x(0), 0.0);
  EXPECT_EQ(out.passive(0), 0);
  EXPECT_NEAR(out.x(1), A.col(1).dot(b) / A.col(1).squaredNorm(), 1e-12);
  EXPECT_THROW(nonnegative_least_squares(A, Vector::Zero(3)), InvalidArgument);
}

// Records of the model with a random walk of q = 4 N²/s and sensor noise 2 and 1 nm; the
// observer designed with q = 1 and r for 0.3 nm. ALS recovers both, and the redesign's
// predicted error of ẑ matches the error of ẑ on a simulated record.
TEST(Als, RecoversTheRandomWalkAndTheSensorNoise) {
  const double q_true = 4.0, ts = 1e-4;
  const Vector sigma = (Vector(2) << 2e-9, 1e-9).finished();
  const ObserverDesign wrong = design_at(1.0, 0.09e-18 * ts);
  ObserverTuning t_true = wrong.tuning;
  t_true.q = q_true;
  const Matrix Qd = discrete_process_noise(wrong, t_true);
  std::vector<Matrix> e;
  for (unsigned s = 0; s < 3; ++s) {
    const Drawn r = draw(wrong, Qd, sigma, 40000, 11 + s);
    e.push_back(observer_innovations(wrong, r.u, r.y).bottomRows(39000));
  }
  const AlsEstimate est = estimate_noise_als(wrong, e);
  ASSERT_TRUE(est.identifiable) << est.message;
  EXPECT_TRUE(est.q_resolved) << est.q_scale << " ± " << est.q_scale_std_error;
  EXPECT_GT(est.q, q_true / 2);
  EXPECT_LT(est.q, q_true * 2);
  for (Index i = 0; i < 2; ++i) EXPECT_NEAR(est.sigma_m(i), sigma(i), 0.1 * sigma(i)) << i;
  // The designed observer's innovations are not white: its q and R are wrong.
  const WhitenessTest before = whiteness_test(e);
  // The redesign's are.
  const ObserverDesign redesigned =
      observer(test_plant(), DisturbanceModel::integrator(1), als_tuning(wrong, est), ts);
  std::vector<Matrix> e2;
  double sum_sq = 0;
  Index count = 0;
  for (unsigned s = 0; s < 3; ++s) {
    const Drawn r = draw(wrong, Qd, sigma, 40000, 11 + s);
    e2.push_back(observer_innovations(redesigned, r.u, r.y).bottomRows(39000));
    ObserverRuntime rt(redesigned);
    const Matrix out = rt.run(r.u, r.y);
    const Vector ez = (r.z.col(0) - out.col(0)).tail(39000);
    sum_sq += (ez.array() - ez.mean()).square().sum();
    count += ez.size();
  }
  // The calibrated error bar: the redesign's predicted std of e_ẑ under the estimated noise
  // against the measured one.
  const double predicted = predicted_error_std(redesigned, est)(0);
  const double measured = std::sqrt(sum_sq / static_cast<double>(count));
  EXPECT_NEAR(predicted, measured, 0.1 * measured);
  const WhitenessTest after = whiteness_test(e2);
  std::printf(
      "ALS: q %.3g ± %.3g (true %.3g), σ %.3g %.3g nm, cond %.3g, rel.res %.3g; p before %.3g "
      "after %.3g; std e_z %.3g predicted %.3g nm\n",
      est.q, est.q_scale_std_error, q_true, est.sigma_m(0) * 1e9, est.sigma_m(1) * 1e9,
      est.condition, est.relative_residual, before.p, after.p, measured * 1e9, predicted * 1e9);
  EXPECT_TRUE(after.white) << "p = " << after.p;
  EXPECT_LT(before.p, after.p);
}

TEST(Als, RefusesBadInput) {
  const ObserverDesign d = design_at(1.0, 1e-22);
  EXPECT_THROW(estimate_noise_als(d, {}), InvalidArgument);
  EXPECT_THROW(estimate_noise_als(d, {Matrix::Zero(1000, 3)}), InvalidArgument);
  EXPECT_THROW(estimate_noise_als(d, {Matrix::Random(60, 2)}), InvalidArgument);  // < 2L
  EXPECT_THROW(estimate_noise_als(d, {Matrix::Zero(1000, 2)}), InvalidArgument);  // constant
  AlsOptions bad;
  bad.lags = 1;
  EXPECT_THROW(estimate_noise_als(d, {Matrix::Random(1000, 2)}, bad), InvalidArgument);
  EXPECT_THROW(whiteness_test({Matrix::Random(10, 2)}), InvalidArgument);
  EXPECT_THROW(observer_innovations(d, Matrix::Zero(10, 2), Matrix::Zero(9, 2)), InvalidArgument);
}

}  // namespace
}  // namespace poise
