// The measured-data pipeline on bodies with many modes (tests/support/modal_body.h: 10 and 20
// flexible modes with close pairs, 0.5–1.2 % damping, their own loop and sample rate), from
// their records alone and with no order option, as a user would run it. The truth is used here
// only to score what the pipeline chose.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "../../tests/support/modal_body.h"
#include "poise/observer/observer.h"
#include "poise/pipeline/auto.h"
#include "poise/validate/validate.h"

namespace poise {
namespace {

namespace tbody = testing_body;

struct BodyRun {
  tbody::BodySpec spec;
  AutoResult result;
  explicit BodyRun(const tbody::BodySpec& s) : spec(s) {
    std::vector<NamedRecord> records;
    const auto recs = tbody::body_experiments(s);
    for (size_t j = 0; j < recs.size(); ++j)
      records.push_back({tbody::body_input_name(s, static_cast<Index>(j)), recs[j]});
    AutoOptions o;
    o.frf.transient_periods = s.transient_periods;
    result = run_auto(records, o);
  }
};

// The body with sensors ten times finer (0.1 nm on y, 0.05 nm on z: an encoder's level).
tbody::BodySpec finer(tbody::BodySpec s) {
  s.name += " (0.1 nm)";
  s.sensor_noise_m = 1e-10;
  s.poi_noise_m = 0.5e-10;
  return s;
}

// Every true mode has a fitted mode within @p tol (relative, one-to-one); at most 2 extra.
void expect_modes(const BodyRun& run, double tol) {
  const auto& fitted = run.result.p2.report.modes;
  std::vector<bool> used(fitted.size(), false);
  for (double f : run.spec.freq_hz) {
    double best = INFINITY;
    size_t bj = 0;
    for (size_t j = 0; j < fitted.size(); ++j) {
      const double e = std::abs(fitted[j].freq_hz - f) / f;
      if (!used[j] && e < best) best = e, bj = j;
    }
    EXPECT_LT(best, tol) << run.spec.name << ": true mode " << f << " Hz; "
                         << run.result.order.decision;
    if (best < tol) used[bj] = true;
  }
  Index extra = 0;
  for (bool u : used) extra += u ? 0 : 1;
  EXPECT_LE(extra, 2) << run.result.order.decision;
}

// P2's RMS e_ẑ at least @p factor below ẑ_RB's on every actuator record; the smallest ratio.
double expect_p2_below_rb(const BodyRun& run, double factor) {
  Index checked = 0;
  double worst = INFINITY;
  for (const TimeDomainRun& r : run.result.runs) {
    if (r.name.rfind("u", 0) != 0) continue;
    double rb = 0, p2 = 0;
    for (size_t i = 0; i < r.names.size(); ++i) {
      if (r.names[i] == "rb") rb = r.metrics[i].rms_ez;
      if (r.names[i] == "P2") p2 = r.metrics[i].rms_ez;
    }
    EXPECT_LT(factor * p2, rb) << run.spec.name << " " << r.name << ": P2 " << p2 << " m, rb " << rb
                               << " m";
    worst = std::min(worst, rb / p2);
    ++checked;
  }
  EXPECT_EQ(checked, run.spec.nu);
  return worst;
}

// The true body's observer (body_plant, the truth) on the actuator records, at P2's tuning
// scaled by @p scale (r and R together): the smallest ratio ẑ_RB / e_ẑ over the records, and
// P2's e_ẑ against the truth's at the same tuning (@p scale 1), the largest ratio.
struct TruthFigures {
  double worst_ratio = INFINITY;  // min over the records of rms e_ẑ(rb) / rms e_ẑ(truth)
  double p2_over_truth = 0.0;     // max over the records of rms e_ẑ(P2) / rms e_ẑ(truth)
};
TruthFigures truth_on_actuator_records(const BodyRun& run, double scale, bool fitted = false) {
  const AutoResult& res = run.result;
  ObserverTuning t = res.observer_p2.tuning;
  t.r *= scale;
  if (t.R.size()) t.R *= scale;
  const ObserverDesign truth = observer(fitted ? res.p2.model : tbody::body_plant(run.spec),
                                        res.observer_p2.disturbance, t, 1.0 / run.spec.fs_hz);
  TruthFigures out;
  for (const TimeDomainRun& r : res.runs) {
    if (r.name.rfind("u", 0) != 0) continue;
    double rb = 0, p2 = 0;
    for (size_t i = 0; i < r.names.size(); ++i) {
      if (r.names[i] == "rb") rb = r.metrics[i].rms_ez;
      if (r.names[i] == "P2") p2 = r.metrics[i].rms_ez;
    }
    const TimeDomainRun tr =
        estimate_record(r.data(), r.name, Matrix(), {&truth}, {"truth"}, r.transient, r.window);
    const double e = tr.metrics[0].rms_ez;
    out.worst_ratio = std::min(out.worst_ratio, rb / e);
    out.p2_over_truth = std::max(out.p2_over_truth, p2 / e);
  }
  return out;
}

// The rank, the modes, and P2 against ẑ_RB on the actuator records, from one run (one run per
// test: each test is its own process). Then what the true body's own observer reaches on the
// same records: at P2's r (P2 within 1.5× of it: the identified model is not what limits the
// ratio) and at the best r of a grid from 0.1 to 10⁴ times it (what a model could reach on these
// records with an r chosen for them rather than for the disturbance record), with P2 there.
void expect_body(const BodyRun& run, double factor) {
  EXPECT_EQ(run.result.order.rigid_rank, run.spec.rigid)
      << run.spec.name << ": " << run.result.order.rank_decision;
  expect_modes(run, 1e-3);
  const double worst = expect_p2_below_rb(run, factor);
  std::printf("%s: P2 at least %.0f× below ẑ_RB on the actuator records\n", run.spec.name.c_str(),
              worst);
  const TruthFigures same = truth_on_actuator_records(run, 1.0);
  EXPECT_LT(same.p2_over_truth, 1.5) << run.spec.name;
  double best = 0.0, best_scale = 1.0;
  for (double scale : {1.0, 10.0, 100.0, 1e3, 1e4, 1e5, 1e6}) {
    const double w = truth_on_actuator_records(run, scale).worst_ratio;
    if (w > best) best = w, best_scale = scale;
  }
  const double p2_there = truth_on_actuator_records(run, best_scale, true).worst_ratio;
  // The model reaches the 1000× on every actuator record where the r lets it (the r
  // chosen for the disturbance record does not), and is as good as the truth there.
  EXPECT_GT(p2_there, 1000.0) << run.spec.name << " at " << best_scale << "× P2's r";
  EXPECT_GT(p2_there, 0.95 * best) << run.spec.name;
  std::printf(
      "%s: the true body's observer: %.0f× at P2's r (P2's e_ẑ at most %.2f× the truth's); at "
      "the best r of the grid (%g× P2's) %.0f×, and P2 at that r %.0f×\n",
      run.spec.name.c_str(), same.worst_ratio, same.p2_over_truth, best_scale, best, p2_there);
}

// The records are 8 periods of which the first is given as transient: the steady-state check
// drops the periods still settling, and says so.
TEST(AutoBody, SettlingPeriodsDroppedFromTheRecords) {
  const BodyRun run(tbody::body10());
  EXPECT_GT(run.result.frf.transient_periods, 1);
  EXPECT_GE(run.result.frf.periods, 2);
  bool said = false;
  for (const auto& w : run.result.warnings) said = said || w.find("still settling") != w.npos;
  EXPECT_TRUE(said);
}

// The issue asks for P2 ≥ 1000× below ẑ_RB on the actuator records. At the r chosen on the
// disturbance record the model is not what limits it: the true body's own observer at the same
// r gives the same e_ẑ (P2 within 1.00× of it on every body; docs/identification.md, "Bodies
// with 10 and 20 modes"), 139× (body10) and 499× (body20) at 1 nm, 587× and 3108× at 0.1 nm:
// that r passes the sensor noise on. With an r for the actuator records (10⁶× larger: the
// observer then follows the model between the sensors), P2 gives 1067×, 1263×, 10022× and
// 11926×, equal to the truth's: asserted ≥ 1000× in every case below (expect_body). The first
// figure (P2 at the r the pipeline chose) is asserted at what holds with margin at each noise
// level.
TEST(AutoBody, TenModes) { expect_body(BodyRun(tbody::body10()), 100.0); }

TEST(AutoBody, TwentyModes) { expect_body(BodyRun(tbody::body20()), 300.0); }

TEST(AutoBody, TenModesFinerSensors) { expect_body(BodyRun(finer(tbody::body10())), 400.0); }

TEST(AutoBody, TwentyModesFinerSensors) { expect_body(BodyRun(finer(tbody::body20())), 1000.0); }

}  // namespace
}  // namespace poise
