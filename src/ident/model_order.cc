// The rigid-body rank and the number of flexible modes chosen from the data: the stabilization
// diagram proposes the modes, χ² comparisons choose the rank, the structured fit refines them
// together (include/poise/ident/model_order.h).
#include "poise/ident/model_order.h"

#include <algorithm>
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

// The candidate modes: the diagram's mode clusters (or, with a fixed order, the longest chains,
// modes first), as start values (frequency, damping).
std::vector<FittedMode> candidates(const StabilizationDiagram& sd, const OrderSearchOptions& o) {
  std::vector<Index> pick;
  if (!o.num_modes) {
    pick = sd.modes;
    if (o.max_modes > 0 && static_cast<Index>(pick.size()) > o.max_modes) {
      std::stable_sort(pick.begin(), pick.end(), [&](Index a, Index b) {
        return sd.clusters[static_cast<size_t>(a)].size > sd.clusters[static_cast<size_t>(b)].size;
      });
      pick.resize(static_cast<size_t>(o.max_modes));
    }
  } else {
    std::vector<Index> all(sd.clusters.size());
    for (size_t i = 0; i < all.size(); ++i) all[i] = static_cast<Index>(i);
    std::stable_sort(all.begin(), all.end(), [&](Index a, Index b) {
      const PoleCluster &ca = sd.clusters[static_cast<size_t>(a)],
                        &cb = sd.clusters[static_cast<size_t>(b)];
      if (ca.mode != cb.mode) return ca.mode;
      return ca.size > cb.size;
    });
    for (Index c : all)
      if (static_cast<Index>(pick.size()) < *o.num_modes) pick.push_back(c);
  }
  std::vector<FittedMode> out;
  for (Index c : pick) {
    FittedMode m;
    m.freq_hz = sd.clusters[static_cast<size_t>(c)].freq_hz;
    m.damping = sd.clusters[static_cast<size_t>(c)].damping;
    out.push_back(m);
  }
  std::sort(out.begin(), out.end(),
            [](const FittedMode& a, const FittedMode& b) { return a.freq_hz < b.freq_hz; });
  return out;
}

// Step 2: the rigid-body rank by χ² of the linear fits at the candidate poles.
Index choose_rank(const FrfEstimate& frf, const OrderSearchOptions& o,
                  const std::vector<FittedMode>& cand, OrderSearchResult& res) {
  if (o.fit.rigid_rank) {
    res.rank_decision = "rank " + std::to_string(*o.fit.rigid_rank) + " given";
    return *o.fit.rigid_rank;
  }
  const Index rmax = std::min(frf.frf.num_outputs(), frf.frf.num_inputs());
  FitOptions fo = o.fit;
  fo.reweight_passes = 0;
  // The rigid body dominates below the first mode: score there when the band holds enough lines
  // below half the first candidate's frequency (at least 5 and a tenth of the band), else over
  // the whole band. The modes' misfit elsewhere then does not dilute the rank's gain.
  if (!cand.empty()) {
    const double f_cut = 0.5 * cand.front().freq_hz;
    Index below = 0, all = 0;
    for (Index k = 0; k < frf.frf.num_frequencies(); ++k) {
      const double f = frf.frf.freq_hz()(k);
      if (f <= 0.0 || (fo.f_min_hz > 0.0 && f < fo.f_min_hz) ||
          (fo.f_max_hz > 0.0 && f > fo.f_max_hz))
        continue;
      ++all;
      below += f <= f_cut ? 1 : 0;
    }
    if (below >= std::max<Index>(5, all / 10)) fo.f_max_hz = f_cut;
  }
  std::ostringstream why;
  why << "χ² of the linear fits at the " << cand.size() << " candidate poles"
      << (fo.f_max_hz > 0.0 && fo.f_max_hz != o.fit.f_max_hz
              ? " on the lines up to " + format_number(fo.f_max_hz, 4) + " Hz (half the first mode)"
              : std::string())
      << ":";
  for (Index r = 0; r <= rmax; ++r) {
    fo.rigid_rank = r;
    RankScore sc;
    sc.rank = r;
    try {
      sc.normalized_cost = normalized_fit_cost(frf, fit_at_poles(frf, fo, cand).model, fo);
    } catch (const std::exception&) {
      sc.normalized_cost = INFINITY;
    }
    if (r > 0) {
      const double prev = res.rank_scores.back().normalized_cost;
      sc.cost_ratio = prev > 0.0 ? sc.normalized_cost / prev : 1.0;
    }
    why << " r = " << r << " " << format_number(sc.normalized_cost, 3);
    res.rank_scores.push_back(sc);
  }
  // The smallest r beyond which no higher rank reaches max_cost_ratio·χ²(r).
  Index rank = rmax;
  for (Index r = 0; r <= rmax; ++r) {
    bool beaten = false;
    for (Index q = r + 1; q <= rmax; ++q)
      beaten |= res.rank_scores[static_cast<size_t>(q)].normalized_cost <=
                o.max_cost_ratio * res.rank_scores[static_cast<size_t>(r)].normalized_cost;
    if (!beaten) {
      rank = r;
      break;
    }
  }
  for (RankScore& sc : res.rank_scores) sc.accepted = sc.rank == rank;
  res.rank_decision = "rank " + std::to_string(rank) + ": " + why.str() +
                      "; the smallest r that no higher rank beats by χ²(r')/χ²(r) ≤ " +
                      format_number(o.max_cost_ratio);
  return rank;
}

