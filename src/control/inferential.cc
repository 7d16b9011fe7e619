// The inferential controller, its closed loop on the true plant, stability and the scenario
// runs (see inferential.h).
#include "poise/control/inferential.h"

#include <algorithm>
#include <boost/random/normal_distribution.hpp>
#include <cmath>
#include <limits>
#include <random>

#include "poise/core/discretize.h"
#include "poise/core/error.h"
#include "poise/core/format.h"
#include "poise/core/frf.h"
#include "poise/core/interconnect.h"
#include "poise/core/simulate.h"
#include "poise/validate/validate.h"

namespace poise {

void DofFeedback::validate() const {
  POISE_THROW_UNLESS(S.rows() == 3 && S.cols() > 0,
                     "feedback.S: expected 3×ny, got " + shape_string(S.rows(), S.cols()));
  POISE_THROW_UNLESS(A.cols() == 3 && A.rows() > 0,
                     "feedback.A: expected nu×3, got " + shape_string(A.rows(), A.cols()));
  POISE_THROW_UNLESS(poi_row.size() == 3, "feedback.poi_row: expected 3 entries");
  POISE_THROW_UNLESS(disturbance_row.size() == 3, "feedback.disturbance_row: expected 3 entries");
  POISE_THROW_UNLESS(ts > 0 && std::isfinite(ts), "feedback.ts: expected > 0");
  POISE_THROW_UNLESS(controllers.size() == 3,
                     "feedback.controllers: expected 3 (heave, roll, pitch)");
  for (size_t j = 0; j < 3; ++j) {
    const StateSpace& c = controllers[j];
    POISE_THROW_UNLESS(c.num_inputs() == 1 && c.num_outputs() == 1,
                       "feedback.controllers[" + std::to_string(j) + "]: expected SISO");
    POISE_THROW_UNLESS(std::abs(c.ts() - ts) <= 1e-12 * ts,
                       "feedback.controllers[" + std::to_string(j) + "]: expected sample time " +
                           format_number(ts) + " s, got " + format_number(c.ts()));
  }
  require_finite("feedback.S", S);
  require_finite("feedback.A", A);
  require_finite("feedback.poi_row", Matrix(poi_row));
  require_finite("feedback.disturbance_row", Matrix(disturbance_row));
}

DofFeedback DofFeedback::from_stage(const Stage& stage) {
  DofFeedback f;
  f.S = stage.sensor_to_dof();
  f.A = stage.dof_to_actuator();
  for (Index j = 0; j < 3; ++j) f.controllers.push_back(stage.dof_controller(j));
  const PlatePoint p = stage.config().poi;
  f.poi_row = Vector(3);
  f.poi_row << 1.0, p.y_m, -p.x_m;
  const PlatePoint q = stage.config().disturbance;
  f.disturbance_row = Vector(3);
  f.disturbance_row << 1.0, q.y_m, -q.x_m;
  f.computational_delay = stage.config().computational_delay;
  f.ts = 1.0 / stage.config().fs_hz;
  return f;
}

void InferentialOptions::validate() const {
  POISE_THROW_UNLESS(
      std::isfinite(blend_hz) && blend_hz >= 0,
      "inferential.blend_hz: expected ≥ 0 (0: no low-pass), got " + format_number(blend_hz));
  POISE_THROW_UNLESS(std::isfinite(compensation_hz) && compensation_hz >= 0,
                     "inferential.compensation_hz: expected ≥ 0 (0: no low-pass), got " +
                         format_number(compensation_hz));
  POISE_THROW_UNLESS(
      std::isfinite(compensation_gain) && compensation_gain >= 0 && compensation_gain <= 1,
      "inferential.compensation_gain: expected in [0, 1], got " + format_number(compensation_gain));
  require_finite("inferential.acceleration_feedforward", Matrix(acceleration_feedforward));
}

Matrix rigid_body_mass_inverse(const StateSpace& P) {
  POISE_THROW_UNLESS(!P.is_discrete(), "model: expected a continuous model for its M_inv");
  require_finite("model.A", P.A());
  require_finite("model.B", P.B());
  require_finite("model.C", P.C());
  const Index n = P.num_states();
  if (n == 0) return Matrix::Zero(P.num_outputs(), P.num_inputs());
  // σ = 10⁻⁴ ω_min: s² P(s) = M_inv + s V + s² (D + static compliance of the modes) + …, so
  // the error is relative (σ/ω_min)² for the modes; V (a 1/s term) is checked below.
  const CVector ev = P.A().eigenvalues();
  const double big = ev.cwiseAbs().maxCoeff();
  double w_min = std::numeric_limits<double>::infinity();
  for (Index i = 0; i < ev.size(); ++i)
    if (std::abs(ev(i)) > 1e-6 * std::max(1.0, big)) w_min = std::min(w_min, std::abs(ev(i)));
  if (!std::isfinite(w_min)) w_min = 1.0;
  const double sigma = 1e-4 * w_min;
  const auto s2P = [&](double s) {
    const Matrix X = (s * Matrix::Identity(n, n) - P.A()).fullPivLu().solve(P.B());  // (sI − A)⁻¹ B
    return Matrix(s * s * (P.C() * X + P.D()));
  };
  const Matrix f1 = s2P(sigma), f2 = s2P(sigma / 2);
  POISE_THROW_UNLESS((f1 - f2).norm() <= 1e-6 * std::max(f1.norm(), 1e-300),
                     "model: s² P(s) does not settle as s → 0 (no rigid-body double "
                     "integrators, a 1/s term, or a pole near 0)");
  return f2 + (f2 - f1) / 3.0;  // Richardson on the σ² term
}

namespace {
// S M_inv A (3×3) with its size checks; throws for a singular one.
Eigen::FullPivLU<Matrix> controlled_inverse_mass(const DofFeedback& fb, const Matrix& m_inv) {
  fb.validate();
  POISE_THROW_UNLESS(m_inv.rows() == fb.ny() && m_inv.cols() == fb.nu(),
                     "m_inv: expected " + shape_string(fb.ny(), fb.nu()) +
                         " (sensors × actuators), got " + shape_string(m_inv.rows(), m_inv.cols()));
  require_finite("m_inv", m_inv);
  const Matrix W = fb.S * m_inv * fb.A;
  Eigen::FullPivLU<Matrix> lu(W);
  const Vector sv = Eigen::JacobiSVD<Matrix>(W).singularValues();
  POISE_THROW_UNLESS(sv(0) > 0 && sv(sv.size() - 1) > 1e-10 * sv(0),
                     "m_inv: S·M_inv·A is not invertible (singular values " + format_number(sv(0)) +
                         " … " + format_number(sv(sv.size() - 1)) +
                         "): the model has fewer than 3 rigid-body modes in the controlled "
                         "coordinates");
  return lu;
}
}  // namespace

Matrix controlled_mass_matrix(const DofFeedback& fb, const Matrix& m_inv) {
  return controlled_inverse_mass(fb, m_inv).inverse();
}

Vector acceleration_feedforward_gain(const DofFeedback& fb, const Matrix& m_inv) {
  // k_a = A M e₀, M = (S M_inv A)⁻¹: the DOF forces that give the model's rigid body the
  // accelerations [a_ref, 0, 0].
  const Vector e0 = Vector::Unit(3, 0);
  return fb.A * controlled_inverse_mass(fb, m_inv).solve(e0);
}

Vector acceleration_feedforward_gain(const DofFeedback& fb, const ObserverDesign& design) {
  const AugmentedPlant& p = design.plant;
  POISE_THROW_UNLESS(p.A.rows() > 0 && p.Bu.rows() == p.A.rows() && p.Cy.cols() == p.A.rows(),
                     "observer: expected its continuous augmented plant (A, Bu, Cy)");
  const Matrix D = p.Dyu.size() ? p.Dyu : Matrix::Zero(p.Cy.rows(), p.Bu.cols());
  return acceleration_feedforward_gain(fb, rigid_body_mass_inverse(StateSpace(p.A, p.Bu, p.Cy, D)));
}

double feedforward_time_shift_s(const DofFeedback& fb) {
  return (0.5 + (fb.computational_delay ? 1.0 : 0.0)) * fb.ts;
}

namespace {

// The observer's current estimator in blocks: state x̂(k−1), inputs [u(k−1); y(k)], outputs
// ẑ(k), d̂(k); without an observer no states, zero feedthrough.
struct ObserverBlocks {
  Matrix Ao, Bou, Boy, Coz, Cod;  // x̂⁺ = Ao x̂ + Bou u + Boy y; ẑ, d̂ rows of C
  Matrix Dozu, Dozy, Dodu, Dody;  // the ẑ and d̂ rows of D, u and y columns
};

// The blocks of the observer's current estimator, after checking it against the loop.
ObserverBlocks observer_blocks(const DofFeedback& fb, const ObserverDesign* observer,
                               const InferentialOptions& opt) {
  const Index ny = fb.ny(), nu = fb.nu();
  ObserverBlocks ob;
  ob.Ao = Matrix(0, 0);
  ob.Bou = Matrix(0, nu);
  ob.Boy = Matrix(0, ny);
  ob.Coz = Matrix(1, 0);
  ob.Cod = Matrix(1, 0);
  ob.Dozu = Matrix::Zero(1, nu);
  ob.Dozy = Matrix::Zero(1, ny);
  ob.Dodu = Matrix::Zero(1, nu);
  ob.Dody = Matrix::Zero(1, ny);
  if (observer) {
    POISE_THROW_UNLESS(observer->ok(), "observer: the design failed (" + observer->message + ")");
    POISE_THROW_UNLESS(observer->ts > 0 && observer->M.size() > 0,
                       "observer: expected a discrete design");
    POISE_THROW_UNLESS(std::abs(observer->ts - fb.ts) <= 1e-12 * fb.ts,
                       "observer: sample time " + format_number(observer->ts) +
                           " s, the controllers run at " + format_number(fb.ts) + " s");
    POISE_THROW_UNLESS(
        observer->nu() == nu && observer->ny() == ny && observer->nz() >= 1 && observer->nd() >= 1,
        "observer: expects " + std::to_string(observer->nu()) + " inputs and " +
            std::to_string(observer->ny()) + " sensors, the loop has " + std::to_string(nu) +
            " and " + std::to_string(ny));
    const StateSpace o = discrete_observer_system(*observer);
    const Index dz = observer->nz();  // the first d̂ row
    ob.Ao = o.A();
    ob.Bou = o.B().leftCols(nu);
    ob.Boy = o.B().rightCols(ny);
    ob.Coz = o.C().topRows(1);
    ob.Cod = o.C().middleRows(dz, 1);
    ob.Dozu = o.D().topLeftCorner(1, nu);
    ob.Dozy = o.D().block(0, nu, 1, ny);
    ob.Dodu = o.D().block(dz, 0, 1, nu);
    ob.Dody = o.D().block(dz, nu, 1, ny);
  } else {
    POISE_THROW_UNLESS(!opt.compensate_disturbance,
                       "inferential.compensate_disturbance: needs an observer (its d̂)");
  }
  return ob;
}

// The low-passes of the estimated deformation and of the compensated d̂ (Butterworth, Tustin),
// or unit gains: F(s) = ω²/(s² + √2 ω s + ω²), ω = 2π f_hz, for f_hz > 0.
StateSpace low_pass(double f_hz, double ts) {
  if (f_hz <= 0) return StateSpace::gain(Matrix::Identity(1, 1), ts);
  const double w = 2 * M_PI * f_hz;
  Matrix A(2, 2), B(2, 1), C(1, 2);
  A << 0, 1, -w * w, -std::sqrt(2.0) * w;
  B << 0, 1;
  C << w * w, 0;
  return c2d(StateSpace(A, B, C, Matrix::Zero(1, 1)), ts, DiscretizationMethod::kTustin);
}

// State ξ = [x̂ (no); x_f (nf); x_g (ng); x_c (nc); u(k−1) (nu); u_c(k−1) (nu, delay only)]:
// the block sizes, their first indices and the order n.
struct StateLayout {
  Index no = 0, nf = 0, ng = 0, nc = 0, nu = 0;
  bool delay = false;
  Index io = 0, jf = 0, jg = 0, ic = 0, ip = 0, id = 0, n = 0;
};

StateLayout state_layout(Index no, Index nf, Index ng, Index nc, Index nu, bool delay) {
  StateLayout s;
  s.no = no;
  s.nf = nf;
  s.ng = ng;
  s.nc = nc;
  s.nu = nu;
  s.delay = delay;
  s.io = 0;
  s.jf = no;
  s.jg = no + nf;
  s.ic = s.jg + ng;
  s.ip = s.ic + nc;
  s.id = s.ip + nu;
  s.n = s.id + (delay ? nu : 0);
  return s;
}

// The signals of the controller as maps of its state ξ, the sensors y and the setpoint r_z.
struct ControllerMaps {
  Matrix T;               // ẑ_RB = T y
  Matrix Zx, Zy, Hx, Hy;  // ẑ = Zx ξ + Zy y, d̂ = Hx ξ + Hy y
  Matrix Ex, Ey;          // e = Ex ξ + Ey y + Er r_z
  Vector Er;
  Matrix Sx;          // x_c = Sx ξ
  Matrix Ux, Uy, Ur;  // u_c = Ux ξ + Uy y + Ur r_z + Ua a_ref
  Matrix Ua;          // nu × 1 with feedforward, nu × 0 without
};

ControllerMaps controller_maps(const DofFeedback& fb, const InferentialOptions& opt,
                               bool has_observer, const ObserverBlocks& ob, const StateSpace& dof,
                               const StateSpace& F, const StateSpace& Fd, const StateLayout& s) {
  const Index ny = fb.ny(), nu = s.nu, no = s.no, nf = s.nf, ng = s.ng, nc = s.nc, n = s.n;
  const Index io = s.io, jf = s.jf, jg = s.jg, ic = s.ic, ip = s.ip;
  const Matrix &Cc = dof.C(), &Dc = dof.D();
  ControllerMaps mp;
  mp.T = fb.poi_row.transpose() * fb.S;  // ẑ_RB = T y
  const Matrix& T = mp.T;
  // ẑ = Zx ξ + Zy y and d̂ = Hx ξ + Hy y (observer), δ̂ = ẑ − ẑ_RB, the estimated deformation.
  Matrix &Zx = mp.Zx, &Hx = mp.Hx;
  Zx = Matrix::Zero(1, n);
  Hx = Matrix::Zero(1, n);
  Zx.block(0, io, 1, no) = ob.Coz;
  Zx.block(0, ip, 1, nu) = ob.Dozu;
  Hx.block(0, io, 1, no) = ob.Cod;
  Hx.block(0, ip, 1, nu) = ob.Dodu;
  mp.Zy = has_observer ? ob.Dozy : T;
  mp.Hy = ob.Dody;
  const Matrix &Zy = mp.Zy, &Hy = mp.Hy;
  // The heave correction c = F δ̂ = Kx ξ + Ky y; m = S y + e₀ c; e = e₀ r − m.
  Matrix Kx = Matrix::Zero(1, n), Ky = Matrix::Zero(1, ny);
  if (has_observer) {
    Kx.block(0, jf, 1, nf) = F.C();
    Kx += F.D()(0, 0) * Zx;
    Ky = F.D()(0, 0) * (Zy - T);
  }
  Vector e0 = Vector::Zero(3);
  e0(0) = 1.0;
  mp.Ex = -e0 * Kx;
  mp.Ey = -(fb.S + e0 * Ky);
  mp.Er = e0;
  const Matrix &Ex = mp.Ex, &Ey = mp.Ey;
  const Vector& Er = mp.Er;
  // u_c = Ux ξ + Uy y + Ur r_z (with the compensation −G F_d d̂, G = A g_dᵀ).
  Matrix& Sx = mp.Sx;
  Sx = Matrix::Zero(nc, n);
  Sx.block(0, ic, nc, nc).setIdentity();
  Matrix &Ux = mp.Ux, &Uy = mp.Uy;
  Ux = fb.A * (Cc * Sx + Dc * Ex);
  Uy = fb.A * Dc * Ey;
  mp.Ur = fb.A * Dc * Er;
  // u_ff = k_a a_ref, outside the loop.
  mp.Ua =
      opt.acceleration_feedforward.size() ? Matrix(opt.acceleration_feedforward) : Matrix(nu, 0);
  if (opt.compensate_disturbance) {
    const Vector G = opt.compensation_gain * (fb.A * fb.disturbance_row);
    Matrix Gx = Fd.D()(0, 0) * Hx;
    if (ng) Gx.block(0, jg, 1, ng) += Fd.C();
    Ux -= G * Gx;
    Uy -= G * (Fd.D()(0, 0) * Hy);
  }
  return mp;
}

// The controller [y; r_z] → [u; ẑ] with the state ξ: the filter, DOF-controller and delay
// updates from the maps.
StateSpace assemble_controller(const DofFeedback& fb, const ObserverBlocks& ob,
                               const StateSpace& dof, const StateSpace& F, const StateSpace& Fd,
                               const StateLayout& s, const ControllerMaps& mp) {
  const Index ny = fb.ny(), nu = s.nu, no = s.no, nf = s.nf, ng = s.ng, nc = s.nc, n = s.n;
  const Index io = s.io, jf = s.jf, jg = s.jg, ic = s.ic, ip = s.ip, id = s.id;
  const Matrix &Ac = dof.A(), &Bc = dof.B();
  const Matrix &T = mp.T, &Zx = mp.Zx, &Zy = mp.Zy, &Hx = mp.Hx, &Hy = mp.Hy;
  const Matrix &Ex = mp.Ex, &Ey = mp.Ey, &Sx = mp.Sx, &Ux = mp.Ux, &Uy = mp.Uy, &Ur = mp.Ur;
  const Vector& Er = mp.Er;
  const Matrix& Ua = mp.Ua;
  const Index na = Ua.cols(), ni = ny + 1 + na;  // inputs [y; r_z; a_ref]
  Matrix AK = Matrix::Zero(n, n), BK = Matrix::Zero(n, ni);
  AK.block(io, io, no, no) = ob.Ao;
  AK.block(io, ip, no, nu) = ob.Bou;
  BK.block(io, 0, no, ny) = ob.Boy;
  if (nf) {
    // x_f⁺ = A_f x_f + B_f δ̂.
    AK.block(jf, jf, nf, nf) = F.A();
    AK.middleRows(jf, nf) += F.B() * Zx;
    BK.block(jf, 0, nf, ny) = F.B() * (Zy - T);
  }
  if (ng) {
    // x_g⁺ = A_g x_g + B_g d̂.
    AK.block(jg, jg, ng, ng) = Fd.A();
    AK.middleRows(jg, ng) += Fd.B() * Hx;
    BK.block(jg, 0, ng, ny) = Fd.B() * Hy;
  }
  AK.middleRows(ic, nc) = Ac * Sx + Bc * Ex;
  BK.block(ic, 0, nc, ny) = Bc * Ey;
  BK.block(ic, ny, nc, 1) = Bc * Er;
  Matrix CK = Matrix::Zero(nu + 1, n), DK = Matrix::Zero(nu + 1, ni);
  if (s.delay) {
    AK.middleRows(id, nu) = Ux;  // u_c(k) becomes u_c(k−1)
    BK.block(id, 0, nu, ny) = Uy;
    BK.block(id, ny, nu, 1) = Ur;
    BK.block(id, ny + 1, nu, na) = Ua;
    AK.block(ip, id, nu, nu).setIdentity();  // u(k) = u_c(k−1) becomes u(k−1)
    CK.block(0, id, nu, nu).setIdentity();
  } else {
    AK.middleRows(ip, nu) = Ux;
    BK.block(ip, 0, nu, ny) = Uy;
    BK.block(ip, ny, nu, 1) = Ur;
    BK.block(ip, ny + 1, nu, na) = Ua;
    CK.topRows(nu) = Ux;
    DK.block(0, 0, nu, ny) = Uy;
    DK.block(0, ny, nu, 1) = Ur;
    DK.block(0, ny + 1, nu, na) = Ua;
  }
  CK.row(nu) = Zx;
  DK.block(nu, 0, 1, ny) = Zy;
  std::vector<Channel> in = make_channels("y", ny, "y"), out = make_channels("u", nu, "u");
  in.push_back({"r_z", "r"});
  if (na) in.push_back({"a_ref", "a"});
  out.push_back({"z_hat", "z_hat"});
  return StateSpace(AK, BK, CK, DK, fb.ts, in, out);
}

}  // namespace

StateSpace inferential_controller(const DofFeedback& fb, const ObserverDesign* observer,
                                  const InferentialOptions& opt) {
  fb.validate();
  opt.validate();
  const Index nu = fb.nu();
  POISE_THROW_UNLESS(
      opt.acceleration_feedforward.size() == 0 || opt.acceleration_feedforward.size() == nu,
      "inferential.acceleration_feedforward: expected " + std::to_string(nu) +
          " entries (one per actuator) or none, got " +
          std::to_string(opt.acceleration_feedforward.size()));
  // The observer's current estimator: state x̂(k−1), inputs [u(k−1); y(k)], outputs ẑ(k), d̂(k).
  const ObserverBlocks ob = observer_blocks(fb, observer, opt);
  const Index no = ob.Ao.rows();

  // The three DOF controllers, block diagonal: e_dof (3) → u_dof (3).
  const StateSpace dof = append(append(fb.controllers[0], fb.controllers[1]), fb.controllers[2]);
  const Index nc = dof.num_states();
  // The low-passes of the estimated deformation and of the compensated d̂ (Butterworth, Tustin),
  // or unit gains.
  const StateSpace F = low_pass(opt.blend_hz, fb.ts), Fd = low_pass(opt.compensation_hz, fb.ts);
  const Index nf = observer ? F.num_states() : 0;
  const Index ng = opt.compensate_disturbance ? Fd.num_states() : 0;

  // State ξ = [x̂ (no); x_f (nf); x_g (ng); x_c (nc); u(k−1) (nu); u_c(k−1) (nu, delay only)].
  const StateLayout s = state_layout(no, nf, ng, nc, nu, fb.computational_delay);
  // ẑ, d̂, the DOF errors e and the actuator commands u_c in ξ, y, r_z (controller_maps).
  const ControllerMaps mp = controller_maps(fb, opt, observer != nullptr, ob, dof, F, Fd, s);
  return assemble_controller(fb, ob, dof, F, Fd, s, mp);
}

StateSpace inferential_controller_u(const DofFeedback& feedback, const ObserverDesign* observer,
                                    const InferentialOptions& options) {
  const StateSpace k = inferential_controller(feedback, observer, options);
  std::vector<Index> in(static_cast<size_t>(k.num_inputs())), out;
  for (Index i = 0; i < k.num_inputs(); ++i) in[static_cast<size_t>(i)] = i;
  out = k.output_indices("u");
  return k.subsystem(in, out);
}

StateSpace close_inferential_loop(const StateSpace& P, const StateSpace& K) {
  POISE_THROW_UNLESS(
      P.is_discrete() && K.is_discrete() && std::abs(P.ts() - K.ts()) <= 1e-12 * K.ts(),
      "close_inferential_loop: expected a sampled plant at the controller's sample time");
  const std::vector<Index> pu = P.input_indices("u"), pd = P.input_indices("d"),
                           py = P.output_indices("y"), pz = P.output_indices("z");
  const std::vector<Index> ky = K.input_indices("y"), kr = K.input_indices("r"),
                           ka = K.input_indices("a"), ku = K.output_indices("u"),
                           kz = K.output_indices("z_hat");
  const Index nu = static_cast<Index>(pu.size()), ny = static_cast<Index>(py.size()),
              nd = static_cast<Index>(pd.size()), nz = static_cast<Index>(pz.size());
  POISE_THROW_UNLESS(nu > 0 && ny > 0 && nz > 0 && nd > 0,
                     "plant: expected input groups u, d and output groups y, z");
  POISE_THROW_UNLESS(static_cast<Index>(ky.size()) == ny && static_cast<Index>(ku.size()) == nu &&
                         kr.size() == 1 && kz.size() == 1 && ka.size() <= 1,
                     "controller: expected inputs y (" + std::to_string(ny) +
                         "), r_z and optionally a_ref, outputs u (" + std::to_string(nu) +
                         ") and z_hat");
  POISE_THROW_UNLESS(P.D().cwiseAbs().maxCoeff() == 0.0,
                     "plant: expected no feedthrough (a sampled plant with a zero-order hold)");
  const StateSpace Puy = P.select("u", "y"), Pdy = P.select("d", "y"), Puz = P.select("u", "z");
  const StateSpace Kyu = K.select("y", "u"), Kru = K.select("r", "u"), Kyz = K.select("y", "z_hat"),
                   Krz = K.select("r", "z_hat");
  // The reference inputs [r_z; a_ref]: a_ref enters like r_z (K's feedthrough and state
  // update), so both are handled as one block of nr columns.
  std::vector<Index> kref = kr;
  kref.insert(kref.end(), ka.begin(), ka.end());
  const Index nr = static_cast<Index>(kref.size());
  const Matrix Bref = K.B()(Eigen::all, kref), Duref = K.D()(ku, kref), Dzref = K.D()(kz, kref);
  const Matrix &Ap = P.A(), &Bu = Puy.B(), &Bd = Pdy.B(), &Cy = Puy.C(), &Cz = Puz.C();
  const Matrix &AK = K.A(), &BKy = Kyu.B(), &CKu = Kyu.C(), &CKz = Kyz.C();
  const Matrix &DKuy = Kyu.D(), &DKzy = Kyz.D();
  const Index np = Ap.rows(), nk = AK.rows(), n = np + nk, nw = nd + nr + ny;
  Matrix A(n, n), B = Matrix::Zero(n, nw);
  A << Ap + Bu * DKuy * Cy, Bu * CKu, BKy * Cy, AK;
  B.block(0, 0, np, nd) = Bd;
  B.block(0, nd, np, nr) = Bu * Duref;
  B.block(0, nd + nr, np, ny) = Bu * DKuy;
  B.block(np, nd, nk, nr) = Bref;
  B.block(np, nd + nr, nk, ny) = BKy;
  const Index no = nz + 1 + nu + ny;
  Matrix C = Matrix::Zero(no, n), D = Matrix::Zero(no, nw);
  C.block(0, 0, nz, np) = Cz;
  C.block(nz, 0, 1, np) = DKzy * Cy;
  C.block(nz, np, 1, nk) = CKz;
  D.block(nz, nd, 1, nr) = Dzref;
  D.block(nz, nd + nr, 1, ny) = DKzy;
  C.block(nz + 1, 0, nu, np) = DKuy * Cy;
  C.block(nz + 1, np, nu, nk) = CKu;
  D.block(nz + 1, nd, nu, nr) = Duref;
  D.block(nz + 1, nd + nr, nu, ny) = DKuy;
  C.block(nz + 1 + nu, 0, ny, np) = Cy;
  D.block(nz + 1 + nu, nd + nr, ny, ny).setIdentity();
  std::vector<Channel> in = make_channels("d", nd, "d");
  in.push_back({"r_z", "r"});
  if (!ka.empty()) in.push_back({"a_ref", "a"});
  for (const Channel& c : make_channels("n", ny, "n")) in.push_back(c);
  std::vector<Channel> out = make_channels("z", nz, "z");
  out.push_back({"z_hat", "z_hat"});
  for (const Channel& c : make_channels("u", nu, "u")) out.push_back(c);
  for (const Channel& c : make_channels("y", ny, "y")) out.push_back(c);
  return StateSpace(A, B, C, D, K.ts(), in, out);
}

Vector margin_grid(double ts, const Vector& modes_hz, const Vector& damping, Index points) {
  POISE_THROW_UNLESS(ts > 0 && points >= 2, "margin_grid: expected ts > 0 and ≥ 2 points");
  POISE_THROW_UNLESS(damping.size() == modes_hz.size(),
                     "margin_grid: expected one damping ratio per mode");
  const double f_max = 0.499 / ts;
  std::vector<double> f;
  const Vector base = logspace_hz(0.1, f_max, points);
  f.assign(base.data(), base.data() + base.size());
  for (Index i = 0; i < modes_hz.size(); ++i) {
    const double zeta = std::max(damping(i), 1e-4);
    for (int k = -3; k <= 3; ++k) {
      const double fk = modes_hz(i) * (1.0 + k * zeta);
      if (fk > 0.1 && fk < f_max) f.push_back(fk);
    }
  }
  std::sort(f.begin(), f.end());
  return Eigen::Map<const Vector>(f.data(), static_cast<Index>(f.size()));
}

namespace {

// The closed loop's poles: the pole members of @p s from the closed-loop A.
void closed_loop_poles(const Matrix& A_cl, double ts, LoopStability& s) {
  const CVector ev = A_cl.eigenvalues();
  Index worst = 0;
  s.unstable_poles = 0;
  for (Index i = 0; i < ev.size(); ++i) {
    if (std::abs(ev(i)) > std::abs(ev(worst))) worst = i;
    if (std::abs(ev(i)) >= 1.0) ++s.unstable_poles;
  }
  s.max_abs_pole = ev.size() ? std::abs(ev(worst)) : 0.0;
  s.max_abs_pole_hz = ev.size() ? std::abs(std::arg(ev(worst))) / (2 * M_PI * ts) : 0.0;
  s.stable = s.max_abs_pole < 1.0;
  s.message.clear();
  if (!s.stable)
    s.message = "unstable on the true plant: " + std::to_string(s.unstable_poles) +
                " closed-loop pole(s) outside the unit circle, the largest at |λ| = " +
                format_number(s.max_abs_pole) + " (" + format_number(s.max_abs_pole_hz) + " Hz)";
}

}  // namespace

void loop_margins(const std::vector<CMatrix>& plant, const std::vector<CMatrix>& controller,
                  const Vector& freq_hz, LoopStability& s) {
  const size_t nf = static_cast<size_t>(freq_hz.size());
  POISE_THROW_UNLESS(plant.size() == nf && controller.size() == nf,
                     "loop_margins: expected one plant and one controller response per frequency");
  s.freq_hz = freq_hz;
  s.sensitivity_max.resize(freq_hz.size());
  s.sensitivity_output_max.resize(freq_hz.size());
  s.modulus_margin = s.modulus_margin_output = std::numeric_limits<double>::infinity();
  s.modulus_margin_hz = s.modulus_margin_output_hz = 0.0;
  s.output_direction = CVector();
  const auto inv = [](double x) {
    return x > 0 ? 1.0 / x : std::numeric_limits<double>::infinity();
  };
  for (size_t k = 0; k < nf; ++k) {
    const CMatrix &P = plant[k], &K = controller[k];
    POISE_THROW_UNLESS(K.rows() == P.cols() && K.cols() == P.rows(),
                       "loop_margins: controller " + shape_string(K.rows(), K.cols()) +
                           " does not fit the plant " + shape_string(P.rows(), P.cols()));
    const Index kk = static_cast<Index>(k);
    // I + L_i = I − K P (plant input), I + L_o = I − P K (plant output).
    const CMatrix Ii = CMatrix::Identity(K.rows(), K.rows()) - K * P;
    const CMatrix Io = CMatrix::Identity(P.rows(), P.rows()) - P * K;
    // σ_min from the Hermitian eigenproblem of A Aᴴ (ascending eigenvalues; the eigenvector of
    // the smallest is A's left singular vector u_min). The margins are O(0.01–1) against
    // σ_max = O(1–100), so the squared problem keeps them to ~1e-11, at a fraction of a complex
    // Jacobi SVD's cost (which the design's search calls at 400 frequencies per evaluation).
    const Eigen::SelfAdjointEigenSolver<CMatrix> ei(Ii * Ii.adjoint(), Eigen::EigenvaluesOnly);
    const Eigen::SelfAdjointEigenSolver<CMatrix> eo(Io * Io.adjoint());
    const double smin_i = std::sqrt(std::max(0.0, ei.eigenvalues()(0)));
    const double smin_o = std::sqrt(std::max(0.0, eo.eigenvalues()(0)));
    s.sensitivity_max(kk) = inv(smin_i);
    s.sensitivity_output_max(kk) = inv(smin_o);
    if (smin_i < s.modulus_margin) {
      s.modulus_margin = smin_i;
      s.modulus_margin_hz = freq_hz(kk);
    }
    if (smin_o < s.modulus_margin_output) {
      s.modulus_margin_output = smin_o;
      s.modulus_margin_output_hz = freq_hz(kk);
      // (I + L_o)⁻¹ = V Σ⁻¹ Uᴴ: its largest gain is for the input direction u_min.
      CVector u = eo.eigenvectors().col(0);
      Index big = 0;
      u.cwiseAbs().maxCoeff(&big);
      if (std::abs(u(big)) > 0) u *= std::conj(u(big)) / std::abs(u(big));
      s.output_direction = u;
    }
  }
}

LoopStability loop_stability(const StateSpace& P, const StateSpace& K, const Vector& freq_hz) {
  const StateSpace cl = close_inferential_loop(P, K);
  LoopStability s;
  closed_loop_poles(cl.A(), K.ts(), s);
  // L = −K_yu P_uy at the plant input, −P_uy K_yu at the output.
  const StateSpace Puy = P.select("u", "y");
  const StateSpace Kyu = K.select("y", "u");
  const FrfData gp = frequency_response(Puy, freq_hz), gk = frequency_response(Kyu, freq_hz);
  loop_margins(gp.response(), gk.response(), freq_hz, s);
  return s;
}

LoopStability loop_stability_uy(const StateSpace& P, const StateSpace& K, const Vector& freq_hz) {
  POISE_THROW_UNLESS(
      P.is_discrete() && K.is_discrete() && std::abs(P.ts() - K.ts()) <= 1e-12 * K.ts(),
      "loop_stability_uy: expected a sampled plant at the controller's sample time");
  POISE_THROW_UNLESS(K.num_inputs() == P.num_outputs() && K.num_outputs() == P.num_inputs(),
                     "loop_stability_uy: the controller has " + std::to_string(K.num_inputs()) +
                         " inputs and " + std::to_string(K.num_outputs()) + " outputs, the plant " +
                         std::to_string(P.num_inputs()) + " inputs and " +
                         std::to_string(P.num_outputs()) + " outputs");
  POISE_THROW_UNLESS(P.D().size() == 0 || P.D().cwiseAbs().maxCoeff() == 0.0,
                     "loop_stability_uy: expected a plant without feedthrough");
  const Index np = P.num_states(), nk = K.num_states();
  Matrix A(np + nk, np + nk);
  A << P.A() + P.B() * K.D() * P.C(), P.B() * K.C(), K.B() * P.C(), K.A();
  LoopStability s;
  closed_loop_poles(A, K.ts(), s);
  const FrfData gp = frequency_response(P, freq_hz), gk = frequency_response(K, freq_hz);
  loop_margins(gp.response(), gk.response(), freq_hz, s);
  return s;
}

double third_order_move(double h, double start_s, double duration_s, double t_s) {
  const double T = duration_s, tau = t_s - start_s;
  if (h == 0.0 || tau <= 0.0) return 0.0;
  if (tau >= T) return h;
  const double J = 32.0 * h / (T * T * T);
  // The first half; the second mirrors it: p(T − τ) = h − p(τ).
  const auto first_half = [&](double s) {
    if (s <= T / 4) return J * s * s * s / 6.0;
    const double u = s - T / 4, p1 = J * T * T * T / 384.0, v1 = J * T * T / 32.0;
    return p1 + v1 * u + J * (T * u * u / 8.0 - u * u * u / 6.0);
  };
  return tau <= T / 2 ? first_half(tau) : h - first_half(T - tau);
}

double third_order_move_acceleration(double h, double start_s, double duration_s, double t_s) {
  const double T = duration_s, tau = t_s - start_s;
  if (h == 0.0 || tau <= 0.0 || tau >= T) return 0.0;
  const double J = 32.0 * h / (T * T * T);
  // Jerk +J on [0, T/4], −J on [T/4, 3T/4], +J on [3T/4, T].
  if (tau <= T / 4) return J * tau;
  if (tau <= 3 * T / 4) return J * (T / 2 - tau);
  return J * (tau - T);
}

InferentialRun run_inferential(const StateSpace& loop, const InferentialScenario& sc, Index N,
                               double sigma, std::uint64_t seed, Index transient, Index window,
                               double ff_shift_s) {
  POISE_THROW_UNLESS(loop.is_discrete(), sc.name + ": expected a sampled closed loop");
  POISE_THROW_UNLESS(
      N > 0 && transient >= 0 && window >= 1 && transient + window <= N,
      sc.name + ": expected 0 ≤ transient, 1 ≤ window, transient + window ≤ " + "num_samples");
  POISE_THROW_UNLESS(std::isfinite(sigma) && sigma >= 0, sc.name + ": sensor noise: expected ≥ 0");
  POISE_THROW_UNLESS(sc.move_height_m == 0.0 || (std::isfinite(sc.move_height_m) &&
                                                 sc.move_duration_s > 0 && sc.move_start_s >= 0),
                     sc.name + ": a setpoint move needs a finite height, duration > 0, start ≥ 0");
  const std::vector<Index> d = loop.input_indices("d"), r = loop.input_indices("r"),
                           a = loop.input_indices("a"), n = loop.input_indices("n");
  POISE_THROW_UNLESS(std::isfinite(ff_shift_s), sc.name + ": feedforward shift: expected finite");
  const std::vector<Index> z = loop.output_indices("z"), zh = loop.output_indices("z_hat");
  POISE_THROW_UNLESS(d.size() >= 1 && r.size() == 1 && z.size() >= 1 && zh.size() == 1,
                     sc.name + ": expected a loop from close_inferential_loop");
  const double ts = loop.ts();
  Matrix W = Matrix::Zero(N, loop.num_inputs());
  std::mt19937_64 gen(seed);
  boost::random::normal_distribution<double> normal(0.0, 1.0);
  const DisturbanceSignal& ds = sc.disturbance;
  const double rw_step = std::sqrt(ds.random_walk_intensity * ts);
  double walk = 0.0;
  Vector setpoint(N);
  for (Index k = 0; k < N; ++k) {
    const double t = static_cast<double>(k) * ts;
    double dk = ds.constant_n + walk;
    for (const Sinusoid& s : ds.sines)
      dk += s.amplitude_n * std::sin(2.0 * M_PI * s.freq_hz * t + s.phase_rad);
    W(k, d[0]) = dk;
    if (rw_step > 0) walk += rw_step * normal(gen);
    setpoint(k) = third_order_move(sc.move_height_m, sc.move_start_s, sc.move_duration_s, t);
    W(k, r[0]) = setpoint(k);
    if (!a.empty())
      W(k, a[0]) = third_order_move_acceleration(sc.move_height_m, sc.move_start_s,
                                                 sc.move_duration_s, t + ff_shift_s);
    if (sigma > 0)
      for (Index i : n) W(k, i) = sigma * normal(gen);
  }
  const Matrix Y = lsim(loop, W);
  InferentialRun run;
  run.setpoint = setpoint;
  run.z_error = Y.col(z[0]) - setpoint;
  run.z_hat_error = Y.col(z[0]) - Y.col(zh[0]);
  const Index keep = N - transient;
  const Vector e = run.z_error.tail(keep);
  run.rms_z = std::sqrt(e.squaredNorm() / static_cast<double>(keep));
  const Vector eh = (run.z_error - run.z_hat_error).tail(keep);  // ẑ − r_z
  run.rms_z_hat = std::sqrt(eh.squaredNorm() / static_cast<double>(keep));
  run.max_abs_ma = moving_stats(e, window).ma.cwiseAbs().maxCoeff();
  return run;
}

}  // namespace poise
