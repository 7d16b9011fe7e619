// The closed-loop FRF estimator on a small sampled loop simulated here: a free 2-sensor,
// 2-actuator plant (heave, pitch, one flexible mode) with a disturbance input d and a
// performance output z, under decentralized PD control. The true sampled FRF is known exactly
// (ZOH discretization of the same plant), so coverage of the 95 % bounds can be counted. The
// multi-reference LPM on an open-loop structure excited by two shakers at once (Shakers below).
#include "poise/ident/frf_estimate.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <unsupported/Eigen/FFT>
#include <vector>

#include "poise/core/discretize.h"
#include "poise/core/error.h"
#include "poise/core/standard_plant.h"
#include "poise/ident/multisine.h"
#include "test_loop.h"

namespace poise {
namespace {

using testing_loop::LoopParams;
using testing_loop::run_loop_experiments;
using testing_loop::test_plant;

struct Coverage {
  double inside = 0.0;     // fraction of (line, element) pairs inside the 95 % disc
  double rms_error = 0.0;  // RMS of |P̂ − P| / |P| over all elements and lines
  double mean_z2 = 0.0;    // mean of |P̂ − P|² / var
};

Coverage coverage(const FrfEstimate& est, const FrfData& truth) {
  Coverage c;
  double n = 0.0;
  for (Index k = 0; k < est.frf.num_frequencies(); ++k) {
    const Matrix b = est.bound(k);
    const Matrix var = est.frf.variance(k);
    const CMatrix err = est.frf.at(k) - truth.at(k);
    for (Index j = 0; j < err.cols(); ++j)
      for (Index i = 0; i < err.rows(); ++i) {
        n += 1.0;
        c.inside += std::abs(err(i, j)) <= b(i, j) ? 1.0 : 0.0;
        c.rms_error += std::norm(err(i, j)) / std::norm(truth.at(k)(i, j));
        c.mean_z2 += std::norm(err(i, j)) / var(i, j);
      }
  }
  c.inside /= n;
  c.rms_error = std::sqrt(c.rms_error / n);
  c.mean_z2 /= n;
  return c;
}

Multisine test_multisine() {
  MultisineSpec spec;
  spec.fs_hz = 2000;
  spec.f0_hz = 2;
  spec.f_min_hz = 2;
  spec.f_max_hz = 300;
  spec.rms = 1.0;
  return design_multisine(spec);
}

TEST(EstimateFrf, TrueFrfInsideBoundsOnAbout95PercentOfLines) {
  const StandardPlant plant = test_plant();
  const Multisine ms = test_multisine();
  LoopParams lp;
  lp.noise_y = 2e-8;
  lp.noise_z = 2e-8;
  lp.periods = 10;
  const auto records = run_loop_experiments(plant, ms, lp);
  FrfOptions opt;
  opt.transient_periods = 2;
  const FrfEstimate est = estimate_frf(records, opt);
  ASSERT_EQ(est.frf.num_frequencies(), static_cast<Index>(ms.line_bins.size()));
  ASSERT_EQ(est.frf.num_inputs(), 3);
  ASSERT_EQ(est.frf.num_outputs(), 3);
  EXPECT_EQ(est.periods, 8);
  EXPECT_EQ(est.frf.inputs()[2].group, "d");
  EXPECT_EQ(est.frf.outputs()[2].group, "z");
  const FrfData truth = frequency_response(c2d(plant.system(), 1.0 / 2000.0), est.frf.freq_hz());
  const Coverage c = coverage(est, truth);
  // 150 lines × 9 elements; a correct first-order covariance gives ≈ 95 %.
  EXPECT_GT(c.inside, 0.90) << "coverage " << c.inside;
  EXPECT_LT(c.inside, 0.99) << "coverage " << c.inside;
  EXPECT_NEAR(c.mean_z2, 1.0, 0.2);  // E|δ|²/σ² = 1
  EXPECT_TRUE(est.warnings.empty()) << est.warnings.front();
}

TEST(EstimateFrf, ErrorShrinksLikeOneOverSqrtPeriods) {
  const StandardPlant plant = test_plant();
  const Multisine ms = test_multisine();
  LoopParams lp;
  lp.noise_y = 2e-8;
  lp.noise_z = 2e-8;
  lp.periods = 2 + 32;
  const auto records = run_loop_experiments(plant, ms, lp);
  const FrfData truth = frequency_response(c2d(plant.system(), 1.0 / 2000.0), ms.line_freq_hz);
  // Same data, 4 and 32 periods kept (transients dropped): the error ratio is √8 ≈ 2.83.
  auto trimmed = [&](Index keep) {
    auto r = records;
    for (auto& t : r) {
      const Index n = (2 + keep) * ms.period;
      t.r = t.r.topRows(n).eval();
      t.u = t.u.topRows(n).eval();
      t.y = t.y.topRows(n).eval();
      t.z = t.z.topRows(n).eval();
      t.d = t.d.topRows(n).eval();
    }
    FrfOptions opt;
    opt.transient_periods = 2;
    return estimate_frf(r, opt);
  };
  const double e4 = coverage(trimmed(4), truth).rms_error;
  const double e32 = coverage(trimmed(32), truth).rms_error;
  EXPECT_NEAR(e4 / e32, std::sqrt(8.0), 0.35 * std::sqrt(8.0)) << e4 << " " << e32;
  // The estimated variance shrinks like 1/P as well.
  const double v4 = trimmed(4).frf.variance(10).sum();
  const double v32 = trimmed(32).frf.variance(10).sum();
  EXPECT_NEAR(v4 / v32, 8.0, 4.0);
}

TEST(EstimateFrf, WarnsAboutTransientAndReportsNoiseLevel) {
  const StandardPlant plant = test_plant();
  const Multisine ms = test_multisine();
  LoopParams lp;
  lp.periods = 6;
  const auto records = run_loop_experiments(plant, ms, lp);
  const FrfEstimate raw = estimate_frf(records);  // the first period holds the start-up
  EXPECT_FALSE(raw.warnings.empty());
  FrfOptions opt;
  opt.transient_periods = 2;
  const FrfEstimate est = estimate_frf(records, opt);
  EXPECT_TRUE(est.warnings.empty());
  // Linear loop: above the band only noise, far below the signal.
  ASSERT_EQ(est.noise_level.rows(), 3);
  ASSERT_EQ(est.noise_level.cols(), 3);
  EXPECT_LT(est.noise_level.maxCoeff(), 1e-2);
  EXPECT_GT(est.noise_level.minCoeff(), 0.0);
}

// The sensor noise from the period-to-period scatter in [fs/4, fs/2): the loop's y and z carry
// white noise of σ noise_y and noise_z (test_loop.h), the truth of every output channel.
TEST(EstimateFrf, OutputNoiseStdMatchesTheSensorNoise) {
  const StandardPlant plant = test_plant();
  const Multisine ms = test_multisine();  // lines 2–300 Hz, below fs/4 = 500 Hz
  // Different levels on y and z per run; P = 8 and P = 2 periods after the transient (with
  // P = 2 a scatter normalized by P instead of P − 1 is 29 % low). Measured σ̂/σ 1.001–1.008
  // (P = 8) and 1.02–1.05 (P = 2); the ratios are recorded as test properties (--gtest_output).
  struct Case {
    double sy, sz;
    Index periods;
  };
  for (const Case& c : {Case{1e-9, 5e-9, 10}, Case{5e-9, 1e-9, 4}}) {
    LoopParams lp;
    lp.noise_y = c.sy;
    lp.noise_z = c.sz;
    lp.periods = c.periods;
    const auto records = run_loop_experiments(plant, ms, lp);
    FrfOptions opt;
    opt.transient_periods = 2;
    const FrfEstimate est = estimate_frf(records, opt);
    ASSERT_EQ(est.output_noise_std.size(), 3);
    const double truth[3] = {c.sy, c.sy, c.sz};  // [y1, y2, z]
    for (Index i = 0; i < 3; ++i) {
      const std::string name = est.frf.outputs()[static_cast<size_t>(i)].name;
      RecordProperty("P" + std::to_string(est.periods) + "_" + name + "_ratio",
                     std::to_string(est.output_noise_std(i) / truth[i]));
      EXPECT_NEAR(est.output_noise_std(i) / truth[i], 1.0, 0.10)
          << name << ": " << est.output_noise_std(i) << " vs " << truth[i];
    }
    // N = 1000 at 2 kHz: bins 250 … 499 (500 Hz … 998 Hz).
    ASSERT_EQ(est.noise_band_hz.size(), 2);
    EXPECT_DOUBLE_EQ(est.noise_band_hz(0), 500.0);
    EXPECT_DOUBLE_EQ(est.noise_band_hz(1), 998.0);
  }
  // The LPM's residuals on the same band (periodic records read as non-periodic ones).
  LoopParams lp;
  lp.periods = 4;
  lp.noise_y = 3e-9;
  lp.noise_z = 1e-9;
  const auto records = run_loop_experiments(plant, ms, lp);
  LpmOptions lo;
  lo.f_min_hz = 2;
  lo.f_max_hz = 100;
  lo.step = 10;
  const FrfEstimate lpm = estimate_frf_lpm(records, lo);
  ASSERT_EQ(lpm.output_noise_std.size(), 3);
  const double truth[3] = {3e-9, 3e-9, 1e-9};
  for (Index i = 0; i < 3; ++i) {
    RecordProperty("lpm_" + std::to_string(i) + "_ratio",
                   std::to_string(lpm.output_noise_std(i) / truth[i]));
    EXPECT_NEAR(lpm.output_noise_std(i) / truth[i], 1.0, 0.10) << i;
  }
  EXPECT_EQ(lpm.variance_source, FrfVarianceSource::kLocalPolynomial);
}

TEST(EstimateFrf, RefusesInconsistentRecords) {
  const StandardPlant plant = test_plant();
  const Multisine ms = test_multisine();
  LoopParams lp;
  lp.periods = 4;
  auto records = run_loop_experiments(plant, ms, lp);
  auto two = records;
  two.pop_back();
  EXPECT_THROW(estimate_frf(two), InvalidArgument);  // Û would not be square
  auto bad = records;
  bad[1].y(5, 0) = std::nan("");
  try {
    estimate_frf(bad);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("experiments[1]"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("y"), std::string::npos) << e.what();
  }
  auto cut = records;
  cut[0].period = 3 * ms.period;  // 4 periods of N is not a whole number of 3N
  EXPECT_THROW(estimate_frf(cut), InvalidArgument);
  auto same = records;
  same[2] = same[0];  // d never excited: Û singular
  EXPECT_THROW(estimate_frf(same), ComputationError);
}

TEST(EstimateFrfLpm, NoiseExcitationRecoversTheFrf) {
  const StandardPlant plant = test_plant();
  LoopParams lp;
  lp.noise_y = 2e-9;
  lp.noise_z = 2e-9;
  const Index Ns = 40000;
  std::mt19937_64 gen(11);
  std::normal_distribution<double> nd;
  std::vector<TimeRecord> records;
  for (Index e = 0; e < 3; ++e) {
    Vector exc(Ns);
    for (Index n = 0; n < Ns; ++n) exc(n) = nd(gen);
    records.push_back(
        testing_loop::simulate_loop(plant, exc, e, 0, lp, 100 + static_cast<std::uint64_t>(e)));
  }
  LpmOptions opt;
  opt.f_min_hz = 2;
  opt.f_max_hz = 200;
  opt.step = 10;
  const FrfEstimate est = estimate_frf_lpm(records, opt);
  EXPECT_EQ(est.periods, 13 - 6 + 1);
  const FrfData truth = frequency_response(c2d(plant.system(), 1.0 / 2000.0), est.frf.freq_hz());
  const Coverage c = coverage(est, truth);
  EXPECT_GT(c.inside, 0.85) << c.inside;
  EXPECT_LT(c.inside, 0.995) << c.inside;
  EXPECT_LT(c.rms_error, 0.05);
}

// The LPM on a multisine read as a non-periodic record: lines only where the reference has power,
// i.e. the multisine's lines (every fourth bin of the 4-period record), none in between.
TEST(EstimateFrfLpm, ReportsOnlyLinesWhereTheExcitationHasPower) {
  const StandardPlant plant = test_plant();
  const Multisine ms = test_multisine();  // 2 … 300 Hz every 2 Hz
  LoopParams lp;
  lp.periods = 4;
  auto records = run_loop_experiments(plant, ms, lp);
  for (auto& r : records) r.period = 0;
  LpmOptions lo;
  lo.f_max_hz = 400;
  const FrfEstimate est = estimate_frf_lpm(records, lo);
  // All 150 lines but those whose window holds too few lines (the band's edges), none between.
  EXPECT_GE(est.frf.num_frequencies(), static_cast<Index>(ms.line_bins.size()) - 4);
  EXPECT_LE(est.frf.num_frequencies(), static_cast<Index>(ms.line_bins.size()));
  for (Index k = 0; k < est.frf.num_frequencies(); ++k) {
    const double f = est.frf.freq_hz()(k);
    EXPECT_NEAR(f / 2.0, std::round(f / 2.0), 1e-9) << f;
    EXPECT_LE(f, 300.0 + 1e-9);
  }
  // A reference without power in the band is refused by the record's name.
  lo.f_min_hz = 350;
  lo.f_max_hz = 400;
  records[0].source = "lab/u1.csv";
  try {
    estimate_frf_lpm(records, lo);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("lab/u1.csv"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("no power"), std::string::npos) << e.what();
  }
}

// One period of an odd multisine (after the transient): the noise from the even lines between the
// excited ones; the true sampled FRF inside the 95 % discs on about 95 % of the pairs.
TEST(EstimateFrf, OnePeriodOfAnOddMultisineCoversTheTruth) {
  const StandardPlant plant = test_plant();
  for (LineSet lines : {LineSet::kOdd, LineSet::kRandomOdd}) {
    MultisineSpec spec;
    spec.fs_hz = 2000;
    spec.f0_hz = 0.5;  // N = 4000: 300 odd lines in 1–300 Hz
    spec.f_min_hz = 1;
    spec.f_max_hz = 300;
    spec.rms = 1.0;
    spec.lines = lines;
    const Multisine ms = design_multisine(spec);
    LoopParams lp;
    lp.noise_y = 2e-8;
    lp.noise_z = 2e-8;
    lp.periods = 3;
    const auto records = run_loop_experiments(plant, ms, lp);
    FrfOptions opt;
    opt.transient_periods = 2;
    const FrfEstimate est = estimate_frf(records, opt);
    EXPECT_EQ(est.periods, 1);
    EXPECT_EQ(est.variance_source, FrfVarianceSource::kFreeLines);
    EXPECT_DOUBLE_EQ(est.radius_factor, confidence_radius_factor(opt.free_lines + 1));
    const FrfData truth = frequency_response(c2d(plant.system(), 1.0 / 2000.0), est.frf.freq_hz());
    const Coverage c = coverage(est, truth);
    RecordProperty(std::string(lines == LineSet::kOdd ? "odd" : "random_odd") + "_coverage",
                   std::to_string(c.inside));
    EXPECT_GT(c.inside, 0.90) << "coverage " << c.inside;
    EXPECT_LT(c.inside, 0.99) << "coverage " << c.inside;
    // E|δ|²/σ̂² = n_f/(n_f − 1) = 1.2 for σ̂² from n_f = 6 complex samples.
    EXPECT_NEAR(c.mean_z2, 1.2, 0.25);
    RecordProperty(std::string(lines == LineSet::kOdd ? "odd" : "random_odd") + "_mean_z2",
                   std::to_string(c.mean_z2));
    // The sensor noise from the free bins of [fs/4, fs/2) of the one period.
    ASSERT_EQ(est.output_noise_std.size(), 3);
    for (Index i = 0; i < 3; ++i) EXPECT_NEAR(est.output_noise_std(i) / 2e-8, 1.0, 0.1) << i;
  }
}

// One period of a full multisine leaves no line free: refused, naming the file and the cause.
TEST(EstimateFrf, OnePeriodWithoutFreeLinesIsRefusedByTheFile) {
  const StandardPlant plant = test_plant();
  const Multisine ms = test_multisine();  // every bin of 2–300 Hz
  LoopParams lp;
  lp.periods = 2;
  auto records = run_loop_experiments(plant, ms, lp);
  for (size_t e = 0; e < records.size(); ++e)
    records[e].source = "exp/experiment_" + std::to_string(e + 1) + ".mat";
  FrfOptions opt;
  opt.transient_periods = 1;
  try {
    estimate_frf(records, opt);
    FAIL();
  } catch (const InvalidArgument& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind("exp/experiment_1.mat: one period", 0), 0u) << what;
    EXPECT_NE(what.find("free"), std::string::npos) << what;
  }
  // Not even one period after the transient: also by the file.
  opt.transient_periods = 2;
  try {
    estimate_frf(records, opt);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("exp/experiment_1.mat: 2 period(s)", 0), 0u) << e.what();
  }
}

