// Properties of solve_care / solve_dare: residual and stabilizing closed loop on random
// problems, the generalized forms against the explicitly transformed problem, bad input,
// unstabilizable data, the throwing wrappers.
#include "poise/linalg/riccati.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <random>
#include <string>

#include "test_util.h"

namespace poise {
namespace {

using test::care_residual;
using test::dare_residual;
using test::randn;
using test::random_spd;

struct Sizes {
  Index n, m, p;  // states, inputs, rank of Q
};

class RandomCare : public ::testing::TestWithParam<Sizes> {};

TEST_P(RandomCare, StabilizingWithSmallResidual) {
  const auto [n, m, p] = GetParam();
  for (unsigned seed = 1; seed <= 5; ++seed) {
    std::mt19937 gen(1000 * static_cast<unsigned>(n) + seed);
    const Matrix A = randn(n, n, gen);
    const Matrix B = randn(n, m, gen);
    const Matrix C = randn(p, n, gen);
    const Matrix Q = C.transpose() * C;
    const Matrix R = random_spd(m, gen, 100.0);
    const RiccatiResult r = solve_care(A, B, Q, R);
    ASSERT_TRUE(r.ok()) << "n=" << n << " seed=" << seed << ": " << r.message;
    EXPECT_LT(care_residual(A, B, Q, R, r.X), 1e-13) << "n=" << n << " seed=" << seed;
    EXPECT_LT(r.residual, 1e-13);
    EXPECT_LT(test::max_real(test::eig(A - B * r.K)), 0.0);
    EXPECT_LT(test::max_real(r.closed_loop_poles), 0.0);
    EXPECT_NEAR((r.X - r.X.transpose()).norm(), 0.0, 0.0);
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Matrix>(r.X).eigenvalues().minCoeff(),
              -1e-10 * r.X.norm());  // Q ≥ 0 ⇒ X ≥ 0
    EXPECT_LT((r.K - R.llt().solve(B.transpose() * r.X)).norm(), 1e-12 * r.K.norm());
    EXPECT_GT(r.rcond, 1e-8);
  }
}

INSTANTIATE_TEST_SUITE_P(Sizes, RandomCare,
                         ::testing::Values(Sizes{1, 1, 1}, Sizes{2, 1, 1}, Sizes{5, 2, 5},
                                           Sizes{10, 2, 3}, Sizes{30, 6, 30}, Sizes{60, 12, 20}));

class RandomDare : public ::testing::TestWithParam<Sizes> {};

TEST_P(RandomDare, StabilizingWithSmallResidual) {
  const auto [n, m, p] = GetParam();
  for (unsigned seed = 1; seed <= 5; ++seed) {
    std::mt19937 gen(2000 * static_cast<unsigned>(n) + seed);
    // Spectral radius about 1.3: some unstable modes to stabilize.
    Matrix A = randn(n, n, gen);
    A *= 1.3 / test::max_abs(test::eig(A));
    const Matrix B = randn(n, m, gen);
    const Matrix C = randn(p, n, gen);
    const Matrix Q = C.transpose() * C;
    const Matrix R = random_spd(m, gen, 100.0);
    const RiccatiResult r = solve_dare(A, B, Q, R);
    ASSERT_TRUE(r.ok()) << "n=" << n << " seed=" << seed << ": " << r.message;
    EXPECT_LT(dare_residual(A, B, Q, R, r.X), 1e-13) << "n=" << n << " seed=" << seed;
    EXPECT_LT(test::max_abs(test::eig(A - B * r.K)), 1.0);
    EXPECT_LT(test::max_abs(r.closed_loop_poles), 1.0);
    const Matrix W = R + B.transpose() * r.X * B;
    EXPECT_LT((r.K - W.llt().solve(B.transpose() * r.X * A)).norm(), 1e-12 * r.K.norm());
  }
}

INSTANTIATE_TEST_SUITE_P(Sizes, RandomDare,
                         ::testing::Values(Sizes{1, 1, 1}, Sizes{2, 1, 1}, Sizes{5, 2, 5},
                                           Sizes{10, 2, 3}, Sizes{30, 6, 30}, Sizes{60, 12, 20}));

// The fast standard-form path (sign function / doubling) and the QZ path give the same X on
// random well-conditioned problems, with and without a cross term; the fast path is taken there,
// and fast_path = false forces QZ.
TEST(FastPath, AgreesWithQzOnRandomProblems) {
  for (const bool discrete : {false, true})
    for (const bool cross : {false, true})
      for (const Index n : {Index(3), Index(10), Index(25)}) {
        std::mt19937 gen(77 + static_cast<unsigned>(n) + (discrete ? 1000u : 0u));
        const Index m = std::max<Index>(1, n / 5);
        Matrix A = randn(n, n, gen);
        if (discrete) A *= 1.2 / test::max_abs(test::eig(A));
        const Matrix B = randn(n, m, gen);
        const Matrix C = randn(n, n, gen);
        const Matrix Q = C.transpose() * C + Matrix::Identity(n, n);
        const Matrix R = random_spd(m, gen, 10.0);
        // A small cross term keeps [Q S; Sᵀ R] positive definite.
        const std::optional<Matrix> S =
            cross ? std::optional<Matrix>(0.1 * randn(n, m, gen)) : std::nullopt;
        RiccatiOptions qz;
        qz.fast_path = false;
        const RiccatiResult f = discrete ? solve_dare(A, B, Q, R, std::nullopt, S)
                                         : solve_care(A, B, Q, R, std::nullopt, S);
        const RiccatiResult z = discrete ? solve_dare(A, B, Q, R, std::nullopt, S, qz)
                                         : solve_care(A, B, Q, R, std::nullopt, S, qz);
        const std::string what = std::string(discrete ? "DARE" : "CARE") +
                                 (cross ? " with S" : "") + " n=" + std::to_string(n);
        ASSERT_TRUE(f.ok() && z.ok()) << what << ": " << f.message << " / " << z.message;
        EXPECT_EQ(f.method, discrete ? RiccatiMethod::kDoubling : RiccatiMethod::kSignFunction)
            << what;
        EXPECT_EQ(z.method, RiccatiMethod::kSchurQz) << what;
        EXPECT_LT((f.X - z.X).norm(), 1e-12 * z.X.norm()) << what;
        EXPECT_LT((f.K - z.K).norm(), 1e-11 * z.K.norm()) << what;
        EXPECT_LE(f.residual, 1e-14) << what;
        EXPECT_GT(f.rcond, 0.0) << what;
      }
}

// RiccatiOptions::diagnostics = false (the X-only wrappers) gives the same X, status and
// residual. The closed loop is then certified stable without its poles where the Lyapunov /
// Stein inequality holds with margin (Q > 0), and its poles are still computed where it cannot
// hold (Q of rank one: −(AcᵀX + XAc) = Q + KᵀRK, resp. X − AcᵀXAc, has rank ≤ 1 + m < n).
TEST(Diagnostics, OffGivesTheSameSolutionAndStatus) {
  RiccatiOptions off;
  off.diagnostics = false;
  for (const bool discrete : {false, true})
    for (const Index n : {Index(3), Index(20)})
      for (const bool q_full : {true, false}) {
        std::mt19937 gen(500 + static_cast<unsigned>(n) + (discrete ? 100u : 0u));
        const Index m = std::max<Index>(1, n / 5);
        Matrix A = randn(n, n, gen);
        if (discrete) A *= 1.2 / test::max_abs(test::eig(A));
        const Matrix B = randn(n, m, gen);
        const Matrix c = randn(n, 1, gen);
        const Matrix Q = q_full ? Matrix(Matrix::Identity(n, n)) : Matrix(c * c.transpose());
        const Matrix R = Matrix::Identity(m, m);
        const RiccatiResult on = discrete ? solve_dare(A, B, Q, R) : solve_care(A, B, Q, R);
        const RiccatiResult r = discrete ? solve_dare(A, B, Q, R, std::nullopt, std::nullopt, off)
                                         : solve_care(A, B, Q, R, std::nullopt, std::nullopt, off);
        const std::string what = std::string(discrete ? "DARE" : "CARE") +
                                 " n=" + std::to_string(n) + (q_full ? " Q=I" : " Q=ccᵀ");
        ASSERT_TRUE(on.ok() && r.ok()) << what << ": " << on.message << " / " << r.message;
        EXPECT_EQ(r.X, on.X) << what;
        EXPECT_EQ(r.K, on.K) << what;
        EXPECT_EQ(r.residual, on.residual) << what;
        EXPECT_EQ(r.method, on.method) << what;
        EXPECT_EQ(on.closed_loop_poles.size(), n) << what;
        EXPECT_EQ(r.closed_loop_poles.size(), q_full ? 0 : n) << what;
        if (r.method != RiccatiMethod::kSchurQz) {
          EXPECT_EQ(r.rcond, 0.0) << what;
        }
        const Matrix X =
            discrete ? solve_discrete_are(A, B, Q, R) : solve_continuous_are(A, B, Q, R);
        EXPECT_EQ(X, on.X) << what;
      }
}

// The failure statuses do not depend on the diagnostics.
TEST(Diagnostics, OffGivesTheSameFailures) {
  RiccatiOptions off;
  off.diagnostics = false;
  const Matrix I1 = Matrix::Identity(1, 1), I2 = Matrix::Identity(2, 2);
  Matrix B(2, 1);
  B << 0, 1;
  struct Case {
    bool discrete;
    Matrix A, Q;
  };
  Matrix osc = Matrix::Zero(3, 3), b3 = Matrix::Zero(3, 1), q3 = Matrix::Zero(3, 3);
  osc(0, 1) = 1;
  osc(1, 0) = -1;
  osc(2, 2) = -1;
  b3(2, 0) = 1;
  q3(2, 2) = 1;
  const Matrix unstable_unreachable{{1.0, 0.0}, {0.0, -1.0}};
  const Matrix integrator{{0.0, 0.0}, {0.0, -1.0}};
  const Matrix d_unstable{{2.0, 0.0}, {0.0, 0.5}};
  const Matrix d_circle{{1.0, 0.0}, {0.0, 0.5}};
  for (const Case& c : {Case{false, unstable_unreachable, I2}, Case{false, integrator, I2},
                        Case{true, d_unstable, I2}, Case{true, d_circle, I2}}) {
    const RiccatiResult on = c.discrete ? solve_dare(c.A, B, c.Q, I1) : solve_care(c.A, B, c.Q, I1);
    const RiccatiResult r = c.discrete
                                ? solve_dare(c.A, B, c.Q, I1, std::nullopt, std::nullopt, off)
                                : solve_care(c.A, B, c.Q, I1, std::nullopt, std::nullopt, off);
    EXPECT_FALSE(on.ok());
    EXPECT_EQ(r.status, on.status) << r.message << " / " << on.message;
    EXPECT_EQ(r.X.size(), 0);
  }
  const RiccatiResult on = solve_care(osc, b3, q3, I1);
  const RiccatiResult r = solve_care(osc, b3, q3, I1, std::nullopt, std::nullopt, off);
  EXPECT_EQ(on.status, RiccatiStatus::kEigenvaluesOnBoundary);
  EXPECT_EQ(r.status, on.status);
}

TEST(Care, ScalarClosedForm) {
  // a = b = q = r = 1: 2x − x² + 1 = 0, stabilizing root x = 1 + √2, K = x, pole 1 − x = −√2.
  const Matrix one = Matrix::Ones(1, 1);
  const RiccatiResult r = solve_care(one, one, one, one);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_NEAR(r.X(0, 0), 1.0 + std::sqrt(2.0), 4e-16 * r.X(0, 0));
  EXPECT_NEAR(r.closed_loop_poles(0).real(), -std::sqrt(2.0), 1e-15);
}

TEST(Dare, ScalarClosedForm) {
  // a = 2, b = q = r = 1: x² − 4x − 1 = 0, stabilizing root x = 2 + √5.
  const Matrix one = Matrix::Ones(1, 1);
  const RiccatiResult r = solve_dare(2.0 * one, one, one, one);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_NEAR(r.X(0, 0), 2.0 + std::sqrt(5.0), 4e-16 * r.X(0, 0));
  EXPECT_LT(std::abs(r.closed_loop_poles(0)), 1.0);
}

TEST(Care, GeneralizedEMatchesTransformedProblem) {
  // AᵀXE + EᵀXA − EᵀXBR⁻¹BᵀXE + Q = 0 is the standard CARE of (E⁻¹A, E⁻¹B) in Y = EᵀXE.
  for (unsigned seed = 1; seed <= 5; ++seed) {
    std::mt19937 gen(seed);
    const Index n = 6, m = 2;
    const Matrix A = randn(n, n, gen), B = randn(n, m, gen);
    const Matrix E = Matrix::Identity(n, n) + 0.3 * randn(n, n, gen);
    const Matrix Q = random_spd(n, gen), R = random_spd(m, gen);
    const RiccatiResult r = solve_care(A, B, Q, R, E);
    ASSERT_TRUE(r.ok()) << r.message;
    EXPECT_LT(care_residual(A, B, Q, R, r.X, E), 1e-13);
    const auto lu = E.partialPivLu();
    const RiccatiResult t = solve_care(lu.solve(A), lu.solve(B), Q, R);
    ASSERT_TRUE(t.ok());
    const Matrix Y = E.transpose() * r.X * E;
    EXPECT_LT(test::forward_error(Y, t.X), 1e-12) << "seed " << seed;
    EXPECT_LT(test::max_real(test::eig(lu.solve(A - B * r.K))), 0.0);
    EXPECT_LT((r.K - R.llt().solve(B.transpose() * r.X * E)).norm(), 1e-11 * r.K.norm());
  }
}

TEST(Care, CrossTermMatchesTransformedProblem) {
  // With S: the CARE of (A − BR⁻¹Sᵀ, B, Q − SR⁻¹Sᵀ, R) has the same X.
  for (unsigned seed = 1; seed <= 5; ++seed) {
    std::mt19937 gen(10 + seed);
    const Index n = 5, m = 2;
    const Matrix A = randn(n, n, gen), B = randn(n, m, gen);
    const Matrix R = random_spd(m, gen);
    const Matrix S = 0.3 * randn(n, m, gen);
    const Matrix Q = random_spd(n, gen) + S * R.llt().solve(S.transpose());
    const RiccatiResult r = solve_care(A, B, Q, R, std::nullopt, S);
    ASSERT_TRUE(r.ok()) << r.message;
    EXPECT_LT(care_residual(A, B, Q, R, r.X, std::nullopt, S), 1e-13);
    const Matrix RiSt = R.llt().solve(S.transpose());
    Matrix Qt = Q - S * RiSt;
    Qt = 0.5 * (Qt + Qt.transpose()).eval();
    const RiccatiResult t = solve_care(A - B * RiSt, B, Qt, R);
    ASSERT_TRUE(t.ok());
    // Two backward-stable solutions (residuals below 1e-13) of the same problem in two forms:
    // they agree to about cond·eps. Measured: 1e-13 in the release build, 3.6e-12 (seed 3) in
    // the -O1 sanitizer build, whose rounding differs.
    EXPECT_LT(test::forward_error(r.X, t.X), 1e-11) << "seed " << seed;
    EXPECT_LT((r.K - R.llt().solve(B.transpose() * r.X + S.transpose())).norm(),
              1e-12 * r.K.norm());
  }
}

TEST(Care, GeneralizedEAndCrossTerm) {
  std::mt19937 gen(77);
  const Index n = 7, m = 3;
  const Matrix A = randn(n, n, gen), B = randn(n, m, gen);
  const Matrix E = Matrix::Identity(n, n) + 0.2 * randn(n, n, gen);
  const Matrix R = random_spd(m, gen);
  const Matrix S = 0.2 * randn(n, m, gen);
  const Matrix Q = random_spd(n, gen) + S * R.llt().solve(S.transpose());
  const RiccatiResult r = solve_care(A, B, Q, R, E, S);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_LT(care_residual(A, B, Q, R, r.X, E, S), 1e-13);
  // Transformed: S removed, then E removed.
  const Matrix RiSt = R.llt().solve(S.transpose());
  Matrix Qt = Q - S * RiSt;
  Qt = 0.5 * (Qt + Qt.transpose()).eval();
  const auto lu = E.partialPivLu();
  const RiccatiResult t = solve_care(lu.solve(A - B * RiSt), lu.solve(B), Qt, R);
  ASSERT_TRUE(t.ok());
  EXPECT_LT(test::forward_error(E.transpose() * r.X * E, t.X), 1e-12);
}

TEST(Dare, GeneralizedEMatchesTransformedProblem) {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    std::mt19937 gen(100 + seed);
    const Index n = 6, m = 2;
    const Matrix A = randn(n, n, gen), B = randn(n, m, gen);
    const Matrix E = Matrix::Identity(n, n) * 3.0 + 0.3 * randn(n, n, gen);
    const Matrix Q = random_spd(n, gen), R = random_spd(m, gen);
    const RiccatiResult r = solve_dare(A, B, Q, R, E);
    ASSERT_TRUE(r.ok()) << r.message;
    EXPECT_LT(dare_residual(A, B, Q, R, r.X, E), 1e-13);
    const auto lu = E.partialPivLu();
    const RiccatiResult t = solve_dare(lu.solve(A), lu.solve(B), Q, R);
    ASSERT_TRUE(t.ok());
    EXPECT_LT(test::forward_error(E.transpose() * r.X * E, t.X), 1e-12) << "seed " << seed;
    EXPECT_LT(test::max_abs(test::eig(lu.solve(A - B * r.K))), 1.0);
  }
}

