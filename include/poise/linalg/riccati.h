/// @file
/// Algebraic Riccati equations (continuous CARE and discrete DARE), generalized forms.
///
/// CARE:  AᵀXE + EᵀXA − (EᵀXB + S) R⁻¹ (BᵀXE + Sᵀ) + Q = 0,         K = R⁻¹(BᵀXE + Sᵀ)
/// DARE:  AᵀXA − EᵀXE − (AᵀXB + S)(R + BᵀXB)⁻¹(BᵀXA + Sᵀ) + Q = 0,  K = (R + BᵀXB)⁻¹(BᵀXA + Sᵀ)
///
/// with A, E n×n, B n×m, Q n×n symmetric, R m×m symmetric positive definite, S n×m. The
/// stabilizing solution X makes A − BK (continuous: the pencil (A − BK, E)) stable.
///
/// Method: the method of SLICOT SB02OD [1] and of scipy [2]: the extended (2n+m) pencil is
/// balanced, reduced by a QR compression of its last m columns to a 2n×2n pencil, and
/// ordered QZ (LAPACK dgges with a stable-selection callback, dtgsen) gives the stable deflating
/// subspace [U1; U2]; X E = U2 U1⁻¹ (then symmetrized). R is normalized to the identity first
/// (R = LLᵀ, B → B L⁻ᵀ, S → S L⁻ᵀ) so that badly scaled problems (R ~ 1e-22) are solved as given.
/// The result is verified (strictly stable closed loop, relative residual) and refined by Newton
/// steps in correction form when they lower the residual. The CARE needs R > 0; the DARE accepts
/// a singular R ≥ 0. Without E and with R > 0 a fast standard-form iteration is tried first
/// (CARE: matrix sign function of the 2n×2n Hamiltonian matrix [3]; DARE: structure-preserving
/// doubling [4]); its solution is verified and refined the same way (the CARE's Newton steps
/// first by replaying the sign iteration on the closed loop's Lyapunov equation, products
/// only) and kept only at a relative residual ≤ 1e-14, otherwise the QZ method above runs
/// (RiccatiOptions::fast_path, RiccatiResult::method). Details, accuracy and timing:
/// docs/riccati.md.
///
/// [1] P. Van Dooren, "A generalized eigenvalue approach for solving Riccati equations",
///     SIAM J. Sci. Stat. Comput. 2(2), 1981. doi:10.1137/0902010
/// [2] W. F. Arnold, A. J. Laub, "Generalized eigenproblem algorithms and software for
///     algebraic Riccati equations", Proc. IEEE 72(12), 1984. doi:10.1109/PROC.1984.13083
/// [3] R. Byers, "Solving the algebraic Riccati equation with the matrix sign function", Linear
///     Algebra Appl. 85, 1987. doi:10.1016/0024-3795(87)90222-9
/// [4] W.-W. Lin, S.-F. Xu, "Convergence analysis of structure-preserving doubling algorithms
///     for Riccati-type matrix equations", SIAM J. Matrix Anal. Appl. 28(1), 2006.
///     doi:10.1137/040617650
#pragma once

#include <optional>
#include <string>

#include "poise/core/error.h"
#include "poise/core/types.h"

