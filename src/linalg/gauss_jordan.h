// Internal: in-place inversion of small dense matrices by Gauss–Jordan elimination, the inner
// step of the CARE sign-function iteration (riccati.cc).
//
// [1] N. J. Higham, "Accuracy and Stability of Numerical Algorithms", 2nd ed., SIAM, 2002,
//     sec. 14.4 (Gauss–Jordan elimination). doi:10.1137/1.9780898718027
#pragma once

#include <vector>

#include "poise/core/types.h"

namespace poise::detail {

/// Buffers of invert_gauss_jordan, kept between calls so that repeated inversions of one size
/// do not allocate.
struct GaussJordanWorkspace {
  Vector column;              ///< the multipliers of the current step
  std::vector<Index> pivots;  ///< row interchanges, undone as column interchanges at the end
};

/// M ← M⁻¹ for a square M (n×n) by Gauss–Jordan elimination with partial pivoting [1]:
/// step k picks the largest |m_ik|, i ≥ k, swaps rows i and k, scales row k by 1/m_kk and
/// subtracts multiples of it from every other row, writing the inverse in place (the k-th
/// column of the eliminated matrix becomes the k-th column of the inverse). The row
/// interchanges are undone as column interchanges at the end.
///
/// 2n³ flops, like LU-based inversion (getrf + getri), but as n rank-1 updates of the whole
/// matrix, which vectorize well at the sizes of the sign iteration: at n = 40 it takes about half
/// the time of Eigen's PartialPivLU::inverse(). The computed inverse has the same forward error
/// bound as LU-based inversion ([1], sec. 14.4; the unit tests compare the two).
///
/// Returns false (M then holds no meaningful values) when a pivot is zero or not finite. When
/// @p log_abs_det is given it receives log |det M|, the sum of log |pivot|.
bool invert_gauss_jordan(Matrix& M, GaussJordanWorkspace& ws, double* log_abs_det = nullptr);

}  // namespace poise::detail