TEST(Dare, CrossTermMatchesTransformedProblem) {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    std::mt19937 gen(200 + seed);
    const Index n = 5, m = 2;
    const Matrix A = randn(n, n, gen), B = randn(n, m, gen);
    const Matrix R = random_spd(m, gen);
    const Matrix S = 0.3 * randn(n, m, gen);
    const Matrix Q = random_spd(n, gen) + S * R.llt().solve(S.transpose());
    const RiccatiResult r = solve_dare(A, B, Q, R, std::nullopt, S);
    ASSERT_TRUE(r.ok()) << r.message;
    EXPECT_LT(dare_residual(A, B, Q, R, r.X, std::nullopt, S), 1e-13);
    const Matrix RiSt = R.llt().solve(S.transpose());
    Matrix Qt = Q - S * RiSt;
    Qt = 0.5 * (Qt + Qt.transpose()).eval();
    const RiccatiResult t = solve_dare(A - B * RiSt, B, Qt, R);
    ASSERT_TRUE(t.ok());
    // Two backward-stable solutions (residuals below 1e-13) of the same problem in two forms:
    // they agree to about cond·eps. Measured: 1e-13 in the release build, 3.6e-12 (seed 3) in
    // the -O1 sanitizer build, whose rounding differs.
    EXPECT_LT(test::forward_error(r.X, t.X), 1e-11) << "seed " << seed;
    const Matrix W = R + B.transpose() * r.X * B;
    EXPECT_LT((r.K - W.llt().solve(B.transpose() * r.X * A + S.transpose())).norm(),
              1e-12 * r.K.norm());
  }
}

