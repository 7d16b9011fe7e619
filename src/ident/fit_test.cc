#include "poise/ident/fit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <sstream>
#include <tuple>

#include "poise/core/discretize.h"
#include "poise/core/error.h"
#include "poise/ident/frf_estimate.h"
#include "poise/ident/multisine.h"
#include "poise/lab/experiment.h"
#include "poise/stage/stage.h"
#include "test_loop.h"

namespace poise {
namespace {

std::vector<Channel> io(const std::string& a, Index na, const std::string& b, Index nb) {
  auto c = make_channels(a, na, a);
  auto d = make_channels(b, nb, b);
  c.insert(c.end(), d.begin(), d.end());
  return c;
}

// A 4×4 modal model (3 sensors + POI, 3 actuators + hood): rank-3 M_inv, full D, one mode.
struct Truth {
  Matrix M, D;
  FittedMode mode;
  StandardPlant plant(bool with_mode) const {
    std::vector<FittedMode> modes;
    if (with_mode) modes.push_back(mode);
    return realize_modal_model(M, 3, D, modes, io("u", 3, "d", 1), io("y", 3, "z", 1));
  }
};

Truth make_truth() {
  Truth t;
  Matrix Cr(4, 3), Br(4, 3);
  Cr << 1, 0.2, -0.3, 1, -0.25, 0.1, 1, 0.05, 0.3, 1, 0.0, 0.0;
  Br << 1, 0.2, -0.3, 1, -0.25, 0.1, 1, 0.05, 0.3, 1, 0.02, -0.01;
  const Vector inv_mass = (Vector(3) << 1.0 / 20.0, 1.0 / 2.0, 1.0 / 3.0).finished();
  t.M = Cr * inv_mass.asDiagonal() * Br.transpose();
  t.D = Matrix(4, 4);
  t.D << 1, 2, 3, 4, 2, 5, 1, 0, 3, 1, 6, 2, 4, 0, 2, 7;
  t.D *= -2e-9;
  t.mode.freq_hz = 120.0;
  t.mode.damping = 0.015;
  t.mode.b = Vector(4);
  t.mode.b << 0.8, -0.5, 0.3, 1.0;
  t.mode.c = Vector(4);
  t.mode.c << 0.4, 0.7, -0.6, -1.0;
  return t;
}

FrfEstimate exact_frf(const StandardPlant& plant, const Vector& f) {
  FrfEstimate est;
  est.frf = frequency_response(plant.system(), f);
  est.fs_hz = 0.0;
  return est;
}

Vector lines(double f0, double f1, double df) {
  const Index n = static_cast<Index>(std::round((f1 - f0) / df)) + 1;
  return Vector::LinSpaced(n, f0, f0 + df * static_cast<double>(n - 1));
}

TEST(FitRigidCompliance, RecoversAnExactP1) {
  const Truth t = make_truth();
  const auto est = exact_frf(t.plant(false), lines(1, 150, 1));
  const FitResult res = fit_rigid_compliance(est);
  EXPECT_EQ(res.report.status, FitStatus::kConverged);
  EXPECT_EQ(res.model.nx(), 6);
  EXPECT_EQ(res.model.nu(), 3);
  EXPECT_EQ(res.model.nd(), 1);
  EXPECT_EQ(res.model.ny(), 3);
  EXPECT_EQ(res.model.nz(), 1);
  EXPECT_LT((res.model.system().D() - t.D).norm(), 1e-9 * t.D.norm());
  // M_inv = C A B, the s²-asymptote of the realization.
  const Matrix Mfit = res.model.system().C() * res.model.A() * res.model.system().B();
  EXPECT_LT((Mfit - t.M).norm(), 1e-9 * t.M.norm());
  const FrfData back = frequency_response_like(res.model.system(), est.frf);
  for (Index k = 0; k < back.num_frequencies(); ++k)
    EXPECT_LT((back.at(k) - est.frf.at(k)).norm(), 1e-9 * est.frf.at(k).norm()) << k;
  ASSERT_EQ(res.report.rigid_singular_values.size(), 4);
  EXPECT_LT(res.report.rigid_singular_values(3), 1e-9 * res.report.rigid_singular_values(0));
}

TEST(FitModal, RoundTripRecoversTheParameters) {
  const Truth t = make_truth();
  const auto est = exact_frf(t.plant(true), lines(1, 150, 1));
  FitOptions opt;
  opt.num_modes = 1;
  const FitResult res = fit_modal(est, opt);
  EXPECT_EQ(res.report.status, FitStatus::kConverged) << res.report.message;
  EXPECT_EQ(res.model.nx(), 8);
  ASSERT_EQ(res.report.modes.size(), 1u);
  const FittedMode& md = res.report.modes[0];
  EXPECT_NEAR(md.freq_hz, 120.0, 1e-6);
  EXPECT_NEAR(md.damping, 0.015, 1e-7);
  const Matrix R = md.c * md.b.transpose();
  const Matrix Rt = t.mode.c * t.mode.b.transpose();
  EXPECT_LT((R - Rt).norm(), 1e-6 * Rt.norm());
  EXPECT_LT((res.model.system().D() - t.D).norm(), 1e-6 * t.D.norm());
  EXPECT_LT(res.report.cost, 1e-12 * res.report.initial_cost + 1e-20);
  const FrfData back = frequency_response_like(res.model.system(), est.frf);
  for (Index k = 0; k < back.num_frequencies(); ++k)
    EXPECT_LT((back.at(k) - est.frf.at(k)).norm(), 1e-6 * est.frf.at(k).norm()) << k;
}

TEST(FitModal, ResonanceAndLowFrequencyBoundsOnMeasuredLoop) {
  using namespace testing_loop;
  const StandardPlant plant = test_plant();
  MultisineSpec spec;
  spec.fs_hz = kFs;
  spec.f0_hz = 1;
  spec.f_min_hz = 1;
  spec.f_max_hz = 150;
  const Multisine ms = design_multisine(spec);
  LoopParams lp;
  lp.periods = 12;
  const auto records = run_loop_experiments(plant, ms, lp);
  FrfOptions fo;
  fo.transient_periods = 2;
  const FrfEstimate est = estimate_frf(records, fo);

  FitOptions o2;
  o2.num_modes = 1;
  o2.rigid_rank = 2;
  o2.inverse_variance_weight = true;
  const FitResult p2 = fit_modal(est, o2);
  ASSERT_EQ(p2.report.modes.size(), 1u);
  EXPECT_NEAR(p2.report.modes[0].freq_hz, kModeHz, 0.01 * kModeHz);
  EXPECT_NEAR(p2.report.modes[0].damping, kModeZeta, 0.2 * kModeZeta);

  FitOptions o1;
  o1.rigid_rank = 2;
  o1.f_max_hz = 20;
  o1.inverse_variance_weight = true;
  const FitResult p1 = fit_rigid_compliance(est, o1);
  EXPECT_EQ(p1.model.nx(), 4);
  EXPECT_EQ(p2.model.nx(), 6);

  // Fraction of (line, element) pairs at f ≤ f_hi where the ZOH discretization of the model
  // (what the fit matches, and what a discrete observer uses) lies in the 95 % disc.
  auto inside = [](const FitResult& res, const FrfEstimate& e, double f_hi) {
    double in = 0.0, n = 0.0;
    const FrfData model = frequency_response_like(c2d(res.model.system(), 1.0 / e.fs_hz), e.frf);
    for (Index k = 0; k < e.frf.num_frequencies() && e.frf.freq_hz()(k) <= f_hi; ++k) {
      const Matrix b = e.bound(k);
      for (Index i = 0; i < 3; ++i)
        for (Index j = 0; j < 3; ++j) {
          in += std::abs(e.frf.at(k)(i, j) - model.at(k)(i, j)) <= b(i, j) ? 1.0 : 0.0;
          n += 1.0;
        }
    }
    return in / n;
  };
  // P2 has the plant's structure: within the bounds over the whole band, even at this very high
  // signal-to-noise ratio (relative bounds ≈ 1e-6 at low frequency).
  EXPECT_GT(inside(p2, est, 150.0), 0.85);
  // P1 lacks the mode: its structural error, ≈ 2ζ(f/f_mode)³ relative at low frequency (the
  // mode's damping term, which a real P1 cannot carry), is below the uncertainty of a
  // measurement at a realistic SNR (sensor noise 0.3 µm here) at low frequency, not at 1e-6.
  EXPECT_LT(inside(p1, est, 8.0), 0.5);
  LoopParams noisy = lp;
  noisy.noise_y = 3e-7;
  noisy.noise_z = 3e-7;
  const FrfEstimate est_noisy = estimate_frf(run_loop_experiments(plant, ms, noisy), fo);
  const FitResult p1n = fit_rigid_compliance(est_noisy, o1);
  const FitResult p2n = fit_modal(est_noisy, o2);
  EXPECT_GT(inside(p1n, est_noisy, 10.0), 0.85) << inside(p1n, est_noisy, 10.0);
  EXPECT_GT(inside(p2n, est_noisy, 10.0), 0.85) << inside(p2n, est_noisy, 10.0);
  // The aid to choose the number of modes: P1's residual peaks near the missing mode.
  FitOptions o1full;
  o1full.rigid_rank = 2;
  const FitResult p1full = fit_rigid_compliance(est, o1full);
  ASSERT_GT(p1full.report.residual_peaks_hz.size(), 0);
  EXPECT_NEAR(p1full.report.residual_peaks_hz(0), kModeHz, 6.0);
}

// The FRF of the small closed loop (test_loop.h: heave and pitch rigid modes, one mode at 80 Hz),
// 1–150 Hz, 12 periods of which 2 transient, as in the test above.
const FrfEstimate& loop_frf() {
  static const FrfEstimate est = [] {
    using namespace testing_loop;
    MultisineSpec spec;
    spec.fs_hz = kFs;
    spec.f0_hz = 1;
    spec.f_min_hz = 1;
    spec.f_max_hz = 150;
    LoopParams lp;
    lp.periods = 12;
    FrfOptions fo;
    fo.transient_periods = 2;
    return estimate_frf(run_loop_experiments(test_plant(), design_multisine(spec), lp), fo);
  }();
  return est;
}

// @p est with output @p i scaled by @p c_out and input @p j by @p c_in (FRF and covariance).
FrfEstimate scaled_channels(const FrfEstimate& est, Index i, double c_out, Index j, double c_in) {
  const Index p = est.frf.num_outputs(), m = est.frf.num_inputs();
  Vector t = Vector::Ones(p * m);  // scale of vec P̂
  for (Index jj = 0; jj < m; ++jj)
    for (Index ii = 0; ii < p; ++ii)
      t(ii + p * jj) = (ii == i ? c_out : 1.0) * (jj == j ? c_in : 1.0);
  std::vector<CMatrix> G, cov;
  for (Index k = 0; k < est.frf.num_frequencies(); ++k) {
    G.push_back((est.frf.at(k).reshaped().cwiseProduct(t.cast<Complex>())).reshaped(p, m));
    cov.push_back(t.asDiagonal() * est.frf.covariance(k) * t.asDiagonal());
  }
  FrfEstimate out = est;
  out.frf = FrfData(est.frf.freq_hz(), G, est.frf.inputs(), est.frf.outputs());
  out.frf.set_covariance(cov);
  return out;
}

// The loop has two rigid-body modes; the former default min(3, p, m) kept a spurious third.
TEST(RigidRank, TwoRigidBodyModesOfTheTestLoopFromTheData) {
  const FrfEstimate& est = loop_frf();
  const FitResult p1 = fit_rigid_compliance(est);
  FitOptions o2;
  o2.num_modes = 1;
  const FitResult p2 = fit_modal(est, o2);
  for (const FitResult* res : {&p1, &p2}) {
    const FitReport& rep = res->report;
    EXPECT_EQ(rep.rigid_rank, 2) << rep.rigid_rank_decision;
    EXPECT_TRUE(rep.rigid_rank_from_data);
    ASSERT_EQ(rep.rigid_whitened_singular_values.size(), 3);
    EXPECT_NEAR(rep.rigid_rank_threshold, kRigidRankKappa * 2.0 * std::sqrt(3.0), 1e-12);
    // Clear of the threshold on either side.
    EXPECT_GT(rep.rigid_whitened_singular_values(1), 10.0 * rep.rigid_rank_threshold);
    EXPECT_LT(rep.rigid_whitened_singular_values(2), 0.5 * rep.rigid_rank_threshold);
    EXPECT_EQ(rep.rigid_rank_decision.rfind("rank 2: whitened singular values", 0), 0u)
        << rep.rigid_rank_decision;
  }
  EXPECT_EQ(p1.model.nx(), 4);
  EXPECT_EQ(p2.model.nx(), 6);
  // An explicit rank overrides the rule; the report still shows the rule's figures.
  FitOptions o3;
  o3.rigid_rank = 3;
  const FitResult p1_3 = fit_rigid_compliance(est, o3);
  EXPECT_EQ(p1_3.report.rigid_rank, 3);
  EXPECT_FALSE(p1_3.report.rigid_rank_from_data);
  EXPECT_EQ(p1_3.report.rigid_whitened_singular_values, p1.report.rigid_whitened_singular_values);
  EXPECT_EQ(p1_3.model.nx(), 6);
}

TEST(RigidRank, InvariantToChannelScaling) {
  const FrfEstimate& est = loop_frf();
  const FitResult ref = fit_rigid_compliance(est);
  // Output y1 in µm instead of m, input d in kN instead of N; then a single output by 1e-6.
  for (const auto& [i, c_out, j, c_in] :
       {std::tuple<Index, double, Index, double>{0, 1e6, 2, 1e-3}, {2, 1e-6, 0, 1.0}}) {
    const FrfEstimate sc = scaled_channels(est, i, c_out, j, c_in);
    const FitResult res = fit_rigid_compliance(sc);
    EXPECT_EQ(res.report.rigid_rank, ref.report.rigid_rank) << res.report.rigid_rank_decision;
    const Vector& a = res.report.rigid_whitened_singular_values;
    const Vector& b = ref.report.rigid_whitened_singular_values;
    for (Index k = 0; k < b.size(); ++k) EXPECT_NEAR(a(k), b(k), 1e-6 * b(0)) << k;
    FitOptions o2;
    o2.num_modes = 1;
    EXPECT_EQ(fit_modal(sc, o2).report.rigid_rank, 2);
  }
}

// The default stage (heave, roll, pitch) has three rigid-body modes.
TEST(RigidRank, ThreeRigidBodyModesOfTheDefaultStage) {
  const Stage stage(default_stage_config());
  MultisineSpec spec;
  spec.fs_hz = stage.config().fs_hz;
  const FrfEstimate est =
      estimate_frf(run_identification_experiments(stage, design_multisine(spec), {}));
  const FitResult p1 = fit_rigid_compliance(est);
  EXPECT_EQ(p1.report.rigid_rank, 3) << p1.report.rigid_rank_decision;
  EXPECT_TRUE(p1.report.rigid_rank_from_data);
  ASSERT_EQ(p1.report.rigid_whitened_singular_values.size(), 5);
  EXPECT_GT(p1.report.rigid_whitened_singular_values(2), 100.0 * p1.report.rigid_rank_threshold);
  FitOptions o2;
  o2.num_modes = 1;
  const FitResult p2 = fit_modal(est, o2);
  EXPECT_EQ(p2.report.rigid_rank, 3) << p2.report.rigid_rank_decision;
}

// Exact data without covariance: the gap rule.
TEST(RigidRank, GapRuleWithoutCovariance) {
  const Truth t = make_truth();
  const FitResult res = fit_rigid_compliance(exact_frf(t.plant(false), lines(1, 150, 1)));
  EXPECT_EQ(res.report.rigid_rank, 3) << res.report.rigid_rank_decision;
  EXPECT_TRUE(std::isnan(res.report.rigid_rank_threshold));
  EXPECT_NE(res.report.rigid_rank_decision.find("no covariance: largest gap"), std::string::npos)
      << res.report.rigid_rank_decision;
}

// Portable random numbers: 53-bit uniforms from mt19937_64, normals by Box–Muller.
struct PortableRandom {
  std::mt19937_64 gen;
  double uniform() { return static_cast<double>(gen() >> 11) * 0x1.0p-53; }
  double normal() {
    const double u = uniform(), v = uniform();
    return std::sqrt(-2.0 * std::log(1.0 - u)) * std::cos(2.0 * M_PI * v);
  }
};

// The case of BM_IdentFitModal3_Synthetic5x4 (bench/bench_ident.cc, same construction): the ZOH
// discretization at 3 kHz of a 5×4 modal model on the 200 lines 1.5, 3, …, 300 Hz, two
// rigid-body modes, a compliance
// D and modes at 87, 163 and 241 Hz (ζ = 0.01, 0.015, 0.02), circular complex noise of
// σ_k = 3e-4 ‖P(f_k)‖_F/√(pm) per element with σ_k² as its covariance.
FrfEstimate synthetic_modal_frf() {
  const Index p = 5, m = 4, K = 200;
  const double fs_hz = 3000.0;
  PortableRandom rng{std::mt19937_64(7)};
  Matrix Cr(p, 2), Br(m, 2);
  Cr << 1, -0.8, 1, 0.9, 1, 0.1, 1, -0.3, 1, 0.5;
  Br << 1, -1, 1, 1, 1, 0.3, 0.6, -0.8;
  const Matrix M =
      Cr * (Vector(2) << 1.0 / 25.0, 1.0 / 4.0).finished().asDiagonal() * Br.transpose();
  Matrix D(p, m);
  for (Index i = 0; i < D.size(); ++i) D.data()[i] = -2e-9 * (1.0 + rng.uniform());
  const double f_mode[3] = {87.0, 163.0, 241.0}, zeta[3] = {0.01, 0.015, 0.02};
  std::vector<FittedMode> modes(3);
  for (size_t i = 0; i < 3; ++i) {
    modes[i].freq_hz = f_mode[i];
    modes[i].damping = zeta[i];
    modes[i].c = Vector(p);
    modes[i].b = Vector(m);
    for (Index j = 0; j < p; ++j) modes[i].c(j) = 2.0 * rng.uniform() - 1.0;
    for (Index j = 0; j < m; ++j) modes[i].b(j) = 2.0 * rng.uniform() - 1.0;
  }
  const Vector f = Vector::LinSpaced(K, 1.5, 300.0);
  const StandardPlant plant =
      realize_modal_model(M, 2, D, modes, io("u", 3, "d", 1), io("y", 4, "z", 1));
  // The FRF between the sampled applied input and the sampled output: the ZOH discretization.
  const FrfData exact = frequency_response(c2d(plant.system(), 1.0 / fs_hz), f);
  std::vector<CMatrix> G, cov;
  for (Index k = 0; k < K; ++k) {
    CMatrix g = exact.at(k);
    const double sigma = 3e-4 * g.norm() / std::sqrt(static_cast<double>(p * m));
    for (Index i = 0; i < g.size(); ++i)
      g.data()[i] += sigma / std::sqrt(2.0) * Complex(rng.normal(), rng.normal());
    G.push_back(g);
    cov.push_back(CMatrix::Identity(p * m, p * m) * (sigma * sigma));
  }
  FrfEstimate est;
  est.frf = FrfData(f, G, exact.inputs(), exact.outputs());
  est.frf.set_covariance(cov);
  est.periods = 10;
  est.radius_factor = confidence_radius_factor(est.periods, est.level);
  est.fs_hz = fs_hz;
  return est;
}

TEST(FitModal, FindsThreeModesOfASynthetic5x4Frf) {
  const FrfEstimate est = synthetic_modal_frf();
  FitOptions opt;
  opt.num_modes = 3;
  const FitResult res = fit_modal(est, opt);
  EXPECT_NE(res.report.status, FitStatus::kFailed) << res.report.message;
  EXPECT_EQ(res.report.rigid_rank, 2) << res.report.rigid_rank_decision;
  ASSERT_EQ(res.report.modes.size(), 3u);
  const double f_true[3] = {87.0, 163.0, 241.0}, zeta_true[3] = {0.01, 0.015, 0.02};
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(res.report.modes[i].freq_hz, f_true[i], 0.005 * f_true[i]) << i;
    EXPECT_NEAR(res.report.modes[i].damping, zeta_true[i], 0.2 * zeta_true[i]) << i;
  }
  EXPECT_EQ(res.model.nx(), 2 * 2 + 2 * 3);
}

// The modes' standard deviations (FitReport::modes) by Monte Carlo: a 2×2 system with two
// modes (the structure exact, continuous), circular complex noise of 1 % of each element with
// that variance as the covariance, 200 draws; the 95 % interval f ± 1.96 σ_f (and ζ alike)
// must cover the truth about 95 % of the time.
TEST(FitModal, ModeStandardDeviationsCoverTheTruth) {
  std::vector<FittedMode> truth(2);
  truth[0].freq_hz = 40.0;
  truth[0].damping = 0.02;
  truth[0].b = Vector(2);
  truth[0].b << 1.0, 0.4;
  truth[0].c = Vector(2);
  truth[0].c << 0.8, -0.5;
  truth[1].freq_hz = 63.0;
  truth[1].damping = 0.01;
  truth[1].b = Vector(2);
  truth[1].b << -0.3, 1.0;
  truth[1].c = Vector(2);
  truth[1].c << 0.6, 0.9;
  const Matrix D = Matrix::Constant(2, 2, 1e-4);
  const StandardPlant plant =
      realize_modal_model(Matrix::Zero(2, 2), 0, D, truth, io("u", 2, "d", 0), io("y", 2, "z", 0));
  const Vector f = lines(20, 90, 0.5);
  const FrfData exact = frequency_response(plant.system(), f);
  PortableRandom rng{std::mt19937_64(99)};
  const int draws = 200;
  int covered[4] = {0, 0, 0, 0}, finite = 0;
  for (int d = 0; d < draws; ++d) {
    std::vector<CMatrix> G, cov;
    for (Index k = 0; k < f.size(); ++k) {
      CMatrix g = exact.at(k);
      CMatrix c = CMatrix::Zero(4, 4);
      for (Index i = 0; i < 4; ++i) {
        const double sigma = 0.01 * std::abs(g.data()[i]);
        g.data()[i] += sigma / std::sqrt(2.0) * Complex(rng.normal(), rng.normal());
        c(i, i) = sigma * sigma;
      }
      G.push_back(g);
      cov.push_back(c);
    }
    FrfEstimate est;
    est.frf = FrfData(f, G, exact.inputs(), exact.outputs());
    est.frf.set_covariance(cov);
    est.periods = 10;
    est.radius_factor = confidence_radius_factor(est.periods, est.level);
    FitOptions opt;
    opt.num_modes = 2;
    opt.rigid_rank = 0;
    opt.sampled_zoh = false;
    opt.initial_freq_hz = (Vector(2) << 41.0, 62.0).finished();
    const FitResult res = fit_modal(est, opt);
    ASSERT_EQ(res.report.modes.size(), 2u);
    bool all = true;
    for (size_t i = 0; i < 2; ++i) {
      const FittedMode& m = res.report.modes[i];
      all = all && std::isfinite(m.freq_std_hz) && std::isfinite(m.damping_std);
      covered[2 * i] += std::abs(m.freq_hz - truth[i].freq_hz) <= 1.96 * m.freq_std_hz;
      covered[2 * i + 1] += std::abs(m.damping - truth[i].damping) <= 1.96 * m.damping_std;
    }
    finite += all;
  }
  EXPECT_EQ(finite, draws);
  for (int q = 0; q < 4; ++q) {
    const double share = static_cast<double>(covered[q]) / draws;
    EXPECT_GT(share, 0.89) << "parameter " << q;
    EXPECT_LT(share, 0.995) << "parameter " << q;
  }
}

TEST(Fit, RefusesBadOptions) {
  const Truth t = make_truth();
  const auto est = exact_frf(t.plant(true), lines(1, 150, 1));
  FitOptions opt;
  EXPECT_THROW(fit_modal(est, opt), InvalidArgument);  // num_modes 0
  opt.num_modes = 1;
  opt.rigid_rank = 5;
  EXPECT_THROW(fit_modal(est, opt), InvalidArgument);
  opt.rigid_rank.reset();
  opt.weight = Vector::Ones(3);
  EXPECT_THROW(fit_modal(est, opt), InvalidArgument);
  opt.weight.resize(0);
  opt.inverse_variance_weight = true;  // no covariance
  EXPECT_THROW(fit_modal(est, opt), InvalidArgument);
}

}  // namespace
}  // namespace poise
