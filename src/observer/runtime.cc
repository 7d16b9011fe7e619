// The real-time observer: the realizations of the discrete current estimator (docs/method.md §4)
// and their storage. The arithmetic of a step is a kernel's (internal/step_kernel.h); this file
// computes the coefficients it packs.
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <cmath>
#include <sstream>
#include <vector>

#include "internal/step_kernel.h"
#include "poise/core/error.h"
#include "poise/observer/observer.h"

namespace poise {

using observer_internal::build_kernels;
using observer_internal::DenseCoefficients;
using observer_internal::ModalCoefficients;
using observer_internal::PackedStep;
using observer_internal::StepSizes;

namespace observer_internal {

// The runtime's storage (ObserverRuntime::Impl, which derives from it: so not in an anonymous
// namespace).
struct RuntimeState {
  StepSizes sizes;
  ObserverRealization realization = ObserverRealization::kDense;
  Index realization_flops = 0;
  double modal_cond = 1.0;
  PackedStep packed;  // the kernel, its coefficients, the state and the outputs
  Matrix V, Vinv;     // modal: x̂ = V x̃
  mutable Vector x;   // state()'s storage

  double* state_ptr() { return packed.work.data() + packed.state_offset; }
  const double* state_ptr() const { return packed.work.data() + packed.state_offset; }
  const double* output_ptr() const { return packed.work.data() + packed.output_offset; }
};

}  // namespace observer_internal

using observer_internal::RuntimeState;

namespace {

// Φ = V Λ V⁻¹ in the real modal form: Λ's complex pairs first, each at an even position, then
// the real poles.
struct ModalDecomposition {
  Matrix V, L;
  Index pairs = 0;
};

bool decompose(const Matrix& Phi, ModalDecomposition& m) {
  const Index n = Phi.rows();
  Eigen::EigenSolver<Matrix> es(Phi);
  if (es.info() != Eigen::Success) return false;
  const Matrix V0 = es.pseudoEigenvectors();
  const Matrix L0 = es.pseudoEigenvalueMatrix();
  std::vector<Index> order, reals;
  m.pairs = 0;
  for (Index i = 0; i < n;) {
    if (i + 1 < n && L0(i + 1, i) != 0.0) {
      order.push_back(i);
      order.push_back(i + 1);
      ++m.pairs;
      i += 2;
    } else {
      reals.push_back(i++);
    }
  }
  order.insert(order.end(), reals.begin(), reals.end());
  m.V.resize(n, n);
  m.L.resize(n, n);
  for (Index j = 0; j < n; ++j) m.V.col(j) = V0.col(order[j]);
  for (Index i = 0; i < n; ++i)
    for (Index j = 0; j < n; ++j) m.L(i, j) = L0(order[i], order[j]);
  return m.V.allFinite() && m.L.allFinite();
}

double pow2(double x) { return std::exp2(std::round(std::log2(x))); }

// Eigenvectors to unit length, both columns of a pair by the same factor (Λ is unchanged).
bool normalize_columns(ModalDecomposition& m) {
  const Index n = m.V.cols();
  for (Index j = 0; j < n;) {
    const Index w = j < 2 * m.pairs ? 2 : 1;
    const double c = m.V.middleCols(j, w).norm() / std::sqrt(double(w));
    if (!(c > 0.0) || !std::isfinite(c)) return false;
    m.V.middleCols(j, w) /= pow2(c);
    j += w;
  }
  return true;
}

// The modal form of Φ in the design's coordinates, x̂ = V x̃, with κ(V) after scaling, or why
// it is not available. The states of an observer carry mixed units (m, m/s, N), which makes V
// badly scaled. A first decomposition gives the state scaling S (powers of two: a change of
// units, exact in floating point) that equilibrates V's rows against its columns; the
// decomposition of Φs = S⁻¹ Φ S then gives the realization, x̂ = S Vs x̃. Its accuracy is
// governed by the condition number of Vs.
std::string scaled_modal_form(const Matrix& Phi, ModalDecomposition& m, Matrix& Vinv,
                              double& cond) {
  const Index n = Phi.rows();
  if (!decompose(Phi, m)) return "the eigenvalue decomposition of Φ failed";
  Vector S = Vector::Ones(n);
  for (int sweep = 0; sweep < 4; ++sweep) {
    if (!normalize_columns(m)) return "a zero or non-finite eigenvector";
    for (Index i = 0; i < n; ++i) {
      const double rn = m.V.row(i).norm();
      if (!(rn > 0.0) || !std::isfinite(rn)) return "a state that no eigenvector reaches";
      m.V.row(i) /= pow2(rn);
      S(i) *= pow2(rn);
    }
  }
  const Matrix Phis = S.cwiseInverse().asDiagonal() * Phi * S.asDiagonal();
  if (!decompose(Phis, m)) return "the eigenvalue decomposition of Φ failed";
  if (!normalize_columns(m)) return "a zero or non-finite eigenvector";
  const Vector sv = Eigen::JacobiSVD<Matrix>(m.V).singularValues();
  cond = sv(0) / sv(n - 1);
  if (!(cond <= 1e6)) {
    std::ostringstream os;
    os << "the eigenvector matrix of Φ is ill conditioned (condition number " << cond
       << " after scaling the states)";
    return os.str();
  }
  const Matrix Vs_inv = Eigen::PartialPivLU<Matrix>(m.V).inverse();
  if ((m.V * m.L * Vs_inv - Phis).norm() > 1e-12 * Phis.norm())
    return "V Λ V⁻¹ does not reproduce Φ to 1e-12";
  // In the design's coordinates: V ← S Vs, V⁻¹ = Vs⁻¹ S⁻¹ (exact scalings).
  m.V = S.asDiagonal() * m.V;
  Vinv = Vs_inv * S.cwiseInverse().asDiagonal();
  return {};
}

// Returns why the modal form cannot be used (empty: set up in @p impl).
std::string setup_modal(const ObserverDesign& d, const Matrix& Phi, const Matrix& Gamma,
                        RuntimeState& impl) {
  const StepSizes& s = impl.sizes;
  const Index n = s.n, no = s.outputs();
  ModalDecomposition m;
  Matrix Vinv;
  double cond = 0.0;
  if (const std::string why = scaled_modal_form(Phi, m, Vinv, cond); !why.empty()) return why;
  ModalCoefficients c;
  c.sizes = s;
  c.pairs = m.pairs;
  c.lambda_diag = m.L.diagonal();
  c.lambda_off = Vector::Zero(n);
  for (Index i = 0; i < 2 * m.pairs; ++i) c.lambda_off(i) = m.L(i, i ^ 1);
  Matrix Co(no, n);
  Co << d.plant.Cz, d.plant.Cd;
  Matrix Guy(n, s.inputs());
  Guy << Gamma, d.M;
  c.G = Vinv * Guy;  // x̃'s columns of u(k−1) and y(k)
  c.H = Co * Guy;    // the outputs' columns
  c.H.topLeftCorner(s.nz, s.nu) += d.plant.Dzu;
  // The outputs' coefficients of x̃(k−1), with Λ's 2×2 blocks and no other coupling.
  Matrix L = Matrix::Zero(n, n);
  L.diagonal() = c.lambda_diag;
  for (Index i = 0; i < 2 * m.pairs; ++i) L(i, i ^ 1) = c.lambda_off(i);
  c.C = Co * m.V * L;
  if (!build_kernels().pack_modal(c, impl.packed))
    return "no modal kernel for these sizes on this build";
  impl.V = m.V;
  impl.Vinv = Vinv;
  impl.realization = ObserverRealization::kModal;
  impl.realization_flops = n * s.inputs() + n + 2 * m.pairs + no * (n + s.inputs());
  impl.modal_cond = cond;
  return {};
}

void setup_dense(const ObserverDesign& d, const Matrix& Phi, const Matrix& Gamma,
                 RuntimeState& impl) {
  const StepSizes& s = impl.sizes;
  const Index n = s.n;
  // K = [W; [C̃z; C_d] W + [D̃zu 0 0; 0 0 0]] with W = [Γ M Φ] (columns in the order u, y, x̂).
  Matrix W(n, n + s.inputs());
  W << Gamma, d.M, Phi;
  Matrix Cout(s.outputs(), n);
  Cout << d.plant.Cz, d.plant.Cd;
  DenseCoefficients c;
  c.sizes = s;
  c.K.resize(n + s.outputs(), W.cols());
  c.K.topRows(n) = W;
  c.K.bottomRows(s.outputs()) = Cout * W;
  c.K.block(n, 0, s.nz, s.nu) += d.plant.Dzu;
  impl.packed = build_kernels().pack_dense(c);
  impl.realization = ObserverRealization::kDense;
  impl.realization_flops = n * (n + s.inputs()) + s.outputs() * n + s.nz * s.nu;
  impl.modal_cond = 1.0;
}

[[noreturn]] EIGEN_DONT_INLINE void throw_step_sizes(Index nu, Index ny, Index got_u, Index got_y) {
  throw InvalidArgument("step: expected u_prev of " + std::to_string(nu) + " and y of " +
                        std::to_string(ny) + " entries, got " + std::to_string(got_u) + " and " +
                        std::to_string(got_y));
}

}  // namespace

struct ObserverRuntime::Impl : RuntimeState {};

ObserverRuntime::ObserverRuntime(const ObserverDesign& d, ObserverRealization realization)
    : impl_(std::make_unique<Impl>()) {
  POISE_THROW_UNLESS(d.ok(), "design: the observer design failed: " + d.message);
  POISE_THROW_UNLESS(d.ts > 0 && d.M.size() > 0,
                     "design: the runtime needs a discrete design (ts > 0)");
  impl_->sizes = StepSizes{d.num_states(), d.nu(), d.ny(), d.nz(), d.nd()};
  const Index n = impl_->sizes.n;
  const Matrix IMC = Matrix::Identity(n, n) - d.M * d.plant.Cy;
  const Matrix Phi = IMC * d.Ad;
  const Matrix Gamma = IMC * d.Bud - d.M * d.plant.Dyu;
  std::string why_not_modal = "the dense realization was requested";
  if (realization != ObserverRealization::kDense)
    why_not_modal = setup_modal(d, Phi, Gamma, *impl_);
  if (!why_not_modal.empty()) {
    POISE_THROW_UNLESS(realization != ObserverRealization::kModal,
                       "realization: the modal form is not available: " + why_not_modal);
    setup_dense(d, Phi, Gamma, *impl_);
  }
  impl_->x = Vector::Zero(n);
  outputs_ = impl_->output_ptr();
  nz_ = impl_->sizes.nz;
  nd_ = impl_->sizes.nd;
}

ObserverRuntime::~ObserverRuntime() = default;
ObserverRuntime::ObserverRuntime(const ObserverRuntime& o)
    : impl_(std::make_unique<Impl>(*o.impl_)),
      outputs_(impl_->output_ptr()),
      nz_(o.nz_),
      nd_(o.nd_) {}
ObserverRuntime& ObserverRuntime::operator=(const ObserverRuntime& o) {
  if (this != &o) {
    impl_ = std::make_unique<Impl>(*o.impl_);
    outputs_ = impl_->output_ptr();
    nz_ = o.nz_;
    nd_ = o.nd_;
  }
  return *this;
}
ObserverRuntime::ObserverRuntime(ObserverRuntime&&) noexcept = default;
ObserverRuntime& ObserverRuntime::operator=(ObserverRuntime&&) noexcept = default;

void ObserverRuntime::reset(const Vector& x0) {
  const Index n = impl_->sizes.n;
  if (x0.size() != 0) require_shape("x0", Matrix(x0), n, 1);
  Vector& w = impl_->packed.work;
  w.tail(w.size() - impl_->packed.state_offset).setZero();  // the state and the outputs
  if (x0.size() != 0)
    w.segment(impl_->packed.state_offset, n) =
        impl_->realization == ObserverRealization::kModal ? Vector(impl_->Vinv * x0) : x0;
}

void ObserverRuntime::set_state(std::span<const double> x) {
  const Index n = impl_->sizes.n;
  if (static_cast<Index>(x.size()) != n)
    throw InvalidArgument("set_state: x: expected " + std::to_string(n) + " entries, got " +
                          std::to_string(x.size()));
  const Eigen::Map<const Vector> xm(x.data(), n);
  Eigen::Map<Vector> state(impl_->state_ptr(), n);
  if (impl_->realization == ObserverRealization::kModal)
    state.noalias() = impl_->Vinv * xm;
  else
    state = xm;
}

const Vector& ObserverRuntime::state() const {
  const Eigen::Map<const Vector> state(impl_->state_ptr(), impl_->sizes.n);
  if (impl_->realization == ObserverRealization::kModal)
    impl_->x.noalias() = impl_->V * state;
  else
    impl_->x = state;
  return impl_->x;
}

void ObserverRuntime::step(std::span<const double> u_prev, std::span<const double> y) {
  Impl& m = *impl_;
  if (Index(u_prev.size()) != m.sizes.nu || Index(y.size()) != m.sizes.ny)
    throw_step_sizes(m.sizes.nu, m.sizes.ny, Index(u_prev.size()), Index(y.size()));
  m.packed.step(m.packed.work.data(), u_prev.data(), y.data());
}

Index ObserverRuntime::flops_per_step() const {
  const StepSizes& s = impl_->sizes;
  return s.n * (s.n + s.inputs()) + s.outputs() * s.n + s.nz * s.nu;
}
ObserverRealization ObserverRuntime::realization() const { return impl_->realization; }
Index ObserverRuntime::realization_flops_per_step() const { return impl_->realization_flops; }
double ObserverRuntime::modal_condition_number() const { return impl_->modal_cond; }
std::string ObserverRuntime::kernel() const {
  return std::string(build_kernels().name) + ": " + impl_->packed.kernel;
}

Matrix ObserverRuntime::run(const Matrix& u, const Matrix& y) {
  const Index nu = impl_->sizes.nu, nz = impl_->sizes.nz, nd = impl_->sizes.nd;
  require_shape("u", u, -1, nu);
  require_shape("y", y, u.rows(), impl_->sizes.ny);
  const Index N = u.rows();
  Matrix out(N, nz + nd);
  Vector u_prev = Vector::Zero(u.cols()), yk(y.cols());
  for (Index k = 0; k < N; ++k) {
    yk = y.row(k).transpose();
    step(u_prev, yk);
    out.block(k, 0, 1, nz) = z_hat().transpose();
    out.block(k, nz, 1, nd) = d_hat().transpose();
    u_prev = u.row(k).transpose();
  }
  return out;
}

}  // namespace poise
