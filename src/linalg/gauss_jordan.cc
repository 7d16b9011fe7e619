// Gauss–Jordan inversion with partial pivoting (see gauss_jordan.h).
#include "gauss_jordan.h"

#include <cmath>

namespace poise::detail {

bool invert_gauss_jordan(Matrix& M, GaussJordanWorkspace& ws, double* log_abs_det) {
  const Index n = M.rows();
  if (M.cols() != n) return false;
  ws.column.resize(n);
  ws.pivots.resize(static_cast<std::size_t>(n));
  // |det M| = Π |pivot| as mantissa·2^exponent (the product over/underflows; a logarithm per
  // pivot would cost as much as a column of the elimination).
  double det_mantissa = 1.0;
  long det_exponent = 0;
  for (Index k = 0; k < n; ++k) {
    // Partial pivoting among the rows not yet used as pivot rows.
    Index p = 0;
    const double amax = M.col(k).tail(n - k).cwiseAbs().maxCoeff(&p);
    p += k;
    if (!(amax > 0.0) || !std::isfinite(amax)) return false;
    ws.pivots[static_cast<std::size_t>(k)] = p;
    if (p != k) M.row(k).swap(M.row(p));
    const double pivot = M(k, k);
    int e = 0;
    det_mantissa = std::frexp(det_mantissa * std::abs(pivot), &e);
    det_exponent += e;
    // Row k ← row k / m_kk with e_k in column k; every other row i ← row i − m_ik·(row k).
    // Column k then holds −m_ik/m_kk (i ≠ k) and 1/m_kk: the k-th column of the inverse.
    ws.column = M.col(k);
    ws.column(k) = 0.0;
    M.col(k).setZero();
    M(k, k) = 1.0;
    M.row(k) *= 1.0 / pivot;
    M.noalias() -= ws.column * M.row(k);
  }
  // The eliminations inverted P·M, P the row interchanges: M⁻¹ = (P·M)⁻¹·P, i.e. the same
  // interchanges applied to the columns, in reverse order.
  for (Index k = n - 1; k >= 0; --k) {
    const Index p = ws.pivots[static_cast<std::size_t>(k)];
    if (p != k) M.col(k).swap(M.col(p));
  }
  if (log_abs_det) {
    *log_abs_det = std::log(det_mantissa) + static_cast<double>(det_exponent) * std::log(2.0);
  }
  return M.allFinite();
}

}  // namespace poise::detail
