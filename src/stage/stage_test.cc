// The default stage, its standard plant and rigid-body geometry, the controller and the
// closed-loop simulation.
#include "poise/stage/stage.h"

#include <gtest/gtest.h>

#include <cmath>

#include "poise/core/discretize.h"
#include "poise/core/error.h"
#include "poise/stage/simulate.h"

namespace poise {
namespace {

const Stage& default_stage() {
  static const Stage stage(default_stage_config());
  return stage;
}

Matrix geometry(const std::vector<PlatePoint>& pts) {
  Matrix G(static_cast<Index>(pts.size()), 3);
  for (std::size_t i = 0; i < pts.size(); ++i) G.row(i) << 1.0, pts[i].y_m, -pts[i].x_m;
  return G;
}

TEST(Stage, DefaultStageIsThePrototype) {
  const Stage& s = default_stage();
  EXPECT_EQ(s.num_rigid_modes(), 3);
  EXPECT_GE(s.mass_kg(), 10.0);
  EXPECT_LE(s.mass_kg(), 15.0);
  const Vector f = s.modes_hz();
  ASSERT_GE(f.size(), 20);
  EXPECT_GE(f(0), 100.0);
  EXPECT_LE(f(0), 140.0);
  EXPECT_GE(f(f.size() - 1), 1500.0);
  for (Index i = 1; i < f.size(); ++i) EXPECT_GE(f(i), f(i - 1));
  // Mass and inertias of the solid 0.6 × 0.6 × 0.06 m plate of density 580 kg/m³.
  const double m = 580.0 * 0.6 * 0.6 * 0.06;
  EXPECT_NEAR(s.mass_kg(), m, 1e-12 * m);
  EXPECT_NEAR(s.inertia_x_kg_m2(), m * (0.36 + 0.0036) / 12.0, 1e-12 * m);
  EXPECT_NEAR(s.inertia_y_kg_m2(), m * (0.36 + 0.0036) / 12.0, 1e-12 * m);
  // Mass-normalized heave shape: 1/√m everywhere.
  EXPECT_NEAR(s.mode_shape_at(0, {0.17, -0.21}), 1.0 / std::sqrt(m), 1e-12);
  EXPECT_NEAR(s.mode_shape_at(1, {0.17, -0.21}) * std::sqrt(s.inertia_x_kg_m2()), -0.21, 1e-12);
  EXPECT_NEAR(s.mode_shape_at(2, {0.17, -0.21}) * std::sqrt(s.inertia_y_kg_m2()), -0.17, 1e-12);
  // The first flexible mode moves the POI (not on its node line).
  double phi_max = 0.0;
  for (int i = -6; i <= 6; ++i) {
    for (int j = -6; j <= 6; ++j) {
      phi_max = std::max(phi_max, std::abs(s.mode_shape_at(3, {0.05 * i, 0.05 * j})));
    }
  }
  EXPECT_GT(std::abs(s.mode_shape_at(3, s.config().poi)), 0.05 * phi_max);
}

TEST(Stage, StandardPlantShapesAndGroups) {
  const Stage& s = default_stage();
  const StandardPlant P = s.standard_plant();
  EXPECT_EQ(P.nu(), 4);
  EXPECT_EQ(P.nd(), 1);
  EXPECT_EQ(P.ny(), 4);
  EXPECT_EQ(P.nz(), 1);
  EXPECT_EQ(P.nx(), 2 * 23);
  EXPECT_EQ(P.system().inputs()[4].group, "d");
  EXPECT_EQ(P.system().outputs()[4].group, "z");
  const StandardPlant P1 = s.standard_plant(1);
  EXPECT_EQ(P1.nx(), 8);
  EXPECT_THROW(s.standard_plant(21), InvalidArgument);
  // Modal residues: the transfer u_j → y_i at s = jω equals Σ φ_k(s_i) φ_k(a_j)/(s² + 2ζωs + ω²).
  const Complex sv(0.0, 2 * M_PI * 57.0);
  const Index n = P.nx();
  const CMatrix G =
      P.system().C().cast<Complex>() * (sv * CMatrix::Identity(n, n) - P.A().cast<Complex>())
                                           .partialPivLu()
                                           .solve(P.system().B().cast<Complex>());
  Complex ref = 0.0;
  for (Index k = 0; k < 23; ++k) {
    const double w = s.omega_rad_s()(k), z = s.damping()(k);
    ref += s.mode_shape_at(k, s.config().poi) * s.mode_shape_at(k, s.config().actuators[2]) /
           (sv * sv + 2.0 * z * w * sv + w * w);
  }
  EXPECT_LT(std::abs(G(4, 2) - ref), 1e-12 * std::abs(ref));
}

TEST(Stage, RigidBodyGeometry) {
  const Stage& s = default_stage();
  const Matrix Gy = geometry(s.config().sensors);
  const Matrix Gu = geometry(s.config().actuators).transpose();
  EXPECT_LT((s.sensor_to_dof() * Gy - Matrix::Identity(3, 3)).norm(), 1e-12);
  EXPECT_LT((Gu * s.dof_to_actuator() - Matrix::Identity(3, 3)).norm(), 1e-12);
  // T reproduces the POI of any rigid motion exactly.
  const Eigen::Vector3d g(1e-6, 2e-6, -3e-6);
  const double z_true = g(0) + s.config().poi.y_m * g(1) - s.config().poi.x_m * g(2);
  const Matrix T = s.rigid_body_T();
  ASSERT_EQ(T.rows(), 1);
  ASSERT_EQ(T.cols(), 4);
  EXPECT_NEAR((T * (Gy * g))(0), z_true, 1e-18);
  // The decoupled rigid plant S·P_rigid·A is diag(1/m_j)/s².
  const StandardPlant P = s.standard_plant(0);
  const Matrix residue = s.sensor_to_dof() * P.Cy() * P.A() * P.Bu() * s.dof_to_actuator();
  const Matrix expected = s.rigid_mass_matrix().inverse();
  EXPECT_LT((residue - expected).norm(), 1e-10 * expected.norm());
}

// Static compliance of the retained flexible modes against a direct static solve with
// inertia relief: (K + M R Rᵀ M) x = f − M R Rᵀ f, R the M-orthonormal rigid shapes, gives
// the elastic deflection x ⟂_M R of the free plate under a point force f, equal to
// Σ_all flex φ_i φ_iᵀ f / ω_i².
TEST(Stage, RetainedModesStaticComplianceMatchesDirectSolve) {
  const Stage& s = default_stage();
  const PlateModel& fe = s.plate();
  Matrix R = fe.rigid_shapes();
  for (Index j = 0; j < 3; ++j) R.col(j) /= std::sqrt(R.col(j).dot(fe.M() * R.col(j)));
  const Matrix MR = fe.M() * R;
  const Matrix Kreg = Matrix(fe.K()) + MR * MR.transpose();
  const Eigen::LLT<Matrix> llt(Kreg);
  ASSERT_EQ(llt.info(), Eigen::Success);
  auto direct = [&](PlatePoint from, PlatePoint to) {
    const Vector f = fe.interpolation_row(from);
    const Vector x = llt.solve(f - MR * (R.transpose() * f));
    return fe.interpolation_row(to).dot(x);
  };
  auto modal = [&](PlatePoint from, PlatePoint to) {
    double c = 0.0;
    for (Index k = 3; k < s.omega_rad_s().size(); ++k) {
      c += s.mode_shape_at(k, from) * s.mode_shape_at(k, to) / std::pow(s.omega_rad_s()(k), 2);
    }
    return c;
  };
  const StageConfig& c = s.config();
  // Hood force → POI (a driving point, slowest to converge), actuator → sensor.
  const double dz_direct = direct(c.disturbance, c.poi), dz_modal = modal(c.disturbance, c.poi);
  EXPECT_GT(dz_direct, 0.0);
  EXPECT_NEAR(dz_modal / dz_direct, 1.0, 0.12) << dz_modal << " vs " << dz_direct;
  EXPECT_LE(dz_modal, dz_direct);  // every neglected driving-point term is positive
  const double au_direct = direct(c.actuators[0], c.sensors[0]);
  const double au_modal = modal(c.actuators[0], c.sensors[0]);
  EXPECT_NEAR(au_modal / au_direct, 1.0, 0.03) << au_modal << " vs " << au_direct;
}

TEST(Stage, AllModesReproduceTheDirectStaticSolveExactly) {
  StageConfig cfg = default_stage_config();
  cfg.elements_x = 4;
  cfg.elements_y = 4;
  const PlateModel fe(PlateModelSpec::from_config(cfg));
  const Index n = fe.num_dofs();  // 100
  const ModalSolution sol = solve_modes(fe, n - 3, /*dense_limit=*/n);
  ASSERT_EQ(sol.status, ModalStatus::kSuccess) << sol.message;
  const Matrix R = sol.shapes.leftCols(3);
  const Matrix MR = fe.M() * R;
  const Vector f = fe.interpolation_row({0.12, 0.09});
  const Vector x =
      Matrix(Matrix(fe.K()) + MR * MR.transpose()).llt().solve(f - MR * (R.transpose() * f));
  Vector xm = Vector::Zero(n);
  for (Index k = 3; k < n; ++k)
    xm += sol.shapes.col(k) * (sol.shapes.col(k).dot(f) / sol.omega2(k));
  EXPECT_LT((x - xm).norm(), 1e-8 * x.norm());
}

TEST(Stage, ClosedLoopStableWithDocumentedMargins) {
  const Stage& s = default_stage();
  const LoopMargins m = s.margins();
  EXPECT_TRUE(m.closed_loop_stable);
  EXPECT_LT(m.spectral_radius, 1.0);
  for (Index j = 0; j < 3; ++j) {
    EXPECT_NEAR(m.crossover_hz(j), 30.0, 3.0) << "dof " << j;
    EXPECT_GE(m.phase_margin_deg(j), 35.0) << "dof " << j;
    EXPECT_GE(m.gain_margin_db(j), 6.0) << "dof " << j;
  }
  StageConfig cfg = default_stage_config();
  cfg.computational_delay = true;
  const LoopMargins md = Stage(cfg).margins();
  EXPECT_TRUE(md.closed_loop_stable);
  for (Index j = 0; j < 3; ++j) EXPECT_LT(md.phase_margin_deg(j), m.phase_margin_deg(j));
}

TEST(Stage, UnstableDesignIsDetected) {
  // A bandwidth far above the first resonance with a low-pass beyond it cannot be stable
  // on the flexible plant with the computational delay.
  StageConfig cfg = default_stage_config();
  cfg.bandwidth_hz = 400.0;
  cfg.lowpass_ratio = 6.0;
  cfg.computational_delay = true;
  const LoopMargins m = Stage(cfg).margins();
  EXPECT_FALSE(m.closed_loop_stable) << m.spectral_radius;
}

TEST(Stage, ControllerShapes) {
  const Stage& s = default_stage();
  const StateSpace C = s.controller();
  EXPECT_TRUE(C.is_discrete());
  EXPECT_DOUBLE_EQ(C.ts(), 1e-4);
  EXPECT_EQ(C.num_inputs(), 4);
  EXPECT_EQ(C.num_outputs(), 4);
  // |C_j P_j| = 1 at the bandwidth on the rigid-body plant (continuous design).
  const StateSpace cj = s.dof_controller_continuous(1);
  const Complex jw(0.0, 2 * M_PI * 30.0);
  const Index n = cj.num_states();
  const Complex c =
      (cj.C().cast<Complex>() * (jw * CMatrix::Identity(n, n) - cj.A().cast<Complex>())
                                    .partialPivLu()
                                    .solve(cj.B().cast<Complex>()))(0, 0) +
      cj.D()(0, 0);
  EXPECT_NEAR(std::abs(c) / (s.inertia_x_kg_m2() * std::norm(jw)), 1.0, 1e-10);
}

SimulationScenario quiet(Index n) {
  SimulationScenario sc;
  sc.num_samples = n;
  sc.sensor_noise_m = 0.0;
  return sc;
}

TEST(Simulation, ConstantForceGivesTheStaticDeflection) {
  const Stage& s = default_stage();
  SimulationScenario sc = quiet(40000);  // 4 s: the integrators (3 Hz) have settled
  sc.disturbance.constant_n = 2.0;
  const TimeRecord rec = simulate_closed_loop(s, sc);
  // Static equilibrium of the retained-mode model with S·y = 0: the actuators cancel the
  // rigid-body modal forces, each flexible mode deflects q_i = φ_iᵀF/ω_i², and the rigid
  // coordinates satisfy S (Φ_r,y q_r + Φ_f,y q_f) = 0.
  const StageConfig& c = s.config();
  const Index nm = s.omega_rad_s().size();
  Matrix Phi_u(4, nm), Phi_y(4, nm);
  for (Index j = 0; j < 4; ++j) {
    Phi_u.row(j) = s.mode_shapes_at(c.actuators[j]).transpose();
    Phi_y.row(j) = s.mode_shapes_at(c.sensors[j]).transpose();
  }
  const Vector phi_d = s.mode_shapes_at(c.disturbance), phi_z = s.mode_shapes_at(c.poi);
  const Matrix S = s.sensor_to_dof(), A = s.dof_to_actuator();
  // Rigid-body force balance: Φ_r,uᵀ A g + φ_r,d · d = 0.
  const Matrix Bu_r = Phi_u.leftCols(3).transpose() * A;  // 3×3
  const Eigen::Vector3d g = -Bu_r.lu().solve(phi_d.head(3) * 2.0);
  const Vector u = A * g;
  const Vector F = Phi_u.transpose() * u + phi_d * 2.0;  // modal forces
  Vector q = Vector::Zero(nm);
  for (Index k = 3; k < nm; ++k) q(k) = F(k) / std::pow(s.omega_rad_s()(k), 2);
  const Matrix SPr = S * Phi_y.leftCols(3);
  q.head(3) = -SPr.lu().solve(S * Phi_y.rightCols(nm - 3) * q.tail(nm - 3));
  const double z_ss = phi_z.dot(q);
  const Index last = sc.num_samples - 1;
  EXPECT_NEAR(rec.z(last, 0), z_ss, 1e-4 * std::abs(z_ss));
  for (Index j = 0; j < 4; ++j) EXPECT_NEAR(rec.u(last, j), u(j), 1e-4 * u.norm());
  EXPECT_LT((S * rec.y.row(last).transpose()).norm(), 1e-6 * std::abs(z_ss));
  EXPECT_NEAR(rec.d(last, 0), 2.0, 0.0);
  // Total applied force balances the hood force.
  EXPECT_NEAR(rec.u.row(last).sum(), -2.0, 1e-4);
}

TEST(Simulation, MatchesADenseDiscreteClosedLoop) {
  // The modal ZOH plant and the wiring of the controller against the core's c2d (matrix
  // exponential of the whole plant) and controller(), run as a dense loop here.
  const Stage& s = default_stage();
  const Index N = 3000;
  SimulationScenario sc = quiet(N);
  sc.excitation = Matrix::Zero(N, 1);
  for (Index k = 0; k < N; ++k) sc.excitation(k, 0) = std::sin(0.013 * k * k / 100.0);
  sc.excited_input = 4;  // the identification actuator at the hood
  sc.disturbance.sines.push_back({0.3, 140.0, 0.5});
  const TimeRecord rec = simulate_closed_loop(s, sc);
  const StateSpace Pd = c2d(s.standard_plant().system(), 1e-4);
  const StateSpace C = s.controller();
  Vector x = Vector::Zero(Pd.num_states()), xc = Vector::Zero(C.num_states());
  double max_err = 0.0, max_z = 0.0;
  for (Index k = 0; k < N; ++k) {
    const Vector yz = Pd.C() * x;
    const Vector e = -yz.head(4);
    const Vector u = C.C() * xc + C.D() * e;
    xc = C.A() * xc + C.B() * e;
    const double d = sc.excitation(k, 0) + 0.3 * std::sin(2 * M_PI * 140.0 * k * 1e-4 + 0.5);
    Vector in(5);
    in << u, d;
    x = Pd.A() * x + Pd.B() * in;
    max_err = std::max(max_err, std::abs(rec.z(k, 0) - yz(4)));
    max_z = std::max(max_z, std::abs(yz(4)));
    EXPECT_NEAR(rec.d(k, 0), d, 1e-12);
  }
  EXPECT_GT(max_z, 1e-8);  // about 1e-7 m/N: a 1 N excitation at the hood
  EXPECT_LT(max_err, 1e-8 * max_z) << max_err << " of " << max_z;
}

TEST(Simulation, DelayNoiseAndActuatorExcitationMatchTheDenseLoop) {
  // The other wiring of the loop against the dense reference: the computational delay (the
  // force of sample k is the controller output of sample k − 1), an excitation on actuator 2
  // (logged in u), sensor noise (logged in y, seen by the controller) and a constant hood force.
  StageConfig cfg = default_stage_config();
  cfg.computational_delay = true;
  const Stage s(cfg);
  const Index N = 3000;
  SimulationScenario sc = quiet(N);
  sc.sensor_noise_m = 1e-9;
  sc.disturbance.constant_n = 0.5;
  sc.excitation = Matrix::Zero(N, 1);
  for (Index k = 0; k < N; ++k) sc.excitation(k, 0) = 0.2 * std::sin(0.021 * k);
  sc.excited_input = 1;
  const TimeRecord rec = simulate_closed_loop(s, sc);
  const StateSpace Pd = c2d(s.standard_plant().system(), 1.0 / cfg.fs_hz);
  const StateSpace C = s.controller();
  Vector x = Vector::Zero(Pd.num_states()), xc = Vector::Zero(C.num_states());
  Vector u_prev = Vector::Zero(4);
  double max_err = 0.0, max_z = 0.0, max_u_err = 0.0, ss = 0.0;
  for (Index k = 0; k < N; ++k) {
    const Vector yz = Pd.C() * x;
    const Vector noise = rec.y.row(k).transpose() - yz.head(4);
    ss += noise.squaredNorm();
    const Vector e = -rec.y.row(k).transpose();
    const Vector uc = C.C() * xc + C.D() * e;
    xc = C.A() * xc + C.B() * e;
    Vector u = u_prev;
    u(1) += sc.excitation(k, 0);
    u_prev = uc;
    Vector in(5);
    in << u, 0.5;
    x = Pd.A() * x + Pd.B() * in;
    max_err = std::max(max_err, std::abs(rec.z(k, 0) - yz(4)));
    max_z = std::max(max_z, std::abs(yz(4)));
    max_u_err = std::max(max_u_err, (rec.u.row(k).transpose() - u).cwiseAbs().maxCoeff());
    ASSERT_EQ(rec.d(k, 0), 0.5);
  }
  EXPECT_GT(max_z, 1e-8);
  EXPECT_LT(max_err, 1e-8 * max_z) << max_err << " of " << max_z;
  EXPECT_LT(max_u_err, 1e-9);
  // The logged sensors carry the noise: σ = 1 nm within the estimate's spread (12 000 draws).
  EXPECT_NEAR(std::sqrt(ss / (4.0 * N)), 1e-9, 0.05e-9);
}

TEST(Simulation, SameSeedIsBitIdentical) {
  const Stage& s = default_stage();
  SimulationScenario sc;
  sc.num_samples = 5000;
  sc.seed = 42;
  sc.actuator_noise_n = 0.01;
  sc.z_sensor_noise_m = 1e-9;
  sc.disturbance.random_walk_intensity = 1e-2;
  sc.disturbance.sines.push_back({0.1, 10.0, 0.0});
  const TimeRecord a = simulate_closed_loop(s, sc);
  const TimeRecord b = simulate_closed_loop(s, sc);
  EXPECT_TRUE(a.y == b.y);
  EXPECT_TRUE(a.u == b.u);
  EXPECT_TRUE(a.z == b.z);
  EXPECT_TRUE(a.d == b.d);
  sc.seed = 43;
  const TimeRecord c = simulate_closed_loop(s, sc);
  EXPECT_FALSE(a.y == c.y);
  EXPECT_NO_THROW(a.validate());
  EXPECT_EQ(a.u_channels.size(), 4u);
  EXPECT_EQ(a.d_channels[0].group, "d");
}

TEST(Simulation, NoiseAndRandomWalkHaveTheirStatistics) {
  const Stage& s = default_stage();
  // Open the loop's influence by looking at the disturbance and the noise directly:
  // the random walk increments have variance q·Ts.
  SimulationScenario sc = quiet(200000);
  sc.disturbance.random_walk_intensity = 4.0;  // N²/s
  const TimeRecord rec = simulate_closed_loop(s, sc);
  double ss = 0.0;
  for (Index k = 1; k < sc.num_samples; ++k) ss += std::pow(rec.d(k, 0) - rec.d(k - 1, 0), 2);
  const double var = ss / static_cast<double>(sc.num_samples - 1);
  EXPECT_NEAR(var / (4.0 * 1e-4), 1.0, 0.02);  // 200 000 samples: σ of the estimate ≈ 0.3 %
}

TEST(Simulation, RejectsBadScenarios) {
  const Stage& s = default_stage();
  SimulationScenario sc = quiet(0);
  EXPECT_THROW(simulate_closed_loop(s, sc), InvalidArgument);
  sc.num_samples = 10;
  sc.sensor_noise_m = -1.0;
  EXPECT_THROW(simulate_closed_loop(s, sc), InvalidArgument);
  sc.sensor_noise_m = 0.0;
  sc.excitation = Matrix::Zero(9, 1);
  sc.excited_input = 0;
  EXPECT_THROW(simulate_closed_loop(s, sc), InvalidArgument);
  sc.excitation = Matrix::Zero(10, 1);
  sc.excited_input = 5;
  try {
    simulate_closed_loop(s, sc);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("excited_input"), std::string::npos);
  }
}

TEST(StageConfig, BadConfigsNameTheKey) {
  auto message = [](const StageConfig& c) {
    try {
      c.validate();
    } catch (const InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  StageConfig c = default_stage_config();
  c.thickness_m = -0.01;
  EXPECT_EQ(message(c), "plate.thickness_m: expected > 0, got -0.01");
  c = default_stage_config();
  c.sensors[2] = {0.4, 0.0};
  EXPECT_EQ(message(c), "geometry.sensors[2]: (0.4, 0) is off the 0.6×0.6 m plate");
  c = default_stage_config();
  c.sensors.resize(2);
  EXPECT_EQ(message(c), "geometry.sensors: expected at least 3, got 2");
  c = default_stage_config();
  c.actuators = {{0.1, 0.1}, {0.2, 0.2}, {-0.1, -0.1}};
  EXPECT_NE(message(c).find("geometry.actuators: the points lie on one line"), std::string::npos);
  c = default_stage_config();
  c.damping_per_mode = {0.02, 1.5};
  EXPECT_EQ(message(c), "modes.damping_per_mode[1]: expected in [0, 1), got 1.5");
  EXPECT_THROW(Stage{c}, InvalidArgument);
  EXPECT_EQ(message(default_stage_config()), "no error");
}

TEST(StageConfig, DampingPerModeOverrides) {
  StageConfig c = default_stage_config();
  c.damping_per_mode = {0.05, 0.002};
  const Stage s(c);
  EXPECT_DOUBLE_EQ(s.damping()(3), 0.05);
  EXPECT_DOUBLE_EQ(s.damping()(4), 0.002);
  EXPECT_DOUBLE_EQ(s.damping()(5), 0.01);
  EXPECT_DOUBLE_EQ(s.damping()(0), 0.0);
}

}  // namespace
}  // namespace poise
