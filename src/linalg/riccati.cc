// Algebraic Riccati equations by the generalized-eigenvalue (deflating subspace) method.
//
// [1] P. Van Dooren, "A generalized eigenvalue approach for solving Riccati equations",
//     SIAM J. Sci. Stat. Comput. 2(2), 121–135, 1981. doi:10.1137/0902010
// [2] W. F. Arnold, A. J. Laub, "Generalized eigenproblem algorithms and software for algebraic
//     Riccati equations", Proc. IEEE 72(12), 1746–1754, 1984. doi:10.1109/PROC.1984.13083
// [3] P. Benner, "Symplectic balancing of Hamiltonian matrices", SIAM J. Sci. Comput. 22(5),
//     1885–1904, 2001. doi:10.1137/S1064827500367993
// [4] D. L. Kleinman, "On an iterative technique for Riccati equation computations",
//     IEEE Trans. Autom. Control 13(1), 114–115, 1968. doi:10.1109/TAC.1968.1098829
// [5] G. A. Hewer, "An iterative technique for the computation of the steady state gains for the
//     discrete optimal regulator", IEEE Trans. Autom. Control 16(4), 382–384, 1971.
//     doi:10.1109/TAC.1971.1099755
// [6] J. D. Roberts, "Linear model reduction and solution of the algebraic Riccati equation by
//     use of the sign function", Int. J. Control 32(4), 677–687, 1980 (reprint of a 1971
//     report).
// [7] R. Byers, "Solving the algebraic Riccati equation with the matrix sign function", Linear
//     Algebra Appl. 85, 267–279, 1987. doi:10.1016/0024-3795(87)90222-9
// [8] W.-W. Lin, S.-F. Xu, "Convergence analysis of structure-preserving doubling algorithms
//     for Riccati-type matrix equations", SIAM J. Matrix Anal. Appl. 28(1), 26–39, 2006.
//     doi:10.1137/040617650
// [9] N. J. Higham, "Functions of Matrices: Theory and Computation", SIAM, 2008, ch. 5 (the
//     matrix sign function: Newton's method, its scaling and termination).
//     doi:10.1137/1.9780898717778
//
// Steps (continuous and discrete share everything but the pencil and the selection):
//  1. validate; R = L Lᵀ (Cholesky) and B ← B L⁻ᵀ, S ← S L⁻ᵀ, R ← I (normalization);
//  2. the extended (2n+m) pencil H − λJ of [1] (eq. (9) there, in the notation of [2]);
//  3. balancing: LAPACK dgebal on |H| + |J| (diagonal removed), made symplectic-structure
//     preserving by the constraint D = diag(T, T⁻¹, D_m) of [3] (powers of two: exact);
//  4. QR compression of the last m columns to a 2n×2n pencil;
//  5. ordered QZ (dgges, stable eigenvalues first) → right deflating basis [Z1; Z2];
//  6. X E = U2 U1⁻¹ (unbalanced), one LU solve, symmetrized;
//  7. verification: gain, relative residual, Newton steps [4], [5] in correction form (a
//     Lyapunov/Stein solve with the closed loop) while they lower the residual, closed-loop
//     poles (or, without the diagnostics, a Lyapunov/Stein certificate of stability).
// Before steps 2–6, without E and with R > 0, a fast standard-form iteration (CARE: sign
// function [6], [7], [9], whose Newton steps replay the iteration instead of a Schur form;
// DARE: doubling [8]) proposes X; after step 7 it is kept only at a relative residual ≤ 1e-14,
// otherwise steps 2–7 run.
#include "poise/linalg/riccati.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

#include "gauss_jordan.h"
#include "lapack.h"
#include "poise/linalg/lyapunov.h"

