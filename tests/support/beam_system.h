/// @file
/// A second test system, independent of the finite-element plate of the stage layer: a free–free
/// Euler–Bernoulli beam in out-of-plane motion, under its own sampled decentralized controller,
/// with closed-loop periodic identification experiments. Its truth (plant, modes, noise levels)
/// is known here and nowhere in the measured-data pipeline, which sees only the records.
///
/// Plant (METHOD.md §2, eq. (8) of the paper). A uniform beam of length L = 0.8 m and mass
/// m = 4 kg on x ∈ [0, L]. Modal superposition over two rigid-body modes (heave, pitch) and three
/// flexible modes whose frequencies are chosen directly (87, 163, 241 Hz) while their shapes are
/// the analytic free–free shapes [1]:
///
///     φ_n(x) = cosh βₙx + cos βₙx − σₙ (sinh βₙx + sin βₙx),
///     σₙ = (cosh βₙL − cos βₙL) / (sinh βₙL − sin βₙL),   βₙL = 4.7300, 7.8532, 10.9956,
///
/// heave φ = 1 and pitch φ = 2√3 (x/L − 1/2). Each satisfies ∫₀ᴸ φ² dx = L, so dividing by √m
/// gives shapes ψ normalized to unit modal mass (m ∫ψ² dx / L = 1). With modal coordinates q_i,
///
///     q̈_i + 2ζ_i ω_i q̇_i + ω_i² q_i = Σ_j ψ_i(a_j) u_j + ψ_i(x_d) d,
///     y_k = Σ_i ψ_i(s_k) q_i,   z = Σ_i ψ_i(x_z) q_i,
///
/// i.e. P̃(s) = Σ_i c_i b_iᵀ / (s² + 2ζ_i ω_i s + ω_i²) with ω = 0 for the rigid modes.
/// Standard plant inputs [u1 u2 u3; d1] (N), outputs [y1 … y4; z1] (m); 10 states ordered per
/// mode (q_i, q̇_i), modes in the order heave, pitch, flex1, flex2, flex3.
///
/// Controller (discrete, 4 kHz). Rigid coordinates θ = [h; ϑ] (heave of the centre in m, pitch in
/// rad) from the sensors by least squares, θ̂ = S y with S = Φ_s⁺ and Φ_s = [1, s_k − L/2] (4×2);
/// one PD with a low-pass (a lead filter) per coordinate, f = [F; M] = C(z) (−θ̂); forces
/// distributed to the actuators by the minimum-norm map u = G⁺ f with G = [1 1 1; a_j − L/2]
/// (2×3). Per coordinate, with mass (or inertia J = m L²/12) m_c and crossover f_c (default
/// 15 Hz, ω_c = 2π f_c):
///
///     C(s) = k (1 + s/ω_z) / (1 + s/ω_p),   k = m_c ω_c²/3,  ω_z = ω_c/3,  ω_p = 3 ω_c,
///
/// so that |C(jω_c)/(m_c (jω_c)²)| = 1 with 53° phase margin, and the continuous rigid loop
/// m_c s² (1 + s/ω_p) + k (1 + s/ω_z) = 0 has the triple pole s = −ω_c. No integral action: its
/// slow closed-loop pole would leave a transient above the noise after one period. Discretized
/// with Tustin's rule. With the computational delay (default on) the u applied in sample k is
/// the one computed from y(k−1).
///
/// Simulation. The plant is ZOH-discretized (poise::c2d) and run as the exact state-space
/// recursion x(k+1) = A_d x(k) + B_d [u(k); d(k)]; the sensors are sampled as
/// y(k) = C_y x(k) + n_y, z(k) = C_z x(k) + n_z with white Gaussian noise of the levels
/// kSensorNoiseM, kPoiNoiseM (fixed seeds). The controller feeds n_y to the actuators, so the
/// measured outputs' noise is a little above the sensors' own (standard deviation +0.2 … 1.7 %
/// on y, +3 % on z).
///
/// Experiments. One random-phase multisine (poise::design_multisine) on 1…300 Hz with f0 = 2 Hz
/// (N = 2000 samples at 4 kHz, 150 lines 2, 4, … 300 Hz), flat amplitude, RMS
/// excitation_rms_n = 0.5 N (0.058 N per line), one closed-loop experiment per input of [u; d]
/// (d excited through an actuator at the disturbance location: the applied d is the
/// excitation), 1 transient period + 6 periods, all kept in the record (estimate with
/// transient_periods = 1). The level is a compromise: after one period what is left of the
/// first flexible mode's start-up transient (closed-loop ζ ≈ 0.024 at 88.5 Hz, decaying about
/// 1/700 per period) is at most 0.4 of the noise in the next period-to-period difference,
/// while the FRF's median relative error stays near 3e-4.
///
/// [1] R. D. Blevins, Formulas for Natural Frequency and Mode Shape, Van Nostrand Reinhold,
///     1979, ch. 8 (straight beams, free–free). beam_system_test.cc checks the shapes'
///     orthogonality, normalization and free ends directly.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "poise/core/discretize.h"
#include "poise/core/error.h"
#include "poise/core/standard_plant.h"
#include "poise/core/time_record.h"
#include "poise/ident/multisine.h"

