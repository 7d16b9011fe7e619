// The documents of the moving validation (see moving_output.h).
#include "poise/io/moving_output.h"

#include "json_util.h"
#include "poise/core/error.h"

namespace poise {

using io_detail::decimated;
using io_detail::point_json;
using io_detail::to_json;
using nlohmann::json;

MovingDocuments moving_documents(const std::vector<NamedMovingValidation>& runs,
                                 const PositionModel& m, const ScheduledObserverDesign& s) {
  POISE_THROW_UNLESS(!runs.empty() && !s.designs.empty(),
                     "moving documents: expected at least one run and one design");
  MovingDocuments out;
  const ObserverDesign& d0 = s.designs.front();
  const double hx = s.nx() > 1 ? (s.grid_x(s.nx() - 1) - s.grid_x(0)) / double(s.nx() - 1) : 0.0;
  const double hy =
      s.ny_grid() > 1 ? (s.grid_y(s.ny_grid() - 1) - s.grid_y(0)) / double(s.ny_grid() - 1) : 0.0;
  json records = json::object();
  for (const NamedMovingValidation& r : runs) {
    json e;
    for (const ScanMetrics& x : r.result.metrics)
      e[x.name] = {{"rms_ez", x.rms_ez}, {"max_abs_ma", x.max_abs_ma}};
    e["samples"] = r.record.num_samples();
    e["duration_s"] = r.result.duration_s;
    e["switches"] = r.result.estimates.switches;
    e["transient_s"] = static_cast<double>(r.result.transient) / r.record.fs_hz;
    records[r.name] = e;
  }
  json ident = json::array();
  for (Index k = 0; k < m.positions().rows(); ++k)
    ident.push_back(point_json(m.positions()(k, 0), m.positions()(k, 1)));
  const json observer = {{"r", d0.tuning.r},
                         {"states", d0.num_states()},
                         {"schedule_grid", json::array({s.nx(), s.ny_grid()})},
                         {"schedule_spacing_m", json::array({hx, hy})},
                         {"designs", s.designs.size()}};
  out.summary["moving"] = {{"records", records},
                           {"observer", observer},
                           {"model",
                            {{"rigid_rank", m.rigid_rank()},
                             {"flexible_modes", m.num_flexible()},
                             {"freq_hz", to_json(m.freq_hz())},
                             {"damping", to_json(m.damping())},
                             {"degree", json::array({m.degree_x(), m.degree_y()})}}}};

  // The report: the moving section of the first record.
  const NamedMovingValidation& r = runs.front();
  const Index max_points = 4000, N = r.record.num_samples();
  const double fs = r.record.fs_hz;
  Vector t(N);
  for (Index k = 0; k < N; ++k) t(k) = static_cast<double>(k) / fs;
  const Vector z = r.record.z.col(0);
  const MovingEstimates& est = r.result.estimates;
  json metrics;
  for (const ScanMetrics& x : r.result.metrics)
    metrics[x.name] = {{"rms_ez", x.rms_ez}, {"max_abs_ma", x.max_abs_ma}};
  out.data["title"] = "poise validate: a moving point of interest (" + r.name + ")";
  out.data["kind"] = "scan";
  out.data["source"] = "recorded";
  out.data["moving"] = {{"path",
                         {{"x", decimated(r.record.positions.col(0), max_points)},
                          {"y", decimated(r.record.positions.col(1), max_points)}}},
                        {"identified", ident},
                        {"holdout", json::array()},
                        {"t", decimated(t, max_points)},
                        {"ez",
                         {{"rb", decimated(z - est.rb, max_points)},
                          {"fixed", decimated(z - est.fixed, max_points)},
                          {"scheduled", decimated(z - est.scheduled, max_points)}}},
                        {"transient_s", static_cast<double>(r.result.transient) / fs},
                        {"duration_s", r.result.duration_s},
                        {"switches", est.switches},
                        {"schedule_grid", json::array({s.nx(), s.ny_grid()})},
                        {"modes_hz", to_json(m.freq_hz())},
                        {"record", r.name}};
  out.data["metrics"] = {{"scan", metrics}};
  out.data["settings"] = {{"observer", observer}};
  return out;
}

}  // namespace poise
