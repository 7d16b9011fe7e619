// The scan path and the closed loop with a moving hood and POI.
#include "poise/stage/scan.h"

#include <gtest/gtest.h>

#include <cmath>

#include "poise/core/error.h"
#include "poise/stage/simulate.h"
#include "poise/stage/stage.h"

namespace poise {
namespace {

const Stage& scan_stage() {
  static const Stage stage(default_stage_config());
  return stage;
}

TEST(ScanPath, MeanderAtConstantSpeedWithContinuousVelocity) {
  ScanSpec s;  // 7 lines over ±0.15 m at 0.25 m/s
  const ScanPath p(s);
  EXPECT_DOUBLE_EQ(p.line_spacing_m(), 0.05);
  const double line = 0.3 / 0.25, turn = M_PI * 0.025 / 0.25;
  EXPECT_NEAR(p.duration_s(), 7 * line + 6 * turn, 1e-12);
  const PlatePoint a = p.position(0.0), b = p.position(p.duration_s());
  EXPECT_DOUBLE_EQ(a.x_m, -0.15);
  EXPECT_DOUBLE_EQ(a.y_m, -0.15);
  EXPECT_NEAR(b.x_m, 0.15, 1e-12);  // 7 lines: the last runs forward again
  EXPECT_NEAR(b.y_m, 0.15, 1e-12);
  // The speed is 0.25 m/s everywhere, and it does not jump (finite differences).
  const double h = 1e-5;
  double vmin = 1e9, vmax = 0.0, jump = 0.0;
  double vx_prev = 0.25, vy_prev = 0.0;
  for (double t = h; t < p.duration_s() - h; t += 1e-3) {
    const PlatePoint q0 = p.position(t - h), q1 = p.position(t + h);
    const double vx = (q1.x_m - q0.x_m) / (2 * h), vy = (q1.y_m - q0.y_m) / (2 * h);
    const double v = std::hypot(vx, vy);
    vmin = std::min(vmin, v);
    vmax = std::max(vmax, v);
    jump = std::max(jump, std::hypot(vx - vx_prev, vy - vy_prev));
    vx_prev = vx;
    vy_prev = vy;
  }
  EXPECT_NEAR(vmin, 0.25, 1e-6);
  EXPECT_NEAR(vmax, 0.25, 1e-6);
  // Centripetal acceleration v²/(Δy/2) = 2.5 m/s²: over 1 ms the velocity turns by 2.5 mm/s.
  EXPECT_LT(jump, 3e-3);
  const auto e = p.extent();
  EXPECT_NEAR(e[0], -0.175, 1e-12);
  EXPECT_NEAR(e[1], 0.175, 1e-12);
  EXPECT_NO_THROW(p.check_on_plate(default_stage_config()));
  const Matrix m = p.sample(10000.0);
  EXPECT_EQ(m.rows(), p.num_samples(10000.0));
  EXPECT_NEAR(m(1, 0) - m(0, 0), 0.25e-4, 1e-15);
}

TEST(ScanPath, RefusesBadSpecsByKey) {
  ScanSpec s;
  s.lines = 0;
  EXPECT_THROW(
      {
        try {
          ScanPath p(s);
        } catch (const InvalidArgument& e) {
          EXPECT_NE(std::string(e.what()).find("scan.lines"), std::string::npos);
          throw;
        }
      },
      InvalidArgument);
  s = ScanSpec{};
  s.speed_m_s = 0.0;
  EXPECT_THROW(ScanPath{s}, InvalidArgument);
  s = ScanSpec{};
  s.x_max_m = s.x_min_m;
  EXPECT_THROW(ScanPath{s}, InvalidArgument);
  s = ScanSpec{};
  s.x_max_m = 0.29;  // the turnaround leaves the 0.6 m plate
  EXPECT_THROW(ScanPath(s).check_on_plate(default_stage_config()), InvalidArgument);
  s = ScanSpec{};
  s.speed_m_s = 1e-9;  // a meander of years
  EXPECT_THROW(ScanPath{s}, InvalidArgument);
  EXPECT_THROW(ScanPath(ScanSpec{}).position(std::nan("")), InvalidArgument);
}

TEST(Stage, ModeShapesIntoASpanMatchTheAllocatingOne) {
  const Stage& s = scan_stage();
  const Index nm = s.omega_rad_s().size();
  std::vector<double> buf(static_cast<size_t>(nm));
  for (const PlatePoint p :
       {PlatePoint{0.12, 0.09}, PlatePoint{-0.3, 0.3}, PlatePoint{0.013, -0.271}}) {
    s.mode_shapes_at(p, buf);
    const Vector ref = s.mode_shapes_at(p);
    for (Index i = 0; i < nm; ++i)
      EXPECT_NEAR(buf[size_t(i)], ref(i), 1e-12 * ref.cwiseAbs().maxCoeff());
  }
  EXPECT_THROW(s.mode_shapes_at(PlatePoint{0.4, 0.0}, buf), InvalidArgument);
  std::vector<double> small(3);
  EXPECT_THROW(s.mode_shapes_at(PlatePoint{0.0, 0.0}, small), InvalidArgument);
}

TEST(Simulate, AMovingPointThatStandsStillIsTheFixedPoint) {
  const Stage& s = scan_stage();
  SimulationScenario sc;
  sc.num_samples = 3000;
  sc.disturbance.constant_n = 1.0;
  sc.disturbance.sines.push_back({0.5, 40.0, 0.0});
  const TimeRecord fixed = simulate_closed_loop(s, sc);
  sc.moving_point = Matrix(sc.num_samples, 2);
  sc.moving_point.col(0).setConstant(s.config().poi.x_m);
  sc.moving_point.col(1).setConstant(s.config().poi.y_m);
  const TimeRecord moving = simulate_closed_loop(s, sc);
  const double scale = fixed.z.cwiseAbs().maxCoeff();
  EXPECT_LT((fixed.z - moving.z).cwiseAbs().maxCoeff(), 1e-10 * scale);
  EXPECT_LT((fixed.y - moving.y).cwiseAbs().maxCoeff(), 1e-10 * fixed.y.cwiseAbs().maxCoeff());
}

TEST(Simulate, TheMovingPointTakesTheForceAndZWhereItIs) {
  // A "moving" point held at a corner of the wafer area gives the fixed simulation with the
  // hood and the POI at that corner, and a z of its own (not the default POI's).
  const Stage& s = scan_stage();
  SimulationScenario sc;
  sc.num_samples = 6000;
  sc.sensor_noise_m = 0.0;
  sc.disturbance.constant_n = 1.0;
  sc.disturbance_at = PlatePoint{0.15, 0.15};
  sc.poi_at = PlatePoint{0.15, 0.15};
  const TimeRecord corner = simulate_closed_loop(s, sc);
  sc.disturbance_at.reset();
  sc.poi_at.reset();
  sc.moving_point = Matrix(sc.num_samples, 2);
  sc.moving_point.col(0).setConstant(0.15);
  sc.moving_point.col(1).setConstant(0.15);
  const TimeRecord moving = simulate_closed_loop(s, sc);
  EXPECT_LT((corner.z - moving.z).cwiseAbs().maxCoeff(), 1e-10 * corner.z.cwiseAbs().maxCoeff());
  sc.moving_point.resize(0, 0);
  const TimeRecord at_poi = simulate_closed_loop(s, sc);
  EXPECT_GT((at_poi.z - moving.z).cwiseAbs().maxCoeff(), 0.1 * corner.z.cwiseAbs().maxCoeff());
  sc.moving_point = Matrix::Constant(sc.num_samples, 2, 0.15);
  sc.moving_point(100, 0) = 0.31;  // off the plate
  EXPECT_THROW(simulate_closed_loop(s, sc), InvalidArgument);
  sc.moving_point = Matrix(10, 2);
  EXPECT_THROW(simulate_closed_loop(s, sc), InvalidArgument);
}

}  // namespace
}  // namespace poise
