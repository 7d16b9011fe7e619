#include "poise/observer/observer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <span>

#include "poise/core/error.h"
#include "poise/core/frf.h"
#include "poise/linalg/gains.h"
#include "poise/observer/scheduled.h"
#include "poise/stage/simulate.h"
#include "poise/stage/stage.h"
#include "test_plant.h"

// Allocation counter for the zero-allocation test of ObserverRuntime::step.
namespace {
std::atomic<long> g_allocations{0};
}
void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace poise {
namespace {

const Stage& default_stage() {
  static const Stage stage(default_stage_config());
  return stage;
}

// A small continuous standard plant: two rigid modes (heave, pitch) and one flexible mode,
// two actuators, two sensors, one disturbance.
TEST(Augment, BlocksFollowEquation12) {
  const auto p = test_plant();
  const auto a = augment(p, DisturbanceModel::integrator(1));
  ASSERT_EQ(a.A.rows(), 7);
  EXPECT_EQ(a.nx, 6);
  EXPECT_EQ(a.na, 1);
  EXPECT_TRUE(a.A.topRightCorner(6, 1).isApprox(p.Bd()));
  EXPECT_EQ(a.A(6, 6), 0.0);
  EXPECT_EQ(a.Bw(6, 0), 1.0);
  EXPECT_EQ(a.Cd(0, 6), 1.0);
  EXPECT_EQ(a.Bu(6, 0), 0.0);
  EXPECT_THROW(augment(p, DisturbanceModel::integrator(2)), InvalidArgument);
}

TEST(Design, ContinuousGainIsTheKalmanGainAndStable) {
  const auto p = test_plant();
  ObserverTuning t;
  t.r = 1e-22;
  t.q = 1.0;
  t.q_s = 1e-8;
  const auto d = observer(p, DisturbanceModel::integrator(1), t, 1e-4);
  ASSERT_TRUE(d.ok()) << d.message;
  for (Index i = 0; i < d.poles.size(); ++i) EXPECT_LT(d.poles(i).real(), 0.0);
  for (Index i = 0; i < d.discrete_poles.size(); ++i) EXPECT_LT(std::abs(d.discrete_poles(i)), 1.0);
  // L from lqe with G = I and the same Qn.
  const auto& a = d.plant;
  const Matrix Qn = a.Bw * a.Bw.transpose() * t.q + t.q_s * a.Bu * a.Bu.transpose();
  const auto k = lqe(a.A, Matrix::Identity(7, 7), a.Cy, Qn, t.r * Matrix::Identity(2, 2));
  EXPECT_LT((k.K - d.L).norm(), 1e-6 * d.L.norm());
  // Relative residual of (13).
  const Matrix res =
      d.X * a.A.transpose() + a.A * d.X - d.X * a.Cy.transpose() * a.Cy * d.X / t.r + Qn;
  const double scale =
      Qn.norm() + 2 * a.A.norm() * d.X.norm() + d.X.squaredNorm() * a.Cy.squaredNorm() / t.r;
  EXPECT_LT(res.norm() / scale, 1e-10);
}

TEST(Design, DiscreteAgreesWithContinuousBelowATenthOfTheSampleRate) {
  const auto p = test_plant();
  ObserverTuning t;
  t.r = 1e-20;
  const double ts = 1e-4;
  const auto d = observer(p, DisturbanceModel::integrator(1), t, ts);
  const StateSpace oc = continuous_observer_system(d);
  const StateSpace od = discrete_observer_system(d);
  // Compare the y → [ẑ; d̂] transfer (the u path of the discrete observer carries the held
  // input, one sample later by construction).
  const Vector f = logspace_hz(0.5, 1000.0, 30);
  const auto fc = frequency_response(oc.subsystem({2, 3}, {0, 1}), f);
  const auto fd = frequency_response(od.subsystem({2, 3}, {0, 1}), f);
  // Sampling costs a half-sample delay, so the two agree to first order in ωTs: the relative
  // difference stays below ωTs (twice the half-sample figure) up to a tenth of the sample rate,
  // and levels off towards DC at the small difference between the discrete and the continuous
  // Kalman gains (1e-3).
  for (Index k = 0; k < f.size(); ++k) {
    const double err = (fc.at(k) - fd.at(k)).norm() / fc.at(k).norm();
    const double wts = 2 * M_PI * f(k) * ts;
    EXPECT_LT(err, 1e-3 + wts) << f(k) << " Hz";
  }
}

TEST(Design, BadDesignsAreRefusedClearly) {
  const auto p = test_plant();
  ObserverTuning t;
  t.r = 0.0;
  EXPECT_THROW(design_observer(p, DisturbanceModel::integrator(1), t, 1e-4), InvalidArgument);
  t.r = -1;
  try {
    design_observer(p, DisturbanceModel::integrator(1), t, 1e-4);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("r: expected a positive"), std::string::npos);
  }
  t.r = 1e-22;
  // A disturbance that reaches no sensor.
  const auto q = StandardPlant::from_blocks(p.A(), p.Bu(), Matrix::Zero(6, 1), p.Cy(), p.Cz(),
                                            p.Dyu(), p.Dyd(), p.Dzu(), p.Dzd());
  const auto d1 = design_observer(q, DisturbanceModel::integrator(1), t, 1e-4);
  EXPECT_EQ(d1.status, ObserverStatus::kNotDetectable);
  EXPECT_NE(d1.message.find("d1 reaches no sensor"), std::string::npos) << d1.message;
  EXPECT_THROW(observer(q, DisturbanceModel::integrator(1), t, 1e-4), ObserverDesignError);
  // Sensors that cannot see the rigid-body mode: the augmentation is not detectable.
  Matrix Cy = p.Cy();
  Cy.col(0).setZero();
  const auto blind = StandardPlant::from_blocks(p.A(), p.Bu(), p.Bd(), Cy, p.Cz(), p.Dyu(), p.Dyd(),
                                                p.Dzu(), p.Dzd());
  const auto d2 = design_observer(blind, DisturbanceModel::integrator(1), t, 1e-4);
  EXPECT_EQ(d2.status, ObserverStatus::kNotDetectable);
  EXPECT_NE(d2.message.find("not detectable"), std::string::npos) << d2.message;
  // The unseen rigid-body pair (two eigenvalues at s = 0) is named once.
  const std::string clause = "the mode at s = 0+0j (0 Hz) of the plant cannot be seen from y";
  const size_t at = d2.message.find(clause);
  ASSERT_NE(at, std::string::npos) << d2.message;
  EXPECT_EQ(d2.message.find(clause, at + 1), std::string::npos) << d2.message;
  // Without actuator noise one disturbance force cannot drive both rigid-body double
  // integrators: the filter Riccati equation has no stabilizing solution.
  t.q_s = 0.0;
  const auto d3 = design_observer(p, DisturbanceModel::integrator(1), t, 1e-4);
  EXPECT_EQ(d3.status, ObserverStatus::kNotStabilizable) << d3.message;
  // Decided by the structural test at s = 0, not by the Riccati solver's rounding.
  EXPECT_NE(d3.message.find("does not reach 1 of the"), std::string::npos) << d3.message;
}

TEST(Runtime, StepDoesNotAllocate) {
  const auto d = observer(test_plant(), DisturbanceModel::integrator(1), ObserverTuning{}, 1e-4);
  ObserverRuntime rt(d);
  Vector u = Vector::Constant(2, 0.1), y = Vector::Constant(2, 1e-9);
  rt.step(u, y);
  const long before = g_allocations.load();
  for (int k = 0; k < 1000; ++k) rt.step(u, y);
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_TRUE(rt.z_hat().allFinite());
}

TEST(Runtime, MatchesTheDiscreteObserverSystem) {
  const auto d = observer(test_plant(), DisturbanceModel::integrator(1), ObserverTuning{}, 1e-4);
  ObserverRuntime rt(d);
  Matrix u = Matrix::Random(200, 2), y = 1e-6 * Matrix::Random(200, 2);
  const Matrix out = rt.run(u, y);
  // The StateSpace form fed with [u(k−1), y(k)].
  const StateSpace od = discrete_observer_system(d);
  Vector xi = Vector::Zero(od.num_states());
  Vector in(4);
  for (Index k = 0; k < 200; ++k) {
    in << (k > 0 ? u(k - 1, 0) : 0.0), (k > 0 ? u(k - 1, 1) : 0.0), y(k, 0), y(k, 1);
    const Vector o = od.C() * xi + od.D() * in;
    EXPECT_NEAR(o(0), out(k, 0), 1e-9 * (1e-6 + std::abs(out(k, 0))));
    EXPECT_NEAR(o(1), out(k, 1), 1e-9 * (1.0 + std::abs(out(k, 1))));
    xi = od.A() * xi + od.B() * in;
  }
}

// The runtime against the StateSpace form fed with [u(k−1), y(k)]: the same recursion in the
// unfolded products, equal to rounding.
void expect_runtime_matches_the_discrete_observer_system(const ObserverDesign& d) {
  ObserverRuntime rt(d);
  const Index N = 300, nu = d.nu(), ny = d.ny();
  Matrix u = Matrix::Random(N, nu), y = 1e-6 * Matrix::Random(N, ny);
  const Matrix out = rt.run(u, y);
  const StateSpace od = discrete_observer_system(d);
  Vector xi = Vector::Zero(od.num_states()), in(nu + ny);
  double scale = 0.0;
  for (Index k = 0; k < N; ++k) scale = std::max(scale, out.row(k).cwiseAbs().maxCoeff());
  for (Index k = 0; k < N; ++k) {
    in << (k > 0 ? Vector(u.row(k - 1).transpose()) : Vector::Zero(nu)), y.row(k).transpose();
    const Vector o = od.C() * xi + od.D() * in;
    for (Index j = 0; j < o.size(); ++j)
      ASSERT_NEAR(o(j), out(k, j), 1e-9 * scale) << "sample " << k << ", output " << j;
    xi = od.A() * xi + od.B() * in;
  }
  EXPECT_LT((rt.state() - xi).norm(), 1e-9 * xi.norm());
}

TEST(Runtime, ObserversOfTheDefaultStageSizesMatchTheDiscreteObserverSystem) {
  // Four actuators and sensors, one POI, one disturbance: the sizes of the P1/P2 observers of
  // the default stage (the runtime's fixed-size kernels), here on the rigid body plus 0, 1 or 2
  // flexible modes and a 1- or 2-state disturbance model (n = 7 … 11; 11 takes the kernel
  // with sizes at run time).
  const Stage& stage = default_stage();
  ObserverTuning t;
  t.r = 1e-21;
  const double ts = 1.0 / stage.config().fs_hz;
  for (Index modes : {0, 1, 2}) {
    const StandardPlant p = stage.standard_plant(modes);
    SCOPED_TRACE("flexible modes " + std::to_string(modes));
    expect_runtime_matches_the_discrete_observer_system(
        observer(p, DisturbanceModel::integrator(1), t, ts));
    expect_runtime_matches_the_discrete_observer_system(
        observer(p, DisturbanceModel::low_pass(1, 5.0), t, ts));
  }
}

// An observer of the default stage's standard plant with @p modes flexible modes and an
// integrator disturbance model, discrete at the stage's sample rate.
ObserverDesign stage_observer(Index modes, double r) {
  const Stage& stage = default_stage();
  ObserverTuning t;
  t.r = r;
  return observer(stage.standard_plant(modes), DisturbanceModel::integrator(1), t,
                  1.0 / stage.config().fs_hz);
}

TEST(Runtime, StepIsDeterministicAndResetRestarts) {
  const auto d = stage_observer(1, 1e-21);
  ObserverRuntime rt(d);
  Matrix u = Matrix::Random(200, 4), y = 1e-6 * Matrix::Random(200, 4);
  const Matrix a = rt.run(u, y);
  rt.reset();
  const Matrix b = rt.run(u, y);
  EXPECT_EQ((a - b).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_THROW(rt.step(Vector::Zero(3), Vector::Zero(4)), InvalidArgument);
  // The fixed-size kernel does not allocate either.
  const Vector uk = Vector::Constant(4, 0.1), yk = Vector::Constant(4, 1e-9);
  rt.step(uk, yk);
  const long before = g_allocations.load();
  for (int k = 0; k < 1000; ++k) rt.step(uk, yk);
  EXPECT_EQ(g_allocations.load() - before, 0);
}

TEST(Runtime, CopiesAreIndependentAndMovesKeepTheEstimate) {
  const auto d = stage_observer(1, 1e-21);
  ObserverRuntime a(d);
  const Vector u = Vector::Constant(4, 0.1), y = Vector::Constant(4, 1e-6);
  for (int k = 0; k < 20; ++k) a.step(u, y);
  ObserverRuntime b = a;  // a copy of the estimate so far
  EXPECT_EQ(b.state(), a.state());
  for (int k = 0; k < 5; ++k) b.step(u, -y);
  EXPECT_NE(b.z_hat()(0), a.z_hat()(0));  // a did not move with b
  const Vector za = a.z_hat();
  ObserverRuntime c = std::move(a);
  EXPECT_EQ(c.z_hat()(0), za(0));
  c = b;
  EXPECT_EQ(c.state(), b.state());
  EXPECT_EQ(c.kernel(), b.kernel());
  EXPECT_FALSE(c.kernel().empty());
}

TEST(Runtime, PlainArraysAndEigenVectorsStepAlike) {
  // A real-time loop's buffers (spans of plain arrays) and Eigen vectors take the same path;
  // a span of the wrong length is refused by name and leaves the estimate as it was.
  const auto d = stage_observer(1, 1e-21);
  ObserverRuntime a(d), b(d);
  double u[4] = {0.1, -0.2, 0.05, 0.3}, y[4] = {1e-6, -2e-6, 5e-7, 0.0};
  for (int k = 0; k < 50; ++k) {
    a.step(std::span<const double>(u), std::span<const double>(y));
    b.step(Eigen::Map<const Vector>(u, 4), Eigen::Map<const Vector>(y, 4));
    ASSERT_EQ(a.z_hat()(0), b.z_hat()(0)) << "sample " << k;
    ASSERT_EQ(a.d_hat()(0), b.d_hat()(0)) << "sample " << k;
    u[k % 4] = -u[k % 4];
  }
  const Vector before = a.state();
  try {
    a.step(std::span<const double>(u, 3), std::span<const double>(y));
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("u_prev of 4"), std::string::npos) << e.what();
  }
  EXPECT_EQ((a.state() - before).cwiseAbs().maxCoeff(), 0.0);
}

TEST(Runtime, ModalAndDenseRealizationsAgree) {
  // The default stage's P2-size observer (rigid body, one flexible mode, an integrator): the
  // modal form is chosen, well conditioned after scaling the states, and gives the dense
  // form's estimates, state and reset to rounding.
  const auto d = stage_observer(1, 1e-22);
  ObserverRuntime modal(d), dense(d, ObserverRealization::kDense);
  ASSERT_EQ(modal.realization(), ObserverRealization::kModal);
  ASSERT_EQ(dense.realization(), ObserverRealization::kDense);
  EXPECT_LT(modal.modal_condition_number(), 1e6);
  EXPECT_EQ(dense.realization_flops_per_step(), dense.flops_per_step());
  // n(nu + ny) + n + 2·pairs + (nz + nd)(n + nu + ny) with n = 9, at most four pairs.
  EXPECT_LE(modal.realization_flops_per_step(), 9 * 8 + 9 + 8 + 2 * 17);
  EXPECT_LT(modal.realization_flops_per_step(), modal.flops_per_step());
  const Index N = 2000;
  const Matrix u = 0.1 * Matrix::Random(N, 4), y = 1e-6 * Matrix::Random(N, 4);
  const Matrix a = modal.run(u, y), b = dense.run(u, y);
  for (Index c = 0; c < a.cols(); ++c) {
    const double scale = b.col(c).cwiseAbs().maxCoeff();
    ASSERT_GT(scale, 0.0);
    EXPECT_LE((a.col(c) - b.col(c)).cwiseAbs().maxCoeff(), 1e-10 * scale) << "output " << c;
  }
  EXPECT_LE((modal.state() - dense.state()).norm(), 1e-10 * dense.state().norm());
  // reset(x0) sets the state in the design's coordinates.
  const Vector x0 = dense.state();
  modal.reset(x0);
  EXPECT_LE((modal.state() - x0).norm(), 1e-13 * x0.norm());
  // A wrongly sized x0 is refused and leaves the state as it was.
  EXPECT_THROW(modal.reset(Vector::Zero(3)), InvalidArgument);
  EXPECT_LE((modal.state() - x0).norm(), 1e-13 * x0.norm());
  modal.step(u.row(0).transpose(), y.row(0).transpose());
  dense.reset(x0);
  dense.step(u.row(0).transpose(), y.row(0).transpose());
  EXPECT_LE(std::abs(modal.z_hat()(0) - dense.z_hat()(0)),
            1e-10 * std::abs(dense.z_hat()(0)) + 1e-20);
}

TEST(Runtime, ModalRealizationRefusedBeyondTheKernelSizes) {
  // 14 flexible modes: 6 + 28 + 1 states and two outputs, more rows than the modal kernels
  // hold (four SIMD packets). The default falls back to the dense product; asking for the
  // modal form is refused by name.
  const auto d = stage_observer(14, 1e-22);
  ObserverRuntime rt(d);
  EXPECT_EQ(rt.realization(), ObserverRealization::kDense);
  try {
    ObserverRuntime m(d, ObserverRealization::kModal);
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("modal"), std::string::npos) << e.what();
  }
  expect_runtime_matches_the_discrete_observer_system(d);
}

