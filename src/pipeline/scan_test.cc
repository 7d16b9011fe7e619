// The moving-POI chain on the default stage (docs/method.md §9): the figures on the
// quick preset (4 periods per experiment).
#include "poise/pipeline/scan.h"

#include <gtest/gtest.h>

#include <cstdio>

#include "poise/core/error.h"

namespace poise {
namespace {

const ScanResult& quick_scan() {
  static const ScanResult r = [] {
    ScanOptions o;
    o.base.make_quick();
    return run_scan(o);
  }();
  return r;
}

TEST(Scan, IdentifiesThePositionDependenceFromTheExperiments) {
  const ScanResult& r = quick_scan();
  EXPECT_EQ(r.identified.size(), 9u);
  EXPECT_EQ(r.holdout.size(), 4u);
  EXPECT_GE(r.model.num_flexible(), 1);
  EXPECT_EQ(r.model.rigid_rank(), 3);
  // Held-out FRFs, 1–50 Hz: at most 5 %.
  EXPECT_LE(r.holdout_median, 0.05);
  for (Index i = 0; i < r.holdout_error.size(); ++i) EXPECT_LE(r.holdout_error(i), 0.05);
  // Above 50 Hz, up to the highest excited line, the flexible part shows: the error is larger
  // than over 1–50 Hz (where the rigid body dominates), yet bounded.
  EXPECT_EQ(r.holdout_high_band_hz[0], 50.0);
  EXPECT_EQ(r.holdout_high_band_hz[1], r.identified.front().frf.frf.freq_hz().maxCoeff());
  EXPECT_GT(r.holdout_median_high, r.holdout_median);
  EXPECT_LE(r.holdout_median_high, 0.2);
  EXPECT_EQ(r.holdout_error_high.size(), r.holdout_error.size());
}

TEST(Scan, TheScheduledObserverBeatsTheFixedOneAndTheRigidBody) {
  const ScanResult& r = quick_scan();
  ASSERT_EQ(r.metrics.size(), 3u);
  const ScanMetrics &rb = r.metrics[0], &fixed = r.metrics[1], &sched = r.metrics[2];
  EXPECT_EQ(rb.name, "rb");
  EXPECT_EQ(sched.name, "scheduled");
  EXPECT_LE(sched.rms_ez, 0.5 * fixed.rms_ez);
  EXPECT_LE(sched.rms_ez, 0.1 * rb.rms_ez);
  EXPECT_LT(sched.max_abs_ma, fixed.max_abs_ma);
  EXPECT_GT(r.switches, 10);
  EXPECT_EQ(r.positions.rows(), r.z.size());
}

TEST(Scan, TheScheduledObserverIsStableAlongTheScanAtMaximumSpeed) {
  const ScanResult& r = quick_scan();
  EXPECT_GT(r.check_initial_difference, 0.0);
  EXPECT_TRUE(r.check_stable) << r.check_final_difference << " of " << r.check_initial_difference;
  EXPECT_GT(r.check_switches, 10);
  // What the check computed, beyond pass/fail: when the difference settled below its threshold,
  // and when (if ever) the two runs coincided exactly, which can only be later.
  std::printf("check: settles at %.4f s, runs equal from %.4f s, final %.3g of initial %.3g m\n",
              r.check_settle_time_s, r.check_equal_time_s, r.check_final_difference,
              r.check_initial_difference);
  EXPECT_GT(r.check_settle_time_s, 0.0);
  if (r.check_equal_time_s >= 0.0) {
    EXPECT_GE(r.check_equal_time_s, r.check_settle_time_s);
  }
}

TEST(Scan, RefusesBadOptionsByKey) {
  ScanOptions o;
  o.grid_x = 0;
  EXPECT_THROW(run_scan(o), InvalidArgument);
  o = ScanOptions{};
  o.path.x_max_m = 0.29;  // the turnarounds leave the plate
  EXPECT_THROW(run_scan(o), InvalidArgument);
  o = ScanOptions{};
  o.schedule_spacing_m = 0.0;
  EXPECT_THROW(run_scan(o), InvalidArgument);
}

}  // namespace
}  // namespace poise
