/// @file
/// Test systems with many modes, independent of the stage's plate and of the beam: a free body
/// whose rigid-body and flexible mode shapes at the actuators, sensors, disturbance point and
/// POI are drawn from a seeded generator, with chosen frequencies (close pairs included) and
/// damping, under its own sampled decentralized controller, with closed-loop periodic
/// identification experiments. The truth is known here and nowhere in the measured-data
/// pipeline, which sees only the records.
///
/// Plant (METHOD.md §2): P̃(s) = Σ_i c_i b_iᵀ / (s² + 2ζ_i ω_i s + ω_i²), ω = 0 for the
/// rigid modes, with unit modal masses, c_i and b_i the shapes ψ_i at the sensors/POI and at the
/// actuators/disturbance point. Positions are points (x, y) in the unit square. Rigid shapes:
/// heave 1/√m, then roll and pitch (x − ½)·√12/√m, (y − ½)·√12/√m (the first `rigid` of
/// them). Flexible shape i: Σ_{a,b=1..3} g_iab cos(aπx + φ) cos(bπy + φ')/√m with seeded
/// normal g and phases, a smooth field whose values at different points are neither equal
/// nor orthogonal.
///
/// Controller (discrete, fs): rigid coordinates θ̂ = S y, S = Φ_s⁺ (the rigid shapes at the
/// sensors), one lead filter per coordinate C(s) = k (1 + s/ω_z)/(1 + s/ω_p), k = ω_c²/3,
/// ω_z = ω_c/3, ω_p = 3ω_c (unit modal mass), Tustin, forces to the actuators by the
/// minimum-norm map u = G⁺ f (G the rigid shapes at the actuators), computational delay of
/// one sample.
///
/// Experiments: a flat random-phase multisine on [f_min, f_max] at resolution f0, one
/// closed-loop experiment per input of [u; d] (d excited directly), transient periods kept in
/// the record, white sensor noise on every y and on z.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "poise/core/discretize.h"
#include "poise/core/error.h"
#include "poise/core/standard_plant.h"
#include "poise/core/time_record.h"
#include "poise/ident/multisine.h"