// The band-limited derivative of a periodic signal, spectrally: the samples an ideal velocity
// (order 1) or acceleration (order 2) sensor with an anti-aliasing filter would give.
Matrix spectral_derivative(const Matrix& x, double fs, int order) {
  Eigen::FFT<double> fft;
  const Index N = x.rows();
  Matrix out(N, x.cols());
  for (Index c = 0; c < x.cols(); ++c) {
    std::vector<Complex> X;
    std::vector<double> col(x.col(c).data(), x.col(c).data() + N), back;
    fft.fwd(X, col);
    for (Index k = 0; k < N; ++k) {
      const Index kk = k <= N / 2 ? k : k - N;
      const Complex jw(0.0, 2.0 * M_PI * fs * static_cast<double>(kk) / static_cast<double>(N));
      X[static_cast<size_t>(k)] *= (2 * k == N) ? Complex(0.0) : std::pow(jw, order);
    }
    fft.inv(back, X);
    for (Index n = 0; n < N; ++n) out(n, c) = back[static_cast<size_t>(n)];
  }
  return out;
}

// Velocity and acceleration sensors of a known loop: the estimate is converted to displacement
// per force and covers the true sampled displacement FRF like a displacement sensor's.
TEST(EstimateFrf, VelocityAndAccelerationOutputsGiveDisplacementPerForce) {
  const StandardPlant plant = test_plant();
  const Multisine ms = test_multisine();
  LoopParams lp;
  lp.noise_y = 2e-8;
  lp.noise_z = 2e-8;
  lp.periods = 2 + 8;
  auto records = run_loop_experiments(plant, ms, lp);
  for (auto& t : records) {  // the steady state alone: a periodic signal plus noise
    const Index n0 = 2 * ms.period, n = 8 * ms.period;
    t.r = t.r.middleRows(n0, n).eval();
    t.u = t.u.middleRows(n0, n).eval();
    t.d = t.d.middleRows(n0, n).eval();
    t.z = t.z.middleRows(n0, n).eval();
    Matrix y = t.y.middleRows(n0, n);
    t.y.resize(n, 2);
    t.y.col(0) = spectral_derivative(y.col(0), t.fs_hz, 1);
    t.y.col(1) = spectral_derivative(y.col(1), t.fs_hz, 2);
    t.y_kinds = {OutputKind::kVelocity, OutputKind::kAcceleration};
  }
  const FrfEstimate est = estimate_frf(records);
  ASSERT_EQ(est.output_kinds.size(), 3u);
  EXPECT_EQ(est.output_kinds[1], OutputKind::kAcceleration);
  EXPECT_EQ(est.output_kinds[2], OutputKind::kDisplacement);
  const FrfData truth = frequency_response(c2d(plant.system(), 1.0 / 2000.0), est.frf.freq_hz());
  const Coverage c = coverage(est, truth);
  RecordProperty("coverage", std::to_string(c.inside));
  EXPECT_GT(c.inside, 0.90) << "coverage " << c.inside;
  EXPECT_LT(c.inside, 0.99) << "coverage " << c.inside;
  EXPECT_NEAR(c.mean_z2, 1.0, 0.25);
  // Converting twice is refused; records that disagree on the kinds too.
  FrfEstimate twice = est;
  EXPECT_THROW(to_displacement(twice, est.output_kinds), InvalidArgument);
  auto mixed = records;
  mixed[1].y_kinds.clear();
  EXPECT_THROW(estimate_frf(mixed), InvalidArgument);
}

