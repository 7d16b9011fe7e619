#include "poise/core/discretize.h"

#include <cmath>
#include <unsupported/Eigen/MatrixFunctions>

#include "poise/core/error.h"

namespace poise {

Matrix expm(const Matrix& M) {
  require_square("M", M);
  require_finite("M", M);
  return M.exp();
}

StateSpace c2d(const StateSpace& sys, double ts, DiscretizationMethod method) {
  POISE_THROW_UNLESS(!sys.is_discrete(), "c2d: expected a continuous-time system, got ts = " +
                                             std::to_string(sys.ts()));
  POISE_THROW_UNLESS(std::isfinite(ts) && ts > 0.0,
                     "ts: expected a positive sample time, got " + std::to_string(ts));
  const Index n = sys.num_states(), m = sys.num_inputs();
  if (method == DiscretizationMethod::kZeroOrderHold) {
    // exp([[A, B], [0, 0]] Ts) = [[Ad, Bd], [0, I]].
    Matrix M = Matrix::Zero(n + m, n + m);
    M.topLeftCorner(n, n) = sys.A() * ts;
    M.topRightCorner(n, m) = sys.B() * ts;
    const Matrix E = M.exp();
    return StateSpace(E.topLeftCorner(n, n), E.topRightCorner(n, m), sys.C(), sys.D(), ts,
                      sys.inputs(), sys.outputs());
  }
  // Tustin (bilinear, as scipy.signal.cont2discrete with alpha = 1/2).
  const Matrix I = Matrix::Identity(n, n);
  const Matrix ima_m = I - 0.5 * ts * sys.A();
  Eigen::PartialPivLU<Matrix> ima(ima_m);
  Eigen::PartialPivLU<Matrix> ima_t(ima_m.transpose());
  const Matrix Ad = ima.solve(I + 0.5 * ts * sys.A());
  const Matrix Bd = ima.solve(ts * sys.B());
  const Matrix Cd = ima_t.solve(sys.C().transpose()).transpose();
  const Matrix Dd = sys.D() + 0.5 * sys.C() * Bd;
  return StateSpace(Ad, Bd, Cd, Dd, ts, sys.inputs(), sys.outputs());
}

}  // namespace poise
