// The stage: modal model from the FE solution, rigid-body geometry, standard plant, the
// decoupled rigid-body controller and its margins (see stage.h).
#include "poise/stage/stage.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <complex>
#include <limits>
#include <string>

#include "modal_zoh.h"
#include "poise/core/error.h"
#include "poise/core/format.h"

namespace poise {
namespace {

// Rigid-body geometry rows [1, y, −x]: the out-of-plane displacement at (x, y) of the rigid
// motion (z, Rx, Ry) is z + y·Rx − x·Ry (small rotations).
Matrix rigid_geometry(const std::vector<PlatePoint>& points) {
  Matrix G(static_cast<Index>(points.size()), 3);
  for (std::size_t i = 0; i < points.size(); ++i) {
    G.row(static_cast<Index>(i)) << 1.0, points[i].y_m, -points[i].x_m;
  }
  return G;
}

// Series connection y = sys2(sys1(u)) of small dense SISO/MIMO systems (same domain).
struct Abcd {
  Matrix A, B, C, D;
};

Abcd series(const Abcd& s1, const Abcd& s2) {
  const Index n1 = s1.A.rows(), n2 = s2.A.rows();
  Abcd s;
  s.A = Matrix::Zero(n1 + n2, n1 + n2);
  s.A.topLeftCorner(n1, n1) = s1.A;
  s.A.bottomLeftCorner(n2, n1) = s2.B * s1.C;
  s.A.bottomRightCorner(n2, n2) = s2.A;
  s.B.resize(n1 + n2, s1.B.cols());
  s.B << s1.B, s2.B * s1.D;
  s.C.resize(s2.C.rows(), n1 + n2);
  s.C << s2.D * s1.C, s2.C;
  s.D = s2.D * s1.D;
  return s;
}

Abcd scalar_system(std::initializer_list<double> a, std::initializer_list<double> b,
                   std::initializer_list<double> c, double d) {
  const Index n = static_cast<Index>(b.size());
  Abcd s;
  s.A = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      a.begin(), n, n);
  s.B = Eigen::Map<const Matrix>(b.begin(), n, 1);
  s.C = Eigen::Map<const Matrix>(c.begin(), 1, n);
  s.D = Matrix::Constant(1, 1, d);
  return s;
}

constexpr double kLowpassDamping = 0.7;

// Frequency response of a small dense discrete system at z.
Complex response(const Abcd& s, Complex z) {
  const Index n = s.A.rows();
  if (n == 0) return s.D(0, 0);
  const CMatrix Mz = z * CMatrix::Identity(n, n) - s.A.cast<Complex>();
  const CVector x = Mz.partialPivLu().solve(s.B.col(0).cast<Complex>());
  return (s.C.row(0).cast<Complex>() * x)(0) + s.D(0, 0);
}

}  // namespace

