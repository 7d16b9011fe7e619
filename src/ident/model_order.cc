// The number of flexible modes chosen from the data: fits of increasing order scored by their
// bound-normalized cost, with the stabilization rules of include/poise/ident/model_order.h.
#include "poise/ident/model_order.h"

#include <cmath>
#include <sstream>

#include "poise/core/discretize.h"
#include "poise/core/error.h"
#include "poise/core/format.h"

namespace poise {
namespace {

bool in_band(double f, const FitOptions& o) {
  if (f <= 0.0) return false;
  if (o.f_min_hz > 0.0 && f < o.f_min_hz) return false;
  if (o.f_max_hz > 0.0 && f > o.f_max_hz) return false;
  return true;
}

// The band of the lines the fits use.
void fitted_band(const FrfEstimate& frf, const FitOptions& o, double band[2]) {
  band[0] = INFINITY;
  band[1] = 0.0;
  const Vector& f = frf.frf.freq_hz();
  for (Index k = 0; k < f.size(); ++k) {
    if (!in_band(f(k), o)) continue;
    band[0] = std::min(band[0], f(k));
    band[1] = std::max(band[1], f(k));
  }
}

// Rule 3: mode @p a is found again among @p next.
bool persists(const FittedMode& a, const std::vector<FittedMode>& next,
              const OrderSearchOptions& o) {
  for (const FittedMode& b : next) {
    const bool freq = std::abs(b.freq_hz - a.freq_hz) <= o.freq_tolerance * a.freq_hz;
    const bool damp = std::abs(b.damping - a.damping) <= o.damping_tolerance * a.damping;
    if (freq && damp) return true;
  }
  return false;
}

// Start values of the k-mode fit, nested in the (k−1)-mode fit: its modes, and a new one at
// the largest residual peak that is not one of them (a missing resonance has its peak there;
// FitReport::residual_peaks_hz), else above the band. Nesting keeps the sequence of fits
// comparable: order k starts where order k − 1 ended. Empty (the fit's own grid search) for
// k = 1 or when the previous fit failed.
Vector nested_start(const FitResult& prev, Index k, const double band[2]) {
  const auto& modes = prev.report.modes;
  if (k == 1 || prev.report.status == FitStatus::kFailed ||
      static_cast<Index>(modes.size()) != k - 1)
    return Vector();
  Vector f(k);
  for (Index i = 0; i + 1 < k; ++i) {
    f(i) = modes[static_cast<size_t>(i)].freq_hz;
    if (!(std::isfinite(f(i)) && f(i) > 0.0)) return Vector();
  }
  f(k - 1) = 1.2 * band[1];
  const Vector& peaks = prev.report.residual_peaks_hz;
  for (Index j = 0; j < peaks.size(); ++j) {
    bool taken = false;
    for (Index i = 0; i + 1 < k; ++i) taken |= std::abs(peaks(j) - f(i)) < 0.01 * f(i);
    if (!taken) {
      f(k - 1) = peaks(j);
      break;
    }
  }
  return f;
}

// Step 1: the fits k = 0 … K + 1, all at the rigid-body rank of the k = 0 fit.
void fit_orders(const FrfEstimate& frf, const OrderSearchOptions& o, OrderSearchResult& res) {
  FitOptions fo = o.fit;
  fo.num_modes = 0;
  res.fits.push_back(fit_rigid_compliance(frf, fo));
  res.rigid_rank = res.fits.front().report.rigid_rank;
  fo.rigid_rank = res.rigid_rank;
  for (Index k = 1; k <= o.max_modes + 1; ++k) {
    fo.num_modes = k;
    fo.initial_freq_hz = nested_start(res.fits.back(), k, res.band_hz);
    try {
      res.fits.push_back(fit_modal(frf, fo));
    } catch (const std::exception& e) {
      // A fit of an order the data do not support can break down numerically (poles driven to
      // infinity); that rejects the order, it does not end the search.
      FitResult failed;
      failed.report.status = FitStatus::kFailed;
      failed.report.message = e.what();
      res.fits.push_back(std::move(failed));
    }
  }
}

// Step 2: the rows of the stabilization table (rules 1–3 per order, without the decision).
void score_orders(const FrfEstimate& frf, const OrderSearchOptions& o, OrderSearchResult& res) {
  const double lo = res.band_hz[0] * (1.0 + o.band_margin);
  const double hi = res.band_hz[1] * o.max_extrapolation;
  for (size_t k = 0; k < res.fits.size(); ++k) {
    FitResult& fit = res.fits[k];
    OrderCandidate c;
    c.num_modes = static_cast<Index>(k);
    c.status = fit.report.status;
    c.modes = fit.report.modes;
    c.normalized_cost = INFINITY;
    if (fit.report.status != FitStatus::kFailed) {
      try {
        c.normalized_cost = normalized_fit_cost(frf, fit.model, o.fit, &c.fraction_within_bound);
      } catch (const InvalidArgument& e) {  // a model with non-finite parameters
        c.status = FitStatus::kFailed;
        res.fits[k].report.status = FitStatus::kFailed;
        res.fits[k].report.message = e.what();
      }
    }
    if (k > 0) c.cost_ratio = c.normalized_cost / res.table[k - 1].normalized_cost;
    for (const FittedMode& md : c.modes) {
      c.physical.push_back(md.freq_hz >= lo && md.freq_hz <= hi && md.damping >= o.min_damping &&
                           md.damping <= o.max_damping);
      c.stable.push_back(k + 1 < res.fits.size() && persists(md, res.fits[k + 1].report.modes, o));
    }
    res.table.push_back(std::move(c));
  }
}

// Step 3: the sequential decision, k = 1, 2, … up to the first rejected order.
void decide(const OrderSearchOptions& o, OrderSearchResult& res) {
  res.table[0].accepted = true;
  res.table[0].verdict = "rigid body + compliance (always a candidate)";
  res.chosen_modes = 0;
  bool open = true;
  for (Index k = 1; k < static_cast<Index>(res.table.size()); ++k) {
    OrderCandidate& c = res.table[static_cast<size_t>(k)];
    std::ostringstream why;
    bool ok = true;
    if (k > o.max_modes) {
      ok = false;
      why << "fitted only to check the stability of order " << o.max_modes;
    } else if (c.status == FitStatus::kFailed) {
      ok = false;
      why << "the fit failed: " << res.fits[static_cast<size_t>(k)].report.message;
    } else if (!(c.cost_ratio <= o.max_cost_ratio)) {
      ok = false;
      why << "χ² ratio " << format_number(c.cost_ratio, 3) << " > " << o.max_cost_ratio
          << ": the added mode does not remove enough of the misfit";
    } else {
      for (size_t i = 0; i < c.modes.size() && ok; ++i) {
        const FittedMode& md = c.modes[i];
        if (!c.physical[i]) {
          ok = false;
          why << "mode at " << format_number(md.freq_hz, 4) << " Hz (ζ "
              << format_number(md.damping, 2)
              << ") lies outside the allowed range of frequency or damping";
        } else if (!c.stable[i]) {
          ok = false;
          why << "mode at " << format_number(md.freq_hz, 4) << " Hz is not found again at order "
              << k + 1;
        }
      }
      if (ok)
        why << "χ² ratio " << format_number(c.cost_ratio, 3) << ", all modes in range and stable";
    }
    c.accepted = ok && open;
    if (!open && ok) why << " (not reached: a lower order was rejected)";
    c.verdict = why.str();
    if (c.accepted) res.chosen_modes = k;
    if (!ok) open = false;
  }
  std::ostringstream d;
  d << res.chosen_modes << " mode" << (res.chosen_modes == 1 ? "" : "s");
  if (res.chosen_modes > 0) {
    d << " (";
    const auto& modes = res.table[static_cast<size_t>(res.chosen_modes)].modes;
    for (size_t i = 0; i < modes.size(); ++i)
      d << (i ? ", " : "") << format_number(modes[i].freq_hz, 5) << " Hz";
    d << ")";
  }
  const Index next = res.chosen_modes + 1;
  if (next < static_cast<Index>(res.table.size()))
    d << "; order " << next << " rejected: " << res.table[static_cast<size_t>(next)].verdict;
  res.decision = d.str();
}

}  // namespace

void OrderSearchOptions::validate() const {
  POISE_THROW_UNLESS(
      max_modes >= 0 && max_modes <= 30,
      "OrderSearchOptions.max_modes: expected 0 … 30, got " + std::to_string(max_modes));
  POISE_THROW_UNLESS(max_cost_ratio > 0.0 && max_cost_ratio < 1.0,
                     "OrderSearchOptions.max_cost_ratio: expected in (0, 1), got " +
                         format_number(max_cost_ratio));
  POISE_THROW_UNLESS(max_damping > 0.0, "OrderSearchOptions.max_damping: expected > 0, got " +
                                            format_number(max_damping));
  POISE_THROW_UNLESS(
      band_margin >= 0.0 && band_margin < 0.5,
      "OrderSearchOptions.band_margin: expected in [0, 0.5), got " + format_number(band_margin));
  POISE_THROW_UNLESS(max_extrapolation >= 1.0,
                     "OrderSearchOptions.max_extrapolation: expected ≥ 1, got " +
                         format_number(max_extrapolation));
  POISE_THROW_UNLESS(min_damping > 0.0 && min_damping < max_damping,
                     "OrderSearchOptions.min_damping: expected in (0, max_damping), got " +
                         format_number(min_damping));
  POISE_THROW_UNLESS(freq_tolerance > 0.0 && damping_tolerance > 0.0,
                     "OrderSearchOptions: freq_tolerance and damping_tolerance must be > 0");
  fit.validate();
}

double normalized_fit_cost(const FrfEstimate& est, const StandardPlant& model,
                           const FitOptions& options, double* fraction_within_bound) {
  const FrfData& frf = est.frf;
  const bool zoh = options.sampled_zoh && est.fs_hz > 0.0;
  const StateSpace sys = zoh ? c2d(model.system(), 1.0 / est.fs_hz) : model.system();
  Vector f;
  std::vector<Index> lines;
  for (Index k = 0; k < frf.num_frequencies(); ++k)
    if (in_band(frf.freq_hz()(k), options)) lines.push_back(k);
  POISE_THROW_UNLESS(!lines.empty(), "normalized_fit_cost: no FRF line in the fitted band");
  f.resize(static_cast<Index>(lines.size()));
  for (size_t i = 0; i < lines.size(); ++i) f(static_cast<Index>(i)) = frf.freq_hz()(lines[i]);
  const FrfData P = frequency_response(sys, f);
  POISE_THROW_UNLESS(P.num_outputs() == frf.num_outputs() && P.num_inputs() == frf.num_inputs(),
                     "normalized_fit_cost: the model's size differs from the FRF's");
  double chi2 = 0.0, within = 0.0, count = 0.0;
  for (size_t i = 0; i < lines.size(); ++i) {
    const Index k = lines[i];
    const CMatrix e = frf.at(k) - P.at(static_cast<Index>(i));
    const Matrix den = frf.has_covariance() ? frf.variance(k) : frf.at(k).cwiseAbs2().eval();
    const Matrix bound = frf.has_covariance() ? est.bound(k) : Matrix();
    for (Index j = 0; j < e.cols(); ++j)
      for (Index r = 0; r < e.rows(); ++r) {
        const double e2 = std::norm(e(r, j));
        chi2 += den(r, j) > 0.0 ? e2 / den(r, j) : 0.0;
        if (bound.size()) within += std::sqrt(e2) <= bound(r, j) ? 1.0 : 0.0;
        count += 1.0;
      }
  }
  if (fraction_within_bound) *fraction_within_bound = count > 0.0 ? within / count : 0.0;
  return chi2;
}

OrderSearchResult select_model_order(const FrfEstimate& frf, const OrderSearchOptions& options) {
  options.validate();
  OrderSearchResult res;
  fitted_band(frf, options.fit, res.band_hz);
  POISE_THROW_UNLESS(res.band_hz[1] > 0.0, "select_model_order: no FRF line in the fitted band");
  fit_orders(frf, options, res);
  score_orders(frf, options, res);
  decide(options, res);
  std::ostringstream rule;
  rule << "order k kept when χ²(k)/χ²(k−1) ≤ " << options.max_cost_ratio << ", every mode in "
       << format_number(res.band_hz[0] * (1 + options.band_margin), 4) << "–"
       << format_number(res.band_hz[1] * options.max_extrapolation, 4) << " Hz with "
       << options.min_damping << " ≤ ζ ≤ " << options.max_damping
       << ", and found again at order k+1 within " << options.freq_tolerance * 100
       << " % (frequency) and " << options.damping_tolerance * 100 << " % (damping); orders 0…"
       << options.max_modes;
  res.rule = rule.str();
  return res;
}

}  // namespace poise
