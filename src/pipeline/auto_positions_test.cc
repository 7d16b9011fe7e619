// poise auto on records from several positions, on a body of another geometry than the stage's
// plate (tests/support/modal_body.h: a free body on the unit square whose mode shapes are a
// seeded smooth field, its own loop and sample rate): experiments at a 3 × 3 grid of positions of
// the disturbance point and the POI, one moving record along a raster over them, and the chain
// from the records alone.
#include "poise/pipeline/auto_positions.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "../../tests/support/modal_body.h"
#include "poise/core/error.h"

namespace poise {
namespace {

namespace tbody = testing_body;

// Five modes in 60–330 Hz (a pair 4 % apart), rigid rank 3, its own loop.
tbody::BodySpec moving_body() {
  tbody::BodySpec s;
  s.name = "moving body";
  s.freq_hz = {61.0, 103.0, 107.0, 188.0, 327.0};
  s.damping = {0.01, 0.008, 0.012, 0.009, 0.01};
  s.f_max_hz = 400.0;
  s.seed = 23;
  return s;
}

// A raster over [lo, hi]² at @p speed (units per s), @p lines lines along x, sampled at fs.
Matrix raster(double lo, double hi, Index lines, double speed, double fs) {
  std::vector<std::array<double, 2>> pts;
  const double dt = 1.0 / fs, step = speed * dt;
  for (Index l = 0; l < lines; ++l) {
    const double y = lo + (hi - lo) * static_cast<double>(l) / static_cast<double>(lines - 1);
    const bool fwd = l % 2 == 0;
    for (double t = 0; t <= hi - lo; t += step) pts.push_back({fwd ? lo + t : hi - t, y});
    if (l + 1 < lines) {
      const double y2 =
          lo + (hi - lo) * static_cast<double>(l + 1) / static_cast<double>(lines - 1);
      for (double t = 0; t < y2 - y; t += step) pts.push_back({fwd ? hi : lo, y + t});
    }
  }
  Matrix m(static_cast<Index>(pts.size()), 2);
  for (size_t i = 0; i < pts.size(); ++i) m.row(static_cast<Index>(i)) << pts[i][0], pts[i][1];
  return m;
}

// The grid of identified positions (kGrid × kGrid over [0.35, 0.65]²) and the scheduled
// observer's spacing. The body's shape field varies as cos(3πx) (a wavelength of 2/3), far
// faster over the area than the plate's modes over the wafer: with 3 × 3 positions the
// position model's quadratic interpolation and with a 0.03 spacing the nearest-design
// quantization each held the scheduled observer at 0.30 of ẑ_RB (measured; the schedule of the
// true body at 0.03 gave the same 0.30); 4 × 4 positions (cubic) and a 0.01 spacing reach the
// true body's schedule at that spacing. (5 × 5 positions give the same figures, 0.134 and 0.090,
// but the order search over the positions then keeps 10 spurious modes: a mode seen at two of 25
// positions passes its rule; measured, an open defect.)
const Index kGrid = 4;
const double kSpacing = 0.01;

struct PositionsRun {
  tbody::BodySpec spec = moving_body();
  std::vector<NamedRecord> records;
  AutoPositionsResult result;
  PositionsRun() {
    const double lo = 0.35, hi = 0.65;
    const Index n = kGrid;
    for (Index j = 0; j < n; ++j)
      for (Index i = 0; i < n; ++i) {
        tbody::BodySpec s = spec;
        const double h = (hi - lo) / static_cast<double>(n - 1);
        s.d_at = s.z_at = {lo + h * static_cast<double>(i), lo + h * static_cast<double>(j)};
        s.noise_seed = static_cast<std::uint64_t>(100 * (n * j + i + 1));  // the same body
        const auto recs = tbody::body_experiments(s);
        for (size_t k = 0; k < recs.size(); ++k) {
          TimeRecord r = recs[k];
          r.position = s.d_at;
          records.push_back({"p" + std::to_string(i) + std::to_string(j) + "_" +
                                 tbody::body_input_name(s, static_cast<Index>(k)),
                             r});
        }
      }
    records.push_back({"raster", tbody::simulate_body_moving(
                                     spec, raster(lo, hi, 4, 0.25, spec.fs_hz), 1.0, 99)});
    AutoPositionsOptions o;
    o.base.frf.transient_periods = spec.transient_periods;
    o.schedule_spacing_m = kSpacing;
    o.moving.transient_s = 0.3;
    result = run_auto_positions(records, o);
  }
};

const PositionsRun& positions_run() {
  static const PositionsRun run;
  return run;
}

// The chain holds on this body as on the stage (tests/cli/moving_test.py): the scheduled
// observer's RMS e_ẑ along the raster at most 0.5 of the fixed observer's and 0.1 of ẑ_RB's
// (measured 0.135 and 0.090), and within 1.5× of the same schedule built on the true body
// (measured 1.01×: the fitted chain is at the method's limit for this spacing).
TEST(AutoPositions, ScheduledObserverOnABodyOfAnotherGeometry) {
  const PositionsRun& run = positions_run();
  const AutoPositionsResult& res = run.result;
  ASSERT_EQ(res.frfs.size(), static_cast<size_t>(kGrid * kGrid));
  EXPECT_EQ(res.model.rigid_rank(), 3);
  std::printf("modes:");
  for (Index i = 0; i < res.model.freq_hz().size(); ++i)
    std::printf(" %.2f", res.model.freq_hz()(i));
  std::printf(" Hz (true:");
  for (double f : run.spec.freq_hz) std::printf(" %.0f", f);
  std::printf(")\n");
  // Every true mode within 0.5 %; the shared fit keeps two extra modes at 2.0 and 7.8 Hz here
  // (below the loop's 12 Hz crossover; measured), which the order search over the positions
  // does not trim: at most 2 extra are allowed, as for the bodies of auto_body_test.cc.
  Index matched = 0;
  for (double f : run.spec.freq_hz) {
    bool found = false;
    for (Index i = 0; i < res.model.freq_hz().size(); ++i)
      found = found || std::abs(res.model.freq_hz()(i) - f) < 0.005 * f;
    EXPECT_TRUE(found) << f << " Hz";
    matched += found ? 1 : 0;
  }
  EXPECT_LE(res.model.freq_hz().size() - matched, 2);
  ASSERT_EQ(res.moving.size(), 1u);
  double rb = 0, fixed = 0, sched = 0;
  for (const ScanMetrics& m : res.moving[0].second.metrics) {
    if (m.name == "rb") rb = m.rms_ez;
    if (m.name == "fixed") fixed = m.rms_ez;
    if (m.name == "scheduled") sched = m.rms_ez;
  }
  std::printf("raster: RMS e_ẑ rb %.3g m, fixed %.3g m, scheduled %.3g m (%.3g, %.3g)\n", rb, fixed,
              sched, sched / fixed, sched / rb);
  // The same schedule (grid and tuning) on the true body: the method's limit at this spacing.
  const ObserverDesign& p2 = res.centre.observer_p2;
  const ScheduledObserverDesign truth = design_scheduled_observer(
      [&](double x, double y) {
        tbody::BodySpec s = run.spec;
        s.d_at = s.z_at = {x, y};
        return tbody::body_plant(s);
      },
      res.schedule.grid_x, res.schedule.grid_y, p2.disturbance, p2.tuning, p2.ts);
  const MovingValidation tv =
      validate_moving(res.model, res.fixed, truth, run.records.back().record, {0.3, 0.01});
  const double limit = tv.metrics[2].rms_ez;
  std::printf("the true body's schedule: RMS e_ẑ %.3g m\n", limit);
  EXPECT_LE(sched, 1.5 * limit);
  EXPECT_LE(sched, 0.5 * fixed);
  EXPECT_LE(sched, 0.1 * rb);
}

TEST(AutoPositions, RecordsWithoutAPositionAreRefusedByName) {
  const PositionsRun& run = positions_run();
  std::vector<NamedRecord> recs(run.records.begin(), run.records.begin() + 10);
  recs[3].record.position.reset();
  try {
    run_auto_positions(recs);
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find(recs[3].name), std::string::npos) << e.what();
  }
  std::vector<NamedRecord> one(run.records.begin(), run.records.begin() + 4);
  EXPECT_THROW(run_auto_positions(one), InvalidArgument);
}

}  // namespace
}  // namespace poise
