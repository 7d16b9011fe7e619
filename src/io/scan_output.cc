// summary.json and data.json of `poise scan` (see scan_output.h).
#include "poise/io/scan_output.h"

#include <cmath>

#include "json_util.h"

namespace poise {

using nlohmann::json;
using namespace io_detail;

namespace {

json stage_section(const ScanResult& r) {
  const StageConfig& c = r.options.base.stage;
  const Stage& stage = *r.stage;
  json acts = json::array(), sens = json::array();
  for (auto p : c.actuators) acts.push_back(point_json(p.x_m, p.y_m));
  for (auto p : c.sensors) sens.push_back(point_json(p.x_m, p.y_m));
  return {{"fs_hz", c.fs_hz},
          {"modes_hz", to_json(stage.modes_hz())},
          {"rigid_modes", stage.num_rigid_modes()},
          {"mass_kg", stage.mass_kg()},
          {"plate",
           {{"length_x_m", c.length_x_m},
            {"length_y_m", c.length_y_m},
            {"thickness_m", c.thickness_m}}},
          {"actuators", acts},
          {"sensors", sens}};
}

}  // namespace

ScanOutput scan_documents(const ScanResult& r) {
  ScanOutput out;
  json& S = out.summary;
  json& D = out.data;
  const ScanOptions& o = r.options;
  const PositionModel& m = r.model;
  json ident = json::array(), hold = json::array();
  for (const PositionFrf& p : r.identified) ident.push_back(point_json(p.x_m, p.y_m));
  for (const PositionFrf& p : r.holdout) hold.push_back(point_json(p.x_m, p.y_m));
  json scan = {{"speed_m_s", o.path.speed_m_s},
               {"duration_s", r.duration_s},
               {"samples", r.positions.rows()},
               {"switches", r.switches}};
  json metrics;
  for (const ScanMetrics& e : r.metrics) {
    scan[e.name] = {{"rms_ez", e.rms_ez}, {"max_abs_ma", e.max_abs_ma}};
    metrics[e.name] = {{"rms_ez", e.rms_ez}, {"max_abs_ma", e.max_abs_ma}};
  }
  // The band above 1–50 Hz up to the highest excited line, named by its ends in whole Hz.
  const std::string high_band = std::to_string(std::llround(r.holdout_high_band_hz[0])) + "_" +
                                std::to_string(std::llround(r.holdout_high_band_hz[1])) + "hz";
  const std::string high_key = "holdout_rel_error_" + high_band;
  S["moving"] = {
      {"positions_identified", static_cast<Index>(r.identified.size())},
      {"positions", ident},
      {"holdout_positions", hold},
      {"holdout_rel_error_1_50hz", r.holdout_median},
      {"holdout_rel_error_per_position", to_json(r.holdout_error)},
      {high_key, r.holdout_median_high},
      {"holdout_rel_error_per_position_" + high_band, to_json(r.holdout_error_high)},
      {"holdout_high_band_hz", json::array({r.holdout_high_band_hz[0], r.holdout_high_band_hz[1]})},
      {"model",
       {{"rigid_rank", m.rigid_rank()},
        {"flexible_modes", m.num_flexible()},
        {"freq_hz", to_json(m.freq_hz())},
        {"damping", to_json(m.damping())},
        {"degree", json::array({m.degree_x(), m.degree_y()})},
        {"order_per_position", r.order.per_position},
        {"start_freq_hz", to_json(r.order.freq_hz)}}},
      {"observer",
       {{"r", r.r},
        {"states", r.observer_states},
        {"schedule_grid", json::array({r.schedule_x.size(), r.schedule_y.size()})},
        {"schedule_spacing_m", o.schedule_spacing_m},
        {"designs", r.schedule_x.size() * r.schedule_y.size()}}},
      {"scan", scan},
      {"stability",
       {{"speed_m_s", r.check_speed_m_s},
        {"initial_difference_m", r.check_initial_difference},
        {"final_difference_m", r.check_final_difference},
        {"stable", r.check_stable},
        {"settle_time_s", r.check_settle_time_s},
        {"equal_time_s", r.check_equal_time_s},
        {"switches", r.check_switches}}}};
  S["elapsed_s"] = r.elapsed_s;

  D["title"] = "poise scan: a moving point of interest";
  D["kind"] = "scan";
  D["stage"] = stage_section(r);
  const Index max_points = 4000;
  const double fs = o.base.stage.fs_hz;
  Vector t(r.z.size());
  for (Index k = 0; k < t.size(); ++k) t(k) = static_cast<double>(k) / fs;
  json ez;
  const char* names[] = {"rb", "fixed", "scheduled"};
  for (size_t i = 0; i < r.z_hat.size() && i < 3; ++i)
    ez[names[i]] = decimated(r.z - r.z_hat[i], max_points);
  // The heat maps: c_z of every flexible mode over the identified area.
  const Matrix& P = m.positions();
  const double x0 = P.col(0).minCoeff(), x1 = P.col(0).maxCoeff(), y0 = P.col(1).minCoeff(),
               y1 = P.col(1).maxCoeff();
  const Index n = 25;
  Vector hx(n), hy(n);
  for (Index i = 0; i < n; ++i) {
    hx(i) = x0 + (x1 - x0) * static_cast<double>(i) / static_cast<double>(n - 1);
    hy(i) = y0 + (y1 - y0) * static_cast<double>(i) / static_cast<double>(n - 1);
  }
  json maps = json::array();
  std::vector<Matrix> cz(static_cast<size_t>(m.num_flexible()), Matrix(n, n));
  for (Index j = 0; j < n; ++j)
    for (Index i = 0; i < n; ++i) {
      const Vector th = m.parameters_at(hx(i), hy(j));
      for (Index q = 0; q < m.num_flexible(); ++q)
        cz[static_cast<size_t>(q)](j, i) = th(m.rigid_rank() + q);
    }
  for (Index q = 0; q < m.num_flexible(); ++q) {
    json rows = json::array();
    for (Index j = 0; j < n; ++j)
      rows.push_back(to_json(cz[static_cast<size_t>(q)].row(j).transpose()));
    maps.push_back({{"name", "c_z of mode " + std::to_string(q + 1)},
                    {"freq_hz", m.freq_hz()(q)},
                    {"z", rows}});
  }
  D["moving"] = {
      {"path",
       {{"x", decimated(r.positions.col(0), max_points)},
        {"y", decimated(r.positions.col(1), max_points)}}},
      {"identified", ident},
      {"holdout", hold},
      {"holdout_rel_error", to_json(r.holdout_error)},
      {"holdout_rel_error_1_50hz", r.holdout_median},
      {"holdout_rel_error_high", r.holdout_median_high},
      {"holdout_rel_error_high_per_position", to_json(r.holdout_error_high)},
      {"holdout_high_band_hz", json::array({r.holdout_high_band_hz[0], r.holdout_high_band_hz[1]})},
      {"t", decimated(t, max_points)},
      {"ez", ez},
      {"transient_s", static_cast<double>(r.transient) / fs},
      {"speed_m_s", o.path.speed_m_s},
      {"duration_s", r.duration_s},
      {"switches", r.switches},
      {"schedule_grid", json::array({r.schedule_x.size(), r.schedule_y.size()})},
      {"stability", S["moving"]["stability"]},
      {"heatmap", {{"x", to_json(hx)}, {"y", to_json(hy)}, {"maps", maps}}},
      {"modes_hz", to_json(m.freq_hz())}};
  D["metrics"] = {{"scan", metrics}};
  const json settings = {{"scan",
                          {{"x_min_m", o.path.x_min_m},
                           {"x_max_m", o.path.x_max_m},
                           {"y_min_m", o.path.y_min_m},
                           {"y_max_m", o.path.y_max_m},
                           {"lines", o.path.lines},
                           {"speed_m_s", o.path.speed_m_s},
                           {"grid_x", o.grid_x},
                           {"grid_y", o.grid_y},
                           {"schedule_spacing_m", o.schedule_spacing_m},
                           {"hood_force_n", o.hood_force_n},
                           {"max_speed_m_s", o.max_speed_m_s},
                           {"transient_s", o.transient_s}}},
                         {"identification",
                          {{"f0_hz", o.base.f0_hz},
                           {"band_hz", json::array({o.base.f_min_hz, o.base.f_max_hz})},
                           {"excitation_rms_n", o.base.excitation_rms_n},
                           {"periods", o.base.periods},
                           {"sensor_noise_m", o.base.sensor_noise_m},
                           {"seed", o.base.seed}}},
                         {"observer", {{"q", o.base.q}, {"q_s", o.base.q_s}}}};
  S["settings"] = settings;
  D["settings"] = settings;
  return out;
}

}  // namespace poise
