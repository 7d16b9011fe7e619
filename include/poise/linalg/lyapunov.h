/// @file
/// Lyapunov and Sylvester equations (Bartels–Stewart on the real Schur forms).
#pragma once

#include "poise/core/types.h"

namespace poise {

/// Solves A X + X Aᵀ + Q = 0 (continuous Lyapunov); A n×n, Q n×n symmetric.
/// Throws ComputationError when A and −A share an eigenvalue (no unique solution).
Matrix solve_continuous_lyapunov(const Matrix& A, const Matrix& Q);
/// Solves A X Aᵀ − X + Q = 0 (discrete Lyapunov / Stein).
Matrix solve_discrete_lyapunov(const Matrix& A, const Matrix& Q);
/// Solves A X + X B = C; A n×n, B m×m, C n×m (LAPACK dtrsyl on the Schur forms).
Matrix solve_sylvester(const Matrix& A, const Matrix& B, const Matrix& C);

}  // namespace poise
