#include "poise/core/interconnect.h"

#include "poise/core/error.h"

namespace poise {
namespace {
std::vector<Channel> concat(const std::vector<Channel>& a, const std::vector<Channel>& b) {
  std::vector<Channel> c = a;
  c.insert(c.end(), b.begin(), b.end());
  return c;
}
}  // namespace

StateSpace series(const StateSpace& g1, const StateSpace& g2) {
  require_same_domain(g1, g2, "series");
  POISE_THROW_UNLESS(g1.num_outputs() == g2.num_inputs(),
                     "series: g1 has " + std::to_string(g1.num_outputs()) + " outputs but g2 has " +
                         std::to_string(g2.num_inputs()) + " inputs");
  const Index n1 = g1.num_states(), n2 = g2.num_states();
  // x1' = A1 x1 + B1 u, x2' = A2 x2 + B2 (C1 x1 + D1 u), y = C2 x2 + D2 (C1 x1 + D1 u).
  Matrix A = Matrix::Zero(n1 + n2, n1 + n2);
  A.topLeftCorner(n1, n1) = g1.A();
  A.bottomLeftCorner(n2, n1) = g2.B() * g1.C();
  A.bottomRightCorner(n2, n2) = g2.A();
  Matrix B(n1 + n2, g1.num_inputs());
  B << g1.B(), g2.B() * g1.D();
  Matrix C(g2.num_outputs(), n1 + n2);
  C << g2.D() * g1.C(), g2.C();
  return StateSpace(A, B, C, g2.D() * g1.D(), g1.ts(), g1.inputs(), g2.outputs());
}

StateSpace parallel(const StateSpace& g1, const StateSpace& g2) {
  require_same_domain(g1, g2, "parallel");
  POISE_THROW_UNLESS(g1.num_inputs() == g2.num_inputs() && g1.num_outputs() == g2.num_outputs(),
                     "parallel: expected systems of the same size, got " +
                         shape_string(g1.num_outputs(), g1.num_inputs()) + " and " +
                         shape_string(g2.num_outputs(), g2.num_inputs()));
  const Index n1 = g1.num_states(), n2 = g2.num_states();
  Matrix A = Matrix::Zero(n1 + n2, n1 + n2);
  A.topLeftCorner(n1, n1) = g1.A();
  A.bottomRightCorner(n2, n2) = g2.A();
  Matrix B(n1 + n2, g1.num_inputs());
  B << g1.B(), g2.B();
  Matrix C(g1.num_outputs(), n1 + n2);
  C << g1.C(), g2.C();
  return StateSpace(A, B, C, g1.D() + g2.D(), g1.ts(), g1.inputs(), g1.outputs());
}

StateSpace append(const StateSpace& g1, const StateSpace& g2) {
  require_same_domain(g1, g2, "append");
  const Index n1 = g1.num_states(), n2 = g2.num_states();
  const Index m1 = g1.num_inputs(), m2 = g2.num_inputs();
  const Index p1 = g1.num_outputs(), p2 = g2.num_outputs();
  Matrix A = Matrix::Zero(n1 + n2, n1 + n2), B = Matrix::Zero(n1 + n2, m1 + m2);
  Matrix C = Matrix::Zero(p1 + p2, n1 + n2), D = Matrix::Zero(p1 + p2, m1 + m2);
  A.topLeftCorner(n1, n1) = g1.A();
  A.bottomRightCorner(n2, n2) = g2.A();
  B.topLeftCorner(n1, m1) = g1.B();
  B.bottomRightCorner(n2, m2) = g2.B();
  C.topLeftCorner(p1, n1) = g1.C();
  C.bottomRightCorner(p2, n2) = g2.C();
  D.topLeftCorner(p1, m1) = g1.D();
  D.bottomRightCorner(p2, m2) = g2.D();
  return StateSpace(A, B, C, D, g1.ts(), concat(g1.inputs(), g2.inputs()),
                    concat(g1.outputs(), g2.outputs()));
}

StateSpace feedback(const StateSpace& g, const StateSpace& k, double sign) {
  require_same_domain(g, k, "feedback");
  POISE_THROW_UNLESS(k.num_inputs() == g.num_outputs() && k.num_outputs() == g.num_inputs(),
                     "feedback: k must be " + shape_string(g.num_inputs(), g.num_outputs()) +
                         " for g " + shape_string(g.num_outputs(), g.num_inputs()) + ", got " +
                         shape_string(k.num_outputs(), k.num_inputs()));
  const Index n = g.num_states(), nk = k.num_states(), p = g.num_outputs(), m = g.num_inputs();
  // u = r + s (Ck xk + Dk y), y = C x + D u  ⇒  (I − s D Dk) y = C x + D r + s D Ck xk.
  const Matrix Iy = Matrix::Identity(p, p);
  const Matrix loop = Iy - sign * g.D() * k.D();
  Eigen::FullPivLU<Matrix> lu(loop);
  POISE_THROW_UNLESS(lu.isInvertible(),
                     "feedback: the loop is algebraically ill-posed (I − sign·D_g·D_k singular)");
  const Matrix E = lu.inverse();
  // y = Ey (C x + D r + s D Ck xk);  u = r + s Ck xk + s Dk y.
  const Matrix Cy_x = E * g.C(), Cy_xk = sign * E * g.D() * k.C(), Dy_r = E * g.D();
  const Matrix Cu_x = sign * k.D() * Cy_x;
  const Matrix Cu_xk = sign * k.C() + sign * k.D() * Cy_xk;
  const Matrix Du_r = Matrix::Identity(m, m) + sign * k.D() * Dy_r;
  Matrix A(n + nk, n + nk), B(n + nk, m), C(p, n + nk);
  A << g.A() + g.B() * Cu_x, g.B() * Cu_xk, k.B() * Cy_x, k.A() + k.B() * Cy_xk;
  B << g.B() * Du_r, k.B() * Dy_r;
  C << Cy_x, Cy_xk;
  return StateSpace(A, B, C, Dy_r, g.ts(), g.inputs(), g.outputs());
}

}  // namespace poise
