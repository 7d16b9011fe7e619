// poise auto on records from several positions (poise/pipeline/auto_positions.h).
#include "poise/pipeline/auto_positions.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "poise/core/error.h"
#include "poise/core/format.h"

namespace poise {

void AutoPositionsOptions::validate() const {
  base.validate();
  POISE_THROW_UNLESS(
      std::isfinite(schedule_spacing_m) && schedule_spacing_m > 0,
      "auto: schedule_spacing_m must be > 0, got " + format_number(schedule_spacing_m));
  POISE_THROW_UNLESS(moving.transient_s >= 0 && moving.window_s > 0,
                     "auto: the moving records' transient must be ≥ 0 and the window > 0");
}

std::vector<PositionGroup> group_by_position(const std::vector<const NamedRecord*>& records,
                                             const std::string& what) {
  std::vector<PositionGroup> groups;
  for (const NamedRecord* nr : records) {
    POISE_THROW_UNLESS(nr->record.position.has_value(),
                       nr->name +
                           ": the record has no `position` (x, y of the identification actuator "
                           "and sensor; docs/formats.md)" +
                           what);
    const std::array<double, 2>& p = *nr->record.position;
    auto it = std::find_if(groups.begin(), groups.end(),
                           [&](const PositionGroup& g) { return g.position == p; });
    if (it == groups.end()) {
      groups.push_back({p, {}});
      it = groups.end() - 1;
    }
    it->records.push_back(nr);
  }
  return groups;
}

PositionFrfs estimate_position_frfs(const std::vector<PositionGroup>& groups,
                                    const FrfOptions& frf) {
  PositionFrfs out;
  for (const PositionGroup& g : groups) {
    std::vector<TimeRecord> rs;
    std::vector<std::string> names;
    for (const NamedRecord* nr : g.records) {
      rs.push_back(nr->record);
      names.push_back(nr->name);
    }
    out.frfs.push_back({g.position[0], g.position[1], estimate_frf(rs, frf)});
    out.names.push_back(std::move(names));
  }
  return out;
}

bool records_at_several_positions(const std::vector<NamedRecord>& records) {
  std::vector<std::array<double, 2>> seen;
  for (const NamedRecord& nr : records)
    if (nr.record.position &&
        std::find(seen.begin(), seen.end(), *nr.record.position) == seen.end())
      seen.push_back(*nr.record.position);
  return seen.size() >= 2;
}

AutoPositionsResult run_auto_positions(const std::vector<NamedRecord>& records,
                                       const AutoPositionsOptions& o,
                                       const std::function<void(const std::string&)>& progress) {
  o.validate();
  const auto say = [&](const std::string& s) {
    if (progress) progress(s);
  };
  AutoPositionsResult res;
  // 1. The records by position, one FRF each.
  std::vector<const NamedRecord*> placed, moving;
  for (const NamedRecord& nr : records)
    (nr.record.positions.size() > 0 ? moving : placed).push_back(&nr);
  const std::vector<PositionGroup> groups = group_by_position(
      placed,
      " and is not a moving record; records from several positions need one on every "
      "record");
  POISE_THROW_UNLESS(groups.size() >= 2,
                     "auto: the records are at " + std::to_string(groups.size()) +
                         " position(s); a position-dependent model needs two or more");
  say("estimating the FRF at " + std::to_string(groups.size()) + " positions");
  PositionFrfs pf_set = estimate_position_frfs(groups, o.base.frf);
  res.frfs = std::move(pf_set.frfs);
  res.frf_names = std::move(pf_set.names);
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  for (const PositionFrf& f : res.frfs) {
    x0 = std::min(x0, f.x_m), x1 = std::max(x1, f.x_m);
    y0 = std::min(y0, f.y_m), y1 = std::max(y1, f.y_m);
  }
  // 2. The chain at the position nearest to the centre.
  const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
  const auto dist = [&](const PositionFrf& f) { return std::hypot(f.x_m - cx, f.y_m - cy); };
  size_t best = 0;
  for (size_t i = 1; i < res.frfs.size(); ++i)
    if (dist(res.frfs[i]) < dist(res.frfs[best])) best = i;
  res.centre_position = {res.frfs[best].x_m, res.frfs[best].y_m};
  for (const NamedRecord* nr : groups[best].records) res.centre_records.push_back(*nr);
  say("the measured-data chain at (" + format_number(res.centre_position[0]) + ", " +
      format_number(res.centre_position[1]) + ") m, the position nearest to the centre");
  res.centre = run_auto(res.centre_records, o.base, progress);
  const AutoResult& ar = res.centre;
  POISE_THROW_UNLESS(!ar.identification_only,
                     "auto: the centre's records give no observer (" +
                         (ar.skipped.empty() ? std::string("identification only") : ar.skipped[0]) +
                         ")");
  // 3. The position-dependent model.
  say("choosing the modes at every position and fitting one model with shared poles");
  OrderSearchOptions so = o.base.order;
  so.fit.rigid_rank = ar.order.rigid_rank;
  res.order = choose_position_modes(res.frfs, so, &ar.order);
  PositionFitOptions pf;
  pf.fit = o.base.order.fit;
  pf.fit.rigid_rank = ar.order.rigid_rank;
  pf.fit.num_modes = res.order.freq_hz.size();
  pf.fit.initial_freq_hz = res.order.freq_hz;
  pf.fit.f_min_hz = ar.order.band_hz[0];
  pf.fit.f_max_hz = ar.order.band_hz[1];
  res.model = fit_position_model(res.frfs, pf);
  if (res.model.shared_fit().status == FitStatus::kFailed)
    throw ComputationError("auto: the shared fit failed: " + res.model.shared_fit().message);
  // 4. The observers with the centre's P2 tuning.
  say("designing the fixed and the scheduled observers");
  const ObserverDesign& p2 = ar.observer_p2;
  res.schedule =
      design_position_schedule(res.model, o.schedule_spacing_m, p2.disturbance, p2.tuning, p2.ts);
  const std::array<double, 2> c = schedule_centre(res.schedule);
  res.fixed = observer(res.model.plant_at(c[0], c[1]), p2.disturbance, p2.tuning, p2.ts);
  // 5. The moving records.
  for (const NamedRecord* nr : moving) {
    say("running the estimators along " + nr->name);
    try {
      res.moving.emplace_back(
          nr->name, validate_moving(res.model, res.fixed, res.schedule, nr->record, o.moving));
    } catch (const InvalidArgument& e) {
      throw InvalidArgument(nr->name + ": " + e.what());
    }
  }
  return res;
}

}  // namespace poise
