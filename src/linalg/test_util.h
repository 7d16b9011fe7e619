// Shared helpers of the linalg unit tests: random problems with fixed seeds and residuals
// computed independently of the solver.
#pragma once

#include <gtest/gtest.h>

#include <optional>
#include <random>

#include "poise/core/types.h"

namespace poise::test {

inline Matrix randn(Index rows, Index cols, std::mt19937& gen) {
  std::normal_distribution<double> nd;
  Matrix M(rows, cols);
  for (Index j = 0; j < cols; ++j)
    for (Index i = 0; i < rows; ++i) M(i, j) = nd(gen);
  return M;
}

/// Random symmetric positive definite k×k matrix with condition about @p cond.
inline Matrix random_spd(Index k, std::mt19937& gen, double cond = 10.0) {
  const Eigen::HouseholderQR<Matrix> qr(randn(k, k, gen));
  const Matrix U = qr.householderQ();
  Vector d(k);
  for (Index i = 0; i < k; ++i)
    d(i) = k == 1 ? 1.0 : std::pow(cond, -static_cast<double>(i) / static_cast<double>(k - 1));
  return U * d.asDiagonal() * U.transpose();
}

/// Independent CARE residual ‖Res‖_F / (‖Q‖ + 2‖AᵀXE‖ + ‖FᵀR⁻¹F‖), F = BᵀXE + Sᵀ.
inline double care_residual(const Matrix& A, const Matrix& B, const Matrix& Q, const Matrix& R,
                            const Matrix& X, const std::optional<Matrix>& E = std::nullopt,
                            const std::optional<Matrix>& S = std::nullopt) {
  const Matrix XE = E ? Matrix(X * *E) : X;
  Matrix F = B.transpose() * XE;
  if (S) F += S->transpose();
  const Matrix G = F.transpose() * R.ldlt().solve(F);
  const Matrix AtXE = A.transpose() * XE;
  const Matrix res = AtXE + AtXE.transpose() - G + Q;
  return res.norm() / (Q.norm() + 2 * AtXE.norm() + G.norm());
}

/// Independent DARE residual ‖Res‖_F / (‖Q‖ + ‖AᵀXA‖ + ‖EᵀXE‖ + ‖Fᵀ(R+BᵀXB)⁻¹F‖).
inline double dare_residual(const Matrix& A, const Matrix& B, const Matrix& Q, const Matrix& R,
                            const Matrix& X, const std::optional<Matrix>& E = std::nullopt,
                            const std::optional<Matrix>& S = std::nullopt) {
  Matrix F = B.transpose() * X * A;
  if (S) F += S->transpose();
  const Matrix W = R + B.transpose() * X * B;
  const Matrix G = F.transpose() * W.fullPivLu().solve(F);
  const Matrix AtXA = A.transpose() * X * A;
  const Matrix EtXE = E ? Matrix(E->transpose() * X * *E) : X;
  const Matrix res = AtXA - EtXE - G + Q;
  return res.norm() / (Q.norm() + AtXA.norm() + EtXE.norm() + G.norm());
}

inline double max_real(const CVector& v) {
  double r = -std::numeric_limits<double>::infinity();
  for (Index i = 0; i < v.size(); ++i) r = std::max(r, v(i).real());
  return r;
}
inline double max_abs(const CVector& v) {
  double r = 0.0;
  for (Index i = 0; i < v.size(); ++i) r = std::max(r, std::abs(v(i)));
  return r;
}

/// Eigenvalues of M (Eigen, independent of the solver's LAPACK path).
inline CVector eig(const Matrix& M) { return Eigen::EigenSolver<Matrix>(M, false).eigenvalues(); }

/// Relative forward error ‖X − Xref‖_F / ‖Xref‖_F.
inline double forward_error(const Matrix& X, const Matrix& Xref) {
  return (X - Xref).norm() / Xref.norm();
}

}  // namespace poise::test
