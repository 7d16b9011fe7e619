// The closed-loop FRF estimator on a small sampled loop simulated here: a free 2-sensor,
// 2-actuator plant (heave, pitch, one flexible mode) with a disturbance input d and a
// performance output z, under decentralized PD control. The true sampled FRF is known exactly
// (ZOH discretization of the same plant), so coverage of the 95 % bounds can be counted.
#include "poise/ident/frf_estimate.h"

#include <gtest/gtest.h>

#include <cmath>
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

}  // namespace
}  // namespace poise
