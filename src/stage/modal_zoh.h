// Exact zero-order-hold discretization of one modal block (internal to the stage layer).
//
//   d/dt [q; q̇] = [[0, 1], [−ω², −2ζω]] [q; q̇] + [0; 1] f
//
// Φ = e^{A T}, Γ = ∫₀ᵀ e^{Aτ} dτ [0; 1]; exact for piecewise-constant f. Rigid block (ω = 0):
// Φ = [[1, T], [0, 1]], Γ = [T²/2, T].
#pragma once

#include <Eigen/Dense>
#include <cmath>
#include <unsupported/Eigen/MatrixFunctions>

#include "poise/core/types.h"

namespace poise {

struct ModalZoh {
  Eigen::Matrix2d Phi;
  Eigen::Vector2d Gamma;
  /// [1 0] (zI − Φ)⁻¹ Γ: the sampled transfer from f to q.
  Complex response(Complex z) const {
    const Complex det = (z - Phi(0, 0)) * (z - Phi(1, 1)) - Phi(0, 1) * Phi(1, 0);
    return ((z - Phi(1, 1)) * Gamma(0) + Phi(0, 1) * Gamma(1)) / det;
  }
};

inline ModalZoh modal_zoh(double omega, double zeta, double T) {
  ModalZoh m;
  if (omega == 0.0) {
    m.Phi << 1.0, T, 0.0, 1.0;
    m.Gamma << 0.5 * T * T, T;
    return m;
  }
  // exp([[A, B], [0, 0]] T) = [[Φ, Γ], [0, 1]] (Van Loan), by Padé scaling and squaring: no
  // cancellation in Γ for small ωT, unlike the closed form A⁻¹(Φ − I)B.
  Eigen::Matrix3d E = Eigen::Matrix3d::Zero();
  E(0, 1) = T;
  E(1, 0) = -omega * omega * T;
  E(1, 1) = -2.0 * zeta * omega * T;
  E(1, 2) = T;
  const Eigen::Matrix3d X = E.exp();
  m.Phi = X.topLeftCorner<2, 2>();
  m.Gamma = X.topRightCorner<2, 1>();
  return m;
}

}  // namespace poise
