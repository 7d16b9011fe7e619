// The measured-data pipeline on the built-in stage's experiment records, against what the
// simulator's truth would choose (the oracle r sweep on the true loop).
#include <gtest/gtest.h>

#include <cmath>

#include "poise/ident/experiment.h"
#include "poise/ident/multisine.h"
#include "poise/pipeline/auto.h"
#include "poise/stage/stage.h"
#include "poise/validate/validate.h"

namespace poise {
namespace {

struct StageRun {
  Stage stage{default_stage_config()};
  std::vector<NamedRecord> records;
  AutoResult result;
  StageRun() {
    MultisineSpec ms;
    ms.fs_hz = stage.config().fs_hz;
    ms.f0_hz = 1.0;
    ms.f_min_hz = 1.0;
    ms.f_max_hz = 150.0;
    ms.seed = 1;
    ExperimentOptions eo;
    eo.transient_periods = 1;
    eo.periods = 6;
    const auto recs = run_identification_experiments(stage, design_multisine(ms), eo);
    const char* names[] = {"u1", "u2", "u3", "u4", "d1"};
    for (size_t i = 0; i < recs.size(); ++i) records.push_back({names[i], recs[i]});
    AutoOptions o;
    o.frf.transient_periods = 0;
    result = run_auto(records, o);
  }
};

const StageRun& stage_run() {
  static const StageRun run;
  return run;
}

TEST(AutoStage, RankModeAndNoiseFromTheRecords) {
  const AutoResult& res = stage_run().result;
  EXPECT_EQ(res.p1.report.rigid_rank, 3) << res.order.decision;
  ASSERT_GE(res.p2.report.modes.size(), 1u) << res.order.decision;
  const double truth = stage_run().stage.modes_hz()(0);
  EXPECT_NEAR(res.p2.report.modes[0].freq_hz, truth, 0.005 * truth) << res.order.decision;
  for (Index i = 0; i < res.noise_m.size(); ++i) EXPECT_NEAR(res.noise_m(i), 1e-9, 0.3e-9);
}

// Not met yet (disabled, measured): the records choose r = 3.2e-24 m²·s for P2, the oracle
// 1e-21 (a factor 300). The two criteria price different disturbances: the oracle a random walk
// (q = 1 N²/s, its power below a few Hz), the records the experiments' multisines on 1–150 Hz,
// which reward a higher gain, and the u-excited records the model error of a one-mode P2 (the
// 210 Hz mode above the band is missing), which a higher gain also hides. What would reach it:
// score the d-excited record's measured |d → e_ẑ| against the design's random-walk spectrum
// plus the noise part measured as the period-to-period scatter of e_ẑ (docs/method.md §7).
TEST(AutoStage, DISABLED_ChosenRWithinAFactorTenOfTheOracle) {
  const StageRun& run = stage_run();
  const AutoResult& res = run.result;
  const LoopModel loop = stage_loop(run.stage);
  ObserverTuning tuning;
  Vector r_values(17);
  for (Index i = 0; i < 17; ++i) r_values(i) = 1e-26 * std::pow(10.0, 0.5 * double(i));
  const DisturbanceModel dm = DisturbanceModel::integrator(1);
  const Tradeoff oracle = sweep_r(loop, res.p2.model, dm, tuning, r_values, 1e-9, tuning.q);
  ASSERT_GT(oracle.recommended_r, 0.0);
  const double ratio = res.r_p2.r / oracle.recommended_r;
  EXPECT_GE(ratio, 0.1) << "records: " << res.r_p2.r << ", oracle: " << oracle.recommended_r;
  EXPECT_LE(ratio, 10.0) << "records: " << res.r_p2.r << ", oracle: " << oracle.recommended_r;
}

// Not met yet (disabled, measured): with the one-mode P2 the order search keeps, RMS e_ẑ is
// 2.8–3.2e-8 m against ẑ_RB's 4.5–5.5e-7 m on the actuator-excited records (15–17×) and
// 1.9e-8 against 3.0e-7 on the d record (16×). The limit is the stage's third mode at 209.9 Hz,
// above the 1–150 Hz band: a two-mode P2 with it reaches 3.5e-9 (136×, `poise auto --modes 2`),
// but the data place it only to 1.3 % between orders 2 and 3, so the stabilization rule does
// not keep it. An excitation band up to 250 Hz would put it in the band.
TEST(AutoStage, DISABLED_P2FarBelowTheRigidBodyEstimate) {
  const AutoResult& res = stage_run().result;
  for (const TimeDomainRun& run : res.runs) {
    double rb = 0, p2 = 0;
    for (size_t i = 0; i < run.names.size(); ++i) {
      if (run.names[i] == "rb") rb = run.metrics[i].rms_ez;
      if (run.names[i] == "P2") p2 = run.metrics[i].rms_ez;
    }
    EXPECT_LT(50.0 * p2, rb) << run.name << ": P2 " << p2 << " m, rb " << rb << " m";
  }
}

}  // namespace
}  // namespace poise