namespace {

constexpr double kNotchZeroDamping = 0.02, kNotchPoleDamping = 0.4;

Abcd dof_controller_abcd(const DofControllerShape& c, double modal_mass) {
  const double notch_hz = c.notch_hz;
  const double wc = 2.0 * M_PI * c.bandwidth_hz;
  const double wi = c.integrator_ratio * wc;
  const double wz = wc / std::sqrt(c.lead_ratio), wp = wc * std::sqrt(c.lead_ratio);
  const double wl = c.lowpass_ratio * wc;
  const Abcd pi = scalar_system({0.0}, {1.0}, {wi}, 1.0);  // (s + ωi)/s
  const Abcd lead =
      scalar_system({-wp}, {1.0}, {(wp / wz) * (wz - wp)}, wp / wz);  // (1+s/ωz)/(1+s/ωp)
  const Abcd lp = scalar_system({0.0, 1.0, -wl * wl, -2.0 * kLowpassDamping * wl}, {0.0, 1.0},
                                {wl * wl, 0.0}, 0.0);
  Abcd s = series(series(pi, lead), lp);
  if (notch_hz > 0.0) {
    // N(s) = 1 + 2(ζz − ζp)ωn s/(s² + 2ζp ωn s + ωn²).
    const double wn = 2.0 * M_PI * notch_hz;
    const Abcd notch =
        scalar_system({0.0, 1.0, -wn * wn, -2.0 * kNotchPoleDamping * wn}, {0.0, 1.0},
                      {0.0, 2.0 * (kNotchZeroDamping - kNotchPoleDamping) * wn}, 1.0);
    s = series(s, notch);
  }
  // Gain: |C(jωc)| / (m ωc²) = 1.
  const Index n = s.A.rows();
  const Complex jw(0.0, wc);
  const CMatrix Mz = jw * CMatrix::Identity(n, n) - s.A.cast<Complex>();
  const Complex g =
      (s.C.cast<Complex>() * Mz.partialPivLu().solve(s.B.cast<Complex>()))(0, 0) + s.D(0, 0);
  const double k = modal_mass * wc * wc / std::abs(g);
  s.C *= k;
  s.D *= k;
  return s;
}

// Tustin with pre-warping at ω0: s = (ω0 / tan(ω0 T/2)) (z − 1)/(z + 1), i.e. the plain
// bilinear map with α = tan(ω0 T/2)/ω0:
//   Ad = (I − αA)⁻¹(I + αA), Bd = 2α (I − αA)⁻¹ B, Cd = C (I − αA)⁻¹, Dd = D + α C (I − αA)⁻¹ B.
Abcd tustin_prewarp(const Abcd& s, double ts, double w0) {
  const double alpha = std::tan(0.5 * w0 * ts) / w0;
  const Index n = s.A.rows();
  const Matrix I = Matrix::Identity(n, n);
  const Eigen::PartialPivLU<Matrix> lu(I - alpha * s.A);
  Abcd d;
  d.A = lu.solve(I + alpha * s.A);
  const Matrix invB = lu.solve(s.B);
  d.B = 2.0 * alpha * invB;
  d.C = s.C * lu.inverse();
  d.D = s.D + alpha * s.C * invB;
  return d;
}

}  // namespace

DofControllerShape DofControllerShape::from_config(const StageConfig& c) {
  DofControllerShape s;
  s.bandwidth_hz = c.bandwidth_hz;
  s.integrator_ratio = c.integrator_ratio;
  s.lead_ratio = c.lead_ratio;
  s.lowpass_ratio = c.lowpass_ratio;
  return s;
}

void DofControllerShape::validate(double fs_hz) const {
  POISE_THROW_UNLESS(std::isfinite(bandwidth_hz) && bandwidth_hz > 0,
                     "shape.bandwidth_hz: expected > 0, got " + format_number(bandwidth_hz));
  POISE_THROW_UNLESS(
      std::isfinite(integrator_ratio) && integrator_ratio > 0,
      "shape.integrator_ratio: expected > 0, got " + format_number(integrator_ratio));
  POISE_THROW_UNLESS(std::isfinite(lead_ratio) && lead_ratio >= 1,
                     "shape.lead_ratio: expected ≥ 1, got " + format_number(lead_ratio));
  POISE_THROW_UNLESS(std::isfinite(lowpass_ratio) && lowpass_ratio > 0,
                     "shape.lowpass_ratio: expected > 0, got " + format_number(lowpass_ratio));
  POISE_THROW_UNLESS(std::isfinite(notch_hz) && notch_hz >= 0 && notch_hz < 0.5 * fs_hz,
                     "shape.notch_hz: expected in [0, fs/2), got " + format_number(notch_hz));
  POISE_THROW_UNLESS(
      bandwidth_hz * lowpass_ratio < 0.5 * fs_hz,
      "shape: expected bandwidth_hz·lowpass_ratio below fs/2 = " + format_number(0.5 * fs_hz) +
          " Hz, got " + format_number(bandwidth_hz * lowpass_ratio));
}

