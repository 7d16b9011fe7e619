// Validation of observers on recorded data (see poise/io/validation.h).
#include "poise/io/validation.h"

#include <cmath>

#include "json_util.h"
#include "poise/core/discretize.h"
#include "poise/core/error.h"
#include "poise/core/frf.h"
#include "poise/validate/validate.h"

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

// Columns of m picked by the names of want among have; nullopt when a name is missing.
std::optional<Matrix> pick(const Matrix& m, const std::vector<Channel>& have,
                           const std::vector<Channel>& want, std::string* missing) {
  Matrix out(m.rows(), static_cast<Index>(want.size()));
  for (size_t j = 0; j < want.size(); ++j) {
    size_t i = 0;
    while (i < have.size() && have[i].name != want[j].name) ++i;
    if (i == have.size()) {
      *missing = want[j].name;
      return std::nullopt;
    }
    out.col(static_cast<Index>(j)) = m.col(static_cast<Index>(i));
  }
  return out;
}

}  // namespace

TimeRecord match_record_to_observer(const TimeRecord& rec, const ObserverChannels& ch,
                                    const std::string& name) {
  TimeRecord out = rec;
  const auto match = [&](const Matrix& m, const std::vector<Channel>& have,
                         const std::vector<Channel>& want, const char* what, Matrix& dst,
                         std::vector<Channel>& dst_ch) {
    std::string missing;
    if (!have.empty()) {
      if (auto picked = pick(m, have, want, &missing)) {
        dst = *picked;
        dst_ch = want;
        return;
      }
    }
    if (m.cols() != static_cast<Index>(want.size()))
      throw InvalidArgument(name + ": the observer expects " + std::to_string(want.size()) + " " +
                            what + " channels, the record has " + std::to_string(m.cols()) +
                            (missing.empty() ? "" : " (and no channel named '" + missing + "')"));
  };
  match(rec.u, rec.u_channels, ch.u, "u", out.u, out.u_channels);
  match(rec.y, rec.y_channels, ch.y, "y", out.y, out.y_channels);
  return out;
}

RecordedValidation validate_recorded(const RecordedValidationInputs& in,
                                     const RecordedValidationOptions& o) {
  POISE_THROW_UNLESS(!in.records.empty(), "validate: no records");
  POISE_THROW_UNLESS(!in.observers.empty() || in.T.size(), "validate: no estimator (observer or rigid-body map)");
  POISE_THROW_UNLESS(o.transient_s >= 0 && o.window_s > 0, "validate: expected transient ≥ 0 and window > 0");
  for (size_t i = 1; i < in.observers.size(); ++i) {
    const auto& a = in.observers[0].second.channels;
    const auto& b = in.observers[i].second.channels;
    POISE_THROW_UNLESS(same_names(a.u, b.u) && same_names(a.y, b.y),
                       "validate: observers " + in.observers[0].first + " and " +
                           in.observers[i].first + " use different u or y channels");
  }
  std::vector<const ObserverDesign*> obs;
  std::vector<std::string> names;
  for (const auto& [n, lo] : in.observers) {
    obs.push_back(&lo.design);
    names.push_back(n);
  }
  RecordedValidation out;
  json& S = out.summary;
  json& D = out.data;
  D["title"] = in.title;
  D["source"] = "recorded";
  if (in.frf) D["frf"] = frf_section(*in.frf);
  if (!in.models.empty()) {
    const double fs = in.frf ? in.frf->fs_hz : in.records.front().second.fs_hz;
    const Vector f = logspace_hz(0.5, 0.45 * fs, 400);
    D["models"]["freq_hz"] = to_json(f);
    for (const auto& [n, m] : in.models) {
      // Sampled (ZOH) like the measured FRF, unless the model is discrete already.
      const StateSpace sys = m.system().is_discrete() ? m.system() : c2d(m.system(), 1.0 / fs);
      D["models"][n] = frf_parts(frequency_response(sys, f));
      D["models"][n]["states"] = m.nx();
    }
  }
  for (const auto& [rname, rec0] : in.records) {
    const TimeRecord rec = in.observers.empty()
                               ? rec0
                               : match_record_to_observer(rec0, in.observers[0].second.channels, rname);
    const Index N = rec.num_samples();
    const Index window = std::max<Index>(1, static_cast<Index>(std::llround(o.window_s * rec.fs_hz)));
    const Index transient = std::min<Index>(static_cast<Index>(std::llround(o.transient_s * rec.fs_hz)),
                                            std::max<Index>(0, N - window));
    if (in.T.size())
      POISE_THROW_UNLESS(in.T.cols() == rec.y.cols(),
                         rname + ": the rigid-body map expects " + std::to_string(in.T.cols()) +
                             " sensors, the record has " + std::to_string(rec.y.cols()));
    const TimeDomainRun run = estimate_record(rec, rname, in.T, obs, names, transient, window);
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
      if (run.has_z) TD["ez"][e] = decimated(rec.z.col(0) - run.z_hat[i], max_points);
      if (run.d_hat[i].size()) TD["d_hat"][e] = decimated(run.d_hat[i], max_points);
      if (!run.has_z) continue;
      const auto& m = run.metrics[i];
      json mj = {{"rms_ez", m.rms_ez}, {"max_abs_ma", m.max_abs_ma}, {"max_msd", m.max_msd}};
      if (run.has_d && run.d_hat[i].size()) mj["d_rel_error"] = m.d_rel_error;
      D["metrics"][rname][e] = mj;
      SR["metrics"][e] = mj;
    }
    // Fig. 7 from the experiment that excites the disturbance input.
    if (rec.period > 0 && run.has_z && run.has_d && rec.excited && *rec.excited >= rec.u.cols() &&
        rec.r.size()) {
      const Index periods = N / rec.period;
      if (periods - o.transient_periods >= 2) {
        const ErrorResponse er = disturbance_error_response_recorded(run, o.transient_periods, o.level);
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
        for (size_t i = 0; i < er.names.size(); ++i) SE[er.names[i]] = to_json(er.d_to_ez[i].cwiseAbs());
      }
    }
  }
  json settings = {{"transient_s", o.transient_s}, {"window_s", o.window_s},
                   {"transient_periods", o.transient_periods}, {"level", o.level}};
  for (const auto& [n, lo] : in.observers)
    settings["observers"][n] = {{"r", lo.design.tuning.r}, {"q", lo.design.tuning.q},
                                {"q_s", lo.design.tuning.q_s}, {"Ts", lo.design.ts},
                                {"states", lo.design.num_states()},
                                {"disturbance_model", lo.design.disturbance.kind}};
  D["settings"] = settings;
  S["settings"] = settings;
  return out;
}

}  // namespace poise