TEST(Care, BadlyScaledRIsSolvedAsGiven) {
  // (A, √α B, Q, α R) has the same X as (A, B, Q, R) for every α > 0; α = 1e-22 is this
  // project's observer regime.
  std::mt19937 gen(5);
  const Index n = 8, m = 2;
  const Matrix A = randn(n, n, gen), B = randn(n, m, gen);
  const Matrix Q = random_spd(n, gen), R = random_spd(m, gen);
  const RiccatiResult ref = solve_care(A, B, Q, R);
  ASSERT_TRUE(ref.ok());
  for (double alpha : {1e-12, 1e-22, 1e-30, 1e12}) {
    const RiccatiResult r = solve_care(A, std::sqrt(alpha) * B, Q, alpha * R);
    ASSERT_TRUE(r.ok()) << alpha << ": " << r.message;
    EXPECT_LT(test::forward_error(r.X, ref.X), 1e-12) << alpha;
    const RiccatiResult d = solve_dare(A * 0.5, std::sqrt(alpha) * B, Q, alpha * R);
    const RiccatiResult dref = solve_dare(A * 0.5, B, Q, R);
    ASSERT_TRUE(d.ok() && dref.ok()) << alpha << ": " << d.message;
    EXPECT_LT(test::forward_error(d.X, dref.X), 1e-12) << alpha;
  }
}

