// LQR and Kalman gains from the Riccati solvers (python-control's conventions).
//
// The estimator gains are the regulator gains of the dual problem: for x' = Ax + Gw,
// y = Cx + v the filter Riccati equation AP + PAᵀ − (PCᵀ + G NN) RN⁻¹ (CP + NNᵀGᵀ) + G QN Gᵀ = 0
// is the CARE of (Aᵀ, Cᵀ, G QN Gᵀ, RN) with cross term S = G NN, and L = Kᵀ of that CARE.
#include "poise/linalg/gains.h"

#include <string>

namespace poise {

namespace {

// Shapes of the estimator data; the CARE/DARE check the rest with the dual names.
Matrix noise_covariance(const Matrix& A, const Matrix& G, const Matrix& C, const Matrix& QN,
                        const Matrix& RN, const std::optional<Matrix>& NN) {
  const Index n = require_square("A", A);
  require_shape("G", G, n, -1);
  require_shape("C", C, -1, n);
  require_finite("G", G);
  const Index g = G.cols(), p = C.rows();
  if (QN.rows() != g || QN.cols() != g) {
    throw InvalidArgument("QN: expected " + shape_string(g, g) + " symmetric, got " +
                          shape_string(QN.rows(), QN.cols()));
  }
  require_finite("QN", QN);
  require_symmetric("QN", QN);
  if (RN.rows() != p || RN.cols() != p) {
    throw InvalidArgument("RN: expected " + shape_string(p, p) + " symmetric, got " +
                          shape_string(RN.rows(), RN.cols()));
  }
  if (NN) {
    require_shape("NN", *NN, g, p);
    require_finite("NN", *NN);
  }
  Matrix W = G * QN * G.transpose();
  return 0.5 * (W + W.transpose());
}

}  // namespace

GainResult lqr(const Matrix& A, const Matrix& B, const Matrix& Q, const Matrix& R,
               const std::optional<Matrix>& N) {
  GainResult g;
  g.riccati = solve_care(A, B, Q, R, std::nullopt, N);
  throw_unless_ok(g.riccati, "lqr");
  g.K = g.riccati.K;
  g.X = g.riccati.X;
  g.poles = g.riccati.closed_loop_poles;
  return g;
}

GainResult dlqr(const Matrix& A, const Matrix& B, const Matrix& Q, const Matrix& R,
                const std::optional<Matrix>& N) {
  GainResult g;
  g.riccati = solve_dare(A, B, Q, R, std::nullopt, N);
  throw_unless_ok(g.riccati, "dlqr");
  g.K = g.riccati.K;
  g.X = g.riccati.X;
  g.poles = g.riccati.closed_loop_poles;
  return g;
}

GainResult lqe(const Matrix& A, const Matrix& G, const Matrix& C, const Matrix& QN,
               const Matrix& RN, const std::optional<Matrix>& NN) {
  const Matrix W = noise_covariance(A, G, C, QN, RN, NN);
  std::optional<Matrix> S;
  if (NN) S = G * *NN;
  GainResult g;
  g.riccati = solve_care(A.transpose(), C.transpose(), W, RN, std::nullopt, S);
  throw_unless_ok(g.riccati, "lqe");
  g.K = g.riccati.K.transpose();  // L = (P Cᵀ + G NN) RN⁻¹
  g.X = g.riccati.X;
  g.poles = g.riccati.closed_loop_poles;  // eig(Aᵀ − Cᵀ Lᵀ) = eig(A − L C)
  return g;
}

DiscreteKalmanResult dlqe(const Matrix& A, const Matrix& G, const Matrix& C, const Matrix& QN,
                          const Matrix& RN, const std::optional<Matrix>& NN) {
  const Matrix W = noise_covariance(A, G, C, QN, RN, NN);
  std::optional<Matrix> S;
  if (NN) S = G * *NN;
  DiscreteKalmanResult k;
  k.riccati = solve_dare(A.transpose(), C.transpose(), W, RN, std::nullopt, S);
  throw_unless_ok(k.riccati, "dlqe");
  k.P = k.riccati.X;
  // Innovation covariance Σ = C P Cᵀ + RN; predictor L = (A P Cᵀ + G NN) Σ⁻¹ (the dual DARE
  // gain, transposed); current estimator M = P Cᵀ Σ⁻¹ and Z = (I − M C) P.
  Matrix Sigma = C * k.P * C.transpose() + RN;
  Sigma = 0.5 * (Sigma + Sigma.transpose()).eval();
  const Eigen::LDLT<Matrix> ldlt(Sigma);
  k.L = k.riccati.K.transpose();
  k.M = ldlt.solve(C * k.P).transpose();  // P Cᵀ Σ⁻¹ (P, Σ symmetric)
  const Index n = A.rows();
  k.Z = (Matrix::Identity(n, n) - k.M * C) * k.P;
  k.Z = 0.5 * (k.Z + k.Z.transpose()).eval();
  k.poles = k.riccati.closed_loop_poles;
  return k;
}

}  // namespace poise