// ---------------------------------------------------------------------------------------------
// Multi-reference LPM: two shakers excite an open-loop structure at once, in one record.

// Two lightly damped modes (35 Hz at ζ = 3 %, 110 Hz at ζ = 2 %), 2 force inputs, 3
// displacement outputs (scaled to about 3 mm RMS), ZOH-sampled at 1024 Hz: the true FRF is that
// of the sampled system. The shakers are driven by independent white-noise references r_1, r_2;
// their forces pass a first-order low-pass and cross-talk (u = X·lowpass(r), X not diagonal) and
// are measured with noise, the outputs with white sensor noise.
struct Shakers {
  static constexpr double kFs = 1024.0;
  double noise_y = 5e-5;   // sensor noise σ on every y
  double noise_u = 0.015;  // force sensor noise σ (the forces are about 0.6 N RMS)
  StateSpace sampled;

  Shakers() {
    const double f[2] = {35.0, 110.0}, zeta[2] = {0.03, 0.02};
    Matrix b(2, 2), c(3, 2);  // b: modes × inputs, c: outputs × modes
    b << 1.0, 0.6, 0.5, -1.0;
    c << 1.0, 0.8, 0.7, -0.9, -0.4, 1.2;
    Matrix A = Matrix::Zero(4, 4), B = Matrix::Zero(4, 2), C = Matrix::Zero(3, 4);
    for (int i = 0; i < 2; ++i) {
      const double w = 2.0 * M_PI * f[i];
      A(2 * i, 2 * i + 1) = 1.0;
      A(2 * i + 1, 2 * i) = -w * w;
      A(2 * i + 1, 2 * i + 1) = -2.0 * zeta[i] * w;
      B.row(2 * i + 1) = b.row(i);
      C.col(2 * i) = 1e-3 * w * w * c.col(i);
    }
    sampled = c2d(StateSpace(A, B, C, Matrix::Zero(3, 2)), 1.0 / kFs);
  }

