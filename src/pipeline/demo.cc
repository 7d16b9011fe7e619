// The demo's computations (see demo.h); io/demo.cc turns the result into files.
#include "poise/pipeline/demo.h"

#include <chrono>
#include <cmath>

#include "hood_forces.h"
#include "identification.h"
#include "poise/core/discretize.h"
#include "poise/core/error.h"
#include "poise/lab/experiment.h"
#include "poise/observer/observer.h"

namespace poise {

void DemoOptions::validate() const {
  stage.validate();
  POISE_THROW_UNLESS(periods >= 2,
                     "identification.periods: expected ≥ 2, got " + std::to_string(periods));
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

// The identification experiments, named by the input each one excites.
std::vector<NamedRecord> identification_records(const Stage& stage, const DemoOptions& o,
                                                Multisine& excitation) {
  excitation = design_multisine(pipeline_detail::excitation_spec(o));
  const ExperimentOptions eo = pipeline_detail::experiment_options(o, o.seed);
  std::vector<NamedRecord> named;
  for (TimeRecord& r : run_identification_experiments(stage, excitation, eo))
    named.push_back(pipeline_detail::named_record(std::move(r), static_cast<Index>(named.size())));
  return named;
}

// The three time-domain runs of the validation: constant, 10 Hz and 140 Hz hood forces.
std::vector<TimeDomainRun> validation_runs(const Stage& stage, const DemoOptions& o,
                                           const std::vector<const ObserverDesign*>& obs,
                                           const std::vector<std::string>& names,
                                           const std::function<void(const std::string&)>& say) {
  const double fs = o.stage.fs_hz;
  const Index N = static_cast<Index>(std::llround(o.run_s * fs));
  const Index transient = static_cast<Index>(std::llround(o.transient_s * fs));
  const Index window = std::max<Index>(1, static_cast<Index>(std::llround(o.window_s * fs)));
  std::vector<TimeDomainRun> runs;
  for (const auto& [key, d] : pipeline_detail::hood_forces(o.disturbance_n)) {
    say("time-domain run: " + key);
    SimulationScenario sc;
    sc.num_samples = N;
    sc.seed = o.seed + 100;
    sc.sensor_noise_m = o.sensor_noise_m;
    sc.disturbance = d;
    runs.push_back(run_time_domain(stage, sc, key, obs, names, transient, window));
  }
  return runs;
}

}  // namespace

DemoResult run_demo(const DemoOptions& o, const std::function<void(const std::string&)>& progress) {
  o.validate();
  const auto say = [&](const std::string& s) {
    if (progress) progress(s);
  };
  const auto t0 = std::chrono::steady_clock::now();
  DemoResult res;
  res.options = o;

  say("building the stage (finite elements, modes)");
  res.stage = std::make_shared<const Stage>(o.stage);
  const Stage& stage = *res.stage;
  const double ts = 1.0 / o.stage.fs_hz;

  say("running the closed-loop multisine experiments");
  res.records = identification_records(stage, o, res.excitation);
  // From the records on, the measured-data pipeline (poise auto): no simulator truth in any
  // choice. The simulator's truth comes back below only as a comparison (the oracle sweep).
  AutoOptions ao;
  ao.frf.transient_periods = 0;  // the experiments cut their transient periods off already
  ao.q = o.q;
  ao.q_s = o.q_s;
  say("estimating the FRF, choosing the models, the noise and r from the records");
  res.automatic = run_auto(res.records, ao);
  const AutoResult& ar = res.automatic;

  say("the oracle: sweeping r on the simulator's true loop (for comparison only)");
  res.loop = stage_loop(stage);
  res.disturbance_model = DisturbanceModel::integrator(1);
  ObserverTuning tuning;
  tuning.q = o.q;
  tuning.q_s = o.q_s;
  Vector r_values(o.r_points);
  for (Index i = 0; i < o.r_points; ++i)
    r_values(i) = o.r_min * std::pow(o.r_max / o.r_min, double(i) / double(o.r_points - 1));
  res.oracle_p1 = sweep_r(res.loop, ar.p1.model, res.disturbance_model, tuning, r_values,
                          o.sensor_noise_m, o.q);
  res.oracle_p2 = sweep_r(res.loop, ar.p2.model, res.disturbance_model, tuning, r_values,
                          o.sensor_noise_m, o.q);

  say("frequency-domain validation (d → e_ẑ)");
  const std::vector<const ObserverDesign*> obs = {&ar.observer_p1, &ar.observer_p2};
  const std::vector<std::string> names = {"P1", "P2"};
  Vector key_f(12);
  key_f << 1, 2, 5, 10, 20, 40, 70, 100, 120, 140, 200, 500;
  res.key_response = disturbance_error_response(res.loop, obs, names, key_f);
  res.dense_response =
      disturbance_error_response(res.loop, obs, names, logspace_hz(0.5, 0.45 * o.stage.fs_hz, 300));
  {
    // Fig. 5: a low- and a high-gain twin of P2's observer, r scaled by 10^±3.
    const ObserverDesign& chosen = ar.observer_p2;
    std::vector<ObserverDesign> twins;
    std::vector<std::string> twin_names;
    for (const auto& [name, scale] : {std::pair<const char*, double>{"low", 1e3}, {"high", 1e-3}}) {
      ObserverTuning t = chosen.tuning;
      t.r *= scale;
      if (t.R.size()) t.R *= scale;
      ObserverDesign d = design_observer(ar.p2.model, chosen.disturbance, t, ts);
      if (!d.ok()) continue;
      twins.push_back(std::move(d));
      twin_names.push_back(name);
    }
    std::vector<const ObserverDesign*> g = {&chosen};
    std::vector<std::string> gn = {"chosen"};
    res.gain_r = {{"chosen", chosen.tuning.r}};
    for (size_t i = 0; i < twins.size(); ++i) {
      g.push_back(&twins[i]);
      gn.push_back(twin_names[i]);
      res.gain_r.emplace_back(twin_names[i], twins[i].tuning.r);
    }
    res.gain_response = disturbance_error_response(res.loop, g, gn, res.dense_response.freq_hz);
  }
  res.measured_response =
      disturbance_error_response_measured(ar.frf, res.loop, obs, names, 200, o.seed);
  // The sampled models (ZOH), as the FRF was measured between sampled signals.
  const Vector model_f = logspace_hz(0.5, 1000.0, 400);
  res.model_p1 = frequency_response(c2d(ar.p1.model.system(), ts), model_f);
  res.model_p2 = frequency_response(c2d(ar.p2.model.system(), ts), model_f);

  res.time_domain = validation_runs(stage, o, obs, names, say);

  say("inferential control: the loop closed on ẑ (stability on the true plant, scenarios)");
  InferentialStudyOptions io;
  io.disturbance_n = o.disturbance_n;
  io.sensor_noise_m = o.sensor_noise_m;
  io.seed = o.seed + 200;
  res.inferential = study_inferential_control(stage, obs, names, io, &ar.frf, &ar.p2.model);
  res.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace poise