StateSpace discrete_dof_controller(const DofControllerShape& shape, double modal_mass,
                                   double fs_hz) {
  POISE_THROW_UNLESS(std::isfinite(fs_hz) && fs_hz > 0,
                     "fs_hz: expected > 0, got " + format_number(fs_hz));
  POISE_THROW_UNLESS(std::isfinite(modal_mass) && modal_mass > 0,
                     "modal_mass: expected > 0, got " + format_number(modal_mass));
  shape.validate(fs_hz);
  const double ts = 1.0 / fs_hz;
  const Abcd c = dof_controller_abcd(shape, modal_mass);
  const Abcd d = tustin_prewarp(c, ts, 2.0 * M_PI * shape.bandwidth_hz);
  return StateSpace(d.A, d.B, d.C, d.D, ts);
}

Stage::Stage(const StageConfig& config)
    : config_(config), plate_((config.validate(), PlateModelSpec::from_config(config))) {
  const ModalSolution sol = solve_modes(plate_, config_.num_flexible_modes);
  if (sol.status != ModalStatus::kSuccess) {
    throw ComputationError("Stage: modal solution failed: " + sol.message);
  }
  num_rigid_ = sol.num_rigid;
  const Index nm = sol.omega2.size();
  omega_ = sol.omega2.cwiseMax(0.0).cwiseSqrt();
  zeta_ = Vector::Zero(nm);
  for (Index i = num_rigid_; i < nm; ++i) zeta_(i) = config_.damping_of_mode(i - num_rigid_);
  shapes_ = sol.shapes;
  shapes_t_ = shapes_.transpose();
  const Matrix R = plate_.rigid_shapes();
  const Matrix MR = R.transpose() * (plate_.M() * R);
  mass_ = MR(0, 0);
  inertia_x_ = MR(1, 1);
  inertia_y_ = MR(2, 2);

  // Automatic notches: the estimated resonance peak of each flexible mode in each loop,
  // |C_j(jω_i)| / (m_j ω_i²) · |r_ij| / (2ζ_i), r_ij = m_j (S φ_i(sensors))_j (Aᵀ
  // φ_i(actuators))_j.
  if (config_.auto_notch) {
    const Matrix S = sensor_to_dof(), Adec = dof_to_actuator();
    Matrix Phi_u(nu(), nm), Phi_y(ny(), nm);
    for (Index j = 0; j < nu(); ++j) Phi_u.row(j) = mode_shapes_at(config_.actuators[j]);
    for (Index j = 0; j < ny(); ++j) Phi_y.row(j) = mode_shapes_at(config_.sensors[j]);
    const Matrix Cm = S * Phi_y, Bm = Adec.transpose() * Phi_u;
    for (Index j = 0; j < 3; ++j) {
      const double mj = rigid_mass_matrix()(j, j);
      DofControllerShape shape = DofControllerShape::from_config(config_);
      shape.notch_hz = 0.0;
      const Abcd c = dof_controller_abcd(shape, mj);
      double worst = config_.notch_threshold;
      for (Index i = num_rigid_; i < nm; ++i) {
        const double w = omega_(i);
        const Index n = c.A.rows();
        const CMatrix Mz = Complex(0.0, w) * CMatrix::Identity(n, n) - c.A.cast<Complex>();
        const double gain = std::abs(
            (c.C.cast<Complex>() * Mz.partialPivLu().solve(c.B.cast<Complex>()))(0, 0) + c.D(0, 0));
        const double peak = gain / (mj * w * w) * std::abs(mj * Cm(j, i) * Bm(j, i)) /
                            (2.0 * std::max(zeta_(i), 1e-4));
        if (peak > worst) {
          worst = peak;
          notch_hz_(j) = w / (2.0 * M_PI);
        }
      }
    }
  }
}

Vector Stage::modes_hz() const { return omega_.tail(num_flexible_modes()) / (2.0 * M_PI); }

Matrix Stage::rigid_mass_matrix() const {
  return Eigen::Vector3d(mass_, inertia_x_, inertia_y_).asDiagonal();
}

