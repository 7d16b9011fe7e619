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
#include "poise/ident/fit.h"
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

namespace poise {
namespace {

// The feedforward gain from the true stage is its rigid-body mass map: k_a = A M e₀ with
// M = diag(m, Jx, Jy) of the FE model, since S reads the rigid DOFs exactly and A applies them.
TEST(AccelerationFeedforward, GainIsTheTrueRigidBodyMassMap) {
  const Stage& stage = stage_with(false);
  const DofFeedback fb = DofFeedback::from_stage(stage);
  const Matrix m_inv = rigid_body_mass_inverse(stage.standard_plant().system().select("u", "y"));
  const Matrix M = controlled_mass_matrix(fb, m_inv);
  const Matrix M_true = stage.rigid_mass_matrix();
  EXPECT_LT((M - M_true).norm(), 1e-7 * M_true.norm()) << M;
  const Vector k = acceleration_feedforward_gain(fb, m_inv);
  const Vector k_true = fb.A * M_true.col(0);
  EXPECT_LT((k - k_true).norm(), 1e-7 * k_true.norm());
  EXPECT_GT(k_true.norm(), 1.0);  // a 12 kg stage: newtons per m/s²
}

// A model with a known M_inv, a compliance D and a resonance: the limit recovers M_inv.
TEST(AccelerationFeedforward, RecoversAKnownMassInverseBesideModesAndCompliance) {
  const Index p = 4, m = 3;
  Matrix M_inv(p, m);
  M_inv << 0.1, 0.02, -0.03, 0.05, 0.2, 0.01, -0.02, 0.04, 0.3, 0.07, 0.06, 0.05;
  // Rank 3 on 4 × 3: the full M_inv is used.
  Matrix D = Matrix::Constant(p, m, 2e-7);
  FittedMode mode;
  mode.freq_hz = 80.0;
  mode.damping = 0.01;
  mode.c = Vector::LinSpaced(p, 1.0, 2.0);
  mode.b = Vector::LinSpaced(m, -1.0, 1.0);
  std::vector<Channel> in = make_channels("u", m, "u"), out = make_channels("y", p, "y");
  const StandardPlant model = realize_modal_model(M_inv, 3, D, {mode}, in, out);
  const Matrix got = rigid_body_mass_inverse(model.system());
  EXPECT_LT((got - M_inv).norm(), 1e-9 * M_inv.norm()) << got;
  // A 1/s term (an integrator in velocity) has no s² limit; a discrete model is refused.
  const StateSpace integrator(Matrix::Zero(1, 1), Matrix::Ones(1, 1), Matrix::Ones(1, 1),
                              Matrix::Zero(1, 1));
  EXPECT_THROW(rigid_body_mass_inverse(integrator), InvalidArgument);
  EXPECT_THROW(rigid_body_mass_inverse(c2d(model.system(), 1e-4)), InvalidArgument);
  // Rank 2 in the controlled coordinates: no mass matrix.
  const Stage& stage = stage_with(false);
  const DofFeedback fb = DofFeedback::from_stage(stage);
  Matrix low = rigid_body_mass_inverse(stage.standard_plant().system().select("u", "y"));
  const Eigen::JacobiSVD<Matrix> svd(low, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Vector sv = svd.singularValues();
  sv(2) = 0.0;
  low = svd.matrixU() * sv.asDiagonal() * svd.matrixV().transpose();
  EXPECT_THROW(acceleration_feedforward_gain(fb, low), InvalidArgument);
  EXPECT_THROW(acceleration_feedforward_gain(fb, Matrix::Zero(2, 2)), InvalidArgument);
}

// With the exact model's feedforward the 2 µm move's servo lag vanishes (to the flexible
// modes' share), with and without the computational delay; the gain adds one input and leaves
// the loop's poles as they are.
class FeedforwardLoop : public ::testing::TestWithParam<bool> {};

TEST_P(FeedforwardLoop, RemovesTheServoLagOfTheMove) {
  const Stage& stage = stage_with(GetParam());
  const double ts = 1.0 / stage.config().fs_hz;
  const StateSpace P = sampled_plant(stage);
  const DofFeedback fb = DofFeedback::from_stage(stage);
  const ObserverDesign exact = design_on(stage.standard_plant(), ts);
  InferentialOptions plain{.blend_hz = 20.0}, ff = plain;
  ff.acceleration_feedforward = acceleration_feedforward_gain(fb, exact);
  InferentialScenario move;
  move.name = "setpoint";
  move.move_height_m = 2e-6;
  move.move_start_s = 0.1;
  move.move_duration_s = 0.1;
  const Index N = 4000;
  const StateSpace k0 = inferential_controller(fb, &exact, plain),
                   k1 = inferential_controller(fb, &exact, ff);
  EXPECT_EQ(k1.num_inputs(), k0.num_inputs() + 1);
  EXPECT_EQ(k1.input_indices("a").size(), 1u);
  const StateSpace l0 = close_inferential_loop(P, k0), l1 = close_inferential_loop(P, k1);
  EXPECT_LT((l0.A() - l1.A()).norm(), 1e-12 * l0.A().norm());  // outside the loop
  const double shift = feedforward_time_shift_s(fb);
  EXPECT_DOUBLE_EQ(shift, (GetParam() ? 1.5 : 0.5) * ts);
  const InferentialRun r0 = run_inferential(l0, move, N, 0.0, 1, 1000, 10, shift);
  const InferentialRun r1 = run_inferential(l1, move, N, 0.0, 1, 1000, 10, shift);
  EXPECT_GT(r0.rms_z, 1e-8);
  EXPECT_LT(r1.rms_z, r0.rms_z / 10);
  // Without the shift (a_ref at t_k) the delayed loop is worse than with it.
  const InferentialRun late = run_inferential(l1, move, N, 0.0, 1, 1000, 10, 0.0);
  EXPECT_GT(late.rms_z, r1.rms_z);
  // The feedforward must match the actuators.
  InferentialOptions bad = plain;
  bad.acceleration_feedforward = Vector::Ones(2);
  EXPECT_THROW(inferential_controller(fb, &exact, bad), InvalidArgument);
}

INSTANTIATE_TEST_SUITE_P(Delay, FeedforwardLoop, ::testing::Values(false, true));

TEST(ThirdOrderMove, AccelerationIsTheSecondDerivative) {
  const double h = 2e-6, t0 = 0.1, T = 0.1, dt = 1e-6;
  const auto p = [&](double t) { return third_order_move(h, t0, T, t); };
  for (double t = t0 + T / 13; t < t0 + T; t += T / 13)
    EXPECT_NEAR(third_order_move_acceleration(h, t0, T, t),
                (p(t + dt) - 2 * p(t) + p(t - dt)) / (dt * dt), 1e-4 * 8 * h / (T * T));
  EXPECT_EQ(third_order_move_acceleration(h, t0, T, t0 - 0.01), 0.0);
  EXPECT_EQ(third_order_move_acceleration(h, t0, T, t0 + T + 0.01), 0.0);
}

}  // namespace
}  // namespace poise
