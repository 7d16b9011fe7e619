// The loop check on a measured FRF against the check on the true plant, on the beam of
// tests/support/beam_system.h (two rigid-body modes, flexible modes at 87, 163 and 241 Hz, its
// own lead controllers with the computational delay, 4 kHz): the FRF is estimated from the
// beam's closed-loop records, so it carries their noise and bounds.
//   - the beam's own controller: stable on the FRF as on the true plant, the same count of
//     closed-loop poles outside the unit circle (0), margins on both sides within 2 %;
//   - one channel destabilized (the pitch loop's sign flipped; the heave loop's gain raised
//     far above its crossover): unstable on the FRF, with the true plant's count;
//   - the worst case over the bounds lies below the nominal margin, above 0;
//   - an FRF whose channels do not fit the controller is refused by name.
#include "poise/control/frf_check.h"

#include <gtest/gtest.h>

#include "../../tests/support/beam_system.h"
#include "poise/core/discretize.h"
#include "poise/core/error.h"
#include "poise/ident/frf_estimate.h"

namespace poise {
namespace {

namespace tb = testing_beam;

// The beam's controller with its one-sample computational delay, channels y → u, and with
// the rigid-coordinate forces multiplied by @p heave_gain and @p pitch_gain.
StateSpace beam_controller_with_delay(double heave_gain = 1.0, double pitch_gain = 1.0) {
  const StateSpace k = tb::beam_controller();
  const Matrix G = tb::rigid_to_actuator();  // 3 × 2, full column rank
  const Matrix Gp = G.completeOrthogonalDecomposition().pseudoInverse();
  Vector g(2);
  g << heave_gain, pitch_gain;
  const Matrix T = G * g.asDiagonal() * Gp;
  const Index nk = k.num_states(), nu = 3, ny = 4;
  // ξ = [x_k; u_c(k−1)]: u(k) = u_c(k−1), u_c = T (C x_k + D y).
  Matrix A = Matrix::Zero(nk + nu, nk + nu), B = Matrix::Zero(nk + nu, ny),
         C = Matrix::Zero(nu, nk + nu), D = Matrix::Zero(nu, ny);
  A.topLeftCorner(nk, nk) = k.A();
  A.bottomLeftCorner(nu, nk) = T * k.C();
  B.topRows(nk) = k.B();
  B.bottomRows(nu) = T * k.D();
  C.rightCols(nu).setIdentity();
  return StateSpace(A, B, C, D, 1.0 / tb::kFs, make_channels("y", ny, "y"),
                    make_channels("u", nu, "u"));
}

StateSpace true_plant_uy() {
  return c2d(tb::beam_plant().system(), 1.0 / tb::kFs).select("u", "y");
}

Vector true_grid() {
  Vector f(3), z(3);
  const auto modes = tb::beam_modes();
  for (Index i = 0; i < 3; ++i) {
    f(i) = modes[static_cast<size_t>(2 + i)].freq_hz;
    z(i) = modes[static_cast<size_t>(2 + i)].damping;
  }
  return margin_grid(1.0 / tb::kFs, f, z, 3000);
}

// The beam's experiments at a resolution of 0.5 Hz (the identification tests use 2 Hz): the
// margin's minimum sits on the closed loop's first resonance (89 Hz, half-power width about
// 3.6 Hz), which 2 Hz lines straddle (0.503 on the lines at 88 and 90 Hz against 0.478).
const FrfEstimate& beam_frf() {
  static const FrfEstimate est = [] {
    tb::BeamOptions b;
    b.f0_hz = 0.5;
    FrfOptions o;
    o.transient_periods = 1;
    return estimate_frf(tb::beam_experiments(b), o);
  }();
  return est;
}

TEST(FrfCheck, BeamControllerAgreesWithTheTruePlant) {
  const StateSpace K = beam_controller_with_delay();
  const LoopStability truth = loop_stability_uy(true_plant_uy(), K, true_grid());
  ASSERT_TRUE(truth.stable) << truth.message;
  const FrfLoopCheck c = check_loop_on_frf(beam_frf(), K, nullptr);
  EXPECT_TRUE(c.resolved) << c.message;
  EXPECT_TRUE(c.stable) << c.message;
  EXPECT_EQ(c.closed_loop_unstable, truth.unstable_poles);
  EXPECT_EQ(c.outside_band, "mass line");
  EXPECT_NEAR(c.margins.modulus_margin, truth.modulus_margin, 0.02 * truth.modulus_margin)
      << "input side: FRF at " << c.margins.modulus_margin_hz << " Hz, true plant at "
      << truth.modulus_margin_hz << " Hz";
  EXPECT_NEAR(c.margins.modulus_margin_output, truth.modulus_margin_output,
              0.02 * truth.modulus_margin_output)
      << "output side: FRF at " << c.margins.modulus_margin_output_hz << " Hz, true plant at "
      << truth.modulus_margin_output_hz << " Hz";
  // The worst case over the 95 % bounds: below the nominal margin, still clear of 0.
  ASSERT_TRUE(c.has_bounds);
  EXPECT_LT(c.worst_input, c.margins.modulus_margin);
  EXPECT_GT(c.worst_input, 0.5 * c.margins.modulus_margin);
  EXPECT_LT(c.worst_output, c.margins.modulus_margin_output);
  EXPECT_GT(c.worst_output, 0.5 * c.margins.modulus_margin_output);
  // The output direction is a unit vector with its largest entry real and positive.
  ASSERT_EQ(c.margins.output_direction.size(), 4);
  EXPECT_NEAR(c.margins.output_direction.norm(), 1.0, 1e-12);
  Index big = 0;
  c.margins.output_direction.cwiseAbs().maxCoeff(&big);
  EXPECT_GT(c.margins.output_direction(big).real(), 0.0);
  EXPECT_NEAR(c.margins.output_direction(big).imag(), 0.0, 1e-12);
}

TEST(FrfCheck, TheTruePlantAsTheModelOutsideTheBandGivesTheSameVerdict) {
  const StateSpace K = beam_controller_with_delay();
  const StandardPlant truth = tb::beam_plant();
  const FrfLoopCheck c = check_loop_on_frf(beam_frf(), K, &truth);
  EXPECT_TRUE(c.stable) << c.message;
  EXPECT_EQ(c.outside_band, "model");
  EXPECT_EQ(c.plant_unstable_poles, 0);
  EXPECT_EQ(c.circle_poles, 4);  // two rigid-body double integrators at z = 1
}

class Destabilized : public ::testing::TestWithParam<std::pair<double, double>> {};

TEST_P(Destabilized, UnstableOnTheFrfWithTheTruePlantsCount) {
  const auto [heave, pitch] = GetParam();
  const StateSpace K = beam_controller_with_delay(heave, pitch);
  const LoopStability truth = loop_stability_uy(true_plant_uy(), K, true_grid());
  ASSERT_FALSE(truth.stable);
  ASSERT_GT(truth.unstable_poles, 0);
  for (const bool with_model : {false, true}) {
    const StandardPlant model = tb::beam_plant();
    const FrfLoopCheck c = check_loop_on_frf(beam_frf(), K, with_model ? &model : nullptr);
    EXPECT_TRUE(c.resolved) << c.message;
    EXPECT_FALSE(c.stable) << c.message;
    EXPECT_EQ(c.closed_loop_unstable, truth.unstable_poles)
        << c.message << (with_model ? " (model outside the band)" : " (mass line)");
  }
}

INSTANTIATE_TEST_SUITE_P(FrfCheck, Destabilized,
                         ::testing::Values(std::pair{1.0, -1.0}, std::pair{40.0, 1.0}));

TEST(FrfCheck, RefusesAnFrfWhoseChannelsDoNotFitByName) {
  const StateSpace K = beam_controller_with_delay();
  FrfEstimate three = beam_frf();
  // Drop y4: three sensors against the controller's four.
  three.frf = beam_frf().frf.subset({0, 1, 2, 3}, {0, 1, 2, 4});
  FrfCheckOptions o;
  o.frf_name = "beam_frf.json";
  o.controller_name = "beam_controller.json";
  try {
    check_loop_on_frf(three, K, nullptr, o);
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("beam_frf.json"), std::string::npos) << m;
    EXPECT_NE(m.find("beam_controller.json"), std::string::npos) << m;
    EXPECT_NE(m.find("3 sensor outputs"), std::string::npos) << m;
    EXPECT_NE(m.find("4 sensor inputs"), std::string::npos) << m;
  }
  // A controller at another rate.
  const StateSpace slow(K.A(), K.B(), K.C(), K.D(), 2.0 / tb::kFs, K.inputs(), K.outputs());
  EXPECT_THROW(check_loop_on_frf(beam_frf(), slow, nullptr, o), InvalidArgument);
}

}  // namespace
}  // namespace poise