double Stage::mode_shape_at(Index mode, PlatePoint p) const {
  POISE_THROW_UNLESS(mode >= 0 && mode < omega_.size(), "mode_shape_at: mode: expected in [0, " +
                                                            std::to_string(omega_.size()) +
                                                            "), got " + std::to_string(mode));
  return plate_.interpolate(shapes_.col(mode), p)(0);
}

Vector Stage::mode_shapes_at(PlatePoint p) const { return plate_.interpolate(shapes_, p); }

void Stage::mode_shapes_at(PlatePoint p, std::span<double> out) const {
  const Index nm = shapes_t_.rows();
  POISE_THROW_UNLESS(static_cast<Index>(out.size()) == nm,
                     "mode_shapes_at: out: expected " + std::to_string(nm) + " entries, got " +
                         std::to_string(out.size()));
  const PlateModel::ElementInterpolation e = plate_.element_interpolation(p);
  Eigen::Map<Vector> phi(out.data(), nm);
  phi.noalias() = e.N[0] * shapes_t_.col(e.dofs[0]);
  for (std::size_t k = 1; k < e.N.size(); ++k) phi.noalias() += e.N[k] * shapes_t_.col(e.dofs[k]);
}

StandardPlant Stage::standard_plant(std::optional<Index> num_flexible) const {
  return standard_plant_at(config_.disturbance, config_.poi, num_flexible);
}

StandardPlant Stage::standard_plant_at(PlatePoint disturbance, PlatePoint poi,
                                       std::optional<Index> num_flexible) const {
  const Index nf = num_flexible.value_or(num_flexible_modes());
  POISE_THROW_UNLESS(nf >= 0 && nf <= num_flexible_modes(),
                     "standard_plant: num_flexible: expected in [0, " +
                         std::to_string(num_flexible_modes()) + "], got " + std::to_string(nf));
  const Index nm = num_rigid_ + nf, n = 2 * nm;
  Matrix A = Matrix::Zero(n, n), Bu = Matrix::Zero(n, nu()), Bd = Matrix::Zero(n, 1);
  Matrix Cy = Matrix::Zero(ny(), n), Cz = Matrix::Zero(1, n);
  Matrix Phi_u(nu(), nm), Phi_y(ny(), nm);
  for (Index j = 0; j < nu(); ++j) Phi_u.row(j) = mode_shapes_at(config_.actuators[j]).head(nm);
  for (Index j = 0; j < ny(); ++j) Phi_y.row(j) = mode_shapes_at(config_.sensors[j]).head(nm);
  const Vector phi_d = mode_shapes_at(disturbance).head(nm);
  const Vector phi_z = mode_shapes_at(poi).head(nm);
  for (Index i = 0; i < nm; ++i) {
    A(2 * i, 2 * i + 1) = 1.0;
    A(2 * i + 1, 2 * i) = -omega_(i) * omega_(i);
    A(2 * i + 1, 2 * i + 1) = -2.0 * zeta_(i) * omega_(i);
    Bu.row(2 * i + 1) = Phi_u.col(i).transpose();
    Bd(2 * i + 1, 0) = phi_d(i);
    Cy.col(2 * i) = Phi_y.col(i);
    Cz(0, 2 * i) = phi_z(i);
  }
  return StandardPlant::from_blocks(A, Bu, Bd, Cy, Cz, Matrix::Zero(ny(), nu()),
                                    Matrix::Zero(ny(), 1), Matrix::Zero(1, nu()),
                                    Matrix::Zero(1, 1));
}

Matrix Stage::sensor_to_dof() const {
  const Matrix G = rigid_geometry(config_.sensors);
  return (G.transpose() * G).ldlt().solve(G.transpose());
}

Matrix Stage::dof_to_actuator() const {
  const Matrix Gu = rigid_geometry(config_.actuators).transpose();  // 3×nu
  return Gu.transpose() * (Gu * Gu.transpose()).ldlt().solve(Matrix::Identity(3, 3));
}

