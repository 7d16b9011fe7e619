// Lawson–Hanson active-set NNLS (Solving Least Squares Problems, 1974, algorithm 23.10).
#include "poise/linalg/nnls.h"

#include <algorithm>
#include <limits>
#include <string>
#include <vector>

#include "poise/core/error.h"

namespace poise {
namespace {

// The least-squares solution on the passive columns, zero elsewhere.
Vector solve_on(const Matrix& A, const Vector& b, const Eigen::ArrayXi& passive) {
  const Index n = A.cols();
  std::vector<Index> cols;
  for (Index j = 0; j < n; ++j)
    if (passive(j)) cols.push_back(j);
  Vector x = Vector::Zero(n);
  if (cols.empty()) return x;
  Matrix Ap(A.rows(), static_cast<Index>(cols.size()));
  for (size_t k = 0; k < cols.size(); ++k) Ap.col(static_cast<Index>(k)) = A.col(cols[k]);
  const Vector xp = Ap.colPivHouseholderQr().solve(b);
  for (size_t k = 0; k < cols.size(); ++k) x(cols[k]) = xp(static_cast<Index>(k));
  return x;
}

}  // namespace

NnlsResult nonnegative_least_squares(const Matrix& A, const Vector& b) {
  POISE_THROW_UNLESS(A.rows() == b.size(), "nonnegative_least_squares: A has " +
                                               std::to_string(A.rows()) + " rows, b " +
                                               std::to_string(b.size()) + " entries");
  POISE_THROW_UNLESS(A.allFinite() && b.allFinite(),
                     "nonnegative_least_squares: A and b must be finite");
  const Index n = A.cols();
  NnlsResult res;
  res.x = Vector::Zero(n);
  res.passive = Eigen::ArrayXi::Zero(n);
  const double tol =
      10.0 * std::numeric_limits<double>::epsilon() * A.cwiseAbs().sum() * b.cwiseAbs().maxCoeff();
  const Index max_iter = 3 * std::max<Index>(n, 1);
  for (;;) {
    // The gradient of −½‖Ax − b‖²: the active variable that would most reduce the residual.
    const Vector w = A.transpose() * (b - A * res.x);
    Index best = -1;
    for (Index j = 0; j < n; ++j)
      if (!res.passive(j) && w(j) > tol && (best < 0 || w(j) > w(best))) best = j;
    if (best < 0) break;
    if (res.iterations >= max_iter)
      throw ComputationError("nonnegative_least_squares: no convergence in " +
                             std::to_string(max_iter) + " steps");
    ++res.iterations;
    res.passive(best) = 1;
    for (;;) {
      Vector z = solve_on(A, b, res.passive);
      bool feasible = true;
      for (Index j = 0; j < n; ++j)
        if (res.passive(j) && z(j) <= 0.0) feasible = false;
      if (feasible) {
        res.x = z;
        break;
      }
      // Step from x towards z as far as every passive variable stays ≥ 0, then release the
      // variables that reached the bound.
      double alpha = 1.0;
      for (Index j = 0; j < n; ++j)
        if (res.passive(j) && z(j) <= 0.0) alpha = std::min(alpha, res.x(j) / (res.x(j) - z(j)));
      res.x += alpha * (z - res.x);
      for (Index j = 0; j < n; ++j)
        if (res.passive(j) && res.x(j) <= tol) {
          res.passive(j) = 0;
          res.x(j) = 0.0;
        }
    }
  }
  res.residual = (A * res.x - b).norm();
  return res;
}

}  // namespace poise