TEST(Stage, ExactModelConstantDisturbanceSettlesToTheNoiseLevel) {
  const Stage& stage = default_stage();
  const StandardPlant plant = stage.standard_plant();
  const double fs = stage.config().fs_hz;
  ObserverTuning t;
  t.r = 1e-22;  // 1 nm at 10 kHz
  const auto d = observer(plant, DisturbanceModel::integrator(1), t, 1.0 / fs);
  SimulationScenario sc;
  sc.num_samples = 5000;
  sc.sensor_noise_m = 1e-9;
  sc.disturbance.constant_n = 1.0;
  const TimeRecord rec = simulate_closed_loop(stage, sc);
  ObserverRuntime rt(d);
  const Matrix est = rt.run(rec.u, rec.y);
  const Index settle = 2500;
  const Vector ez =
      rec.z.col(0).tail(rec.num_samples() - settle) - est.col(0).tail(rec.num_samples() - settle);
  const Vector ez_rb =
      rec.z.col(0).tail(rec.num_samples() - settle) -
      (rec.y * stage.rigid_body_T().transpose()).col(0).tail(rec.num_samples() - settle);
  const double rms = std::sqrt(ez.squaredNorm() / ez.size());
  const double rms_rb = std::sqrt(ez_rb.squaredNorm() / ez_rb.size());
  const double mean = ez.mean();
  // The rigid-body estimate carries the static deflection; the observer only noise.
  EXPECT_LT(rms, 3e-9) << "observer RMS " << rms << " rigid-body RMS " << rms_rb;
  EXPECT_LT(std::abs(mean), 1e-9);
  EXPECT_GT(rms_rb, 10 * rms);
  // d̂ converges to the applied force.
  EXPECT_NEAR(est.col(1).tail(1000).mean(), 1.0, 0.02);
}