Matrix Stage::rigid_body_T() const {
  Matrix g(1, 3);
  g << 1.0, config_.poi.y_m, -config_.poi.x_m;
  return g * sensor_to_dof();
}

StateSpace Stage::dof_controller_continuous(Index dof) const {
  POISE_THROW_UNLESS(dof >= 0 && dof < 3,
                     "dof: expected 0 (z), 1 (Rx) or 2 (Ry), got " + std::to_string(dof));
  const Abcd s = dof_controller_abcd(dof_controller_shape(dof), rigid_mass_matrix()(dof, dof));
  return StateSpace(s.A, s.B, s.C, s.D);
}

DofControllerShape Stage::dof_controller_shape(Index dof) const {
  POISE_THROW_UNLESS(dof >= 0 && dof < 3,
                     "dof: expected 0 (z), 1 (Rx) or 2 (Ry), got " + std::to_string(dof));
  DofControllerShape s = DofControllerShape::from_config(config_);
  s.notch_hz = notch_hz_(dof);
  return s;
}

StateSpace Stage::dof_controller(Index dof) const {
  POISE_THROW_UNLESS(dof >= 0 && dof < 3,
                     "dof: expected 0 (z), 1 (Rx) or 2 (Ry), got " + std::to_string(dof));
  return discrete_dof_controller(dof_controller_shape(dof), rigid_mass_matrix()(dof, dof),
                                 config_.fs_hz);
}

StateSpace Stage::controller() const {
  const Matrix S = sensor_to_dof(), Ad = dof_to_actuator();
  std::vector<StateSpace> c;
  Index n = 0;
  for (Index j = 0; j < 3; ++j) {
    c.push_back(dof_controller(j));
    n += c.back().num_states();
  }
  Matrix A = Matrix::Zero(n, n), Bdof = Matrix::Zero(n, 3), Cdof = Matrix::Zero(3, n);
  Matrix Ddof = Matrix::Zero(3, 3);
  Index off = 0;
  for (Index j = 0; j < 3; ++j) {
    const Index nj = c[j].num_states();
    A.block(off, off, nj, nj) = c[j].A();
    Bdof.block(off, j, nj, 1) = c[j].B();
    Cdof.block(j, off, 1, nj) = c[j].C();
    Ddof(j, j) = c[j].D()(0, 0);
    off += nj;
  }
  std::vector<Channel> in, out;
  for (Index j = 0; j < ny(); ++j) in.push_back({"e" + std::to_string(j + 1), "y"});
  for (Index j = 0; j < nu(); ++j) out.push_back({"u" + std::to_string(j + 1), "u"});
  return StateSpace(A, Bdof * S, Ad * Cdof, Ad * Ddof * S, 1.0 / config_.fs_hz, in, out);
}