namespace poise {

/// How a Riccati solve ended.
enum class RiccatiStatus {
  kSuccess,                ///< stabilizing X found and the closed loop checked stable
  kNotStabilizable,        ///< (A, B) not stabilizable or (Q, A) not detectable: no n stable
                           ///< deflating eigenvalues could be selected
  kEigenvaluesOnBoundary,  ///< the Hamiltonian/symplectic pencil has eigenvalues on the
                           ///< imaginary axis / unit circle (within tolerance)
  kSingularR,              ///< R (or R + BᵀXB) is singular / not positive definite to working
                           ///< precision
  kSingularU1,             ///< the basis U1 of the stable subspace is singular: no solution
  kIllConditioned,         ///< a solution was found but its residual or condition is poor
  kLapackFailure,          ///< a LAPACK routine reported failure (see message)
};

/// Which algorithm produced a Riccati solution (see RiccatiOptions::fast_path).
enum class RiccatiMethod {
  kSchurQz,       ///< ordered QZ of the balanced extended pencil (the robust path)
  kSignFunction,  ///< CARE: matrix sign function of the 2n×2n Hamiltonian matrix
  kDoubling,      ///< DARE: structure-preserving doubling on the n×n standard form
};

/// Human-readable name of a status ("success", "not stabilizable", ...).
const char* to_string(RiccatiStatus status);

/// Options for the Riccati solvers; defaults suit almost every problem.
struct RiccatiOptions {
  bool balance = true;      ///< symplectic/structure-preserving balancing of the pencil
  bool normalize_r = true;  ///< scale R to the identity before forming the pencil
  /// Relative distance to the axis/circle counted as "on" it: continuous |Re λ| ≤ tol·|λ|
  /// (or |λ| ≤ tol·ρ, ρ the largest |λ|), discrete ||λ| − 1| ≤ tol. Small on purpose: CAREX
  /// example 2.8 has genuine closed-loop poles with |Re λ|/|λ| = 5e-13.
  double boundary_tol = 1e-14;
  double residual_tol = 1e-8;  ///< relative residual above which the status is
                               ///< kIllConditioned
  /// At most this many Newton (Kleinman / Hewer) refinement steps in correction form after the
  /// Schur solution. Steps are taken only while the relative residual is above 4·eps, kept
  /// only when they lower it, and stop after the first that does not halve it (0 switches
  /// refinement off).
  int newton_steps = 5;
  /// Without E and with R positive definite, first try the fast standard-form iteration
  /// (CARE: matrix sign function, DARE: structure-preserving doubling) and keep its solution
  /// only when, verified and refined like the QZ solution, its relative residual is at most
  /// 1e-14; otherwise (and always with E or a singular R) the ordered QZ method runs.
  bool fast_path = true;
  /// Fill the diagnostics RiccatiResult::closed_loop_poles (LAPACK dgeev of A − BK) and, for a
  /// fast-path solution, RiccatiResult::rcond (from the eigenvalues of X). At n = 20 they take
  /// about a third of a fast-path CARE solve, so the X-only wrappers (solve_continuous_are,
  /// solve_discrete_are, and their Python twins) switch them off. The status is decided the
  /// same way either way: without them and without E, the strict stability of the closed loop
  /// (with the boundary_tol margin) is certified by the Lyapunov (continuous) or Stein
  /// (discrete) inequality when X and −(AcᵀX + XAc), resp. X − AcᵀXAc, are positive definite
  /// (Ac = A − BK), and checked on the computed poles otherwise. With diagnostics off,
  /// closed_loop_poles is empty when the certificate sufficed, and rcond is 0 on the fast path.
  bool diagnostics = true;
  /// Throws InvalidArgument when a field is out of range.
  void validate() const;
};

/// The outcome of a Riccati solve.
struct RiccatiResult {
  RiccatiStatus status = RiccatiStatus::kLapackFailure;  ///< how the solve ended
  std::string message;                                   ///< why it failed, or "" on success
  Matrix X;                   ///< n×n symmetric stabilizing solution (empty on failure,
                              ///< except kIllConditioned, where it holds the best X found)
  Matrix K;                   ///< m×n gain (see the equations above)
  CVector closed_loop_poles;  ///< eigenvalues of A − BK (generalized: of (A − BK, E)); see
                              ///< RiccatiOptions::diagnostics
  /// Relative residual, the residual against the terms that cancel:
  /// CARE ‖Res‖_F / (‖Q‖_F + 2‖AᵀXE‖_F + ‖(EᵀXB + S)R⁻¹(BᵀXE + Sᵀ)‖_F),
  /// DARE ‖Res‖_F / (‖Q‖_F + ‖AᵀXA‖_F + ‖EᵀXE‖_F + ‖(AᵀXB + S)(R + BᵀXB)⁻¹(BᵀXA + Sᵀ)‖_F).
  /// Never smaller than the norm-product version ‖Res‖/(‖Q‖ + 2‖A‖‖X‖‖E‖ + ‖X‖²‖G‖).
  double residual = 0.0;
  /// Reciprocal condition estimate (LU) of the stable basis actually solved with: U1 of the
  /// balanced pencil, or E·U1 with E (small: X is sensitive).
  /// For the fast path: the 2-norm reciprocal condition of U1 of the orthonormal basis
  /// [I; X](I + X²)^{-1/2} (0 when RiccatiOptions::diagnostics is off).
  double rcond = 0.0;
  RiccatiMethod method = RiccatiMethod::kSchurQz;                ///< the algorithm that produced X
  bool ok() const { return status == RiccatiStatus::kSuccess; }  ///< status is kSuccess
};

/// Solves the CARE above; never throws for data-dependent failures (see status). Throws
/// InvalidArgument for bad shapes, non-finite entries, non-symmetric Q or R, R not positive
/// definite, naming the matrix ("Q: expected 4×4 symmetric, got 4×3").
RiccatiResult solve_care(const Matrix& A, const Matrix& B, const Matrix& Q, const Matrix& R,
                         const std::optional<Matrix>& E = std::nullopt,
                         const std::optional<Matrix>& S = std::nullopt,
                         const RiccatiOptions& options = {});
/// Solves the DARE above; same conventions as solve_care.
RiccatiResult solve_dare(const Matrix& A, const Matrix& B, const Matrix& Q, const Matrix& R,
                         const std::optional<Matrix>& E = std::nullopt,
                         const std::optional<Matrix>& S = std::nullopt,
                         const RiccatiOptions& options = {});

/// Thrown by the convenience wrappers when the pair is not stabilizable/detectable.
class NotStabilizableError : public ComputationError {
 public:
  using ComputationError::ComputationError;
};
/// Thrown by the convenience wrappers for every other failed status.
class RiccatiError : public ComputationError {
 public:
  using ComputationError::ComputationError;
};

/// Returns when @p result succeeded; otherwise throws NotStabilizableError (status
/// kNotStabilizable) or RiccatiError (every other failed status) with the message
/// "WHAT: status: message", @p what naming the caller ("lqr", "solve_continuous_are").
void throw_unless_ok(const RiccatiResult& result, const char* what);

/// X of solve_care, or throws NotStabilizableError / RiccatiError on failure. The diagnostics
/// are off (RiccatiOptions::diagnostics); the status is decided as with them.
Matrix solve_continuous_are(const Matrix& A, const Matrix& B, const Matrix& Q, const Matrix& R,
                            const std::optional<Matrix>& E = std::nullopt,
                            const std::optional<Matrix>& S = std::nullopt);
/// X of solve_dare, or throws NotStabilizableError / RiccatiError on failure; diagnostics off
/// as in solve_continuous_are.
Matrix solve_discrete_are(const Matrix& A, const Matrix& B, const Matrix& Q, const Matrix& R,
                          const std::optional<Matrix>& E = std::nullopt,
                          const std::optional<Matrix>& S = std::nullopt);

}  // namespace poise
