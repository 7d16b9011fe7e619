// The Gauss–Jordan inversion of the sign iteration against the reference, Eigen's LU-based
// inverse: same inverse to rounding (relative to the condition number), log |det|, row
// interchanges, singular input refused.
#include "gauss_jordan.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "test_util.h"

namespace poise {
namespace {

using test::randn;

TEST(GaussJordan, MatchesLuInverseOnRandomMatrices) {
  detail::GaussJordanWorkspace ws;  // reused across sizes, as in the sign iteration
  for (const Index n : {Index(1), Index(2), Index(7), Index(40), Index(97)}) {
    std::mt19937 gen(31 + static_cast<unsigned>(n));
    const Matrix A = randn(n, n, gen);
    const Eigen::PartialPivLU<Matrix> lu(A);
    const Matrix reference = lu.inverse();
    Matrix M = A;
    double log_abs_det = 0.0;
    ASSERT_TRUE(detail::invert_gauss_jordan(M, ws, &log_abs_det)) << "n=" << n;
    const double cond = A.norm() * reference.norm();
    EXPECT_LT((M - reference).norm(), 10.0 * cond * 1e-16 * reference.norm()) << "n=" << n;
    EXPECT_LT((A * M - Matrix::Identity(n, n)).norm(), 10.0 * cond * 1e-16) << "n=" << n;
    double ref_log_det = 0.0;
    for (Index i = 0; i < n; ++i) ref_log_det += std::log(std::abs(lu.matrixLU()(i, i)));
    EXPECT_NEAR(log_abs_det, ref_log_det, 1e-12 * (1.0 + std::abs(ref_log_det))) << "n=" << n;
  }
}

// A zero leading entry needs a row interchange (a permutation matrix: the inverse is its
// transpose, exactly). Columns scaled by powers of two from 2⁻²⁰⁰ to 2²⁰⁶ leave the pivot
// choices and the rounding unchanged: the inverse is the unscaled one with its rows scaled back,
// and log |det| is exact to rounding although the running product of the pivots would
// underflow (it passes 2⁻¹⁵⁰⁰).
TEST(GaussJordan, PivotsAndExtremeDeterminants) {
  detail::GaussJordanWorkspace ws;
  Matrix P = Matrix::Zero(4, 4);
  P(0, 2) = P(1, 0) = P(2, 3) = P(3, 1) = 1.0;
  Matrix M = P;
  double log_abs_det = 1.0;
  ASSERT_TRUE(detail::invert_gauss_jordan(M, ws, &log_abs_det));
  EXPECT_EQ((M - P.transpose()).norm(), 0.0);
  EXPECT_EQ(log_abs_det, 0.0);

  const Index n = 30;
  std::mt19937 gen(5);
  const Matrix C = Matrix::Identity(n, n) + 0.1 * randn(n, n, gen);
  Vector d(n);
  double log_d = 0.0;
  for (Index i = 0; i < n; ++i) {
    d(i) = std::ldexp(1.0, static_cast<int>(-200 + 14 * i));
    log_d += std::log(d(i));
  }
  Matrix Ci = C;
  double log_det_c = 0.0;
  ASSERT_TRUE(detail::invert_gauss_jordan(Ci, ws, &log_det_c));
  M = C * d.asDiagonal();
  ASSERT_TRUE(detail::invert_gauss_jordan(M, ws, &log_abs_det));
  EXPECT_EQ((M - d.cwiseInverse().asDiagonal() * Ci).norm(), 0.0);
  EXPECT_NEAR(log_abs_det, log_d + log_det_c, 1e-12 * std::abs(log_d));
}

TEST(GaussJordan, SingularOrNonFiniteInputIsRefused) {
  detail::GaussJordanWorkspace ws;
  Matrix M{{1.0, 2.0}, {2.0, 4.0}};
  EXPECT_FALSE(detail::invert_gauss_jordan(M, ws));
  Matrix Z = Matrix::Zero(3, 3);
  EXPECT_FALSE(detail::invert_gauss_jordan(Z, ws));
  Matrix N = Matrix::Identity(3, 3);
  N(1, 2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(detail::invert_gauss_jordan(N, ws));
  Matrix R(2, 3);
  R.setOnes();
  EXPECT_FALSE(detail::invert_gauss_jordan(R, ws));
}

}  // namespace
}  // namespace poise
