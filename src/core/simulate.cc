#include "poise/core/simulate.h"

#include "poise/core/error.h"

namespace poise {

Matrix lsim(const StateSpace& sys, const Matrix& u, const Vector& x0) {
  POISE_THROW_UNLESS(sys.is_discrete(), "lsim: expected a discrete-time system (ts > 0)");
  require_shape("u", u, -1, sys.num_inputs());
  require_finite("u", u);
  const Index n = sys.num_states();
  Vector x = x0.size() == 0 ? Vector::Zero(n) : x0;
  require_shape("x0", Matrix(x), n, 1);
  // Row-wise work on the transposes keeps each sample contiguous.
  const Matrix ut = u.transpose();
  Matrix yt(sys.num_outputs(), u.rows());
  Vector xn(n);
  for (Index k = 0; k < u.rows(); ++k) {
    yt.col(k).noalias() = sys.C() * x + sys.D() * ut.col(k);
    xn.noalias() = sys.A() * x + sys.B() * ut.col(k);
    x.swap(xn);
  }
  return yt.transpose();
}

}  // namespace poise
