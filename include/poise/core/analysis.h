/// @file
/// Poles, stability and the structural tests (controllability, observability, and their
/// stabilizability/detectability relaxations), minimal realization and modal form.
#pragma once

#include "poise/core/state_space.h"

namespace poise {

/// Eigenvalues of A (LAPACK dgeev through Eigen's EigenSolver), unordered.
CVector poles(const StateSpace& sys);
/// All poles in the open left half plane (continuous) or strictly inside the unit circle
/// (discrete), with margin @p tol: Re λ < −tol, |λ| < 1 − tol.
bool is_stable(const StateSpace& sys, double tol = 0.0);

/// Default relative tolerance of the rank decisions below: a PBH test
/// rank [A − λI, B] < n is decided with σ_min ≤ tol·‖[A B]‖.
inline constexpr double kStructureTol = 1e-9;

/// The uncontrollable eigenvalues of (A, B) by the PBH test at each eigenvalue of A.
CVector uncontrollable_modes(const Matrix& A, const Matrix& B, double tol = kStructureTol);
/// The unobservable eigenvalues of (A, C) by the PBH test.
CVector unobservable_modes(const Matrix& A, const Matrix& C, double tol = kStructureTol);
/// (A, B) has no uncontrollable mode: uncontrollable_modes() is empty.
bool is_controllable(const Matrix& A, const Matrix& B, double tol = kStructureTol);
/// (A, C) has no unobservable mode: unobservable_modes() is empty.
bool is_observable(const Matrix& A, const Matrix& C, double tol = kStructureTol);
/// Every uncontrollable mode is stable (Re λ < 0, or |λ| < 1 when @p discrete).
bool is_stabilizable(const Matrix& A, const Matrix& B, bool discrete = false,
                     double tol = kStructureTol);
/// Every unobservable mode is stable.
bool is_detectable(const Matrix& A, const Matrix& C, bool discrete = false,
                   double tol = kStructureTol);

/// A minimal realization: the uncontrollable and then the unobservable part removed by
/// orthogonal staircase (SVD-based) reductions with relative tolerance @p tol.
StateSpace minimal_realization(const StateSpace& sys, double tol = 1e-10);

/// Real modal form: A block diagonal with 1×1 blocks for real poles and 2×2 blocks
/// [[σ, ω], [−ω, σ]] for complex pairs, ordered by increasing |λ|. Requires A diagonalizable
/// (throws ComputationError when the eigenvector matrix is numerically singular).
StateSpace modal_form(const StateSpace& sys);

}  // namespace poise
