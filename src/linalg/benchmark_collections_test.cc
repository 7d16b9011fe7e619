// The CAREX and DAREX benchmark collections at their default parameters.
//
// Provenance: the examples are those of SLICOT's BB01AD (CAREX) and BB02AD (DAREX):
//   P. Benner, A. J. Laub, V. Mehrmann, "A collection of benchmark examples for the numerical
//   solution of algebraic Riccati equations I: continuous-time case", Tech. Rep. SPC 95-22,
//   TU Chemnitz-Zwickau, 1995; "... II: discrete-time case", SPC 95-23, 1995.
// The data below was re-typed from the problem list of scipy's test suite
// (scipy/linalg/tests/test_solvers.py, classes TestSolveContinuousAre / TestSolveDiscreteAre,
// which number them "carex #k" / "darex #k"); the examples stored there as .npz files
// (carex #6, #15, #18–#20) are covered by tests/python/test_linalg.py. Exact solutions are
// derived in the comments where the example has one in closed form; for those the forward
// error is asserted, for all the relative residual (the scale of riccati.h). The asserted digits
// are what poise achieves on this machine with a small margin; docs/riccati.md compares them
// with scipy's.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <functional>
#include <optional>
#include <string>

#include "poise/linalg/riccati.h"
#include "test_util.h"

