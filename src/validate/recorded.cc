// Validation on recorded data (see recorded.h).
#include "poise/validate/recorded.h"

#include <cmath>

#include "poise/core/discretize.h"
#include "poise/core/error.h"

namespace poise {
namespace {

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

void RecordedValidationOptions::validate() const {
  POISE_THROW_UNLESS(transient_s >= 0 && window_s > 0,
                     "validate: expected transient ≥ 0 and window > 0");
  POISE_THROW_UNLESS(transient_periods >= 0, "validate: expected transient_periods ≥ 0");
  POISE_THROW_UNLESS(level > 0 && level < 1, "validate: expected a level in (0, 1)");
}

TimeRecord match_record_channels(const TimeRecord& rec, const std::vector<Channel>& u,
                                 const std::vector<Channel>& y, const std::string& name) {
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
  match(rec.u, rec.u_channels, u, "u", out.u, out.u_channels);
  match(rec.y, rec.y_channels, y, "y", out.y, out.y_channels);
  return out;
}

std::vector<RecordedRun> validate_records(
    const std::vector<std::pair<std::string, TimeRecord>>& records, const RecordedEstimators& est,
    const RecordedValidationOptions& o) {
  o.validate();
  POISE_THROW_UNLESS(!records.empty(), "validate: no records");
  POISE_THROW_UNLESS(!est.observers.empty() || est.T.size(),
                     "validate: no estimator (observer or rigid-body map)");
  POISE_THROW_UNLESS(est.names.size() == est.observers.size(),
                     "validate: expected one name per observer");
  std::vector<RecordedRun> out;
  for (const auto& [rname, rec0] : records) {
    const TimeRecord rec =
        est.observers.empty() ? rec0 : match_record_channels(rec0, est.u, est.y, rname);
    const Index N = rec.num_samples();
    const Index window =
        std::max<Index>(1, static_cast<Index>(std::llround(o.window_s * rec.fs_hz)));
    const Index transient =
        std::min<Index>(static_cast<Index>(std::llround(o.transient_s * rec.fs_hz)),
                        std::max<Index>(0, N - window));
    if (est.T.size())
      POISE_THROW_UNLESS(est.T.cols() == rec.y.cols(),
                         rname + ": the rigid-body map expects " + std::to_string(est.T.cols()) +
                             " sensors, the record has " + std::to_string(rec.y.cols()));
    RecordedRun r;
    r.name = rname;
    r.run = estimate_record(rec, rname, est.T, est.observers, est.names, transient, window);
    // Fig. 7 from the experiment that excites the disturbance input.
    if (rec.period > 0 && r.run.has_z && r.run.has_d && rec.excited &&
        *rec.excited >= rec.u.cols() && rec.r.size() && N / rec.period - o.transient_periods >= 2) {
      // Only the estimators with a ẑ (an observer of a model without z has none).
      TimeDomainRun with_z = r.run;
      with_z.names.clear();
      with_z.z_hat.clear();
      with_z.d_hat.clear();
      with_z.metrics.clear();
      for (size_t i = 0; i < r.run.names.size(); ++i)
        if (r.run.z_hat[i].size()) {
          with_z.names.push_back(r.run.names[i]);
          with_z.z_hat.push_back(r.run.z_hat[i]);
          with_z.d_hat.push_back(r.run.d_hat[i]);
          with_z.metrics.push_back(r.run.metrics[i]);
        }
      if (!with_z.names.empty())
        r.d_to_ez = disturbance_error_response_recorded(with_z, o.transient_periods, o.level);
    }
    out.push_back(std::move(r));
  }
  return out;
}

ModelResponses model_responses(const std::vector<std::pair<std::string, StandardPlant>>& models,
                               double fs_hz) {
  POISE_THROW_UNLESS(fs_hz > 0, "model_responses: expected fs > 0");
  ModelResponses m;
  m.freq_hz = logspace_hz(0.5, 0.45 * fs_hz, 400);
  for (const auto& [n, p] : models) {
    // Sampled (ZOH) like the measured FRF, unless the model is discrete already.
    const StateSpace sys = p.system().is_discrete() ? p.system() : c2d(p.system(), 1.0 / fs_hz);
    m.models.emplace_back(n, frequency_response(sys, m.freq_hz));
  }
  return m;
}

}  // namespace poise
