/// @file
/// Optimal gains from the Riccati solvers, named and ordered as in python-control.
#pragma once

#include <optional>

#include "poise/linalg/riccati.h"

namespace poise {

/// Result of lqr/dlqr/lqe: gain, Riccati solution, closed-loop eigenvalues.
struct GainResult {
  Matrix K;               ///< the gain: u = −K x (lqr), or the observer gain L (lqe)
  Matrix X;               ///< the Riccati solution (lqe: the estimation error covariance P)
  CVector poles;          ///< closed-loop eigenvalues (A − BK, or A − LC)
  RiccatiResult riccati;  ///< full solver outcome
};

/// Continuous LQR: minimizes ∫ xᵀQx + uᵀRu + 2xᵀNu; throws on failure.
GainResult lqr(const Matrix& A, const Matrix& B, const Matrix& Q, const Matrix& R,
               const std::optional<Matrix>& N = std::nullopt);
/// Discrete LQR.
GainResult dlqr(const Matrix& A, const Matrix& B, const Matrix& Q, const Matrix& R,
                const std::optional<Matrix>& N = std::nullopt);
/// Continuous Kalman–Bucy filter for x' = Ax + Gw, y = Cx + v, E ww' = QN, E vv' = RN,
/// E wv' = NN: L = (P Cᵀ + G NN) RN⁻¹ with P from the dual CARE; poles of A − LC.
GainResult lqe(const Matrix& A, const Matrix& G, const Matrix& C, const Matrix& QN,
               const Matrix& RN, const std::optional<Matrix>& NN = std::nullopt);

/// Discrete Kalman filter gains for x(k+1) = A x + G w, y = C x + v.
struct DiscreteKalmanResult {
  Matrix L;  ///< predictor gain: x̂(k+1|k) = A x̂(k|k−1) + B u + L (y − C x̂(k|k−1))
  Matrix M;  ///< current-estimator (innovation) gain: x̂(k|k) = x̂(k|k−1) + M (y − C x̂(k|k−1)),
             ///< L = A M when there is no cross covariance
  Matrix P;               ///< a-priori error covariance (DARE solution)
  Matrix Z;               ///< a-posteriori error covariance (I − MC) P
  CVector poles;          ///< eigenvalues of A − LC
  RiccatiResult riccati;  ///< full outcome of the dual DARE
};
/// Discrete Kalman filter (dlqe); throws on failure.
DiscreteKalmanResult dlqe(const Matrix& A, const Matrix& G, const Matrix& C, const Matrix& QN,
                          const Matrix& RN, const std::optional<Matrix>& NN = std::nullopt);

}  // namespace poise