// The test plant with the hood force's input and the POI's output moving with the position:
// B_d and C_z scaled and tilted along x and y, the states the same everywhere.
StandardPlant moving_plant(double x, double y) {
  const StandardPlant p = test_plant();
  Matrix Bd = p.Bd(), Cz = p.Cz();
  Bd(5, 0) *= 1.0 + 2.0 * x;
  Bd(3, 0) += 0.1 * y;
  Cz(0, 4) *= 1.0 - 1.5 * y;
  Cz(0, 2) += x;
  return StandardPlant::from_blocks(p.A(), p.Bu(), Bd, p.Cy(), Cz, p.Dyu(), p.Dyd(), p.Dzu(),
                                    p.Dzd());
}

Vector grid(double lo, double hi, Index n) { return Vector::LinSpaced(n, lo, hi); }

TEST(Scheduled, WithoutPositionDependenceItIsTheFixedObserver) {
  ObserverTuning t;
  t.r = 1e-18;
  const auto sd =
      design_scheduled_observer([](double, double) { return test_plant(); }, grid(-0.1, 0.1, 5),
                                grid(-0.1, 0.1, 3), DisturbanceModel::integrator(1), t, 1e-4);
  ASSERT_EQ(sd.designs.size(), 15u);
  ScheduledObserverRuntime srt(sd);
  ObserverRuntime fixed(sd.designs.front());
  const Index N = 600;
  Matrix u = Matrix::Random(N, 2), y = 1e-6 * Matrix::Random(N, 2), pos(N, 2);
  for (Index k = 0; k < N; ++k)
    pos.row(k) << -0.12 + 0.24 * double(k) / N, 0.1 * std::sin(0.02 * k);
  const Matrix a = srt.run(u, y, pos), b = fixed.run(u, y);
  EXPECT_GT(srt.switches(), 4);  // the path crosses the grid's cells
  const double scale = b.col(0).cwiseAbs().maxCoeff();
  // The hand-over goes through V⁻¹ of another runtime: equal to rounding.
  EXPECT_LT((a.col(0) - b.col(0)).cwiseAbs().maxCoeff(), 1e-9 * scale);
}

