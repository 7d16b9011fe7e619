// The observer design: disturbance models, the augmented plant (12), the Kalman gains (13)–(14)
// and their discrete twin, and the observers as state-space systems. The runtime that steps a
// design is runtime.cc.

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

#include "internal/process_noise.h"
#include "poise/core/analysis.h"
#include "poise/core/discretize.h"
#include "poise/core/error.h"
#include "poise/observer/observer.h"

namespace poise {

// ---------------------------------------------------------------------------------------------
// Disturbance models.

DisturbanceModel DisturbanceModel::integrator(Index nd) {
  POISE_THROW_UNLESS(nd > 0, "nd: expected at least one disturbance channel");
  return {Matrix::Zero(nd, nd), Matrix::Identity(nd, nd), Matrix::Identity(nd, nd),
          Matrix::Zero(nd, nd), "integrator"};
}

namespace {
// Block-diagonal repetition of a SISO filter (a, b, c, d) over nd channels.
DisturbanceModel repeat(Index nd, const Matrix& a, const Matrix& b, const Matrix& c,
                        const Matrix& d, const std::string& kind) {
  POISE_THROW_UNLESS(nd > 0, "nd: expected at least one disturbance channel");
  const Index n = a.rows();
  DisturbanceModel m{Matrix::Zero(n * nd, n * nd), Matrix::Zero(n * nd, nd),
                     Matrix::Zero(nd, n * nd), Matrix::Zero(nd, nd), kind};
  for (Index i = 0; i < nd; ++i) {
    m.Aa.block(i * n, i * n, n, n) = a;
    m.Ba.block(i * n, i, n, 1) = b;
    m.Ca.block(i, i * n, 1, n) = c;
    m.Da(i, i) = d(0, 0);
  }
  return m;
}
}  // namespace

DisturbanceModel DisturbanceModel::double_integrator(Index nd) {
  Matrix a(2, 2), b(2, 1), c(1, 2);
  a << 0, 1, 0, 0;
  b << 0, 1;
  c << 1, 0;
  return repeat(nd, a, b, c, Matrix::Zero(1, 1), "double integrator");
}

DisturbanceModel DisturbanceModel::resonator(Index nd, double freq_hz, double damping) {
  POISE_THROW_UNLESS(
      std::isfinite(freq_hz) && freq_hz > 0,
      "freq_hz: expected a positive resonator frequency, got " + std::to_string(freq_hz));
  POISE_THROW_UNLESS(std::isfinite(damping) && damping > 0,
                     "damping: expected a positive damping ratio, got " + std::to_string(damping));
  const double w = 2 * M_PI * freq_hz;
  Matrix a(2, 2), b(2, 1), c(1, 2);
  a << 0, 1, -w * w, -2 * damping * w;
  b << 0, w;  // unit gain at the resonance scale
  c << 1, 0;
  return repeat(nd, a, b, c, Matrix::Zero(1, 1), "resonator");
}

DisturbanceModel DisturbanceModel::low_pass(Index nd, double freq_hz) {
  POISE_THROW_UNLESS(
      std::isfinite(freq_hz) && freq_hz > 0,
      "freq_hz: expected a positive corner frequency, got " + std::to_string(freq_hz));
  const double w = 2 * M_PI * freq_hz;
  return repeat(nd, Matrix::Constant(1, 1, -w), Matrix::Constant(1, 1, 1.0),
                Matrix::Constant(1, 1, 1.0), Matrix::Zero(1, 1), "low-pass");
}

DisturbanceModel DisturbanceModel::custom(const Matrix& Aa, const Matrix& Ba, const Matrix& Ca,
                                          const Matrix& Da) {
  DisturbanceModel m{Aa, Ba, Ca, Da, "custom"};
  m.validate();
  return m;
}

void DisturbanceModel::validate() const {
  const Index na = require_square("disturbance.Aa", Aa);
  require_shape("disturbance.Ba", Ba, na, -1);
  require_shape("disturbance.Ca", Ca, -1, na);
  require_shape("disturbance.Da", Da, Ca.rows(), Ba.cols());
  require_finite("disturbance.Aa", Aa);
  require_finite("disturbance.Ba", Ba);
  require_finite("disturbance.Ca", Ca);
  require_finite("disturbance.Da", Da);
  POISE_THROW_UNLESS(Ca.rows() > 0, "disturbance: expected at least one disturbance channel");
}

void ObserverTuning::validate(Index ny, Index nw) const {
  if (R.size() == 0) {
    POISE_THROW_UNLESS(
        std::isfinite(r) && r > 0,
        "r: expected a positive sensor noise intensity (m²·s), got " + std::to_string(r));
  } else {
    require_shape("R", R, ny, ny);
    require_finite("R", R);
    require_symmetric("R", R);
    Eigen::LLT<Matrix> llt(R);
    POISE_THROW_UNLESS(llt.info() == Eigen::Success, "R: expected a symmetric positive definite " +
                                                         shape_string(ny, ny) + " matrix");
  }
  if (Q.size() == 0) {
    POISE_THROW_UNLESS(std::isfinite(q) && q >= 0,
                       "q: expected a disturbance intensity ≥ 0, got " + std::to_string(q));
  } else {
    require_shape("Q", Q, nw, nw);
    require_finite("Q", Q);
    require_symmetric("Q", Q);
  }
  POISE_THROW_UNLESS(std::isfinite(q_s) && q_s >= 0,
                     "q_s: expected an actuator noise intensity ≥ 0, got " + std::to_string(q_s));
}

// ---------------------------------------------------------------------------------------------
// Augmentation, eq. (12).

AugmentedPlant augment(const StandardPlant& plant, const DisturbanceModel& model) {
  model.validate();
  POISE_THROW_UNLESS(!plant.system().is_discrete(),
                     "plant: expected a continuous-time standard plant");
  POISE_THROW_UNLESS(model.num_disturbances() == plant.nd(),
                     "disturbance: the model has " + std::to_string(model.num_disturbances()) +
                         " outputs but the plant has " + std::to_string(plant.nd()) +
                         " disturbance inputs");
  const Index nx = plant.nx(), na = model.num_states(), nw = model.num_noise_inputs();
  const Index n = nx + na;
  AugmentedPlant aug;
  aug.nx = nx;
  aug.na = na;
  aug.A = Matrix::Zero(n, n);
  aug.A.topLeftCorner(nx, nx) = plant.A();
  aug.A.topRightCorner(nx, na) = plant.Bd() * model.Ca;
  aug.A.bottomRightCorner(na, na) = model.Aa;
  aug.Bu = Matrix::Zero(n, plant.nu());
  aug.Bu.topRows(nx) = plant.Bu();
  aug.Bw = Matrix::Zero(n, nw);
  aug.Bw.topRows(nx) = plant.Bd() * model.Da;
  aug.Bw.bottomRows(na) = model.Ba;
  aug.Cy = Matrix(plant.ny(), n);
  aug.Cy << plant.Cy(), plant.Dyd() * model.Ca;
  aug.Cz = Matrix(plant.nz(), n);
  aug.Cz << plant.Cz(), plant.Dzd() * model.Ca;
  aug.Cd = Matrix::Zero(plant.nd(), n);
  aug.Cd.rightCols(na) = model.Ca;
  aug.Dyu = plant.Dyu();
  aug.Dzu = plant.Dzu();
  return aug;
}

namespace {

// Names the unobservable marginal/unstable modes of (A, Cy), pointing at a disturbance channel
// when the mode lives in the disturbance-model states. Each mode is named once: repeated
// eigenvalues (a rigid-body double integrator, several unseen rigid-body pairs) give one clause
// with their multiplicity.
std::string describe_undetectable(const AugmentedPlant& aug, bool discrete) {
  const CVector bad = unobservable_modes(aug.A, aug.Cy);
  Eigen::EigenSolver<Matrix> es(aug.A);
  std::vector<std::string> clauses;
  std::vector<int> counts;
  const auto snap = [](double v) { return std::abs(v) < 1e-6 ? 0.0 : v; };  // rad/s
  for (Index i = 0; i < bad.size(); ++i) {
    const Complex l = bad(i);
    if (discrete ? std::abs(l) < 1.0 : l.real() < 0.0) continue;
    // Eigenvector of the closest eigenvalue.
    Index best = 0;
    for (Index j = 1; j < es.eigenvalues().size(); ++j)
      if (std::abs(es.eigenvalues()(j) - l) < std::abs(es.eigenvalues()(best) - l)) best = j;
    const CVector v = es.eigenvectors().col(best);
    const double in_dist = v.tail(aug.na).norm(), total = v.norm();
    std::ostringstream os;
    os << "the mode at s = " << snap(l.real()) << (l.imag() >= 0 ? "+" : "") << snap(l.imag())
       << "j (" << snap(std::abs(l)) / (2 * M_PI) << " Hz)";
    if (aug.na > 0 && in_dist > 0.5 * total) {
      // Which disturbance channel: the row of Cd with the largest weight on v.
      const CVector dv = aug.Cd.cast<Complex>() * v;
      Index ch = 0;
      dv.cwiseAbs().maxCoeff(&ch);
      os << " of disturbance channel d" << (ch + 1)
         << " cannot be seen from y: the disturbance reaches no sensor";
    } else {
      os << " of the plant cannot be seen from y";
    }
    const auto it = std::find(clauses.begin(), clauses.end(), os.str());
    if (it != clauses.end()) {
      ++counts[static_cast<size_t>(it - clauses.begin())];
    } else {
      clauses.push_back(os.str());
      counts.push_back(1);
    }
  }
  std::string out;
  for (size_t i = 0; i < clauses.size(); ++i) {
    if (i) out += "; ";
    out += clauses[i];
    if (counts[i] > 1) out += " (" + std::to_string(counts[i]) + " eigenvalues there)";
  }
  return out;
}

// The check of design_observer: empty when the process noise reaches every mode at s = 0.
std::string unreached_zero_modes(const AugmentedPlant& a, const Matrix& Q, double q_s) {
  const Index n = a.A.rows();
  Eigen::SelfAdjointEigenSolver<Matrix> qe(0.5 * (Q + Q.transpose()));
  const Matrix Qh = qe.eigenvectors() * qe.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal();
  Matrix Bn(n, a.Bw.cols() + a.Bu.cols());
  Bn << a.Bw * Qh, std::sqrt(q_s) * a.Bu;
  std::vector<Index> keep;
  for (Index j = 0; j < Bn.cols(); ++j)
    if (Bn.col(j).norm() > 0.0) keep.push_back(j);
  Matrix B(n, static_cast<Index>(keep.size()));
  for (size_t j = 0; j < keep.size(); ++j)
    B.col(static_cast<Index>(j)) = Bn.col(keep[j]).normalized();
  Eigen::JacobiSVD<Matrix> svd(a.A, Eigen::ComputeFullU);
  const Vector& sv = svd.singularValues();
  const double tol = 1e-9 * std::max(1.0, sv.size() ? sv(0) : 0.0);
  Index dim = 0;
  for (Index i = 0; i < sv.size(); ++i) dim += sv(i) <= tol ? 1 : 0;
  if (dim == 0) return "";
  const Matrix W = svd.matrixU().rightCols(dim);  // left null space of A
  Index reached = 0;
  if (B.cols() > 0) {
    Eigen::JacobiSVD<Matrix> m(W.transpose() * B);
    for (Index i = 0; i < m.singularValues().size(); ++i)
      reached += m.singularValues()(i) > 1e-8 ? 1 : 0;
  }
  if (reached >= dim) return "";
  return "(A, Qn^½) is not stabilizable: the process noise (q, q_s) does not reach " +
         std::to_string(dim - reached) + " of the " + std::to_string(dim) +
         " directions of the modes at s = 0 (rigid-body modes, integrators), so the filter "
         "Riccati equation has no stabilizing solution (is q_s > 0?)";
}

}  // namespace

namespace observer_internal {

Matrix process_noise_intensity(const AugmentedPlant& a, const Matrix& Q, double q_s) {
  const Matrix Qn = a.Bw * Q * a.Bw.transpose() + q_s * a.Bu * a.Bu.transpose();
  return 0.5 * (Qn + Qn.transpose());
}

DiscreteNoise van_loan(const Matrix& A, const Matrix& Qn, double ts) {
  const Index n = A.rows();
  Matrix Mb = Matrix::Zero(2 * n, 2 * n);
  Mb.topLeftCorner(n, n) = -A * ts;
  Mb.topRightCorner(n, n) = Qn * ts;
  Mb.bottomRightCorner(n, n) = A.transpose() * ts;
  const Matrix F = expm(Mb);
  DiscreteNoise out;
  out.Ad = F.bottomRightCorner(n, n).transpose();
  out.Qd = out.Ad * F.topRightCorner(n, n);
  out.Qd = 0.5 * (out.Qd + out.Qd.transpose());
  return out;
}

}  // namespace observer_internal

ObserverDesign design_observer(const StandardPlant& plant, const DisturbanceModel& model,
                               const ObserverTuning& tuning, double ts) {
  POISE_THROW_UNLESS(std::isfinite(ts) && ts >= 0,
                     "ts: expected a sample time ≥ 0 s, got " + std::to_string(ts));
  ObserverDesign d;
  d.plant = augment(plant, model);
  d.disturbance = model;
  tuning.validate(plant.ny(), model.num_noise_inputs());
  d.tuning = tuning;
  d.ts = ts;
  const AugmentedPlant& a = d.plant;
  const Index ny = a.Cy.rows();

  // A disturbance channel with no path to any sensor is a design error the user must fix.
  for (Index j = 0; j < plant.nd(); ++j) {
    if (plant.Bd().col(j).norm() == 0.0 && plant.Dyd().col(j).norm() == 0.0) {
      d.status = ObserverStatus::kNotDetectable;
      d.message = "disturbance channel " + plant.system().inputs()[plant.nu() + j].name +
                  " reaches no sensor: its column of B̃d and D̃yd is zero";
      return d;
    }
  }
  if (!is_detectable(a.A, a.Cy, /*discrete=*/false)) {
    d.status = ObserverStatus::kNotDetectable;
    d.message = "augmented pair (A, C̃y) is not detectable: " + describe_undetectable(a, false);
    return d;
  }

  const Matrix R = tuning.R.size() ? tuning.R : Matrix(tuning.r * Matrix::Identity(ny, ny));
  const Index nw = model.num_noise_inputs();
  const Matrix Q = tuning.q_matrix(nw);
  const Matrix Qn = observer_internal::process_noise_intensity(a, Q, tuning.q_s);

  // The process noise must reach every mode at s = 0 (rigid-body modes, integrators): the
  // PBH test at λ = 0 on the left null space W of A (singular vectors of A) against the
  // columns of Qn^½ scaled to unit norm, which leaves their range and so the answer unchanged
  // while the q_s part, 10⁴ smaller, still counts. A mode at s = 0 that the noise does not
  // reach leaves the filter Riccati equation without a stabilizing solution, a verdict its
  // solver would otherwise reach by rounding alone (docs/hardening.md).
  if (const std::string unreached = unreached_zero_modes(a, Q, tuning.q_s); !unreached.empty()) {
    d.status = ObserverStatus::kNotStabilizable;
    d.message = unreached;
    return d;
  }

  // A failed filter Riccati equation. The augmented pair is detectable (checked above), so
  // pencil eigenvalues on the stability boundary mean a marginal mode that the process noise
  // does not reach, the same defect as a pair that is not stabilizable: which of the two the
  // solver reports depends on rounding.
  auto riccati_failed = [&](const char* which, const RiccatiResult& res) {
    const bool unreached = res.status == RiccatiStatus::kNotStabilizable ||
                           res.status == RiccatiStatus::kEigenvaluesOnBoundary;
    d.status = unreached ? ObserverStatus::kNotStabilizable : ObserverStatus::kRiccatiFailure;
    d.message = std::string(which) + " filter Riccati equation: " + to_string(res.status) +
                (res.message.empty() ? "" : ": " + res.message);
    if (unreached)
      d.message += " (the process noise does not reach every marginal mode; is q_s > 0?)";
    return d;
  };

  // (13)–(14) as the dual CARE: Aᵀ ↔ A, C̃yᵀ ↔ B.
  d.care = solve_care(a.A.transpose(), a.Cy.transpose(), Qn, R);
  if (!d.care.ok()) return riccati_failed("continuous", d.care);
  d.X = d.care.X;
  d.L = d.care.K.transpose();
  d.poles = d.care.closed_loop_poles;

  if (ts > 0) {
    // ZOH model and Van Loan's process-noise integral.
    observer_internal::DiscreteNoise dn = observer_internal::van_loan(a.A, Qn, ts);
    d.Ad = std::move(dn.Ad);
    d.Qd = std::move(dn.Qd);
    const StateSpace zoh = c2d(StateSpace(a.A, a.Bu, a.Cy, a.Dyu), ts);
    d.Bud = zoh.B();
    const Matrix Rd = R / ts;
    d.dare = solve_dare(d.Ad.transpose(), a.Cy.transpose(), d.Qd, Rd);
    if (!d.dare.ok()) return riccati_failed("discrete", d.dare);
    d.P = d.dare.X;
    // M = P C̃yᵀ (C̃y P C̃yᵀ + Rd)⁻¹, solved with a Cholesky factor of the innovation covariance.
    const Matrix S = a.Cy * d.P * a.Cy.transpose() + Rd;
    Eigen::LDLT<Matrix> ldlt(0.5 * (S + S.transpose()));
    d.M = ldlt.solve(a.Cy * d.P).transpose();
    Eigen::EigenSolver<Matrix> es(d.Ad - d.Ad * d.M * a.Cy, false);
    d.discrete_poles = es.eigenvalues();
    for (Index i = 0; i < d.discrete_poles.size(); ++i) {
      if (std::abs(d.discrete_poles(i)) >= 1.0) {
        d.status = ObserverStatus::kRiccatiFailure;
        d.message = "discrete observer is not stable (|λ| = " +
                    std::to_string(std::abs(d.discrete_poles(i))) + ")";
        return d;
      }
    }
  }
  d.status = ObserverStatus::kSuccess;
  return d;
}

ObserverDesign observer(const StandardPlant& plant, const DisturbanceModel& model,
                        const ObserverTuning& tuning, double ts) {
  ObserverDesign d = design_observer(plant, model, tuning, ts);
  if (!d.ok()) throw ObserverDesignError("observer design failed: " + d.message);
  return d;
}

StateSpace continuous_observer_system(const ObserverDesign& d) {
  const AugmentedPlant& a = d.plant;
  const Index nu = d.nu(), ny = d.ny(), nz = d.nz(), nd = d.nd();
  Matrix B(a.A.rows(), nu + ny), C(nz + nd, a.A.rows()), D = Matrix::Zero(nz + nd, nu + ny);
  B << a.Bu - d.L * a.Dyu, d.L;
  C << a.Cz, a.Cd;
  D.topLeftCorner(nz, nu) = a.Dzu;
  auto inputs = make_channels("u", nu, "u");
  for (auto& c : make_channels("y", ny, "y")) inputs.push_back(c);
  auto outputs = make_channels("z_hat", nz, "z_hat");
  for (auto& c : make_channels("d_hat", nd, "d_hat")) outputs.push_back(c);
  return StateSpace(a.A - d.L * a.Cy, B, C, D, 0.0, inputs, outputs);
}

StateSpace discrete_observer_system(const ObserverDesign& d) {
  POISE_THROW_UNLESS(d.ts > 0 && d.M.size() > 0,
                     "design: no discrete observer (designed with ts = 0)");
  const AugmentedPlant& a = d.plant;
  const Index n = a.A.rows(), nu = d.nu(), ny = d.ny(), nz = d.nz(), nd = d.nd();
  // State ξ(k) = x̂(k−1):  x̂(k) = (I − M C̃y)(Ad ξ + Bd u⁻) − M D̃yu u⁻ + M y = Φ ξ + Γu u⁻ + M y.
  const Matrix IMC = Matrix::Identity(n, n) - d.M * a.Cy;
  const Matrix Phi = IMC * d.Ad;
  const Matrix Gu = IMC * d.Bud - d.M * a.Dyu;
  Matrix B(n, nu + ny), Cout(nz + nd, n);
  B << Gu, d.M;
  Cout << a.Cz, a.Cd;
  Matrix D(nz + nd, nu + ny);
  D.leftCols(nu) = Cout * Gu;
  D.topLeftCorner(nz, nu) += a.Dzu;
  D.rightCols(ny) = Cout * d.M;
  auto inputs = make_channels("u_prev", nu, "u");
  for (auto& c : make_channels("y", ny, "y")) inputs.push_back(c);
  auto outputs = make_channels("z_hat", nz, "z_hat");
  for (auto& c : make_channels("d_hat", nd, "d_hat")) outputs.push_back(c);
  return StateSpace(Phi, B, Cout * Phi, D, d.ts, inputs, outputs);
}

}  // namespace poise