namespace poise {
namespace {

Matrix mat(Index rows, Index cols, std::initializer_list<double> v) {
  Matrix M(rows, cols);
  auto it = v.begin();
  for (Index i = 0; i < rows; ++i)
    for (Index j = 0; j < cols; ++j) M(i, j) = *it++;
  return M;
}
Matrix eye(Index n) { return Matrix::Identity(n, n); }
Matrix scalar(double x) { return Matrix::Constant(1, 1, x); }

struct Case {
  std::string name;
  Matrix A, B, Q, R;
  std::optional<Matrix> X;   // exact solution when known
  double max_residual;       // asserted relative residual
  double max_forward = 0.0;  // asserted forward error (when X is known)
};

void report(const char* kind, const Case& c, const RiccatiResult& r, double res, double fe) {
  char fwd[32] = "-";
  if (c.X) std::snprintf(fwd, sizeof fwd, "%.2e", fe);
  const char* method = r.method == RiccatiMethod::kSchurQz        ? "QZ"
                       : r.method == RiccatiMethod::kSignFunction ? "sign"
                                                                  : "doubling";
  std::printf("%s %-9s status=%-16s residual=%.2e forward=%s rcond=%.1e method=%s\n", kind,
              c.name.c_str(), to_string(r.status), res, fwd, r.rcond, method);
}

// The problem data keeps the rows of its matrices as typed.
// clang-format off
// ---- CAREX ---------------------------------------------------------------------------------

std::vector<Case> carex() {
  std::vector<Case> cs;
  // carex #1 (Ex. 1.1): X = [2 1; 1 2] (solve the three scalar equations by hand).
  cs.push_back({"carex1", mat(2, 2, {0, 1, 0, 0}), mat(2, 1, {0, 1}), mat(2, 2, {1, 0, 0, 2}),
                scalar(1), mat(2, 2, {2, 1, 1, 2}), 1e-15, 1e-15});
  // carex #2 (Ex. 1.2)
  cs.push_back({"carex2", mat(2, 2, {4, 3, -4.5, -3.5}), mat(2, 1, {1, -1}),
                mat(2, 2, {9, 6, 6, 4}), scalar(1), std::nullopt, 1e-14});
  // carex #3 (Ex. 1.3)
  cs.push_back({"carex3",
                mat(4, 4, {0, 1, 0, 0, 0, -1.89, 0.39, -5.53, 0, -0.034, -2.98, 2.43, 0.034,
                           -0.0011, -0.99, -0.21}),
                mat(4, 2, {0, 0, 0.36, -1.6, -0.95, -0.032, 0.03, 0}),
                mat(4, 4, {2.313, 2.727, 0.688, 0.023, 2.727, 4.271, 1.148, 0.323, 0.688, 1.148,
                           0.313, 0.102, 0.023, 0.323, 0.102, 0.083}),
                eye(2), std::nullopt, 1e-14});
  // carex #4 (Ex. 1.4)
  {
    Matrix A = mat(8, 8, {-0.991, 0.529, 0,      0,      0,     0,      0,      0,
                          0.522,  -1.051, 0.596, 0,      0,     0,      0,      0,
                          0,      0.522, -1.118, 0.596,  0,     0,      0,      0,
                          0,      0,      0.522, -1.548, 0.718, 0,      0,      0,
                          0,      0,      0,      0.922, -1.64, 0.799,  0,      0,
                          0,      0,      0,      0,      0.922, -1.721, 0.901, 0,
                          0,      0,      0,      0,      0,     0.922, -1.823, 1.021,
                          0,      0,      0,      0,      0,     0,      0.922, -1.943});
    Matrix Bt = mat(2, 8, {3.84, 4.00, 37.60, 3.08, 2.36, 2.88, 3.08, 3.00, -2.88, -3.04, -2.80,
                           -2.32, -3.32, -3.82, -4.12, -3.96});
    Matrix Q = mat(8, 8, {1.0, 0.0, 0.0, 0.0, 0.5, 0.0, 0.0, 0.1, 0.0, 1.0, 0.0, 0.0, 0.1, 0.0,
                          0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0,
                          0.0, 0.0, 0.0, 0.0, 0.5, 0.1, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0,
                          0.5, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.1, 0.0,
                          0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.1});
    cs.push_back({"carex4", A, Bt.transpose() * 0.001, Q, eye(2), std::nullopt, 1e-14});
  }
  // carex #5 (Ex. 1.5)
  cs.push_back(
      {"carex5",
       mat(9, 9, {-4.019, 5.120,  0.,     0.,     -2.082,  0.,     0.,     0.,   0.870,
                  -0.346, 0.986,  0.,     0.,     -2.340,  0.,     0.,     0.,   0.970,
                  -7.909, 15.407, -4.069, 0.,     -6.450,  0.,     0.,     0.,   2.680,
                  -21.816, 35.606, -0.339, -3.870, -17.800, 0.,    0.,     0.,   7.390,
                  -60.196, 98.188, -7.907, 0.340, -53.008, 0.,     0.,     0.,   20.400,
                  0,      0,      0,      0,      94.000,  -147.200, 0.,   53.200, 0.,
                  0,      0,      0,      0,      0,       94.000, -147.200, 0,  0,
                  0,      0,      0,      0,      0,       12.800, 0.000,  -31.600, 0,
                  0,      0,      0,      0,      12.800,  0.000,  0.000,  18.800, -31.600}),
       mat(9, 3, {0.010, -0.011, -0.151, 0.003, -0.021, 0.000, 0.009, -0.059, 0.000, 0.024,
                  -0.162, 0.000, 0.068, -0.445, 0.000, 0.000, 0.000, 0.000, 0.000, 0.000, 0.000,
                  0.000, 0.000, 0.000, 0.000, 0.000, 0.000}),
       eye(9), eye(3), std::nullopt, 1e-14});
  // carex #7 (Ex. 2.1, ε = 1e-6): A = diag(1, −2), B = [ε; 0], Q = ones, R = 1. Entry-wise:
  // x1 = (1 + √(1+ε²))/ε², x2 = 1/(2 + √(1+ε²)), x3 = (1 − ε² x2²)/4.
  {
    const double e = 1e-6, s = std::sqrt(1 + e * e);
    const double x1 = (1 + s) / (e * e), x2 = 1 / (2 + s), x3 = (1 - e * e * x2 * x2) / 4;
    cs.push_back({"carex7", mat(2, 2, {1, 0, 0, -2}), mat(2, 1, {e, 0}), Matrix::Ones(2, 2),
                  scalar(1), mat(2, 2, {x1, x2, x2, x3}), 1e-15, 1e-15});
  }
  // carex #8 (Ex. 2.2, ε = 1e-6): R = ones + diag(ε, 0) nearly singular (cond ≈ 4e6), so the
  // residual itself cannot be evaluated to better than about cond(R)·eps ≈ 1e-9 relative in the
  // R⁻¹ term; 6e-12 is reached.
  cs.push_back({"carex8", mat(2, 2, {-0.1, 0, 0, -0.02}), mat(2, 2, {0.1, 0, 0.001, 0.01}),
                mat(2, 2, {100, 1000, 1000, 10000}), mat(2, 2, {1 + 1e-6, 1, 1, 1}), std::nullopt,
                2e-11});
  // carex #9 (Ex. 2.3, ε = 1e6): A = [0 ε; 0 0], B = [0; 1], Q = I, R = 1:
  // X = [√(2ε+1)/ε 1; 1 √(2ε+1)].
  {
    const double a = 1e6, s = std::sqrt(2 * a + 1);
    cs.push_back({"carex9", mat(2, 2, {0, a, 0, 0}), mat(2, 1, {0, 1}), eye(2), scalar(1),
                  mat(2, 2, {s / a, 1, 1, s}), 1e-15, 1e-15});
  }
  // carex #10 (Ex. 2.4, ε = 1e-7): A = [1+ε 1; 1 1+ε] symmetric, B = Q = R = I, so X commutes
  // with A: X = f(A), f(a) = a + √(a²+1); eigenvalues 2+ε, ε with vectors [1 ±1]/√2.
  {
    const double e = 1e-7;
    const double f1 = (2 + e) + std::sqrt((2 + e) * (2 + e) + 1), f2 = e + std::sqrt(e * e + 1);
    cs.push_back({"carex10", mat(2, 2, {1 + e, 1, 1, 1 + e}), eye(2), eye(2), eye(2),
                  mat(2, 2, {(f1 + f2) / 2, (f1 - f2) / 2, (f1 - f2) / 2, (f1 + f2) / 2}), 1e-15,
                  1e-15});
  }
  // carex #11 (Ex. 2.5): indefinite Q.
  cs.push_back({"carex11", mat(2, 2, {3, 1, 4, 2}), mat(2, 1, {1, 1}),
                mat(2, 2, {-11, -5, -5, -2}), scalar(1), std::nullopt, 1e-14});
  // carex #12 (Ex. 2.6, ε = 1e6): with V = [1 −2 −2; −2 1 −2; −2 −2 1]/3 (orthogonal,
  // symmetric) A = V diag(ε, 2ε, 3ε) V, Q = V diag(1/ε, 1, ε) V, B = I, R = ε I; all commute, so
  // X = V diag(x_k) V with x_k = r (a_k + √(a_k² + q_k/r)).
  {
    const double e = 1e6;
    const Matrix V = mat(3, 3, {1, -2, -2, -2, 1, -2, -2, -2, 1}) / 3.0;
    const Vector a = Vector::LinSpaced(3, 1, 3) * e;
    Vector q(3);
    q << 1 / e, 1, e;
    Vector x(3);
    for (int k = 0; k < 3; ++k) x(k) = e * (a(k) + std::sqrt(a(k) * a(k) + q(k) / e));
    const Matrix A = mat(3, 3, {7e6, 2e6, -0., 2e6, 6e6, -2e6, 0., -2e6, 5e6}) / 3.0;
    const Matrix W = mat(3, 3, {1., -2., -2., -2., 1., -2., -2., -2., 1.});
    const Matrix Q = W * Vector(Vector::Map(std::array<double, 3>{1e-6, 1, 1e6}.data(), 3)).asDiagonal() * W / 9.0;
    cs.push_back({"carex12", A, eye(3), Q, eye(3) * 1e6, Matrix(V * x.asDiagonal() * V), 1e-14,
                  2e-15});
  }
  // carex #13 (Ex. 2.7)
  cs.push_back({"carex13",
                mat(4, 4, {0, 0.4, 0, 0, 0, 0, 0.345, 0, 0, -0.524e6, -0.465e6, 0.262e6, 0, 0, 0,
                           -1e6}),
                mat(4, 1, {0, 0, 0, 1e6}), Matrix(Vector::Map(std::array<double, 4>{1, 0, 1, 0}.data(), 4).asDiagonal()),
                scalar(1), std::nullopt, 1e-14});
  // carex #14 (Ex. 2.8, ε = 1e-6): two oscillators with real parts ∓ε.
  cs.push_back({"carex14",
                mat(4, 4, {-1e-6, 1, 0, 0, -1, -1e-6, 0, 0, 0, 0, 1e-6, 1, 0, 0, -1, 1e-6}),
                Matrix::Ones(4, 1), Matrix::Ones(4, 4), scalar(1), std::nullopt, 1e-14});
  // carex #16 (Ex. 4.1? n = 64): tridiagonal −2/1 with corner entries, B = Q = R = I.
  {
    const Index n = 64;
    Matrix A = -2.0 * eye(n);
    for (Index i = 0; i + 1 < n; ++i) A(i, i + 1) = A(i + 1, i) = 1.0;
    A(0, n - 1) = A(n - 1, 0) = 1.0;
    cs.push_back({"carex16", A, eye(n), eye(n), eye(n), std::nullopt, 1e-14});
  }
  // carex #17 (n = 21): shift (chain of integrators), input at the end, Q = e1 e1ᵀ.
  {
    const Index n = 21;
    Matrix A = Matrix::Zero(n, n);
    for (Index i = 0; i + 1 < n; ++i) A(i, i + 1) = 1.0;
    Matrix B = Matrix::Zero(n, 1);
    B(n - 1, 0) = 1.0;
    Matrix Q = Matrix::Zero(n, n);
    Q(0, 0) = 1.0;
    cs.push_back({"carex17", A, B, Q, scalar(1), std::nullopt, 1e-12});
  }
  return cs;
}

TEST(Carex, DefaultParameters) {
  for (const Case& c : carex()) {
    const RiccatiResult r = solve_care(c.A, c.B, c.Q, c.R);
    ASSERT_TRUE(r.ok()) << c.name << ": " << to_string(r.status) << ": " << r.message;
    const double res = test::care_residual(c.A, c.B, c.Q, c.R, r.X);
    const double fe = c.X ? test::forward_error(r.X, *c.X) : 0.0;
    report("CARE", c, r, res, fe);
    EXPECT_LE(res, c.max_residual) << c.name;
    if (c.X) {
      EXPECT_LE(fe, c.max_forward) << c.name;
    }
    EXPECT_LT(test::max_real(test::eig(c.A - c.B * r.K)), 0.0) << c.name;
  }
}

// ---- DAREX ---------------------------------------------------------------------------------

std::vector<Case> darex() {
  std::vector<Case> cs;
  // darex #1 (Ex. 1.1)
  cs.push_back({"darex1", mat(2, 2, {4, 3, -4.5, -3.5}), mat(2, 1, {1, -1}),
                mat(2, 2, {9, 6, 6, 4}), scalar(1), std::nullopt, 1e-14});
  // darex #2 (Ex. 1.2)
  cs.push_back({"darex2", mat(2, 2, {0.9512, 0, 0, 0.9048}),
                mat(2, 2, {4.877, 4.877, -1.1895, 3.569}), mat(2, 2, {0.005, 0, 0, 0.02}),
                mat(2, 2, {1.0 / 3, 0, 0, 3}), std::nullopt, 1e-14});
  // darex #3 (Ex. 1.3): R = 0. By hand: x12 = 0, x22 = 1, x11 = 1, so X = I (K = [2 −1],
  // nilpotent closed loop).
  cs.push_back({"darex3", mat(2, 2, {2, -1, 1, 0}), mat(2, 1, {1, 0}), mat(2, 2, {0, 0, 0, 1}),
                scalar(0), eye(2), 1e-15, 1e-15});
  // darex #4 (Ex. 1.4, without its cross term S, as in scipy's list): R singular.
  cs.push_back({"darex4", mat(2, 2, {0, 1, 0, -1}), mat(2, 2, {1, 0, 2, 1}),
                mat(2, 2, {-4, -4, -4, 7}) * (1.0 / 11), mat(2, 2, {9, 3, 3, 1}), std::nullopt,
                1e-14});
  // darex #5 (Ex. 1.5): x11 = 1, x12 = 2, x22² − 4 x22 − 1 = 0, X = [1 2; 2 2+√5].
  cs.push_back({"darex5", mat(2, 2, {0, 1, 0, 0}), mat(2, 1, {0, 1}), mat(2, 2, {1, 2, 2, 4}),
                scalar(1), mat(2, 2, {1, 2, 2, 2 + std::sqrt(5.0)}), 1e-15, 1e-15});
  // darex #6 (Ex. 1.6)
  cs.push_back({"darex6",
                mat(4, 4, {0.998, 0.067, 0, 0, -.067, 0.998, 0, 0, 0, 0, 0.998, 0.153, 0, 0,
                           -.153, 0.998}),
                mat(4, 2, {0.0033, 0.0200, 0.1000, -.0007, 0.0400, 0.0073, -.0028, 0.1000}),
                mat(4, 4, {1.87, 0, 0, -0.244, 0, 0.744, 0.205, 0, 0, 0.205, 0.589, 0, -0.244, 0,
                           0, 1.048}),
                eye(2), std::nullopt, 1e-14});
  // darex #7 (Ex. 1.7)
  cs.push_back({"darex7",
                mat(4, 4, {0.984750, -.079903, 0.0009054, -.0010765, 0.041588, 0.998990,
                           -.0358550, 0.0126840, -.546620, 0.044916, -.3299100, 0.1931800,
                           2.662400, -.100450, -.9245500, -.2632500}),
                mat(4, 2, {0.0037112, 0.0007361, -.0870510, 9.3411e-6, -1.198440, -4.1378e-4,
                           -3.192700, 9.2535e-4}),
                eye(4) * 1e-2, eye(2), std::nullopt, 1e-14});
  // darex #8 (Ex. 1.8)
  cs.push_back({"darex8",
                mat(4, 4, {-0.6000000, -2.2000000, -3.6000000, -5.4000180, 1.0000000, 0.6000000,
                           0.8000000, 3.3999820, 0.0000000, 1.0000000, 1.8000000, 3.7999820,
                           0.0000000, 0.0000000, 0.0000000, -0.9999820}),
                mat(4, 4, {1.0, -1.0, -1.0, -1.0, 0.0, 1.0, -1.0, -1.0, 0.0, 0.0, 1.0, -1.0, 0.0,
                           0.0, 0.0, 1.0}),
                mat(4, 4, {2, 1, 3, 6, 1, 2, 2, 5, 3, 2, 6, 11, 6, 5, 11, 22}), eye(4),
                std::nullopt, 1e-14});
  // darex #9 (Ex. 1.9)
  cs.push_back({"darex9",
                mat(5, 5, {95.4070, 1.9643, 0.3597, 0.0673, 0.0190, 40.8490, 41.3170, 16.0840,
                           4.4679, 1.1971, 12.2170, 26.3260, 36.1490, 15.9300, 12.3830, 4.1118,
                           12.8580, 27.2090, 21.4420, 40.9760, 0.1305, 0.5808, 1.8750, 3.6162,
                           94.2800}) *
                    0.01,
                mat(5, 2, {0.0434, -0.0122, 2.6606, -1.0453, 3.7530, -5.5100, 3.6076, -6.6000,
                           0.4617, -0.9148}) *
                    0.01,
                eye(5), eye(2), std::nullopt, 1e-14});
  // darex #10 (Ex. 1.10): two chains of three delays.
  {
    Matrix A = Matrix::Zero(6, 6), B = Matrix::Zero(6, 2);
    A(0, 1) = A(1, 2) = A(3, 4) = A(4, 5) = 1.0;
    B(2, 0) = B(5, 1) = 1.0;
    const Matrix Q = mat(6, 6, {1, 1, 0, 0, 0, 0, 1, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
                                0, 0, 0, 1, -1, 0, 0, 0, 0, -1, 1, 0, 0, 0, 0, 0, 0, 0});
    cs.push_back({"darex10", A, B, Q, mat(2, 2, {3, 0, 0, 1}), std::nullopt, 1e-14});
  }
  // darex #11 (Ex. 1.11)
  {
    const Matrix A = 0.001 * mat(9, 9, {
        870.1, 135.0, 11.59, .5014, -37.22, .3484, 0, 4.242, 7.249,
        76.55, 897.4, 12.72, 0.5504, -40.16, .3743, 0, 4.53, 7.499,
        -127.2, 357.5, 817, 1.455, -102.8, .987, 0, 11.85, 18.72,
        -363.5, 633.9, 74.91, 796.6, -273.5, 2.653, 0, 31.72, 48.82,
        -960, 1645.9, -128.9, -5.597, 71.42, 7.108, 0, 84.52, 125.9,
        -664.4, 112.96, -88.89, -3.854, 84.47, 13.6, 0, 144.3, 101.6,
        -410.2, 693, -54.71, -2.371, 66.49, 12.49, .1063, 99.97, 69.67,
        -179.9, 301.7, -23.93, -1.035, 60.59, 22.16, 0, 213.9, 35.54,
        -345.1, 580.4, -45.96, -1.989, 105.6, 19.86, 0, 219.1, 215.2});
    const Matrix B = 0.001 * mat(9, 3, {
        4.7600, -0.5701, -83.6800, 0.8790, -4.7730, -2.7300, 1.4820, -13.1200, 8.8760,
        3.8920, -35.1300, 24.8000, 10.3400, -92.7500, 66.8000, 7.2030, -61.5900, 38.3400,
        4.4540, -36.8300, 20.2900, 1.9710, -15.5400, 6.9370, 3.7730, -30.2800, 14.6900});
    Matrix Q = Matrix::Zero(9, 9);
    Q(0, 0) = Q(4, 4) = 50;
    cs.push_back({"darex11", A, B, Q, eye(3), std::nullopt, 1e-14});
  }
  // darex #12 (Ex. 2.3, ε = 1e6, "numerically least accurate" in scipy's list):
  // A = [0 ε; 0 0], B = [0; 1], Q = I, R = 1: with x12 = 0 the equations give X = diag(1, 1+ε²).
  cs.push_back({"darex12", mat(2, 2, {0, 1e6, 0, 0}), mat(2, 1, {0, 1}), eye(2), scalar(1),
                mat(2, 2, {1, 0, 0, 1 + 1e12}), 1e-15, 1e-15});
  // darex #13 (Ex. 2.4): A symmetric, B = I, Q = R = 1e6 I: X = 1e6 f(A),
  // f(a) = (a² + √(a⁴+4))/2 (scalar DARE y² − a² y − 1 = 0 per eigenvalue).
  {
    const Matrix A = mat(3, 3, {16, 10, -2, 10, 13, -8, -2, -8, 7}) * (1.0 / 9);
    const Eigen::SelfAdjointEigenSolver<Matrix> es(A);
    Vector f(3);
    for (int k = 0; k < 3; ++k) {
      const double a2 = es.eigenvalues()(k) * es.eigenvalues()(k);
      f(k) = 1e6 * (a2 + std::sqrt(a2 * a2 + 4)) / 2;
    }
    const Matrix X = es.eigenvectors() * f.asDiagonal() * es.eigenvectors().transpose();
    cs.push_back({"darex13", A, eye(3), 1e6 * eye(3), 1e6 * eye(3), X, 1e-15, 5e-15});
  }
  // darex #14 (Ex. 2.5, ε = 1e-8)
  cs.push_back({"darex14",
                mat(4, 4, {1 - 1e-8, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0}),
                mat(4, 1, {1e-8, 0, 0, 0}),
                Matrix(Vector::Map(std::array<double, 4>{0, 0, 0, 1}.data(), 4).asDiagonal()),
                scalar(0.25), std::nullopt, 1e-12});
  // darex #15 (n = 100): A = shift (ones on the superdiagonal), B = e_n, Q = I, R = 1.
  // AᵀXB = 0 (the last row of A is zero), so X = AᵀXA + I: X = diag(1, 2, ..., n).
  {
    const Index n = 100;
    Matrix A = Matrix::Zero(n, n), B = Matrix::Zero(n, 1);
    for (Index i = 0; i + 1 < n; ++i) A(i, i + 1) = 1.0;
    B(n - 1, 0) = 1.0;
    const Matrix X = Vector::LinSpaced(n, 1, static_cast<double>(n)).asDiagonal();
    cs.push_back({"darex15", A, B, eye(n), scalar(1), X, 1e-15, 1e-15});
  }
  return cs;
}

TEST(Darex, DefaultParameters) {
  for (const Case& c : darex()) {
    const RiccatiResult r = solve_dare(c.A, c.B, c.Q, c.R);
    ASSERT_TRUE(r.ok()) << c.name << ": " << to_string(r.status) << ": " << r.message;
    const double res = test::dare_residual(c.A, c.B, c.Q, c.R, r.X);
    const double fe = c.X ? test::forward_error(r.X, *c.X) : 0.0;
    report("DARE", c, r, res, fe);
    EXPECT_LE(res, c.max_residual) << c.name;
    if (c.X) {
      EXPECT_LE(fe, c.max_forward) << c.name;
    }
    EXPECT_LT(test::max_abs(test::eig(c.A - c.B * r.K)), 1.0) << c.name;
  }
}

// clang-format on

}  // namespace
}  // namespace poise
