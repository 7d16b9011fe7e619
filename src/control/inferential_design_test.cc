// The designed inferential loop on the default stage:
//   - a shape's controller meets its normalization |C P(jω_c)| = 1 on the rigid body and its
//     notch depth ζ_z/ζ_p;
//   - designed on a reduced model (the rigid body, the first flexible mode and the static
//     compliance of the others: the observer's model, not the plant), the loop meets the
//     specification on that model and, checked on the true plant with all modes, halves the 10 Hz
//     POI error of the conventional loop with modulus margins ≥ 0.4 at the plant input and output
//     and no more than 1.1× at 140 Hz;
//   - the sized d̂ compensation keeps its margin where the full cancellation does not;
//   - the refusals.
#include "poise/control/inferential_design.h"

#include <gtest/gtest.h>

#include <cmath>

#include "poise/core/discretize.h"
#include "poise/core/error.h"
#include "poise/core/frf.h"

namespace poise {
namespace {

const Stage& default_stage() {
  static const Stage s(default_stage_config());
  return s;
}

std::array<DofControllerShape, 3> stage_shapes(const Stage& s) {
  return {s.dof_controller_shape(0), s.dof_controller_shape(1), s.dof_controller_shape(2)};
}

// A reduced model as identification gives one (P2 of the demo): the rigid body, the first
// flexible mode and the static compliance of the others, D = −C₂ A₂⁻¹ B₂ over the modes
// left out (the stage's states come in pairs [q, q̇] per mode, the three rigid modes first).
StandardPlant reduced_model(const Stage& s) {
  const StandardPlant full = s.standard_plant();
  const Index keep = 2 * (3 + 1), n = full.nx();
  const Matrix A2 = full.A().bottomRightCorner(n - keep, n - keep);
  const Matrix B2 = full.system().B().bottomRows(n - keep);
  const Matrix C2 = full.system().C().rightCols(n - keep);
  const Matrix D = -C2 * A2.fullPivLu().solve(B2);
  const Index nu = full.nu(), ny = full.ny();
  return StandardPlant::from_blocks(
      full.A().topLeftCorner(keep, keep), full.Bu().topRows(keep), full.Bd().topRows(keep),
      full.Cy().leftCols(keep), full.Cz().leftCols(keep), D.topLeftCorner(ny, nu),
      D.topRightCorner(ny, 1), D.bottomLeftCorner(1, nu), D.bottomRightCorner(1, 1));
}

// The observer on the reduced model.
const ObserverDesign& reduced_observer() {
  static const ObserverDesign d = [] {
    const Stage& s = default_stage();
    ObserverTuning t;
    t.r = 3e-22;
    return observer(reduced_model(s), DisturbanceModel::integrator(1), t, 1.0 / s.config().fs_hz);
  }();
  return d;
}

const InferentialDesign& reduced_design() {
  static const InferentialDesign d = [] {
    const Stage& s = default_stage();
    return design_inferential_loop(DofFeedback::from_stage(s), stage_shapes(s), reduced_observer(),
                                   {.blend_hz = 20.0});
  }();
  return d;
}

// |z/d| of a controller on the true plant at f (Hz).
double true_poi_response(const StateSpace& k, double f_hz) {
  const Stage& s = default_stage();
  const StateSpace P = c2d(s.standard_plant().system(), 1.0 / s.config().fs_hz);
  const StateSpace cl = close_inferential_loop(P, k).select("d", "z");
  Vector f(1);
  f << f_hz;
  return std::abs(frequency_response(cl, f).at(0)(0, 0));
}

LoopStability true_stability(const StateSpace& k) {
  const Stage& s = default_stage();
  const double ts = 1.0 / s.config().fs_hz;
  return loop_stability(c2d(s.standard_plant().system(), ts), k,
                        margin_grid(ts, s.modes_hz(), s.damping().tail(s.num_flexible_modes())));
}

TEST(DofControllerShape, NormalizedOnTheRigidBodyWithItsNotchDepth) {
  DofControllerShape shape;
  shape.bandwidth_hz = 41.0;
  shape.integrator_ratio = 0.03;
  shape.lead_ratio = 5.0;
  shape.lowpass_ratio = 20.0;
  const double m = 12.5, fs = 10000.0;
  Vector f(1);
  f << shape.bandwidth_hz;
  const StateSpace c = discrete_dof_controller(shape, m, fs);
  const double wc = 2 * M_PI * shape.bandwidth_hz;
  // Tustin pre-warped at ω_c: exact there, so |C(e^{jω_c Ts})| = m ω_c².
  EXPECT_NEAR(std::abs(frequency_response(c, f).at(0)(0, 0)) / (m * wc * wc), 1.0, 1e-9);
  // A notch at 250 Hz: the response there falls by about ζ_z/ζ_p = 0.05 (the gain is normalized
  // again at ω_c, and the notch's far skirts shift it by a few per cent).
  DofControllerShape notched = shape;
  notched.notch_hz = 250.0;
  f << 250.0;
  const double ratio =
      std::abs(frequency_response(discrete_dof_controller(notched, m, fs), f).at(0)(0, 0)) /
      std::abs(frequency_response(c, f).at(0)(0, 0));
  EXPECT_GT(ratio, 0.04);
  EXPECT_LT(ratio, 0.06);
  DofControllerShape bad = shape;
  bad.lowpass_ratio = 200.0;  // 8.2 kHz > fs/2
  EXPECT_THROW(discrete_dof_controller(bad, m, fs), InvalidArgument);
  bad = shape;
  bad.lead_ratio = 0.5;
  EXPECT_THROW(discrete_dof_controller(bad, m, fs), InvalidArgument);
  EXPECT_THROW(discrete_dof_controller(shape, -1.0, fs), InvalidArgument);
}

TEST(InferentialDesign, MeetsTheSpecOnTheModelAndHalvesThe10HzErrorOnTheTruePlant) {
  const InferentialDesign& d = reduced_design();
  ASSERT_TRUE(d.ok()) << d.message;
  EXPECT_LE(d.evaluations, d.spec.max_evaluations);
  // On the model: the specification.
  EXPECT_LE(d.model.target_ratio, d.spec.target_ratio);
  EXPECT_LE(d.model.low_ratio, 1.0);
  EXPECT_GE(d.model.stability.modulus_margin, d.spec.modulus_margin);
  EXPECT_GE(d.model.stability.modulus_margin_output, d.spec.modulus_margin);
  // The baseline controllers in the same loop: ẑ feedback alone leaves the 10 Hz error.
  EXPECT_GT(d.baseline.target_ratio, 0.9);
  // The notches are the baseline's, the ratios shared.
  const Stage& s = default_stage();
  for (Index j = 0; j < 3; ++j) {
    EXPECT_EQ(d.shapes[static_cast<size_t>(j)].notch_hz, s.notch_hz()(j));
    EXPECT_EQ(d.shapes[static_cast<size_t>(j)].lead_ratio, d.shapes[0].lead_ratio);
  }
  // On the true plant, all modes: the figures.
  const StateSpace k = inferential_controller(d.feedback, &reduced_observer(), {.blend_hz = 20.0});
  const StateSpace k0 = inferential_controller(DofFeedback::from_stage(s), nullptr);
  const LoopStability st = true_stability(k);
  ASSERT_TRUE(st.stable) << st.message;
  EXPECT_GE(st.modulus_margin, 0.4);
  EXPECT_GE(st.modulus_margin_output, 0.4);
  EXPECT_LE(true_poi_response(k, 10.0), 0.5 * true_poi_response(k0, 10.0));
  EXPECT_LE(true_poi_response(k, 140.0), 1.1 * true_poi_response(k0, 140.0));
}

TEST(InferentialDesign, TheModelsDisturbanceInputPredictsThe140HzRatioOfTheHoodForce) {
  // ρ(140 Hz) of the designed loop on the model: with the rigid-body force it leaves out the
  // hood force's local effect on the plate, with the model's d input it holds it; the plant's
  // ratio (the hood force at its point) is nearer the second.
  const Stage& s = default_stage();
  const InferentialDesign& d = reduced_design();
  const DofFeedback base = DofFeedback::from_stage(s);
  const InferentialOptions loop{.blend_hz = 20.0};
  InferentialDesignSpec spec;
  spec.force = DesignForce::kModelDisturbance;
  const DesignFigures with_d =
      design_figures(d.feedback, base, &reduced_observer(), loop, reduced_observer(), spec);
  spec.force = DesignForce::kRigidBody;
  const DesignFigures rigid =
      design_figures(d.feedback, base, &reduced_observer(), loop, reduced_observer(), spec);
  const double plant =
      true_poi_response(inferential_controller(d.feedback, &reduced_observer(), loop), 140.0) /
      true_poi_response(inferential_controller(base, nullptr), 140.0);
  EXPECT_LT(std::abs(with_d.above_ratio - plant), 0.75 * std::abs(rigid.above_ratio - plant))
      << with_d.above_ratio << " " << rigid.above_ratio << " " << plant;
}

TEST(InferentialDesign, SizedCompensationKeepsTheMarginTheFullOneLoses) {
  const Stage& s = default_stage();
  const InferentialDesign& d = reduced_design();
  const DofFeedback base = DofFeedback::from_stage(s);
  const InferentialOptions loop{.blend_hz = 20.0};
  const CompensationDesign c = design_compensation(d.feedback, base, reduced_observer(), loop);
  ASSERT_EQ(c.status, DesignStatus::kMet) << c.message;
  EXPECT_TRUE(c.options.compensate_disturbance);
  EXPECT_GT(c.options.compensation_gain, 0.0);
  EXPECT_LT(c.options.compensation_gain, 1.0);
  EXPECT_GE(std::min(c.model.stability.modulus_margin, c.model.stability.modulus_margin_output),
            d.spec.compensation_margin);
  // It adds rejection at 10 Hz on the model.
  EXPECT_LT(c.model.target_ratio, d.model.target_ratio);
  // The full cancellation at the same corner loses the output side (the saddle pattern of the
  // sensors read as a hood force), on the model and on the true plant.
  InferentialOptions full = c.options;
  full.compensation_gain = 1.0;
  const DesignFigures f =
      design_figures(d.feedback, base, &reduced_observer(), full, reduced_observer(), d.spec);
  EXPECT_LT(f.stability.modulus_margin_output, 0.2);
  const LoopStability st_full =
      true_stability(inferential_controller(d.feedback, &reduced_observer(), full));
  EXPECT_LT(st_full.modulus_margin_output, 0.2);
  // The sized one keeps 0.4 on the true plant.
  const LoopStability st =
      true_stability(inferential_controller(d.feedback, &reduced_observer(), c.options));
  ASSERT_TRUE(st.stable) << st.message;
  EXPECT_GE(st.modulus_margin, 0.4);
  EXPECT_GE(st.modulus_margin_output, 0.4);
}

TEST(InferentialDesign, ReportsAMissedSpecificationAndRefusesBadSettings) {
  const Stage& s = default_stage();
  const DofFeedback fb = DofFeedback::from_stage(s);
  InferentialDesignSpec spec;
  spec.target_ratio = 0.01;  // out of reach
  spec.max_evaluations = 3;
  const InferentialDesign d =
      design_inferential_loop(fb, stage_shapes(s), reduced_observer(), {.blend_hz = 20.0}, spec);
  EXPECT_EQ(d.status, DesignStatus::kNotMet);
  EXPECT_NE(d.message.find("ratio at 10 Hz"), std::string::npos) << d.message;
  EXPECT_EQ(d.evaluations, 3);
  const auto refused = [&](InferentialDesignSpec bad, const std::string& name) {
    try {
      design_inferential_loop(fb, stage_shapes(s), reduced_observer(), {}, bad);
      ADD_FAILURE() << name << " accepted";
    } catch (const InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  };
  InferentialDesignSpec bad;
  bad.target_hz = 0.0;
  refused(bad, "design.target_hz");
  bad = {};
  bad.above_hz = 5.0;
  refused(bad, "design.above_hz");
  bad = {};
  bad.low_hz = 20.0;  // above the target
  refused(bad, "design.low_hz");
  bad = {};
  bad.modulus_margin = 1.5;
  refused(bad, "design.modulus_margin");
  bad = {};
  bad.compensation_hz = {-3.0};
  refused(bad, "design.compensation_hz");
  InferentialOptions o;
  o.compensation_gain = 2.0;
  EXPECT_THROW(o.validate(), InvalidArgument);
}

}  // namespace
}  // namespace poise
