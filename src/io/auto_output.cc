// The files of the measured-data pipeline (see poise/io/auto_output.h).
#include "poise/io/auto_output.h"

#include <cmath>

#include "json_util.h"
#include "poise/io/atomic_file.h"
#include "poise/io/observer_file.h"
#include "poise/io/records.h"
#include "poise/io/report.h"
#include "poise/io/validation.h"
#include "poise/validate/recorded.h"

namespace poise {
namespace {

using nlohmann::json;
using namespace io_detail;

json bools(const std::vector<bool>& v) {
  json a = json::array();
  for (bool b : v) a.push_back(b);
  return a;
}

json modes_json(const std::vector<FittedMode>& modes, const char* key) {
  json a = json::array();
  for (const FittedMode& m : modes)
    a.push_back(std::string(key) == "freq_hz" ? m.freq_hz : m.damping);
  return a;
}

json rselection_json(const RSelection& s) {
  json r = json::array(), j = json::array(), c = json::array(), dp = json::array(),
       np = json::array(), per = json::array(), below = json::array(), above = json::array(),
       model = json::array();
  for (size_t i = 0; i < s.records.size(); ++i) per.push_back(json::array());
  const bool budget = s.criterion == "budget";
  for (const RScorePoint& p : s.points) {
    r.push_back(p.r);
    j.push_back(p.ok ? json(p.rms_ez) : json(nullptr));
    c.push_back(p.ok ? json(p.criterion) : json(nullptr));
    dp.push_back(p.ok && budget ? json(p.disturbance_rms) : json(nullptr));
    np.push_back(p.ok && budget ? json(p.noise_rms) : json(nullptr));
    below.push_back(p.ok && budget ? json(p.disturbance_below_rms) : json(nullptr));
    above.push_back(p.ok && budget ? json(p.disturbance_above_rms) : json(nullptr));
    model.push_back(p.ok && budget ? json(p.disturbance_model_rms) : json(nullptr));
    for (size_t i = 0; i < s.records.size(); ++i)
      per[i].push_back(p.ok && i < p.record_rms_ez.size() ? json(p.record_rms_ez[i])
                                                          : json(nullptr));
  }
  json out = {{"r", r},
              {"criterion_kind", s.criterion},
              {"criterion", c},
              {"rms_ez", j},
              {"record_rms_ez", per},
              {"chosen_r", s.r},
              {"noise_matched_r", s.r_noise_matched},
              {"at_edge", s.at_edge}};
  if (budget) {
    out["disturbance_rms"] = dp;
    out["noise_rms"] = np;
    out["disturbance_below_band_rms"] = below;
    out["disturbance_above_band_rms"] = above;
    out["disturbance_model_in_band_rms"] = model;
    out["beyond_band"] = {{"computed", s.beyond_band},
                          {"below_in_j", s.below_in_j},
                          {"above_in_j", s.above_in_j},
                          {"f_min_hz", s.f_min_hz}};
    out["budget_record"] = s.budget_record;
    out["band_hz"] = {s.band_lo_hz, s.band_hi_hz};
  }
  return out;
}

// J of ẑ_RB over the scored records (the same criterion as the observers', for reference).
double rb_criterion(const AutoResult& res, const std::vector<std::string>& scored) {
  double sum2 = 0.0, count = 0.0;
  for (const TimeDomainRun& run : res.runs) {
    if (std::find(scored.begin(), scored.end(), run.name) == scored.end()) continue;
    if (run.names.empty() || run.names.front() != "rb" || !run.has_z) continue;
    const double n = static_cast<double>(run.data().num_samples() - run.transient);
    sum2 += run.metrics.front().rms_ez * run.metrics.front().rms_ez * n;
    count += n;
  }
  return count > 0.0 ? std::sqrt(sum2 / count) : 0.0;
}

json observer_summary(const RSelection& s, const ObserverDesign& d) {
  return {{"r", s.r},
          {"r_noise_matched", s.r_noise_matched},
          {"r_at_grid_edge", s.at_edge},
          {"states", d.num_states()}};
}

RecordedValidation validation_of(const AutoResult& res, const std::vector<NamedRecord>& records,
                                 const std::string& title) {
  RecordedValidationInputs in;
  for (const NamedRecord& nr : records) in.records.emplace_back(nr.name, nr.record);
  in.observers.emplace_back("P1", LoadedObserver{res.observer_p1, observer_channels(res.p1.model)});
  in.observers.emplace_back("P2", LoadedObserver{res.observer_p2, observer_channels(res.p2.model)});
  in.models.emplace_back("P1", res.p1.model);
  in.models.emplace_back("P2", res.p2.model);
  in.frf = res.frf;
  in.T = res.T;
  in.title = title;
  RecordedValidationOptions vo;
  const TimeDomainRun& first = res.runs.front();
  vo.transient_s = static_cast<double>(first.transient) / first.data().fs_hz;
  vo.window_s = static_cast<double>(first.window) / first.data().fs_hz;
  return validate_recorded(in, vo);
}

}  // namespace

static json modes_with_std(const std::vector<FittedMode>& modes) {
  json out = json::array();
  for (const FittedMode& md : modes)
    out.push_back(
        {{"freq_hz", md.freq_hz},
         {"freq_std_hz", std::isfinite(md.freq_std_hz) ? json(md.freq_std_hz) : json(nullptr)},
         {"damping", md.damping},
         {"damping_std", std::isfinite(md.damping_std) ? json(md.damping_std) : json(nullptr)}});
  return out;
}

json order_search_json(const OrderSearchResult& order) {
  json orders = json::array();
  for (const OrderCandidate& c : order.table)
    orders.push_back({{"modes", c.num_modes},
                      {"cost", c.normalized_cost},
                      {"cost_ratio", c.cost_ratio},
                      {"fraction_within_bound", c.fraction_within_bound},
                      {"accepted", c.accepted},
                      {"verdict", c.verdict},
                      {"freq_hz", modes_json(c.modes, "freq_hz")},
                      {"damping", modes_json(c.modes, "damping")},
                      {"stable", bools(c.stable)},
                      {"physical", bools(c.physical)}});
  // The diagram: every pole of every order (order, frequency, damping, physical, stable,
  // cluster), the clusters that are modes, and the chosen model's modes.
  const StabilizationDiagram& sd = order.diagram;
  json poles = json::array(), clusters = json::array(), ranks = json::array();
  for (const DiagramPole& p : sd.poles)
    if (p.freq_hz <= 2.0 * sd.allowed_hz[1])
      poles.push_back(json::array(
          {p.order, p.freq_hz, p.damping, p.physical, p.stable,
           p.cluster >= 0 && sd.clusters[static_cast<size_t>(p.cluster)].mode ? p.cluster : -1}));
  for (Index c : sd.modes) {
    const PoleCluster& cl = sd.clusters[static_cast<size_t>(c)];
    clusters.push_back({{"id", c},
                        {"freq_hz", cl.freq_hz},
                        {"damping", cl.damping},
                        {"size", cl.size},
                        {"first_order", cl.first_order},
                        {"last_order", cl.last_order}});
  }
  json warnings = json::array();
  for (const std::string& w : order.p1().report.warnings) warnings.push_back("P1: " + w);
  if (order.fits.size() > 1)
    for (const std::string& w : order.chosen().report.warnings) warnings.push_back("P2: " + w);
  for (const RankScore& r : order.rank_scores)
    ranks.push_back({{"rank", r.rank}, {"cost", r.normalized_cost}, {"accepted", r.accepted}});
  json diagram = {{"method", "pLSCF"},
                  {"references", sd.references},
                  {"orders", sd.orders.empty()
                                 ? json::array()
                                 : json::array({sd.orders.front().order, sd.orders.back().order})},
                  {"allowed_hz", json::array({sd.allowed_hz[0], sd.allowed_hz[1]})},
                  {"min_cluster_size", sd.min_cluster_size},
                  {"pole_columns",
                   json::array({"order", "freq_hz", "damping", "physical", "stable", "cluster"})},
                  {"poles", poles},
                  {"clusters", clusters},
                  {"rule", sd.rule}};
  return {{"band_hz", json::array({order.band_hz[0], order.band_hz[1]})},
          {"chosen", order.chosen_modes},
          {"rigid_rank", order.rigid_rank},
          {"rank_decision", order.rank_decision},
          {"rank_scores", ranks},
          {"rule", order.rule},
          {"decision", order.decision},
          {"diagram", diagram},
          {"modes", modes_with_std(order.chosen().report.modes)},
          {"warnings", warnings},
          {"orders", orders}};
}

namespace {

// What the summary says about the FRF and the fits' basis (both kinds of run).
json frf_summary(const AutoResult& res) {
  json kinds = json::array();
  for (OutputKind k : res.frf.output_kinds) kinds.push_back(output_kind_name(k));
  return {{"records", res.frf_records},
          {"lines", res.frf.frf.num_frequencies()},
          {"periods", res.frf.periods},
          {"transient_periods", res.frf.transient_periods},
          {"fs_hz", res.frf.fs_hz},
          {"method", res.frf_method},
          {"variance_source", frf_variance_source_name(res.frf.variance_source)},
          {"input_kind", input_kind_name(res.frf.input_kind)},
          {"output_kinds", kinds},
          {"unit", "m/N"}};
}

// Step 6 of one observer (AutoAls): summary observers.<P>.als and the report's table row.
json als_json(const AutoAls& a, const AlsOptions& o) {
  json j;
  j["ran"] = a.ran;
  if (!a.ran) {
    j["reason"] = a.reason;
    return j;
  }
  const AlsEstimate& e = a.estimate;
  j["records"] = a.records;
  j["lags"] = e.lags;
  j["samples"] = e.samples;
  j["q"] = e.q;
  j["q_std_error"] = e.q_scale_std_error * (e.q_scale > 0 ? e.q / e.q_scale : 0.0);
  j["q_resolved"] = e.q_resolved;
  j["q_records"] = a.q_records;
  j["group_q"] = to_json(e.group_q);
  j["q_s"] = e.q_s;
  j["R"] = to_json(Vector(e.R.diagonal()));
  j["sigma_m"] = to_json(e.sigma_m);
  j["condition"] = e.condition;
  j["relative_residual"] = e.relative_residual;
  j["whiteness_p"] = a.whiteness.p;
  j["white"] = a.whiteness.white;
  j["whiteness_lags"] = a.whiteness.lags;
  j["whiteness_level"] = o.level;
  j["max_autocorrelation"] = a.whiteness.max_autocorrelation;
  j["autocorrelation_band"] = a.whiteness.band;
  j["designed_whiteness_p"] = a.designed_whiteness.p;
  j["designed_max_autocorrelation"] = a.designed_whiteness.max_autocorrelation;
  j["redesign_r"] = a.redesigned.tuning.R.size() ? to_json(Vector(a.redesigned.tuning.R.diagonal()))
                                                 : json(nullptr);
  if (a.predicted_std_ez.size()) {
    j["predicted_std_ez"] = a.predicted_std_ez(0);
    j["measured_std_ez"] = a.measured_std_ez(0);
    j["z_records"] = a.z_records;
  } else {
    j["predicted_std_ez"] = j["measured_std_ez"] = nullptr;
  }
  return j;
}

// An identification-only run (run_auto_frf, or records of velocities or accelerations): the
// fits, the stabilization table and the FRF with the models for the report; no records.
AutoDocuments identification_documents(const AutoResult& res, const std::string& title) {
  AutoDocuments out;
  json& S = out.summary;
  S["identification_only"] = true;
  S["skipped"] = res.skipped;
  S["rigid_rank"] = res.p1.report.rigid_rank;
  S["modes"] = res.order.chosen_modes;
  S["modes_hz"] = modes_json(res.p2.report.modes, "freq_hz");
  S["modes_damping"] = modes_json(res.p2.report.modes, "damping");
  S["fit_basis"] = res.sampled_zoh ? "zoh" : "continuous";
  S["order_search"] = {{"decision", res.order.decision}, {"rule", res.order.rule}};
  S["frf"] = frf_summary(res);
  S["warnings"] = res.warnings;
  json& D = out.data;
  D["title"] = title;
  D["source"] = "recorded";
  D["frf"] = frf_section(res.frf);
  const std::vector<std::pair<std::string, StandardPlant>> models = {{"P1", res.p1.model},
                                                                     {"P2", res.p2.model}};
  ModelResponses mr;
  if (res.sampled_zoh) {
    mr = model_responses(models, res.frf.fs_hz);
  } else {  // continuous models on the FRF's band
    const Vector& f = res.frf.frf.freq_hz();
    mr.freq_hz = logspace_hz(std::max(f(0) / 2.0, 1e-3), 1.5 * f(f.size() - 1), 400);
    for (const auto& [n, m] : models)
      mr.models.emplace_back(n, frequency_response(m.system(), mr.freq_hz));
  }
  D["models"]["freq_hz"] = to_json(mr.freq_hz);
  for (size_t i = 0; i < mr.models.size(); ++i) {
    D["models"][mr.models[i].first] = frf_parts(mr.models[i].second);
    D["models"][mr.models[i].first]["states"] = models[i].second.nx();
  }
  if (!res.order.table.empty()) D["stabilization"] = order_search_json(res.order);
  return out;
}

}  // namespace

AutoDocuments auto_documents(const AutoResult& res, const std::vector<NamedRecord>& records,
                             const std::string& title) {
  if (res.identification_only) return identification_documents(res, title);
  AutoDocuments out;
  const RecordedValidation val = validation_of(res, records, title);
  out.validation = val.summary;
  out.data = val.data;
  json& S = out.summary;
  S["rigid_rank"] = res.p1.report.rigid_rank;
  S["modes"] = res.order.chosen_modes;
  S["modes_hz"] = modes_json(res.p2.report.modes, "freq_hz");
  S["modes_damping"] = modes_json(res.p2.report.modes, "damping");
  S["noise_m"] = to_json(res.noise_m);
  S["noise_source"] = res.noise_source;
  S["observers"]["P1"] = observer_summary(res.r_p1, res.observer_p1);
  S["observers"]["P2"] = observer_summary(res.r_p2, res.observer_p2);
  S["observers"]["P2"]["modes"] = static_cast<Index>(res.p2.report.modes.size());
  S["observers"]["P1"]["als"] = als_json(res.als_p1, res.als_options);
  S["observers"]["P2"]["als"] = als_json(res.als_p2, res.als_options);
  out.data["als"] = {{"P1", S["observers"]["P1"]["als"]}, {"P2", S["observers"]["P2"]["als"]}};
  S["order_search"] = {{"decision", res.order.decision},
                       {"rule", res.order.rule},
                       {"rank_decision", res.order.rank_decision}};
  S["order_search"]["p2_modes"] = modes_with_std(res.p2.report.modes);
  S["order_search"]["p1_warnings"] = res.p1.report.warnings;
  S["order_search"]["p2_warnings"] = res.p2.report.warnings;
  S["frf"] = frf_summary(res);
  S["fit_basis"] = res.sampled_zoh ? "zoh" : "continuous";
  S["records"] = val.summary.value("records", json::object());
  if (val.summary.contains("d_to_ez")) S["d_to_ez"] = val.summary["d_to_ez"];
  S["warnings"] = res.warnings;
  // Report data: the stabilization diagram, the noise, the measured trade-off.
  json& D = out.data;
  D["stabilization"] = order_search_json(res.order);
  json ch = json::array();
  for (const Channel& c : res.p1.model.system().outputs())
    if (c.group == "y") ch.push_back(c.name);
  D["noise"] = {{"channels", ch}, {"sigma_m", to_json(res.noise_m)}, {"source", res.noise_source}};
  if (res.frf.noise_band_hz.size() == 2) D["noise"]["band_hz"] = to_json(res.frf.noise_band_hz);
  D["tradeoff_measured"] = {{"records", res.r_p1.records},
                            {"rb", {{"rms_ez", rb_criterion(res, res.r_p1.records)}}},
                            {"P1", rselection_json(res.r_p1)},
                            {"P2", rselection_json(res.r_p2)}};
  S["rb_criterion_rms_ez"] = D["tradeoff_measured"]["rb"]["rms_ez"];
  S["r_criterion"] = res.r_p2.criterion;
  const MeasuredErrorBudget& b = res.budget;
  for (size_t i = 0; i < b.names.size(); ++i) {
    const Index ii = static_cast<Index>(i);
    const double noise = budget_noise_rms(b.scatter_rms(ii), res.z_noise_m);
    json e = {{"disturbance_rms", b.disturbance_rms(ii)},
              {"noise_rms", noise},
              {"total_rms", std::hypot(b.disturbance_rms(ii), noise)}};
    // The observers' parts beyond the excited band at their chosen r (the model's; ẑ_RB has
    // no r and its error depends on the controller there, so it keeps the measured band).
    const RSelection* sel =
        b.names[i] == "P1" ? &res.r_p1 : (b.names[i] == "P2" ? &res.r_p2 : nullptr);
    if (sel) {
      for (const RScorePoint& p : sel->points) {
        if (p.r != sel->r || !p.ok) continue;
        e["disturbance_below_band_rms"] = p.disturbance_below_rms;
        e["disturbance_above_band_rms"] = p.disturbance_above_rms;
        e["disturbance_model_in_band_rms"] = p.disturbance_model_rms;
        e["j_rms"] = p.criterion;
      }
    }
    S["error_budget"][b.names[i]] = e;
    if (b.names[i] == "rb") D["tradeoff_measured"]["rb"].update(e);
  }
  if (!b.names.empty()) {
    S["error_budget"]["record"] = res.r_p2.budget_record;
    S["error_budget"]["band_hz"] = {b.f_min_hz, b.f_max_hz};
    S["error_budget"]["q"] = D["tradeoff_measured"]["q"] = res.q;
    S["error_budget"]["below_band_in_j"] = res.r_p2.below_in_j;
    S["error_budget"]["above_band_in_j"] = res.r_p2.above_in_j;
    S["error_budget"]["f_min_hz"] = res.r_p2.f_min_hz;
  }
  return out;
}

void write_auto_outputs(const std::filesystem::path& dir, const AutoResult& res,
                        const AutoDocuments& doc) {
  // The report is rendered first: it is the step most likely to refuse its input.
  const std::string html = render_report(doc.data);
  save_frf(dir / "frf.json", res.frf);
  save_model(dir / "p1.json", res.p1.model, &res.p1.report);
  save_model(dir / "p2.json", res.p2.model, &res.p2.report,
             res.order.table.empty() ? nullptr : &res.order);
  if (res.identification_only) {  // no observers, no validation (AutoResult::skipped)
    write_file_atomic(dir / "report.html", html);
    write_file_atomic(dir / "summary.json", doc.summary.dump(2) + "\n");
    return;
  }
  save_observer(dir / "observer_p1.json", res.observer_p1, observer_channels(res.p1.model));
  save_observer(dir / "observer_p2.json", res.observer_p2, observer_channels(res.p2.model));
  write_file_atomic(dir / "validation.json", doc.validation.dump(2) + "\n");
  write_file_atomic(dir / "report.html", html);
  json summary = doc.summary;
  write_file_atomic(dir / "summary.json", summary.dump(2) + "\n");
}

}  // namespace poise
