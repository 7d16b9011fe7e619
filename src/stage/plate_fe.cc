// Bogner–Fox–Schmit plate elements, assembly and the modal solution (see plate_fe.h).
#include "poise/stage/plate_fe.h"

#include <Spectra/MatOp/SparseSymMatProd.h>
#include <Spectra/SymGEigsShiftSolver.h>

#include <Eigen/Eigenvalues>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <string>
#include <vector>

#include "poise/core/error.h"

namespace poise {
namespace {

constexpr int kDofsPerNode = 4;  // w, w_x, w_y, w_xy
constexpr int kElementDofs = 16;

// Cubic Hermite functions on [0, L] at ξ = x/L and their first and second x-derivatives:
// index 0 value at the left end, 1 slope at the left end, 2 value at the right end, 3 slope
// at the right end.
struct Hermite {
  std::array<double, 4> v, d1, d2;
};

Hermite hermite(double xi, double L) {
  Hermite h;
  const double x2 = xi * xi, x3 = x2 * xi;
  h.v = {1.0 - 3.0 * x2 + 2.0 * x3, L * (xi - 2.0 * x2 + x3), 3.0 * x2 - 2.0 * x3, L * (-x2 + x3)};
  h.d1 = {(-6.0 * xi + 6.0 * x2) / L, 1.0 - 4.0 * xi + 3.0 * x2, (6.0 * xi - 6.0 * x2) / L,
          -2.0 * xi + 3.0 * x2};
  h.d2 = {(-6.0 + 12.0 * xi) / (L * L), (-4.0 + 6.0 * xi) / L, (6.0 - 12.0 * xi) / (L * L),
          (-2.0 + 6.0 * xi) / L};
  return h;
}

// Local dof k = 4·node + type, nodes (a, b) ∈ {(0,0), (1,0), (1,1), (0,1)} (counter-clockwise),
// types w, w_x, w_y, w_xy. Returns for each local dof the Hermite indices (in x, in y).
struct LocalDof {
  int node_a, node_b, hx, hy;
};

std::array<LocalDof, kElementDofs> local_dofs() {
  const std::array<std::array<int, 2>, 4> nodes = {{{0, 0}, {1, 0}, {1, 1}, {0, 1}}};
  std::array<LocalDof, kElementDofs> out{};
  for (int n = 0; n < 4; ++n) {
    const int a = nodes[n][0], b = nodes[n][1];
    // value index 2a, slope index 2a + 1.
    out[4 * n + 0] = {a, b, 2 * a, 2 * b};
    out[4 * n + 1] = {a, b, 2 * a + 1, 2 * b};
    out[4 * n + 2] = {a, b, 2 * a, 2 * b + 1};
    out[4 * n + 3] = {a, b, 2 * a + 1, 2 * b + 1};
  }
  return out;
}

// Shape-function values (and derivatives) of one element at local (ξ, η).
struct ElementShape {
  Eigen::Matrix<double, kElementDofs, 1> N, Nx, Ny, Nxx, Nyy, Nxy;
};

ElementShape element_shape(double xi, double eta, double hx, double hy) {
  static const auto dofs = local_dofs();
  const Hermite X = hermite(xi, hx), Y = hermite(eta, hy);
  ElementShape s;
  for (int k = 0; k < kElementDofs; ++k) {
    const int i = dofs[k].hx, j = dofs[k].hy;
    s.N(k) = X.v[i] * Y.v[j];
    s.Nx(k) = X.d1[i] * Y.v[j];
    s.Ny(k) = X.v[i] * Y.d1[j];
    s.Nxx(k) = X.d2[i] * Y.v[j];
    s.Nyy(k) = X.v[i] * Y.d2[j];
    s.Nxy(k) = X.d1[i] * Y.d1[j];
  }
  return s;
}

using ElementMatrix = Eigen::Matrix<double, kElementDofs, kElementDofs>;

// Element stiffness and mass by 4×4 Gauss–Legendre quadrature, exact for the bicubic
// products (degree ≤ 6 per direction).
void element_matrices(const PlateModelSpec& spec, double hx, double hy, ElementMatrix& Ke,
                      ElementMatrix& Me) {
  const double g1 = std::sqrt(3.0 / 7.0 - 2.0 / 7.0 * std::sqrt(6.0 / 5.0));
  const double g2 = std::sqrt(3.0 / 7.0 + 2.0 / 7.0 * std::sqrt(6.0 / 5.0));
  const double w1 = (18.0 + std::sqrt(30.0)) / 36.0, w2 = (18.0 - std::sqrt(30.0)) / 36.0;
  const std::array<double, 4> gp = {-g2, -g1, g1, g2};
  const std::array<double, 4> gw = {w2, w1, w1, w2};
  const double D = spec.bending_stiffness(), nu = spec.poisson_ratio;
  const double rho_h = spec.density_kg_m3 * spec.thickness_m;
  const double rot =
      spec.rotary_inertia ? spec.density_kg_m3 * std::pow(spec.thickness_m, 3) / 12.0 : 0.0;
  Eigen::Matrix3d Dm;
  Dm << D, nu * D, 0.0, nu * D, D, 0.0, 0.0, 0.0, D * (1.0 - nu) / 2.0;
  Ke.setZero();
  Me.setZero();
  Eigen::Matrix<double, 3, kElementDofs> B;
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) {
      const double xi = 0.5 * (gp[i] + 1.0), eta = 0.5 * (gp[j] + 1.0);
      const double w = 0.25 * gw[i] * gw[j] * hx * hy;  // dA = hx hy dξ dη on [0, 1]²
      const ElementShape s = element_shape(xi, eta, hx, hy);
      B.row(0) = s.Nxx.transpose();
      B.row(1) = s.Nyy.transpose();
      B.row(2) = 2.0 * s.Nxy.transpose();
      Ke.noalias() += w * B.transpose() * Dm * B;
      Me.noalias() += w * rho_h * s.N * s.N.transpose();
      if (rot != 0.0) {
        Me.noalias() += w * rot * (s.Nx * s.Nx.transpose() + s.Ny * s.Ny.transpose());
      }
    }
  }
}

