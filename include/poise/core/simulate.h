/// @file
/// Time-domain simulation of discrete-time state-space systems.
#pragma once

#include "poise/core/state_space.h"

namespace poise {

/// Simulates x(k+1) = A x(k) + B u(k), y(k) = C x(k) + D u(k) for k = 0..N−1.
/// @p u is N×m (samples × inputs), @p x0 the initial state (empty: zero). Returns y, N×p.
/// Throws InvalidArgument for a continuous system or mismatched sizes.
Matrix lsim(const StateSpace& sys, const Matrix& u, const Vector& x0 = Vector());

}  // namespace poise
