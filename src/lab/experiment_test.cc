// End to end on the virtual stage: multisine experiments in closed loop, the FRF with its 95 %
// bounds against the true sampled plant, and the P1/P2 fits against the simulator's modes.
#include "poise/lab/experiment.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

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

// The output noise from the scatter in [fs/4, fs/2) against what the simulator adds: white
// noise of σ sensor_noise_m on every y and z_sensor_noise_m on z (simulate.h). The loop and the
// stage's high modes are allowed a 30 % bias. Measured σ̂/σ 0.998–1.002 (1 nm, 10 periods) and
// 0.998–1.007 (3 nm on y, 0.5 nm on z, 4 periods), recorded as test properties.
void expect_output_noise(const FrfEstimate& est, const ExperimentOptions& eo) {
  ASSERT_EQ(est.output_noise_std.size(), stage().ny() + 1);
  for (Index i = 0; i < est.output_noise_std.size(); ++i) {
    const double truth = i < stage().ny() ? eo.sensor_noise_m : eo.z_sensor_noise_m;
    ::testing::Test::RecordProperty("P" + std::to_string(est.periods) + "_" +
                                        est.frf.outputs()[static_cast<size_t>(i)].name + "_ratio",
                                    std::to_string(est.output_noise_std(i) / truth));
    EXPECT_NEAR(est.output_noise_std(i) / truth, 1.0, 0.30)
        << est.frf.outputs()[static_cast<size_t>(i)].name << ": " << est.output_noise_std(i)
        << " vs " << truth;
  }
}

TEST(StageIdentification, OutputNoiseStdMatchesTheSimulatedSensors) {
  expect_output_noise(identified().est, ExperimentOptions{});  // 1 nm on y and z
  // Other levels on y and z, cheaper experiments (5 Hz lines, 4 periods).
  MultisineSpec spec;
  spec.f0_hz = 5;
  spec.fs_hz = stage().config().fs_hz;
  const Multisine ms = design_multisine(spec);
  ExperimentOptions eo;
  eo.transient_periods = 2;
  eo.periods = 4;
  eo.sensor_noise_m = 3e-9;
  eo.z_sensor_noise_m = 0.5e-9;
  const FrfEstimate est = estimate_frf(run_identification_experiments(stage(), ms, eo));
  expect_output_noise(est, eo);
}

// Fraction of the (line, element) pairs with lo ≤ f ≤ hi where the ZOH equivalent of @p sys
// (what the fit matches, and what a discrete observer uses) lies in the 95 % disc of the estimate.
double fraction_within_bounds(const StateSpace& sys, const FrfEstimate& est, double lo, double hi) {
  const FrfData model = frequency_response_like(c2d(sys, 1.0 / est.fs_hz), est.frf);
  double in = 0.0, n = 0.0;
  for (Index k = 0; k < est.frf.num_frequencies(); ++k) {
    const double f = est.frf.freq_hz()(k);
    if (f < lo || f > hi) continue;
    const Matrix b = est.bound(k);
    const CMatrix e = est.frf.at(k) - model.at(k);
    for (Index j = 0; j < e.cols(); ++j)
      for (Index i = 0; i < e.rows(); ++i) {
        in += std::abs(e(i, j)) <= b(i, j) ? 1.0 : 0.0;
        n += 1.0;
      }
  }
  return in / n;
}

// Largest relative error ‖P_zoh − P_true‖_F / ‖P_true‖_F over the lines f ≤ hi.
double max_relative_error(const StateSpace& sys, const Identified& id, double hi) {
  const FrfData model = frequency_response_like(c2d(sys, 1.0 / id.est.fs_hz), id.est.frf);
  double worst = 0.0;
  for (Index k = 0; k < id.est.frf.num_frequencies() && id.est.frf.freq_hz()(k) <= hi; ++k)
    worst = std::max(worst, (model.at(k) - id.truth.at(k)).norm() / id.truth.at(k).norm());
  return worst;
}