bool physical(const FittedMode& m, const StabilizationDiagram& sd, const StabilizationOptions& o,
              double fs_hz) {
  return m.freq_hz >= sd.allowed_hz[0] && m.freq_hz <= sd.allowed_hz[1] &&
         (fs_hz <= 0.0 || m.freq_hz < 0.5 * fs_hz) && m.damping >= o.min_damping &&
         m.damping <= o.max_damping && std::isfinite(m.freq_hz);
}

// The spacing of the FRF's lines around @p f_hz (the larger of the gaps to its neighbours).
double line_spacing(const FrfEstimate& frf, double f_hz) {
  const Vector& f = frf.frf.freq_hz();
  const Index K = f.size();
  if (K < 2) return INFINITY;
  const Index k = static_cast<Index>(std::lower_bound(f.data(), f.data() + K, f_hz) - f.data());
  const Index hi = std::clamp<Index>(k, 1, K - 1);
  double gap = f(hi) - f(hi - 1);
  if (hi + 1 < K) gap = std::max(gap, f(hi + 1) - f(hi));
  return gap;
}

// The damping of the diagram's mode cluster within the linking tolerance of @p m's frequency
// (the nearest), or 0 when none is.
double on_diagram_mode(const FittedMode& m, const StabilizationDiagram& sd,
                       const StabilizationOptions& o) {
  double best = INFINITY, damping = 0.0;
  for (Index ci : sd.modes) {
    const PoleCluster& c = sd.clusters[static_cast<size_t>(ci)];
    const double d = std::abs(c.freq_hz - m.freq_hz);
    if (d <= o.freq_tolerance * m.freq_hz && d < best) best = d, damping = c.damping;
  }
  return damping;
}