  // The true (sampled) FRF at @p freq_hz, outputs y1…y3, inputs u1, u2.
  FrfData truth(const Vector& freq_hz) const { return frequency_response(sampled, freq_hz); }

  // White-noise references (N × 2) from @p seed; @p on says which shakers run (a column of
  // zeros for one that is off).
  static Matrix references(Index N, std::uint64_t seed, std::array<bool, 2> on = {true, true}) {
    std::mt19937_64 g(seed);
    std::normal_distribution<double> nd;
    Matrix r = Matrix::Zero(N, 2);
    for (Index k = 0; k < N; ++k)
      for (Index j = 0; j < 2; ++j) r(k, j) = on[static_cast<size_t>(j)] ? nd(g) : 0.0;
    return r;
  }

  // One record: references @p r, noise from @p seed.
  TimeRecord record(const Matrix& r, std::uint64_t seed) const {
    const Index N = r.rows();
    std::mt19937_64 g(seed);
    std::normal_distribution<double> nd;
    Matrix X(2, 2);
    X << 1.0, 0.3, -0.2, 1.0;
    TimeRecord rec;
    rec.fs_hz = kFs;
    rec.r = r;
    rec.u.resize(N, 2);
    rec.y.resize(N, 3);
    Vector x = Vector::Zero(4), lp = Vector::Zero(2);
    for (Index k = 0; k < N; ++k) {
      lp = 0.3 * lp + 0.7 * r.row(k).transpose();
      const Vector u = X * lp;
      const Vector y = sampled.C() * x;
      for (Index j = 0; j < 2; ++j) rec.u(k, j) = u(j) + noise_u * nd(g);
      for (Index i = 0; i < 3; ++i) rec.y(k, i) = y(i) + noise_y * nd(g);
      x = sampled.A() * x + sampled.B() * u;
    }
    rec.u_channels = make_channels("u", 2, "u");
    rec.y_channels = make_channels("y", 3, "y");
    return rec;
  }
};