TEST(Care, OptionsWithoutBalancingOrNormalization) {
  std::mt19937 gen(9);
  const Index n = 6, m = 2;
  const Matrix A = randn(n, n, gen), B = randn(n, m, gen);
  const Matrix Q = random_spd(n, gen), R = random_spd(m, gen);
  const RiccatiResult ref = solve_care(A, B, Q, R);
  RiccatiOptions o;
  o.balance = false;
  o.normalize_r = false;
  o.newton_steps = 0;
  const RiccatiResult r = solve_care(A, B, Q, R, std::nullopt, std::nullopt, o);
  ASSERT_TRUE(r.ok() && ref.ok());
  EXPECT_LT(test::forward_error(r.X, ref.X), 1e-12);
  o.newton_steps = -1;
  EXPECT_THROW(solve_care(A, B, Q, R, std::nullopt, std::nullopt, o), InvalidArgument);
}

// ---- Failures ------------------------------------------------------------------------------

TEST(Care, UnstabilizablePairFailsWithoutX) {
  // Mode at +1 not reachable from B: no stabilizing solution exists.
  Matrix A(2, 2), B(2, 1);
  A << 1, 0, 0, -1;
  B << 0, 1;
  const Matrix Q = Matrix::Identity(2, 2), R = Matrix::Identity(1, 1);
  const RiccatiResult r = solve_care(A, B, Q, R);
  EXPECT_FALSE(r.ok());
  EXPECT_TRUE(r.status == RiccatiStatus::kNotStabilizable || r.status == RiccatiStatus::kSingularU1)
      << to_string(r.status);
  EXPECT_EQ(r.X.size(), 0);
  EXPECT_FALSE(r.message.empty());
  EXPECT_THROW(solve_continuous_are(A, B, Q, R), ComputationError);
}

