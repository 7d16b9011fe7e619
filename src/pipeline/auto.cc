// The measured-data pipeline: records → FRF → P1, P2 (order and rank from the data) →
// observers (noise and r from the records) → validation. See include/poise/pipeline/auto.h.
#include "poise/pipeline/auto.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <set>

#include "poise/core/error.h"
#include "poise/core/format.h"

namespace poise {
namespace {

using Progress = std::function<void(const std::string&)>;

// Step 1a: the FRF set, the first periodic (or, for the LPM, any) record that excites each
// input of [u; d].
std::vector<const NamedRecord*> frf_set(const std::vector<NamedRecord>& records, bool periodic) {
  POISE_THROW_UNLESS(!records.empty(), "auto: no records");
  const TimeRecord& r0 = records.front().record;
  const Index m = r0.u.cols() + r0.d.cols();
  std::vector<const NamedRecord*> set(static_cast<size_t>(m), nullptr);
  for (const NamedRecord& nr : records) {
    const TimeRecord& r = nr.record;
    if ((periodic && r.period <= 0) || !r.excited || *r.excited < 0 || *r.excited >= m) continue;
    if (!set[static_cast<size_t>(*r.excited)]) set[static_cast<size_t>(*r.excited)] = &nr;
  }
  // Without one record per input, the LPM also takes one record whose references (the non-zero
  // columns of r) are all m inputs at once, e.g. shakers driven together.
  if (!periodic && std::find(set.begin(), set.end(), nullptr) != set.end())
    for (const NamedRecord& nr : records)
      if (!nr.record.excited && nr.record.r.rows() == nr.record.num_samples() &&
          static_cast<Index>(reference_columns(nr.record).size()) == m)
        return {&nr};
  for (Index e = 0; e < m; ++e)
    POISE_THROW_UNLESS(set[static_cast<size_t>(e)],
                       std::string("auto: no ") + (periodic ? "periodic " : "") +
                           "record excites input " + std::to_string(e) + " of [u; d] (" +
                           std::to_string(m) + " inputs; each needs one record with " +
                           (periodic ? "`period` > 0 and " : "") + "`excited`" +
                           (periodic ? std::string()
                                     : ", or one record with all " + std::to_string(m) +
                                           " inputs as the columns of its r") +
                           ")");
  return set;
}

// Step 1a': z in the FRF set. Without the identification sensor at the POI the FRF has no z
// row, so neither model maps the state to z: there is no ẑ to estimate, score or validate,
// whatever r is. Refused before the FRF, saying what is needed.
void require_z(const std::vector<const NamedRecord*>& set) {
  for (const NamedRecord* nr : set)
    if (nr->record.z.cols() > 0) return;
  throw InvalidArgument(
      "auto: no record has z (the identification sensor at the point of interest): without it "
      "the FRF has no POI row, so the models cannot map the state to z and there is no ẑ to "
      "estimate or validate, whatever r is; the records of the FRF (one periodic record per "
      "input of [u; d]) need z (a MAT variable 'z' or CSV columns 'z:NAME', docs/formats.md)");
}

// Step 1b: the FRF of the set, periodic or by the LPM (AutoOptions::frf_method).
FrfEstimate estimate_auto_frf(const std::vector<TimeRecord>& recs, bool periodic,
                              const AutoOptions& o) {
  if (periodic) return estimate_frf(recs, o.frf);
  LpmOptions lo = o.lpm;
  lo.level = o.frf.level;
  if (lo.max_lines == 0) lo.max_lines = o.lpm_max_lines;
  return estimate_frf_lpm(recs, lo);
}

// Step 2: P1 and P2, the basis from the FRF's input kind: the stabilization diagram, the
// rigid-body rank and the modes from the data (or the order given), P2 at least one mode.
void fit_models(const AutoOptions& o, AutoResult& res) {
  OrderSearchOptions so = o.order;
  so.fit.rigid_rank = o.rigid_rank;
  res.sampled_zoh = o.order.fit.sampled_zoh && res.frf.input_kind == InputKind::kZeroOrderHold &&
                    res.frf.fs_hz > 0.0;
  so.fit.sampled_zoh = res.sampled_zoh;
  if (o.modes) so.num_modes = *o.modes;
  res.order = select_model_order(res.frf, so);
  res.p1 = res.order.p1();
  res.p2 = res.order.chosen();
  if (res.order.chosen_modes == 0) {
    res.warnings.push_back("the data show no resonant mode (" + res.order.decision +
                           "); P2 is the one-mode fit");
    OrderSearchOptions one = so;
    one.num_modes = 1;
    one.fit.rigid_rank = res.order.rigid_rank;
    res.p2 = select_model_order(res.frf, one).chosen();
  }
  for (const auto* f : {&res.p1, &res.p2})
    for (const std::string& w : f->report.warnings)
      res.warnings.push_back((f == &res.p1 ? "P1: " : "P2: ") + w);
}

// The record-based steps an identification-only run leaves out, each with @p why.
std::vector<std::string> skipped_steps(const std::string& why) {
  return {"sensor noise from the records (" + why + ")",
          "r chosen on the records and the observers (" + why + ")",
          "time-domain validation on the records (" + why + ")"};
}

// Step 3: σ per sensor and R's shape.
void choose_noise(const AutoOptions& o, AutoResult& res) {
  const Index ny = res.p1.model.ny();
  if (o.noise_m.size() > 0) {
    POISE_THROW_UNLESS(o.noise_m.size() == ny || o.noise_m.size() == 1,
                       "auto: noise_m: expected 1 or " + std::to_string(ny) +
                           " values (one per sensor), got " + std::to_string(o.noise_m.size()));
    res.noise_m = o.noise_m.size() == 1 ? Vector::Constant(ny, o.noise_m(0)) : o.noise_m;
    res.noise_source = "given";
  } else {
    POISE_THROW_UNLESS(res.frf.output_noise_std.size() >= ny,
                       "auto: the records give no noise estimate (need ≥ 2 periods after the "
                       "transient); give the sensor noise σ instead");
    res.noise_m = res.frf.output_noise_std.head(ny);
    res.noise_source = "records";
  }
  for (Index i = 0; i < ny; ++i)
    POISE_THROW_UNLESS(std::isfinite(res.noise_m(i)) && res.noise_m(i) > 0.0,
                       "auto: sensor noise σ of y channel " + std::to_string(i) +
                           " is not positive (" + format_number(res.noise_m(i)) +
                           "): a noise-free sensor cannot shape R; give σ per sensor");
  const Vector var = res.noise_m.cwiseAbs2();
  res.noise_shape = var / var.mean();
}

Vector r_grid(double r0, const AutoOptions& o) {
  const Index n = static_cast<Index>(std::llround(2.0 * o.r_decades * o.r_points_per_decade)) + 1;
  Vector r(n);
  for (Index i = 0; i < n; ++i)
    r(i) = r0 * std::pow(10.0, -o.r_decades + 2.0 * o.r_decades * double(i) / double(n - 1));
  return r;
}

ObserverTuning tuning_for(const ObserverTuning& base, const Vector& shape, double r) {
  ObserverTuning t = base;
  t.r = r;
  t.R = r * Matrix(shape.asDiagonal());
  return t;
}

// Step 4: the record of the error budget, the first periodic record among @p scored that
// excites d and has d, with at least 2 periods after the transient.
const NamedRecord* budget_record(const std::vector<const NamedRecord*>& scored, Index transient,
                                 Index transient_periods) {
  for (const NamedRecord* nr : scored) {
    const TimeRecord& r = nr->record;
    if (r.period <= 0 || !r.excited || *r.excited < r.u.cols() || r.d.cols() == 0) continue;
    const Index skip = std::max(transient_periods, (transient + r.period - 1) / r.period);
    if (r.num_samples() / r.period - skip >= 2) return nr;
  }
  return nullptr;
}

// Step 5b: |d → e_ẑ| from the first periodic record that excites d and has z.
void d_response(const std::vector<NamedRecord>& records, const AutoOptions& o, AutoResult& res) {
  for (size_t i = 0; i < records.size(); ++i) {
    const TimeRecord& r = records[i].record;
    const TimeDomainRun& run = res.runs[i];
    if (r.period <= 0 || !r.excited || *r.excited < r.u.cols() || !run.has_z || !run.has_d)
      continue;
    if (r.num_samples() / r.period - o.frf.transient_periods < 2) continue;
    res.d_to_ez = disturbance_error_response_recorded(run, o.frf.transient_periods, o.frf.level);
    res.d_to_ez_record = records[i].name;
    return;
  }
}

}  // namespace

void AutoOptions::validate() const {
  frf.validate();
  order.validate();
  POISE_THROW_UNLESS(!modes || (*modes >= 1 && *modes <= 30),
                     "auto: modes: expected 1 … 30, got " + std::to_string(modes.value_or(0)));
  POISE_THROW_UNLESS(!rigid_rank || *rigid_rank >= 0, "auto: rigid_rank: expected ≥ 0");
  POISE_THROW_UNLESS(!r || (std::isfinite(*r) && *r > 0.0),
                     "auto: r: expected > 0 (m²·s), got " + format_number(r.value_or(0)));
  POISE_THROW_UNLESS(r_decades > 0.0 && r_decades <= 12.0,
                     "auto: r_decades: expected in (0, 12], got " + format_number(r_decades));
  POISE_THROW_UNLESS(
      r_points_per_decade >= 1 && r_points_per_decade <= 20,
      "auto: r_points_per_decade: expected 1 … 20, got " + std::to_string(r_points_per_decade));
  POISE_THROW_UNLESS(q > 0.0 && q_s >= 0.0, "auto: expected q > 0 and q_s ≥ 0");
  POISE_THROW_UNLESS(std::isfinite(budget_f_min_hz) && budget_f_min_hz > 0.0,
                     "auto: budget_f_min_hz: expected > 0, got " + format_number(budget_f_min_hz));
  lpm.validate();
  POISE_THROW_UNLESS(lpm_max_lines >= 0, "auto: lpm_max_lines: expected ≥ 0");
  POISE_THROW_UNLESS(transient_s >= 0.0 && window_s > 0.0,
                     "auto: expected transient_s ≥ 0 and window_s > 0");
  for (Index i = 0; i < noise_m.size(); ++i)
    POISE_THROW_UNLESS(std::isfinite(noise_m(i)) && noise_m(i) > 0.0,
                       "auto: noise_m: entry " + std::to_string(i) + " must be > 0");
  als_options.validate();
}

namespace {

// Step 4 at one r: the runs on the scored records and, with a budget record, its budget.
void score_r(const ObserverDesign& d, const RScoring& sc, RScorePoint& pt, RSelection& sel) {
  double sum2 = 0.0, count = 0.0;
  bool budget_done = false;
  ObserverRuntime rt(d);
  for (const NamedRecord* nr : sc.scored) {
    const TimeRecord& rec = nr->record;
    const Index N = rec.num_samples(), keep = N - sc.transient;
    double rms = 0.0;
    if (nr == sc.budget_record) {
      // The budget needs the run with its record; the other records are scored from views.
      const TimeDomainRun run = estimate_record(rec, nr->name, Matrix(), {&d}, {"observer"},
                                                sc.transient, sc.window, /*keep_record=*/false);
      rms = run.metrics[0].rms_ez;
      const MeasuredErrorBudget b = measured_error_budget(run, sc.q, sc.transient_periods);
      pt.disturbance_rms = b.disturbance_rms(0);
      sel.band_lo_hz = b.f_min_hz;
      sel.band_hi_hz = b.f_max_hz;
      pt.noise_rms = budget_noise_rms(b.scatter_rms(0), sc.z_noise_m);
      if (sc.model_loop) {
        const double nyquist = 0.5 / sc.ts;
        pt.disturbance_below_rms =
            disturbance_error_rms_band(*sc.model_loop, &d, sc.q, sc.f_min_hz, b.f_min_hz, 200);
        pt.disturbance_above_rms =
            disturbance_error_rms_band(*sc.model_loop, &d, sc.q, b.f_max_hz, nyquist, 400);
        pt.disturbance_model_rms =
            disturbance_error_rms_band(*sc.model_loop, &d, sc.q, b.f_min_hz, b.f_max_hz, 400);
      }
      budget_done = true;
    } else {
      POISE_THROW_UNLESS(sc.transient >= 0 && keep >= 1,
                         nr->name + ": the transient leaves no samples to score");
      rt.reset();
      const Matrix est = rt.run(rec.u, rec.y);
      rms = std::sqrt((rec.z.col(0).tail(keep) - est.col(0).tail(keep)).squaredNorm() /
                      static_cast<double>(keep));
    }
    pt.record_rms_ez.push_back(rms);
    sum2 += rms * rms * static_cast<double>(keep);
    count += static_cast<double>(keep);
  }
  pt.rms_ez = std::sqrt(sum2 / count);
  const double below = sc.with_below ? pt.disturbance_below_rms : 0.0;
  const double above = sc.with_above ? pt.disturbance_above_rms : 0.0;
  pt.criterion = budget_done ? std::sqrt(pt.disturbance_rms * pt.disturbance_rms + below * below +
                                         above * above + pt.noise_rms * pt.noise_rms)
                             : pt.rms_ez;
  if (!std::isfinite(pt.criterion) || !std::isfinite(pt.rms_ez)) pt.ok = false;
}

}  // namespace

AutoResult run_auto_frf(const FrfEstimate& frf, const AutoOptions& o, const Progress& progress) {
  o.validate();
  AutoResult res;
  res.frf = frf;
  res.frf_method = "file";
  res.warnings = frf.warnings;
  if (!frf.frf.has_covariance() && o.modes) {
    // No covariance (UFF 58 has no place for one) and the order given: the given number of
    // modes with the fits' relative weight.
    if (progress) progress("fitting P1 and P2 with " + std::to_string(*o.modes) + " modes");
    FitOptions fo = o.order.fit;
    fo.rigid_rank = o.rigid_rank;
    res.sampled_zoh =
        o.order.fit.sampled_zoh && frf.input_kind == InputKind::kZeroOrderHold && frf.fs_hz > 0.0;
    fo.sampled_zoh = res.sampled_zoh;
    res.p1 = fit_rigid_compliance(frf, fo);
    fo.num_modes = *o.modes;
    res.p2 = fit_modal(frf, fo);
    res.order.chosen_modes = *o.modes;
    res.order.rigid_rank = res.p1.report.rigid_rank;
    res.order.rule = "given: --modes (no covariance for the stabilization rules)";
    res.order.decision = std::to_string(*o.modes) + " mode(s), given; the FRF has no covariance";
    res.warnings.push_back(
        "the FRF has no covariance: P1 and P2 fitted with the relative weight, "
        "the number of modes given, no stabilization table");
  } else {
    if (progress)
      progress("the stabilization diagram, the rigid-body rank and the modes from the FRF");
    if (!frf.frf.has_covariance())
      res.warnings.push_back(
          "the FRF has no covariance: the diagram and the χ² of the rank rule use the relative "
          "misfit |P̂ − P|/|P̂| instead of the FRF's variance, and the modes have no standard "
          "deviations");
    fit_models(o, res);
  }
  res.identification_only = true;
  res.skipped = skipped_steps("an FRF file, no records");
  return res;
}

double budget_noise_rms(double scatter_rms, double z_noise_m) {
  return std::sqrt(std::max(0.0, scatter_rms * scatter_rms - z_noise_m * z_noise_m));
}

RSelection select_r_from_records(const StandardPlant& model, const DisturbanceModel& dm,
                                 const ObserverTuning& base, const Vector& noise_shape,
                                 const Vector& r_values, const RScoring& sc) {
  POISE_THROW_UNLESS(!sc.scored.empty(),
                     "auto: no record to score has z after the transient and one MA window: r "
                     "cannot be chosen from the records");
  POISE_THROW_UNLESS(!sc.budget_record || std::find(sc.scored.begin(), sc.scored.end(),
                                                    sc.budget_record) != sc.scored.end(),
                     "auto: the budget record must be one of the scored records");
  RSelection sel;
  for (const NamedRecord* nr : sc.scored) sel.records.push_back(nr->name);
  sel.criterion = sc.budget_record ? "budget" : "rms";
  if (sc.budget_record) sel.budget_record = sc.budget_record->name;
  sel.beyond_band = sc.budget_record && sc.model_loop;
  sel.below_in_j = sel.beyond_band && sc.with_below;
  sel.above_in_j = sel.beyond_band && sc.with_above;
  sel.f_min_hz = sel.beyond_band ? sc.f_min_hz : 0.0;
  double best = INFINITY;
  Index best_i = -1;
  for (Index i = 0; i < r_values.size(); ++i) {
    RScorePoint pt;
    pt.r = r_values(i);
    const ObserverDesign d = design_observer(model, dm, tuning_for(base, noise_shape, pt.r), sc.ts);
    pt.ok = d.ok();
    pt.message = d.message;
    if (pt.ok) score_r(d, sc, pt, sel);
    if (pt.ok && pt.criterion < best) best = pt.criterion, best_i = i;
    sel.points.push_back(std::move(pt));
  }
  POISE_THROW_UNLESS(best_i >= 0, "auto: no r of the grid gave a successful observer design (" +
                                      sel.points.front().message + ")");
  sel.r = r_values(best_i);
  sel.at_edge = r_values.size() > 1 && (best_i == 0 || best_i == r_values.size() - 1);
  if (sel.at_edge)
    sel.warning = "r = " + format_number(sel.r, 3) + " m²·s lies on the " +
                  (best_i == 0 ? "lower" : "upper") + " edge of the grid " +
                  format_number(r_values(0), 3) + " … " +
                  format_number(r_values(r_values.size() - 1), 3) +
                  ": the optimum may lie beyond it (widen the grid)";
  return sel;
}

// The samples of step 6 of a record: those after the transient, of a periodic record whole
// periods after it (at least two).
struct Step6Span {
  Index begin = 0, periods = 0;  // periods = 0: not periodic
};
std::optional<Step6Span> step6_span(const TimeRecord& r, Index transient, Index min_samples) {
  const Index N = r.num_samples();
  if (r.period > 0) {
    const Index skip = (transient + r.period - 1) / r.period, P = N / r.period - skip;
    if (P < 2 || P * r.period < min_samples) return std::nullopt;
    return Step6Span{skip * r.period, P};
  }
  if (N - transient < min_samples) return std::nullopt;
  return Step6Span{transient, 0};
}

// @p x over the span; of a periodic record without the part that repeats from period to period
// (the mean over the periods), scaled by √(P/(P − 1)), which restores the variance and the
// autocovariances (at lags short against the period) of what does not repeat.
Matrix non_periodic_part(const Matrix& x, const Step6Span& sp, Index period) {
  Matrix v = x.bottomRows(x.rows() - sp.begin);
  if (sp.periods == 0) return v;
  v.conservativeResize(sp.periods * period, Eigen::NoChange);
  Matrix mean = Matrix::Zero(period, v.cols());
  for (Index p = 0; p < sp.periods; ++p) mean += v.middleRows(p * period, period);
  mean /= static_cast<double>(sp.periods);
  for (Index p = 0; p < sp.periods; ++p) v.middleRows(p * period, period) -= mean;
  return v * std::sqrt(static_cast<double>(sp.periods) / static_cast<double>(sp.periods - 1));
}

// Step 6 for one observer (AutoAls): ALS on its innovations over the records not excited at d,
// the redesign, its whiteness and its calibrated error bar.
AutoAls noise_from_innovations(const std::vector<NamedRecord>& records, const StandardPlant& model,
                               const DisturbanceModel& dm, const ObserverDesign& chosen,
                               Index transient, double z_noise_m, const AlsOptions& ao) {
  AutoAls out;
  std::vector<std::pair<const NamedRecord*, Step6Span>> use;
  for (const NamedRecord& nr : records) {
    const TimeRecord& r = nr.record;
    if (r.excited && *r.excited >= r.u.cols()) continue;  // a multisine at d
    if (r.y.cols() != chosen.ny() || r.u.cols() != chosen.nu()) continue;
    if (const auto sp = step6_span(r, transient, 2 * ao.lags)) use.emplace_back(&nr, *sp);
  }
  if (use.empty()) {
    out.reason = "no record without an excitation at d that is longer than the transient + " +
                 std::to_string(2 * ao.lags) + " samples (periodic: 2 periods)";
    return out;
  }
  // The innovations of @p d on every record used, and (when @p z_hats is given) its ẑ from the
  // same pass, whole records.
  const auto innovations = [&](const ObserverDesign& d, std::vector<Matrix>* z_hats) {
    std::vector<Matrix> e;
    for (const auto& [nr, sp] : use) {
      Matrix zh;
      e.push_back(non_periodic_part(
          observer_innovations(d, nr->record.u, nr->record.y, z_hats ? &zh : nullptr), sp,
          nr->record.period));
      if (z_hats) z_hats->push_back(std::move(zh));
    }
    return e;
  };
  // Records in operation (no excitation) are group 0, the actuator experiments (no disturbance
  // of operation) group 1 when there are both.
  const auto in_operation = [](const TimeRecord& r) { return r.period <= 0 && !r.excited; };
  const bool any_op = std::any_of(use.begin(), use.end(),
                                  [&](const auto& u) { return in_operation(u.first->record); });
  std::vector<Index> groups;
  for (const auto& u : use) {
    out.records.push_back(u.first->name);
    groups.push_back(any_op && !in_operation(u.first->record) ? 1 : 0);
    if (groups.back() == 0) out.q_records.push_back(u.first->name);
  }
  const std::vector<Matrix> e = innovations(chosen, nullptr);
  out.designed_whiteness = whiteness_test(e, ao);
  out.estimate = estimate_noise_als(chosen, e, ao, groups);
  if (!out.estimate.identifiable) {
    out.reason = out.estimate.message;
    return out;
  }
  out.redesigned = observer(model, dm, als_tuning(chosen, out.estimate), chosen.ts);
  std::vector<Matrix> z_hats;
  out.whiteness = whiteness_test(innovations(out.redesigned, &z_hats), ao);
  const Index nz = out.redesigned.nz();
  Vector sum_sq = Vector::Zero(nz);
  Index count = 0;
  for (size_t i = 0; i < use.size(); ++i) {
    const auto& [nr, sp] = use[i];
    const TimeRecord& r = nr->record;
    if (r.z.cols() != nz || groups[i] != 0) continue;  // the records of the estimate's q
    const Matrix ez = non_periodic_part(r.z - z_hats[i], sp, r.period);
    sum_sq += (ez.rowwise() - ez.colwise().mean()).colwise().squaredNorm().transpose();
    count += ez.rows();
    out.z_records.push_back(nr->name);
  }
  if (count > 0) {
    out.measured_std_ez = (sum_sq / static_cast<double>(count)).cwiseSqrt();
    out.predicted_std_ez =
        (predicted_error_std(out.redesigned, out.estimate).array().square() + z_noise_m * z_noise_m)
            .sqrt()
            .matrix();
  }
  out.ran = true;
  return out;
}

AutoResult run_auto(const std::vector<NamedRecord>& records, const AutoOptions& options,
                    const Progress& progress) {
  options.validate();
  AutoOptions o = options;
  const auto say = [&](const std::string& s) {
    if (progress) progress(s);
  };
  AutoResult res;
  // 1. FRF.
  say("estimating the FRF with 95 % bounds");
  const bool periodic = o.frf_method == AutoFrfMethod::kPeriodic ||
                        (o.frf_method == AutoFrfMethod::kAuto &&
                         std::any_of(records.begin(), records.end(),
                                     [](const NamedRecord& r) { return r.record.period > 0; }));
  std::vector<TimeRecord> frf_records;
  const std::vector<const NamedRecord*> set = frf_set(records, periodic);
  require_z(set);
  for (const NamedRecord* nr : set) {
    frf_records.push_back(nr->record);
    res.frf_records.push_back(nr->name);
  }
  res.frf = estimate_auto_frf(frf_records, periodic, o);
  res.frf_method = periodic ? "periodic" : "lpm";
  res.warnings = res.frf.warnings;
  // The periods the FRF dropped (more than given when the records were still settling) are
  // dropped from the scores as well.
  if (periodic) o.frf.transient_periods = res.frf.transient_periods;
  // 2. Models.
  say(o.modes ? "fitting P1 and P2 with " + std::to_string(*o.modes) + " modes"
              : std::string("the stabilization diagram, the rigid-body rank and the modes "
                            "from the data"));
  fit_models(o, res);
  // Velocity or acceleration outputs: the FRF is in displacement per force, the records are
  // not; the observers need displacements.
  if (std::any_of(res.frf.output_kinds.begin(), res.frf.output_kinds.end(),
                  [](OutputKind k) { return k != OutputKind::kDisplacement; })) {
    res.identification_only = true;
    res.skipped = skipped_steps("the records' outputs are not all displacements");
    return res;
  }
  // No d: the disturbance observer has no disturbance input to estimate (a modal test's
  // shakers are all u).
  if (res.p1.model.nd() == 0) {
    res.identification_only = true;
    res.skipped = skipped_steps(
        "the records have no d (the disturbance input the observer estimates: a MAT variable "
        "'d' or CSV columns 'd:NAME', docs/formats.md)");
    return res;
  }
  // 3. Noise.
  say("sensor noise and the shape of R");
  choose_noise(o, res);
  const double ts = 1.0 / res.frf.fs_hz;
  const DisturbanceModel dm = o.disturbance.Aa.size() || o.disturbance.Ca.size()
                                  ? o.disturbance
                                  : DisturbanceModel::integrator(res.p1.model.nd());
  ObserverTuning base;
  base.q = o.q;
  base.q_s = o.q_s;
  // 4. r from the records.
  say("choosing r on the records");
  const double fs = res.frf.fs_hz;
  const Index window = std::max<Index>(1, static_cast<Index>(std::llround(o.window_s * fs)));
  const Index period = frf_records.front().period;
  const Index transient = std::max<Index>(static_cast<Index>(std::llround(o.transient_s * fs)),
                                          o.frf.transient_periods * period);
  RScoring sc;
  sc.ts = ts;
  sc.transient = transient;
  sc.window = window;
  sc.transient_periods = o.frf.transient_periods;
  sc.q = o.q;
  if (res.frf.output_noise_std.size() > res.p1.model.ny())
    sc.z_noise_m = res.frf.output_noise_std(res.p1.model.ny());
  for (const NamedRecord& nr : records)
    if (nr.record.z.cols() > 0 && nr.record.num_samples() > transient + window)
      sc.scored.push_back(&nr);
  sc.budget_record = budget_record(sc.scored, transient, o.frf.transient_periods);
  // The budget's parts beyond the excited band, from P2's model as the plant.
  LoopModel model_loop;
  if (sc.budget_record) {
    model_loop.plant = res.p2.model;
    model_loop.ts = ts;
    model_loop.controller =
        StateSpace(Matrix(0, 0), Matrix(0, res.p2.model.ny()), Matrix(res.p2.model.nu(), 0),
                   Matrix::Zero(res.p2.model.nu(), res.p2.model.ny()), ts);
    model_loop.T = rigid_body_map(res.p1.model);
    sc.model_loop = &model_loop;
    sc.f_min_hz = o.budget_f_min_hz;
    sc.with_below = o.budget_below_band;
    sc.with_above = o.budget_above_band;
  }
  const double r0 = res.noise_shape.size() ? res.noise_m.cwiseAbs2().mean() * ts : 0.0;
  const Vector grid = o.r ? Vector::Constant(1, *o.r) : r_grid(r0, o);
  // (The FRF records have z (require_z), so they are scored; a given r is a one-point grid.)
  res.r_p1 = select_r_from_records(res.p1.model, dm, base, res.noise_shape, grid, sc);
  res.r_p2 = select_r_from_records(res.p2.model, dm, base, res.noise_shape, grid, sc);
  res.r_p1.r_noise_matched = res.r_p2.r_noise_matched = r0;
  for (const RSelection* s : {&res.r_p1, &res.r_p2})
    if (!o.r && s->at_edge) res.warnings.push_back((s == &res.r_p1 ? "P1: " : "P2: ") + s->warning);
  // The observers at the chosen r.
  say("designing the observers");
  res.observer_p1 = observer(res.p1.model, dm, tuning_for(base, res.noise_shape, res.r_p1.r), ts);
  res.observer_p2 = observer(res.p2.model, dm, tuning_for(base, res.noise_shape, res.r_p2.r), ts);
  // 5. Validation.
  say("validating ẑ_RB, P1 and P2 on the records");
  res.T = rigid_body_map(res.p1.model);
  const std::vector<const ObserverDesign*> obs = {&res.observer_p1, &res.observer_p2};
  const std::vector<std::string> names = {"P1", "P2"};
  for (const NamedRecord& nr : records) {
    const Index N = nr.record.num_samples();
    const Index tr = std::min(transient, std::max<Index>(0, N - window));
    res.runs.push_back(estimate_record(nr.record, nr.name, res.T, obs, names, tr, window));
  }
  d_response(records, o, res);
  res.z_noise_m = sc.z_noise_m;
  res.q = o.q;
  for (size_t i = 0; sc.budget_record && i < records.size(); ++i)
    if (&records[i] == sc.budget_record)
      res.budget = measured_error_budget(res.runs[i], o.q, o.frf.transient_periods);
  // 6. Noise from the innovations.
  res.als_options = o.als_options;
  if (o.als) {
    say("noise from the innovations (ALS) and the whiteness test");
    res.als_p1 = noise_from_innovations(records, res.p1.model, dm, res.observer_p1, transient,
                                        sc.z_noise_m, o.als_options);
    res.als_p2 = noise_from_innovations(records, res.p2.model, dm, res.observer_p2, transient,
                                        sc.z_noise_m, o.als_options);
  } else {
    res.als_p1.reason = res.als_p2.reason = "not asked (AutoOptions::als)";
  }
  return res;
}

}  // namespace poise
