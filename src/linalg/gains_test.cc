// lqr / dlqr / lqe / dlqe: the defining equations checked independently of the solver,
// Kalman gain = LQR gain of the dual, current-estimator vs predictor gain.
#include "poise/linalg/gains.h"

#include <gtest/gtest.h>

#include <random>

#include "test_util.h"

namespace poise {
namespace {

using test::randn;
using test::random_spd;

TEST(Lqr, GainIsRInverseBTransposeX) {
  std::mt19937 gen(1);
  const Index n = 6, m = 2;
  const Matrix A = randn(n, n, gen), B = randn(n, m, gen);
  const Matrix Q = random_spd(n, gen), R = random_spd(m, gen);
  const GainResult g = lqr(A, B, Q, R);
  EXPECT_LT(test::care_residual(A, B, Q, R, g.X), 1e-13);
  EXPECT_LT((g.K - R.llt().solve(B.transpose() * g.X)).norm(), 1e-12 * g.K.norm());
  EXPECT_LT(test::max_real(test::eig(A - B * g.K)), 0.0);
  EXPECT_EQ(g.poles.size(), n);
  // Cross term N: K = R⁻¹(BᵀX + Nᵀ).
  const Matrix N = 0.2 * randn(n, m, gen);
  const GainResult gn = lqr(A, B, Q + N * R.llt().solve(N.transpose()), R, N);
  EXPECT_LT((gn.K - R.llt().solve(B.transpose() * gn.X + N.transpose())).norm(),
            1e-12 * gn.K.norm());
  EXPECT_LT(test::max_real(test::eig(A - B * gn.K)), 0.0);
}

TEST(Dlqr, GainAndClosedLoop) {
  std::mt19937 gen(2);
  const Index n = 5, m = 2;
  Matrix A = randn(n, n, gen);
  A *= 1.2 / test::max_abs(test::eig(A));
  const Matrix B = randn(n, m, gen);
  const Matrix Q = random_spd(n, gen), R = random_spd(m, gen);
  const GainResult g = dlqr(A, B, Q, R);
  EXPECT_LT(test::dare_residual(A, B, Q, R, g.X), 1e-13);
  const Matrix W = R + B.transpose() * g.X * B;
  EXPECT_LT((g.K - W.llt().solve(B.transpose() * g.X * A)).norm(), 1e-12 * g.K.norm());
  EXPECT_LT(test::max_abs(test::eig(A - B * g.K)), 1.0);
}

TEST(Lqe, KalmanGainIsLqrGainOfTheDual) {
  std::mt19937 gen(3);
  const Index n = 6, p = 2, g = 3;
  const Matrix A = randn(n, n, gen), G = randn(n, g, gen), C = randn(p, n, gen);
  const Matrix QN = random_spd(g, gen), RN = random_spd(p, gen);
  const GainResult e = lqe(A, G, C, QN, RN);
  const GainResult d = lqr(A.transpose(), C.transpose(), G * QN * G.transpose(), RN);
  EXPECT_LT((e.K - d.K.transpose()).norm(), 1e-13 * e.K.norm());
  EXPECT_LT(test::forward_error(e.X, d.X), 1e-13);
  // Independently: filter Riccati equation A P + P Aᵀ − P Cᵀ RN⁻¹ C P + G QN Gᵀ = 0, L = P Cᵀ RN⁻¹.
  const Matrix& P = e.X;
  const Matrix PCt = P * C.transpose();
  const Matrix res =
      A * P + P * A.transpose() - PCt * RN.llt().solve(PCt.transpose()) + G * QN * G.transpose();
  EXPECT_LT(res.norm() / (2 * (A * P).norm() + (G * QN * G.transpose()).norm()), 1e-13);
  EXPECT_LT((e.K - RN.llt().solve(C * P).transpose()).norm(), 1e-12 * e.K.norm());
  EXPECT_LT(test::max_real(test::eig(A - e.K * C)), 0.0);
  // Correlated noise: L = (P Cᵀ + G NN) RN⁻¹.
  const Matrix NN = 0.1 * randn(g, p, gen);
  const GainResult c = lqe(A, G, C, QN, RN, NN);
  EXPECT_LT((c.K - RN.llt().solve(C * c.X + NN.transpose() * G.transpose()).transpose()).norm(),
            1e-12 * c.K.norm());
  EXPECT_LT(test::max_real(test::eig(A - c.K * C)), 0.0);
}

TEST(Dlqe, CurrentEstimatorAndPredictorGains) {
  std::mt19937 gen(4);
  const Index n = 6, p = 2, g = 2;
  Matrix A = randn(n, n, gen);
  A *= 1.1 / test::max_abs(test::eig(A));
  const Matrix G = randn(n, g, gen), C = randn(p, n, gen);
  const Matrix QN = random_spd(g, gen), RN = random_spd(p, gen);
  const DiscreteKalmanResult k = dlqe(A, G, C, QN, RN);
  const Matrix W = G * QN * G.transpose();
  const Matrix Sigma = C * k.P * C.transpose() + RN;
  // M = P Cᵀ Σ⁻¹, L = A M, Z = (I − MC) P, and the time update P = A Z Aᵀ + G QN Gᵀ.
  EXPECT_LT((k.M - k.P * C.transpose() * Sigma.inverse()).norm(), 1e-12 * k.M.norm());
  EXPECT_LT((k.L - A * k.M).norm(), 1e-12 * k.L.norm());
  EXPECT_LT((k.Z - (k.P - k.M * C * k.P)).norm(), 1e-12 * k.Z.norm());
  EXPECT_LT((k.P - (A * k.Z * A.transpose() + W)).norm(), 1e-12 * k.P.norm());
  EXPECT_LT(test::max_abs(test::eig(A - k.L * C)), 1.0);
  EXPECT_LT(test::max_abs(k.poles), 1.0);
  // Z ≤ P: the measurement only reduces the covariance.
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Matrix>(k.P - k.Z).eigenvalues().minCoeff(),
            -1e-12 * k.P.norm());
  // Dual of dlqr.
  const GainResult d = dlqr(A.transpose(), C.transpose(), W, RN);
  EXPECT_LT((k.L - d.K.transpose()).norm(), 1e-13 * k.L.norm());
  // Correlated noise: L = (A P Cᵀ + G NN) Σ⁻¹, no longer A M.
  const Matrix NN = 0.1 * randn(g, p, gen);
  const DiscreteKalmanResult c = dlqe(A, G, C, QN, RN, NN);
  const Matrix Sc = C * c.P * C.transpose() + RN;
  EXPECT_LT((c.L - (A * c.P * C.transpose() + G * NN) * Sc.inverse()).norm(), 1e-12 * c.L.norm());
  EXPECT_LT(test::max_abs(test::eig(A - c.L * C)), 1.0);
}

TEST(Gains, BadInputAndFailures) {
  const Matrix I2 = Matrix::Identity(2, 2);
  try {
    lqe(I2, Matrix::Ones(2, 1), Matrix::Ones(1, 2), I2, Matrix::Identity(1, 1));
    ADD_FAILURE();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("QN: expected 1×1 symmetric, got 2×2"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(
      dlqe(I2, Matrix::Ones(3, 1), Matrix::Ones(1, 2), Matrix::Ones(1, 1), Matrix::Ones(1, 1)),
      InvalidArgument);
  // Unreachable unstable mode: lqr throws a ComputationError.
  Matrix A(2, 2), B(2, 1);
  A << 1, 0, 0, -1;
  B << 0, 1;
  EXPECT_THROW(lqr(A, B, I2, Matrix::Identity(1, 1)), ComputationError);
}

}  // namespace
}  // namespace poise
