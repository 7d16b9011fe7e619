// The beam test system itself (tests/support/beam_system.h): the plant's modes, the analytic
// mode shapes, the stability of the sampled loop, the simulation against the closed loop as one
// discrete system, the periodicity of the records at the documented noise levels, and the
// closed-loop FRF estimate from the four records against the true sampled plant.
#include "beam_system.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "poise/core/analysis.h"
#include "poise/core/frf.h"
#include "poise/core/simulate.h"
#include "poise/ident/frf_estimate.h"
#include "poise/io/records.h"

namespace poise::testing_beam {
namespace {

const std::vector<TimeRecord>& records() {
  static const std::vector<TimeRecord> r = beam_experiments();
  return r;
}

TEST(BeamSystem, PlantHasTenStatesWithTheChosenModes) {
  const StandardPlant p = beam_plant();
  EXPECT_EQ(p.nx(), 10);
  EXPECT_EQ(p.nu(), 3);
  EXPECT_EQ(p.nd(), 1);
  EXPECT_EQ(p.ny(), 4);
  EXPECT_EQ(p.nz(), 1);
  EXPECT_EQ(p.system().inputs()[3].name, "d1");
  EXPECT_EQ(p.system().outputs()[4].name, "z1");
  // Eigenvalues: four at zero (heave and pitch double integrators), then one pair per
  // flexible mode with |λ| = ω and −Re λ / |λ| = ζ.
  CVector ev = poles(p.system());
  std::vector<std::complex<double>> e(ev.data(), ev.data() + ev.size());
  std::sort(e.begin(), e.end(), [](auto a, auto b) {
    return std::abs(a) < std::abs(b) || (std::abs(a) == std::abs(b) && a.imag() < b.imag());
  });
  for (int i = 0; i < 4; ++i) EXPECT_LT(std::abs(e[static_cast<size_t>(i)]), 1e-9);
  const auto modes = beam_modes();
  ASSERT_EQ(modes.size(), 5u);
  Index rigid = 0;
  for (const auto& m : modes) rigid += m.rigid ? 1 : 0;
  EXPECT_EQ(rigid, kNumRigidModes);
  const double f_expected[3] = {87.0, 163.0, 241.0};
  for (int n = 0; n < 3; ++n) {
    const BeamMode& m = modes[static_cast<size_t>(2 + n)];
    EXPECT_FALSE(m.rigid);
    EXPECT_EQ(m.freq_hz, f_expected[n]);
    EXPECT_GE(m.damping, 0.01);
    EXPECT_LE(m.damping, 0.02);
    for (int s = 0; s < 2; ++s) {
      const auto l = e[static_cast<size_t>(4 + 2 * n + s)];
      EXPECT_NEAR(std::abs(l) / (2.0 * M_PI), m.freq_hz, 1e-9 * m.freq_hz);
      EXPECT_NEAR(-l.real() / std::abs(l), m.damping, 1e-12);
    }
  }
}

// The analytic free–free shapes, normalized to unit modal mass: m/L ∫ ψ_i ψ_j dx = δ_ij
// (composite Simpson), and zero bending moment and shear at the free ends, ψ'' = ψ''' = 0
// (central differences; the rigid shapes satisfy it trivially).
TEST(BeamSystem, ModeShapesAreMassNormalizedOrthogonalAndFreeAtTheEnds) {
  const Index n = 4000;  // even number of intervals
  const double h = kLength / n;
  Matrix gram = Matrix::Zero(5, 5);
  for (Index k = 0; k <= n; ++k) {
    const double w = (k == 0 || k == n) ? 1.0 : (k % 2 ? 4.0 : 2.0);
    const Vector psi = mode_shapes_at(k * h);
    gram += (w * h / 3.0) * psi * psi.transpose();
  }
  gram *= kMass / kLength;
  EXPECT_LT((gram - Matrix::Identity(5, 5)).cwiseAbs().maxCoeff(), 1e-8) << gram;
  // ψ'' at the ends from a one-sided second difference of step δ, relative to the scale β²ψ.
  const double dl = 1e-4;
  for (double x0 : {0.0, kLength}) {
    const double sgn = x0 == 0.0 ? 1.0 : -1.0;
    const Vector p0 = mode_shapes_at(x0), p1 = mode_shapes_at(x0 + sgn * dl),
                 p2 = mode_shapes_at(x0 + 2 * sgn * dl), p3 = mode_shapes_at(x0 + 3 * sgn * dl);
    for (int m = 0; m < 3; ++m) {
      const double beta = kBetaL[static_cast<size_t>(m)] / kLength;
      const double scale = beta * beta * std::abs(p0(2 + m));
      // Second derivative at the end (second order one-sided): (2p0 − 5p1 + 4p2 − p3)/δ².
      const double d2 = (2 * p0(2 + m) - 5 * p1(2 + m) + 4 * p2(2 + m) - p3(2 + m)) / (dl * dl);
      EXPECT_LT(std::abs(d2) / scale, 1e-3) << "mode flex" << m + 1 << " at x = " << x0;
    }
  }
  EXPECT_THROW(mode_shapes_at(-0.01), InvalidArgument);
}

TEST(BeamSystem, SampledClosedLoopIsStable) {
  for (bool delay : {true, false}) {
    BeamOptions o;
    o.computational_delay = delay;
    const StateSpace cl = beam_closed_loop(o);
    EXPECT_EQ(cl.num_states(), delay ? 15 : 12);
    const CVector ev = poles(cl);
    const double rho = ev.cwiseAbs().maxCoeff();
    EXPECT_LT(rho, 0.999) << "delay " << delay;  // 0.999 at 4 kHz: a time constant < 0.25 s
    EXPECT_TRUE(is_stable(cl));
    // Continuous equivalents s = fs·ln λ: every pole keeps a damping ratio of at least 0.005
    // (the flexible modes stay near their open-loop 0.01–0.02; the loop takes some from the
    // third), and the rigid loops' six poles (a triple −ω_c per coordinate in continuous
    // time, split by the sampling and the delay) lie within 8–20 Hz of the 15 Hz crossover.
    double min_zeta = 1.0;
    Index near_crossover = 0;
    for (Index i = 0; i < ev.size(); ++i) {
      if (std::abs(ev(i)) < 1e-12) continue;  // a pole at the origin has no s
      const std::complex<double> sc = std::log(ev(i)) * kFs;
      min_zeta = std::min(min_zeta, -sc.real() / std::abs(sc));
      const double f = std::abs(sc) / (2.0 * M_PI);
      near_crossover += (f > 8.0 && f < 20.0) ? 1 : 0;
    }
    EXPECT_GT(min_zeta, 0.005) << "delay " << delay;
    EXPECT_EQ(near_crossover, 6) << "delay " << delay;
  }
}

// The record-by-record recursion of simulate_beam and lsim of the closed loop assembled as one
// system are two implementations of the same loop: fed the same excitation and noise they
// agree to rounding.
TEST(BeamSystem, SimulationEqualsTheClosedLoopSystem) {
  for (bool delay : {true, false}) {
    BeamOptions o;
    o.computational_delay = delay;
    const Multisine ms = beam_multisine(o);
    const Vector exc = ms.repeat(2).col(0);
    for (Index j : {Index{1}, Index{3}}) {
      const TimeRecord rec = simulate_beam(o, exc, j, ms.period, Vector(), 11);
      Matrix w = Matrix::Zero(exc.size(), 9);
      w.col(j) = exc;
      w.rightCols(5) = beam_noise(exc.size(), 11);
      const Matrix out = lsim(beam_closed_loop(o), w);
      const double ys = rec.y.cwiseAbs().maxCoeff(), us = rec.u.cwiseAbs().maxCoeff();
      EXPECT_LT((out.leftCols(4) - rec.y).cwiseAbs().maxCoeff(), 1e-9 * ys);
      EXPECT_LT((out.col(4) - rec.z).cwiseAbs().maxCoeff(), 1e-9 * ys);
      EXPECT_LT((out.rightCols(3) - rec.u).cwiseAbs().maxCoeff(), 1e-9 * us);
      EXPECT_EQ(rec.d.col(0), j == 3 ? exc : Vector::Zero(exc.size()));
    }
  }
}

TEST(BeamSystem, FourRecordsLikeTheStagesAndTheyRoundTripThroughMat) {
  const auto& rec = records();
  ASSERT_EQ(rec.size(), 4u);
  for (Index j = 0; j < 4; ++j) {
    const TimeRecord& r = rec[static_cast<size_t>(j)];
    r.validate();
    EXPECT_EQ(r.fs_hz, 4000.0);
    EXPECT_EQ(r.period, 2000);
    EXPECT_EQ(r.num_samples(), 7 * 2000);
    EXPECT_EQ(r.excited, j);
    EXPECT_EQ(r.u_channels, make_channels("u", 3, "u"));
    EXPECT_EQ(r.y_channels, make_channels("y", 4, "y"));
    EXPECT_EQ(r.z_channels, (std::vector<Channel>{{"z1", "z"}}));
    EXPECT_EQ(r.d_channels, (std::vector<Channel>{{"d1", "d"}}));
    EXPECT_EQ(r.r, beam_multisine().repeat(7));
  }
  const std::filesystem::path dir =
      std::filesystem::path(POISE_BINARY_DIR) / "test_tmp" / "beam_system";
  std::filesystem::create_directories(dir);
  const std::filesystem::path f = dir / (beam_input_name(3) + ".mat");
  write_time_record_mat(f, rec[3]);
  const TimeRecord back = read_time_record_mat(f);
  EXPECT_EQ(back.excited, 3);
  EXPECT_EQ(back.y, rec[3].y);
  EXPECT_EQ(back.d, rec[3].d);
  EXPECT_EQ(back.z_channels, rec[3].z_channels);
}

// The noise part of the measured outputs in steady state: the sensor noise plus the loop's
// response to it (the controller feeds n_y to the actuators). With X the stationary state
// covariance, A X Aᵀ − X + B Σ Bᵀ = 0 (noise inputs only, Σ = diag σ²), the lag-N covariance
// is Γ(N) = C A^N X Cᵀ + C A^(N−1) B Σ Dᵀ and Γ(0) = C X Cᵀ + D Σ Dᵀ, so the difference of two
// consecutive periods has variance 2 (Γ(0) − Γ(N)) per output.
Vector period_difference_std(const BeamOptions& o, Index N) {
  const StateSpace cl = beam_closed_loop(o);
  const Matrix B = cl.B().rightCols(5), C = cl.C().topRows(5), D = cl.D().block(0, 4, 5, 5);
  Vector s2(5);
  for (Index i = 0; i < 4; ++i) s2(i) = std::pow(kSensorNoiseM[static_cast<size_t>(i)], 2);
  s2(4) = kPoiNoiseM * kPoiNoiseM;
  const Matrix Sigma = s2.asDiagonal();
  // X = Σ_k A^k Q A^kᵀ by doubling (Smith): after m steps 2^m terms, ρ(A)^(2^40) = 0. (The
  // library's Bartels–Stewart Stein solver refuses this A: its entries span 1e-9 … 1e5, mixed
  // units of metres and newtons, and the pivot test is absolute.)
  const Matrix Q = B * Sigma * B.transpose();
  Matrix X = Q, Ak = cl.A();
  for (int m = 0; m < 40; ++m) {
    X += Ak * X * Ak.transpose();
    Ak = Ak * Ak;
  }
  const double res = (cl.A() * X * cl.A().transpose() - X + Q).cwiseAbs().maxCoeff();
  EXPECT_LT(res, 1e-12 * X.cwiseAbs().maxCoeff());
  Matrix Am1 = Matrix::Identity(cl.num_states(), cl.num_states());
  for (Index k = 0; k + 1 < N; ++k) Am1 = cl.A() * Am1;
  const Matrix g0 = C * X * C.transpose() + D * Sigma * D.transpose();
  const Matrix gN = C * cl.A() * Am1 * X * C.transpose() + C * Am1 * B * Sigma * D.transpose();
  return (2.0 * (g0 - gN).diagonal()).cwiseSqrt();
}

// After the transient period the records repeat up to the noise: per channel, the RMS
// difference of consecutive periods is the noise level computed above (y1 … y4 at their
// different levels, z at 1 nm, each raised a little by the loop). Pooled over the period pairs
// 2–3 … 6–7 (10 000 differences, ±0.7 % scatter) within 4 %; the first pair alone, which holds
// what is left of the start-up transient of the first flexible mode, within 15 %.
TEST(BeamSystem, RecordsArePeriodicAfterTheTransientAtTheNoiseLevel) {
  const Index N = 2000;
  const Vector expected = period_difference_std(BeamOptions{}, N);
  for (Index i = 0; i < 5; ++i) {
    const double sigma = i < 4 ? kSensorNoiseM[static_cast<size_t>(i)] : kPoiNoiseM;
    EXPECT_GT(expected(i), std::sqrt(2.0) * sigma);        // the loop adds to the noise
    EXPECT_LT(expected(i), 1.2 * std::sqrt(2.0) * sigma);  // but little
  }
  for (const TimeRecord& r : records()) {
    Matrix v(r.num_samples(), 5);
    v << r.y, r.z;
    for (Index c = 0; c < 5; ++c) {
      auto diff2 = [&](Index q) {  // Σ over period q+1 − period q (0-based periods)
        return (v.col(c).segment((q + 1) * N, N) - v.col(c).segment(q * N, N)).squaredNorm();
      };
      double ss = 0.0;
      for (Index q = 1; q + 1 < 7; ++q) ss += diff2(q);
      const double pooled = std::sqrt(ss / (5.0 * N)) / expected(c);
      const double first = std::sqrt(diff2(1) / double(N)) / expected(c);
      EXPECT_NEAR(pooled, 1.0, 0.04) << "record " << *r.excited << " channel " << c;
      EXPECT_NEAR(first, 1.0, 0.15) << "record " << *r.excited << " channel " << c;
    }
  }
  // Without the transient period dropped the first difference is the start-up transient,
  // orders of magnitude above the noise.
  const TimeRecord& r0 = records()[0];
  const double start = (r0.y.col(0).segment(N, N) - r0.y.col(0).head(N)).norm() / std::sqrt(N);
  EXPECT_GT(start, 100.0 * expected(0));
}

// The closed-loop estimate P̂ = Ŷ Û⁻¹ from the four records against the ZOH-sampled true plant
// on the 150 lines 2 … 300 Hz, all 5 × 4 entries.
TEST(BeamSystem, FrfEstimateMatchesTheTrueSampledPlant) {
  FrfOptions fo;
  fo.transient_periods = 1;
  const FrfEstimate est = estimate_frf(records(), fo);
  ASSERT_EQ(est.frf.num_frequencies(), 150);
  EXPECT_DOUBLE_EQ(est.frf.freq_hz()(0), 2.0);
  EXPECT_DOUBLE_EQ(est.frf.freq_hz()(149), 300.0);
  EXPECT_EQ(est.periods, 6);
  EXPECT_TRUE(est.warnings.empty()) << est.warnings.front();
  const FrfData truth =
      frequency_response(c2d(beam_plant().system(), 1.0 / kFs), est.frf.freq_hz());
  std::vector<double> rel;
  double inside = 0.0;
  for (Index k = 0; k < est.frf.num_frequencies(); ++k) {
    const Matrix b = est.bound(k);
    const CMatrix err = est.frf.at(k) - truth.at(k);
    for (Index j = 0; j < 4; ++j)
      for (Index i = 0; i < 5; ++i) {
        rel.push_back(std::abs(err(i, j)) / std::abs(truth.at(k)(i, j)));
        inside += std::abs(err(i, j)) <= b(i, j) ? 1.0 : 0.0;
      }
  }
  inside /= static_cast<double>(rel.size());
  std::sort(rel.begin(), rel.end());
  const double median = rel[rel.size() / 2];
  const double p90 = rel[rel.size() * 9 / 10];
  RecordProperty("median_relative_error", std::to_string(median));
  RecordProperty("fraction_inside_95", std::to_string(inside));
  EXPECT_LT(median, 1e-3);
  EXPECT_LT(p90, 1e-2);
  EXPECT_GT(inside, 0.80);
  EXPECT_LT(inside, 0.995);  // bounds that are not absurdly wide
}

// The rigid loops cross over at the design bandwidth: at f_c the loop gain of each rigid
// coordinate, L = C(z) · S P_yu(z) G⁺ · z⁻¹ (sampled plant, delay), has magnitude 1 to within
// the flexible modes' quasi-static share and the sampling, and the coordinates barely couple.
TEST(BeamSystem, RigidLoopsCrossOverAtTheBandwidth) {
  const BeamOptions o;
  const Vector f = Vector::Constant(1, o.bandwidth_hz);
  const CMatrix P = frequency_response(c2d(beam_plant().system(), 1.0 / kFs), f).at(0);
  const std::complex<double> ch =
      frequency_response(rigid_controller(kMass, o.bandwidth_hz), f).at(0)(0, 0);
  const std::complex<double> cp =
      frequency_response(rigid_controller(kMass * kLength * kLength / 12, o.bandwidth_hz), f)
          .at(0)(0, 0);
  const std::complex<double> delay = std::exp(std::complex<double>(0, -2 * M_PI * f(0) / kFs));
  CMatrix C = CMatrix::Zero(2, 2);
  C(0, 0) = ch;
  C(1, 1) = cp;
  const CMatrix Lg = C * sensor_to_rigid().cast<std::complex<double>>() * P.topLeftCorner(4, 3) *
                     rigid_to_actuator().cast<std::complex<double>>() * delay;
  EXPECT_NEAR(std::abs(Lg(0, 0)), 1.0, 0.05);
  EXPECT_NEAR(std::abs(Lg(1, 1)), 1.0, 0.05);
  EXPECT_LT(std::abs(Lg(0, 1)), 0.02);
  EXPECT_LT(std::abs(Lg(1, 0)), 0.02);
  // Phase margin of the lead design (53° continuous), less the delay and the ZOH.
  for (Index i = 0; i < 2; ++i) {
    const double pm = 180.0 + std::arg(Lg(i, i)) * 180.0 / M_PI;
    EXPECT_GT(pm, 45.0);
    EXPECT_LT(pm, 53.2);
  }
}

// The scenarios against the closed loop as one system: the constant force settles at its
// static response (I − A)⁻¹ B (the loop has no integral action), the 10 Hz force gives at z the
// amplitude of the closed loop's d → z response.
TEST(BeamSystem, DisturbanceScenariosAgreeWithTheClosedLoop) {
  const BeamOptions o;
  const auto sc = beam_scenarios(o, 1.0, 0.5);
  ASSERT_EQ(sc.size(), 2u);
  for (const BeamScenario& s : sc) {
    s.record.validate();
    EXPECT_EQ(s.record.period, 0);
    EXPECT_FALSE(s.record.excited);
    EXPECT_EQ(s.record.num_samples(), 4000);
    EXPECT_DOUBLE_EQ(s.record.d.cwiseAbs().maxCoeff(), 0.5);
  }
  const StateSpace cl = beam_closed_loop(o);
  const Index n = cl.num_states();
  const Vector dc = cl.C().topRows(5) *
                    (Matrix::Identity(n, n) - cl.A()).partialPivLu().solve(cl.B().col(3)) * 0.5;
  const TimeRecord& c = sc[0].record;
  const Index tail = 1000;  // the last 0.25 s, after 0.75 s of settling
  for (Index i = 0; i < 5; ++i) {
    const double sigma = i < 4 ? kSensorNoiseM[static_cast<size_t>(i)] : kPoiNoiseM;
    const double mean = i < 4 ? c.y.col(i).tail(tail).mean() : c.z.col(0).tail(tail).mean();
    EXPECT_NEAR(mean, dc(i), 5.0 * sigma / std::sqrt(double(tail))) << "output " << i;
    EXPECT_GT(std::abs(dc(i)), 1e3 * sigma);
  }
  // 10 Hz: the complex amplitude of z over the last 0.5 s (5 whole cycles).
  const TimeRecord& s10 = sc[1].record;
  std::complex<double> a = 0.0;
  const Index m = 2000, k0 = 4000 - m;
  for (Index k = k0; k < 4000; ++k)
    a += s10.z(k, 0) * std::exp(std::complex<double>(0, -2 * M_PI * 10.0 * k / kFs));
  a *= 2.0 / double(m);
  const FrfData g = frequency_response(cl, Vector::Constant(1, 10.0));
  const double expected = 0.5 * std::abs(g.at(0)(4, 3));
  EXPECT_NEAR(std::abs(a), expected, 1e-3 * expected);
}

}  // namespace
}  // namespace poise::testing_beam