TEST(Care, UnstabilizableCoupledPairFailsWithoutX) {
  // A non-diagonal version: unstable mode hidden behind a similarity transform.
  std::mt19937 gen(3);
  const Index n = 5;
  Matrix A0 = Matrix::Zero(n, n);
  A0.diagonal() << 0.7, -1, -2, -0.5, -3;
  A0.block(1, 1, 4, 4) += 0.3 * randn(4, 4, gen);
  Matrix B0 = Matrix::Zero(n, 2);
  B0.bottomRows(4) = randn(4, 2, gen);
  const Matrix T = Matrix::Identity(n, n) + 0.4 * randn(n, n, gen);
  const Matrix A = T * A0 * T.inverse(), B = T * B0;
  const RiccatiResult r = solve_care(A, B, Matrix::Identity(n, n), Matrix::Identity(2, 2));
  EXPECT_FALSE(r.ok()) << r.residual;
  EXPECT_EQ(r.X.size(), 0);
}

TEST(Care, UncontrollableIntegratorIsOnBoundary) {
  // Undamped, unreachable, observed integrator: the Hamiltonian has eigenvalue 0.
  Matrix A(2, 2), B(2, 1);
  A << 0, 0, 0, -1;
  B << 0, 1;
  const RiccatiResult r = solve_care(A, B, Matrix::Identity(2, 2), Matrix::Identity(1, 1));
  EXPECT_EQ(r.status, RiccatiStatus::kEigenvaluesOnBoundary) << r.message;
  EXPECT_EQ(r.X.size(), 0);
  EXPECT_THROW(solve_continuous_are(A, B, Matrix::Identity(2, 2), Matrix::Identity(1, 1)),
               RiccatiError);
}