namespace poise::testing_beam {

inline constexpr double kLength = 0.8;  ///< beam length L (m)
inline constexpr double kMass = 4.0;    ///< beam mass m (kg), uniform
inline constexpr double kFs = 4000.0;   ///< sample rate of sensors and controller (Hz)

/// Positions along the beam (m, from the end x = 0).
inline constexpr std::array<double, 3> kActuatorX = {0.04, 0.36, 0.76};
inline constexpr std::array<double, 4> kSensorX = {0.00, 0.26, 0.54, 0.80};
inline constexpr double kPoiX = 0.47;          ///< performance point z (no sensor there)
inline constexpr double kDisturbanceX = 0.43;  ///< disturbance force d (the "hood"), near z

/// White sensor noise, standard deviation per sample (m): y1 … y4, and the identification
/// sensor at z.
inline constexpr std::array<double, 4> kSensorNoiseM = {2e-9, 3e-9, 2e-9, 4e-9};
inline constexpr double kPoiNoiseM = 1e-9;

/// βₙL of the first three free–free flexible modes (roots of cos βL cosh βL = 1).
inline constexpr std::array<double, 3> kBetaL = {4.730040744862704, 7.853204624095838,
                                                 10.995607838001671};

/// One mode of the beam.
struct BeamMode {
  std::string name;  ///< "heave", "pitch", "flex1" … "flex3"
  bool rigid = false;
  double freq_hz = 0.0;  ///< undamped natural frequency (0 for the rigid modes)
  double damping = 0.0;  ///< modal damping ratio ζ (0 for the rigid modes)
};

/// The five modes in state order: heave, pitch (rigid), then 87, 163, 241 Hz with
/// ζ = 0.02, 0.015, 0.01.
inline std::vector<BeamMode> beam_modes() {
  return {{"heave", true, 0.0, 0.0},
          {"pitch", true, 0.0, 0.0},
          {"flex1", false, 87.0, 0.02},
          {"flex2", false, 163.0, 0.015},
          {"flex3", false, 241.0, 0.01}};
}

/// Number of rigid-body modes (the rank of the plant's 1/s² term).
inline constexpr Index kNumRigidModes = 2;

/// The five mass-normalized mode shapes ψ_i(x) at position @p x (m), in state order (5 × 1).
inline Vector mode_shapes_at(double x) {
  POISE_THROW_UNLESS(x >= 0.0 && x <= kLength,
                     "mode_shapes_at: x = " + std::to_string(x) + " m outside the beam [0, 0.8]");
  const double xi = x / kLength, s = 1.0 / std::sqrt(kMass);
  Vector psi(5);
  psi(0) = s;
  psi(1) = s * 2.0 * std::sqrt(3.0) * (xi - 0.5);
  for (int n = 0; n < 3; ++n) {
    const double b = kBetaL[static_cast<size_t>(n)], bx = b * xi;
    const double sigma = (std::cosh(b) - std::cos(b)) / (std::sinh(b) - std::sin(b));
    psi(2 + n) = s * (std::cosh(bx) + std::cos(bx) - sigma * (std::sinh(bx) + std::sin(bx)));
  }
  return psi;
}

/// The true continuous standard plant P̃ (see the file comment): 10 states, inputs
/// [u1 u2 u3; d1], outputs [y1 … y4; z1], D = 0.
inline StandardPlant beam_plant() {
  const std::vector<BeamMode> modes = beam_modes();
  const Index nm = static_cast<Index>(modes.size()), nx = 2 * nm;
  Matrix A = Matrix::Zero(nx, nx), Bu = Matrix::Zero(nx, 3), Bd = Matrix::Zero(nx, 1),
         Cy = Matrix::Zero(4, nx), Cz = Matrix::Zero(1, nx);
  for (Index i = 0; i < nm; ++i) {
    const double w = 2.0 * M_PI * modes[static_cast<size_t>(i)].freq_hz;
    const double zeta = modes[static_cast<size_t>(i)].damping;
    A(2 * i, 2 * i + 1) = 1.0;
    A(2 * i + 1, 2 * i) = -w * w;
    A(2 * i + 1, 2 * i + 1) = -2.0 * zeta * w;
  }
  // Forces enter the velocity rows (2i + 1), displacements are read from the rows 2i.
  for (Index j = 0; j < 3; ++j) {
    const Vector psi = mode_shapes_at(kActuatorX[static_cast<size_t>(j)]);
    for (Index i = 0; i < nm; ++i) Bu(2 * i + 1, j) = psi(i);
  }
  for (Index k = 0; k < 4; ++k) {
    const Vector psi = mode_shapes_at(kSensorX[static_cast<size_t>(k)]);
    for (Index i = 0; i < nm; ++i) Cy(k, 2 * i) = psi(i);
  }
  const Vector psi_d = mode_shapes_at(kDisturbanceX), psi_z = mode_shapes_at(kPoiX);
  for (Index i = 0; i < nm; ++i) {
    Bd(2 * i + 1, 0) = psi_d(i);
    Cz(0, 2 * i) = psi_z(i);
  }
  return StandardPlant::from_blocks(A, Bu, Bd, Cy, Cz, Matrix::Zero(4, 3), Matrix::Zero(4, 1),
                                    Matrix::Zero(1, 3), Matrix::Zero(1, 1));
}

/// Options of the controller, the experiments and the simulation.
struct BeamOptions {
  double bandwidth_hz = 15.0;       ///< crossover f_c of both rigid-body loops (Hz)
  bool computational_delay = true;  ///< u(k) computed from y(k − 1)
  double f_min_hz = 1.0;            ///< multisine band (Hz); the first line is f0
  double f_max_hz = 300.0;
  double f0_hz = 2.0;               ///< resolution; period N = kFs / f0
  double excitation_rms_n = 0.5;    ///< RMS of the multisine (N), the same for every input
  std::uint64_t phase_seed = 7;     ///< seed of the random phases
  std::uint64_t noise_seed = 2024;  ///< experiment j draws its noise from noise_seed + j
  Index transient_periods = 1;      ///< periods simulated before the steady-state ones
  Index periods = 6;                ///< steady-state periods
  double noise_scale = 1.0;         ///< multiplies kSensorNoiseM and kPoiNoiseM (0: noise-free)