namespace poise::testing_body {

/// A body and its experiments.
struct BodySpec {
  std::string name;
  Index nu = 3, ny = 4, rigid = 3;
  double mass = 10.0;  ///< kg (the modal masses are 1; shapes scale with 1/√mass)
  std::vector<double> freq_hz, damping;
  double fs_hz = 4000.0;
  double bandwidth_hz = 12.0;
  double f0_hz = 2.0, f_min_hz = 2.0, f_max_hz = 600.0;
  double excitation_rms_n = 1.0;
  double sensor_noise_m = 1e-9;
  double poi_noise_m = 0.5e-9;
  /// The periods are short against the slowest decay (the 60 Hz modes at 0.8 % lose a factor
  /// of 5 per period): the records keep 8 periods, of which estimate_frf's steady-state check
  /// drops those still settling, starting from the transient period given.
  Index transient_periods = 1, periods = 7;
  std::uint64_t seed = 11;
  /// Where the disturbance acts and z is taken (unit square); experiments at several positions
  /// (a moving point of interest) set both.
  std::array<double, 2> d_at{0.52, 0.47}, z_at{0.5, 0.5};
  std::uint64_t noise_seed = 0;  ///< added to the experiments' noise seeds (not the shapes')
};

/// Ten flexible modes in 60–520 Hz, one pair 3.5 % apart, ζ 0.5–1.2 %, rigid rank 3, 3
/// actuators, 4 sensors, 4 kHz.
inline BodySpec body10() {
  BodySpec s;
  s.name = "body10";
  s.freq_hz = {63.0, 97.0, 141.0, 146.0, 205.0, 262.0, 318.0, 377.0, 441.0, 505.0};
  s.damping = {0.008, 0.006, 0.01, 0.007, 0.012, 0.005, 0.009, 0.011, 0.006, 0.01};
  s.seed = 11;
  return s;
}

/// Twenty flexible modes in 45–820 Hz, pairs 3 % and 2 % apart, ζ 0.5–1.2 %, rigid rank 2
/// (heave and roll only), 4 actuators, 5 sensors, 6 kHz, 1.5 Hz resolution.
inline BodySpec body20() {
  BodySpec s;
  s.name = "body20";
  s.nu = 4;
  s.ny = 5;
  s.rigid = 2;
  s.mass = 14.0;
  s.fs_hz = 6000.0;
  s.f0_hz = 1.5;
  s.f_min_hz = 1.5;
  s.f_max_hz = 900.0;
  s.freq_hz = {47.0,  83.0,  121.0, 124.6, 168.0, 212.0, 259.0, 301.0, 347.0, 392.0,
               398.0, 451.0, 503.0, 556.0, 604.0, 652.0, 700.0, 745.0, 781.0, 818.0};
  s.damping = {0.007, 0.01, 0.006, 0.008, 0.012, 0.005, 0.009, 0.007, 0.011, 0.006,
               0.008, 0.01, 0.005, 0.009, 0.012, 0.007, 0.006, 0.01,  0.008, 0.011};
  s.seed = 23;
  return s;
}

/// The points: actuators, sensors, the disturbance point, the POI (unit square).
struct BodyGeometry {
  std::vector<std::array<double, 2>> actuators, sensors;
  std::array<double, 2> d, z;
};

inline BodyGeometry body_geometry(const BodySpec& s) {
  BodyGeometry g;
  g.d = s.d_at;
  g.z = s.z_at;
  for (Index j = 0; j < s.nu; ++j) {
    const double a = 2.0 * M_PI * (static_cast<double>(j) + 0.3) / static_cast<double>(s.nu);
    g.actuators.push_back({0.5 + 0.38 * std::cos(a), 0.5 + 0.38 * std::sin(a)});
  }
  for (Index j = 0; j < s.ny; ++j) {
    const double a = 2.0 * M_PI * (static_cast<double>(j) + 0.05) / static_cast<double>(s.ny);
    g.sensors.push_back({0.5 + 0.45 * std::cos(a), 0.5 + 0.43 * std::sin(a)});
  }
  return g;
}

/// The shape generator of the file comment.
struct ShapeField {
  std::vector<Matrix> g;  // per flexible mode, 3 × 3
  std::vector<double> px, py;
  ShapeField(const BodySpec& s) {
    std::mt19937_64 gen(s.seed);
    std::normal_distribution<double> normal(0.0, 1.0);
    std::uniform_real_distribution<double> phase(0.0, 2.0 * M_PI);
    for (size_t i = 0; i < s.freq_hz.size(); ++i) {
      Matrix m(3, 3);
      for (Index k = 0; k < 9; ++k) m.data()[k] = normal(gen);
      g.push_back(m);
      px.push_back(phase(gen));
      py.push_back(phase(gen));
    }
  }
  /// ψ at (x, y): rigid shapes first, then the flexible ones.
  Vector at(const BodySpec& s, std::array<double, 2> p) const {
    const Index nf = static_cast<Index>(g.size());
    Vector psi(s.rigid + nf);
    const double sm = 1.0 / std::sqrt(s.mass);
    const double rigid[3] = {sm, std::sqrt(12.0) * (p[0] - 0.5) * sm,
                             std::sqrt(12.0) * (p[1] - 0.5) * sm};
    for (Index i = 0; i < s.rigid; ++i) psi(i) = rigid[i];
    for (Index i = 0; i < nf; ++i) {
      double v = 0.0;
      for (Index a = 0; a < 3; ++a)
        for (Index b = 0; b < 3; ++b)
          v += g[static_cast<size_t>(i)](a, b) *
               std::cos((a + 1) * M_PI * p[0] + px[static_cast<size_t>(i)]) *
               std::cos((b + 1) * M_PI * p[1] + py[static_cast<size_t>(i)]);
      psi(s.rigid + i) = v * sm / 1.5;
    }
    return psi;
  }
};

/// The true continuous standard plant: inputs [u1 … u_nu; d1], outputs [y1 … y_ny; z1].
inline StandardPlant body_plant(const BodySpec& s) {
  const ShapeField sf(s);
  const BodyGeometry geo = body_geometry(s);
  const Index nf = static_cast<Index>(s.freq_hz.size()), nm = s.rigid + nf, nx = 2 * nm;
  Matrix A = Matrix::Zero(nx, nx), Bu = Matrix::Zero(nx, s.nu), Bd = Matrix::Zero(nx, 1),
         Cy = Matrix::Zero(s.ny, nx), Cz = Matrix::Zero(1, nx);
  for (Index i = 0; i < nm; ++i) {
    A(2 * i, 2 * i + 1) = 1.0;
    if (i < s.rigid) continue;
    const double w = 2.0 * M_PI * s.freq_hz[static_cast<size_t>(i - s.rigid)];
    A(2 * i + 1, 2 * i) = -w * w;
    A(2 * i + 1, 2 * i + 1) = -2.0 * s.damping[static_cast<size_t>(i - s.rigid)] * w;
  }
  for (Index j = 0; j < s.nu; ++j) {
    const Vector psi = sf.at(s, geo.actuators[static_cast<size_t>(j)]);
    for (Index i = 0; i < nm; ++i) Bu(2 * i + 1, j) = psi(i);
  }
  for (Index k = 0; k < s.ny; ++k) {
    const Vector psi = sf.at(s, geo.sensors[static_cast<size_t>(k)]);
    for (Index i = 0; i < nm; ++i) Cy(k, 2 * i) = psi(i);
  }
  const Vector pd = sf.at(s, geo.d), pz = sf.at(s, geo.z);
  for (Index i = 0; i < nm; ++i) {
    Bd(2 * i + 1, 0) = pd(i);
    Cz(0, 2 * i) = pz(i);
  }
  return StandardPlant::from_blocks(A, Bu, Bd, Cy, Cz, Matrix::Zero(s.ny, s.nu),
                                    Matrix::Zero(s.ny, 1), Matrix::Zero(1, s.nu),
                                    Matrix::Zero(1, 1));
}

/// The discrete controller y → u (see the file comment), ts = 1/fs.
inline StateSpace body_controller(const BodySpec& s) {
  const ShapeField sf(s);
  const BodyGeometry geo = body_geometry(s);
  Matrix Phi_s(s.ny, s.rigid), Phi_a(s.nu, s.rigid);
  for (Index k = 0; k < s.ny; ++k)
    Phi_s.row(k) = sf.at(s, geo.sensors[static_cast<size_t>(k)]).head(s.rigid).transpose();
  for (Index j = 0; j < s.nu; ++j)
    Phi_a.row(j) = sf.at(s, geo.actuators[static_cast<size_t>(j)]).head(s.rigid).transpose();
  const Matrix S = Phi_s.completeOrthogonalDecomposition().pseudoInverse();  // rigid × ny
  const Matrix G =
      Phi_a.transpose().completeOrthogonalDecomposition().pseudoInverse();  // nu × rigid
  const double wc = 2.0 * M_PI * s.bandwidth_hz;
  const double k = wc * wc / 3.0, wz = wc / 3.0, wp = 3.0 * wc;
  Matrix a(1, 1), b(1, 1), c(1, 1), d(1, 1);
  a << -wp;
  b << 1.0;
  c << k * wp * (1.0 - wp / wz);
  d << k * wp / wz;
  const StateSpace one = c2d(StateSpace(a, b, c, d), 1.0 / s.fs_hz, DiscretizationMethod::kTustin);
  const Index r = s.rigid;
  const Matrix I = Matrix::Identity(r, r);
  return StateSpace(one.A()(0, 0) * I, -one.B()(0, 0) * S, G * (one.C()(0, 0) * I),
                    -G * (one.D()(0, 0) * I) * S, 1.0 / s.fs_hz);
}

/// The multisine of the experiments (one period).
inline Multisine body_multisine(const BodySpec& s) {
  MultisineSpec spec;
  spec.fs_hz = s.fs_hz;
  spec.f0_hz = s.f0_hz;
  spec.f_min_hz = s.f_min_hz;
  spec.f_max_hz = s.f_max_hz;
  spec.phase = PhaseKind::kRandom;
  spec.seed = s.seed + 5;
  spec.linear_low_frequency_emphasis = false;
  spec.rms = s.excitation_rms_n;
  return design_multisine(spec);
}

/// The closed loop from rest over excitation.size() samples, input @p excited of [u; d]
/// excited (−1: none), @p disturbance (empty or N) added at d; noise from @p seed.
inline TimeRecord simulate_body(const BodySpec& s, const Vector& excitation, Index excited,
                                Index period, const Vector& disturbance, std::uint64_t seed) {
  const Index N = excitation.size();
  const StateSpace P = c2d(body_plant(s).system(), 1.0 / s.fs_hz);
  const StateSpace K = body_controller(s);
  const Matrix Cy = P.C().topRows(s.ny), Cz = P.C().bottomRows(1);
  TimeRecord rec;
  rec.fs_hz = s.fs_hz;
  rec.period = period;
  if (excited >= 0) rec.excited = excited;
  rec.r = excited >= 0 ? Matrix(excitation) : Matrix::Zero(N, 1);
  rec.u.resize(N, s.nu);
  rec.y.resize(N, s.ny);
  rec.z.resize(N, 1);
  rec.d.resize(N, 1);
  rec.u_channels = make_channels("u", s.nu, "u");
  rec.y_channels = make_channels("y", s.ny, "y");
  rec.z_channels = make_channels("z", 1, "z");
  rec.d_channels = make_channels("d", 1, "d");
  std::mt19937_64 gen(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  Vector x = Vector::Zero(P.num_states()), xk = Vector::Zero(K.num_states());
  Vector held = Vector::Zero(s.nu), w(s.nu + 1), y(s.ny);
  for (Index k = 0; k < N; ++k) {
    y = Cy * x;
    for (Index i = 0; i < s.ny; ++i) y(i) += s.sensor_noise_m * normal(gen);
    const double z = (Cz * x)(0) + s.poi_noise_m * normal(gen);
    const Vector v = K.C() * xk + K.D() * y;
    xk = K.A() * xk + K.B() * y;
    Vector u = held;
    held = v;
    double d = disturbance.size() ? disturbance(k) : 0.0;
    if (excited >= 0 && excited < s.nu) u(excited) += excitation(k);
    if (excited == s.nu) d += excitation(k);
    rec.u.row(k) = u.transpose();
    rec.y.row(k) = y.transpose();
    rec.z(k, 0) = z;
    rec.d(k, 0) = d;
    w << u, d;
    x = P.A() * x + P.B() * w;
  }
  return rec;
}

/// A moving record: the disturbance point and the POI together along @p path (N × 2, unit
/// square), a constant force @p force_n there, no excitation; the shapes at the disturbance
/// point and the POI evaluated at every sample (a unit modal force per mode, discretized with
/// the plant, weighted by ψ(path(k))). The record carries the path in `positions`.
inline TimeRecord simulate_body_moving(const BodySpec& s, const Matrix& path, double force_n,
                                       std::uint64_t seed) {
  const Index N = path.rows();
  const ShapeField sf(s);
  const StandardPlant plant = body_plant(s);
  const Index nm = plant.nx() / 2;
  // [u, unit modal forces] through the ZOH.
  Matrix B(plant.nx(), s.nu + nm);
  B.leftCols(s.nu) = plant.Bu();
  B.rightCols(nm).setZero();
  for (Index i = 0; i < nm; ++i) B(2 * i + 1, s.nu + i) = 1.0;
  const StateSpace P = c2d(
      StateSpace(plant.system().A(), B, plant.Cy(), Matrix::Zero(s.ny, s.nu + nm)), 1.0 / s.fs_hz);
  const StateSpace K = body_controller(s);
  TimeRecord rec;
  rec.fs_hz = s.fs_hz;
  rec.r = Matrix::Zero(N, 1);
  rec.u.resize(N, s.nu);
  rec.y.resize(N, s.ny);
  rec.z.resize(N, 1);
  rec.d.resize(N, 1);
  rec.u_channels = make_channels("u", s.nu, "u");
  rec.y_channels = make_channels("y", s.ny, "y");
  rec.z_channels = make_channels("z", 1, "z");
  rec.d_channels = make_channels("d", 1, "d");
  rec.positions = path;
  std::mt19937_64 gen(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  Vector x = Vector::Zero(P.num_states()), xk = Vector::Zero(K.num_states());
  Vector held = Vector::Zero(s.nu), y(s.ny);
  for (Index k = 0; k < N; ++k) {
    const Vector psi = sf.at(s, {path(k, 0), path(k, 1)});
    y = P.C() * x;
    for (Index i = 0; i < s.ny; ++i) y(i) += s.sensor_noise_m * normal(gen);
    double z = s.poi_noise_m * normal(gen);
    for (Index i = 0; i < nm; ++i) z += psi(i) * x(2 * i);
    const Vector v = K.C() * xk + K.D() * y;
    xk = K.A() * xk + K.B() * y;
    const Vector u = held;
    held = v;
    rec.u.row(k) = u.transpose();
    rec.y.row(k) = y.transpose();
    rec.z(k, 0) = z;
    rec.d(k, 0) = force_n;
    x = P.A() * x + P.B().leftCols(s.nu) * u + P.B().rightCols(nm) * (psi * force_n);
  }
  return rec;
}

/// Name of input @p j of [u; d].
inline std::string body_input_name(const BodySpec& s, Index j) {
  return j < s.nu ? "u" + std::to_string(j + 1) : "d1";
}

/// One record per input of [u; d] (transient periods kept in the record).
inline std::vector<TimeRecord> body_experiments(const BodySpec& s) {
  const Multisine ms = body_multisine(s);
  const Vector exc = ms.repeat(s.transient_periods + s.periods).col(0);
  std::vector<TimeRecord> out;
  for (Index j = 0; j <= s.nu; ++j)
    out.push_back(simulate_body(s, exc, j, ms.period, Vector(), s.seed + s.noise_seed + 1000 + j));
  return out;
}

}  // namespace poise::testing_body
