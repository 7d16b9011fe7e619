#include "poise/io/demo.h"

#include <chrono>
#include <cmath>

#include "poise/core/error.h"
#include "poise/core/discretize.h"
#include "poise/core/frf.h"
#include "poise/lab/experiment.h"
#include "poise/ident/fit.h"
#include "poise/ident/frf_estimate.h"
#include "poise/ident/multisine.h"
#include "poise/observer/observer.h"
#include "poise/stage/stage.h"
#include "poise/validate/validate.h"
#include "json_util.h"
#include "poise/io/auto_output.h"
#include "poise/pipeline/auto.h"
#include "poise/io/inferential_output.h"

namespace poise {

using nlohmann::json;
using namespace io_detail;

void DemoOptions::validate() const {
  stage.validate();
  POISE_THROW_UNLESS(periods >= 2, "identification.periods: expected ≥ 2, got " +
                                       std::to_string(periods));
  POISE_THROW_UNLESS(transient_periods >= 0, "identification.transient_periods: expected ≥ 0");
  POISE_THROW_UNLESS(excitation_rms_n > 0, "identification.excitation_rms_n: expected > 0");
  POISE_THROW_UNLESS(sensor_noise_m >= 0, "sensor_noise_m: expected ≥ 0");
  POISE_THROW_UNLESS(r_min > 0 && r_max > r_min && r_points >= 2,
                     "observer: expected 0 < r_min < r_max and r_points ≥ 2");
  POISE_THROW_UNLESS(q > 0 && q_s >= 0, "observer: expected q > 0 and q_s ≥ 0");
  POISE_THROW_UNLESS(run_s > transient_s + window_s && transient_s >= 0 && window_s > 0,
                     "time_domain: expected run_s > transient_s + window_s, window_s > 0");
}

namespace {

json point(PlatePoint p) { return json::array({p.x_m, p.y_m}); }

double at_freq(const ErrorResponse& r, Index which, double f_hz) {
  Index best = 0;
  for (Index k = 1; k < r.freq_hz.size(); ++k)
    if (std::abs(r.freq_hz(k) - f_hz) < std::abs(r.freq_hz(best) - f_hz)) best = k;
  return std::abs(r.d_to_ez[static_cast<size_t>(which)](best));
}

}  // namespace

DemoOutput run_demo(const DemoOptions& o, const std::function<void(const std::string&)>& progress) {
  o.validate();
  const auto say = [&](const std::string& s) {
    if (progress) progress(s);
  };
  const auto t0 = std::chrono::steady_clock::now();
  DemoOutput out;
  json& S = out.summary;
  json& D = out.data;
  D["title"] = "poise demo: built-in prototype stage";

  // --- Stage -----------------------------------------------------------------------------
  say("building the stage (finite elements, modes)");
  const Stage stage(o.stage);
  const double fs = o.stage.fs_hz, ts = 1.0 / fs;
  const Vector modes = stage.modes_hz();
  S["stage"] = {{"fs_hz", fs},
                {"modes_hz", to_json(modes)},
                {"first_flexible_mode_hz", modes(0)},
                {"rigid_modes", stage.num_rigid_modes()},
                {"mass_kg", stage.mass_kg()}};
  json acts = json::array(), sens = json::array();
  for (auto p : o.stage.actuators) acts.push_back(point(p));
  for (auto p : o.stage.sensors) sens.push_back(point(p));
  D["stage"] = S["stage"];
  D["stage"]["plate"] = {{"length_x_m", o.stage.length_x_m},
                         {"length_y_m", o.stage.length_y_m},
                         {"thickness_m", o.stage.thickness_m}};
  D["stage"]["actuators"] = acts;
  D["stage"]["sensors"] = sens;
  D["stage"]["poi"] = point(o.stage.poi);
  D["stage"]["disturbance"] = point(o.stage.disturbance);

  // --- Identification --------------------------------------------------------------------
  say("running the closed-loop multisine experiments");
  MultisineSpec ms;
  ms.fs_hz = fs;
  ms.f0_hz = o.f0_hz;
  ms.f_min_hz = o.f_min_hz;
  ms.f_max_hz = o.f_max_hz;
  ms.seed = o.seed;
  ms.rms = o.excitation_rms_n;
  const Multisine excitation = design_multisine(ms);
  ExperimentOptions eo;
  eo.transient_periods = o.transient_periods;
  eo.periods = o.periods;
  eo.sensor_noise_m = o.sensor_noise_m;
  eo.z_sensor_noise_m = o.sensor_noise_m;
  eo.seed = o.seed;
  const auto records = run_identification_experiments(stage, excitation, eo);
  // From the records on, the measured-data pipeline (poise auto): no simulator truth in any
  // choice. The simulator's truth comes back below only as a comparison (the oracle sweep).
  std::vector<NamedRecord> named;
  for (const TimeRecord& r : records) {
    const Index e = r.excited.value_or(static_cast<Index>(named.size()));
    const Index nu = r.u.cols();
    named.push_back({e < nu ? "u" + std::to_string(e + 1) : "d" + std::to_string(e - nu + 1), r});
  }
  AutoOptions ao;
  ao.frf.transient_periods = 0;  // the experiments cut their transient periods off already
  ao.q = o.q;
  ao.q_s = o.q_s;
  say("estimating the FRF, choosing the models, the noise and r from the records");
  const AutoResult ar = run_auto(named, ao);
  const FrfEstimate& frf = ar.frf;
  const FitResult& p1 = ar.p1;
  const FitResult& p2 = ar.p2;
  const double res_hz = p2.report.modes.empty() ? 0.0 : p2.report.modes[0].freq_hz;
  const double res_zeta = p2.report.modes.empty() ? 0.0 : p2.report.modes[0].damping;
  json modes_hz = json::array();
  for (const auto& m : p2.report.modes) modes_hz.push_back(m.freq_hz);
  S["identification"] = {
      {"band_hz", json::array({o.f_min_hz, o.f_max_hz})},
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
  say("the oracle: sweeping r on the simulator's true loop (for comparison only)");
  const LoopModel loop = stage_loop(stage);
  const DisturbanceModel dm = DisturbanceModel::integrator(1);
  ObserverTuning tuning;
  tuning.q = o.q;
  tuning.q_s = o.q_s;
  Vector r_values(o.r_points);
  for (Index i = 0; i < o.r_points; ++i)
    r_values(i) = o.r_min * std::pow(o.r_max / o.r_min, double(i) / double(o.r_points - 1));
  const Tradeoff tr1 = sweep_r(loop, p1.model, dm, tuning, r_values, o.sensor_noise_m, o.q);
  const Tradeoff tr2 = sweep_r(loop, p2.model, dm, tuning, r_values, o.sensor_noise_m, o.q);
  const ObserverDesign& o1 = ar.observer_p1;
  const ObserverDesign& o2 = ar.observer_p2;
  S["observers"] = {{"P1",
                     {{"r", ar.r_p1.r},
                      {"oracle_r", tr1.recommended_r},
                      {"states", o1.num_states()}}},
                    {"P2",
                     {{"r", ar.r_p2.r},
                      {"oracle_r", tr2.recommended_r},
                      {"states", o2.num_states()}}},
                    {"q", o.q},
                    {"q_s", o.q_s}};
  {
    const AutoDocuments docs = auto_documents(ar, named);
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
    return json{{"r", r}, {"noise_rms", n}, {"disturbance_rms", d}, {"total_rms", tot},
                {"recommended_r", t.recommended_r}};
  };
  D["tradeoff"] = {{"P1", tradeoff_json(tr1)},
                   {"P2", tradeoff_json(tr2)},
                   {"rb", {{"noise_rms", tr1.rb_noise_rms}, {"disturbance_rms", tr1.rb_disturbance_rms}}}};

  // --- Frequency domain ------------------------------------------------------------------
  say("frequency-domain validation (d → e_ẑ)");
  const std::vector<const ObserverDesign*> obs = {&o1, &o2};
  const std::vector<std::string> names = {"P1", "P2"};
  Vector key_f(12);
  key_f << 1, 2, 5, 10, 20, 40, 70, 100, 120, 140, 200, 500;
  const ErrorResponse er_key = disturbance_error_response(loop, obs, names, key_f);
  S["frequency_response"]["freq_hz"] = to_json(key_f);
  for (size_t i = 0; i < er_key.names.size(); ++i)
    S["frequency_response"]["d_to_ez_abs"][er_key.names[i]] =
        to_json(er_key.d_to_ez[i].cwiseAbs());
  const Vector dense = logspace_hz(0.5, 0.45 * fs, 300);
  const ErrorResponse er = disturbance_error_response(loop, obs, names, dense);
  D["error_response"]["freq_hz"] = to_json(dense);
  for (size_t i = 0; i < er.names.size(); ++i)
    D["error_response"][er.names[i]] = to_json(er.d_to_ez[i].cwiseAbs());
  const ErrorResponse em = disturbance_error_response_measured(frf, loop, obs, names, 200, o.seed);
  D["error_response_measured"]["freq_hz"] = to_json(em.freq_hz);
  for (size_t i = 0; i < em.names.size(); ++i)
    D["error_response_measured"][em.names[i]] = {{"abs", to_json(em.d_to_ez[i].cwiseAbs())},
                                                 {"lower", to_json(em.lower[i])},
                                                 {"upper", to_json(em.upper[i])}};
  // Low-frequency improvement factor over ẑ_RB at 1 Hz.
  S["frequency_response"]["improvement_1hz"] = {{"P1", at_freq(er_key, 0, 1) / at_freq(er_key, 1, 1)},
                                                {"P2", at_freq(er_key, 0, 1) / at_freq(er_key, 2, 1)}};

  // FRF and models for the report.
  D["frf"] = frf_section(frf);
  const Vector model_f = logspace_hz(0.5, 1000.0, 400);
  D["models"]["freq_hz"] = to_json(model_f);
  // The sampled models (ZOH), as the FRF was measured between sampled signals.
  D["models"]["P1"] = frf_parts(frequency_response(c2d(p1.model.system(), ts), model_f));
  D["models"]["P1"]["states"] = p1.model.nx();
  D["models"]["P2"] = frf_parts(frequency_response(c2d(p2.model.system(), ts), model_f));
  D["models"]["P2"]["states"] = p2.model.nx();
  D["models"]["P2"]["resonance_hz"] = res_hz;
  D["models"]["P2"]["damping"] = res_zeta;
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
  const Index N = static_cast<Index>(std::llround(o.run_s * fs));
  const Index transient = static_cast<Index>(std::llround(o.transient_s * fs));
  const Index window = std::max<Index>(1, static_cast<Index>(std::llround(o.window_s * fs)));
  struct Case {
    const char* key;
    DisturbanceSignal d;
  };
  std::vector<Case> cases(3);
  cases[0] = {"constant", {}};
  cases[0].d.constant_n = o.disturbance_n;
  cases[1] = {"sine_10hz", {}};
  cases[1].d.sines.push_back({o.disturbance_n, 10.0, 0.0});
  cases[2] = {"sine_140hz", {}};
  cases[2].d.sines.push_back({o.disturbance_n, 140.0, 0.0});
  for (const auto& c : cases) {
    say(std::string("time-domain run: ") + c.key);
    SimulationScenario sc;
    sc.num_samples = N;
    sc.seed = o.seed + 100;
    sc.sensor_noise_m = o.sensor_noise_m;
    sc.disturbance = c.d;
    const TimeDomainRun run = run_time_domain(stage, sc, c.key, obs, names, transient, window);
    json& T = S["time_domain"][c.key];
    json& TD = D["time_domain"][c.key];
    Vector t(N);
    for (Index i = 0; i < N; ++i) t(i) = i / fs;
    const Index max_points = 3000;
    TD["t"] = decimated(t, max_points);
    TD["d"] = decimated(run.record.d.col(0), max_points);
    for (size_t i = 0; i < run.names.size(); ++i) {
      const auto& m = run.metrics[i];
      T[run.names[i]] = {{"rms_ez", m.rms_ez}, {"max_abs_ma", m.max_abs_ma}, {"max_msd", m.max_msd}};
      TD["ez"][run.names[i]] = decimated(run.record.z.col(0) - run.z_hat[i], max_points);
      if (i > 0) {
        T["d_estimate_rel_error"][run.names[i]] = m.d_rel_error;
        T[run.names[i]]["d_rel_error"] = m.d_rel_error;
        TD["d_hat"][run.names[i]] = decimated(run.d_hat[i], max_points);
      }
    }
    D["metrics"][c.key] = T;
    D["metrics"][c.key].erase("d_estimate_rel_error");  // kept per estimator as d_rel_error
  }

  // --- Inferential control ---------------------------------------------------------------
  say("inferential control: the loop closed on ẑ (stability on the true plant, scenarios)");
  InferentialStudyOptions io;
  io.disturbance_n = o.disturbance_n;
  io.sensor_noise_m = o.sensor_noise_m;
  io.seed = o.seed + 200;
  const InferentialStudy study = study_inferential_control(stage, obs, names, io);
  {
    InferentialDocuments docs = inferential_documents(study);
    S["inferential_control"] = std::move(docs.summary);
    D["inferential_control"] = std::move(docs.data);
  }

  const json settings = {
      {"identification",
       {{"f0_hz", o.f0_hz}, {"band_hz", json::array({o.f_min_hz, o.f_max_hz})},
        {"excitation_rms_n", o.excitation_rms_n}, {"transient_periods", o.transient_periods},
        {"periods", o.periods}, {"sensor_noise_m", o.sensor_noise_m}, {"seed", o.seed}}},
      {"observer",
       {{"disturbance_model", dm.kind}, {"q", o.q}, {"q_s", o.q_s},
        {"r_sweep", json::array({o.r_min, o.r_max, o.r_points})}}},
      {"time_domain",
       {{"disturbance_n", o.disturbance_n}, {"run_s", o.run_s}, {"transient_s", o.transient_s},
        {"window_s", o.window_s}}}};
  S["settings"] = settings;
  D["settings"] = settings;
  S["elapsed_s"] =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace poise
