// The inferential controller on the default stage:
//   - the conventional K closed on the sampled true plant reproduces the stage simulator's loop
//     (same timing, delay, controllers) to rounding;
//   - with an observer whose model is the true plant and no noise, the inferential loop holds
//     the true POI at its setpoint under a constant hood force, where the conventional loop
//     leaves the local deformation;
//   - the third-order move, the loop's stability verdict and the refusals.
#include "poise/control/inferential.h"

#include <gtest/gtest.h>

#include <cmath>

#include "poise/core/discretize.h"
#include "poise/core/error.h"
#include "poise/stage/simulate.h"

namespace poise {
namespace {

const Stage& stage_with(bool delay) {
  static const Stage plain(default_stage_config());
  static const Stage delayed([] {
    StageConfig c = default_stage_config();
    c.computational_delay = true;
    return c;
  }());
  return delay ? delayed : plain;
}

StateSpace sampled_plant(const Stage& s) {
  return c2d(s.standard_plant().system(), 1.0 / s.config().fs_hz);
}

ObserverDesign design_on(const StandardPlant& model, double ts) {
  ObserverTuning t;
  t.r = 1e-22;
  return observer(model, DisturbanceModel::integrator(1), t, ts);
}

class ConventionalLoop : public ::testing::TestWithParam<bool> {};

TEST_P(ConventionalLoop, ReproducesTheStageSimulator) {
  const Stage& stage = stage_with(GetParam());
  const Index N = 3000;
  SimulationScenario sc;
  sc.num_samples = N;
  sc.sensor_noise_m = 0.0;
  sc.disturbance.constant_n = 1.0;
  sc.disturbance.sines.push_back({0.5, 37.0, 0.3});
  const TimeRecord rec = simulate_closed_loop(stage, sc);

  const StateSpace loop = close_inferential_loop(
      sampled_plant(stage), inferential_controller(DofFeedback::from_stage(stage), nullptr));
  InferentialScenario is;
  is.name = "check";
  is.disturbance = sc.disturbance;
  const InferentialRun run = run_inferential(loop, is, N, 0.0, 1, 0, 10);
  const double scale = rec.z.cwiseAbs().maxCoeff();
  ASSERT_GT(scale, 1e-8);
  EXPECT_LT((run.z_error - rec.z.col(0)).cwiseAbs().maxCoeff(), 1e-9 * scale);
  // ẑ of the conventional loop is ẑ_RB = T y.
  const Vector zrb = (rec.y * stage.rigid_body_T().transpose()).col(0);
  EXPECT_LT((run.z_error - run.z_hat_error - zrb).cwiseAbs().maxCoeff(), 1e-9 * scale);
}

INSTANTIATE_TEST_SUITE_P(Delay, ConventionalLoop, ::testing::Values(false, true));

TEST(InferentialLoop, ExactModelHoldsThePoiAtItsSetpoint) {
  const Stage& stage = stage_with(false);
  const double ts = 1.0 / stage.config().fs_hz;
  const StateSpace P = sampled_plant(stage);
  const DofFeedback fb = DofFeedback::from_stage(stage);
  const ObserverDesign exact = design_on(stage.standard_plant(), ts);
  const Index N = 10000, transient = 8000, window = 100;  // the integral action settles in ~0.5 s
  InferentialScenario hood;
  hood.name = "constant";
  hood.disturbance.constant_n = 1.0;
  const InferentialRun conv =
      run_inferential(close_inferential_loop(P, inferential_controller(fb, nullptr)), hood, N, 0.0,
                      1, transient, window);
  const InferentialRun inf =
      run_inferential(close_inferential_loop(P, inferential_controller(fb, &exact)), hood, N, 0.0,
                      1, transient, window);
  // The conventional loop leaves the local deformation at the POI (hundreds of nm per newton).
  EXPECT_GT(conv.rms_z, 1e-7);
  EXPECT_LT(inf.rms_z, 1e-3 * conv.rms_z);
  EXPECT_LT(inf.z_hat_error.tail(N - transient).cwiseAbs().maxCoeff(), 1e-3 * conv.rms_z);

  const LoopStability s = loop_stability(
      P, inferential_controller(fb, &exact),
      margin_grid(ts, stage.modes_hz(), stage.damping().tail(stage.num_flexible_modes())));
  EXPECT_TRUE(s.stable) << s.message;
  EXPECT_LT(s.max_abs_pole, 1.0);
  EXPECT_GT(s.modulus_margin, 0.0);
  EXPECT_NEAR(s.sensitivity_max.maxCoeff(), 1.0 / s.modulus_margin, 1e-9 / s.modulus_margin);
}

TEST(InferentialLoop, FollowsASetpointMove) {
  const Stage& stage = stage_with(false);
  const double ts = 1.0 / stage.config().fs_hz;
  const StateSpace P = sampled_plant(stage);
  const DofFeedback fb = DofFeedback::from_stage(stage);
  const ObserverDesign exact = design_on(stage.standard_plant(), ts);
  InferentialScenario move;
  move.name = "setpoint";
  move.move_height_m = 2e-6;
  move.move_start_s = 0.1;
  move.move_duration_s = 0.1;
  const Index N = 8000;
  const InferentialRun r = run_inferential(
      close_inferential_loop(P, inferential_controller(fb, &exact)), move, N, 0.0, 1, 0, 10);
  EXPECT_DOUBLE_EQ(r.setpoint(N - 1), 2e-6);
  // Settled at the end: the POI at the new height.
  EXPECT_LT(std::abs(r.z_error(N - 1)), 1e-9);
  // On the way the servo lags, by a fraction of the move.
  EXPECT_GT(r.z_error.cwiseAbs().maxCoeff(), 1e-10);
  EXPECT_LT(r.z_error.cwiseAbs().maxCoeff(), 2e-6);
}

TEST(InferentialController, HardwareSystemDropsTheEstimate) {
  const Stage& stage = stage_with(true);
  const DofFeedback fb = DofFeedback::from_stage(stage);
  const ObserverDesign o = design_on(stage.standard_plant(1), fb.ts);
  const StateSpace k = inferential_controller(fb, &o), ku = inferential_controller_u(fb, &o);
  EXPECT_EQ(ku.num_inputs(), stage.ny() + 1);
  EXPECT_EQ(ku.num_outputs(), stage.nu());
  EXPECT_EQ(ku.num_states(), k.num_states());
  EXPECT_EQ((ku.C() - k.C().topRows(stage.nu())).norm(), 0.0);
  // With the delay, u(k) does not depend on y(k).
  EXPECT_EQ(ku.D().norm(), 0.0);
}

TEST(ThirdOrderMove, SmoothFromRestToRest) {
  const double h = 3e-6, t0 = 0.2, T = 0.08;
  EXPECT_EQ(third_order_move(h, t0, T, 0.0), 0.0);
  EXPECT_EQ(third_order_move(h, t0, T, t0), 0.0);
  EXPECT_NEAR(third_order_move(h, t0, T, t0 + T / 2), h / 2, 1e-18);
  EXPECT_EQ(third_order_move(h, t0, T, t0 + T), h);
  EXPECT_EQ(third_order_move(h, t0, T, 1.0), h);
  // Velocity and acceleration by central differences: zero at both ends, continuous, and the
  // peak acceleration 8h/T² at the first quarter.
  const double dt = 1e-6;
  const auto p = [&](double t) { return third_order_move(h, t0, T, t); };
  const auto v = [&](double t) { return (p(t + dt) - p(t - dt)) / (2 * dt); };
  const auto a = [&](double t) { return (p(t + dt) - 2 * p(t) + p(t - dt)) / (dt * dt); };
  EXPECT_NEAR(v(t0), 0.0, 1e-8);
  EXPECT_NEAR(v(t0 + T), 0.0, 1e-8);
  EXPECT_NEAR(a(t0 + T / 4), 8 * h / (T * T), 1e-3 * 8 * h / (T * T));
  EXPECT_NEAR(v(t0 + T / 2), 2 * h / T, 1e-6 * h / T);  // v_max = J T²/16 = 2h/T
  for (double t = t0; t < t0 + T; t += T / 97) EXPECT_GE(v(t + dt), -1e-12);
}

TEST(InferentialController, RefusesMismatches) {
  const Stage& stage = stage_with(false);
  DofFeedback fb = DofFeedback::from_stage(stage);
  const ObserverDesign slow = design_on(stage.standard_plant(0), 2 * fb.ts);
  EXPECT_THROW(inferential_controller(fb, &slow), InvalidArgument);
  DofFeedback bad = fb;
  bad.S = Matrix::Zero(2, stage.ny());
  EXPECT_THROW(inferential_controller(bad, nullptr), InvalidArgument);
  const StateSpace K = inferential_controller(fb, nullptr);
  EXPECT_THROW(close_inferential_loop(stage.standard_plant().system(), K), InvalidArgument);
  InferentialScenario s;
  s.name = "bad";
  const StateSpace loop = close_inferential_loop(sampled_plant(stage), K);
  EXPECT_THROW(run_inferential(loop, s, 100, 0.0, 1, 95, 10), InvalidArgument);
  s.move_height_m = 1e-6;
  EXPECT_THROW(run_inferential(loop, s, 100, 0.0, 1, 0, 10), InvalidArgument);
}

}  // namespace
}  // namespace poise

