// End to end on the virtual stage: multisine experiments in closed loop, the FRF with its 95 %
// bounds against the true sampled plant, and the P1/P2 fits against the simulator's modes.
#include "poise/ident/experiment.h"

#include <gtest/gtest.h>

#include <cmath>

#include "poise/core/discretize.h"
#include "poise/core/error.h"
#include "poise/ident/fit.h"
#include "poise/ident/frf_estimate.h"
#include "poise/stage/stage.h"

namespace poise {
namespace {

const Stage& stage() {
  static const Stage s(default_stage_config());
  return s;
}

struct Identified {
  Multisine ms;
  FrfEstimate est;
  FrfData truth;
};

const Identified& identified() {
  static const Identified id = [] {
    Identified r;
    MultisineSpec spec;  // 1–150 Hz, 1 Hz resolution, 10 kHz, linear emphasis
    spec.fs_hz = stage().config().fs_hz;
    spec.rms = 1.0;
    r.ms = design_multisine(spec);
    ExperimentOptions eo;  // 2 transient + 10 periods, 1 nm sensor noise
    const auto records = run_identification_experiments(stage(), r.ms, eo);
    r.est = estimate_frf(records);
    r.truth = frequency_response(c2d(stage().standard_plant().system(), 1.0 / spec.fs_hz),
                                 r.est.frf.freq_hz());
    return r;
  }();
  return id;
}

TEST(StageIdentification, RecordsOnePerInput) {
  MultisineSpec spec;
  spec.f0_hz = 5;
  const Multisine ms = design_multisine(spec);
  ExperimentOptions eo;
  eo.periods = 3;
  eo.transient_periods = 1;
  const auto rec = run_identification_experiments(stage(), ms, eo);
  ASSERT_EQ(static_cast<Index>(rec.size()), stage().nu() + 1);
  for (size_t j = 0; j < rec.size(); ++j) {
    EXPECT_EQ(rec[j].num_samples(), 3 * ms.period);
    EXPECT_EQ(rec[j].period, ms.period);
    EXPECT_EQ(*rec[j].excited, static_cast<Index>(j));
    EXPECT_EQ(rec[j].r.col(0).head(ms.period), ms.signal);
  }
  eo.input_scale = Vector::Ones(2);
  EXPECT_THROW(run_identification_experiments(stage(), ms, eo), InvalidArgument);
}

TEST(StageIdentification, TrueFrfInsideThe95PercentBounds) {
  const Identified& id = identified();
  const FrfEstimate& est = id.est;
  ASSERT_EQ(est.frf.num_inputs(), stage().nu() + 1);
  ASSERT_EQ(est.frf.num_outputs(), stage().ny() + 1);
  ASSERT_EQ(est.frf.num_frequencies(), 150);
  EXPECT_EQ(est.periods, 10);
  EXPECT_TRUE(est.warnings.empty()) << est.warnings.front();
  double inside = 0.0, n = 0.0;
  for (Index k = 0; k < est.frf.num_frequencies(); ++k) {
    const Matrix b = est.bound(k);
    const CMatrix e = est.frf.at(k) - id.truth.at(k);
    for (Index j = 0; j < e.cols(); ++j)
      for (Index i = 0; i < e.rows(); ++i) {
        inside += std::abs(e(i, j)) <= b(i, j) ? 1.0 : 0.0;
        n += 1.0;
      }
  }
  // 150 lines × 25 elements.
  EXPECT_GT(inside / n, 0.90) << inside / n;
  EXPECT_LT(inside / n, 0.99) << inside / n;
}

TEST(StageIdentification, P2ResonanceWithinOnePercentOfTheFirstMode) {
  const Identified& id = identified();
  const double f1 = stage().modes_hz()(0);
  ASSERT_LT(f1, 150.0);  // the first flexible mode lies in the excited band
  FitOptions opt;
  opt.num_modes = 1;
  opt.inverse_variance_weight = true;
  const FitResult p2 = fit_modal(id.est, opt);
  ASSERT_EQ(p2.report.modes.size(), 1u);
  EXPECT_NE(p2.report.status, FitStatus::kFailed) << p2.report.message;
  EXPECT_NEAR(p2.report.modes[0].freq_hz, f1, 0.01 * f1);
  EXPECT_EQ(p2.model.nx(), 8);
  EXPECT_EQ(p2.model.nu(), stage().nu());
  EXPECT_EQ(p2.model.nd(), 1);
  EXPECT_EQ(p2.model.ny(), stage().ny());
  EXPECT_EQ(p2.model.nz(), 1);
  EXPECT_EQ(p2.model.system().inputs(), id.est.frf.inputs());
  // Also with the default (low-frequency emphasis) weight.
  FitOptions dflt;
  dflt.num_modes = 1;
  const FitResult p2d = fit_modal(id.est, dflt);
  EXPECT_NEAR(p2d.report.modes[0].freq_hz, f1, 0.01 * f1);
}

TEST(StageIdentification, P1AndP2MatchTheLowFrequencyFrf) {
  const Identified& id = identified();
  FitOptions o1;
  const FitResult p1 = fit_rigid_compliance(id.est, o1);
  EXPECT_EQ(p1.model.nx(), 6);
  FitOptions o2;
  o2.num_modes = 1;
  const FitResult p2 = fit_modal(id.est, o2);
  // Relative error of the model's ZOH equivalent against the true sampled plant up to 10 Hz.
  // (The 95 % bounds at 1 nm sensor noise are ≈ 2e-5 relative here: tighter than what a model
  // without the modes at 169 Hz and above can reach, so the check is against the truth.)
  for (const FitResult* r : {&p1, &p2}) {
    const FrfData model = frequency_response_like(c2d(r->model.system(), 1e-4), id.est.frf);
    for (Index k = 0; k < 10; ++k)
      EXPECT_LT((model.at(k) - id.truth.at(k)).norm(), 2e-3 * id.truth.at(k).norm())
          << (r == &p1 ? "P1 " : "P2 ") << id.est.frf.freq_hz()(k) << " Hz";
  }
}

}  // namespace
}  // namespace poise