TEST(Care, UndampedUnobservableOscillatorIsOnBoundary) {
  // Q does not see an undamped oscillator that B cannot reach either: eigenvalues ±i.
  Matrix A = Matrix::Zero(3, 3), B = Matrix::Zero(3, 1), Q = Matrix::Zero(3, 3);
  A(0, 1) = 1;
  A(1, 0) = -1;
  A(2, 2) = -1;
  B(2, 0) = 1;
  Q(2, 2) = 1;
  const RiccatiResult r = solve_care(A, B, Q, Matrix::Identity(1, 1));
  EXPECT_EQ(r.status, RiccatiStatus::kEigenvaluesOnBoundary) << r.message;
  EXPECT_EQ(r.X.size(), 0);
}

TEST(Dare, UnstabilizablePairFailsWithoutX) {
  Matrix A(2, 2), B(2, 1);
  A << 2, 0, 0, 0.5;
  B << 0, 1;
  const RiccatiResult r = solve_dare(A, B, Matrix::Identity(2, 2), Matrix::Identity(1, 1));
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.X.size(), 0);
  EXPECT_THROW(solve_discrete_are(A, B, Matrix::Identity(2, 2), Matrix::Identity(1, 1)),
               ComputationError);
}

TEST(Dare, UnitCircleModeIsOnBoundary) {
  Matrix A(2, 2), B(2, 1);
  A << 1, 0, 0, 0.5;
  B << 0, 1;
  const RiccatiResult r = solve_dare(A, B, Matrix::Identity(2, 2), Matrix::Identity(1, 1));
  EXPECT_EQ(r.status, RiccatiStatus::kEigenvaluesOnBoundary) << r.message;
  EXPECT_EQ(r.X.size(), 0);
}

