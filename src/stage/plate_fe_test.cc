// Free-free plate FE model: classical frequency parameters, convergence, rigid-body modes,
// mass and inertia, orthogonality, interpolation.
#include "poise/stage/plate_fe.h"

#include <gtest/gtest.h>

#include <cmath>

#include "poise/core/error.h"

namespace poise {
namespace {

// Completely free square plate, ν = 0.3: λ = ω a² √(ρh/D) of the first eight flexible modes.
// A. W. Leissa, "The free vibration of rectangular plates", J. Sound Vib. 31(3), 1973,
// Table 12 (completely free, a/b = 1, ν = 0.3), also Leissa, NASA SP-160 (1969), Table 4.80;
// modes 4/5 and 6/7 are double (symmetric/antisymmetric pairs).
constexpr double kLeissaFreeSquare[8] = {13.468, 19.596, 24.270, 34.801,
                                         34.801, 61.093, 61.093, 63.686};

PlateModelSpec thin_square(int elements) {
  PlateModelSpec s;
  s.length_x_m = 1.0;
  s.length_y_m = 1.0;
  s.thickness_m = 0.01;
  s.youngs_modulus_pa = 70e9;
  s.poisson_ratio = 0.3;
  s.density_kg_m3 = 2700.0;
  s.rotary_inertia = false;  // classical Kirchhoff plate, as in the reference values
  s.elements_x = elements;
  s.elements_y = elements;
  return s;
}

Vector lambdas(const PlateModelSpec& spec, Index num_flexible) {
  const PlateModel model(spec);
  const ModalSolution sol = solve_modes(model, num_flexible);
  EXPECT_EQ(sol.status, ModalStatus::kSuccess) << sol.message;
  Vector lam(num_flexible);
  for (Index i = 0; i < num_flexible; ++i) {
    lam(i) = frequency_parameter(spec, std::sqrt(sol.omega2(3 + i)));
  }
  return lam;
}

TEST(PlateFe, FreeSquarePlateMatchesLeissaAtDefaultMesh) {
  const StageConfig def = default_stage_config();
  const Vector lam = lambdas(thin_square(def.elements_x), 8);
  for (int i = 0; i < 8; ++i) {
    // The requirement is 1 %; the BFS mesh achieves better than 0.1 % (converged values
    // 13.4682 19.5962 24.2702 34.8010 34.8010 61.0937 61.0937 63.6866 on 24×24).
    EXPECT_NEAR(lam(i) / kLeissaFreeSquare[i], 1.0, 0.001) << "mode " << i + 1 << ": " << lam(i);
  }
}

TEST(PlateFe, ConvergesFromAboveUnderRefinement) {
  // Nested conforming meshes: each frequency decreases monotonically with refinement, and
  // the error against the reference shrinks.
  const Vector l4 = lambdas(thin_square(4), 8);
  const Vector l8 = lambdas(thin_square(8), 8);
  const Vector l16 = lambdas(thin_square(16), 8);
  for (int i = 0; i < 8; ++i) {
    EXPECT_GE(l4(i), l8(i) * (1.0 - 1e-9)) << "mode " << i + 1;
    EXPECT_GE(l8(i), l16(i) * (1.0 - 1e-9)) << "mode " << i + 1;
    EXPECT_LT(std::abs(l16(i) - kLeissaFreeSquare[i]),
              std::abs(l4(i) - kLeissaFreeSquare[i]) + 1e-3)
        << "mode " << i + 1;
  }
}

TEST(PlateFe, ExactlyThreeRigidModesOrthonormalShapes) {
  const PlateModel model(PlateModelSpec::from_config(default_stage_config()));
  const ModalSolution sol = solve_modes(model, 20);
  ASSERT_EQ(sol.status, ModalStatus::kSuccess) << sol.message;
  EXPECT_EQ(sol.num_rigid, 3);
  ASSERT_EQ(sol.raw_rigid_hz.size(), 3);
  const double f1 = std::sqrt(sol.omega2(3)) / (2 * M_PI);
  EXPECT_LT(sol.raw_rigid_hz.maxCoeff(), 1e-3 * f1);
  EXPECT_GT(f1, 10.0);
  const Matrix& P = sol.shapes;
  const Matrix MtM = P.transpose() * (model.M() * P);
  const Matrix KtK = P.transpose() * (model.K() * P);
  EXPECT_LT((MtM - Matrix::Identity(23, 23)).cwiseAbs().maxCoeff(), 1e-9);
  Matrix W = sol.omega2.asDiagonal();
  EXPECT_LT((KtK - W).cwiseAbs().maxCoeff(), 1e-7 * sol.omega2.maxCoeff());
  for (Index i = 4; i < 23; ++i) EXPECT_GE(sol.omega2(i), sol.omega2(i - 1));
}

TEST(PlateFe, MassAndInertiaEqualThePlate) {
  PlateModelSpec spec = PlateModelSpec::from_config(default_stage_config());
  spec.length_y_m = 0.5;  // rectangular, so that Jx and Jy differ
  spec.elements_y = 10;
  const PlateModel model(spec);
  const Matrix R = model.rigid_shapes();
  const Matrix MR = R.transpose() * (model.M() * R);
  const double m = spec.density_kg_m3 * spec.thickness_m * spec.length_x_m * spec.length_y_m;
  const double h = spec.thickness_m;
  EXPECT_NEAR(MR(0, 0), m, 1e-12 * m);
  // Solid plate: Jx = m (Ly² + h²)/12 about the x axis, Jy = m (Lx² + h²)/12.
  EXPECT_NEAR(MR(1, 1), m * (spec.length_y_m * spec.length_y_m + h * h) / 12.0, 1e-12 * m);
  EXPECT_NEAR(MR(2, 2), m * (spec.length_x_m * spec.length_x_m + h * h) / 12.0, 1e-12 * m);
  EXPECT_NEAR(MR(0, 1), 0.0, 1e-12 * m);
  EXPECT_NEAR(MR(0, 2), 0.0, 1e-12 * m);
  EXPECT_NEAR(MR(1, 2), 0.0, 1e-12 * m);
  // Rigid shapes are stress-free.
  EXPECT_LT((model.K() * R).cwiseAbs().maxCoeff(), 1e-9 * spec.bending_stiffness());
}

TEST(PlateFe, SparseSolverAgreesWithDense) {
  const PlateModelSpec spec = thin_square(6);
  const PlateModel model(spec);
  const ModalSolution a = solve_modes(model, 10);
  const ModalSolution b = solve_modes(model, 10, /*dense_limit=*/100000);
  ASSERT_EQ(a.status, ModalStatus::kSuccess) << a.message;
  ASSERT_EQ(b.status, ModalStatus::kSuccess) << b.message;
  for (Index i = 3; i < 13; ++i) EXPECT_NEAR(a.omega2(i) / b.omega2(i), 1.0, 1e-9) << i;
}

TEST(PlateFe, InterpolationReproducesRigidShapesAnywhere) {
  const PlateModel model(PlateModelSpec::from_config(default_stage_config()));
  const Matrix R = model.rigid_shapes();
  for (PlatePoint p : {PlatePoint{0.123, -0.0456}, PlatePoint{-0.3, 0.3}, PlatePoint{0.0, 0.0},
                       PlatePoint{0.2999, -0.17}}) {
    const Vector w = model.interpolate(R, p);
    EXPECT_NEAR(w(0), 1.0, 1e-12);
    EXPECT_NEAR(w(1), p.y_m, 1e-12);
    EXPECT_NEAR(w(2), -p.x_m, 1e-12);
    EXPECT_NEAR(model.interpolation_row(p).dot(R.col(1)), p.y_m, 1e-12);
  }
  EXPECT_THROW(model.interpolate(R, PlatePoint{0.31, 0.0}), InvalidArgument);
}

TEST(PlateFe, RejectsBadSpecs) {
  PlateModelSpec s = thin_square(8);
  s.thickness_m = -0.01;
  EXPECT_THROW(PlateModel{s}, InvalidArgument);
  s = thin_square(1);
  EXPECT_THROW(PlateModel{s}, InvalidArgument);
}

}  // namespace
}  // namespace poise
