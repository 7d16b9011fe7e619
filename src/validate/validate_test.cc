// Properties of the validation layer on a small loop of known structure (src/ident/test_loop.h:
// heave, pitch and one 80 Hz mode; inputs [u1 u2 d], outputs [y1 y2 z]; discrete PD control at
// 2 kHz), independent of the stage simulator:
//   - an observer whose model is the true plant estimates z exactly without noise (e_ẑ ≡ 0);
//   - MA (2) and MSD (3) of signals whose moving statistics are known in closed form;
//   - |d → e_ẑ| against a closed form (ẑ_RB on a one-state loop) and against the explicitly
//     interconnected discrete loop evaluated with core's frequency_response (observers), and
//     against a time-domain run with a sinusoidal disturbance;
//   - the r trade-off: the recommendation is the argmin of the total, noise and disturbance
//     parts move in opposite directions with r, and the optimum sits at the Kalman tuning.
#include "poise/validate/validate.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "../ident/test_loop.h"
#include "poise/core/discretize.h"
#include "poise/core/error.h"
#include "poise/core/frf.h"

namespace poise {
namespace {

namespace tl = testing_loop;

constexpr double kTs = 1.0 / tl::kFs;

// The discrete PD controller of tl::simulate_loop as a StateSpace with input e = −y:
// u = kp e + kd (e(k) − e(k−1))/Ts; its state is e(k−1).
StateSpace pd_controller(const tl::LoopParams& lp) {
  const Matrix I = Matrix::Identity(2, 2);
  return StateSpace(Matrix::Zero(2, 2), I, -lp.kd * tl::kFs * I, (lp.kp + lp.kd * tl::kFs) * I,
                    kTs);
}

// The rigid-body map of the test plant: heave q_h = (y1 + y2)/2, pitch q_p = (y2 − y1)/2 from
// the sensor rows [1 −1] and [1 1], and z = q_h + 0.3 q_p (the rigid columns of c).
Matrix test_T() {
  Matrix T(1, 2);
  T << 0.35, 0.65;
  return T;
}

LoopModel test_loop_model(bool computational_delay = false) {
  LoopModel loop;
  loop.plant = tl::test_plant();
  loop.controller = pd_controller(tl::LoopParams{});
  loop.computational_delay = computational_delay;
  loop.ts = kTs;
  loop.T = test_T();
  return loop;
}

ObserverDesign exact_observer(double r = 1e-12) {
  ObserverTuning t;
  t.r = r;
  t.q = 1.0;
  return observer(tl::test_plant(), DisturbanceModel::integrator(1), t, kTs);
}

double rms(const Vector& v) { return std::sqrt(v.squaredNorm() / static_cast<double>(v.size())); }

tl::LoopParams noise_free() {
  tl::LoopParams lp;
  lp.noise_y = lp.noise_z = 0.0;
  return lp;
}

Vector white(Index n, std::uint64_t seed) {
  std::mt19937_64 gen(seed);
  std::normal_distribution<double> nd;
  Vector v(n);
  for (Index i = 0; i < n; ++i) v(i) = nd(gen);
  return v;
}

// --- e_ẑ of an exact model without noise -----------------------------------------------------

TEST(EstimateRecord, ExactModelWithoutNoiseOrDisturbanceEstimatesZExactly) {
  // Plant and observer both start at rest and see the same u, so x̂(k) = x(k) at every sample:
  // e_ẑ is rounding from the first sample on. A one-sample slip between u and y in the observer
  // or in the record would leave an error of the size of z's increments.
  const ObserverDesign o = exact_observer();
  ASSERT_TRUE(o.ok()) << o.message;
  const Index N = 4000;
  const TimeRecord rec =
      tl::simulate_loop(tl::test_plant(), white(N, 7), /*excited=*/0, 0, noise_free(), 11);
  const TimeDomainRun run = estimate_record(rec, "u1 noise", test_T(), {&o}, {"exact"}, 0, 100);
  ASSERT_EQ(run.names, (std::vector<std::string>{"rb", "exact"}));
  const Vector z = rec.z.col(0);
  const double scale = z.cwiseAbs().maxCoeff();
  ASSERT_GT(scale, 0.0);
  const Vector e = z - run.z_hat[1];
  EXPECT_LT(e.cwiseAbs().maxCoeff(), 1e-10 * scale);
  EXPECT_LT(run.metrics[1].rms_ez, 1e-10 * rms(z));
  EXPECT_LT(run.metrics[1].max_abs_ma, 1e-10 * scale);
  EXPECT_LT(run.metrics[1].max_msd, 1e-10 * scale);
  // No disturbance: d̂ stays at rounding (of the forces' scale) too.
  EXPECT_LT(run.d_hat[1].cwiseAbs().maxCoeff(), 1e-10 * rec.u.cwiseAbs().maxCoeff());
  // The excitation is not trivial for the estimate: ẑ_RB misses the 80 Hz mode.
  EXPECT_GT(run.metrics[0].rms_ez, 1e-3 * rms(z));
}

TEST(EstimateRecord, ExactModelConvergesAfterADisturbanceStep) {
  // A constant force from sample 200 on lies in the model (a random walk held between samples):
  // after the transient e_ẑ and d̂ − d decay to rounding.
  const ObserverDesign o = exact_observer();
  ASSERT_TRUE(o.ok()) << o.message;
  const Index N = 12000, transient = 8000;
  Vector d = Vector::Zero(N);
  d.tail(N - 200).setConstant(1.0);
  const TimeRecord rec = tl::simulate_loop(tl::test_plant(), d, /*excited=*/2, 0, noise_free(), 3);
  const TimeDomainRun run =
      estimate_record(rec, "d step", test_T(), {&o}, {"exact"}, transient, 200);
  const Vector z = rec.z.col(0).tail(N - transient);
  EXPECT_LT(run.metrics[1].rms_ez, 1e-9 * rms(z));
  EXPECT_LT(run.metrics[1].d_rel_error, 1e-9);
  // The rigid-body estimate keeps the static deflection of the mode under the force.
  EXPECT_GT(run.metrics[0].rms_ez, 1e-3 * rms(z));
}

// --- moving statistics -----------------------------------------------------------------------

TEST(MovingStats, ConstantSignal) {
  const Vector e = Vector::Constant(50, -3.25);
  for (Index w : std::vector<Index>{1, 2, 7, 50}) {
    const MovingStats s = moving_stats(e, w);
    ASSERT_EQ(s.ma.size(), 50 - w + 1) << "window " << w;
    ASSERT_EQ(s.msd.size(), 50 - w + 1) << "window " << w;
    EXPECT_LT((s.ma.array() + 3.25).abs().maxCoeff(), 1e-14) << "window " << w;
    EXPECT_LT(s.msd.maxCoeff(), 1e-7) << "window " << w;
    EXPECT_GE(s.msd.minCoeff(), 0.0) << "window " << w;
  }
}

TEST(MovingStats, RampHasTheMeanOfEachWindowAndTheSpreadOfWConsecutiveSamples) {
  // e(i) = a + b i: MA(k) = a + b (k + (w − 1)/2), MSD = |b| √((w² − 1)/12) (the population
  // standard deviation of w equally spaced values), the same in every window.
  const Index N = 1000;
  const double a = 2.0, b = -0.01;
  Vector e(N);
  for (Index i = 0; i < N; ++i) e(i) = a + b * static_cast<double>(i);
  const double range = std::abs(b) * static_cast<double>(N);
  for (Index w : std::vector<Index>{1, 2, 5, 64, N}) {
    const MovingStats s = moving_stats(e, w);
    ASSERT_EQ(s.ma.size(), N - w + 1);
    const double msd = std::abs(b) * std::sqrt((static_cast<double>(w * w) - 1.0) / 12.0);
    // Window 1: the MSD is the square root of the running sums' rounding, not exactly 0.
    const double tol = w == 1 ? 1e-7 * range : 1e-7 * msd;
    for (Index k = 0; k < s.ma.size(); ++k) {
      const double ma = a + b * (static_cast<double>(k) + 0.5 * static_cast<double>(w - 1));
      ASSERT_NEAR(s.ma(k), ma, 1e-12) << "window " << w << " at " << k;
      ASSERT_NEAR(s.msd(k), msd, tol) << "window " << w << " at " << k;
    }
  }
}

TEST(MovingStats, AlternatingSignal) {
  // e(i) = (−1)^i: an even window holds as many +1 as −1 (MA 0, MSD 1); an odd window one
  // more of the sign it starts with (MA ±1/w, MSD √(1 − 1/w²)).
  const Index N = 41;
  Vector e(N);
  for (Index i = 0; i < N; ++i) e(i) = i % 2 == 0 ? 1.0 : -1.0;
  for (Index w : std::vector<Index>{1, 2, 3, 10, 11, N - 1, N}) {
    const MovingStats s = moving_stats(e, w);
    ASSERT_EQ(s.ma.size(), N - w + 1);
    const double wd = static_cast<double>(w);
    for (Index k = 0; k < s.ma.size(); ++k) {
      const double first = e(k);
      const double ma = w % 2 == 0 ? 0.0 : first / wd;
      const double msd = w % 2 == 0 ? 1.0 : std::sqrt(1.0 - 1.0 / (wd * wd));
      ASSERT_NEAR(s.ma(k), ma, 1e-13) << "window " << w << " at " << k;
      ASSERT_NEAR(s.msd(k), msd, 1e-7) << "window " << w << " at " << k;
    }
  }
}

TEST(MovingStats, WindowOneIsTheSignalAndWindowNIsTheWholeRecord) {
  const Index N = 257;
  const Vector e = white(N, 5) * 1e-9 + Vector::Constant(N, 4e-9);
  const MovingStats one = moving_stats(e, 1);
  ASSERT_EQ(one.ma.size(), N);
  EXPECT_LT((one.ma - e).cwiseAbs().maxCoeff(), 1e-15 * e.cwiseAbs().maxCoeff());
  EXPECT_LT(one.msd.maxCoeff(), 1e-7 * e.cwiseAbs().maxCoeff());
  const MovingStats all = moving_stats(e, N);
  ASSERT_EQ(all.ma.size(), 1);
  const double mean = e.mean();
  const double sd = std::sqrt((e.array() - mean).square().sum() / static_cast<double>(N));
  EXPECT_NEAR(all.ma(0), mean, 1e-12 * std::abs(mean));
  EXPECT_NEAR(all.msd(0), sd, 1e-12 * sd);
  // The last window of a shorter length ends at the last sample.
  const MovingStats tail = moving_stats(e, 10);
  EXPECT_NEAR(tail.ma(N - 10), e.tail(10).mean(), 1e-12 * std::abs(mean));
  EXPECT_NEAR(tail.ma(0), e.head(10).mean(), 1e-12 * std::abs(mean));
}

TEST(MovingStats, MatchesTheDirectDefinitionOnRandomData) {
  const Index N = 500, w = 37;
  const Vector e = white(N, 9) + Vector::LinSpaced(N, 0.0, 3.0);
  const MovingStats s = moving_stats(e, w);
  for (Index k = 0; k + w <= N; ++k) {
    const Vector win = e.segment(k, w);
    const double m = win.mean();
    const double sd = std::sqrt((win.array() - m).square().sum() / static_cast<double>(w));
    ASSERT_NEAR(s.ma(k), m, 1e-12) << k;
    ASSERT_NEAR(s.msd(k), sd, 1e-10) << k;
  }
}

// MA and MSD are taken from running sums centred per block of windows, so the MSD of a short
// window on a long drifting record keeps its digits (with sums centred on the global mean the
// window-2 MSD on this 10⁶-sample ramp came out about 5× its exact value).
TEST(MovingStats, ShortWindowsOnALongDriftingRecordKeepTheirDigits) {
  const Index N = 1000000;
  const double b = 1e-12;  // 1 nm per 1000 samples: 1 µm of drift over the record
  Vector e(N);
  for (Index i = 0; i < N; ++i) e(i) = b * static_cast<double>(i);
  for (Index w : std::vector<Index>{2, 10, 100}) {
    const MovingStats s = moving_stats(e, w);
    const double msd = b * std::sqrt((static_cast<double>(w * w) - 1.0) / 12.0);
    EXPECT_LT((s.msd.array() - msd).abs().maxCoeff(), 1e-6 * msd) << "window " << w;
  }
}

TEST(MovingStats, RefusesWindowsThatDoNotFit) {
  const Vector e = Vector::Ones(5);
  EXPECT_THROW(moving_stats(e, 0), InvalidArgument);
  EXPECT_THROW(moving_stats(e, 6), InvalidArgument);
  EXPECT_NO_THROW(moving_stats(e, 5));
}

// --- |d → e_ẑ| --------------------------------------------------------------------------------

TEST(ErrorMetrics, RampHasItsRmsAndTheExtremeWindows) {
  // e(i) = b i, i = 0…N−1: RMS² = b² (N−1)(2N−1)/6; the last window has the largest mean,
  // b (N − (w+1)/2); every window has the MSD |b| √((w² − 1)/12). A window beyond the record
  // is the whole record.
  const Index N = 400;
  const double b = 1e-3;
  const Vector e = b * Vector::LinSpaced(N, 0.0, static_cast<double>(N - 1));
  const double n = static_cast<double>(N);
  for (Index w : std::vector<Index>{1, 10, N, 2 * N}) {
    const EstimateMetrics m = error_metrics(e, w);
    const double wu = static_cast<double>(std::min(w, N));
    EXPECT_NEAR(m.rms_ez, b * std::sqrt((n - 1.0) * (2.0 * n - 1.0) / 6.0), 1e-12) << w;
    EXPECT_NEAR(m.max_abs_ma, b * (n - (wu + 1.0) / 2.0), 1e-12) << w;
    EXPECT_NEAR(m.max_msd, b * std::sqrt((wu * wu - 1.0) / 12.0), 1e-7 * b * n) << w;
    EXPECT_TRUE(std::isnan(m.d_rel_error)) << w;
  }
  EXPECT_THROW(error_metrics(Vector(), 5), InvalidArgument);
  EXPECT_THROW(error_metrics(e, 0), InvalidArgument);
}

TEST(DisturbanceErrorResponse, RigidBodyEstimateOfAOneStateLoopHasItsClosedForm) {
  // x' = −a x + u + d, y = x, z = c x + g d, u = −k y (static, discrete), ẑ_RB = t y.
  // ZOH: x(k+1) = α x(k) + β (u + d), α = e^{−a Ts}, β = (1 − α)/a, so with q = e^{jωTs}
  //   y = β/(q − α + k β q^{−δ}) d   (δ = 1 with the computational delay)
  //   e_rb = z − t y = (c − t) y + g d.
  const double a = 2 * M_PI * 5.0, c = 1.7, g = 0.2, t = 0.4, k = 100.0, ts = 1e-3;
  LoopModel loop;
  loop.plant =
      StandardPlant::from_blocks(Matrix::Constant(1, 1, -a), Matrix::Ones(1, 1), Matrix::Ones(1, 1),
                                 Matrix::Ones(1, 1), Matrix::Constant(1, 1, c), Matrix::Zero(1, 1),
                                 Matrix::Zero(1, 1), Matrix::Zero(1, 1), Matrix::Constant(1, 1, g));
  loop.controller = StateSpace::gain(Matrix::Constant(1, 1, k), ts);
  loop.ts = ts;
  loop.T = Matrix::Constant(1, 1, t);
  const Vector f = logspace_hz(0.1, 499.0, 60);
  const double alpha = std::exp(-a * ts), beta = (1 - alpha) / a;
  for (bool delay : {false, true}) {
    loop.computational_delay = delay;
    const ErrorResponse r = disturbance_error_response(loop, {}, {}, f);
    ASSERT_EQ(r.names, std::vector<std::string>{"rb"});
    ASSERT_EQ(r.d_to_ez.size(), 1u);
    EXPECT_EQ(r.d_to_dhat[0].size(), 0);
    for (Index i = 0; i < f.size(); ++i) {
      const Complex q = std::exp(Complex(0, 2 * M_PI * f(i) * ts));
      const Complex y = beta / (q - alpha + k * beta * (delay ? 1.0 / q : Complex(1.0)));
      const Complex e = (c - t) * y + g;
      EXPECT_LT(std::abs(r.d_to_ez[0](i) - e), 1e-10 * std::abs(e))
          << (delay ? "with" : "without") << " delay at " << f(i) << " Hz";
    }
  }
}

// d (first disturbance) → [e_ẑ; d̂] of @p o in @p loop (first z) as one discrete state-space
// system written out by hand from the loop's equations at sample k:
//   y = C̃y x_p + D̃yd d                       (the sampled plant has D̃yu = 0)
//   u_c = C_c x_c − D_c y,   x_c⁺ = A_c x_c − B_c y            (controller, input e = −y)
//   u = u_c, or with the computational delay u = v, v⁺ = u_c  (the input applied now)
//   x_p⁺ = A_p x_p + B̃u u + B̃d d,   z = C̃z x_p + D̃zu u + D̃zd d
//   w⁺ = u                                                   (w = u(k−1) for the observer)
//   x_o⁺ = A_o x_o + B_o [w; y],   [ẑ; d̂] = C_o x_o + D_o [w; y]
// with the state [x_p; x_c; w; v; x_o]. Each signal is a row block S·state + s·d.
StateSpace interconnected_loop(const LoopModel& loop, const ObserverDesign& o) {
  const StateSpace P = c2d(loop.plant.system(), loop.ts);
  const StateSpace& K = loop.controller;
  const StateSpace O = discrete_observer_system(o);
  const Index nu = loop.plant.nu(), ny = loop.plant.ny(), nz = loop.plant.nz();
  const Index np = P.num_states(), nc = K.num_states(), no = O.num_states();
  const Index nv = loop.computational_delay ? nu : 0;
  EXPECT_LT(P.D().topLeftCorner(ny, nu).norm(), 1e-300);
  const Index ip = 0, ic = np, iw = ic + nc, iv = iw + nu, io = iv + nv, n = io + no;
  struct Sig {
    Matrix S;  // rows × n
    Matrix s;  // rows × 1 (from d)
  };
  const auto state = [&](Index at, Index rows) {
    Sig g{Matrix::Zero(rows, n), Matrix::Zero(rows, 1)};
    g.S.middleCols(at, rows).setIdentity();
    return g;
  };
  const auto lin = [&](const Matrix& M, const Sig& a) { return Sig{M * a.S, M * a.s}; };
  const auto add = [](Sig a, const Sig& b) {
    a.S += b.S;
    a.s += b.s;
    return a;
  };
  const Sig xp = state(ip, np), xc = state(ic, nc), w = state(iw, nu), xo = state(io, no);
  Sig d{Matrix::Zero(1, n), Matrix::Ones(1, 1)};
  const Matrix Bu = P.B().leftCols(nu), Bd = P.B().col(nu);
  const Matrix Cy = P.C().topRows(ny), Cz = P.C().bottomRows(nz);
  const Matrix Dyd = P.D().topRightCorner(ny, 1), Dzu = P.D().bottomLeftCorner(nz, nu);
  const Matrix Dzd = P.D().bottomRightCorner(nz, 1);
  const Sig y = add(lin(Cy, xp), lin(Dyd, d));
  const Sig uc = add(lin(K.C(), xc), lin(-K.D(), y));
  const Sig u = loop.computational_delay ? state(iv, nu) : uc;
  const Sig z = add(add(lin(Cz, xp), lin(Dzu, u)), lin(Dzd, d));
  Sig wy{Matrix(nu + ny, n), Matrix(nu + ny, 1)};
  wy.S << w.S, y.S;
  wy.s << w.s, y.s;
  const Sig est = add(lin(O.C(), xo), lin(O.D(), wy));
  Matrix A(n, n), B(n, 1);
  const auto set_next = [&](Index at, const Sig& next) {
    A.middleRows(at, next.S.rows()) = next.S;
    B.middleRows(at, next.s.rows()) = next.s;
  };
  set_next(ip, add(add(lin(P.A(), xp), lin(Bu, u)), lin(Bd, d)));
  set_next(ic, add(lin(K.A(), xc), lin(-K.B(), y)));
  set_next(iw, u);
  if (nv) set_next(iv, uc);
  set_next(io, add(lin(O.A(), xo), lin(O.B(), wy)));
  Matrix C(2, n), D(2, 1);
  C << z.S.row(0) - est.S.row(0), est.S.row(o.nz());
  D << z.s.row(0) - est.s.row(0), est.s.row(o.nz());
  return StateSpace(A, B, C, D, loop.ts);
}

TEST(DisturbanceErrorResponse, ObserverMatchesTheExplicitlyInterconnectedLoop) {
  const ObserverDesign o = exact_observer();
  ASSERT_TRUE(o.ok()) << o.message;
  const Vector f = logspace_hz(0.05, 990.0, 80);
  for (bool delay : {false, true}) {
    const LoopModel loop = test_loop_model(delay);
    const StateSpace cl = interconnected_loop(loop, o);
    // The comparison means something only for a stable loop.
    const auto eig = Eigen::EigenSolver<Matrix>(cl.A()).eigenvalues();
    ASSERT_LT(eig.cwiseAbs().maxCoeff(), 1.0) << (delay ? "with" : "without") << " delay";
    const FrfData ref = frequency_response(cl, f);
    const ErrorResponse r = disturbance_error_response(loop, {&o}, {"exact"}, f);
    ASSERT_EQ(r.names, (std::vector<std::string>{"rb", "exact"}));
    for (Index i = 0; i < f.size(); ++i) {
      const Complex e = ref.at(i)(0, 0), dhat = ref.at(i)(1, 0);
      EXPECT_LT(std::abs(r.d_to_ez[1](i) - e), 1e-8 * std::abs(e) + 1e-14)
          << (delay ? "with" : "without") << " delay at " << f(i) << " Hz: " << r.d_to_ez[1](i)
          << " vs " << e;
      EXPECT_LT(std::abs(r.d_to_dhat[1](i) - dhat), 1e-8 * std::abs(dhat) + 1e-12)
          << (delay ? "with" : "without") << " delay at " << f(i) << " Hz";
    }
    // An exact model with an integrator disturbance model: d̂ → d and e_ẑ → 0 like f as
    // f → 0 (one zero at DC), while ẑ_RB keeps the mode's static deflection (flat).
    Vector low(2);
    low << 1e-3, 1e-2;
    const ErrorResponse rl = disturbance_error_response(loop, {&o}, {"exact"}, low);
    EXPECT_NEAR(std::abs(rl.d_to_ez[1](1)) / std::abs(rl.d_to_ez[1](0)), 10.0, 0.1);
    EXPECT_NEAR(std::abs(1.0 - rl.d_to_dhat[1](1)) / std::abs(1.0 - rl.d_to_dhat[1](0)), 10.0, 0.1);
    EXPECT_LT(std::abs(1.0 - rl.d_to_dhat[1](0)), 1e-3);
    EXPECT_NEAR(std::abs(rl.d_to_ez[0](1)) / std::abs(rl.d_to_ez[0](0)), 1.0, 1e-3);
  }
}

TEST(DisturbanceErrorResponse, RigidBodyMatchesTheExplicitlyInterconnectedLoop) {
  // e_rb = z − T y read off the plant states of the same interconnection (the test plant has
  // no feedthrough, so y and z are C̃y x_p and C̃z x_p).
  const ObserverDesign o = exact_observer();
  const Vector f = logspace_hz(0.05, 990.0, 40);
  for (bool delay : {false, true}) {
    const LoopModel loop = test_loop_model(delay);
    const StateSpace cl = interconnected_loop(loop, o);
    const StateSpace P = c2d(loop.plant.system(), loop.ts);
    const ErrorResponse r = disturbance_error_response(loop, {}, {}, f);
    // z − T y as outputs of the closed loop: the plant rows of the state give y and z.
    const Index np = P.num_states();
    const Matrix Cy = P.C().topRows(2), Cz = P.C().bottomRows(1);
    Matrix C = Matrix::Zero(1, cl.num_states());
    C.leftCols(np) = Cz - loop.T * Cy;
    ASSERT_LT(P.D().norm(), 1e-300);
    const StateSpace erb(cl.A(), cl.B(), C, Matrix::Zero(1, 1), loop.ts);
    const FrfData ref = frequency_response(erb, f);
    for (Index i = 0; i < f.size(); ++i) {
      const Complex e = ref.at(i)(0, 0);
      EXPECT_LT(std::abs(r.d_to_ez[0](i) - e), 1e-8 * std::abs(e) + 1e-14)
          << (delay ? "with" : "without") << " delay at " << f(i) << " Hz";
    }
  }
}

TEST(DisturbanceErrorResponse, AgreesWithATimeDomainRunUnderASinusoidalForce) {
  // d(k) = sin(ω k Ts) through the simulated loop (tl::simulate_loop); after the transient
  // e_ẑ(k) = Re H sin(ω k Ts) + Im H cos(ω k Ts) with H = d → e_ẑ at ω, for ẑ_RB and the
  // observer. The time-domain side runs the record through estimate_record (u(k−1), y(k)).
  const ObserverDesign o = exact_observer(1e-10);
  ASSERT_TRUE(o.ok()) << o.message;
  const LoopModel loop = test_loop_model(false);
  const Index N = 16000, transient = 12000;
  for (double f0 : {3.0, 37.0, 80.0, 210.0}) {
    Vector d(N);
    for (Index k = 0; k < N; ++k) d(k) = std::sin(2 * M_PI * f0 * static_cast<double>(k) * kTs);
    const TimeRecord rec = tl::simulate_loop(tl::test_plant(), d, 2, 0, noise_free(), 1);
    const TimeDomainRun run = estimate_record(rec, "sine", test_T(), {&o}, {"exact"}, 0, 1);
    const ErrorResponse r =
        disturbance_error_response(loop, {&o}, {"exact"}, Vector::Constant(1, f0));
    Matrix X(N - transient, 2);
    for (Index k = transient; k < N; ++k) {
      const double th = 2 * M_PI * f0 * static_cast<double>(k) * kTs;
      X.row(k - transient) << std::sin(th), std::cos(th);
    }
    for (size_t i = 0; i < 2; ++i) {
      const Vector e = (rec.z.col(0) - run.z_hat[i]).tail(N - transient);
      const Vector ab = X.colPivHouseholderQr().solve(e);
      const Complex h(ab(0), ab(1));
      const Complex ref = r.d_to_ez[i](0);
      EXPECT_LT(std::abs(h - ref), 1e-6 * std::abs(ref))
          << run.names[i] << " at " << f0 << " Hz: time " << h << ", frequency " << ref;
    }
  }
}

TEST(DisturbanceErrorResponse, RefusesMismatchedObservers) {
  const ObserverDesign o = exact_observer();
  const LoopModel loop = test_loop_model();
  const Vector f = Vector::Constant(1, 1.0);
  EXPECT_THROW(disturbance_error_response(loop, {&o}, {}, f), InvalidArgument);
  ObserverTuning t;
  t.r = 1e-12;
  const ObserverDesign other_ts =
      observer(tl::test_plant(), DisturbanceModel::integrator(1), t, 2 * kTs);
  EXPECT_THROW(disturbance_error_response(loop, {&other_ts}, {"slow"}, f), InvalidArgument);
}

TEST(RigidBodyMap, RecoversTheRigidColumnsOfTheTestPlant) {
  EXPECT_LT((rigid_body_map(tl::test_plant()) - test_T()).norm(), 1e-6);
}

// --- the r trade-off ---------------------------------------------------------------------------

// The model is the true plant, the sensor noise white with σ per sample and the disturbance a
// random walk of the intensity q the design assumes. Then the design is a Kalman filter, and
// r = σ² Ts (Rd = r/Ts = σ²) its minimum-variance tuning.
struct KalmanProblem {
  LoopModel loop = test_loop_model();
  double sigma = 1e-6, q = 1.0;
  double r_kalman() const { return sigma * sigma * kTs; }
  ObserverTuning tuning() const {
    ObserverTuning t;
    t.q = q;
    return t;
  }
  // r_kalman · 10^(top − step·i), i = 0..n−1: decreasing r.
  Vector grid(double top, double step, Index n) const {
    Vector r(n);
    for (Index i = 0; i < n; ++i) r(i) = r_kalman() * std::pow(10.0, top - step * i);
    return r;
  }
  Tradeoff sweep(const Vector& r) const {
    return sweep_r(loop, tl::test_plant(), DisturbanceModel::integrator(1), tuning(), r, sigma, q);
  }
};

TEST(SweepR, RecommendationIsTheArgminAndThePartsMoveOppositeWithR) {
  const KalmanProblem kp;
  const Index n = 11;
  const Vector r_values = kp.grid(2.5, 0.5, n);  // r*·10^2.5 … r*·10^−2.5
  const Tradeoff t = kp.sweep(r_values);
  ASSERT_EQ(t.points.size(), static_cast<size_t>(n));
  Index best = -1;
  for (Index i = 0; i < n; ++i) {
    const TradeoffPoint& p = t.points[static_cast<size_t>(i)];
    ASSERT_TRUE(p.ok) << "r = " << p.r;
    EXPECT_EQ(p.r, r_values(i));
    EXPECT_NEAR(p.total_rms, std::hypot(p.noise_rms, p.disturbance_rms), 1e-12 * p.total_rms);
    if (best < 0 || p.total_rms < t.points[static_cast<size_t>(best)].total_rms) best = i;
    if (i == 0) continue;
    const TradeoffPoint& prev = t.points[static_cast<size_t>(i - 1)];
    // Lower r, higher gain: more sensor noise in ẑ, less of the disturbance.
    EXPECT_GT(p.noise_rms, prev.noise_rms) << "r = " << p.r;
    EXPECT_LT(p.disturbance_rms, prev.disturbance_rms) << "r = " << p.r;
    EXPECT_LT(p.gain_1hz, prev.gain_1hz) << "r = " << p.r;
  }
  EXPECT_EQ(t.recommended_r, r_values(best));
  // The optimum is interior and better than ẑ_RB.
  EXPECT_GT(best, 0);
  EXPECT_LT(best, n - 1);
  EXPECT_LT(t.points[static_cast<size_t>(best)].total_rms,
            std::hypot(t.rb_noise_rms, t.rb_disturbance_rms));
  // Each point is what the single-estimator functions give for its design.
  ObserverTuning at = kp.tuning();
  at.r = t.recommended_r;
  const ObserverDesign o = observer(tl::test_plant(), DisturbanceModel::integrator(1), at, kTs);
  const TradeoffPoint& p = t.points[static_cast<size_t>(best)];
  EXPECT_NEAR(p.noise_rms, noise_error_rms(kp.loop, &o, kp.sigma), 1e-12 * p.noise_rms);
  EXPECT_NEAR(p.disturbance_rms, disturbance_error_rms(kp.loop, &o, kp.q),
              1e-12 * p.disturbance_rms);
  EXPECT_NEAR(t.rb_noise_rms, noise_error_rms(kp.loop, nullptr, kp.sigma), 1e-12 * t.rb_noise_rms);
  EXPECT_NEAR(t.rb_disturbance_rms, disturbance_error_rms(kp.loop, nullptr, kp.q),
              1e-12 * t.rb_disturbance_rms);
}

TEST(SweepR, OptimumIsTheKalmanTuning) {
  // On a grid 10^0.1 apart around r* = σ² Ts the smallest total RMS lies within one step of r*
  // (on a ten times finer grid it is at r*: the RMS figures leave out the random walk below
  // 0.1 Hz and the design adds actuator noise q_s, which here move it by less than 12 %). A
  // noise or disturbance figure off by a factor 2 in variance moves the optimum out of range.
  const KalmanProblem kp;
  const Vector r_values = kp.grid(0.5, 0.1, 11);
  const Tradeoff t = kp.sweep(r_values);
  EXPECT_GT(t.recommended_r, kp.r_kalman() / std::pow(10.0, 0.15));
  EXPECT_LT(t.recommended_r, kp.r_kalman() * std::pow(10.0, 0.15));
}

// A periodic record in which "e_ẑ" = z − 0 is a known first-order response to a multisine d
// plus white noise of σ: the budget's disturbance part is the closed-form integral of
// 2q|H|²/ω² over the lines (the noise bias removed), its scatter the noise σ.
TEST(MeasuredErrorBudget, DisturbancePartIsTheClosedFormIntegralAndTheScatterIsTheNoise) {
  const double fs = 1000.0, fc = 20.0, sigma = 2e-3, q = 3.0;
  const Index T = 1000, P = 6, lines = 50;
  std::mt19937_64 gen(7);
  std::uniform_real_distribution<double> phase(0.0, 2.0 * M_PI);
  std::normal_distribution<double> noise(0.0, sigma);
  std::vector<double> ph(lines);
  for (double& v : ph) v = phase(gen);
  TimeDomainRun run;
  run.name = "synthetic";
  run.names = {"zero"};
  TimeRecord& rec = run.record;
  rec.fs_hz = fs;
  rec.period = T;
  rec.excited = 1;
  rec.u = Matrix::Zero(T * P, 1);
  rec.d = Matrix::Zero(T * P, 1);
  rec.z = Matrix::Zero(T * P, 1);
  double expected = 0.0;
  std::vector<double> g(lines);
  for (Index k = 1; k <= lines; ++k) {
    const Complex H = 1.0 / Complex(1.0, double(k) / fc);
    g[static_cast<size_t>(k - 1)] = std::norm(H) / std::pow(2.0 * M_PI * double(k), 2);
    for (Index n = 0; n < T * P; ++n) {
      const double w = 2.0 * M_PI * double(k) * double(n) / fs + ph[static_cast<size_t>(k - 1)];
      rec.d(n, 0) += std::cos(w);
      rec.z(n, 0) += std::abs(H) * std::cos(w + std::arg(H));
    }
  }
  for (Index k = 0; k + 1 < lines; ++k)
    expected += 0.5 * (g[static_cast<size_t>(k)] + g[static_cast<size_t>(k + 1)]);
  expected = std::sqrt(2.0 * q * expected);
  rec.r = rec.d;  // the excitation: the disturbance force itself
  for (Index n = 0; n < T * P; ++n) rec.z(n, 0) += noise(gen);
  run.z_hat = {Vector::Zero(T * P)};
  const MeasuredErrorBudget b = measured_error_budget(run, q, 1);
  EXPECT_EQ(b.f_min_hz, 1.0);
  EXPECT_EQ(b.f_max_hz, 50.0);
  EXPECT_NEAR(b.disturbance_rms(0), expected, 2e-3 * expected);
  EXPECT_NEAR(b.scatter_rms(0), sigma, 0.05 * sigma);
  // Without noise the scatter vanishes (to rounding) and the disturbance part is exact.
  for (Index n = 0; n < T * P; ++n) rec.z(n, 0) = 0.0;
  run.z_hat = {-rec.z.col(0)};
  EXPECT_LT(period_scatter_rms(run, 1)(0), 1e-15);
  // Too few periods after the transient: refused by name.
  run.transient = 5 * T;
  EXPECT_THROW(period_scatter_rms(run, 1), InvalidArgument);
}

}  // namespace
}  // namespace poise