TEST(Scheduled, UsesTheNearestDesignAndCarriesTheStateOver) {
  ObserverTuning t;
  t.r = 1e-18;
  const Vector gx = grid(-0.2, 0.2, 5), gy = grid(-0.1, 0.1, 3);
  const auto sd =
      design_scheduled_observer(moving_plant, gx, gy, DisturbanceModel::integrator(1), t, 1e-4);
  ScheduledObserverRuntime srt(sd);
  EXPECT_DOUBLE_EQ(srt.tolerance_x_m(), 0.05);
  EXPECT_DOUBLE_EQ(srt.tolerance_y_m(), 0.05);
  srt.reset(0.0, 0.0);
  EXPECT_EQ(srt.current(), 2 + 5 * 1);
  const Vector u = Vector::Constant(2, 0.1), y = Vector::Constant(2, 1e-7);
  const std::span<const double> us(u.data(), 2), ys(y.data(), 2);
  for (int k = 0; k < 50; ++k) srt.step(us, ys, 0.04, 0.0);  // within the tolerance: no switch
  EXPECT_EQ(srt.switches(), 0);
  // The estimate just before the hand-over, stepped by the next design, is what the scheduled
  // runtime gives after it.
  const Vector x_before = srt.state();
  ObserverRuntime next(sd.designs[3 + 5 * 1]);
  next.set_state(std::span<const double>(x_before.data(), static_cast<size_t>(x_before.size())));
  next.step(us, ys);
  srt.step(us, ys, 0.06, 0.0);
  EXPECT_EQ(srt.switches(), 1);
  EXPECT_EQ(srt.current(), 3 + 5 * 1);
  EXPECT_NEAR(srt.z_hat()(0), next.z_hat()(0), 1e-12 * std::abs(next.z_hat()(0)));
  EXPECT_TRUE(srt.state().isApprox(next.state(), 1e-10));
  // Positions off the grid use its edge; a position that is not finite is refused.
  srt.step(us, ys, 5.0, -5.0);
  EXPECT_EQ(srt.current(), 4 + 5 * 0);
  EXPECT_THROW(srt.step(us, ys, std::nan(""), 0.0), InvalidArgument);
  EXPECT_THROW(srt.reset(0.0, INFINITY), InvalidArgument);
}

