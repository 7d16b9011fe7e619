// Lyapunov, Stein and Sylvester solvers: residuals on random data (real Schur forms with 2×2
// blocks), agreement with the Kronecker-product solution, uniqueness failures, bad input.
#include "poise/linalg/lyapunov.h"

#include <gtest/gtest.h>

#include <random>

#include "poise/core/error.h"
#include "test_util.h"

namespace poise {
namespace {

using test::randn;

// vec(A X + X B) = (I ⊗ A + Bᵀ ⊗ I) vec X.
Matrix kron(const Matrix& P, const Matrix& Q) {
  Matrix K(P.rows() * Q.rows(), P.cols() * Q.cols());
  for (Index i = 0; i < P.rows(); ++i)
    for (Index j = 0; j < P.cols(); ++j)
      K.block(i * Q.rows(), j * Q.cols(), Q.rows(), Q.cols()) = P(i, j) * Q;
  return K;
}

Matrix unvec(const Vector& v, Index rows, Index cols) {
  return Eigen::Map<const Matrix>(v.data(), rows, cols);
}

TEST(Sylvester, ResidualAndKronecker) {
  for (unsigned seed = 1; seed <= 6; ++seed) {
    std::mt19937 gen(seed);
    const Index n = 2 + seed, m = 1 + 2 * seed % 5;
    const Matrix A = randn(n, n, gen), B = randn(m, m, gen) + 3.0 * Matrix::Identity(m, m);
    const Matrix C = randn(n, m, gen);
    const Matrix X = solve_sylvester(A, B, C);
    const Matrix res = A * X + X * B - C;
    EXPECT_LT(res.norm() / ((A.norm() + B.norm()) * X.norm() + C.norm()), 1e-14) << seed;
    const Matrix K = kron(Matrix::Identity(m, m), A) + kron(B.transpose(), Matrix::Identity(n, n));
    const Vector x = K.fullPivLu().solve(Eigen::Map<const Vector>(C.data(), n * m));
    EXPECT_LT(test::forward_error(X, unvec(x, n, m)), 1e-11) << seed;
  }
}

TEST(ContinuousLyapunov, ResidualAndKronecker) {
  for (Index n : {1, 2, 5, 17, 60}) {
    std::mt19937 gen(static_cast<unsigned>(n));
    Matrix A = randn(n, n, gen);
    A -= (test::max_real(test::eig(A)) + 0.5) * Matrix::Identity(n, n);  // stable, complex pairs
    const Matrix G = randn(n, n, gen);
    const Matrix Q = G * G.transpose();
    const Matrix X = solve_continuous_lyapunov(A, Q);
    const Matrix res = A * X + X * A.transpose() + Q;
    EXPECT_LT(res.norm() / (2 * A.norm() * X.norm() + Q.norm()), 1e-14) << n;
    EXPECT_EQ((X - X.transpose()).norm(), 0.0);
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Matrix>(X).eigenvalues().minCoeff(),
              0.0);  // A stable, Q > 0
    if (n <= 17) {
      const Matrix I = Matrix::Identity(n, n);
      const Matrix K = kron(I, A) + kron(A, I);
      const Vector x = K.fullPivLu().solve(-Eigen::Map<const Vector>(Q.data(), n * n));
      EXPECT_LT(test::forward_error(X, unvec(x, n, n)), 1e-11) << n;
    }
  }
}

TEST(DiscreteLyapunov, ResidualAndKronecker) {
  for (Index n : {1, 2, 3, 6, 17, 60}) {
    std::mt19937 gen(100 + static_cast<unsigned>(n));
    Matrix A = randn(n, n, gen);
    A *= 0.95 / test::max_abs(test::eig(A));
    const Matrix G = randn(n, n, gen);
    const Matrix Q = G * G.transpose();
    const Matrix X = solve_discrete_lyapunov(A, Q);
    const Matrix res = A * X * A.transpose() - X + Q;
    EXPECT_LT(res.norm() / (A.squaredNorm() * X.norm() + X.norm() + Q.norm()), 1e-14) << n;
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Matrix>(X).eigenvalues().minCoeff(), 0.0);
    if (n <= 17) {
      const Matrix I = Matrix::Identity(n, n);
      const Matrix K = kron(A, A) - kron(I, I);
      const Vector x = K.fullPivLu().solve(-Eigen::Map<const Vector>(Q.data(), n * n));
      EXPECT_LT(test::forward_error(X, unvec(x, n, n)), 1e-11) << n;
    }
  }
  // Unstable A is fine as long as λi·λj ≠ 1.
  std::mt19937 gen(7);
  Matrix A = randn(8, 8, gen);
  A *= 1.7 / test::max_abs(test::eig(A));
  const Matrix Q = Matrix::Identity(8, 8);
  const Matrix X = solve_discrete_lyapunov(A, Q);
  EXPECT_LT((A * X * A.transpose() - X + Q).norm() / (A.squaredNorm() * X.norm()), 1e-13);
}

TEST(Lyapunov, NoUniqueSolutionThrows) {
  Matrix A(2, 2);
  A << 1, 0, 0, -1;  // λ and −λ: A X + X Aᵀ singular
  EXPECT_THROW(solve_continuous_lyapunov(A, Matrix::Identity(2, 2)), ComputationError);
  Matrix D(2, 2);
  D << 2, 0, 0, 0.5;  // λ1 λ2 = 1
  EXPECT_THROW(solve_discrete_lyapunov(D, Matrix::Identity(2, 2)), ComputationError);
  EXPECT_THROW(solve_sylvester(A, A, Matrix::Identity(2, 2)), ComputationError);
}

TEST(Lyapunov, BadInput) {
  EXPECT_THROW(solve_continuous_lyapunov(Matrix::Ones(2, 3), Matrix::Identity(2, 2)),
               InvalidArgument);
  EXPECT_THROW(solve_continuous_lyapunov(Matrix::Identity(2, 2), Matrix::Identity(3, 3)),
               InvalidArgument);
  Matrix Qn = Matrix::Identity(2, 2);
  Qn(0, 1) = 1;
  EXPECT_THROW(solve_discrete_lyapunov(0.5 * Matrix::Identity(2, 2), Qn), InvalidArgument);
  Matrix An = Matrix::Identity(2, 2);
  An(0, 0) = std::nan("");
  EXPECT_THROW(solve_discrete_lyapunov(An, Matrix::Identity(2, 2)), InvalidArgument);
  EXPECT_THROW(solve_sylvester(Matrix::Identity(2, 2), Matrix::Identity(3, 3), Matrix::Ones(3, 2)),
               InvalidArgument);
}

}  // namespace
}  // namespace poise
