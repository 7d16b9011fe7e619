// The inferential-control study as JSON (see inferential_output.h).
#include "poise/io/inferential_output.h"

#include "json_util.h"
#include "poise/io/frf_check_output.h"

namespace poise {

using nlohmann::json;
using namespace io_detail;

namespace {
// The output direction is reported below this output margin (as FrfCheckOptions).
constexpr double kDirectionBelow = 0.5;
// A loop's figures on the observer's model (design_figures).
json figures_json(const DesignFigures& f) {
  return {{"target_ratio", f.target_ratio},
          {"above_ratio", f.above_ratio},
          {"low_ratio", f.low_ratio},
          {"stable", f.stability.stable},
          {"modulus_margin_input", f.stability.modulus_margin},
          {"modulus_margin_input_hz", f.stability.modulus_margin_hz},
          {"modulus_margin_output", f.stability.modulus_margin_output},
          {"modulus_margin_output_hz", f.stability.modulus_margin_output_hz}};
}
}  // namespace

json design_json(const InferentialDesign& d) {
  json j;
  j["status"] = design_status_name(d.status);
  if (!d.message.empty()) j["message"] = d.message;
  j["spec"] = {
      {"target_hz", d.spec.target_hz},
      {"target_ratio", d.spec.target_ratio},
      {"above_hz", d.spec.above_hz},
      {"modulus_margin", d.spec.modulus_margin},
      {"force", d.spec.force == DesignForce::kRigidBody ? "rigid_body" : "model_disturbance"}};
  json& sh = j["shapes"];
  for (size_t k = 0; k < 3; ++k) {
    const DofControllerShape& s = d.shapes[k];
    sh.push_back({{"dof", k == 0   ? "heave"
                          : k == 1 ? "roll"
                                   : "pitch"},
                  {"bandwidth_hz", s.bandwidth_hz},
                  {"integrator_ratio", s.integrator_ratio},
                  {"lead_ratio", s.lead_ratio},
                  {"lowpass_ratio", s.lowpass_ratio},
                  {"notch_hz", s.notch_hz}});
  }
  j["model"] = figures_json(d.model);
  j["baseline_model"] = figures_json(d.baseline);
  j["evaluations"] = d.evaluations;
  return j;
}

InferentialDocuments inferential_documents(const InferentialStudy& st) {
  InferentialDocuments docs;
  json& S = docs.summary;
  json& D = docs.data;
  const double fs = 1.0 / st.ts;
  const Index max_points = 3000;
  S["transient_s"] = st.transient / fs;
  S["window_s"] = st.window / fs;
  for (const InferentialLoopResult& l : st.loops) {
    const LoopStability& s = l.stability;
    json& L = S["loops"][l.name];
    L["stable"] = s.stable;
    L["modulus_margin"] = s.freq_hz.size() ? json(s.modulus_margin) : json(nullptr);
    L["modulus_margin_hz"] = s.freq_hz.size() ? json(s.modulus_margin_hz) : json(nullptr);
    L["max_abs_pole"] = s.freq_hz.size() ? json(s.max_abs_pole) : json(nullptr);
    // Both sides (docs/method.md §8): modulus_margin stays the input side's.
    L["modulus_margin_input"] = L["modulus_margin"];
    L["modulus_margin_input_hz"] = L["modulus_margin_hz"];
    L["modulus_margin_output"] = s.freq_hz.size() ? json(s.modulus_margin_output) : json(nullptr);
    L["modulus_margin_output_hz"] =
        s.freq_hz.size() ? json(s.modulus_margin_output_hz) : json(nullptr);
    if (s.freq_hz.size() && s.modulus_margin_output < kDirectionBelow)
      L["output_direction"] = direction_json(s);
    if (l.frf_check) L["frf_check"] = frf_check_json(*l.frf_check);
    L["states"] = l.controller.num_states();
    if (l.feedforward_gain.size()) {
      // Setpoint acceleration feedforward: the gain, the model's masses against the true ones.
      json& F = L["feedforward"];
      F["gain"] = to_json(l.feedforward_gain);
      F["true_gain"] = to_json(st.true_feedforward_gain);
      F["gain_relative_error"] =
          (l.feedforward_gain - st.true_feedforward_gain).norm() / st.true_feedforward_gain.norm();
      F["mass_kg"] = l.feedforward_mass(0, 0);
      F["true_mass_kg"] = st.true_mass(0, 0);
      F["mass_matrix"] = matrix_json(l.feedforward_mass);
      F["true_mass_matrix"] = matrix_json(st.true_mass);
      F["a_ref_shift_s"] = st.feedforward_shift_s;
    }
    if (l.design) L["design"] = design_json(*l.design);
    if (l.compensation) {
      // The d̂ compensation sized to keep the margins (design_compensation).
      const CompensationDesign& c = *l.compensation;
      json& C = L["compensation"];
      C["status"] = design_status_name(c.status);
      if (!c.message.empty()) C["message"] = c.message;
      C["gain"] = c.options.compensate_disturbance ? c.options.compensation_gain : 0.0;
      C["corner_hz"] =
          c.options.compensate_disturbance ? json(c.options.compensation_hz) : json(nullptr);
      C["model"] = figures_json(c.model);
    }
    if (!s.message.empty()) L["message"] = s.message;
    if (s.freq_hz.size()) {
      // Every loop is checked on the same grid.
      if (!D["sensitivity"].contains("freq_hz"))
        D["sensitivity"]["freq_hz"] = decimated(s.freq_hz, 4000);
      D["sensitivity"][l.name] = decimated(s.sensitivity_max, 4000);
      if (!D["sensitivity_output"].contains("freq_hz"))
        D["sensitivity_output"]["freq_hz"] = D["sensitivity"]["freq_hz"];
      D["sensitivity_output"][l.name] = decimated(s.sensitivity_output_max, 4000);
    }
    for (size_t k = 0; k < st.scenarios.size(); ++k) {
      json& R = S["runs"][st.scenarios[k]][l.name];
      if (k >= l.runs.size()) {
        R = {{"rms_z", nullptr}, {"max_abs_ma", nullptr}, {"rms_z_hat", nullptr}};
        continue;
      }
      const InferentialRun& r = l.runs[k];
      R = {{"rms_z", r.rms_z}, {"max_abs_ma", r.max_abs_ma}, {"rms_z_hat", r.rms_z_hat}};
      json& T = D["runs"][st.scenarios[k]];
      if (!T.contains("t")) {
        Vector t(r.z_error.size());
        for (Index i = 0; i < t.size(); ++i) t(i) = i / fs;
        T["t"] = decimated(t, max_points);
        T["setpoint"] = decimated(r.setpoint, max_points);
      }
      T["z_error"][l.name] = decimated(r.z_error, max_points);
    }
  }
  D["transient_s"] = S["transient_s"];
  D["loops"] = S["loops"];
  D["metrics"] = S["runs"];
  return docs;
}

}  // namespace poise