LpmOptions shaker_band() {
  LpmOptions o;
  o.f_min_hz = 5;
  o.f_max_hz = 250;
  o.step = 7;
  return o;
}

// Two independent shakers in one record: the estimate covers the true FRF (95 % discs), and over
// several records E|δ|²/σ̂² is that of a variance estimated with q = 6 degrees of freedom,
// q/(q − 1) = 1.2 (a covariance off by 2× gives 0.6 or 2.4), and the sensor noise is the truth.
TEST(EstimateFrfLpm, TwoShakersInOneRecordCoverTheTrueFrf) {
  const Shakers sh;
  const Index N = 16384;
  Coverage all;
  Index records = 0;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    const TimeRecord rec = sh.record(Shakers::references(N, 100 + seed), seed);
    const FrfEstimate est = estimate_frf_lpm({rec}, shaker_band());
    // Automatic half-width: 2 references, R = 2: n = 7, q = 15 − 9 = 6.
    ASSERT_EQ(est.periods, 7);
    ASSERT_EQ(est.frf.num_inputs(), 2);
    ASSERT_EQ(est.frf.num_outputs(), 3);
    EXPECT_TRUE(est.warnings.empty()) << est.warnings.front();
    const Coverage c = coverage(est, sh.truth(est.frf.freq_hz()));
    RecordProperty("seed" + std::to_string(seed) + "_coverage", std::to_string(c.inside));
    RecordProperty("seed" + std::to_string(seed) + "_mean_z2", std::to_string(c.mean_z2));
    EXPECT_GT(c.inside, 0.85) << "seed " << seed;
    EXPECT_LT(c.inside, 0.995) << "seed " << seed;
    // The error against the FRF's level (the relative error per element is large at the
    // anti-resonances): about 1.5 %.
    double e2 = 0.0, g2 = 0.0;
    const FrfData truth = sh.truth(est.frf.freq_hz());
    for (Index k = 0; k < est.frf.num_frequencies(); ++k) {
      e2 += (est.frf.at(k) - truth.at(k)).squaredNorm();
      g2 += truth.at(k).squaredNorm();
    }
    RecordProperty("seed" + std::to_string(seed) + "_relative_error",
                   std::to_string(std::sqrt(e2 / g2)));
    EXPECT_LT(std::sqrt(e2 / g2), 0.04) << "seed " << seed;
    all.inside += c.inside;
    all.mean_z2 += c.mean_z2;
    ++records;
    ASSERT_EQ(est.output_noise_std.size(), 3);
    for (Index i = 0; i < 3; ++i)
      EXPECT_NEAR(est.output_noise_std(i) / sh.noise_y, 1.0, 0.1) << "seed " << seed << " y" << i;
  }
  all.inside /= static_cast<double>(records);
  all.mean_z2 /= static_cast<double>(records);
  RecordProperty("coverage", std::to_string(all.inside));
  RecordProperty("mean_z2", std::to_string(all.mean_z2));
  EXPECT_GT(all.inside, 0.92) << all.inside;
  EXPECT_LT(all.inside, 0.98) << all.inside;
  EXPECT_NEAR(all.mean_z2, 1.2, 0.25) << all.mean_z2;
}

