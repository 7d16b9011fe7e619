// The position-dependent modal model on a synthetic plate whose mode shapes are known
// polynomials of the position.
#include "poise/ident/position_model.h"

#include <gtest/gtest.h>

#include <cmath>

#include "poise/core/discretize.h"
#include "poise/core/error.h"
#include "poise/core/frf.h"

namespace poise {
namespace {

// Rigid shapes 1, y, −x (scaled) and two flexible modes, torsion x·y and saddle x² − y².
Vector shapes(double x, double y) {
  Vector s(5);
  s << 1.0 / std::sqrt(12.0), y / std::sqrt(0.4), -x / std::sqrt(0.4), 40.0 * x * y,
      8.0 * (x * x - y * y);
  return s;
}

StandardPlant plate_at(double x, double y) {
  const double pts[4][2] = {{0.25, 0.25}, {-0.25, 0.25}, {-0.25, -0.25}, {0.25, -0.25}};
  const double sens[4][2] = {{0.28, 0.15}, {-0.15, 0.28}, {-0.28, -0.15}, {0.15, -0.28}};
  const double f[2] = {120.0, 185.0};
  Matrix A = Matrix::Zero(10, 10), Bu = Matrix::Zero(10, 4), Bd = Matrix::Zero(10, 1),
         Cy = Matrix::Zero(4, 10), Cz = Matrix::Zero(1, 10);
  const Vector sp = shapes(x, y);
  for (Index j = 0; j < 5; ++j) {
    A(2 * j, 2 * j + 1) = 1.0;
    if (j >= 3) {
      const double w = 2 * M_PI * f[j - 3];
      A(2 * j + 1, 2 * j) = -w * w;
      A(2 * j + 1, 2 * j + 1) = -2 * 0.01 * w;
    }
    for (Index i = 0; i < 4; ++i) {
      Bu(2 * j + 1, i) = shapes(pts[i][0], pts[i][1])(j);
      Cy(i, 2 * j) = shapes(sens[i][0], sens[i][1])(j);
    }
    Bd(2 * j + 1, 0) = sp(j);
    Cz(0, 2 * j) = sp(j);
  }
  return StandardPlant::from_blocks(A, Bu, Bd, Cy, Cz, Matrix::Zero(4, 4), Matrix::Zero(4, 1),
                                    Matrix::Zero(1, 4), Matrix::Zero(1, 1));
}

PositionFrf measured_at(double x, double y, const Vector& f) {
  PositionFrf p;
  p.x_m = x;
  p.y_m = y;
  p.frf.frf = frequency_response(c2d(plate_at(x, y).system(), 1e-4), f);
  p.frf.fs_hz = 1e4;
  p.frf.periods = 8;
  return p;
}

PositionFitOptions two_modes() {
  PositionFitOptions o;
  o.fit.num_modes = 2;
  o.fit.rigid_rank = 3;
  return o;
}

TEST(PositionModel, RecoversSharedModesAndInterpolatesTheShapes) {
  const Vector f = Vector::LinSpaced(150, 1.0, 150.0);
  std::vector<PositionFrf> grid;
  for (double y : {-0.15, 0.0, 0.15})
    for (double x : {-0.175, 0.0, 0.175}) grid.push_back(measured_at(x, y, f));
  const PositionModel m = fit_position_model(grid, two_modes());
  ASSERT_EQ(m.num_flexible(), 2);
  EXPECT_EQ(m.rigid_rank(), 3);
  EXPECT_EQ(m.degree_x(), 2);
  EXPECT_EQ(m.degree_y(), 2);
  EXPECT_NEAR(m.freq_hz()(0), 120.0, 1e-4);
  EXPECT_NEAR(m.freq_hz()(1), 185.0, 1e-4);
  EXPECT_NEAR(m.damping()(0), 0.01, 1e-6);
  // Held-out positions: the quadratic shapes are interpolated exactly, so the model matches
  // the FRF there to the fit's accuracy.
  for (const auto& [x, y] : {std::pair{0.0875, 0.075}, {-0.05, -0.11}, {0.16, 0.02}}) {
    std::vector<double> e;
    const double med = position_model_error(m, measured_at(x, y, f), 1.0, 50.0, &e);
    EXPECT_LT(med, 1e-6) << x << ", " << y;
    EXPECT_LT(*std::max_element(e.begin(), e.end()), 1e-4);
    EXPECT_EQ(e.size(), 50u * (4 + 4 + 1));
  }
  // The model's own coordinates: the shared blocks do not move with the position.
  const StandardPlant a = m.plant_at(0.1, 0.1), b = m.plant_at(-0.1, 0.05);
  EXPECT_EQ(a.A(), b.A());
  EXPECT_EQ(Matrix(a.Bu()), Matrix(b.Bu()));
  EXPECT_EQ(Matrix(a.Cy()), Matrix(b.Cy()));
  EXPECT_FALSE(Matrix(a.Bd()).isApprox(Matrix(b.Bd())));
}

TEST(PositionModel, RefusesInconsistentDataAndTooFewPositions) {
  const Vector f = Vector::LinSpaced(60, 1.0, 60.0);
  std::vector<PositionFrf> two = {measured_at(0.0, 0.0, f), measured_at(0.1, 0.0, f)};
  PositionFitOptions o = two_modes();
  o.degree_x = 2;  // three terms along x from two positions
  EXPECT_THROW(fit_position_model(two, o), InvalidArgument);
  std::vector<PositionFrf> lines = {measured_at(0.0, 0.0, f),
                                    measured_at(0.1, 0.0, Vector::LinSpaced(60, 1.0, 61.0))};
  try {
    fit_position_model(lines, two_modes());
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("position 1"), std::string::npos) << e.what();
  }
  EXPECT_THROW(fit_position_model({}, two_modes()), InvalidArgument);
  // Collinear positions determine no y-dependence beyond a constant: degree (1, 0) works.
  const PositionModel m = fit_position_model(two, two_modes());
  EXPECT_EQ(m.degree_x(), 1);
  EXPECT_EQ(m.degree_y(), 0);
}

}  // namespace
}  // namespace poise