TEST(Wrappers, ReturnXOnSuccessAndThrowNotStabilizable) {
  const Matrix one = Matrix::Ones(1, 1);
  EXPECT_NEAR(solve_continuous_are(one, one, one, one)(0, 0), 1.0 + std::sqrt(2.0), 1e-14);
  EXPECT_NEAR(solve_discrete_are(2 * one, one, one, one)(0, 0), 2.0 + std::sqrt(5.0), 1e-14);
  // Stable-but-unreachable modes are fine; an unreachable unstable one throws.
  Matrix A(2, 2), B(2, 1);
  A << 3, 0, 0, -1;
  B << 0, 1;
  const Matrix Q = Matrix::Identity(2, 2);
  try {
    solve_continuous_are(A, B, Q, one);
    ADD_FAILURE() << "no exception";
  } catch (const NotStabilizableError& e) {
    EXPECT_NE(std::string(e.what()).find("not stabilizable"), std::string::npos) << e.what();
  } catch (const RiccatiError& e) {
    EXPECT_NE(std::string(e.what()).find("singular U1"), std::string::npos) << e.what();
  }
}

// ---- Bad input -----------------------------------------------------------------------------

template <class F>
std::string invalid_message(F&& f) {
  try {
    f();
  } catch (const InvalidArgument& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("wrong exception type: ") + e.what();
  }
  return "no exception";
}

void expect_contains(const std::string& s, const std::string& part) {
  EXPECT_NE(s.find(part), std::string::npos) << "message '" << s << "' lacks '" << part << "'";
}