// The covariance of two correlated references' columns (E[δw_j δw_lᴴ] = [(KᴴK)⁻¹]_{j0,l0} Ĉ_V)
// against Monte Carlo: one realization of the references and forces, 200 of the sensor noise.
// Per line, the sample covariance of vec P̂ over the draws against the mean of the estimated
// one: the variances agree (ratio ≈ 1), and so do the correlations between the elements, which
// are what a wrong conjugation of a cross term ([(KᴴK)⁻¹]_{l0,j0}, or a_j a_lᴴ transposed)
// changes while leaving the variances almost as they are.
TEST(EstimateFrfLpm, TwoReferenceCovarianceMatchesMonteCarlo) {
  const Shakers sh;
  const Index N = 16384, draws = 200;
  const Matrix r = Shakers::references(N, 77);
  LpmOptions o;
  o.f_min_hz = 20;
  o.f_max_hz = 150;
  o.step = 80;                                // 5 Hz apart
  std::vector<std::vector<CVector>> samples;  // [line][draw]: vec P̂
  std::vector<CMatrix> predicted;             // [line]: mean estimated covariance
  for (Index d = 0; d < draws; ++d) {
    const FrfEstimate est =
        estimate_frf_lpm({sh.record(r, 1000 + static_cast<std::uint64_t>(d))}, o);
    const Index K = est.frf.num_frequencies();
    if (d == 0) {
      samples.assign(static_cast<size_t>(K), {});
      predicted.assign(static_cast<size_t>(K), CMatrix::Zero(6, 6));
    }
    ASSERT_EQ(static_cast<size_t>(K), samples.size());
    for (Index k = 0; k < K; ++k) {
      const CMatrix& G = est.frf.at(k);
      samples[static_cast<size_t>(k)].push_back(Eigen::Map<const CVector>(G.data(), G.size()));
      predicted[static_cast<size_t>(k)] +=
          est.frf.covariance()[static_cast<size_t>(k)] / static_cast<double>(draws);
    }
  }
  double var_ratio = 0.0, corr_error = 0.0, corr_size = 0.0, n_var = 0.0, n_corr = 0.0;
  for (size_t k = 0; k < samples.size(); ++k) {
    CVector mean = CVector::Zero(6);
    for (const CVector& v : samples[k]) mean += v / static_cast<double>(draws);
    CMatrix S = CMatrix::Zero(6, 6);
    for (const CVector& v : samples[k]) S += (v - mean) * (v - mean).adjoint();
    S /= static_cast<double>(draws - 1);
    const CMatrix& C = predicted[k];
    for (Index a = 0; a < 6; ++a) {
      var_ratio += std::real(S(a, a)) / std::real(C(a, a));
      n_var += 1.0;
      for (Index b = 0; b < a; ++b) {
        const double ss = std::sqrt(std::real(S(a, a)) * std::real(S(b, b)));
        const double cc = std::sqrt(std::real(C(a, a)) * std::real(C(b, b)));
        corr_error += std::abs(S(a, b) / ss - C(a, b) / cc);
        corr_size += std::abs(C(a, b) / cc);
        n_corr += 1.0;
      }
    }
  }
  var_ratio /= n_var;
  corr_error /= n_corr;
  corr_size /= n_corr;
  RecordProperty("lines", std::to_string(samples.size()));
  RecordProperty("variance_ratio", std::to_string(var_ratio));
  RecordProperty("correlation_error", std::to_string(corr_error));
  RecordProperty("correlation_size", std::to_string(corr_size));
  EXPECT_NEAR(var_ratio, 1.0, 0.1);
  // Sampling error of a correlation from 200 draws: about 0.06 on average.
  EXPECT_LT(corr_error, 0.1) << "mean |ρ| " << corr_size;
  EXPECT_GT(corr_size, 0.2);  // the correlations are there to be checked
}