TEST(Scheduled, StepAndHandOverDoNotAllocate) {
  ObserverTuning t;
  t.r = 1e-18;
  const auto sd = design_scheduled_observer(moving_plant, grid(-0.2, 0.2, 5), grid(-0.1, 0.1, 3),
                                            DisturbanceModel::integrator(1), t, 1e-4);
  ScheduledObserverRuntime srt(sd);
  srt.reset(-0.2, -0.1);
  const Vector u = Vector::Constant(2, 0.1), y = Vector::Constant(2, 1e-9);
  const std::span<const double> us(u.data(), 2), ys(y.data(), 2);
  srt.step(us, ys, -0.2, -0.1);
  const long before = g_allocations.load();
  for (int k = 0; k < 1000; ++k)
    srt.step(us, ys, -0.2 + 0.4 * k / 1000.0, 0.1 * std::sin(0.01 * k));
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_GT(srt.switches(), 4);
  EXPECT_TRUE(srt.z_hat().allFinite());
}

TEST(Scheduled, RefusesABadGridAndPlantsOfOtherSizes) {
  ObserverTuning t;
  t.r = 1e-18;
  const auto dm = DisturbanceModel::integrator(1);
  Vector uneven(3);
  uneven << 0.0, 0.1, 0.3;
  EXPECT_THROW(design_scheduled_observer(moving_plant, uneven, grid(0, 1, 2), dm, t, 1e-4),
               InvalidArgument);
  Vector down(2);
  down << 0.1, 0.0;
  EXPECT_THROW(design_scheduled_observer(moving_plant, down, grid(0, 1, 2), dm, t, 1e-4),
               InvalidArgument);
  const auto other = [](double x, double) {
    if (x > 0.05) {
      const StandardPlant p = test_plant();
      return StandardPlant::from_blocks(p.A().topLeftCorner(4, 4), p.Bu().topRows(4),
                                        p.Bd().topRows(4), p.Cy().leftCols(4), p.Cz().leftCols(4),
                                        p.Dyu(), p.Dyd(), p.Dzu(), p.Dzd());
    }
    return test_plant();
  };
  EXPECT_THROW(design_scheduled_observer(other, grid(0, 0.1, 2), grid(0, 1, 1), dm, t, 1e-4),
               InvalidArgument);
}

TEST(Runtime, SetStateIsTheDesignsCoordinates) {
  const auto d = observer(test_plant(), DisturbanceModel::integrator(1), ObserverTuning{}, 1e-4);
  for (const auto real : {ObserverRealization::kModal, ObserverRealization::kDense}) {
    ObserverRuntime rt(d, real);
    Vector x = Vector::LinSpaced(d.num_states(), 1e-6, 7e-6);
    rt.set_state(std::span<const double>(x.data(), static_cast<size_t>(x.size())));
    // Exact for the dense form; the modal form goes through V⁻¹ and V, whose states differ in
    // scale by orders of magnitude (the disturbance state in N, the modes in m): rounding
    // amplified by that spread.
    if (real == ObserverRealization::kDense) {
      EXPECT_EQ(rt.state(), x);
    }
    EXPECT_TRUE(rt.state().isApprox(x, 1e-7))
        << int(rt.realization()) << ": " << rt.state().transpose() << " vs " << x.transpose();
    EXPECT_THROW(rt.set_state(std::span<const double>(x.data(), 2)), InvalidArgument);
  }
}

}  // namespace
}  // namespace poise