// Shift-and-invert operator y = (K − σM)⁻¹ x for Spectra, by a sparse Cholesky factorization
// (K − σM is positive definite for σ < 0 since K ⪰ 0 and M ≻ 0).
class ShiftInvertCholesky {
 public:
  using Scalar = double;
  ShiftInvertCholesky(const SparseMatrix& K, const SparseMatrix& M) : K_(K), M_(M) {}
  Index rows() const { return K_.rows(); }
  Index cols() const { return K_.cols(); }
  void set_shift(double sigma) {
    const SparseMatrix A = K_ - sigma * M_;
    llt_.compute(A);
    if (llt_.info() != Eigen::Success) {
      throw ComputationError(
          "solve_modes: K − σM is not positive definite (σ = " + std::to_string(sigma) + ")");
    }
  }
  void perform_op(const double* x_in, double* y_out) const {
    Eigen::Map<const Vector> x(x_in, K_.rows());
    Eigen::Map<Vector> y(y_out, K_.rows());
    y = llt_.solve(x);
  }

 private:
  const SparseMatrix& K_;
  const SparseMatrix& M_;
  Eigen::SimplicialLLT<SparseMatrix> llt_;
};

}  // namespace

PlateModelSpec PlateModelSpec::from_config(const StageConfig& c) {
  PlateModelSpec s;
  s.length_x_m = c.length_x_m;
  s.length_y_m = c.length_y_m;
  s.thickness_m = c.thickness_m;
  s.youngs_modulus_pa = c.youngs_modulus_pa;
  s.poisson_ratio = c.poisson_ratio;
  s.density_kg_m3 = c.density_kg_m3;
  s.rotary_inertia = c.rotary_inertia;
  s.elements_x = c.elements_x;
  s.elements_y = c.elements_y;
  return s;
}

double PlateModelSpec::bending_stiffness() const {
  return youngs_modulus_pa * std::pow(thickness_m, 3) /
         (12.0 * (1.0 - poisson_ratio * poisson_ratio));
}