// The same structure measured as two records, one shaker running in each (the other's column of
// r zero, so ignored), gives the FRF of the one record with both running to within the bounds.
TEST(EstimateFrfLpm, TwoRecordsOfOneShakerAgreeWithOneRecordOfTwo) {
  const Shakers sh;
  const Index N = 16384;
  const LpmOptions o = shaker_band();
  const FrfEstimate both = estimate_frf_lpm({sh.record(Shakers::references(N, 5), 51)}, o);
  const FrfEstimate apart =
      estimate_frf_lpm({sh.record(Shakers::references(N, 6, {true, false}), 61),
                        sh.record(Shakers::references(N, 7, {false, true}), 71)},
                       o);
  EXPECT_EQ(apart.periods, 13 - 6 + 1);  // one reference per record: n = 6
  ASSERT_EQ(both.frf.num_frequencies(), apart.frf.num_frequencies());
  // The difference of two independent estimates: variance var_1 + var_2, disc radius with the
  // smaller degrees of freedom.
  const double factor = confidence_radius_factor(std::min(both.periods, apart.periods));
  double inside = 0.0, z2 = 0.0, n = 0.0;
  for (Index k = 0; k < both.frf.num_frequencies(); ++k) {
    ASSERT_EQ(both.frf.freq_hz()(k), apart.frf.freq_hz()(k));
    const Matrix var = both.frf.variance(k) + apart.frf.variance(k);
    const CMatrix d = both.frf.at(k) - apart.frf.at(k);
    for (Index i = 0; i < d.size(); ++i) {
      inside += std::abs(d(i)) <= factor * std::sqrt(var(i)) ? 1.0 : 0.0;
      z2 += std::norm(d(i)) / var(i);
      n += 1.0;
    }
  }
  RecordProperty("share_inside", std::to_string(inside / n));
  RecordProperty("mean_z2", std::to_string(z2 / n));
  // About 1.15 for variances with 6 and 7 degrees of freedom; a covariance off by 2× gives
  // 0.55 or 2.3.
  EXPECT_GT(inside / n, 0.9);
  EXPECT_GT(z2 / n, 0.75);
  EXPECT_LT(z2 / n, 1.6);
}