LoopMargins Stage::margins() const {
  const double ts = 1.0 / config_.fs_hz;
  const Matrix S = sensor_to_dof(), Adec = dof_to_actuator();
  const Index nm = omega_.size();
  // Modal gains of the decoupled plant: c_i = S φ_i(sensors), b_i = Aᵀ φ_i(actuators).
  Matrix Phi_u(nu(), nm), Phi_y(ny(), nm);
  for (Index j = 0; j < nu(); ++j) Phi_u.row(j) = mode_shapes_at(config_.actuators[j]);
  for (Index j = 0; j < ny(); ++j) Phi_y.row(j) = mode_shapes_at(config_.sensors[j]);
  const Matrix Cm = S * Phi_y;                 // 3×nm
  const Matrix Bm = Adec.transpose() * Phi_u;  // 3×nm
  std::vector<ModalZoh> zoh;
  for (Index i = 0; i < nm; ++i) zoh.push_back(modal_zoh(omega_(i), zeta_(i), ts));
  const int delay = config_.computational_delay ? 1 : 0;

  LoopMargins out;
  out.gain_margin_db = Vector::Constant(3, std::numeric_limits<double>::infinity());
  out.phase_margin_deg = Vector::Constant(3, std::numeric_limits<double>::infinity());
  out.crossover_hz = Vector::Constant(3, std::numeric_limits<double>::quiet_NaN());
  const double f_lo = 0.01 * config_.bandwidth_hz, f_hi = 0.4999 * config_.fs_hz;
  const int nf = 40000;
  for (Index j = 0; j < 3; ++j) {
    const StateSpace cd = dof_controller(j);
    const Abcd c{cd.A(), cd.B(), cd.C(), cd.D()};
    Complex prev{};
    double prev_f = 0.0;
    bool have_crossover = false;
    for (int k = 0; k < nf; ++k) {
      const double f = f_lo * std::pow(f_hi / f_lo, static_cast<double>(k) / (nf - 1));
      const Complex z = std::polar(1.0, 2.0 * M_PI * f * ts);
      Complex P = 0.0;
      for (Index i = 0; i < nm; ++i) P += Cm(j, i) * Bm(j, i) * zoh[i].response(z);
      Complex L = response(c, z) * P;
      if (delay) L /= z;
      if (k > 0) {
        const double a0 = std::abs(prev), a1 = std::abs(L);
        if ((a0 - 1.0) * (a1 - 1.0) <= 0.0 && a0 != a1) {
          // Gain crossing: interpolate the phase linearly.
          const double t = (1.0 - a0) / (a1 - a0);
          const Complex Lx = prev + t * (L - prev);
          const double pm = std::arg(-Lx) * 180.0 / M_PI;  // 180° + ∠L wrapped to (−180, 180]
          out.phase_margin_deg(j) = std::min(out.phase_margin_deg(j), pm);
          if (!have_crossover) {
            out.crossover_hz(j) = prev_f + t * (f - prev_f);
            have_crossover = true;
          }
        }
        if (prev.imag() * L.imag() <= 0.0 && prev.imag() != L.imag()) {
          const double t = prev.imag() / (prev.imag() - L.imag());
          const Complex Lx = prev + t * (L - prev);
          if (Lx.real() < 0.0 && std::abs(Lx) < 1.0) {
            out.gain_margin_db(j) =
                std::min(out.gain_margin_db(j), -20.0 * std::log10(std::abs(Lx)));
          }
        }
      }
      prev = L;
      prev_f = f;
    }
  }

  // The complete sampled MIMO closed loop: plant (ZOH modal blocks), controller, delay.
  const StateSpace C = controller();
  const Index np = 2 * nm, nc = C.num_states(), nw = delay ? nu() : 0;
  Matrix Phi = Matrix::Zero(np, np), Gu = Matrix::Zero(np, nu()), Cy = Matrix::Zero(ny(), np);
  for (Index i = 0; i < nm; ++i) {
    Phi.block<2, 2>(2 * i, 2 * i) = zoh[i].Phi;
    Gu.block(2 * i, 0, 2, nu()) = zoh[i].Gamma * Phi_u.col(i).transpose();
    Cy.col(2 * i) = Phi_y.col(i);
  }
  const Index N = np + nc + nw;
  Matrix Acl = Matrix::Zero(N, N);
  // u_c = Cc xc − Dc Cy x (e = −y).
  Matrix Ux(nu(), N);
  Ux << -C.D() * Cy, C.C(), Matrix::Zero(nu(), nw);
  Acl.topLeftCorner(np, np) = Phi;
  if (delay) {
    Acl.block(0, np + nc, np, nw) = Gu;
    Acl.bottomRows(nw) = Ux;
  } else {
    Acl.topRows(np) += Gu * Ux;
  }
  Acl.block(np, 0, nc, np) = -C.B() * Cy;
  Acl.block(np, np, nc, nc) = C.A();
  const Eigen::EigenSolver<Matrix> es(Acl, false);
  out.spectral_radius = es.eigenvalues().cwiseAbs().maxCoeff();
  out.closed_loop_stable = out.spectral_radius < 1.0;
  return out;
}

}  // namespace poise
