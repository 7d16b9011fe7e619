// The reference kernels of the observer step (step_kernel.h): portable C++ on Eigen's
// matrix–vector products, for every build. They define what the custom kernels compute; the
// tests compare the two.
#include <algorithm>

#include "step_kernel.h"

namespace poise::observer_internal {
namespace {

// Every buffer starts with a header of kHeader doubles: the sizes and the offsets, so that a
// kernel needs nothing but the buffer.
constexpr Index kHeader = 8;

// ---- Modal: [n nu ny nz nd pairs state out; λd (n); λo (n); G (n × nv); C (no × n);
// H (no × nv); v (nv); g (n); x̃ (n); o (no)], matrices column-major.
void modal_step(double* w, const double* u, const double* y) {
  const Index n = Index(w[0]), nu = Index(w[1]), ny = Index(w[2]), no = Index(w[3] + w[4]);
  const Index pairs = Index(w[5]), nv = nu + ny;
  double* p = w + kHeader;
  const Eigen::Map<const Vector> lam_d(p, n), lam_o(p + n, n);
  p += 2 * n;
  const Eigen::Map<const Matrix> G(p, n, nv), C(p + n * nv, no, n), H(p + n * nv + no * n, no, nv);
  p += n * nv + no * n + no * nv;
  Eigen::Map<Vector> v(p, nv), g(p + nv, n);
  Eigen::Map<Vector> x(w + Index(w[6]), n), o(w + Index(w[7]), no);
  v.head(nu) = Eigen::Map<const Vector>(u, nu);
  v.tail(ny) = Eigen::Map<const Vector>(y, ny);
  o.noalias() = C * x;  // the outputs read x̃(k−1)
  o.noalias() += H * v;
  g.noalias() = G * v;
  for (Index i = 0; i < 2 * pairs; i += 2) {
    const double a = x(i), b = x(i + 1);
    x(i) = lam_d(i) * a + lam_o(i) * b + g(i);
    x(i + 1) = lam_d(i + 1) * b + lam_o(i + 1) * a + g(i + 1);
  }
  for (Index i = 2 * pairs; i < n; ++i) x(i) = lam_d(i) * x(i) + g(i);
}

bool pack_modal(const ModalCoefficients& c, PackedStep& out) {
  const StepSizes& s = c.sizes;
  const Index n = s.n, nv = s.inputs(), no = s.outputs();
  if (n + no > kMaxModalRows) return false;
  const Index coef = 2 * n + n * nv + no * n + no * nv;
  const Index state = kHeader + coef + nv + n;
  PackedStep p;
  p.work = Vector::Zero(state + n + no);
  p.work.head(kHeader) << double(n), double(s.nu), double(s.ny), double(s.nz), double(s.nd),
      double(c.pairs), double(state), double(state + n);
  double* at = p.work.data() + kHeader;
  auto put = [&](const auto& m) {
    std::copy(m.data(), m.data() + m.size(), at);
    at += m.size();
  };
  put(c.lambda_diag);
  put(c.lambda_off);
  put(c.G);
  put(c.C);
  put(c.H);
  p.state_offset = state;
  p.output_offset = state + n;
  p.step = &modal_step;
  p.kernel = "reference modal";
  out = std::move(p);
  return true;
}

// ---- Dense: [n nu ny nz nd rows cols state; K (rows × cols); v (cols); r = [x̂; o] (rows)].
void dense_step(double* w, const double* u, const double* y) {
  const Index n = Index(w[0]), nu = Index(w[1]), ny = Index(w[2]);
  const Index rows = Index(w[5]), cols = Index(w[6]);
  const Eigen::Map<const Matrix> K(w + kHeader, rows, cols);
  Eigen::Map<Vector> v(w + kHeader + rows * cols, cols), r(w + Index(w[7]), rows);
  v.head(nu) = Eigen::Map<const Vector>(u, nu);
  v.segment(nu, ny) = Eigen::Map<const Vector>(y, ny);
  v.tail(n) = r.head(n);  // x̂(k−1)
  r.noalias() = K * v;
}

PackedStep pack_dense(const DenseCoefficients& c) {
  const StepSizes& s = c.sizes;
  const Index rows = c.K.rows(), cols = c.K.cols();
  const Index state = kHeader + rows * cols + cols;
  PackedStep p;
  p.work = Vector::Zero(state + rows);
  p.work.head(kHeader) << double(s.n), double(s.nu), double(s.ny), double(s.nz), double(s.nd),
      double(rows), double(cols), double(state);
  std::copy(c.K.data(), c.K.data() + c.K.size(), p.work.data() + kHeader);
  p.state_offset = state;
  p.output_offset = state + s.n;
  p.step = &dense_step;
  p.kernel = "reference dense";
  return p;
}

}  // namespace

const KernelSet& reference_kernels() {
  static const KernelSet set{"reference", &pack_modal, &pack_dense};
  return set;
}

#ifdef POISE_NO_CUSTOM_KERNELS
const KernelSet& build_kernels() { return reference_kernels(); }
#endif

}  // namespace poise::observer_internal