PlateModel::PlateModel(const PlateModelSpec& spec) : spec_(spec) {
  auto positive = [](const char* name, double v) {
    if (!(std::isfinite(v) && v > 0.0)) {
      throw InvalidArgument(std::string(name) + ": expected > 0, got " + std::to_string(v));
    }
  };
  positive("length_x_m", spec.length_x_m);
  positive("length_y_m", spec.length_y_m);
  positive("thickness_m", spec.thickness_m);
  positive("youngs_modulus_pa", spec.youngs_modulus_pa);
  positive("density_kg_m3", spec.density_kg_m3);
  POISE_THROW_UNLESS(
      spec.poisson_ratio > -1.0 && spec.poisson_ratio < 0.5,
      "poisson_ratio: expected in (-1, 0.5), got " + std::to_string(spec.poisson_ratio));
  POISE_THROW_UNLESS(spec.elements_x >= 2 && spec.elements_y >= 2,
                     "elements: expected at least 2 per side, got " +
                         std::to_string(spec.elements_x) + "×" + std::to_string(spec.elements_y));
  const int ex = spec.elements_x, ey = spec.elements_y;
  const double hx = spec.length_x_m / ex, hy = spec.length_y_m / ey;
  ElementMatrix Ke, Me;
  element_matrices(spec, hx, hy, Ke, Me);  // a uniform mesh: the same for every element

  const Index n = static_cast<Index>(kDofsPerNode) * (ex + 1) * (ey + 1);
  static const auto dofs = local_dofs();
  std::vector<Eigen::Triplet<double>> tk, tm;
  tk.reserve(static_cast<std::size_t>(ex) * ey * kElementDofs * kElementDofs);
  tm.reserve(tk.capacity());
  std::array<Index, kElementDofs> g{};
  for (int ej = 0; ej < ey; ++ej) {
    for (int ei = 0; ei < ex; ++ei) {
      for (int k = 0; k < kElementDofs; ++k) {
        const Index node = static_cast<Index>(ej + dofs[k].node_b) * (ex + 1) + ei + dofs[k].node_a;
        g[k] = kDofsPerNode * node + (k % kDofsPerNode);
      }
      for (int a = 0; a < kElementDofs; ++a) {
        for (int b = 0; b < kElementDofs; ++b) {
          tk.emplace_back(g[a], g[b], Ke(a, b));
          tm.emplace_back(g[a], g[b], Me(a, b));
        }
      }
    }
  }
  K_.resize(n, n);
  M_.resize(n, n);
  K_.setFromTriplets(tk.begin(), tk.end());
  M_.setFromTriplets(tm.begin(), tm.end());
}

namespace {

// Element, local coordinates and global dofs of the element containing p.
struct Location {
  std::array<Index, kElementDofs> dofs;
  ElementShape shape;
};

Location locate(const PlateModelSpec& spec, PlatePoint p, bool values_only = false) {
  const double lx = spec.length_x_m, ly = spec.length_y_m;
  const double tol = 1e-12 * std::max(lx, ly);
  if (!(std::abs(p.x_m) <= 0.5 * lx + tol && std::abs(p.y_m) <= 0.5 * ly + tol)) {
    throw InvalidArgument("point (" + std::to_string(p.x_m) + ", " + std::to_string(p.y_m) +
                          ") is off the " + std::to_string(lx) + "×" + std::to_string(ly) +
                          " m plate");
  }
  const int ex = spec.elements_x, ey = spec.elements_y;
  const double hx = lx / ex, hy = ly / ey;
  const double u = (p.x_m + 0.5 * lx) / hx, v = (p.y_m + 0.5 * ly) / hy;
  const int ei = std::clamp(static_cast<int>(std::floor(u)), 0, ex - 1);
  const int ej = std::clamp(static_cast<int>(std::floor(v)), 0, ey - 1);
  const double xi = std::clamp(u - ei, 0.0, 1.0), eta = std::clamp(v - ej, 0.0, 1.0);
  static const auto local = local_dofs();
  Location loc;
  for (int k = 0; k < kElementDofs; ++k) {
    const Index node = static_cast<Index>(ej + local[k].node_b) * (ex + 1) + ei + local[k].node_a;
    loc.dofs[k] = kDofsPerNode * node + (k % kDofsPerNode);
  }
  if (values_only) {
    static const auto ld = local_dofs();
    const Hermite X = hermite(xi, hx), Y = hermite(eta, hy);
    for (int k = 0; k < kElementDofs; ++k) loc.shape.N(k) = X.v[ld[k].hx] * Y.v[ld[k].hy];
  } else {
    loc.shape = element_shape(xi, eta, hx, hy);
  }
  return loc;
}

}  // namespace

