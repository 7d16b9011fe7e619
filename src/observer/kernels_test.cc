// The observer's step kernels (internal/step_kernel.h): the build's kernels against the
// portable reference kernels on random realizations of many sizes, including the fixed sizes
// of the default stage's observers.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "internal/step_kernel.h"

namespace poise::observer_internal {
namespace {

// A stable random modal form: |λ| ≤ 0.99, the first 2·pairs states in 2×2 blocks [a b; −b a].
ModalCoefficients random_modal(const StepSizes& s, Index pairs) {
  ModalCoefficients c;
  c.sizes = s;
  c.pairs = pairs;
  c.lambda_diag = Vector::Zero(s.n);
  c.lambda_off = Vector::Zero(s.n);
  const Vector r = Vector::Random(s.n);
  for (Index i = 0; i < s.n; ++i) {
    if (i < 2 * pairs && i % 2 == 0) {
      const double rho = 0.5 + 0.49 * std::abs(r(i)), th = 3.0 * r(i + 1);
      c.lambda_diag(i) = c.lambda_diag(i + 1) = rho * std::cos(th);
      c.lambda_off(i) = rho * std::sin(th);
      c.lambda_off(i + 1) = -rho * std::sin(th);
    } else if (i >= 2 * pairs) {
      c.lambda_diag(i) = 0.99 * r(i);
    }
  }
  c.G = Matrix::Random(s.n, s.inputs());
  c.H = Matrix::Random(s.outputs(), s.inputs());
  c.C = Matrix::Random(s.outputs(), s.n);
  return c;
}

DenseCoefficients random_dense(const StepSizes& s) {
  DenseCoefficients c;
  c.sizes = s;
  c.K = Matrix::Random(s.n + s.outputs(), s.inputs() + s.n);
  c.K.rightCols(s.n) *= 0.9 / std::max<Index>(1, s.n);  // a contraction in x̂
  return c;
}

// Steps both packed forms on the same random inputs; the largest difference of state and
// outputs over the steps, relative to their largest magnitude.
double max_relative_difference(PackedStep a, PackedStep b, const StepSizes& s) {
  const Matrix u = Matrix::Random(s.nu, 200), y = Matrix::Random(s.ny, 200);
  double diff = 0.0, scale = 0.0;
  for (Index k = 0; k < u.cols(); ++k) {
    a.step(a.work.data(), u.col(k).data(), y.col(k).data());
    b.step(b.work.data(), u.col(k).data(), y.col(k).data());
    const Eigen::Map<const Vector> xa(a.work.data() + a.state_offset, s.n),
        xb(b.work.data() + b.state_offset, s.n);
    const Eigen::Map<const Vector> oa(a.work.data() + a.output_offset, s.outputs()),
        ob(b.work.data() + b.output_offset, s.outputs());
    diff = std::max({diff, (xa - xb).cwiseAbs().maxCoeff(), (oa - ob).cwiseAbs().maxCoeff()});
    scale = std::max({scale, xb.cwiseAbs().maxCoeff(), ob.cwiseAbs().maxCoeff()});
  }
  EXPECT_GT(scale, 0.0);
  return diff / scale;
}

// The sizes: every n up to 30 for the default stage's inputs and outputs (4, 4, 1, 1; the fixed
// kernels take n = 7 … 10), and others with more outputs or fewer inputs.
std::vector<StepSizes> sizes() {
  std::vector<StepSizes> out;
  for (Index n = 1; n <= 30; ++n) out.push_back({n, 4, 4, 1, 1});
  for (Index n : {3, 6, 9, 13, 20}) {
    out.push_back({n, 2, 2, 1, 1});
    out.push_back({n, 3, 5, 2, 1});
    out.push_back({n, 1, 1, 1, 0});
  }
  return out;
}

TEST(Kernels, BuildKernelsMatchTheReferenceKernels) {
  const KernelSet& ref = reference_kernels();
  const KernelSet& set = build_kernels();
  int modal_compared = 0;
  for (const StepSizes& s : sizes()) {
    SCOPED_TRACE("n = " + std::to_string(s.n) + ", nu = " + std::to_string(s.nu) +
                 ", ny = " + std::to_string(s.ny) + ", nz = " + std::to_string(s.nz) +
                 ", nd = " + std::to_string(s.nd) + " (" + set.name + ")");
    const DenseCoefficients dc = random_dense(s);
    EXPECT_LT(max_relative_difference(set.pack_dense(dc), ref.pack_dense(dc), s), 1e-12);
    for (Index pairs : {Index(0), s.n / 2}) {
      const ModalCoefficients mc = random_modal(s, pairs);
      PackedStep a, b;
      ASSERT_TRUE(ref.pack_modal(mc, b)) << "the reference takes every n + nz + nd ≤ 32";
      if (!set.pack_modal(mc, a)) continue;  // beyond this build's custom modal kernels
      EXPECT_LT(max_relative_difference(a, b, s), 1e-12) << a.kernel;
      ++modal_compared;
    }
  }
  // Every build with custom kernels takes the default stage's sizes, both forms of Λ.
  EXPECT_GE(modal_compared, 8);
}

TEST(Kernels, TheReferenceRefusesModalFormsBeyondItsRows) {
  const StepSizes s{31, 4, 4, 1, 1};
  PackedStep p;
  EXPECT_FALSE(reference_kernels().pack_modal(random_modal(s, 4), p));
  EXPECT_EQ(p.step, nullptr);
  EXPECT_TRUE(reference_kernels().pack_dense(random_dense(s)).step != nullptr);
}

TEST(Kernels, ReferenceModalStepIsTheModalRecursion) {
  // One step by hand: x̃(k) = Λ x̃(k−1) + G v, o = C x̃(k−1) + H v.
  const StepSizes s{5, 2, 1, 1, 1};
  const ModalCoefficients c = random_modal(s, 2);
  PackedStep p;
  ASSERT_TRUE(reference_kernels().pack_modal(c, p));
  Vector x0 = Vector::Random(5);
  Eigen::Map<Vector>(p.work.data() + p.state_offset, 5) = x0;
  const Vector u = Vector::Random(2), y = Vector::Random(1);
  p.step(p.work.data(), u.data(), y.data());
  Matrix L = Matrix::Zero(5, 5);
  L.diagonal() = c.lambda_diag;
  for (Index i = 0; i < 4; ++i) L(i, i ^ 1) = c.lambda_off(i);
  Vector v(3);
  v << u, y;
  const Vector x1 = L * x0 + c.G * v, o = c.C * x0 + c.H * v;
  EXPECT_LT((Eigen::Map<const Vector>(p.work.data() + p.state_offset, 5) - x1).norm(),
            1e-14 * x1.norm());
  EXPECT_LT((Eigen::Map<const Vector>(p.work.data() + p.output_offset, 2) - o).norm(),
            1e-14 * o.norm());
}

}  // namespace
}  // namespace poise::observer_internal