// The stage's exact low-order model: its rigid modes (and the first @p flexible modes) plus the
// static compliance Σ c_i b_iᵀ/ω_i² of all other retained modes as feedthrough. (The modal
// state order is (q, q̇) per mode, rigid modes first.)
StateSpace exact_low_order(Index flexible) {
  const StateSpace full = stage().standard_plant().system();
  const Index n = full.num_states(), nk = 2 * (stage().num_rigid_modes() + flexible);
  const Matrix Ar = full.A().bottomRightCorner(n - nk, n - nk);
  const Matrix D =
      -full.C().rightCols(n - nk) * Ar.partialPivLu().solve(full.B().bottomRows(n - nk));
  return StateSpace(full.A().topLeftCorner(nk, nk), full.B().topRows(nk), full.C().leftCols(nk), D,
                    0.0, full.inputs(), full.outputs());
}

TEST(StageIdentification, P1AndP2WithinTheBoundsAtLowFrequency) {
  const Identified& id = identified();
  // The default fits over the whole band, 1–150 Hz (default weight with model-error
  // reweighting), as the demo uses them.
  const FitResult p1 = fit_rigid_compliance(id.est);
  FitOptions o2;
  o2.num_modes = 1;
  const FitResult p2 = fit_modal(id.est, o2);
  EXPECT_EQ(p1.model.nx(), 6);
  EXPECT_GT(p1.report.reweight_passes, 0);
  EXPECT_GT(p2.report.reweight_passes, 0);
  // 1–5 Hz (5 lines × 25 elements): P1 and P2 inside the 95 % discs on at least 90 % of the
  // pairs (exceeding 5 % of them is chance). Measured 100 % for both; with the relative weight
  // alone 38 % (P1) and 50 % (P2). The bounds are conservative here (E|P̂ − P|²/σ̂² ≈ 0.1,
  // docs/identification.md), so the error against the truth is checked as well.
  EXPECT_GE(fraction_within_bounds(p1.model.system(), id.est, 1.0, 5.0), 0.9);
  EXPECT_GE(fraction_within_bounds(p2.model.system(), id.est, 1.0, 5.0), 0.9);
  // P2 up to 8 Hz (200 pairs): measured 97 % (relative weight: 32 %).
  EXPECT_GE(fraction_within_bounds(p2.model.system(), id.est, 1.0, 8.0), 0.9);
  // Against the true sampled plant up to 5 Hz: measured 5.3e-6 (P1) and 1.7e-6 (P2); the
  // relative weight alone gave 2.3e-4 and 1.0e-4.
  EXPECT_LT(max_relative_error(p1.model.system(), id, 5.0), 2e-5);
  EXPECT_LT(max_relative_error(p2.model.system(), id, 5.0), 1e-5);
  EXPECT_LT(max_relative_error(p2.model.system(), id, 10.0), 2e-5);
  // The limit is the structure, not the fit: the exact P1 (true rigid part and static
  // compliance) leaves the bounds above ≈ 5 Hz as the fitted one does (6–10 Hz: 18 % and 22 %
  // measured), the exact 1-mode model above ≈ 8 Hz (11–20 Hz: 3 % and 5 %).
  const StateSpace exact1 = exact_low_order(0), exact2 = exact_low_order(1);
  EXPECT_GE(fraction_within_bounds(exact1, id.est, 1.0, 5.0), 0.9);
  EXPECT_LT(fraction_within_bounds(exact1, id.est, 6.0, 10.0), 0.5);
  EXPECT_LT(fraction_within_bounds(p1.model.system(), id.est, 6.0, 10.0), 0.5);
  EXPECT_LT(fraction_within_bounds(exact2, id.est, 11.0, 20.0), 0.5);
  EXPECT_LT(fraction_within_bounds(p2.model.system(), id.est, 11.0, 20.0), 0.5);
  // The static compliance from the hood to the POI, the figure that sets an observer's static
  // error, within 1 % of the stage's.
  const double dz = exact1.D()(stage().ny(), stage().nu());
  EXPECT_NEAR(p1.model.system().D()(stage().ny(), stage().nu()), dz, 0.01 * std::abs(dz));
}

}  // namespace
}  // namespace poise