TEST(BadInput, NamesTheMatrixAndTheExpectedShape) {
  const Matrix I3 = Matrix::Identity(3, 3), I2 = Matrix::Identity(2, 2);
  const Matrix B = Matrix::Ones(3, 2);
  for (auto solve : {&solve_care, &solve_dare}) {
    auto call = [&](const Matrix& A, const Matrix& Bm, const Matrix& Q, const Matrix& R,
                    std::optional<Matrix> E = std::nullopt,
                    std::optional<Matrix> S = std::nullopt) {
      return invalid_message([&] { solve(A, Bm, Q, R, E, S, RiccatiOptions{}); });
    };
    expect_contains(call(Matrix::Ones(3, 2), B, I3, I2), "A: expected a square matrix, got 3×2");
    expect_contains(call(I3, Matrix::Ones(2, 2), I3, I2), "B: expected 3×m");
    expect_contains(call(I3, B, Matrix::Ones(3, 2), I2), "Q: expected 3×3 symmetric, got 3×2");
    expect_contains(call(I3, B, I2, I2), "Q: expected 3×3 symmetric, got 2×2");
    expect_contains(call(I3, B, I3, I3), "R: expected 2×2 symmetric, got 3×3");
    expect_contains(call(I3, B, I3, I2, Matrix::Identity(2, 2)), "E: expected 3×3, got 2×2");
    expect_contains(call(I3, B, I3, I2, std::nullopt, Matrix::Ones(3, 3)),
                    "S: expected 3×2, got 3×3");
    Matrix Qn = I3;
    Qn(0, 1) = 1.0;
    expect_contains(call(I3, B, Qn, I2), "Q: expected 3×3 symmetric");
    Matrix Rn = I2;
    Rn(1, 0) = 0.5;
    expect_contains(call(I3, B, I3, Rn), "R: expected 2×2 symmetric");
    Matrix Rneg = I2;
    Rneg(1, 1) = -1.0;
    expect_contains(call(I3, B, I3, Rneg), "R: expected 2×2 symmetric positive");
    Matrix Esing = Matrix::Ones(3, 3);
    expect_contains(call(I3, B, I3, I2, Esing), "E: expected a nonsingular 3×3");
    for (double bad : {std::nan(""), std::numeric_limits<double>::infinity()}) {
      Matrix An = I3;
      An(1, 2) = bad;
      expect_contains(call(An, B, I3, I2), "A: expected finite entries");
      Matrix Bn = B;
      Bn(2, 1) = bad;
      expect_contains(call(I3, Bn, I3, I2), "B: expected finite entries");
      Matrix Qb = I3;
      Qb(1, 1) = bad;
      expect_contains(call(I3, B, Qb, I2), "Q: expected finite entries");
      Matrix Rb = I2;
      Rb(0, 0) = bad;
      expect_contains(call(I3, B, I3, Rb), "R: expected finite entries");
      Matrix Eb = I3;
      Eb(0, 0) = bad;
      expect_contains(call(I3, B, I3, I2, Eb), "E: expected finite entries");
      Matrix Sb = Matrix::Zero(3, 2);
      Sb(0, 0) = bad;
      expect_contains(call(I3, B, I3, I2, std::nullopt, Sb), "S: expected finite entries");
    }
  }
}

TEST(BadInput, ContinuousNeedsPositiveDefiniteR) {
  const Matrix I2 = Matrix::Identity(2, 2);
  Matrix R = Matrix::Zero(2, 2);
  R(0, 0) = 1.0;  // singular, positive semidefinite
  expect_contains(invalid_message([&] { solve_care(I2, I2, I2, R); }),
                  "R: expected 2×2 symmetric positive definite");
  // The discrete equation accepts a singular R ≥ 0 (the extended pencil needs no R⁻¹).
  Matrix A(2, 2);
  A << 0.5, 1, 0, 0.3;
  const RiccatiResult d = solve_dare(A, I2, I2, R);
  EXPECT_TRUE(d.ok()) << d.message;
}

}  // namespace
}  // namespace poise
