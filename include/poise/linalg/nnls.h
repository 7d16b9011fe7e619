/// @file
/// Least squares with nonnegative unknowns: min ‖A x − b‖₂ subject to x ≥ 0, by the active-set
/// method of Lawson and Hanson (Solving Least Squares Problems, 1974, ch. 23). Used where a
/// handful of variances are fitted and must stay ≥ 0 (the noise covariances of
/// poise/observer/als.h).
#pragma once

#include "poise/core/types.h"

namespace poise {

/// The solution of nonnegative_least_squares.
struct NnlsResult {
  Vector x;                ///< the minimizer, x ≥ 0
  Eigen::ArrayXi passive;  ///< 1 where x is free (> 0), 0 where the bound x = 0 holds
  double residual = 0.0;   ///< ‖A x − b‖₂
  Index iterations = 0;    ///< outer iterations used
};

/// Solves min ‖A x − b‖₂ subject to x ≥ 0 (A m×n, b m); the free variables are solved on each
/// active set by a column-pivoted QR, so a rank-deficient A is handled (its minimizer is then
/// one of several). Throws InvalidArgument for sizes that do not match or non-finite entries,
/// ComputationError when the iteration limit (3n outer steps) is reached.
NnlsResult nonnegative_least_squares(const Matrix& A, const Vector& b);

}  // namespace poise