Vector PlateModel::interpolation_row(PlatePoint p) const {
  const Location loc = locate(spec_, p);
  Vector row = Vector::Zero(num_dofs());
  for (int k = 0; k < kElementDofs; ++k) row(loc.dofs[k]) += loc.shape.N(k);
  return row;
}

PlateModel::ElementInterpolation PlateModel::element_interpolation(PlatePoint p) const {
  const Location loc = locate(spec_, p, /*values_only=*/true);
  ElementInterpolation e;
  for (int k = 0; k < kElementDofs; ++k) {
    e.dofs[k] = loc.dofs[k];
    e.N[k] = loc.shape.N(k);
  }
  return e;
}

Vector PlateModel::interpolate(const Matrix& Q, PlatePoint p) const {
  require_shape("interpolate: Q", Q, num_dofs(), -1);
  const Location loc = locate(spec_, p);
  Vector out = Vector::Zero(Q.cols());
  for (int k = 0; k < kElementDofs; ++k) out += loc.shape.N(k) * Q.row(loc.dofs[k]).transpose();
  return out;
}

Matrix PlateModel::rigid_shapes() const {
  const int ex = spec_.elements_x, ey = spec_.elements_y;
  const double hx = spec_.length_x_m / ex, hy = spec_.length_y_m / ey;
  Matrix R = Matrix::Zero(num_dofs(), 3);
  for (int j = 0; j <= ey; ++j) {
    for (int i = 0; i <= ex; ++i) {
      const Index base = kDofsPerNode * (static_cast<Index>(j) * (ex + 1) + i);
      const double x = -0.5 * spec_.length_x_m + i * hx, y = -0.5 * spec_.length_y_m + j * hy;
      R(base, 0) = 1.0;       // heave: w = 1
      R(base, 1) = y;         // roll:  w = y
      R(base + 2, 1) = 1.0;   //        w_y = 1
      R(base, 2) = -x;        // pitch: w = −x
      R(base + 1, 2) = -1.0;  //        w_x = −1
    }
  }
  return R;
}

double frequency_parameter(const PlateModelSpec& spec, double omega_rad_s) {
  const double a = spec.length_x_m;
  return omega_rad_s * a * a *
         std::sqrt(spec.density_kg_m3 * spec.thickness_m / spec.bending_stiffness());
}