  void validate() const {
    POISE_THROW_UNLESS(
        bandwidth_hz > 0.0 && bandwidth_hz < 100.0,
        "BeamOptions.bandwidth_hz: expected in (0, 100), got " + std::to_string(bandwidth_hz));
    POISE_THROW_UNLESS(excitation_rms_n > 0.0, "BeamOptions.excitation_rms_n: expected > 0");
    POISE_THROW_UNLESS(transient_periods >= 0 && periods >= 2,
                       "BeamOptions: expected transient_periods ≥ 0 and periods ≥ 2, got " +
                           std::to_string(transient_periods) + " and " + std::to_string(periods));
    POISE_THROW_UNLESS(noise_scale >= 0.0, "BeamOptions.noise_scale: expected ≥ 0");
  }
};

/// The least-squares map from the four sensors to the rigid coordinates [h; ϑ] (2 × 4).
inline Matrix sensor_to_rigid() {
  Matrix phi(4, 2);
  for (Index k = 0; k < 4; ++k) phi.row(k) << 1.0, kSensorX[static_cast<size_t>(k)] - kLength / 2;
  return phi.completeOrthogonalDecomposition().pseudoInverse();
}

/// The minimum-norm map from the rigid-coordinate forces [F; M] to the actuators (3 × 2).
inline Matrix rigid_to_actuator() {
  Matrix G(2, 3);
  for (Index j = 0; j < 3; ++j) G.col(j) << 1.0, kActuatorX[static_cast<size_t>(j)] - kLength / 2;
  return G.completeOrthogonalDecomposition().pseudoInverse();
}

/// The controller of one rigid coordinate with mass (or inertia) @p inertia: C(s) of the file
/// comment, Tustin-discretized at kFs. Input: the error −θ̂ (one), output: the force (one);
/// one state.
inline StateSpace rigid_controller(double inertia, double bandwidth_hz) {
  const double wc = 2.0 * M_PI * bandwidth_hz;
  const double k = inertia * wc * wc / 3.0, wz = wc / 3.0, wp = 3.0 * wc;
  // C(s) = k (1 + s/ω_z)/(1 + s/ω_p) = k ω_p/ω_z + k ω_p (1 − ω_p/ω_z)/(s + ω_p).
  Matrix A(1, 1), B(1, 1), C(1, 1), D(1, 1);
  A << -wp;
  B << 1.0;
  C << k * wp * (1.0 - wp / wz);
  D << k * wp / wz;
  return c2d(StateSpace(A, B, C, D), 1.0 / kFs, DiscretizationMethod::kTustin);
}

/// The whole discrete controller from the four sensors y to the three actuators u,
/// u = G⁺ blockdiag(C_h, C_ϑ) (−S y): 2 states, 4 inputs, 3 outputs, ts = 1/kFs.
inline StateSpace beam_controller(const BeamOptions& options = {}) {
  options.validate();
  const StateSpace ch = rigid_controller(kMass, options.bandwidth_hz);
  const StateSpace cp = rigid_controller(kMass * kLength * kLength / 12.0, options.bandwidth_hz);
  Matrix A = Matrix::Zero(2, 2), B = Matrix::Zero(2, 2), C = Matrix::Zero(2, 2),
         D = Matrix::Zero(2, 2);
  A.diagonal() << ch.A()(0, 0), cp.A()(0, 0);
  B.diagonal() << ch.B()(0, 0), cp.B()(0, 0);
  C.diagonal() << ch.C()(0, 0), cp.C()(0, 0);
  D.diagonal() << ch.D()(0, 0), cp.D()(0, 0);
  const Matrix S = sensor_to_rigid(), Gp = rigid_to_actuator();
  return StateSpace(A, -B * S, Gp * C, -Gp * D * S, 1.0 / kFs);
}

/// The sampled closed loop as one discrete system, for its poles, its noise response and as an
/// independent check of the simulation. Inputs [r_u (3); d (1); n_y (4); n_z (1)]: the
/// excitation added to the controller's u, the force at d, the sensor noise (m) on y (seen by
/// the controller) and on the identification sensor at z. Outputs [y (4); z (1); u (3)]: the
/// measured y and z (noise included) and the applied u. States [x_plant (10); x_ctrl (2)],
/// plus the held controller output v (3) with the computational delay.
inline StateSpace beam_closed_loop(const BeamOptions& options = {}) {
  options.validate();
  const StateSpace P = c2d(beam_plant().system(), 1.0 / kFs);
  const StateSpace K = beam_controller(options);
  const Index np = P.num_states(), nk = K.num_states();
  const Matrix Cy = P.C().topRows(4), Bu = P.B().leftCols(3), Bd = P.B().rightCols(1);
  const Index n = np + nk + (options.computational_delay ? 3 : 0);
  Matrix A = Matrix::Zero(n, n), B = Matrix::Zero(n, 9), C = Matrix::Zero(8, n),
         D = Matrix::Zero(8, 9);
  // Shared by both forms: the plant driven by r_u and d, the controller state driven by the
  // measured y = Cy x + n_y, the measured outputs and the u feed-through of r_u.
  A.topLeftCorner(np, np) = P.A();
  A.block(np, 0, nk, np) = K.B() * Cy;
  A.block(np, np, nk, nk) = K.A();
  B.block(0, 0, np, 3) = Bu;
  B.block(0, 3, np, 1) = Bd;
  B.block(np, 4, nk, 4) = K.B();
  C.topLeftCorner(5, np) = P.C();
  D.block(0, 4, 5, 5) = Matrix::Identity(5, 5);
  D.block(5, 0, 3, 3) = Matrix::Identity(3, 3);
  if (!options.computational_delay) {
    // u = Ck xk + Dk (Cy x + n_y) + r_u, applied in the same sample.
    A.topLeftCorner(np, np) += Bu * K.D() * Cy;
    A.block(0, np, np, nk) = Bu * K.C();
    B.block(0, 4, np, 4) = Bu * K.D();
    C.block(5, 0, 3, np) = K.D() * Cy;
    C.block(5, np, 3, nk) = K.C();
    D.block(5, 4, 3, 4) = K.D();
  } else {
    // u(k) = v(k) + r_u(k), v(k+1) = Ck xk + Dk (Cy x + n_y): the output held one sample.
    A.block(0, np + nk, np, 3) = Bu;
    A.block(np + nk, 0, 3, np) = K.D() * Cy;
    A.block(np + nk, np, 3, nk) = K.C();
    B.block(np + nk, 4, 3, 4) = K.D();
    C.block(5, np + nk, 3, 3) = Matrix::Identity(3, 3);
  }
  return StateSpace(A, B, C, D, 1.0 / kFs);
}

/// The sensor noise of a record: N × 5 (columns y1 … y4, z), white Gaussian with the standard
/// deviations kSensorNoiseM and kPoiNoiseM times @p scale, drawn row by row from a
/// std::mt19937_64 seeded with @p seed.
inline Matrix beam_noise(Index N, std::uint64_t seed, double scale = 1.0) {
  std::mt19937_64 gen(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  Matrix n(N, 5);
  for (Index k = 0; k < N; ++k) {
    for (Index i = 0; i < 4; ++i)
      n(k, i) = scale * kSensorNoiseM[static_cast<size_t>(i)] * normal(gen);
    n(k, 4) = scale * kPoiNoiseM * normal(gen);
  }
  return n;
}

/// The multisine of the experiments (one period).
inline Multisine beam_multisine(const BeamOptions& options = {}) {
  options.validate();
  MultisineSpec spec;
  spec.fs_hz = kFs;
  spec.f0_hz = options.f0_hz;
  spec.f_min_hz = options.f_min_hz;
  spec.f_max_hz = options.f_max_hz;
  spec.phase = PhaseKind::kRandom;
  spec.seed = options.phase_seed;
  spec.linear_low_frequency_emphasis = false;
  spec.rms = options.excitation_rms_n;
  return design_multisine(spec);
}

/// Simulates the closed loop for excitation.rows() samples from rest. @p excitation (N × 1)
/// is added to input @p excited of [u1 u2 u3; d1] (std::nullopt: none, r is then zero);
/// @p disturbance (N × 1, or empty) is an external force at d added to it. The record carries
/// fs, r, the applied u and d, the noisy y and z, channels u1..u3, y1..y4, z1, d1, and
/// @p period; the noise is beam_noise(N, @p seed, options.noise_scale).
inline TimeRecord simulate_beam(const BeamOptions& options, const Vector& excitation,
                                std::optional<Index> excited, Index period,
                                const Vector& disturbance, std::uint64_t seed) {
  options.validate();
  const Index N = excitation.size();
  POISE_THROW_UNLESS(!excited || (*excited >= 0 && *excited < 4),
                     "simulate_beam: excited must index [u1 u2 u3 d1], got " +
                         std::to_string(excited.value_or(-1)));
  POISE_THROW_UNLESS(disturbance.size() == 0 || disturbance.size() == N,
                     "simulate_beam: disturbance: expected " + std::to_string(N) +
                         " samples, got " + std::to_string(disturbance.size()));
  const StateSpace P = c2d(beam_plant().system(), 1.0 / kFs);
  const StateSpace K = beam_controller(options);
  const Matrix& Ad = P.A();
  const Matrix Bw = P.B();  // [Bu Bd]
  const Matrix Cy = P.C().topRows(4), Cz = P.C().bottomRows(1);

  TimeRecord rec;
  rec.fs_hz = kFs;
  rec.period = period;
  rec.excited = excited;
  rec.r = excited ? Matrix(excitation) : Matrix::Zero(N, 1);
  rec.u.resize(N, 3);
  rec.y.resize(N, 4);
  rec.z.resize(N, 1);
  rec.d.resize(N, 1);
  rec.u_channels = make_channels("u", 3, "u");
  rec.y_channels = make_channels("y", 4, "y");
  rec.z_channels = make_channels("z", 1, "z");
  rec.d_channels = make_channels("d", 1, "d");

  const Matrix noise = beam_noise(N, seed, options.noise_scale);
  Vector x = Vector::Zero(P.num_states()), xk = Vector::Zero(K.num_states());
  Vector v_held = Vector::Zero(3), w(4), y(4);
  for (Index k = 0; k < N; ++k) {
    // Sensors at t_k.
    y = Cy * x + noise.row(k).head(4).transpose();
    const double z = (Cz * x)(0) + noise(k, 4);
    // Controller: output from y(k), applied now or in the next sample.
    const Vector v = K.C() * xk + K.D() * y;
    xk = K.A() * xk + K.B() * y;
    Vector u = options.computational_delay ? v_held : v;
    v_held = v;
    double d = disturbance.size() ? disturbance(k) : 0.0;
    if (excited) {
      if (*excited < 3)
        u(*excited) += excitation(k);
      else
        d += excitation(k);
    }
    rec.u.row(k) = u.transpose();
    rec.y.row(k) = y.transpose();
    rec.z(k, 0) = z;
    rec.d(k, 0) = d;
    w << u, d;
    x = Ad * x + Bw * w;  // exact ZOH step
  }
  return rec;
}

/// Name of input @p j of [u1 u2 u3; d1]: "u1" … "u3", "d1".
inline std::string beam_input_name(Index j) { return j < 3 ? "u" + std::to_string(j + 1) : "d1"; }

/// The four identification records (see the file comment): record j excites input j of
/// [u1 u2 u3; d1] with beam_multisine(options), (transient_periods + periods)·N samples each,
/// period N, excited = j, noise seeded with noise_seed + j.
inline std::vector<TimeRecord> beam_experiments(const BeamOptions& options = {}) {
  options.validate();
  const Multisine ms = beam_multisine(options);
  const Vector exc = ms.repeat(options.transient_periods + options.periods).col(0);
  std::vector<TimeRecord> out;
  for (Index j = 0; j < 4; ++j)
    out.push_back(simulate_beam(options, exc, j, ms.period, Vector(),
                                options.noise_seed + static_cast<std::uint64_t>(j)));
  return out;
}

/// A time-domain scenario record (not periodic, nothing excited, d the true force, z measured).
struct BeamScenario {
  std::string name;  ///< "d_constant", "d_10hz"
  TimeRecord record;
};

/// Two disturbance scenarios of @p seconds each from rest, with the experiments' noise: a
/// constant force of @p amplitude_n at d from t = 0 ("d_constant") and a 10 Hz sine of that
/// amplitude ("d_10hz"); noise seeds noise_seed + 100 and + 101.
inline std::vector<BeamScenario> beam_scenarios(const BeamOptions& options = {},
                                                double seconds = 1.0, double amplitude_n = 0.5) {
  options.validate();
  const Index N = static_cast<Index>(std::lround(seconds * kFs));
  POISE_THROW_UNLESS(N >= 1, "beam_scenarios: seconds must give at least one sample");
  const Vector none = Vector::Zero(N);
  Vector sine(N);
  for (Index k = 0; k < N; ++k) sine(k) = amplitude_n * std::sin(2.0 * M_PI * 10.0 * k / kFs);
  std::vector<BeamScenario> out;
  out.push_back(
      {"d_constant", simulate_beam(options, none, std::nullopt, 0, Vector::Constant(N, amplitude_n),
                                   options.noise_seed + 100)});
  out.push_back(
      {"d_10hz", simulate_beam(options, none, std::nullopt, 0, sine, options.noise_seed + 101)});
  return out;
}

}  // namespace poise::testing_beam
