// The measured-data pipeline on a second system, independent of the FE plate: the free beam of
// tests/support/beam_system.h (two rigid-body modes, three flexible modes at 87, 163 and
// 241 Hz, three actuators, four sensors with unequal noise, its own controller, 4 kHz). The
// pipeline sees only the records; the truth is used here to score what it chose.
#include <gtest/gtest.h>

#include <cmath>

#include "../../tests/support/beam_system.h"
#include "poise/pipeline/auto.h"

namespace poise {
namespace {

namespace tb = testing_beam;

struct BeamRun {
  std::vector<NamedRecord> records;
  AutoResult result;
  BeamRun() {
    const auto recs = tb::beam_experiments();
    for (size_t j = 0; j < recs.size(); ++j)
      records.push_back({tb::beam_input_name(static_cast<Index>(j)), recs[j]});
    for (auto& sc : tb::beam_scenarios()) records.push_back({sc.name, sc.record});
    AutoOptions o;
    o.frf.transient_periods = 1;
    result = run_auto(records, o);
  }
};

const BeamRun& beam_run() {
  static const BeamRun run;
  return run;
}

TEST(AutoBeam, RigidRankTwo) {
  EXPECT_EQ(beam_run().result.p1.report.rigid_rank, tb::kNumRigidModes)
      << beam_run().result.order.decision;
}

TEST(AutoBeam, ThreeModesWithinHalfAPercent) {
  const AutoResult& res = beam_run().result;
  ASSERT_EQ(res.order.chosen_modes, 3) << res.order.decision;
  ASSERT_EQ(res.p2.report.modes.size(), 3u);
  const auto truth = tb::beam_modes();
  for (size_t i = 0; i < 3; ++i) {
    const double f = truth[2 + i].freq_hz;
    EXPECT_NEAR(res.p2.report.modes[i].freq_hz, f, 0.005 * f) << "mode " << i;
  }
}

TEST(AutoBeam, SensorNoiseWithinThirtyPercent) {
  const AutoResult& res = beam_run().result;
  ASSERT_EQ(res.noise_m.size(), 4);
  for (Index i = 0; i < 4; ++i) {
    const double truth = tb::kSensorNoiseM[static_cast<size_t>(i)];
    EXPECT_NEAR(res.noise_m(i), truth, 0.3 * truth) << "y" << i + 1;
  }
}

TEST(AutoBeam, P2HundredTimesBelowTheRigidBodyEstimateOnActuatorRecords) {
  const AutoResult& res = beam_run().result;
  Index checked = 0;
  for (const TimeDomainRun& run : res.runs) {
    if (run.name.rfind("u", 0) != 0) continue;  // u1 … u3: the actuator-excited records
    double rb = 0, p2 = 0;
    for (size_t i = 0; i < run.names.size(); ++i) {
      if (run.names[i] == "rb") rb = run.metrics[i].rms_ez;
      if (run.names[i] == "P2") p2 = run.metrics[i].rms_ez;
    }
    EXPECT_LT(100.0 * p2, rb) << run.name << ": P2 " << p2 << " m, rb " << rb << " m";
    ++checked;
  }
  EXPECT_EQ(checked, 3);
}

TEST(AutoBeam, HeldOutScenariosAreScoredAndValidated) {
  const AutoResult& res = beam_run().result;
  EXPECT_EQ(res.frf_records.size(), 4u);
  EXPECT_EQ(res.r_p2.records.size(), 6u);  // 4 periodic + 2 held-out scenario records
  EXPECT_EQ(res.runs.size(), 6u);
}

}  // namespace
}  // namespace poise
