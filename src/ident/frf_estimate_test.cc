// The closed-loop FRF estimator on a small sampled loop simulated here: a free 2-sensor,
// 2-actuator plant (heave, pitch, one flexible mode) with a disturbance input d and a
// performance output z, under decentralized PD control. The true sampled FRF is known exactly
// (ZOH discretization of the same plant), so coverage of the 95 % bounds can be counted.
#include "poise/ident/frf_estimate.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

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
  double inside = 0.0;      // fraction of (line, element) pairs inside the 95 % disc
  double rms_error = 0.0;   // RMS of |P̂ − P| / |P| over all elements and lines
  double mean_z2 = 0.0;     // mean of |P̂ − P|² / var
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
    records.push_back(testing_loop::simulate_loop(plant, exc, e, 0, lp, 100 + static_cast<std::uint64_t>(e)));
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

}  // namespace
}  // namespace poise
