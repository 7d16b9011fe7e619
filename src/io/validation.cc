// Validation of observers on recorded data (see poise/io/validation.h).
#include "poise/io/validation.h"

#include <cmath>

#include "json_util.h"
#include "poise/core/error.h"
#include "poise/validate/recorded.h"

namespace poise {
namespace {

using nlohmann::json;
using namespace io_detail;

bool same_names(const std::vector<Channel>& a, const std::vector<Channel>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (a[i].name != b[i].name) return false;
  return true;
}

}  // namespace

TimeRecord match_record_to_observer(const TimeRecord& rec, const ObserverChannels& ch,
                                    const std::string& name) {
  return match_record_channels(rec, ch.u, ch.y, name);
}

RecordedValidation validate_recorded(const RecordedValidationInputs& in,
                                     const RecordedValidationOptions& o) {
  POISE_THROW_UNLESS(!in.records.empty(), "validate: no records");
  POISE_THROW_UNLESS(!in.observers.empty() || in.T.size(),
                     "validate: no estimator (observer or rigid-body map)");
  for (size_t i = 1; i < in.observers.size(); ++i) {
    const auto& a = in.observers[0].second.channels;
    const auto& b = in.observers[i].second.channels;
    POISE_THROW_UNLESS(same_names(a.u, b.u) && same_names(a.y, b.y),
                       "validate: observers " + in.observers[0].first + " and " +
                           in.observers[i].first + " use different u or y channels");
  }
  RecordedEstimators est;
  for (const auto& [n, lo] : in.observers) {
    est.observers.push_back(&lo.design);
    est.names.push_back(n);
  }
  if (!in.observers.empty()) {
    est.u = in.observers[0].second.channels.u;
    est.y = in.observers[0].second.channels.y;
  }
  est.T = in.T;
  const std::vector<RecordedRun> runs = validate_records(in.records, est, o);
  RecordedValidation out;
  json& S = out.summary;
  json& D = out.data;
  D["title"] = in.title;
  D["source"] = "recorded";
  if (in.frf) D["frf"] = frf_section(*in.frf);
  if (!in.models.empty()) {
    const ModelResponses mr =
        model_responses(in.models, in.frf ? in.frf->fs_hz : in.records.front().second.fs_hz);
    D["models"]["freq_hz"] = to_json(mr.freq_hz);
    for (size_t i = 0; i < mr.models.size(); ++i) {
      const std::string& n = mr.models[i].first;
      D["models"][n] = frf_parts(mr.models[i].second);
      D["models"][n]["states"] = in.models[i].second.nx();
    }
  }
  for (const RecordedRun& rr : runs) {
    const std::string& rname = rr.name;
    const TimeDomainRun& run = rr.run;
    const TimeRecord& rec = run.data();
    const Index N = rec.num_samples();
    json& TD = D["time_domain"][rname];
    Vector t(N);
    for (Index i = 0; i < N; ++i) t(i) = i / rec.fs_hz;
    const Index max_points = 3000;
    TD["t"] = decimated(t, max_points);
    if (run.has_d) TD["d"] = decimated(rec.d.col(0), max_points);
    json& SR = S["records"][rname];
    SR["samples"] = N;
    SR["has_z"] = run.has_z;
    SR["has_d"] = run.has_d;
    for (size_t i = 0; i < run.names.size(); ++i) {
      const std::string& e = run.names[i];
      const bool has_z_hat = run.z_hat[i].size() > 0;  // not for a model without z
      if (run.has_z && has_z_hat) TD["ez"][e] = decimated(rec.z.col(0) - run.z_hat[i], max_points);
      if (run.d_hat[i].size()) TD["d_hat"][e] = decimated(run.d_hat[i], max_points);
      if (!run.has_z) continue;
      const auto& m = run.metrics[i];
      const auto num = [&](double v) { return has_z_hat ? json(v) : json(nullptr); };
      json mj = {{"rms_ez", num(m.rms_ez)},
                 {"max_abs_ma", num(m.max_abs_ma)},
                 {"max_msd", num(m.max_msd)}};
      if (run.has_d && run.d_hat[i].size()) mj["d_rel_error"] = m.d_rel_error;
      D["metrics"][rname][e] = mj;
      SR["metrics"][e] = mj;
    }
    if (rr.d_to_ez) {
      const ErrorResponse& er = *rr.d_to_ez;
      json& EM = D["error_response_measured"];
      if (!EM.contains("freq_hz")) {
        EM["freq_hz"] = to_json(er.freq_hz);
        EM["record"] = rname;
        for (size_t i = 0; i < er.names.size(); ++i)
          EM[er.names[i]] = {{"abs", to_json(er.d_to_ez[i].cwiseAbs())},
                             {"lower", to_json(er.lower[i])},
                             {"upper", to_json(er.upper[i])}};
      }
      json& SE = S["d_to_ez"][rname];
      SE["freq_hz"] = to_json(er.freq_hz);
      for (size_t i = 0; i < er.names.size(); ++i)
        SE[er.names[i]] = to_json(er.d_to_ez[i].cwiseAbs());
    }
  }
  json settings = {{"transient_s", o.transient_s},
                   {"window_s", o.window_s},
                   {"transient_periods", o.transient_periods},
                   {"level", o.level}};
  for (const auto& [n, lo] : in.observers)
    settings["observers"][n] = {
        {"r", lo.design.tuning.r},          {"q", lo.design.tuning.q},
        {"q_s", lo.design.tuning.q_s},      {"Ts", lo.design.ts},
        {"states", lo.design.num_states()}, {"disturbance_model", lo.design.disturbance.kind}};
  D["settings"] = settings;
  S["settings"] = settings;
  return out;
}

}  // namespace poise
