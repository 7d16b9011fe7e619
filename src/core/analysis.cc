#include "poise/core/analysis.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "poise/core/error.h"

namespace poise {

CVector poles(const StateSpace& sys) {
  if (sys.num_states() == 0) return CVector(0);
  Eigen::EigenSolver<Matrix> es(sys.A(), /*computeEigenvectors=*/false);
  if (es.info() != Eigen::Success) throw ComputationError("poles: eigenvalue iteration failed");
  return es.eigenvalues();
}

bool is_stable(const StateSpace& sys, double tol) {
  const CVector p = poles(sys);
  for (Index i = 0; i < p.size(); ++i) {
    if (sys.is_discrete() ? std::abs(p(i)) >= 1.0 - tol : p(i).real() >= -tol) return false;
  }
  return true;
}

namespace {

// Eigenvalues λ of A at which σ_min([A − λI, B]) ≤ tol·‖[A B]‖₂ (PBH rank test).
CVector pbh_deficient(const Matrix& A, const Matrix& B, double tol) {
  const Index n = require_square("A", A);
  require_shape("B", B, n, -1);
  if (n == 0) return CVector(0);
  Matrix AB(n, n + B.cols());
  AB << A, B;
  const double scale = std::max(AB.norm(), 1e-300);
  Eigen::EigenSolver<Matrix> es(A, false);
  const CVector lambda = es.eigenvalues();
  std::vector<Complex> bad;
  CMatrix M(n, n + B.cols());
  for (Index i = 0; i < n; ++i) {
    M.leftCols(n) = A.cast<Complex>();
    M.leftCols(n).diagonal().array() -= lambda(i);
    M.rightCols(B.cols()) = B.cast<Complex>();
    Eigen::JacobiSVD<CMatrix> svd(M);
    const double smin = svd.singularValues()(n - 1);
    if (smin <= tol * scale) bad.push_back(lambda(i));
  }
  CVector out(static_cast<Index>(bad.size()));
  for (size_t i = 0; i < bad.size(); ++i) out(static_cast<Index>(i)) = bad[i];
  return out;
}

bool all_stable(const CVector& l, bool discrete) {
  for (Index i = 0; i < l.size(); ++i)
    if (discrete ? std::abs(l(i)) >= 1.0 : l(i).real() >= 0.0) return false;
  return true;
}

// Orthogonal controllability staircase: returns the number nc of controllable states and
// transforms (A, B, C) in place so that the first nc states are the controllable part and
// A(nc:, :nc) = 0, B(nc:, :) = 0.
Index controllability_staircase(Matrix& A, Matrix& B, Matrix& C, double tol) {
  const Index n = A.rows();
  const double scale = std::max({A.norm(), B.norm(), 1e-300});
  Index start = 0, prev = 0;
  bool first = true;
  while (start < n) {
    const Matrix block = first ? Matrix(B.bottomRows(n - start))
                               : Matrix(A.block(start, prev, n - start, start - prev));
    if (block.cols() == 0) break;
    Eigen::JacobiSVD<Matrix> svd(block, Eigen::ComputeFullU);
    const Vector& s = svd.singularValues();
    Index r = 0;
    while (r < s.size() && s(r) > tol * scale) ++r;
    if (r == 0) break;
    const Matrix U = svd.matrixU();
    A.bottomRows(n - start) = U.transpose() * A.bottomRows(n - start);
    A.rightCols(n - start) = A.rightCols(n - start) * U;
    B.bottomRows(n - start) = U.transpose() * B.bottomRows(n - start);
    C.rightCols(n - start) = C.rightCols(n - start) * U;
    prev = start;
    start += r;
    first = false;
  }
  return start;
}

}  // namespace

CVector uncontrollable_modes(const Matrix& A, const Matrix& B, double tol) {
  return pbh_deficient(A, B, tol);
}
CVector unobservable_modes(const Matrix& A, const Matrix& C, double tol) {
  require_shape("C", C, -1, A.cols());
  return pbh_deficient(A.transpose(), C.transpose(), tol);
}
bool is_controllable(const Matrix& A, const Matrix& B, double tol) {
  return uncontrollable_modes(A, B, tol).size() == 0;
}
bool is_observable(const Matrix& A, const Matrix& C, double tol) {
  return unobservable_modes(A, C, tol).size() == 0;
}
bool is_stabilizable(const Matrix& A, const Matrix& B, bool discrete, double tol) {
  return all_stable(uncontrollable_modes(A, B, tol), discrete);
}
bool is_detectable(const Matrix& A, const Matrix& C, bool discrete, double tol) {
  return all_stable(unobservable_modes(A, C, tol), discrete);
}

StateSpace minimal_realization(const StateSpace& sys, double tol) {
  Matrix A = sys.A(), B = sys.B(), C = sys.C();
  const Index nc = controllability_staircase(A, B, C, tol);
  Matrix Ac = A.topLeftCorner(nc, nc), Bc = B.topRows(nc), Cc = C.leftCols(nc);
  // Observability staircase on the dual of the controllable part.
  Matrix At = Ac.transpose(), Bt = Cc.transpose(), Ct = Bc.transpose();
  const Index no = controllability_staircase(At, Bt, Ct, tol);
  return StateSpace(At.topLeftCorner(no, no).transpose(), Ct.leftCols(no).transpose(),
                    Bt.topRows(no).transpose(), sys.D(), sys.ts(), sys.inputs(), sys.outputs());
}

StateSpace modal_form(const StateSpace& sys) {
  const Index n = sys.num_states();
  if (n == 0) return sys;
  Eigen::EigenSolver<Matrix> es(sys.A());
  if (es.info() != Eigen::Success)
    throw ComputationError("modal_form: eigenvalue iteration failed");
  const CVector lambda = es.eigenvalues();
  const CMatrix V = es.eigenvectors();
  std::vector<Index> order(static_cast<size_t>(n));
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](Index a, Index b) { return std::abs(lambda(a)) < std::abs(lambda(b)); });
  Matrix T(n, n);
  Index col = 0;
  std::vector<bool> used(static_cast<size_t>(n), false);
  const double imag_tol = 1e-12;
  for (Index idx : order) {
    if (used[static_cast<size_t>(idx)]) continue;
    const Complex l = lambda(idx);
    if (std::abs(l.imag()) <= imag_tol * std::max(1.0, std::abs(l))) {
      T.col(col++) = V.col(idx).real();
      used[static_cast<size_t>(idx)] = true;
      continue;
    }
    // Find the conjugate partner; use the eigenvector of the eigenvalue with Im > 0:
    // A [Re v, Im v] = [Re v, Im v] [[σ, ω], [−ω, σ]].
    Index partner = -1;
    for (Index j : order)
      if (j != idx && !used[static_cast<size_t>(j)] &&
          std::abs(lambda(j) - std::conj(l)) <= 1e-9 * std::max(1.0, std::abs(l))) {
        partner = j;
        break;
      }
    if (partner < 0) throw ComputationError("modal_form: unpaired complex eigenvalue");
    const Index pos = l.imag() > 0 ? idx : partner;
    T.col(col++) = V.col(pos).real();
    T.col(col++) = V.col(pos).imag();
    used[static_cast<size_t>(idx)] = used[static_cast<size_t>(partner)] = true;
  }
  Eigen::JacobiSVD<Matrix> svd(T);
  const Vector& s = svd.singularValues();
  if (s(n - 1) <= 1e-12 * s(0))
    throw ComputationError("modal_form: A is not diagonalizable to working precision");
  StateSpace m = sys.transformed(T);
  // Clean the round-off outside the block-diagonal structure.
  Matrix A = m.A();
  for (Index j = 0; j < n; ++j)
    for (Index i = 0; i < n; ++i) {
      const bool in_block =
          (i == j) || (i + 1 == j && A(i, j) != 0.0 && std::abs(A(i, j)) > 1e-12 * A.norm()) ||
          (i == j + 1 && std::abs(A(i, j)) > 1e-12 * A.norm());
      if (!in_block) A(i, j) = 0.0;
    }
  return StateSpace(A, m.B(), m.C(), m.D(), m.ts(), m.inputs(), m.outputs());
}

}  // namespace poise