// Step 3: the structured fit from the candidates; drops modes that leave the physical band or
// merge, and refits (at most three rounds).
FitResult refine(const FrfEstimate& frf, const OrderSearchOptions& o,
                 const StabilizationDiagram& sd, std::vector<FittedMode> cand, Index rank,
                 std::string& note) {
  FitOptions fo = o.fit;
  fo.rigid_rank = rank;
  for (int round = 0; round < 3; ++round) {
    const Index k = static_cast<Index>(cand.size());
    fo.num_modes = k;
    fo.initial_freq_hz.resize(k);
    fo.initial_damping.resize(k);
    for (Index i = 0; i < k; ++i) {
      fo.initial_freq_hz(i) = cand[static_cast<size_t>(i)].freq_hz;
      fo.initial_damping(i) = std::clamp(cand[static_cast<size_t>(i)].damping, 1e-5, 0.9);
    }
    FitResult fit;
    try {
      fit = fit_modal(frf, fo);
    } catch (const std::exception& e) {
      fit.report.status = FitStatus::kFailed;
      fit.report.message = e.what();
    }
    if (fit.report.status == FitStatus::kFailed) {
      note += (note.empty() ? "" : "; ") + std::string("the refinement failed (") +
              fit.report.message + "): the linear fit at the diagram's poles is used";
      return fit_at_poles(frf, fo, cand);
    }
    std::vector<FittedMode> keep;
    std::vector<bool> is_held;
    Index dropped = 0, held = 0;
    for (const FittedMode& m : fit.report.modes) {
      const bool merged = !keep.empty() && std::abs(m.freq_hz - keep.back().freq_hz) <=
                                               o.merge_tolerance * m.freq_hz;
      // A mode the refinement drove below the least damping, on a diagram mode: its frequency
      // is placed but its damping is below what the lines resolve (a half-power band narrower
      // than the line spacing). It is held at the diagram's damping rather than dropped.
      const double diagram_damping = on_diagram_mode(m, sd, o.diagram);
      if (!merged && m.damping < o.diagram.min_damping && diagram_damping > 0.0 &&
          2.0 * diagram_damping * m.freq_hz < line_spacing(frf, m.freq_hz)) {
        FittedMode h = m;
        h.damping = std::max(diagram_damping, o.diagram.min_damping);
        if (physical(h, sd, o.diagram, frf.fs_hz)) {
          ++held;
          note += (note.empty() ? "" : "; ") + std::string("held ") + format_number(m.freq_hz, 5) +
                  " Hz at the diagram's ζ " + format_number(h.damping, 2) + " (refined ζ " +
                  format_number(m.damping, 2) + ": below what the lines resolve)";
          keep.push_back(h);
          is_held.push_back(true);
          continue;
        }
      }
      if (!physical(m, sd, o.diagram, frf.fs_hz) || merged) {
        ++dropped;
        note += (note.empty() ? "" : "; ") + std::string("dropped ") + format_number(m.freq_hz, 5) +
                " Hz (ζ " + format_number(m.damping, 2) + ")" +
                (merged ? ": merged with its neighbour" : ": left the physical band");
        continue;
      }
      keep.push_back(m);
      is_held.push_back(false);
    }
    if (dropped == 0 && held == 0) return fit;
    // A held mode must earn its place: the linear fit at the poles with it against without it,
    // kept when χ² falls to max_cost_ratio or below (a spurious chain that the refinement
    // damped away does not; the unresolved peak of a real resonance does).
    for (size_t i = 0; held > 0 && i < keep.size();) {
      if (!is_held[i]) {
        ++i;
        continue;
      }
      std::vector<FittedMode> without = keep;
      without.erase(without.begin() + static_cast<std::ptrdiff_t>(i));
      double with_cost = INFINITY, without_cost = 0.0;
      try {
        FitOptions a = fo, b = fo;
        a.num_modes = static_cast<Index>(keep.size());
        b.num_modes = static_cast<Index>(without.size());
        with_cost = normalized_fit_cost(frf, fit_at_poles(frf, a, keep).model, a);
        without_cost = normalized_fit_cost(frf, fit_at_poles(frf, b, without).model, b);
      } catch (const std::exception&) {
      }
      if (with_cost <= o.max_cost_ratio * without_cost) {
        ++i;
        continue;
      }
      note += (note.empty() ? "" : "; ") + std::string("dropped the held ") +
              format_number(keep[i].freq_hz, 5) + " Hz: χ² " + format_number(with_cost, 3) +
              " with it against " + format_number(without_cost, 3) + " without";
      keep.erase(keep.begin() + static_cast<std::ptrdiff_t>(i));
      is_held.erase(is_held.begin() + static_cast<std::ptrdiff_t>(i));
      --held;
      ++dropped;
    }
    if (dropped == 0) {
      fo.num_modes = static_cast<Index>(keep.size());
      return fit_at_poles(frf, fo, keep);
    }
    if (keep.empty()) {
      note += (note.empty() ? "" : "; ") +
              std::string("no refined mode stayed physical: the linear fit at the diagram's poles");
      fo.num_modes = static_cast<Index>(cand.size());
      return fit_at_poles(frf, fo, cand);
    }
    cand = keep;
  }
  fo.num_modes = static_cast<Index>(cand.size());
  return fit_at_poles(frf, fo, cand);
}

