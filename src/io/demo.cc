#include "poise/io/demo.h"

#include <cmath>

#include "json_util.h"
#include "poise/io/auto_output.h"
#include "poise/io/inferential_output.h"

namespace poise {

using nlohmann::json;
using namespace io_detail;

namespace {

double at_freq(const ErrorResponse& r, Index which, double f_hz) {
  Index best = 0;
  for (Index k = 1; k < r.freq_hz.size(); ++k)
    if (std::abs(r.freq_hz(k) - f_hz) < std::abs(r.freq_hz(best) - f_hz)) best = k;
  return std::abs(r.d_to_ez[static_cast<size_t>(which)](best));
}

}  // namespace

DemoOutput demo_documents(const DemoResult& res) {
  const DemoOptions& o = res.options;
  const Stage& stage = *res.stage;
  const AutoResult& ar = res.automatic;
  DemoOutput out;
  json& S = out.summary;
  json& D = out.data;
  D["title"] = "poise demo: built-in prototype stage";

  // --- Stage -----------------------------------------------------------------------------
  const double fs = o.stage.fs_hz;
  const Vector modes = stage.modes_hz();
  S["stage"] = {{"fs_hz", fs},
                {"modes_hz", to_json(modes)},
                {"first_flexible_mode_hz", modes(0)},
                {"rigid_modes", stage.num_rigid_modes()},
                {"mass_kg", stage.mass_kg()}};
  json acts = json::array(), sens = json::array();
  for (auto p : o.stage.actuators) acts.push_back(point_json(p.x_m, p.y_m));
  for (auto p : o.stage.sensors) sens.push_back(point_json(p.x_m, p.y_m));
  D["stage"] = S["stage"];
  D["stage"]["plate"] = {{"length_x_m", o.stage.length_x_m},
                         {"length_y_m", o.stage.length_y_m},
                         {"thickness_m", o.stage.thickness_m}};
  D["stage"]["actuators"] = acts;
  D["stage"]["sensors"] = sens;
  D["stage"]["poi"] = point_json(o.stage.poi.x_m, o.stage.poi.y_m);
  D["stage"]["disturbance"] = point_json(o.stage.disturbance.x_m, o.stage.disturbance.y_m);

  // --- Identification --------------------------------------------------------------------
  const FrfEstimate& frf = ar.frf;
  const FitResult& p1 = ar.p1;
  const FitResult& p2 = ar.p2;
  const double res_hz = p2.report.modes.empty() ? 0.0 : p2.report.modes[0].freq_hz;
  const double res_zeta = p2.report.modes.empty() ? 0.0 : p2.report.modes[0].damping;
  json modes_hz = json::array();
  for (const auto& m : p2.report.modes) modes_hz.push_back(m.freq_hz);
  S["identification"] = {{"band_hz", json::array({o.f_min_hz, o.f_max_hz})},
                         {"periods", o.periods},
                         {"lines", frf.frf.num_frequencies()},
                         {"rigid_rank", p1.report.rigid_rank},
                         {"modes", ar.order.chosen_modes},
                         {"modes_hz", modes_hz},
                         {"noise_m", to_json(ar.noise_m)},
                         {"P1", {{"states", p1.model.nx()}, {"cost", p1.report.cost}}},
                         {"P2",
                          {{"states", p2.model.nx()},
                           {"resonance_hz", res_hz},
                           {"damping", res_zeta},
                           {"cost", p2.report.cost},
                           {"iterations", p2.report.iterations}}},
                         {"warnings", frf.warnings}};

  // --- Observers -------------------------------------------------------------------------
  const Tradeoff& tr1 = res.oracle_p1;
  const Tradeoff& tr2 = res.oracle_p2;
  S["observers"] = {{"P1",
                     {{"r", ar.r_p1.r},
                      {"oracle_r", tr1.recommended_r},
                      {"states", ar.observer_p1.num_states()}}},
                    {"P2",
                     {{"r", ar.r_p2.r},
                      {"oracle_r", tr2.recommended_r},
                      {"states", ar.observer_p2.num_states()}}},
                    {"q", o.q},
                    {"q_s", o.q_s}};
  {
    const AutoDocuments docs = auto_documents(ar, res.records);
    D["stabilization"] = docs.data["stabilization"];
    D["noise"] = docs.data["noise"];
    D["tradeoff_measured"] = docs.data["tradeoff_measured"];
    S["auto"] = docs.summary;
  }
  const auto tradeoff_json = [](const Tradeoff& t) {
    json r = json::array(), n = json::array(), d = json::array(), tot = json::array();
    for (const auto& p : t.points) {
      if (!p.ok) continue;
      r.push_back(p.r);
      n.push_back(p.noise_rms);
      d.push_back(p.disturbance_rms);
      tot.push_back(p.total_rms);
    }
    return json{{"r", r},
                {"noise_rms", n},
                {"disturbance_rms", d},
                {"total_rms", tot},
                {"recommended_r", t.recommended_r}};
  };
  D["tradeoff"] = {
      {"P1", tradeoff_json(tr1)},
      {"P2", tradeoff_json(tr2)},
      {"rb", {{"noise_rms", tr1.rb_noise_rms}, {"disturbance_rms", tr1.rb_disturbance_rms}}}};

  // --- Frequency domain ------------------------------------------------------------------
  const ErrorResponse& er_key = res.key_response;
  S["frequency_response"]["freq_hz"] = to_json(er_key.freq_hz);
  for (size_t i = 0; i < er_key.names.size(); ++i)
    S["frequency_response"]["d_to_ez_abs"][er_key.names[i]] = to_json(er_key.d_to_ez[i].cwiseAbs());
  const ErrorResponse& er = res.dense_response;
  D["error_response"]["freq_hz"] = to_json(er.freq_hz);
  for (size_t i = 0; i < er.names.size(); ++i)
    D["error_response"][er.names[i]] = to_json(er.d_to_ez[i].cwiseAbs());
  {
    const ErrorResponse& g = res.gain_response;
    json& G = D["error_response_gain"];
    G["freq_hz"] = to_json(g.freq_hz);
    G["model"] = "P2";
    for (size_t i = 0; i < g.names.size(); ++i) {
      json entry = {{"abs", to_json(g.d_to_ez[i].cwiseAbs())}};
      for (const auto& [n, r] : res.gain_r)
        if (n == g.names[i]) entry["r"] = r;
      G[g.names[i]] = entry;
    }
  }
  const ErrorResponse& em = res.measured_response;
  D["error_response_measured"]["freq_hz"] = to_json(em.freq_hz);
  for (size_t i = 0; i < em.names.size(); ++i)
    D["error_response_measured"][em.names[i]] = {{"abs", to_json(em.d_to_ez[i].cwiseAbs())},
                                                 {"lower", to_json(em.lower[i])},
                                                 {"upper", to_json(em.upper[i])}};
  // Low-frequency improvement factor over ẑ_RB at 1 Hz.
  S["frequency_response"]["improvement_1hz"] = {
      {"P1", at_freq(er_key, 0, 1) / at_freq(er_key, 1, 1)},
      {"P2", at_freq(er_key, 0, 1) / at_freq(er_key, 2, 1)}};

  // FRF and models for the report.
  D["frf"] = frf_section(frf);
  D["models"]["freq_hz"] = to_json(res.model_p1.freq_hz());
  D["models"]["P1"] = frf_parts(res.model_p1);
  D["models"]["P1"]["states"] = p1.model.nx();
  D["models"]["P2"] = frf_parts(res.model_p2);
  D["models"]["P2"]["states"] = p2.model.nx();
  D["models"]["P2"]["resonance_hz"] = res_hz;
  D["models"]["P2"]["damping"] = res_zeta;
  const Multisine& excitation = res.excitation;
  D["excitation"] = {{"fs_hz", fs},
                     {"period", excitation.period},
                     {"freq_hz", to_json(excitation.line_freq_hz)},
                     {"amplitude", to_json(excitation.amplitudes)},
                     {"crest_factor", excitation.crest_factor},
                     {"signal", decimated(excitation.signal, 2000)}};
  {
    Vector t(excitation.signal.size());
    for (Index i = 0; i < t.size(); ++i) t(i) = i / fs;
    D["excitation"]["signal_t"] = decimated(t, 2000);
  }

  // --- Time domain -----------------------------------------------------------------------
  for (const TimeDomainRun& run : res.time_domain) {
    json& T = S["time_domain"][run.name];
    json& TD = D["time_domain"][run.name];
    const Index N = run.data().z.rows();
    Vector t(N);
    for (Index i = 0; i < N; ++i) t(i) = i / fs;
    const Index max_points = 3000;
    TD["t"] = decimated(t, max_points);
    TD["d"] = decimated(run.data().d.col(0), max_points);
    for (size_t i = 0; i < run.names.size(); ++i) {
      const auto& m = run.metrics[i];
      T[run.names[i]] = {
          {"rms_ez", m.rms_ez}, {"max_abs_ma", m.max_abs_ma}, {"max_msd", m.max_msd}};
      TD["ez"][run.names[i]] = decimated(run.data().z.col(0) - run.z_hat[i], max_points);
      if (i > 0) {
        T["d_estimate_rel_error"][run.names[i]] = m.d_rel_error;
        T[run.names[i]]["d_rel_error"] = m.d_rel_error;
        TD["d_hat"][run.names[i]] = decimated(run.d_hat[i], max_points);
      }
    }
    D["metrics"][run.name] = T;
    D["metrics"][run.name].erase("d_estimate_rel_error");  // kept per estimator as d_rel_error
  }

  // --- Inferential control ---------------------------------------------------------------
  {
    InferentialDocuments docs = inferential_documents(res.inferential);
    S["inferential_control"] = std::move(docs.summary);
    D["inferential_control"] = std::move(docs.data);
  }

  const json settings = {{"identification",
                          {{"f0_hz", o.f0_hz},
                           {"band_hz", json::array({o.f_min_hz, o.f_max_hz})},
                           {"excitation_rms_n", o.excitation_rms_n},
                           {"transient_periods", o.transient_periods},
                           {"periods", o.periods},
                           {"sensor_noise_m", o.sensor_noise_m},
                           {"seed", o.seed}}},
                         {"observer",
                          {{"disturbance_model", res.disturbance_model.kind},
                           {"q", o.q},
                           {"q_s", o.q_s},
                           {"r_sweep", json::array({o.r_min, o.r_max, o.r_points})}}},
                         {"time_domain",
                          {{"disturbance_n", o.disturbance_n},
                           {"run_s", o.run_s},
                           {"transient_s", o.transient_s},
                           {"window_s", o.window_s}}}};
  S["settings"] = settings;
  D["settings"] = settings;
  S["elapsed_s"] = res.elapsed_s;
  return out;
}

}  // namespace poise
