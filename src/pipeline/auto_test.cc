// The measured-data pipeline on systems whose truth the pipeline never sees: the small
// two-rigid-body loop of the ident tests, and the built-in stage's experiments with the oracle
// r sweep (validate::sweep_r on the true loop) as the reference for the chosen r.
#include "poise/pipeline/auto.h"

#include <gtest/gtest.h>

#include <cmath>

#include "../ident/test_loop.h"
#include "poise/core/error.h"
#include "poise/ident/multisine.h"
#include "poise/lab/experiment.h"
#include "poise/stage/stage.h"

namespace poise {
namespace {

// RMS e_ẑ of estimator @p name in @p run.
double rms_of(const TimeDomainRun& run, const std::string& name) {
  for (size_t i = 0; i < run.names.size(); ++i)
    if (run.names[i] == name) return run.metrics[i].rms_ez;
  ADD_FAILURE() << "no estimator " << name << " in " << run.name;
  return NAN;
}

std::vector<NamedRecord> small_loop_records(const testing_loop::LoopParams& lp) {
  MultisineSpec ms;
  ms.fs_hz = testing_loop::kFs;
  ms.f0_hz = 2.0;
  ms.f_min_hz = 2.0;
  ms.f_max_hz = 200.0;
  ms.seed = 3;
  const auto recs =
      testing_loop::run_loop_experiments(testing_loop::test_plant(), design_multisine(ms), lp);
  std::vector<NamedRecord> out;
  const char* names[] = {"u1", "u2", "d1"};
  for (size_t i = 0; i < recs.size(); ++i) out.push_back({names[i], recs[i]});
  return out;
}

TEST(Auto, SmallLoopRankModeNoiseAndRFromTheRecords) {
  testing_loop::LoopParams lp;
  lp.noise_y = 2e-9;
  lp.noise_z = 1e-9;
  const auto records = small_loop_records(lp);
  AutoOptions o;
  o.frf.transient_periods = 2;
  const AutoResult res = run_auto(records, o);
  EXPECT_EQ(res.p1.report.rigid_rank, 2) << res.order.decision;
  ASSERT_EQ(res.order.chosen_modes, 1) << res.order.decision;
  EXPECT_NEAR(res.p2.report.modes[0].freq_hz, testing_loop::kModeHz, 0.005 * testing_loop::kModeHz);
  ASSERT_EQ(res.noise_m.size(), 2);
  for (Index i = 0; i < 2; ++i) EXPECT_NEAR(res.noise_m(i), lp.noise_y, 0.3 * lp.noise_y);
  EXPECT_EQ(res.noise_source, "records");
  EXPECT_GT(res.r_p2.r, 0.0);
  // Every scored record and estimator is in the validation; P2 beats ẑ_RB on the records
  // that excite an actuator.
  ASSERT_EQ(res.runs.size(), records.size());
  for (size_t i = 0; i < 2; ++i)
    EXPECT_LT(10.0 * rms_of(res.runs[i], "P2"), rms_of(res.runs[i], "rb")) << res.runs[i].name;
  EXPECT_FALSE(res.d_to_ez.freq_hz.size() == 0);
  EXPECT_EQ(res.d_to_ez_record, "d1");
}

TEST(Auto, RecordsThatDoNotCoverEveryInputAreRefusedByName) {
  auto records = small_loop_records({});
  records.pop_back();  // no record excites d
  try {
    run_auto(records);
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("input 2"), std::string::npos) << e.what();
  }
}

TEST(Auto, RecordsWithoutZAreRefusedSayingWhatIsNeededWithOrWithoutR) {
  auto records = small_loop_records({});
  for (auto& nr : records) nr.record.z.resize(nr.record.num_samples(), 0);
  // No z: the FRF has no z row and the models no z either, so a given r does not help; the
  // error says so and what the records need (it once asked for r, and failed alike with it).
  AutoOptions with_r;
  with_r.r = 1e-20;
  for (const AutoOptions& o : {AutoOptions{}, with_r}) {
    try {
      run_auto(records, o);
      ADD_FAILURE() << "expected InvalidArgument (r given: " << o.r.has_value() << ")";
    } catch (const InvalidArgument& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("no record has z"), std::string::npos) << m;
      EXPECT_NE(m.find("whatever r is"), std::string::npos) << m;
      EXPECT_NE(m.find("'z:NAME'"), std::string::npos) << m;
    }
  }
}

TEST(Auto, FixedOrderRankAndRAreHonoured) {
  const auto records = small_loop_records({});
  AutoOptions o;
  o.frf.transient_periods = 2;
  o.modes = 1;
  o.rigid_rank = 2;
  o.r = 1e-20;
  const AutoResult res = run_auto(records, o);
  EXPECT_EQ(res.p2.report.modes.size(), 1u);
  EXPECT_EQ(res.p1.report.rigid_rank, 2);
  EXPECT_DOUBLE_EQ(res.r_p1.r, 1e-20);
  EXPECT_DOUBLE_EQ(res.r_p2.r, 1e-20);
}

}  // namespace
}  // namespace poise
