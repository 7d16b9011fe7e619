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
  std::vector<std::pair<std::array<double, 2>, std::vector<const NamedRecord*>>> groups;
  std::vector<const NamedRecord*> moving;
  for (const NamedRecord& nr : records) {
    const TimeRecord& r = nr.record;
    if (r.positions.size() > 0) {
      moving.push_back(&nr);
      continue;
    }
    POISE_THROW_UNLESS(r.position.has_value(),
                       nr.name +
                           ": the record has no `position` (x, y of the identification "
                           "actuator and sensor) and is not a moving record; records from "
                           "several positions need one on every record (docs/formats.md)");
    auto it = std::find_if(groups.begin(), groups.end(),
                           [&](const auto& g) { return g.first == *r.position; });
    if (it == groups.end()) {
      groups.push_back({*r.position, {}});
      it = groups.end() - 1;
    }
    it->second.push_back(&nr);
  }
  POISE_THROW_UNLESS(groups.size() >= 2,
                     "auto: the records are at " + std::to_string(groups.size()) +
                         " position(s); a position-dependent model needs two or more");
  say("estimating the FRF at " + std::to_string(groups.size()) + " positions");
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  for (const auto& [p, recs] : groups) {
    std::vector<TimeRecord> rs;
    std::vector<std::string> names;
    for (const NamedRecord* nr : recs) {
      rs.push_back(nr->record);
      names.push_back(nr->name);
    }
    res.frfs.push_back({p[0], p[1], estimate_frf(rs, o.base.frf)});
    res.frf_names.push_back(std::move(names));
    x0 = std::min(x0, p[0]), x1 = std::max(x1, p[0]), y0 = std::min(y0, p[1]),
    y1 = std::max(y1, p[1]);
  }
  // 2. The chain at the position nearest to the centre.
  const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
  size_t best = 0;
  for (size_t i = 1; i < groups.size(); ++i)
    if (std::hypot(groups[i].first[0] - cx, groups[i].first[1] - cy) <
        std::hypot(groups[best].first[0] - cx, groups[best].first[1] - cy))
      best = i;
  res.centre_position = groups[best].first;
  for (const NamedRecord* nr : groups[best].second) res.centre_records.push_back(*nr);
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