namespace poise {

const char* to_string(RiccatiStatus status) {
  switch (status) {
    case RiccatiStatus::kSuccess:
      return "success";
    case RiccatiStatus::kNotStabilizable:
      return "not stabilizable";
    case RiccatiStatus::kEigenvaluesOnBoundary:
      return "eigenvalues on boundary";
    case RiccatiStatus::kSingularR:
      return "singular R";
    case RiccatiStatus::kSingularU1:
      return "singular U1";
    case RiccatiStatus::kIllConditioned:
      return "ill-conditioned";
    case RiccatiStatus::kLapackFailure:
      return "LAPACK failure";
  }
  return "unknown";
}

void RiccatiOptions::validate() const {
  POISE_THROW_UNLESS(std::isfinite(boundary_tol) && boundary_tol >= 0.0 && boundary_tol < 1.0,
                     "RiccatiOptions::boundary_tol: expected a value in [0, 1), got " +
                         std::to_string(boundary_tol));
  POISE_THROW_UNLESS(std::isfinite(residual_tol) && residual_tol > 0.0,
                     "RiccatiOptions::residual_tol: expected a positive value, got " +
                         std::to_string(residual_tol));
  POISE_THROW_UNLESS(
      newton_steps >= 0 && newton_steps <= 10,
      "RiccatiOptions::newton_steps: expected 0..10, got " + std::to_string(newton_steps));
}

namespace detail {

int real_schur(const Matrix& A, Matrix& T, Matrix& U) {
  const int n = static_cast<int>(A.rows());
  T = A;
  U.resize(n, n);
  if (n == 0) return 0;
  int sdim = 0, info = 0, lwork = -1;
  Vector wr(n), wi(n);
  double wq = 0.0;
  dgees_("V", "N", nullptr, &n, T.data(), &n, &sdim, wr.data(), wi.data(), U.data(), &n, &wq,
         &lwork, nullptr, &info, 1, 1);
  lwork = std::max(static_cast<int>(wq), 3 * n);
  std::vector<double> work(lwork);
  dgees_("V", "N", nullptr, &n, T.data(), &n, &sdim, wr.data(), wi.data(), U.data(), &n,
         work.data(), &lwork, nullptr, &info, 1, 1);
  return info;
}

CVector eigenvalues(const Matrix& A, int* info_out) {
  const int n = static_cast<int>(A.rows());
  CVector ev(n);
  if (n == 0) return ev;
  Matrix M = A;
  Vector wr(n), wi(n);
  int info = 0, lwork = -1, one = 1;
  double wq = 0.0, dummy = 0.0;
  dgeev_("N", "N", &n, M.data(), &n, wr.data(), wi.data(), &dummy, &one, &dummy, &one, &wq, &lwork,
         &info, 1, 1);
  lwork = std::max(static_cast<int>(wq), 3 * n);
  std::vector<double> work(lwork);
  dgeev_("N", "N", &n, M.data(), &n, wr.data(), wi.data(), &dummy, &one, &dummy, &one, work.data(),
         &lwork, &info, 1, 1);
  for (int i = 0; i < n; ++i) ev(i) = Complex(wr(i), wi(i));
  if (info_out) *info_out = info;
  return ev;
}

}  // namespace detail

namespace {

// lu.rcond(), or 0 when a pivot is exactly zero: Eigen's estimate of ‖A⁻¹‖ is unreliable then
// (the solves it iterates on divide by the zero pivot) and can return a value near 1.
template <class Lu>
double checked_rcond(const Lu& lu) {
  if (!(lu.matrixLU().diagonal().cwiseAbs().minCoeff() > 0.0)) return 0.0;
  return lu.rcond();
}

constexpr double kEps = std::numeric_limits<double>::epsilon();
constexpr double kNewtonThreshold = 4.0 * kEps;  // ≈ 9e-16

enum class Kind { kContinuous, kDiscrete };

// dgges selection callbacks: λ = (αr + iαi)/β with β ≥ 0. Infinite eigenvalues (β = 0) are
// never selected.
int select_left_half(const double* ar, const double* /*ai*/, const double* beta) {
  return (*beta > 0.0 && *ar < 0.0) ? 1 : 0;
}
int select_inside_unit_circle(const double* ar, const double* ai, const double* beta) {
  return (std::hypot(*ar, *ai) < *beta) ? 1 : 0;
}

void require_symmetric_shape(const std::string& name, const Matrix& M, Index n) {
  if (M.rows() != n || M.cols() != n) {
    throw InvalidArgument(name + ": expected " + shape_string(n, n) + " symmetric, got " +
                          shape_string(M.rows(), M.cols()));
  }
  require_finite(name, M);
  require_symmetric(name, M, 1e-10);
}

// Is λ on the stability boundary? Continuous: |Re λ| ≤ tol·|λ| (damping below tol) or
// |λ| ≤ tol·ρ with ρ the spectral scale (a numerically zero eigenvalue). Discrete:
// ||λ| − 1| ≤ tol.
bool on_boundary(Kind kind, Complex lambda, double rho, double tol) {
  if (kind == Kind::kContinuous) {
    const double mag = std::abs(lambda);
    return std::abs(lambda.real()) <= tol * mag || mag <= tol * rho;
  }
  return std::abs(std::abs(lambda) - 1.0) <= tol;
}

bool is_stable(Kind kind, Complex lambda) {
  return kind == Kind::kContinuous ? lambda.real() < 0.0 : std::abs(lambda) < 1.0;
}

std::string complex_string(Complex z) {
  std::ostringstream os;
  os.precision(6);
  os << z.real() << (z.imag() < 0 ? " - " : " + ") << std::abs(z.imag()) << "i";
  return os.str();
}

// The problem data after validation, in the user's coordinates.
struct Problem {
  Kind kind;
  Index n = 0, m = 0;
  const Matrix* A;
  const Matrix* B;
  const Matrix* Q;
  const Matrix* R;
  const Matrix* E = nullptr;  // null: identity
  const Matrix* S = nullptr;  // null: zero
};

// Gain, residual and closed-loop poles of a candidate X (user coordinates).
struct Evaluation {
  bool gain_ok = false;  // R (CARE) / R + BᵀXB (DARE) factorized
  Matrix K;
  Matrix Ac;  // A − B K
  Matrix residual_matrix;
  double residual = std::numeric_limits<double>::infinity();
};

Evaluation evaluate(const Problem& p, const Matrix& X) {
  Evaluation ev;
  const Matrix& A = *p.A;
  const Matrix& B = *p.B;
  const Matrix& Q = *p.Q;
  const Matrix& R = *p.R;
  if (p.kind == Kind::kContinuous) {
    // Res = AᵀXE + EᵀXA − F ᵀR⁻¹F + Q with F = BᵀXE + Sᵀ.
    const Matrix XE = p.E ? Matrix(X * *p.E) : X;
    Matrix F = B.transpose() * XE;
    if (p.S) F += p.S->transpose();
    Eigen::LLT<Matrix> llt(R);
    if (llt.info() != Eigen::Success) return ev;
    ev.K = llt.solve(F);
    ev.gain_ok = ev.K.allFinite();
    const Matrix AtXE = A.transpose() * XE;
    const Matrix FtK = F.transpose() * ev.K;
    ev.residual_matrix = AtXE + AtXE.transpose() - FtK + Q;
    const double scale = Q.norm() + 2.0 * AtXE.norm() + FtK.norm();
    ev.residual = scale > 0.0 ? ev.residual_matrix.norm() / scale : ev.residual_matrix.norm();
  } else {
    // Res = AᵀXA − EᵀXE − FᵀW⁻¹F + Q with F = BᵀXA + Sᵀ, W = R + BᵀXB.
    const Matrix XB = X * B;
    Matrix W = R + B.transpose() * XB;
    W = 0.5 * (W + W.transpose()).eval();
    Matrix F = XB.transpose() * A;
    if (p.S) F += p.S->transpose();
    Eigen::LLT<Matrix> llt(W);
    if (llt.info() != Eigen::Success) return ev;
    ev.K = llt.solve(F);
    ev.gain_ok = ev.K.allFinite();
    const Matrix AtXA = A.transpose() * X * A;
    const Matrix EtXE = p.E ? Matrix(p.E->transpose() * X * *p.E) : X;
    const Matrix FtK = F.transpose() * ev.K;
    ev.residual_matrix = AtXA - EtXE - FtK + Q;
    const double scale = Q.norm() + AtXA.norm() + EtXE.norm() + FtK.norm();
    ev.residual = scale > 0.0 ? ev.residual_matrix.norm() / scale : ev.residual_matrix.norm();
  }
  ev.residual_matrix = 0.5 * (ev.residual_matrix + ev.residual_matrix.transpose()).eval();
  ev.Ac = A - B * ev.K;
  if (!std::isfinite(ev.residual)) ev.gain_ok = false;
  return ev;
}

// Closed-loop poles: eigenvalues of (A − BK, E).
CVector closed_loop_poles(const Problem& p, const Matrix& Ac, int* info) {
  if (!p.E) return detail::eigenvalues(Ac, info);
  return detail::eigenvalues(p.E->partialPivLu().solve(Ac), info);
}

// One Newton correction (Kleinman / Hewer, correction form): solve the linearized equation
// (continuous) Acᵀ Δ E + Eᵀ Δ Ac = −Res(X), (discrete) Acᵀ Δ Ac − Eᵀ Δ E = −Res(X),
// transformed by E⁻ᵀ·E⁻¹ to a standard Lyapunov/Stein equation in Δ with Â = Ac E⁻¹.
// It is solved in the balanced state coordinates (Δ = T Δ̃ T, Â → T Â T⁻¹, Res → T⁻¹ Res T⁻¹):
// in SI units the entries of X span many decades, and a norm-wise accurate solve in the
// user's coordinates would bury the small ones.
bool newton_correction(const Problem& p, const Evaluation& ev, const Vector& t, Matrix& Delta) {
  Matrix Ahat = ev.Ac;
  Matrix RHS = ev.residual_matrix;
  if (p.E) {
    const auto luT = p.E->transpose().partialPivLu();
    Ahat = luT.solve(ev.Ac.transpose()).transpose();  // Ac E⁻¹
    RHS = luT.solve(luT.solve(RHS).transpose());      // E⁻ᵀ Res E⁻¹ (Res symmetric)
  }
  const Vector ti = t.cwiseInverse();
  Ahat = t.asDiagonal() * Ahat * ti.asDiagonal();
  RHS = ti.asDiagonal() * RHS * ti.asDiagonal();
  RHS = 0.5 * (RHS + RHS.transpose()).eval();
  try {
    if (p.kind == Kind::kContinuous) {
      // Âᵀ Δ̃ + Δ̃ Â + Res̃ = 0, i.e. solve_continuous_lyapunov(Âᵀ, Res̃).
      Delta = solve_continuous_lyapunov(Ahat.transpose(), RHS);
    } else {
      // Âᵀ Δ̃ Â − Δ̃ + Res̃ = 0, i.e. solve_discrete_lyapunov(Âᵀ, Res̃).
      Delta = solve_discrete_lyapunov(Ahat.transpose(), RHS);
    }
  } catch (const ComputationError&) {
    return false;
  }
  Delta = t.asDiagonal() * Delta * t.asDiagonal();
  return Delta.allFinite();
}

RiccatiResult fail(RiccatiStatus status, std::string message) {
  RiccatiResult r;
  r.status = status;
  r.message = std::move(message);
  return r;
}

// Newton (Kleinman / Hewer) refinement [4], [5] in correction form: X ← X + Δ with Δ from
// correct(ev, Δ), the solution of the equation linearized at X (newton_correction). Steps are
// taken while the relative residual is above kNewtonThreshold (at the rounding level of the
// residual itself a step buys nothing), kept only when they lower it, and stop after the first
// that does not halve it or when a correction fails. X and its evaluation ev are updated in place.
template <class Correction>
void refine(const Problem& p, int max_steps, Correction&& correct, Matrix& X, Evaluation& ev) {
  for (int step = 0; step < max_steps; ++step) {
    if (ev.residual <= kNewtonThreshold) break;
    Matrix Delta;
    if (!correct(ev, Delta)) break;
    Matrix X1 = X + Delta;
    X1 = 0.5 * (X1 + X1.transpose()).eval();
    Evaluation ev1 = evaluate(p, X1);
    if (!ev1.gain_ok || !(ev1.residual < ev.residual)) break;
    const bool stagnating = ev1.residual > 0.5 * ev.residual;
    X = std::move(X1);
    ev = std::move(ev1);
    if (stagnating) break;
  }
}

RiccatiResult singular_gain_failure(Kind kind) {
  return fail(RiccatiStatus::kSingularR,
              kind == Kind::kContinuous
                  ? "the gain could not be formed (R singular to working precision)"
                  : "R + BᵀXB is not positive definite: singular to working precision");
}

// Strict stability of the closed loop Ac = A − BK (E = I) without its eigenvalues, by the
// Lyapunov (Stein) inequality. For Ac v = λv, ‖v‖ = 1:
//   continuous: vᴴ(AcᵀX + XAc)v = 2 Re λ · vᴴXv, so X > 0 and W = −(AcᵀX + XAc) > 0 give
//     Re λ ≤ −λ_min(W) / (2 λ_max(X));
//   discrete: vᴴ(X − AcᵀXAc)v = (1 − |λ|²) vᴴXv, so X > 0 and W = X − AcᵀXAc > 0 give
//     |λ|² ≤ 1 − λ_min(W) / λ_max(X).
// With λ_max(X) ≤ ‖X‖_F and |λ| ≤ ‖Ac‖_F, the margins of on_boundary() follow from
// λ_min(W) > µ with µ = 2·tol·‖X‖_F‖Ac‖_F (continuous: |Re λ| > tol·‖Ac‖_F ≥ tol·|λ|, tol·ρ)
// or µ = 2·tol·‖X‖_F (discrete: |λ| ≤ (1 − 2tol)^{1/2} ≤ 1 − tol). Positive definiteness is
// tested by Cholesky factorizations of X − δ_X·I and W − (µ + δ_W)·I, where the δ
// (2(n+1)²·eps times a bound of the norm) cover the rounding of forming and factorizing them.
// false decides nothing (X or W singular, as when rank Q + m < n): the caller computes the poles.
bool stability_certified(Kind kind, const Matrix& X, const Matrix& Ac, double tol) {
  const Index n = X.rows();
  const double x_norm = X.norm(), ac_norm = Ac.norm();
  if (!std::isfinite(x_norm) || !std::isfinite(ac_norm) || !(x_norm > 0.0)) return false;
  const double slack = 2.0 * static_cast<double>((n + 1) * (n + 1)) * kEps;
  Matrix M = X;
  M.diagonal().array() -= slack * x_norm;
  if (Eigen::LLT<Matrix>(M).info() != Eigen::Success) return false;
  double shift = 0.0;
  if (kind == Kind::kContinuous) {
    M.noalias() = -Ac.transpose() * X;
    M += M.transpose().eval();
    shift = (2.0 * tol + 2.0 * slack) * x_norm * ac_norm;
  } else {
    const Matrix XAc = X * Ac;
    M = X;
    M.noalias() -= Ac.transpose() * XAc;
    shift = 2.0 * tol * x_norm + slack * (x_norm + ac_norm * ac_norm * x_norm);
  }
  M.diagonal().array() -= shift;
  return Eigen::LLT<Matrix>(M).info() == Eigen::Success;
}

// The status of a stabilizing X from its relative residual: success, or ill-conditioned above
// RiccatiOptions::residual_tol (X kept for inspection).
RiccatiResult with_residual_status(RiccatiResult res, const RiccatiOptions& options) {
  if (!(res.residual <= options.residual_tol)) {
    res.status = RiccatiStatus::kIllConditioned;
    res.message = "relative residual " + std::to_string(res.residual) + " above tolerance " +
                  std::to_string(options.residual_tol) + " (rcond of U1 " +
                  std::to_string(res.rcond) + ")";
    return res;
  }
  res.status = RiccatiStatus::kSuccess;
  return res;
}

// Verification of a refined X (user coordinates) with its evaluation ev, shared by the fast and
// the QZ paths: strict stability of the closed loop (on its poles, or certified without them
// when RiccatiOptions::diagnostics is off), the relative residual and the status.
RiccatiResult verify(const Problem& p, Matrix X, Evaluation ev, double rcond,
                     const RiccatiOptions& options) {
  const Kind kind = p.kind;
  const char* region = kind == Kind::kContinuous ? "imaginary axis" : "unit circle";
  RiccatiResult res;
  res.rcond = rcond;
  res.X = std::move(X);
  res.K = std::move(ev.K);
  res.residual = ev.residual;
  const bool certified =
      !options.diagnostics && !p.E && stability_certified(kind, res.X, ev.Ac, options.boundary_tol);
  if (certified) return with_residual_status(std::move(res), options);
  int einfo = 0;
  res.closed_loop_poles = closed_loop_poles(p, ev.Ac, &einfo);
  if (einfo != 0) {
    return fail(RiccatiStatus::kLapackFailure,
                "dgeev failed on the closed loop with info = " + std::to_string(einfo));
  }
  double cl_rho = 0.0;
  for (Index i = 0; i < res.closed_loop_poles.size(); ++i)
    cl_rho = std::max(cl_rho, std::abs(res.closed_loop_poles(i)));
  for (Index i = 0; i < res.closed_loop_poles.size(); ++i) {
    const Complex l = res.closed_loop_poles(i);
    if (!is_stable(kind, l)) {
      RiccatiResult f =
          fail(RiccatiStatus::kNotStabilizable,
               std::string("the computed X does not stabilize the closed loop "
                           "(pole at ") +
                   complex_string(l) + "): (A, B) not stabilizable or (Q, A) not detectable");
      f.rcond = res.rcond;
      f.residual = res.residual;
      return f;
    }
    if (on_boundary(kind, l, cl_rho, options.boundary_tol)) {
      RiccatiResult f = fail(RiccatiStatus::kEigenvaluesOnBoundary,
                             std::string("closed-loop pole ") + complex_string(l) +
                                 " lies on the " + region + " within tolerance");
      f.rcond = res.rcond;
      f.residual = res.residual;
      return f;
    }
  }
  return with_residual_status(std::move(res), options);
}

// Verification and refinement of a candidate X (user coordinates) of the QZ path: gain, Newton
// refinement by Bartels–Stewart in the scaled coordinates t, then verify().
RiccatiResult finish(const Problem& p, Matrix X, const Vector& tscale, double rcond,
                     const RiccatiOptions& options) {
  Evaluation ev = evaluate(p, X);
  if (!ev.gain_ok) return singular_gain_failure(p.kind);
  refine(
      p, options.newton_steps,
      [&](const Evaluation& e, Matrix& Delta) { return newton_correction(p, e, tscale, Delta); }, X,
      ev);
  return verify(p, std::move(X), std::move(ev), rcond, options);
}

// ---- Fast path: the standard (2n) Hamiltonian / symplectic form, no QZ --------------------
// With E = I and R normalized to the identity (R = LLᵀ well conditioned, see solve_are) the
// cross term is removed as usual, Â = A − B̄S̄ᵀ, Q̂ = Q − S̄S̄ᵀ, G = B̄B̄ᵀ, and
//   CARE: ÂᵀX + XÂ − XGX + Q̂ = 0,      DARE: X = Q̂ + ÂᵀX(I + GX)⁻¹Â.
// Both are solved by quadratically convergent iterations made of n×n or 2n×2n LU solves and
// products (level-3 work that Eigen vectorizes), instead of the O((2n)³) QZ iteration, whose
// unblocked LAPACK code dominates the cost for n ≤ 50. The result is only a candidate: it goes
// through the same verification and Newton refinement as the QZ solution and is accepted only
// when its relative residual is at most kFastAcceptResidual (solve_are); otherwise the QZ path
// runs from scratch. The iterations give up early (return false) when they do not converge.

// Accept the fast path's solution only at this relative residual (after refinement) or below.
// Measured on the CAREX/DAREX collections and the observer sweep (docs/riccati.md): where the
// fast path reaches it the QZ path reaches the same digits; the cases it misses (badly scaled,
// ill-conditioned) fall back.
constexpr double kFastAcceptResidual = 1e-14;
constexpr int kMaxFastIterations = 60;

struct StandardForm {
  Matrix A, G, Q;  // Â, G = B̄B̄ᵀ, Q̂
};

StandardForm standard_form(const Matrix& A, const Matrix& Bn, const Matrix& Q, const Matrix* Sn) {
  StandardForm f;
  f.G = Bn * Bn.transpose();
  if (Sn) {
    f.A = A - Bn * Sn->transpose();
    f.Q = Q - *Sn * Sn->transpose();
  } else {
    f.A = A;
    f.Q = Q;
  }
  f.Q = 0.5 * (f.Q + f.Q.transpose()).eval();
  return f;
}

// The scaled Newton iteration of the CARE sign function, recorded so that the Newton
// correction of its solution can replay it (sign_lyapunov_correction): the scalings c_k and
// the first block row [(Z_k⁻¹)₁₁ (Z_k⁻¹)₁₂] (n×2n) of every inverse.
struct SignIteration {
  std::vector<double> scale;
  std::vector<Matrix> inverse_top;
};

// X from sign(H) = S: S has eigenvalue −1 on the stable invariant subspace span[I; X], so
// (S + I)[I; X] = 0, i.e. [S12; S22 + I] X = −[S11 + I; S21] (2n×n, least squares by
// Householder QR, [6] eq. (4.2)).
bool solution_from_sign(const Matrix& S, Matrix& X) {
  const Index n = S.rows() / 2, N = 2 * n;
  Matrix M(N, n), rhs(N, n);
  M << S.topRightCorner(n, n), S.bottomRightCorner(n, n) + Matrix::Identity(n, n);
  rhs << S.topLeftCorner(n, n) + Matrix::Identity(n, n), S.bottomLeftCorner(n, n);
  X = M.householderQr().solve(-rhs);
  X = 0.5 * (X + X.transpose()).eval();
  return X.allFinite();
}

// CARE by the matrix sign function [6], [7]: Z₀ = H = [Â −G; −Q̂ −Âᵀ],
// Z_{k+1} = (Z_k/c_k + c_k Z_k⁻¹)/2 with the determinantal scaling c_k = |det Z_k|^{1/2n} of [7]
// while far from convergence (relative change above 1e-2), then c_k = 1. Stops when the
// relative change δ_k = ‖Z_{k+1} − Z_k‖/‖Z_{k+1}‖ reaches the rounding level τ = 10·2n·eps,
// stops decreasing below 1e-8, or, for an unscaled step, when the error it leaves is below τ:
// Z_{k+1} − S = ½ Z_k⁻¹ (Z_k − S)² [9] with ‖Z_k − S‖ ≈ ‖Z_{k+1} − Z_k‖ gives the estimate
// ½‖Z_k⁻¹‖‖Z_{k+1}‖δ_k² of the relative error of Z_{k+1} (the termination test of [9], which
// saves the last, confirming, inversion). Norms are entrywise 1-norms (submultiplicative).
// The inversions, the bulk of the work, are in-place Gauss–Jordan eliminations
// (gauss_jordan.h), which also give log |det Z_k|.
bool care_sign_function(const StandardForm& f, Matrix& X, SignIteration& record) {
  const Index n = f.A.rows(), N = 2 * n;
  const double tol = 10.0 * static_cast<double>(N) * kEps;
  Matrix Z(N, N), Zi(N, N), Zn(N, N);
  Z << f.A, -f.G, -f.Q, -f.A.transpose();
  detail::GaussJordanWorkspace ws;
  double prev = std::numeric_limits<double>::infinity();
  bool scale = true;
  for (int k = 0; k < kMaxFastIterations; ++k) {
    Zi = Z;
    double log_abs_det = 0.0;
    if (!detail::invert_gauss_jordan(Zi, ws, &log_abs_det)) return false;
    // |det Z|^{1/N} in logarithms (det over/underflows).
    const double c = scale ? std::exp(log_abs_det / static_cast<double>(N)) : 1.0;
    if (!(c > 0.0) || !std::isfinite(c)) return false;
    Zn = (0.5 / c) * Z + (0.5 * c) * Zi;
    const double zn_norm = Zn.lpNorm<1>();
    const double delta = (Zn - Z).lpNorm<1>() / zn_norm;
    if (!std::isfinite(delta)) return false;
    record.scale.push_back(c);
    record.inverse_top.push_back(Zi.topRows(n));
    Z.swap(Zn);
    const bool converged = delta <= tol || (delta < 1e-8 && delta >= prev) ||
                           (c == 1.0 && 0.5 * Zi.lpNorm<1>() * zn_norm * delta * delta <= tol);
    if (converged) return solution_from_sign(Z, X);
    if (delta < 1e-2) scale = false;  // near convergence the scaling only slows it down
    prev = delta;
  }
  return false;
}

// The Newton correction of the sign-function solution X: Acᵀ Δ + Δ Ac = −Res with
// Ac = Â − GX, solved by replaying the recorded iteration instead of a Schur form.
// With T = [I 0; X I], T⁻¹HT = [Ac −G; −Res(X) −Acᵀ] is block upper triangular up to the
// residual, so T⁻¹Z_kT is (up to it) the sign iteration of that matrix, whose (1,1) blocks P_k
// are the sign iteration of Ac with the same scalings (|det Z_k| = |det P_k|²). Hence
//   P_k⁻¹ = [I 0] Z_k⁻¹ [I; X] = (Z_k⁻¹)₁₁ + (Z_k⁻¹)₁₂ X.
// The Lyapunov equation is the (1,2) block of sign([Acᵀ R; 0 −Ac]) = [−I 2Δ; 0 I] [6], whose
// Newton iteration with the same P_k and c_k is
//   R₀ = Res,  R_{k+1} = (R_k/c_k + c_k P_k⁻ᵀ R_k P_k⁻¹)/2,  Δ = R_∞/2,
// three n×n products a step (P_k⁻¹ is formed at the current X, so that the step is a Newton
// step; the Z_k carry the error of the first X, which only slows the refinement down).
bool sign_lyapunov_correction(const SignIteration& record, const Matrix& X, const Matrix& Res,
                              Matrix& Delta) {
  const Index n = X.rows();
  Matrix R = Res, P(n, n), RP(n, n);
  for (std::size_t k = 0; k < record.scale.size(); ++k) {
    const double c = record.scale[k];
    const Matrix& top = record.inverse_top[k];
    P = top.leftCols(n);
    P.noalias() += top.rightCols(n) * X;
    RP.noalias() = R * P;
    R *= 0.5 / c;
    R.noalias() += (0.5 * c) * (P.transpose() * RP);
  }
  Delta = 0.25 * (R + R.transpose());
  return Delta.allFinite();
}

// DARE by the structure-preserving doubling algorithm [8]: A₀ = Â, G₀ = G, H₀ = Q̂,
//   W = I + G_k H_k,  A_{k+1} = A_k W⁻¹ A_k,  G_{k+1} = G_k + A_k W⁻¹ G_k A_kᵀ,
//   H_{k+1} = H_k + A_kᵀ H_k W⁻¹ A_k,
// with H_k → X quadratically (the error decays as ρ(Â − GX(I + GX)⁻¹Â)^{2^k}).
bool dare_doubling(const StandardForm& f, Matrix& X) {
  const Index n = f.A.rows();
  Matrix Ak = f.A, Gk = f.G, Hk = f.Q;
  Matrix W(n, n), V(n, 2 * n), rhs(n, 2 * n);
  double prev = std::numeric_limits<double>::infinity();
  for (int k = 0; k < kMaxFastIterations; ++k) {
    W.noalias() = Gk * Hk;
    W.diagonal().array() += 1.0;
    const Eigen::PartialPivLU<Matrix> lu(W);
    rhs << Ak, Gk;
    V = lu.solve(rhs);  // [W⁻¹A_k, W⁻¹G_k]
    if (!V.allFinite()) return false;
    const auto WA = V.leftCols(n);
    const auto WG = V.rightCols(n);
    Matrix Hn = Hk;
    Hn.noalias() += Ak.transpose() * (Hk * WA);
    Gk.noalias() += Ak * (WG * Ak.transpose());
    Gk = 0.5 * (Gk + Gk.transpose()).eval();
    Hn = 0.5 * (Hn + Hn.transpose()).eval();
    Ak = (Ak * WA).eval();
    const double delta = (Hn - Hk).lpNorm<1>() / Hn.lpNorm<1>();
    Hk = std::move(Hn);
    if (!std::isfinite(delta)) return false;
    if (delta <= static_cast<double>(n) * kEps || (delta < 1e-8 && delta >= prev)) {
      X = std::move(Hk);
      return X.allFinite();
    }
    prev = delta;
  }
  return false;
}

// Reciprocal 2-norm condition of U1 of the orthonormal basis [I; X](I + X²)^{-1/2} of the
// stable subspace: its singular values are (1 + λᵢ²)^{-1/2}, λᵢ the eigenvalues of X. The
// counterpart of the LU estimate of the QZ path.
double basis_rcond(const Matrix& X) {
  const Eigen::SelfAdjointEigenSolver<Matrix> es(X, Eigen::EigenvaluesOnly);
  if (es.info() != Eigen::Success) return 0.0;
  const double lmin = es.eigenvalues().cwiseAbs().minCoeff();
  const double lmax = es.eigenvalues().cwiseAbs().maxCoeff();
  return std::sqrt((1.0 + lmin * lmin) / (1.0 + lmax * lmax));
}

// The fast path (see above): a candidate X from the standard-form iteration, refined and
// verified; std::nullopt unless the result is a success with a relative residual of at most
// kFastAcceptResidual. The CARE candidate is refined first by the replayed Newton correction
// (sign_lyapunov_correction, products only); only if that leaves the residual above
// kFastAcceptResidual do Bartels–Stewart steps (a Schur form each) follow, as on the QZ path.
std::optional<RiccatiResult> solve_fast(const Problem& p, const StandardForm& f,
                                        const RiccatiOptions& options) {
  const Vector ones = Vector::Ones(p.n);
  Matrix X;
  if (p.kind == Kind::kDiscrete) {
    if (!dare_doubling(f, X)) return std::nullopt;
    RiccatiResult r = finish(p, std::move(X), ones, 0.0, options);
    if (!r.ok() || !(r.residual <= kFastAcceptResidual)) return std::nullopt;
    r.method = RiccatiMethod::kDoubling;
    if (options.diagnostics) r.rcond = basis_rcond(r.X);
    return r;
  }
  SignIteration record;
  if (!care_sign_function(f, X, record)) return std::nullopt;
  Evaluation ev = evaluate(p, X);
  if (!ev.gain_ok) return std::nullopt;
  refine(
      p, options.newton_steps,
      [&](const Evaluation& e, Matrix& Delta) {
        return sign_lyapunov_correction(record, X, e.residual_matrix, Delta);
      },
      X, ev);
  if (!(ev.residual <= kFastAcceptResidual)) {
    refine(
        p, options.newton_steps,
        [&](const Evaluation& e, Matrix& Delta) { return newton_correction(p, e, ones, Delta); }, X,
        ev);
  }
  if (!(ev.residual <= kFastAcceptResidual)) return std::nullopt;
  RiccatiResult r = verify(p, std::move(X), std::move(ev), 0.0, options);
  if (!r.ok()) return std::nullopt;
  r.method = RiccatiMethod::kSignFunction;
  if (options.diagnostics) r.rcond = basis_rcond(r.X);
  return r;
}

// ---- The QZ path: the steps of solve_are ------------------------------------------------

// ---- 1. Validation -------------------------------------------------------------------
// Shapes, finiteness and symmetry of the data and a nonsingular E; the problem in the user's
// coordinates.
Problem validated_problem(Kind kind, const Matrix& A, const Matrix& B, const Matrix& Q,
                          const Matrix& R, const std::optional<Matrix>& E,
                          const std::optional<Matrix>& S) {
  const Index n = require_square("A", A);
  POISE_THROW_UNLESS(
      n >= 1, "A: expected a non-empty square matrix, got " + shape_string(A.rows(), A.cols()));
  require_finite("A", A);
  if (B.rows() != n || B.cols() < 1) {
    throw InvalidArgument("B: expected " + std::to_string(n) + "×m with m ≥ 1, got " +
                          shape_string(B.rows(), B.cols()));
  }
  const Index m = B.cols();
  require_finite("B", B);
  require_symmetric_shape("Q", Q, n);
  require_symmetric_shape("R", R, m);
  if (E) {
    require_shape("E", *E, n, n);
    require_finite("E", *E);
    const auto lu = E->partialPivLu();
    const double rc = checked_rcond(lu);
    POISE_THROW_UNLESS(rc > kEps, "E: expected a nonsingular " + shape_string(n, n) +
                                      " matrix, got one with reciprocal condition " +
                                      std::to_string(rc));
  }
  if (S) {
    require_shape("S", *S, n, m);
    require_finite("S", *S);
  }
  return Problem{kind, n, m, &A, &B, &Q, &R, E ? &*E : nullptr, S ? &*S : nullptr};
}

// R = L Lᵀ. The continuous equation needs R > 0; the discrete one only R ≥ 0 (the extended
// pencil needs no R⁻¹, DAREX examples 1.3 and 1.4 have a singular R).
// Is R positive definite to working precision? Its Cholesky factorization llt_r succeeded
// and the diagonal d of L has (d_min/d_max)² > m·eps.
bool r_positive_definite(const Eigen::LLT<Matrix>& llt_r, Index m) {
  bool r_pd = llt_r.info() == Eigen::Success;
  if (r_pd) {
    const Vector d = llt_r.matrixL().toDenseMatrix().diagonal();
    const double dmax = d.cwiseAbs().maxCoeff(), dmin = d.cwiseAbs().minCoeff();
    r_pd = dmin > 0.0 && (dmin / dmax) * (dmin / dmax) > kEps * static_cast<double>(m);
  }
  return r_pd;
}

// An R that is not positive definite to working precision: the continuous equation fails
// (kSingularR; InvalidArgument unless R > 0), the discrete one goes on when R ≥ 0
// (InvalidArgument otherwise) and std::nullopt is returned.
std::optional<RiccatiResult> singular_r_failure(const Problem& p) {
  const Matrix& R = *p.R;
  const Index m = p.m;
  const Eigen::SelfAdjointEigenSolver<Matrix> es(R, Eigen::EigenvaluesOnly);
  const double emax = es.eigenvalues().cwiseAbs().maxCoeff();
  const double emin = es.eigenvalues().minCoeff();
  const bool psd = emin >= -std::sqrt(kEps) * emax;
  if (p.kind == Kind::kContinuous) {
    POISE_THROW_UNLESS(emin > 0.0, "R: expected " + shape_string(m, m) +
                                       " symmetric positive definite, got smallest "
                                       "eigenvalue " +
                                       std::to_string(emin));
    return fail(RiccatiStatus::kSingularR, "R is singular to working precision (eigenvalues from " +
                                               std::to_string(emin) + " to " +
                                               std::to_string(emax) + ")");
  }
  POISE_THROW_UNLESS(psd, "R: expected " + shape_string(m, m) +
                              " symmetric positive semidefinite, got smallest eigenvalue " +
                              std::to_string(emin));
  return std::nullopt;
}

// B, S, R as the pencil uses them: normalized, B̄ = B L⁻ᵀ, S̄ = S L⁻ᵀ, R̄ = I (R = L Lᵀ), or
// as given; S̄ = 0 without S.
struct Normalized {
  Matrix B, S, R;
};

// Normalized B, S, R (B̄ = B L⁻ᵀ, S̄ = S L⁻ᵀ, R̄ = I).
Normalized normalized(const Problem& p, const Eigen::LLT<Matrix>& llt_r, bool normalize) {
  const Index n = p.n, m = p.m;
  Normalized nd;
  if (normalize) {
    const auto L = llt_r.matrixL();
    nd.B = L.solve(p.B->transpose()).transpose();
    nd.S = p.S ? Matrix(L.solve(p.S->transpose()).transpose()) : Matrix::Zero(n, m);
    nd.R = Matrix::Identity(m, m);
  } else {
    nd.B = *p.B;
    nd.S = p.S ? *p.S : Matrix::Zero(n, m);
    nd.R = *p.R;
  }
  return nd;
}

// A pencil H − λJ.
struct Pencil {
  Matrix H, J;
};

// ---- 2. Extended pencil, [1] eq. (9) / [2] -------------------------------------------
//  continuous: H = [ A  0  B ; −Q −Aᵀ −S ; Sᵀ Bᵀ R ],  J = diag(E, Eᵀ, 0)
//  discrete:   H = [ A  0  B ; −Q  Eᵀ −S ; Sᵀ 0  R ],  J = [ E 0 0 ; 0 Aᵀ 0 ; 0 −Bᵀ 0 ]
// (with the normalized B̄, S̄, R̄).
Pencil extended_pencil(const Problem& p, const Normalized& nd) {
  const Index n = p.n, m = p.m;
  const Matrix& A = *p.A;
  const Matrix &Bn = nd.B, &Sn = nd.S, &Rn = nd.R;
  const Index N = 2 * n + m;
  Pencil pc;
  Matrix &H = pc.H, &J = pc.J;
  H = Matrix::Zero(N, N);
  J = Matrix::Zero(N, N);
  const Matrix Ed = p.E ? *p.E : Matrix::Identity(n, n);
  H.block(0, 0, n, n) = A;
  H.block(0, 2 * n, n, m) = Bn;
  H.block(n, 0, n, n) = -*p.Q;
  H.block(n, 2 * n, n, m) = -Sn;
  H.block(2 * n, 0, m, n) = Sn.transpose();
  H.block(2 * n, 2 * n, m, m) = Rn;
  J.block(0, 0, n, n) = Ed;
  if (p.kind == Kind::kContinuous) {
    H.block(n, n, n, n) = -A.transpose();
    H.block(2 * n, n, m, n) = Bn.transpose();
    J.block(n, n, n, n) = Ed.transpose();
  } else {
    H.block(n, n, n, n) = Ed.transpose();
    J.block(n, n, n, n) = A.transpose();
    J.block(2 * n, n, m, n) = -Bn.transpose();
  }
  return pc;
}

// ---- 3. Structure-preserving balancing [3] -------------------------------------------
// dgebal (scaling only) on M = |H| + |J| without its diagonal gives D with D⁻¹ M D
// balanced. To keep the Hamiltonian/symplectic structure, the state and costate scalings are
// tied: T = diag(2^s) with s = round((log2 d_costate − log2 d_state)/2), D = diag(T, T⁻¹, D_m),
// applied as H ← D H D⁻¹. Then X = T X̃ T (X̃ from the balanced pencil).
// pc is balanced in place and tscale (n, all ones on entry) receives the diagonal of T;
// both are left unchanged when dgebal fails.
void balance_pencil(Index n, Index m, Pencil& pc, Vector& tscale) {
  Matrix &H = pc.H, &J = pc.J;
  const Index N = 2 * n + m;
  Matrix M = H.cwiseAbs() + J.cwiseAbs();
  M.diagonal().setZero();
  const int Ni = static_cast<int>(N);
  int ilo = 0, ihi = 0, info = 0;
  Vector scale(N);
  dgebal_("S", &Ni, M.data(), &Ni, &ilo, &ihi, scale.data(), &info, 1);
  if (info == 0 && scale.allFinite() && (scale.array() > 0.0).all()) {
    Vector D(N);
    for (Index i = 0; i < n; ++i) {
      const double s = std::round((std::log2(scale(n + i)) - std::log2(scale(i))) / 2.0);
      D(i) = std::exp2(s);
      D(n + i) = std::exp2(-s);
      tscale(i) = D(i);
    }
    for (Index i = 0; i < m; ++i) D(2 * n + i) = scale(2 * n + i);
    if ((D.array() != 1.0).any()) {
      for (Index j = 0; j < N; ++j)
        for (Index i = 0; i < N; ++i) {
          const double f = D(i) / D(j);
          H(i, j) *= f;
          J(i, j) *= f;
        }
    }
  }
}

// ---- 4. QR compression of the last m columns -----------------------------------------
// With Qc the orthogonal factor of H(:, 2n:), the last 2n rows of Qcᵀ [H J](:, 0:2n) are a
// 2n×2n pencil with the same finite deflating subspaces (the m columns of the input are
// eliminated without forming R⁻¹).
Pencil compressed_pencil(const Pencil& pc, Index n, Index m) {
  const Matrix &H = pc.H, &J = pc.J;
  const Eigen::HouseholderQR<Matrix> qr(H.rightCols(m));
  Pencil c;
  c.H = (qr.householderQ().adjoint() * H.leftCols(2 * n)).bottomRows(2 * n);
  c.J = (qr.householderQ().adjoint() * J.leftCols(2 * n)).bottomRows(2 * n);
  return c;
}

// The ordered generalized Schur form of a 2n×2n pencil (dgges): λ_i = (αr_i + iαi_i)/β_i,
// sdim selected (stable) eigenvalues first, Z the right deflating basis.
struct OrderedQz {
  int info = 0, sdim = 0;
  Vector alphar, alphai, beta;
  Matrix Z;
};

// ---- 5. Ordered QZ -------------------------------------------------------------------
// pc (Hc, Jc) is overwritten by the generalized Schur form.
OrderedQz ordered_qz(Kind kind, Pencil& pc) {
  Matrix &Hc = pc.H, &Jc = pc.J;
  const int n2 = static_cast<int>(Hc.rows());
  OrderedQz qz;
  int &sdim = qz.sdim, &info = qz.info;
  int lwork = -1, one = 1;
  qz.alphar.resize(n2);
  qz.alphai.resize(n2);
  qz.beta.resize(n2);
  qz.Z.resize(n2, n2);
  Vector &alphar = qz.alphar, &alphai = qz.alphai, &beta = qz.beta;
  Matrix& Z = qz.Z;
  std::vector<int> bwork(n2);
  double wq = 0.0, dummy = 0.0;
  const poise_lapack_selctg sel =
      kind == Kind::kContinuous ? &select_left_half : &select_inside_unit_circle;
  dgges_("N", "V", "S", sel, &n2, Hc.data(), &n2, Jc.data(), &n2, &sdim, alphar.data(),
         alphai.data(), beta.data(), &dummy, &one, Z.data(), &n2, &wq, &lwork, bwork.data(), &info,
         1, 1, 1);
  lwork = std::max(static_cast<int>(wq), 8 * n2 + 16);
  std::vector<double> work(lwork);
  dgges_("N", "V", "S", sel, &n2, Hc.data(), &n2, Jc.data(), &n2, &sdim, alphar.data(),
         alphai.data(), beta.data(), &dummy, &one, Z.data(), &n2, work.data(), &lwork, bwork.data(),
         &info, 1, 1, 1);
  return qz;
}

// The failures the ordered QZ decides (dgges failed, eigenvalues on the stability boundary,
// fewer than n stable ones), or std::nullopt.
std::optional<RiccatiResult> qz_failure(const Problem& p, const OrderedQz& qz,
                                        double boundary_tol) {
  const Kind kind = p.kind;
  const Index n = p.n;
  const int n2 = static_cast<int>(2 * n);
  const int info = qz.info, sdim = qz.sdim;
  const Vector &alphar = qz.alphar, &alphai = qz.alphai, &beta = qz.beta;
  if (info != 0 && info != n2 + 2) {
    return fail(RiccatiStatus::kLapackFailure,
                "dgges failed with info = " + std::to_string(info) +
                    (info == n2 + 3 ? " (reordering failed: eigenvalues too close to separate)"
                                    : " (QZ iteration did not converge)"));
  }
  // Eigenvalues of the pencil; the boundary test is relative to the spectral scale ρ.
  std::vector<Complex> lambda;
  double rho = 0.0;
  for (int i = 0; i < n2; ++i) {
    if (beta(i) > 0.0) {
      lambda.emplace_back(alphar(i) / beta(i), alphai(i) / beta(i));
      rho = std::max(rho, std::abs(lambda.back()));
    }
  }
  Index n_boundary = 0;
  Complex worst{};
  for (const Complex& l : lambda)
    if (on_boundary(kind, l, rho, boundary_tol)) {
      ++n_boundary;
      worst = l;
    }
  const char* region = kind == Kind::kContinuous ? "imaginary axis" : "unit circle";
  if (n_boundary > 0) {
    return fail(RiccatiStatus::kEigenvaluesOnBoundary,
                std::to_string(n_boundary) + " eigenvalue(s) of the " +
                    (kind == Kind::kContinuous ? "Hamiltonian" : "symplectic") + " pencil on the " +
                    region + " (e.g. " + complex_string(worst) + "): no stabilizing solution");
  }
  if (info == n2 + 2 || sdim != n) {
    return fail(RiccatiStatus::kNotStabilizable,
                "found " + std::to_string(sdim) + " stable eigenvalues of the pencil, need " +
                    std::to_string(n) + ": (A, B) not stabilizable or (Q, A) not detectable");
  }
  return std::nullopt;
}

// ---- 6. X E = U2 U1⁻¹ ----------------------------------------------------------------
// Balanced basis [Z1; Z2]; unbalanced U1 = T⁻¹ Z1, U2 = T Z2. Without E:
// X = T (Z2 Z1⁻¹) T. With E: X = U2 (E U1)⁻¹ = T Z2 (E T⁻¹ Z1)⁻¹.
// Sets X and the reciprocal condition rcond of the basis solved with, or returns the
// failure (kSingularU1).
std::optional<RiccatiResult> stable_solution(const Problem& p, const Matrix& Z,
                                             const Vector& tscale, Matrix& X, double& rcond) {
  const Index n = p.n;
  const Matrix Z1 = Z.topLeftCorner(n, n);
  const Matrix Z2 = Z.bottomLeftCorner(n, n);
  Matrix W = Z1;
  if (p.E) W = *p.E * (tscale.cwiseInverse().asDiagonal() * Z1);
  const Eigen::PartialPivLU<Matrix> lu(W.transpose());
  rcond = checked_rcond(lu);
  if (!(rcond > kEps)) {
    RiccatiResult f = fail(RiccatiStatus::kSingularU1,
                           "the basis U1 of the stable deflating subspace is singular "
                           "(rcond " +
                               std::to_string(rcond) +
                               "): (A, B) is not stabilizable or the solution is unbounded");
    f.rcond = rcond;
    return f;
  }
  X = lu.solve(Z2.transpose()).transpose();  // X̃ = Z2 W⁻¹
  X = tscale.asDiagonal() * X;               // T Z2 W⁻¹
  if (!p.E) X = X * tscale.asDiagonal();     // T Z2 Z1⁻¹ T
  X = 0.5 * (X + X.transpose()).eval();
  if (!X.allFinite()) {
    return fail(RiccatiStatus::kSingularU1, "X has non-finite entries: U1 numerically singular");
  }
  return std::nullopt;
}

RiccatiResult solve_are(Kind kind, const Matrix& A, const Matrix& B, const Matrix& Q,
                        const Matrix& R, const std::optional<Matrix>& E,
                        const std::optional<Matrix>& S, const RiccatiOptions& options) {
  options.validate();
  // ---- 1. Validation (validated_problem) ------------------------------------------------
  const Problem p = validated_problem(kind, A, B, Q, R, E, S);

  // R = L Lᵀ; R > 0 for the continuous equation, R ≥ 0 for the discrete one
  // (r_positive_definite, singular_r_failure).
  const Eigen::LLT<Matrix> llt_r(R);
  const bool r_pd = r_positive_definite(llt_r, p.m);
  if (!r_pd) {
    if (std::optional<RiccatiResult> f = singular_r_failure(p)) return std::move(*f);
  }

  // Normalized B, S, R (B̄ = B L⁻ᵀ, S̄ = S L⁻ᵀ, R̄ = I).
  const bool normalize = options.normalize_r && r_pd;
  const Normalized nd = normalized(p, llt_r, normalize);

  // ---- 1b. Fast path (standard form, no QZ) ---------------------------------------------
  // Only with E = I and a normalized, well-conditioned R (then G = B̄B̄ᵀ holds R⁻¹ exactly);
  // accepted only when the verified, refined solution has a relative residual of at most
  // kFastAcceptResidual. Everything else (failure to converge, poor residual, instability, the
  // failure statuses) is decided by the QZ path below.
  if (options.fast_path && !E && normalize) {
    const StandardForm f = standard_form(A, nd.B, Q, S ? &nd.S : nullptr);
    if (std::optional<RiccatiResult> r = solve_fast(p, f, options)) return std::move(*r);
  }

  // ---- 2. Extended pencil H − λJ, [1] eq. (9) / [2] (extended_pencil) -------------------
  Pencil pencil = extended_pencil(p, nd);

  // ---- 3. Structure-preserving balancing [3] (balance_pencil): X = T X̃ T ---------------
  Vector tscale = Vector::Ones(p.n);
  if (options.balance) balance_pencil(p.n, p.m, pencil, tscale);

  // ---- 4. QR compression of the last m columns (compressed_pencil) ----------------------
  Pencil compressed = compressed_pencil(pencil, p.n, p.m);

  // ---- 5. Ordered QZ (ordered_qz, qz_failure) -------------------------------------------
  const OrderedQz qz = ordered_qz(kind, compressed);
  if (std::optional<RiccatiResult> f = qz_failure(p, qz, options.boundary_tol)) {
    return std::move(*f);
  }

  // ---- 6. X E = U2 U1⁻¹ (stable_solution) -----------------------------------------------
  Matrix X;
  double rcond = 0.0;
  if (std::optional<RiccatiResult> f = stable_solution(p, qz.Z, tscale, X, rcond)) {
    return std::move(*f);
  }

  // ---- 7. Verification and refinement --------------------------------------------------
  RiccatiResult out = finish(p, std::move(X), tscale, rcond, options);
  out.method = RiccatiMethod::kSchurQz;
  return out;
}

// X of a result that succeeded (throw_unless_ok otherwise).
Matrix solution_or_throw(RiccatiResult&& r, const char* what) {
  throw_unless_ok(r, what);
  return std::move(r.X);
}

}  // namespace

void throw_unless_ok(const RiccatiResult& result, const char* what) {
  if (result.ok()) return;
  const std::string msg =
      std::string(what) + ": " + to_string(result.status) + ": " + result.message;
  if (result.status == RiccatiStatus::kNotStabilizable) throw NotStabilizableError(msg);
  throw RiccatiError(msg);
}

RiccatiResult solve_care(const Matrix& A, const Matrix& B, const Matrix& Q, const Matrix& R,
                         const std::optional<Matrix>& E, const std::optional<Matrix>& S,
                         const RiccatiOptions& options) {
  return solve_are(Kind::kContinuous, A, B, Q, R, E, S, options);
}

RiccatiResult solve_dare(const Matrix& A, const Matrix& B, const Matrix& Q, const Matrix& R,
                         const std::optional<Matrix>& E, const std::optional<Matrix>& S,
                         const RiccatiOptions& options) {
  return solve_are(Kind::kDiscrete, A, B, Q, R, E, S, options);
}

// The X-only wrappers need no diagnostics (RiccatiOptions::diagnostics).
Matrix solve_continuous_are(const Matrix& A, const Matrix& B, const Matrix& Q, const Matrix& R,
                            const std::optional<Matrix>& E, const std::optional<Matrix>& S) {
  RiccatiOptions options;
  options.diagnostics = false;
  return solution_or_throw(solve_care(A, B, Q, R, E, S, options), "solve_continuous_are");
}

Matrix solve_discrete_are(const Matrix& A, const Matrix& B, const Matrix& Q, const Matrix& R,
                          const std::optional<Matrix>& E, const std::optional<Matrix>& S) {
  RiccatiOptions options;
  options.diagnostics = false;
  return solution_or_throw(solve_dare(A, B, Q, R, E, S, options), "solve_discrete_are");
}

}  // namespace poise
