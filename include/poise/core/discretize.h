/// @file
/// Continuous-to-discrete conversion.
#pragma once

#include "poise/core/state_space.h"

namespace poise {

/// How c2d() maps a continuous system to discrete time.
enum class DiscretizationMethod {
  kZeroOrderHold,  ///< exact for piecewise-constant inputs (matrix exponential)
  kTustin,         ///< bilinear transform s = 2/Ts (z − 1)/(z + 1)
};

/// Discretizes a continuous system with sample time @p ts (s).
///
/// Zero-order hold: Ad = e^{A Ts}, Bd = ∫₀^Ts e^{Aτ} dτ B, computed together as the exponential
/// of the block matrix [[A, B], [0, 0]]·Ts (Eigen's scaling-and-squaring Padé expm).
/// Tustin (as scipy.signal.cont2discrete, alpha = 1/2): Ad = (I − A Ts/2)⁻¹(I + A Ts/2),
/// Bd = (I − A Ts/2)⁻¹ B Ts, Cd = C (I − A Ts/2)⁻¹,
/// Dd = D + C Bd / 2.
StateSpace c2d(const StateSpace& sys, double ts,
               DiscretizationMethod method = DiscretizationMethod::kZeroOrderHold);

/// The matrix exponential e^{M}.
Matrix expm(const Matrix& M);

}  // namespace poise