// A reference column of zeros is ignored: the record with r = [r1, 0, r2] gives exactly what
// [r1, r2] gives.
TEST(EstimateFrfLpm, ZeroReferenceColumnIsIgnored) {
  const Shakers sh;
  const Index N = 4096;
  const TimeRecord rec = sh.record(Shakers::references(N, 9), 91);
  TimeRecord padded = rec;
  padded.r.resize(N, 3);
  padded.r << rec.r.col(0), Vector::Zero(N), rec.r.col(1);
  EXPECT_EQ(reference_columns(padded), (std::vector<Index>{0, 2}));
  LpmOptions o = shaker_band();
  o.step = 20;
  const FrfEstimate a = estimate_frf_lpm({rec}, o), b = estimate_frf_lpm({padded}, o);
  ASSERT_EQ(a.frf.num_frequencies(), b.frf.num_frequencies());
  for (Index k = 0; k < a.frf.num_frequencies(); ++k) {
    EXPECT_EQ(a.frf.at(k), b.frf.at(k)) << k;
    EXPECT_EQ(a.frf.covariance()[static_cast<size_t>(k)],
              b.frf.covariance()[static_cast<size_t>(k)])
        << k;
  }
  EXPECT_EQ(a.output_noise_std, b.output_noise_std);
}

// References that do not number the inputs are refused naming the records and their counts; a
// given half-width too narrow for the references is refused naming n, R and the count.
TEST(EstimateFrfLpm, RefusesReferenceCountsAndWindowsThatDoNotFit) {
  const Shakers sh;
  const Index N = 4096;
  TimeRecord one = sh.record(Shakers::references(N, 3, {true, false}), 31);
  one.source = "lab/shaker_a.csv";
  try {
    estimate_frf_lpm({one});
    FAIL();
  } catch (const InvalidArgument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("m = nu + nd = 2"), std::string::npos) << what;
    EXPECT_NE(what.find("got 1: lab/shaker_a.csv 1"), std::string::npos) << what;
  }
  TimeRecord both = sh.record(Shakers::references(N, 4), 41);
  both.source = "lab/both.mat";
  try {
    estimate_frf_lpm({both, one});
    FAIL();
  } catch (const InvalidArgument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("got 3: lab/both.mat 2, lab/shaker_a.csv 1"), std::string::npos) << what;
  }
  // The periodic estimator says where several references in one record belong.
  TimeRecord periodic = both;
  periodic.period = 1024;
  try {
    estimate_frf({periodic});
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("estimate_frf_lpm"), std::string::npos) << e.what();
  }
  // Every column zero: no reference.
  TimeRecord off = both;
  off.r.setZero();
  try {
    estimate_frf_lpm({off});
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("lab/both.mat: r: the reference is zero", 0), 0u)
        << e.what();
  }
  // n = 4, R = 2, two references: q = 9 − 9 = 0.
  LpmOptions o = shaker_band();
  o.half_width = 4;
  try {
    estimate_frf_lpm({both}, o);
    FAIL();
  } catch (const InvalidArgument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("n = 4"), std::string::npos) << what;
    EXPECT_NE(what.find("R = 2"), std::string::npos) << what;
    EXPECT_NE(what.find("2 references in lab/both.mat"), std::string::npos) << what;
    EXPECT_NE(what.find("q = 2n+1 − (references+1)(R+1) = 0"), std::string::npos) << what;
  }
  o.half_width = 5;  // q = 2: used as given
  EXPECT_EQ(estimate_frf_lpm({both}, o).periods, 3);
  EXPECT_EQ(lpm_half_width(1, 2), 6);
  EXPECT_EQ(lpm_half_width(2, 2), 7);
  EXPECT_EQ(lpm_half_width(3, 2), 9);
  EXPECT_EQ(lpm_half_width(1, 0), 6);
  EXPECT_EQ(lpm_half_width(4, 1), 8);  // 17 − 10 = 7 ≥ 6, 15 − 10 = 5 < 6
  EXPECT_THROW(lpm_half_width(0, 2), InvalidArgument);
}

}  // namespace
}  // namespace poise