// Step 3b: a mode above the band that the diagram cannot see. A resonance above the highest line
// shows only as a quasi-static tail 1/(f_i² − f²), which the compliance D cannot follow while
// f_i is near the band, but whose damping the lines do not determine, so its poles do not form
// a chain. Tried on a grid of frequencies in (f_L, allowed_hi] at fixed poles (linear fits);
// the best is refined with the others and kept when it lowers χ² by at least max_cost_ratio
// and stays physical. At most two such modes.
FitResult tail_modes(const FrfEstimate& frf, const OrderSearchOptions& o,
                     const StabilizationDiagram& sd, FitResult fit, Index rank, std::string& note) {
  const double fL = sd.band_hz[1], hi = sd.allowed_hz[1];
  if (!(hi > 1.02 * fL)) return fit;
  FitOptions fo = o.fit;
  fo.rigid_rank = rank;
  fo.reweight_passes = 0;
  for (int round = 0; round < 2; ++round) {
    const std::vector<FittedMode> base = fit.report.modes;
    double base_cost = INFINITY;
    try {
      base_cost = normalized_fit_cost(frf, fit.model, o.fit);
    } catch (const std::exception&) {
      return fit;
    }
    double best = INFINITY;
    FittedMode best_mode;
    const int n = 12;
    for (int i = 0; i < n; ++i) {
      FittedMode t;
      t.freq_hz = 1.02 * fL * std::pow(hi / (1.02 * fL), static_cast<double>(i) / (n - 1));
      t.damping = 0.01;
      bool clash = false;
      for (const FittedMode& m : base) clash |= std::abs(m.freq_hz - t.freq_hz) < 0.02 * t.freq_hz;
      if (clash) continue;
      std::vector<FittedMode> c = base;
      c.push_back(t);
      try {
        const double cost = normalized_fit_cost(frf, fit_at_poles(frf, fo, c).model, fo);
        if (cost < best) best = cost, best_mode = t;
      } catch (const std::exception&) {
      }
    }
    if (!(best <= o.max_cost_ratio * base_cost)) return fit;
    std::vector<FittedMode> c = base;
    c.push_back(best_mode);
    std::sort(c.begin(), c.end(),
              [](const FittedMode& a, const FittedMode& b) { return a.freq_hz < b.freq_hz; });
    std::string sub;
    FitResult next = refine(frf, o, sd, c, rank, sub);
    double next_cost = INFINITY;
    try {
      next_cost = normalized_fit_cost(frf, next.model, o.fit);
    } catch (const std::exception&) {
    }
    if (!(next_cost <= o.max_cost_ratio * base_cost) || next.report.modes.size() != c.size())
      return fit;
    note += (note.empty() ? "" : "; ") + std::string("a mode above the band at ") +
            format_number(best_mode.freq_hz, 4) + " Hz (start) lowered χ² by " +
            format_number(next_cost / base_cost, 3);
    fit = std::move(next);
  }
  return fit;
}

// A row of the table.
OrderCandidate row(const FrfEstimate& frf, const OrderSearchOptions& o,
                   const StabilizationDiagram& sd, const FitResult& fit) {
  OrderCandidate c;
  c.num_modes = static_cast<Index>(fit.report.modes.size());
  c.status = fit.report.status;
  c.modes = fit.report.modes;
  c.normalized_cost = INFINITY;
  try {
    c.normalized_cost = normalized_fit_cost(frf, fit.model, o.fit, &c.fraction_within_bound);
  } catch (const InvalidArgument&) {
    c.status = FitStatus::kFailed;
  }
  for (const FittedMode& m : c.modes) {
    c.physical.push_back(physical(m, sd, o.diagram, frf.fs_hz));
    bool on = false;
    for (Index ci : sd.modes)
      on |= std::abs(sd.clusters[static_cast<size_t>(ci)].freq_hz - m.freq_hz) <=
            o.diagram.freq_tolerance * m.freq_hz;
    c.stable.push_back(on);
  }
  return c;
}

}  // namespace