namespace poise {
namespace {

// The variants on the true-plant observer: blending δ̂ in below 20 Hz keeps the static
// benefit; cancelling the hood force with d̂ (low-passed at 50 Hz) also shrinks the rigid-body
// servo error at 10 Hz, which ẑ feedback with unchanged controllers leaves as it is.
TEST(InferentialVariants, BlendKeepsTheStaticBenefitAndCompensationActsAt10Hz) {
  const Stage& stage = stage_with(false);
  const double ts = 1.0 / stage.config().fs_hz;
  const StateSpace P = sampled_plant(stage);
  const DofFeedback fb = DofFeedback::from_stage(stage);
  const ObserverDesign exact = design_on(stage.standard_plant(), ts);
  const Index N = 10000, transient = 8000, window = 100;
  const auto run = [&](const ObserverDesign* o, const InferentialOptions& v, double c, double a) {
    InferentialScenario s;
    s.name = "hood";
    s.disturbance.constant_n = c;
    if (a > 0) s.disturbance.sines.push_back({a, 10.0, 0.0});
    return run_inferential(close_inferential_loop(P, inferential_controller(fb, o, v)), s, N, 0.0,
                           1, transient, window)
        .rms_z;
  };
  const InferentialOptions blend{.blend_hz = 20.0};
  const InferentialOptions dob{
      .blend_hz = 20.0, .compensate_disturbance = true, .compensation_hz = 50.0};
  EXPECT_LT(run(&exact, blend, 1.0, 0.0), 1e-3 * run(nullptr, {}, 1.0, 0.0));
  const double conv10 = run(nullptr, {}, 0.0, 1.0);
  EXPECT_GT(run(&exact, blend, 0.0, 1.0), 0.8 * conv10);  // the servo error stays
  EXPECT_LT(run(&exact, dob, 0.0, 1.0), 0.5 * conv10);
  // The compensation needs an observer.
  EXPECT_THROW(inferential_controller(fb, nullptr, dob), InvalidArgument);
  EXPECT_THROW(inferential_controller(fb, &exact, {.blend_hz = -1.0}), InvalidArgument);
}

}  // namespace
}  // namespace poise