ModalSolution solve_modes(const PlateModel& model, Index num_flexible, Index dense_limit) {
  const Index n = model.num_dofs();
  const Index max_flexible = n <= dense_limit ? n - 3 : n / 2 - 3;
  POISE_THROW_UNLESS(num_flexible >= 1 && num_flexible <= max_flexible,
                     "solve_modes: num_flexible: expected in [1, " + std::to_string(max_flexible) +
                         "], got " + std::to_string(num_flexible));
  const SparseMatrix& K = model.K();
  const SparseMatrix& M = model.M();
  const Index nev = num_flexible + 3;
  ModalSolution sol;
  Vector evals;
  Matrix evecs;
  if (n <= dense_limit) {
    // Dense generalized symmetric-definite solver (Cholesky of M, then a symmetric QR).
    const Matrix Kd(K), Md(M);
    Eigen::GeneralizedSelfAdjointEigenSolver<Matrix> es(Kd, Md);
    if (es.info() != Eigen::Success) {
      sol.status = ModalStatus::kNotConverged;
      sol.message = "dense generalized eigen-solver failed";
      return sol;
    }
    evals = es.eigenvalues().head(nev);  // ascending
    evecs = es.eigenvectors().leftCols(nev);
  } else {
    // Shift below zero: the rigid modes (ω² = 0) and the lowest flexible ones are then the
    // largest eigenvalues 1/(ω² − σ) of the shift-inverted pencil. σ is minus the estimated
    // first flexible eigenvalue of a free square plate (λ₁ ≈ 13.5).
    const auto& s = model.spec();
    const double a = std::max(s.length_x_m, s.length_y_m);
    const double w1 =
        13.5 / (a * a) * std::sqrt(s.bending_stiffness() / (s.density_kg_m3 * s.thickness_m));
    const double sigma = -w1 * w1;
    ShiftInvertCholesky op(K, M);
    Spectra::SparseSymMatProd<double> bop(M);
    const Index ncv = std::min(n, std::max<Index>(2 * nev + 1, nev + 20));
    Spectra::SymGEigsShiftSolver<ShiftInvertCholesky, Spectra::SparseSymMatProd<double>,
                                 Spectra::GEigsMode::ShiftInvert>
        geigs(op, bop, nev, ncv, sigma);
    geigs.init();
    geigs.compute(Spectra::SortRule::LargestMagn, 1000, 1e-12);
    if (geigs.info() != Spectra::CompInfo::Successful) {
      sol.status = ModalStatus::kNotConverged;
      sol.message = "Spectra shift-invert solver did not converge";
      return sol;
    }
    evals = geigs.eigenvalues();
    evecs = geigs.eigenvectors();
    std::vector<Index> order(static_cast<std::size_t>(evals.size()));
    std::iota(order.begin(), order.end(), Index{0});
    std::sort(order.begin(), order.end(), [&](Index i, Index j) { return evals(i) < evals(j); });
    Vector e2(evals.size());
    Matrix v2(evecs.rows(), evecs.cols());
    for (std::size_t k = 0; k < order.size(); ++k) {
      e2(static_cast<Index>(k)) = evals(order[k]);
      v2.col(static_cast<Index>(k)) = evecs.col(order[k]);
    }
    evals = e2;
    evecs = v2;
  }

  // Rigid-body modes: frequencies below 1e-3 of the highest computed one (which is flexible),
  // and in the span of the exact rigid shapes.
  const double f_max = std::sqrt(std::abs(evals(evals.size() - 1)));
  Index num_rigid = 0;
  while (num_rigid < evals.size() && std::sqrt(std::abs(evals(num_rigid))) < 1e-3 * f_max) {
    ++num_rigid;
  }
  sol.raw_rigid_hz = evals.head(num_rigid).cwiseAbs().cwiseSqrt() / (2.0 * M_PI);
  if (num_rigid != 3) {
    sol.status = ModalStatus::kRigidModesMismatch;
    sol.message = "expected 3 rigid-body modes, found " + std::to_string(num_rigid);
    return sol;
  }
  Matrix R = model.rigid_shapes();
  // M-orthonormalize the exact rigid shapes (Gram–Schmidt in the M inner product).
  for (Index j = 0; j < 3; ++j) {
    for (Index i = 0; i < j; ++i) {
      R.col(j) -= (R.col(i).dot(M * R.col(j))) * R.col(i);
    }
    R.col(j) /= std::sqrt(R.col(j).dot(M * R.col(j)));
  }
  for (Index k = 0; k < 3; ++k) {
    const Vector v = evecs.col(k) / std::sqrt(evecs.col(k).dot(M * evecs.col(k)));
    const Vector r = v - R * (R.transpose() * (M * v));
    const double res = std::sqrt(std::max(0.0, r.dot(M * r)));
    if (res > 1e-6) {
      sol.status = ModalStatus::kRigidModesMismatch;
      sol.message = "rigid-body mode " + std::to_string(k) +
                    " is not a rigid-body shape (M-norm residual " + std::to_string(res) + ")";
      return sol;
    }
  }
  sol.num_rigid = 3;
  sol.omega2.resize(nev);
  sol.shapes.resize(n, nev);
  sol.omega2.head(3).setZero();
  sol.shapes.leftCols(3) = R;
  for (Index k = 3; k < nev; ++k) {
    Vector v = evecs.col(k);
    v -= R * (R.transpose() * (M * v));
    for (Index i = 3; i < k; ++i) v -= (sol.shapes.col(i).dot(M * v)) * sol.shapes.col(i);
    v /= std::sqrt(v.dot(M * v));
    // Sign: the largest-magnitude displacement entry positive.
    Index imax = 0;
    double vmax = 0.0;
    for (Index i = 0; i < n; i += kDofsPerNode) {
      if (std::abs(v(i)) > vmax + 1e-12 * vmax) {
        vmax = std::abs(v(i));
        imax = i;
      }
    }
    if (v(imax) < 0.0) v = -v;
    sol.shapes.col(k) = v;
    sol.omega2(k) = evals(k);
  }
  return sol;
}

}  // namespace poise