void OrderSearchOptions::validate() const {
  POISE_THROW_UNLESS(
      max_modes >= 0,
      "OrderSearchOptions.max_modes: expected ≥ 0 (0: no limit), got " + std::to_string(max_modes));
  POISE_THROW_UNLESS(
      !num_modes || *num_modes >= 0,
      "OrderSearchOptions.num_modes: expected ≥ 0, got " + std::to_string(num_modes.value_or(0)));
  POISE_THROW_UNLESS(max_cost_ratio > 0.0 && max_cost_ratio < 1.0,
                     "OrderSearchOptions.max_cost_ratio: expected in (0, 1), got " +
                         format_number(max_cost_ratio));
  POISE_THROW_UNLESS(merge_tolerance >= 0.0 && merge_tolerance < 0.1,
                     "OrderSearchOptions.merge_tolerance: expected in [0, 0.1), got " +
                         format_number(merge_tolerance));
  diagram.validate();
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
  // 1. The diagram and the candidates.
  StabilizationOptions dopt = options.diagram;
  dopt.f_min_hz = options.fit.f_min_hz;
  dopt.f_max_hz = options.fit.f_max_hz;
  res.diagram = stabilization_diagram(frf, dopt);
  OrderSearchOptions o = options;
  o.diagram = dopt;
  const std::vector<FittedMode> cand = candidates(res.diagram, o);
  // 2. The rank.
  res.rigid_rank = choose_rank(frf, o, cand, res);
  // 3. P1 and the structured fit.
  FitOptions f1 = o.fit;
  f1.rigid_rank = res.rigid_rank;
  f1.num_modes = 0;
  f1.initial_freq_hz.resize(0);
  f1.initial_damping.resize(0);
  res.fits.push_back(fit_rigid_compliance(frf, f1));
  std::string note;
  const bool want = o.num_modes ? *o.num_modes > 0 : !cand.empty();
  if (want) {
    if (o.num_modes && static_cast<Index>(cand.size()) < *o.num_modes) {
      // Not enough chains for the fixed order: fit_modal's own grid search.
      FitOptions fo = f1;
      fo.num_modes = *o.num_modes;
      res.fits.push_back(fit_modal(frf, fo));
      note = "the diagram holds fewer chains than the " + std::to_string(*o.num_modes) +
             " modes asked: start values from the grid search";
    } else {
      res.fits.push_back(refine(frf, o, res.diagram, cand, res.rigid_rank, note));
    }
  }
  if (!o.num_modes &&
      (o.max_modes == 0 || res.chosen().report.modes.size() < static_cast<size_t>(o.max_modes))) {
    FitResult t = tail_modes(frf, o, res.diagram, res.chosen(), res.rigid_rank, note);
    if (t.report.modes.size() > res.chosen().report.modes.size()) {
      if (res.fits.size() == 1)
        res.fits.push_back(std::move(t));
      else
        res.fits.back() = std::move(t);
    }
  }
  res.chosen_modes = static_cast<Index>(res.chosen().report.modes.size());
  // 3c. The other basis (ZOH against continuous): the linear fits in both at the diagram's
  // poles, which no basis chose (the refined poles would favour the basis they were refined
  // in); when the other's χ² is below max_cost_ratio of the chosen one's, the fit says so.
  if (frf.fs_hz > 0.0 && !cand.empty()) {
    FitOptions same = o.fit;
    same.rigid_rank = res.rigid_rank;
    same.num_modes = static_cast<Index>(cand.size());
    same.reweight_passes = 0;
    FitOptions other = same;
    other.sampled_zoh = !same.sampled_zoh;
    try {
      const double here = normalized_fit_cost(frf, fit_at_poles(frf, same, cand).model, same);
      const double there = normalized_fit_cost(frf, fit_at_poles(frf, other, cand).model, other);
      if (there < o.max_cost_ratio * here) {
        const char* name = other.sampled_zoh ? "the ZOH equivalent (inputs held by a controller)"
                                             : "continuous (measured inputs)";
        res.fits.back().report.warnings.push_back(
            std::string("the other basis, ") + name +
            ", fits decisively better at the diagram's poles: χ² " + format_number(there, 3) +
            " against " + format_number(here, 3) + "; check the records' input_kind");
      }
    } catch (const std::exception&) {
    }
  }
  // 4. The table.
  for (const FitResult& f : res.fits) res.table.push_back(row(frf, o, res.diagram, f));
  res.table.front().verdict = "P1: rigid body + compliance";
  if (res.table.size() > 1) {
    OrderCandidate& c = res.table.back();
    c.cost_ratio = c.normalized_cost / res.table.front().normalized_cost;
    c.verdict = "the diagram's " + std::to_string(cand.size()) + " modes refined together" +
                (note.empty() ? "" : " (" + note + ")");
  }
  res.table.back().accepted = true;
  std::ostringstream d;
  d << res.chosen_modes << " mode" << (res.chosen_modes == 1 ? "" : "s");
  if (res.chosen_modes > 0) {
    d << " (";
    const auto& modes = res.chosen().report.modes;
    for (size_t i = 0; i < modes.size(); ++i)
      d << (i ? ", " : "") << format_number(modes[i].freq_hz, 5) << " Hz";
    d << ")";
  }
  d << (o.num_modes ? " (the order given)" : " from the stabilization diagram") << ", "
    << res.diagram.modes.size() << " mode cluster" << (res.diagram.modes.size() == 1 ? "" : "s")
    << " of ≥ " << res.diagram.min_cluster_size << " poles; " << res.rank_decision;
  if (!note.empty()) d << "; " << note;
  res.decision = d.str();
  res.rule = res.diagram.rule + "; the rank: the smallest r no higher rank beats by a χ² ratio ≤ " +
             format_number(o.max_cost_ratio) + " at the diagram's poles";
  return res;
}

}  // namespace poise
