// Lyapunov, Stein and Sylvester equations by the Bartels–Stewart method.
//
// [1] R. H. Bartels, G. W. Stewart, "Solution of the matrix equation AX + XB = C",
//     Comm. ACM 15(9), 820–826, 1972. doi:10.1145/361573.361582
// [2] A. Y. Barraud, "A numerical algorithm to solve AᵀXA − X = Q", IEEE Trans. Autom. Control
//     22(5), 883–885, 1977. doi:10.1109/TAC.1977.1101604
//
// Each equation is reduced with the real Schur forms (LAPACK dgees) to a quasi-triangular one.
// The continuous and Sylvester cases are then LAPACK dtrsyl; the discrete (Stein) case has no
// LAPACK routine and is solved here by block back-substitution over the 1×1/2×2 diagonal blocks
// of the Schur form, O(n³).
#include "poise/linalg/lyapunov.h"

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "lapack.h"
#include "poise/core/error.h"

namespace poise {

namespace {

void schur_or_throw(const char* what, const Matrix& A, Matrix& T, Matrix& U) {
  const int info = detail::real_schur(A, T, U);
  if (info != 0) {
    throw ComputationError(std::string(what) +
                           ": real Schur form failed (dgees info = " + std::to_string(info) + ")");
  }
}

// Block starts of a quasi-triangular T (2×2 blocks where the subdiagonal is nonzero).
std::vector<Index> block_starts(const Matrix& T) {
  std::vector<Index> starts;
  const Index n = T.rows();
  for (Index i = 0; i < n;) {
    starts.push_back(i);
    i += (i + 1 < n && T(i + 1, i) != 0.0) ? 2 : 1;
  }
  starts.push_back(n);
  return starts;
}

// Solves T Y Tᵀ − Y = F for Y, T quasi-upper-triangular (Schur form); see [2].
// Column blocks J from the last: T Y_J T_JJᵀ − Y_J = F_J − T Σ_{K>J} Y_K T_JKᵀ; within a column
// block, row blocks I from the last: T_II Y_IJ M − Y_IJ = rhs_I − Σ_{L>I} T_IL (Y_LJ M), with
// M = T_JJᵀ, a (pq)×(pq) system (Mᵀ ⊗ T_II − I) vec Y_IJ = vec rhs.
Matrix stein_quasi_triangular(const Matrix& T, const Matrix& F) {
  const Index n = T.rows();
  const std::vector<Index> st = block_starts(T);
  const Index nb = static_cast<Index>(st.size()) - 1;
  Matrix Y = Matrix::Zero(n, n);
  for (Index bj = nb - 1; bj >= 0; --bj) {
    const Index j0 = st[bj], q = st[bj + 1] - st[bj];
    const Index tail = n - (j0 + q);
    Matrix rhs = F.middleCols(j0, q);
    if (tail > 0) {
      const Matrix G =
          Y.rightCols(tail) * T.block(j0, j0 + q, q, tail).transpose();  // Σ_{K>J} Y_K T_JKᵀ
      rhs.noalias() -= T * G;
    }
    const Matrix M = T.block(j0, j0, q, q).transpose();
    Matrix WM = Matrix::Zero(n, q);  // rows of Y_J M found so far
    for (Index bi = nb - 1; bi >= 0; --bi) {
      const Index i0 = st[bi], p = st[bi + 1] - st[bi];
      const Index below = n - (i0 + p);
      Matrix r = rhs.middleRows(i0, p);
      if (below > 0) r.noalias() -= T.block(i0, i0 + p, p, below) * WM.bottomRows(below);
      const Matrix Tii = T.block(i0, i0, p, p);
      // (Mᵀ ⊗ T_II − I) vec(Y_IJ) = vec(r)
      Matrix K(p * q, p * q);
      for (Index a = 0; a < q; ++a)
        for (Index b = 0; b < q; ++b) K.block(a * p, b * p, p, p) = M(b, a) * Tii;
      K -= Matrix::Identity(p * q, p * q);
      const Eigen::FullPivLU<Matrix> lu(K);
      const double piv = lu.matrixLU().diagonal().cwiseAbs().minCoeff();
      // Singular to rounding relative to the block system itself: the size of T's off-diagonal
      // part (large when the states are scaled unevenly) does not enter the products λi·λj.
      const double small = std::numeric_limits<double>::epsilon() *
                           std::max(1.0, K.cwiseAbs().maxCoeff()) * static_cast<double>(p * q);
      if (!(piv > small)) {
        throw ComputationError(
            "solve_discrete_lyapunov: A has eigenvalues λi, λj with λi·λj ≈ 1 (no unique "
            "solution)");
      }
      const Vector y = lu.solve(Eigen::Map<const Vector>(r.data(), p * q));
      const Matrix Yij = Eigen::Map<const Matrix>(y.data(), p, q);
      Y.block(i0, j0, p, q) = Yij;
      WM.middleRows(i0, p) = Yij * M;
    }
  }
  return Y;
}

}  // namespace

Matrix solve_sylvester(const Matrix& A, const Matrix& B, const Matrix& C) {
  const Index n = require_square("A", A);
  const Index m = require_square("B", B);
  require_shape("C", C, n, m);
  require_finite("A", A);
  require_finite("B", B);
  require_finite("C", C);
  if (n == 0 || m == 0) return Matrix::Zero(n, m);
  Matrix TA, UA, TB, UB;
  schur_or_throw("solve_sylvester", A, TA, UA);
  schur_or_throw("solve_sylvester", B, TB, UB);
  Matrix F = UA.transpose() * C * UB;
  const int ni = static_cast<int>(n), mi = static_cast<int>(m), isgn = 1;
  int info = 0;
  double scale = 1.0;
  dtrsyl_("N", "N", &isgn, &ni, &mi, TA.data(), &ni, TB.data(), &mi, F.data(), &ni, &scale, &info,
          1, 1);
  if (info < 0) throw ComputationError("solve_sylvester: dtrsyl info " + std::to_string(info));
  if (info == 1) {
    throw ComputationError(
        "solve_sylvester: A and −B have common or very close eigenvalues (no unique solution)");
  }
  return UA * (F / scale) * UB.transpose();
}

Matrix solve_continuous_lyapunov(const Matrix& A, const Matrix& Q) {
  const Index n = require_square("A", A);
  require_shape("Q", Q, n, n);
  require_finite("A", A);
  require_finite("Q", Q);
  require_symmetric("Q", Q, 1e-10);
  if (n == 0) return Matrix::Zero(0, 0);
  Matrix T, U;
  schur_or_throw("solve_continuous_lyapunov", A, T, U);
  // T Y + Y Tᵀ = −Uᵀ Q U, X = U Y Uᵀ.
  Matrix F = -(U.transpose() * Q * U);
  const int ni = static_cast<int>(n), isgn = 1;
  int info = 0;
  double scale = 1.0;
  dtrsyl_("N", "T", &isgn, &ni, &ni, T.data(), &ni, T.data(), &ni, F.data(), &ni, &scale, &info, 1,
          1);
  if (info < 0) {
    throw ComputationError("solve_continuous_lyapunov: dtrsyl info " + std::to_string(info));
  }
  if (info == 1) {
    throw ComputationError(
        "solve_continuous_lyapunov: A and −A share (nearly) an eigenvalue (no unique "
        "solution)");
  }
  Matrix X = U * (F / scale) * U.transpose();
  return 0.5 * (X + X.transpose());
}

Matrix solve_discrete_lyapunov(const Matrix& A, const Matrix& Q) {
  const Index n = require_square("A", A);
  require_shape("Q", Q, n, n);
  require_finite("A", A);
  require_finite("Q", Q);
  require_symmetric("Q", Q, 1e-10);
  if (n == 0) return Matrix::Zero(0, 0);
  // Balanced first (LAPACK dgebal, scaling only): A = D Â D⁻¹ turns the equation into
  // Â Y Âᵀ − Y + D⁻¹ Q D⁻¹ = 0 with X = D Y D. A model whose states have very different units
  // (positions next to the integral of a force) has a Schur form with entries 10¹⁴ apart
  // otherwise, and rounding in the block solves.
  Matrix Ab = A;
  const int ni = static_cast<int>(n);
  int ilo = 0, ihi = 0, info = 0;
  Vector scale(n);
  dgebal_("S", &ni, Ab.data(), &ni, &ilo, &ihi, scale.data(), &info, 1);
  if (info != 0) scale.setOnes(), Ab = A;
  const Matrix Qb = scale.cwiseInverse().asDiagonal() * Q * scale.cwiseInverse().asDiagonal();
  Matrix T, U;
  schur_or_throw("solve_discrete_lyapunov", Ab, T, U);
  // T Y Tᵀ − Y = −Uᵀ Q U, X = U Y Uᵀ.
  const Matrix F = -(U.transpose() * Qb * U);
  const Matrix Y = stein_quasi_triangular(T, F);
  Matrix X = scale.asDiagonal() * (U * Y * U.transpose()) * scale.asDiagonal();
  return 0.5 * (X + X.transpose());
}

}  // namespace poise
