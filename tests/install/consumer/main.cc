// Solves a small CARE with the installed library and checks its residual: prints "ok" and
// exits 0 when the stabilizing solution is found.
#include <cstdio>

#include "poise/linalg/riccati.h"

int main() {
  poise::Matrix A(2, 2), B(2, 1), Q = poise::Matrix::Identity(2, 2), R(1, 1);
  A << 0.0, 1.0, 0.0, 0.0;  // a double integrator
  B << 0.0, 1.0;
  R << 1.0;
  const poise::RiccatiResult r = poise::solve_care(A, B, Q, R);
  if (!r.ok() || !(r.residual < 1e-12)) {
    std::printf("CARE failed: %s\n", r.message.c_str());
    return 1;
  }
  // X of the double integrator with Q = I, R = 1: [√3 1; 1 √3].
  std::printf("ok X = [%.6f %.6f; %.6f %.6f]\n", r.X(0, 0), r.X(0, 1), r.X(1, 0), r.X(1, 1));
  return 0;
}
