/// @file
/// Interconnections of state-space systems. All require both systems continuous or both
/// discrete with the same sample time.
#pragma once

#include "poise/core/state_space.h"

namespace poise {

/// y = G2 G1 u: the output of @p g1 feeds the input of @p g2.
StateSpace series(const StateSpace& g1, const StateSpace& g2);
/// y = (G1 + G2) u.
StateSpace parallel(const StateSpace& g1, const StateSpace& g2);
/// Block-diagonal: inputs [u1; u2], outputs [y1; y2].
StateSpace append(const StateSpace& g1, const StateSpace& g2);
/// Closed loop y = G u, u = r + sign·K y (sign = −1: negative feedback), from r to y.
/// A direct feedthrough in both loops is handled through (I − sign·D_G D_K)⁻¹; throws
/// InvalidArgument when the loop is algebraically ill-posed (that matrix singular).
StateSpace feedback(const StateSpace& g, const StateSpace& k, double sign = -1.0);

}  // namespace poise
