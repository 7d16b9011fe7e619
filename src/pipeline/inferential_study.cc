// The inferential-control study on the virtual stage (see inferential_study.h).
#include "poise/pipeline/inferential_study.h"

#include <cmath>

#include "hood_forces.h"
#include "poise/core/discretize.h"
#include "poise/core/error.h"

namespace poise {

void InferentialStudyOptions::validate() const {
  POISE_THROW_UNLESS(std::isfinite(disturbance_n), "inferential.disturbance_n: expected finite");
  POISE_THROW_UNLESS(
      run_s > 0 && transient_s >= 0 && window_s > 0 && transient_s + window_s < run_s,
      "inferential: expected run_s > transient_s + window_s, window_s > 0");
  POISE_THROW_UNLESS(std::isfinite(sensor_noise_m) && sensor_noise_m >= 0,
                     "inferential.sensor_noise_m: expected ≥ 0");
  POISE_THROW_UNLESS(
      std::isfinite(move_height_m) && move_duration_s > 0 && transient_s + move_duration_s < run_s,
      "inferential: expected a finite move height and 0 < move_duration_s < "
      "run_s − transient_s");
  POISE_THROW_UNLESS(margin_points >= 2, "inferential.margin_points: expected ≥ 2");
  design.validate();
}

const InferentialLoopResult& InferentialStudy::loop(const std::string& name) const {
  for (const InferentialLoopResult& l : loops)
    if (l.name == name) return l;
  throw InvalidArgument("inferential study: no loop named '" + name + "'");
}

InferentialStudy study_inferential_control(const Stage& stage,
                                           const std::vector<const ObserverDesign*>& observers,
                                           const std::vector<std::string>& names,
                                           const InferentialStudyOptions& o, const FrfEstimate* frf,
                                           const StandardPlant* frf_model) {
  o.validate();
  o.loop.validate();
  o.compensated.validate();
  POISE_THROW_UNLESS(observers.size() == names.size(),
                     "inferential study: expected one name per observer");
  const double fs = stage.config().fs_hz, ts = 1.0 / fs;
  InferentialStudy st;
  st.ts = ts;
  const Index N = static_cast<Index>(std::llround(o.run_s * fs));
  st.transient = static_cast<Index>(std::llround(o.transient_s * fs));
  st.window = std::max<Index>(1, static_cast<Index>(std::llround(o.window_s * fs)));

  std::vector<InferentialScenario> sc;
  for (const auto& [name, d] : pipeline_detail::hood_forces(o.disturbance_n))
    sc.push_back({.name = name, .disturbance = d});
  InferentialScenario move;
  move.name = "setpoint";
  move.move_height_m = o.move_height_m;
  move.move_start_s = o.transient_s;
  move.move_duration_s = o.move_duration_s;
  sc.push_back(move);
  for (const auto& s : sc) st.scenarios.push_back(s.name);

  const StateSpace P = c2d(stage.standard_plant().system(), ts);
  const DofFeedback fb = DofFeedback::from_stage(stage);
  const Vector grid = margin_grid(
      ts, stage.modes_hz(), stage.damping().tail(stage.num_flexible_modes()), o.margin_points);
  // The rigid body of the true plant: the feedforward a perfect model would give.
  const Matrix true_m_inv =
      rigid_body_mass_inverse(stage.standard_plant().system().select("u", "y"));
  st.true_feedforward_gain = acceleration_feedforward_gain(fb, true_m_inv);
  st.true_mass = controlled_mass_matrix(fb, true_m_inv);
  st.feedforward_shift_s = feedforward_time_shift_s(fb);
  const auto add_with = [&](const std::string& name, const DofFeedback& loop_fb,
                            const ObserverDesign* obs, const InferentialOptions& variant,
                            bool feedforward, InferentialLoopResult l) {
    l.name = name;
    if (obs && !obs->ok()) {
      l.stability.message = "the observer design failed: " + obs->message;
      st.loops.push_back(std::move(l));
      return;
    }
    InferentialOptions v = variant;
    if (feedforward) {
      // M from the model the observer was designed on (P1 or P2): its M_inv, u → y.
      const AugmentedPlant& p = obs->plant;
      const Matrix Dyu = p.Dyu.size() ? p.Dyu : Matrix::Zero(p.Cy.rows(), p.Bu.cols());
      const Matrix m_inv = rigid_body_mass_inverse(StateSpace(p.A, p.Bu, p.Cy, Dyu));
      l.feedforward_mass = controlled_mass_matrix(loop_fb, m_inv);
      l.feedforward_gain = acceleration_feedforward_gain(loop_fb, m_inv);
      v.acceleration_feedforward = l.feedforward_gain;
    }
    l.controller = inferential_controller(loop_fb, obs, v);
    l.stability = loop_stability(P, l.controller, grid);
    if (frf) {
      FrfCheckOptions co;
      co.frf_name = "the measured FRF";
      co.controller_name = "loop " + name;
      l.frf_check = check_loop_on_frf(*frf, l.controller, frf_model, co);
    }
    if (l.stability.stable) {
      const StateSpace cl = close_inferential_loop(P, l.controller);
      for (const InferentialScenario& s : sc)
        l.runs.push_back(run_inferential(cl, s, N, o.sensor_noise_m, o.seed, st.transient,
                                         st.window, st.feedforward_shift_s));
    }
    st.loops.push_back(std::move(l));
  };
  const auto add = [&](const std::string& name, const ObserverDesign* obs,
                       const InferentialOptions& variant,
                       bool feedforward) { add_with(name, fb, obs, variant, feedforward, {}); };
  add("conventional", nullptr, {}, false);
  for (size_t i = 0; i < observers.size(); ++i) add(names[i], observers[i], o.loop, false);
  if (o.with_compensation)
    for (size_t i = 0; i < observers.size(); ++i)
      add(names[i] + "_dob", observers[i], o.compensated, false);
  if (o.with_feedforward)
    for (size_t i = 0; i < observers.size(); ++i) add(names[i] + "_ff", observers[i], o.loop, true);
  if (o.with_design) {
    // The stage's controllers are the baseline shapes; the design runs on each observer's model.
    const std::array<DofControllerShape, 3> base = {stage.dof_controller_shape(0),
                                                    stage.dof_controller_shape(1),
                                                    stage.dof_controller_shape(2)};
    for (size_t i = 0; i < observers.size(); ++i) {
      const ObserverDesign* obs = observers[i];
      if (!obs->ok()) {
        for (const char* suffix : {"_design", "_design_dob", "_design_ff"})
          add(names[i] + suffix, obs, o.loop, false);
        continue;
      }
      InferentialLoopResult l;
      l.design = design_inferential_loop(fb, base, *obs, o.loop, o.design);
      const DofFeedback& dfb = l.design->feedback;
      add_with(names[i] + "_design", dfb, obs, o.loop, false, l);
      InferentialLoopResult c = l;
      c.compensation = design_compensation(dfb, fb, *obs, o.loop, o.design);
      const InferentialOptions copt = c.compensation->options;
      add_with(names[i] + "_design_dob", dfb, obs, copt, false, c);
      add_with(names[i] + "_design_ff", dfb, obs, o.loop, true, l);
    }
  }
  return st;
}

}  // namespace poise
