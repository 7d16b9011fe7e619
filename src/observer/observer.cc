#include "poise/observer/observer.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>

#include "poise/core/analysis.h"
#include "poise/core/discretize.h"
#include "poise/core/error.h"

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
  POISE_THROW_UNLESS(std::isfinite(freq_hz) && freq_hz > 0,
                     "freq_hz: expected a positive resonator frequency, got " +
                         std::to_string(freq_hz));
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
  POISE_THROW_UNLESS(std::isfinite(freq_hz) && freq_hz > 0,
                     "freq_hz: expected a positive corner frequency, got " +
                         std::to_string(freq_hz));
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
    POISE_THROW_UNLESS(std::isfinite(r) && r > 0,
                       "r: expected a positive sensor noise intensity (m²·s), got " +
                           std::to_string(r));
  } else {
    require_shape("R", R, ny, ny);
    require_finite("R", R);
    require_symmetric("R", R);
    Eigen::LLT<Matrix> llt(R);
    POISE_THROW_UNLESS(llt.info() == Eigen::Success,
                       "R: expected a symmetric positive definite " + shape_string(ny, ny) +
                           " matrix");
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
  const Index n = a.A.rows(), ny = a.Cy.rows();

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
  const Matrix Q = tuning.Q.size() ? tuning.Q : Matrix(tuning.q * Matrix::Identity(nw, nw));
  Matrix Qn = a.Bw * Q * a.Bw.transpose() + tuning.q_s * a.Bu * a.Bu.transpose();
  Qn = 0.5 * (Qn + Qn.transpose());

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
    // ZOH model and Van Loan's process-noise integral:
    // exp([[−A, Qn], [0, Aᵀ]] Ts) = [[·, F12], [0, F22]], Ad = F22ᵀ, Qd = F22ᵀ F12.
    Matrix Mb = Matrix::Zero(2 * n, 2 * n);
    Mb.topLeftCorner(n, n) = -a.A * ts;
    Mb.topRightCorner(n, n) = Qn * ts;
    Mb.bottomRightCorner(n, n) = a.A.transpose() * ts;
    const Matrix F = expm(Mb);
    d.Ad = F.bottomRightCorner(n, n).transpose();
    d.Qd = d.Ad * F.topRightCorner(n, n);
    d.Qd = 0.5 * (d.Qd + d.Qd.transpose());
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

// ---------------------------------------------------------------------------------------------
// Runtime.

namespace {

// The step's product r = K [u(k−1); y(k); x̂(k−1)], K with kBlocks packets of kLanes doubles
// per column (rows zero-padded). kSets independent sets of kBlocks accumulators live in
// registers; each column costs one broadcast and kBlocks fused multiply–adds, the columns of
// each part going round-robin over the sets. x̂(k−1), the previous step's result, comes last:
// after it arrives only ⌈n/kSets⌉ dependent multiply–adds per set and the pairwise sum of the
// sets remain. The right-hand side is read where it lies (no copies, which would cost more than
// the arithmetic at these sizes); r is packet-aligned, so the next step's broadcasts of x̂ are
// forwarded from its stores. Eigen's packet layer maps to AVX-512, AVX, SSE, NEON or plain
// doubles, whatever the build targets. Two variants with the same arithmetic in the same order
// (bit-identical results): sizes known at compile time (fully unrolled, for the observers of
// the default stage) and sizes at run time.
using Packet = Eigen::internal::packet_traits<double>::type;
constexpr int kLanes = Eigen::internal::packet_traits<double>::size;
constexpr int kSets = 4;

struct Dims {
  Index n, nu, ny, nz, nd;
};
// K, its column stride, the sizes, u(k−1), y(k), r (x̂(k−1) in, [x̂(k); ẑ(k); d̂(k); 0…] out).
using Kernel = void (*)(const double*, Index, const Dims&, const double*, const double*, double*);

template <int kBlocks>
struct Accumulators {
  Packet acc[kSets][kBlocks];

  EIGEN_ALWAYS_INLINE Accumulators() {
    for (int s = 0; s < kSets; ++s)
      for (int i = 0; i < kBlocks; ++i) acc[s][i] = Eigen::internal::pset1<Packet>(0.0);
  }
  template <int s>
  EIGEN_ALWAYS_INLINE void column(const double* k, double v) {
    const Packet b = Eigen::internal::pset1<Packet>(v);
    for (int i = 0; i < kBlocks; ++i)
      acc[s][i] =
          Eigen::internal::pmadd(Eigen::internal::ploadu<Packet>(k + i * kLanes), b, acc[s][i]);
  }
  // r = the pairwise sum of the sets.
  EIGEN_ALWAYS_INLINE void store(double* r) const {
    using Eigen::internal::padd;
    for (int i = 0; i < kBlocks; ++i)
      Eigen::internal::pstore(r + i * kLanes,
                              padd(padd(acc[0][i], acc[1][i]), padd(acc[2][i], acc[3][i])));
  }
};

// Sizes at run time.
template <int kBlocks>
struct DynamicGemv {
  // acc += K(:, 0 .. len) v(0 .. len), K with column stride ld; column j into set j mod kSets.
  static EIGEN_ALWAYS_INLINE void part(Accumulators<kBlocks>& a, const double* k, Index ld,
                                       const double* v, Index len) {
    static_assert(kSets == 4);
    Index j = 0;
    for (; j + 4 <= len; j += 4, k += 4 * ld) {
      a.template column<0>(k, v[j]);
      a.template column<1>(k + ld, v[j + 1]);
      a.template column<2>(k + 2 * ld, v[j + 2]);
      a.template column<3>(k + 3 * ld, v[j + 3]);
    }
    switch (len - j) {
      case 3:
        a.template column<2>(k + 2 * ld, v[j + 2]);
        [[fallthrough]];
      case 2:
        a.template column<1>(k + ld, v[j + 1]);
        [[fallthrough]];
      case 1:
        a.template column<0>(k, v[j]);
        break;
      default:
        break;
    }
  }

  static void run(const double* K, Index ld, const Dims& d, const double* u, const double* y,
                  double* r) {
    Accumulators<kBlocks> a;
    part(a, K, ld, u, d.nu);
    part(a, K + d.nu * ld, ld, y, d.ny);
    part(a, K + (d.nu + d.ny) * ld, ld, r, d.n);
    a.store(r);
  }
};

// Sizes at compile time: the same columns into the same sets in the same order.
template <int kNu, int kNy, int kN, int kNz, int kNd>
struct FixedGemv {
  static constexpr int kBlocks = (kN + kNz + kNd + kLanes - 1) / kLanes;

  template <int j, int len, int s = 0>
  static EIGEN_ALWAYS_INLINE void part(Accumulators<kBlocks>& a, const double* k, Index ld,
                                       const double* v) {
    // Full groups of kSets columns go to sets 0 … 3; a remainder of m columns to sets m−1 … 0.
    if constexpr (j < len) {
      constexpr int full = len / kSets * kSets;
      constexpr int set = j < full ? j % kSets : j - full;
      a.template column<set>(k + j * ld, v[j]);
      part<j + 1, len>(a, k, ld, v);
    }
  }

  static void run(const double* K, Index ld, const Dims&, const double* u, const double* y,
                  double* r) {
    Accumulators<kBlocks> a;
    // The dynamic variant does the remainder columns in the order m−1 … 0; the order of the
    // multiply–adds within one set is what matters, and each set gets at most one of them.
    part<0, kNu>(a, K, ld, u);
    part<0, kNy>(a, K + kNu * ld, ld, y);
    part<0, kN>(a, K + (kNu + kNy) * ld, ld, r);
    a.store(r);
  }
};

// The kernel for the sizes: fixed for the observers of the default stage (4 actuators,
// 4 sensors, one POI, one disturbance; P1 and P2 with a 1- or 2-state disturbance model),
// dynamic for up to 4 packets per column (32 rows with AVX-512, 16 with AVX), null beyond.
Kernel small_gemv_kernel(const Dims& d) {
  if (d.nu == 4 && d.ny == 4 && d.nz == 1 && d.nd == 1) {
    switch (d.n) {
      case 7: return &FixedGemv<4, 4, 7, 1, 1>::run;
      case 8: return &FixedGemv<4, 4, 8, 1, 1>::run;
      case 9: return &FixedGemv<4, 4, 9, 1, 1>::run;
      case 10: return &FixedGemv<4, 4, 10, 1, 1>::run;
      default: break;
    }
  }
  switch ((d.n + d.nz + d.nd + kLanes - 1) / kLanes) {
    case 1: return &DynamicGemv<1>::run;
    case 2: return &DynamicGemv<2>::run;
    case 3: return &DynamicGemv<3>::run;
    case 4: return &DynamicGemv<4>::run;
    default: return nullptr;
  }
}

// ---- The modal realization's step.
//
// r holds x̃(k−1) in its first n lanes (padded to kP packets; the lanes n … n + no − 1 hold the
// u/y part of the output rows from the last step and meet zero coefficients). One step:
//   w = G [u(k−1); y(k)]                         (the u and y columns, four accumulator sets)
//   x̃(k) = w + λd ⊙ x̃(k−1) + λo ⊙ swap(x̃(k−1))  (per packet; swap exchanges lanes 2i, 2i+1)
//   o_i = (Cx_i · x̃(k−1)) + w_{n+i}             (the output rows, one dot product each)
// Only the two element-wise multiply–adds depend on the previous step.

// Exchanges the neighbouring lanes 2i and 2i+1 of a packet.
#if defined(EIGEN_VECTORIZE_AVX512)
constexpr bool kHaveSwapPairs = true;
// (The masked forms name their pass-through operand: GCC 12's unmasked ones warn about it.)
EIGEN_ALWAYS_INLINE Packet swap_pairs(const Packet& x) {
  return _mm512_mask_permute_pd(x, 0xFF, x, 0x55);
}
EIGEN_ALWAYS_INLINE double sum_lanes(const Packet& t) {
  const __m256d zero = _mm256_setzero_pd();
  const __m256d s = _mm256_add_pd(_mm512_mask_extractf64x4_pd(zero, 0xF, t, 0),
                                  _mm512_mask_extractf64x4_pd(zero, 0xF, t, 1));
  const __m128d s2 = _mm_add_pd(_mm256_castpd256_pd128(s), _mm256_extractf128_pd(s, 1));
  return _mm_cvtsd_f64(_mm_add_sd(s2, _mm_unpackhi_pd(s2, s2)));
}
#define POISE_HAVE_SUM_LANES 1
#elif defined(EIGEN_VECTORIZE_AVX)
constexpr bool kHaveSwapPairs = true;
EIGEN_ALWAYS_INLINE Packet swap_pairs(const Packet& x) { return _mm256_permute_pd(x, 0x5); }
#elif defined(EIGEN_VECTORIZE_SSE2)
constexpr bool kHaveSwapPairs = true;
EIGEN_ALWAYS_INLINE Packet swap_pairs(const Packet& x) { return _mm_shuffle_pd(x, x, 1); }
#elif defined(EIGEN_VECTORIZE_NEON) && defined(__aarch64__)
constexpr bool kHaveSwapPairs = true;
EIGEN_ALWAYS_INLINE Packet swap_pairs(const Packet& x) { return vextq_f64(x, x, 1); }
#else
constexpr bool kHaveSwapPairs = false;
EIGEN_ALWAYS_INLINE Packet swap_pairs(const Packet& x) { return x; }
#endif
#ifndef POISE_HAVE_SUM_LANES
EIGEN_ALWAYS_INLINE double sum_lanes(const Packet& t) { return Eigen::internal::predux(t); }
#endif
#undef POISE_HAVE_SUM_LANES

// The modal step's coefficients, one packet-aligned buffer with ld = kP·kLanes doubles per
// column: the u and y columns G (nu + ny columns), λd, λo, the output rows' Cx_i (no columns),
// then per output a unit packet (kLanes doubles) with a one at lane (n + i) mod kLanes. The kernel gets the buffer and the sizes {n, nu, ny, nz, nd} as plain pointers, so
// nothing is assembled on the stack for a call.
// coef points past a header of kModalHeader doubles holding {n, nu, ny, nz, nd}.
using ModalKernel = void (*)(const double* coef, const double* u, const double* y, double* r,
                             double* z, double* dh);
constexpr Index kModalHeader = 8;

template <int kP>
EIGEN_ALWAYS_INLINE void modal_step(const double* coef, Index n, Index nu, Index ny, Index nz,
                                    Index nd, const double* u, const double* y, double* r,
                                    double* z, double* dh) {
  using namespace Eigen::internal;
  constexpr Index ld = kP * kLanes;
  const double* diag = coef + (nu + ny) * ld;
  const double* off = diag + ld;
  const double* cx = off + ld;
  Accumulators<kP> a;
  DynamicGemv<kP>::part(a, coef, ld, u, nu);
  DynamicGemv<kP>::part(a, coef + nu * ld, ld, y, ny);
  Packet x[kP], w[kP];
  for (int p = 0; p < kP; ++p) x[p] = pload<Packet>(r + p * kLanes);
  for (int p = 0; p < kP; ++p) {
    w[p] = padd(padd(a.acc[0][p], a.acc[1][p]), padd(a.acc[2][p], a.acc[3][p]));
    const Packet t = pmadd(pload<Packet>(diag + p * kLanes), x[p], w[p]);
    pstore(r + p * kLanes, pmadd(pload<Packet>(off + p * kLanes), swap_pairs(x[p]), t));
  }
  // o_i = Σ lanes of (Cx_i ⊙ x̃(k−1) + e_i ⊙ w), e_i the unit packet that picks lane n + i of w:
  // all in registers (reading w_{n+i} back from r would wait on the store just issued).
  const double* unit = cx + (nz + nd) * ld;
  auto output = [&](Index i) {
    const double* ci = cx + i * ld;
    Packet t = pmul(pload<Packet>(ci), x[0]);
    for (int p = 1; p < kP; ++p) t = pmadd(pload<Packet>(ci + p * kLanes), x[p], t);
    t = pmadd(pload<Packet>(unit + i * kLanes), w[(n + i) / kLanes], t);
    return sum_lanes(t);
  };
  for (Index i = 0; i < nz; ++i) z[i] = output(i);
  for (Index i = 0; i < nd; ++i) dh[i] = output(nz + i);
}

template <int kP>
void modal_dynamic(const double* coef, const double* u, const double* y, double* r, double* z,
                   double* dh) {
  const double* s = coef - kModalHeader;
  modal_step<kP>(coef, Index(s[0]), Index(s[1]), Index(s[2]), Index(s[3]), Index(s[4]), u, y, r,
                 z, dh);
}

// Sizes at compile time (the observers of the default stage): the same arithmetic, unrolled.
template <int kP, int kN, int kNu, int kNy, int kNz, int kNd>
void modal_fixed(const double* coef, const double* u, const double* y, double* r, double* z,
                 double* dh) {
  modal_step<kP>(coef, kN, kNu, kNy, kNz, kNd, u, y, r, z, dh);
}

constexpr int packets_for(int rows) { return (rows + kLanes - 1) / kLanes; }

// ---- The split modal step, for the sizes of the default stage's observers (nu = ny = 4,
// nz = nd = 1) where the build has the reductions below.
//
// The u and y columns cost one broadcast and one multiply–add per packet of rows, so rows are
// worth a packet only when they fill it. The states go in kPc column packets as above; the
// last kNr < 3 states that would start a packet of their own (the ninth state of P2 with
// AVX-512), and the two outputs, are rows of dot products with v = [u(k−1); y(k)] instead:
//   x̃_c(k) = λd ⊙ x̃_c + λo ⊙ swap(x̃_c) + G_c v              (packets of columns)
//   x̃_r(k) = λd ⊙ x̃_r (+ λo ⊙ swap(x̃_r)) + [g_i · v]_i      (the remainder packet)
//   [ẑ; d̂] = [c_i · x̃(k−1) + h_i · v]_i                      (two dot products)
// The dot products are reduced across lanes in pairs. Only the element-wise multiply–adds on
// x̃ depend on the previous step; the remainder sums do not, so the remainder's recursion is
// one multiply–add.
//
// The coefficient buffer, in packets: G_c (column j, packet p at j·kPc + p), λd (kPx packets),
// λo (kPc, plus one when two remainder rows may form a pair), the remainder rows g_i (kPv
// packets each), then per output c_i (kPx packets) and h_i (kPv packets).
#if defined(EIGEN_VECTORIZE_AVX512) || defined(EIGEN_VECTORIZE_AVX) || \
    defined(EIGEN_VECTORIZE_SSE2)
constexpr bool kHaveSplit = true;
#else
constexpr bool kHaveSplit = false;
#endif

// sum_pair_lanes: [Σ a, Σ b] in an SSE register; widen: that register as the first lanes of a
// packet, the others zero.
#if defined(EIGEN_VECTORIZE_AVX512)
EIGEN_ALWAYS_INLINE __m128d sum_pair_lanes(const Packet& a, const Packet& b) {
  const Packet p = _mm512_add_pd(_mm512_mask_unpacklo_pd(a, 0xFF, a, b),
                                 _mm512_mask_unpackhi_pd(a, 0xFF, a, b));
  const __m256d zero = _mm256_setzero_pd();
  const __m256d h = _mm256_add_pd(_mm512_mask_extractf64x4_pd(zero, 0xF, p, 0),
                                  _mm512_mask_extractf64x4_pd(zero, 0xF, p, 1));
  return _mm_add_pd(_mm256_castpd256_pd128(h), _mm256_extractf128_pd(h, 1));
}
EIGEN_ALWAYS_INLINE Packet widen(__m128d s) { return _mm512_zextpd128_pd512(s); }
#elif defined(EIGEN_VECTORIZE_AVX)
EIGEN_ALWAYS_INLINE __m128d sum_pair_lanes(const Packet& a, const Packet& b) {
  const __m256d h = _mm256_hadd_pd(a, b);
  return _mm_add_pd(_mm256_castpd256_pd128(h), _mm256_extractf128_pd(h, 1));
}
EIGEN_ALWAYS_INLINE Packet widen(__m128d s) { return _mm256_zextpd128_pd256(s); }
#elif defined(EIGEN_VECTORIZE_SSE2)
EIGEN_ALWAYS_INLINE __m128d sum_pair_lanes(const Packet& a, const Packet& b) {
  return _mm_add_pd(_mm_unpacklo_pd(a, b), _mm_unpackhi_pd(a, b));
}
EIGEN_ALWAYS_INLINE Packet widen(__m128d s) { return s; }
#endif

// The packets of v = [u; y] for nu = ny = 4.
template <int kPv>
EIGEN_ALWAYS_INLINE void load_inputs(const double* u, const double* y, Packet* v) {
#if defined(EIGEN_VECTORIZE_AVX512)
  static_assert(kPv == 1);
  const __m512d lo = _mm512_zextpd256_pd512(_mm256_loadu_pd(u));
  v[0] = _mm512_mask_insertf64x4(lo, 0xFF, lo, _mm256_loadu_pd(y), 1);
#else
  constexpr int h = kPv / 2;
  for (int p = 0; p < h; ++p) {
    v[p] = Eigen::internal::ploadu<Packet>(u + p * kLanes);
    v[h + p] = Eigen::internal::ploadu<Packet>(y + p * kLanes);
  }
#endif
}

// The shape of the split step for n states: kPc column packets and kNr remainder rows.
struct SplitShape {
  int pc, nr, px, pv, po;  // column packets, remainder rows, state packets, v packets, λo packets
};
constexpr SplitShape split_shape(int n, int nv) {
  const int rem = n % kLanes;
  const int pc = (n >= kLanes && rem <= 2) ? n / kLanes : (n + kLanes - 1) / kLanes;
  const int nr = n - pc * kLanes > 0 ? n - pc * kLanes : 0;
  return {pc, nr, pc + (nr > 0), nv / kLanes, pc + (nr == 2)};
}
// The doubles of the split step's coefficients for nu = ny = 4, nz = nd = 1 (the layout below).
constexpr Index split_coefficients(const SplitShape& s) {
  return Index(kLanes) * (8 * s.pc + s.px + s.po + s.nr * s.pv + 2 * (s.px + s.pv));
}

template <int kN>
EIGEN_ALWAYS_INLINE void split_modal(const double* coef, const double* u, const double* y,
                                     double* r, double* z, double* dh) {
  using namespace Eigen::internal;
  constexpr SplitShape s = split_shape(kN, 8);
  constexpr int kPc = s.pc, kNr = s.nr, kPx = s.px, kPv = s.pv;
  constexpr int kSets = kPc <= 2 ? 4 : 2;
  const double* lam_d = coef + 8 * kPc * kLanes;
  const double* lam_o = lam_d + kPx * kLanes;
  const double* rows = lam_o + s.po * kLanes;
  const double* outs = rows + kNr * kPv * kLanes;
  Packet v[kPv], x[kPx];
  load_inputs<kPv>(u, y, v);
  for (int p = 0; p < kPx; ++p) x[p] = pload<Packet>(r + p * kLanes);
  // G_c v: column j into set j mod kSets, the first of each set a product.
  Packet acc[kSets][kPc];
  auto column = [&](int j, double vj) {
    const Packet b = pset1<Packet>(vj);
    for (int p = 0; p < kPc; ++p) {
      const Packet g = pload<Packet>(coef + (j * kPc + p) * kLanes);
      acc[j % kSets][p] = j < kSets ? pmul(g, b) : pmadd(g, b, acc[j % kSets][p]);
    }
  };
  for (int j = 0; j < 4; ++j) column(j, u[j]);
  for (int j = 0; j < 4; ++j) column(4 + j, y[j]);
  for (int p = 0; p < kPc; ++p) {
    Packet w = acc[0][p];
    for (int q = 1; q < kSets; ++q) w = padd(w, acc[q][p]);
    const Packet t = pmadd(pload<Packet>(lam_d + p * kLanes), x[p], w);
    pstore(r + p * kLanes, pmadd(pload<Packet>(lam_o + p * kLanes), swap_pairs(x[p]), t));
  }
  auto dot_v = [&](const double* h, Packet t) {
    for (int q = 0; q < kPv; ++q) t = pmadd(pload<Packet>(h + q * kLanes), v[q], t);
    return t;
  };
  if constexpr (kNr > 0) {
    const Packet t0 = dot_v(rows, pset1<Packet>(0.0));
    const Packet t1 = kNr == 2 ? dot_v(rows + kPv * kLanes, pset1<Packet>(0.0))
                               : pset1<Packet>(0.0);
    Packet t = pmadd(pload<Packet>(lam_d + kPc * kLanes), x[kPc], widen(sum_pair_lanes(t0, t1)));
    if constexpr (kNr == 2)
      t = pmadd(pload<Packet>(lam_o + kPc * kLanes), swap_pairs(x[kPc]), t);
    pstore(r + kPc * kLanes, t);
  }
  auto output = [&](int i) {
    const double* c = outs + i * (kPx + kPv) * kLanes;
    Packet t = pmul(pload<Packet>(c), x[0]);
    for (int p = 1; p < kPx; ++p) t = pmadd(pload<Packet>(c + p * kLanes), x[p], t);
    return dot_v(c + kPx * kLanes, t);
  };
  const __m128d o = sum_pair_lanes(output(0), output(1));
  _mm_storel_pd(z, o);
  _mm_storeh_pd(dh, o);
}

}  // namespace

// The step functions behind ObserverRuntime::step: each runs one kernel on the runtime's
// storage, so that step() is the size check and one call.
using StepFn = void (*)(ObserverRuntime&, const double*, const double*);
struct ObserverRuntimeKernels {
  template <ModalKernel kKernel>
  static void modal(ObserverRuntime& rt, const double* u, const double* y) {
    double* w = rt.work_.data();
    kKernel(w + kModalHeader, u, y, w + rt.state_off_, w + rt.out_off_, w + rt.out_off_ + rt.nz_);
  }
  // The split step's offsets are known at compile time: the step reads one pointer.
  template <int kN>
  static void split(ObserverRuntime& rt, const double* u, const double* y) {
    constexpr Index state = kModalHeader + split_coefficients(split_shape(kN, 8));
    constexpr Index out = state + split_shape(kN, 8).px * kLanes;
    double* w = rt.work_.data();
    split_modal<kN>(w + kModalHeader, u, y, w + state, w + out, w + out + 1);
  }
  static void dense(ObserverRuntime& rt, const double* u, const double* y) {
    rt.dense_step(u, y);
  }
};

namespace {

// The modal kernel for the sizes and the coefficient layout it reads (split: the split step's
// for n states; otherwise the packets of modal_step).
struct ModalChoice {
  StepFn fn = nullptr;
  bool split = false;
  SplitShape shape{};
};

template <ModalKernel kKernel>
constexpr StepFn modal_fn = &ObserverRuntimeKernels::modal<kKernel>;

ModalChoice modal_kernel(const Dims& d) {
  if (!kHaveSwapPairs || kLanes < 2) return {};
  const Index packets = (d.n + d.nz + d.nd + kLanes - 1) / kLanes;
  if (d.nu == 4 && d.ny == 4 && d.nz == 1 && d.nd == 1) {
    if constexpr (kHaveSplit) {
      switch (d.n) {
        case 7: return {&ObserverRuntimeKernels::split<7>, true, split_shape(7, 8)};
        case 8: return {&ObserverRuntimeKernels::split<8>, true, split_shape(8, 8)};
        case 9: return {&ObserverRuntimeKernels::split<9>, true, split_shape(9, 8)};
        case 10: return {&ObserverRuntimeKernels::split<10>, true, split_shape(10, 8)};
        default: break;
      }
    } else {
      switch (d.n) {
        case 7: return {modal_fn<&modal_fixed<packets_for(7 + 2), 7, 4, 4, 1, 1>>};
        case 8: return {modal_fn<&modal_fixed<packets_for(8 + 2), 8, 4, 4, 1, 1>>};
        case 9: return {modal_fn<&modal_fixed<packets_for(9 + 2), 9, 4, 4, 1, 1>>};
        case 10: return {modal_fn<&modal_fixed<packets_for(10 + 2), 10, 4, 4, 1, 1>>};
        default: break;
      }
    }
  }
  switch (packets) {
    case 1: return {modal_fn<&modal_dynamic<1>>};
    case 2: return {modal_fn<&modal_dynamic<2>>};
    case 3: return {modal_fn<&modal_dynamic<3>>};
    case 4: return {modal_fn<&modal_dynamic<4>>};
    default: return {};
  }
}

[[noreturn]] EIGEN_DONT_INLINE void throw_step_sizes(Index nu, Index ny, Index got_u,
                                                     Index got_y) {
  throw InvalidArgument("step: expected u_prev of " + std::to_string(nu) + " and y of " +
                        std::to_string(ny) + " entries, got " + std::to_string(got_u) + " and " +
                        std::to_string(got_y));
}

}  // namespace

ObserverRuntime::ObserverRuntime(const ObserverDesign& d, ObserverRealization realization) {
  POISE_THROW_UNLESS(d.ok(), "design: the observer design failed: " + d.message);
  POISE_THROW_UNLESS(d.ts > 0 && d.M.size() > 0,
                     "design: the runtime needs a discrete design (ts > 0)");
  n_ = d.num_states();
  nu_ = d.nu();
  ny_ = d.ny();
  nz_ = d.nz();
  nd_ = d.nd();
  const Matrix IMC = Matrix::Identity(n_, n_) - d.M * d.plant.Cy;
  const Matrix Phi = IMC * d.Ad;
  const Matrix Gamma = IMC * d.Bud - d.M * d.plant.Dyu;
  std::string why_not_modal = "the dense realization was requested";
  if (realization != ObserverRealization::kDense) why_not_modal = setup_modal(d, Phi, Gamma);
  if (!why_not_modal.empty()) {
    POISE_THROW_UNLESS(realization != ObserverRealization::kModal,
                       "realization: the modal form is not available: " + why_not_modal);
    setup_dense(d, Phi, Gamma);
  }
  x_ = Vector::Zero(n_);
}

// Returns why the modal form cannot be used (empty: set up).
std::string ObserverRuntime::setup_modal(const ObserverDesign& d, const Matrix& Phi,
                                         const Matrix& Gamma) {
  const Index no = nz_ + nd_;
  const ModalChoice kernel = modal_kernel(Dims{n_, nu_, ny_, nz_, nd_});
  if (!kernel.fn) return "no modal kernel for these sizes on this build";
  // M = V Λ V⁻¹ with Λ's complex pairs first, each at an even position, then the real poles.
  Matrix V, L;
  Index pairs = 0;
  auto decompose = [&](const Matrix& M) {
    Eigen::EigenSolver<Matrix> es(M);
    if (es.info() != Eigen::Success) return false;
    const Matrix V0 = es.pseudoEigenvectors();
    const Matrix L0 = es.pseudoEigenvalueMatrix();
    std::vector<Index> order, reals;
    pairs = 0;
    for (Index i = 0; i < n_;) {
      if (i + 1 < n_ && L0(i + 1, i) != 0.0) {
        order.push_back(i);
        order.push_back(i + 1);
        ++pairs;
        i += 2;
      } else {
        reals.push_back(i++);
      }
    }
    order.insert(order.end(), reals.begin(), reals.end());
    V.resize(n_, n_);
    L.resize(n_, n_);
    for (Index j = 0; j < n_; ++j) V.col(j) = V0.col(order[j]);
    for (Index i = 0; i < n_; ++i)
      for (Index j = 0; j < n_; ++j) L(i, j) = L0(order[i], order[j]);
    return V.allFinite() && L.allFinite();
  };
  auto pow2 = [](double x) { return std::exp2(std::round(std::log2(x))); };
  // Eigenvectors to unit length, both columns of a pair by the same factor (Λ is unchanged).
  auto normalize_columns = [&] {
    for (Index j = 0; j < n_;) {
      const Index w = j < 2 * pairs ? 2 : 1;
      const double c = V.middleCols(j, w).norm() / std::sqrt(double(w));
      if (!(c > 0.0) || !std::isfinite(c)) return false;
      V.middleCols(j, w) /= pow2(c);
      j += w;
    }
    return true;
  };
  // The states of an observer carry mixed units (m, m/s, N), which makes V badly scaled.
  // A first decomposition gives the state scaling S (powers of two: a change of units, exact in
  // floating point) that equilibrates V's rows against its columns; the decomposition of
  // Φs = S⁻¹ Φ S then gives the realization, x̂ = S Vs x̃. Its accuracy is governed by the
  // condition number of Vs.
  if (!decompose(Phi)) return "the eigenvalue decomposition of Φ failed";
  Vector S = Vector::Ones(n_);
  for (int sweep = 0; sweep < 4; ++sweep) {
    if (!normalize_columns()) return "a zero or non-finite eigenvector";
    for (Index i = 0; i < n_; ++i) {
      const double rn = V.row(i).norm();
      if (!(rn > 0.0) || !std::isfinite(rn)) return "a state that no eigenvector reaches";
      V.row(i) /= pow2(rn);
      S(i) *= pow2(rn);
    }
  }
  const Matrix Phis = S.cwiseInverse().asDiagonal() * Phi * S.asDiagonal();
  if (!decompose(Phis)) return "the eigenvalue decomposition of Φ failed";
  if (!normalize_columns()) return "a zero or non-finite eigenvector";
  const Vector sv = Eigen::JacobiSVD<Matrix>(V).singularValues();
  const double cond = sv(0) / sv(n_ - 1);
  if (!(cond <= 1e6)) {
    std::ostringstream m;
    m << "the eigenvector matrix of Φ is ill conditioned (condition number " << cond
      << " after scaling the states)";
    return m.str();
  }
  const Matrix Vs_inv = Eigen::PartialPivLU<Matrix>(V).inverse();
  if ((V * L * Vs_inv - Phis).norm() > 1e-12 * Phis.norm())
    return "V Λ V⁻¹ does not reproduce Φ to 1e-12";
  // In the design's coordinates: V ← S Vs, V⁻¹ = Vs⁻¹ S⁻¹ (exact scalings).
  V = S.asDiagonal() * V;
  const Matrix Vinv = Vs_inv * S.cwiseInverse().asDiagonal();
  // Λ: the off-diagonal entries of the 2×2 blocks only.
  for (Index i = 0; i < n_; ++i)
    for (Index j = 0; j < n_; ++j)
      if (i != j && !(i < 2 * pairs && (i ^ 1) == j)) L(i, j) = 0.0;

  const Index nin = nu_ + ny_;
  Matrix Co(no, n_);
  Co << d.plant.Cz, d.plant.Cd;
  Matrix Guy(n_, nin);
  Guy << Gamma, d.M;
  const Matrix G = Vinv * Guy;  // x̃'s columns of u(k−1) and y(k)
  Matrix H = Co * Guy;          // the outputs' columns
  H.topLeftCorner(nz_, nu_) += d.plant.Dzu;
  const Matrix CVL = Co * V * L;  // the outputs' coefficients of x̃(k−1)
  // work_ = [{n, nu, ny, nz, nd} 0…; the kernel's coefficients; x̃, state_rows; ẑ; d̂; 0…]
  // (Eigen aligns it to the packet size; the header and the padded parts keep every part
  // aligned).
  Index state_rows = 0;
  auto set_modal = [&](const Matrix& buf) {
    const Index outs = (no + kLanes - 1) / kLanes * kLanes;
    work_ = Vector::Zero(kModalHeader + buf.size() + state_rows + outs);
    work_.head(5) << double(n_), double(nu_), double(ny_), double(nz_), double(nd_);
    work_.segment(kModalHeader, buf.size()) = buf.reshaped();
    state_off_ = kModalHeader + buf.size();
    out_off_ = state_off_ + state_rows;
  };
  if (kernel.split) {
    // The layout of split_modal, packet by packet.
    const SplitShape& sh = kernel.shape;
    const Index nc = std::min<Index>(n_, sh.pc * kLanes);  // the states in column packets
    Matrix buf = Matrix::Zero(kLanes, nin * sh.pc + sh.px + sh.po + sh.nr * sh.pv +
                                          no * (sh.px + sh.pv));
    double* at = buf.data();
    for (Index j = 0; j < nin; ++j, at += sh.pc * kLanes)
      for (Index i = 0; i < nc; ++i) at[i] = G(i, j);
    for (Index i = 0; i < n_; ++i) {
      at[i] = L(i, i);
      if (i < 2 * pairs) at[sh.px * kLanes + i] = L(i, i ^ 1);
    }
    at += (sh.px + sh.po) * kLanes;
    for (Index i = 0; i < sh.nr; ++i, at += sh.pv * kLanes)
      for (Index j = 0; j < nin; ++j) at[j] = G(nc + i, j);
    for (Index i = 0; i < no; ++i) {
      for (Index j = 0; j < n_; ++j) at[j] = CVL(i, j);
      at += sh.px * kLanes;
      for (Index j = 0; j < nin; ++j) at[j] = H(i, j);
      at += sh.pv * kLanes;
    }
    state_rows = sh.px * kLanes;
    if (buf.size() != split_coefficients(sh))
      return "the split step's coefficient layout does not match its kernel";
    set_modal(buf);
  } else {
    // The layout of modal_step: padded columns of ld rows.
    const Index ld = (n_ + no + kLanes - 1) / kLanes * kLanes;
    Matrix buf = Matrix::Zero(ld, nin + 2 + no + (no * kLanes + ld - 1) / ld);
    buf.topLeftCorner(n_, nin) = G;
    buf.block(n_, 0, no, nin) = H;
    for (Index i = 0; i < n_; ++i) {
      buf(i, nin) = L(i, i);
      if (i < 2 * pairs) buf(i, nin + 1) = L(i, i ^ 1);
    }
    buf.block(0, nin + 2, n_, no) = CVL.transpose();
    for (Index i = 0; i < no; ++i)
      buf.data()[(nin + 2 + no) * ld + i * kLanes + (n_ + i) % kLanes] = 1.0;
    state_rows = ld;
    set_modal(buf);
  }
  V_ = V;
  Vinv_ = Vinv;
  kernel_ = nullptr;
  step_fn_ = kernel.fn;
  realization_ = ObserverRealization::kModal;
  realization_flops_ = n_ * (nu_ + ny_) + n_ + 2 * pairs + no * (n_ + nu_ + ny_);
  modal_cond_ = cond;
  return {};
}

void ObserverRuntime::setup_dense(const ObserverDesign& d, const Matrix& Phi,
                                  const Matrix& Gamma) {
  const Index cols = n_ + nu_ + ny_, rows = n_ + nz_ + nd_;
  const Index blocks = (rows + kLanes - 1) / kLanes;
  kernel_ = reinterpret_cast<void (*)()>(small_gemv_kernel(Dims{n_, nu_, ny_, nz_, nd_}));
  step_fn_ = &ObserverRuntimeKernels::dense;
  const Index padded = kernel_ ? blocks * kLanes : rows;
  // K = [W; [C̃z; C_d] W + [D̃zu 0 0; 0 0 0]] with W = [Γ M Φ] (columns in the order u, y, x̂),
  // rows padded with zeros.
  Matrix W(n_, cols);
  W << Gamma, d.M, Phi;
  Matrix Cout(nz_ + nd_, n_);
  Cout << d.plant.Cz, d.plant.Cd;
  K_ = Matrix::Zero(padded, cols);
  K_.topRows(n_) = W;
  K_.middleRows(n_, nz_ + nd_) = Cout * W;
  K_.block(n_, 0, nz_, nu_) += d.plant.Dzu;
  work_ = Vector::Zero(padded);  // r = [x̂; ẑ; d̂; 0…]; Eigen aligns it to the packet size
  state_off_ = 0;
  out_off_ = n_;
  v_ = Vector::Zero(kernel_ ? 0 : cols);
  realization_ = ObserverRealization::kDense;
  realization_flops_ = flops_per_step();
  modal_cond_ = 1.0;
}

void ObserverRuntime::reset(const Vector& x0) {
  if (x0.size() != 0) require_shape("x0", Matrix(x0), n_, 1);
  work_.tail(work_.size() - state_off_).setZero();  // the state and the outputs
  if (x0.size() != 0)
    work_.segment(state_off_, n_) =
        realization_ == ObserverRealization::kModal ? Vector(Vinv_ * x0) : x0;
}

void ObserverRuntime::set_state(std::span<const double> x) {
  if (static_cast<Index>(x.size()) != n_)
    throw InvalidArgument("set_state: x: expected " + std::to_string(n_) + " entries, got " +
                          std::to_string(x.size()));
  const Eigen::Map<const Vector> xm(x.data(), n_);
  if (realization_ == ObserverRealization::kModal)
    work_.segment(state_off_, n_).noalias() = Vinv_ * xm;
  else
    work_.segment(state_off_, n_) = xm;
}

const Vector& ObserverRuntime::state() const {
  if (realization_ == ObserverRealization::kModal)
    x_.noalias() = V_ * work_.segment(state_off_, n_);
  else
    x_ = work_.head(n_);
  return x_;
}

void ObserverRuntime::step(std::span<const double> u_prev, std::span<const double> y) {
  if (Index(u_prev.size()) != nu_ || Index(y.size()) != ny_)
    throw_step_sizes(nu_, ny_, Index(u_prev.size()), Index(y.size()));
  step_fn_(*this, u_prev.data(), y.data());
}

EIGEN_DONT_INLINE void ObserverRuntime::dense_step(const double* u_prev, const double* y) {
  if (kernel_) {
    // work_ = [x̂(k−1); …] → [x̂(k); ẑ(k); d̂(k); 0…] in place: the kernel reads all of x̂(k−1)
    // before it writes.
    const Dims dims{n_, nu_, ny_, nz_, nd_};
    reinterpret_cast<Kernel>(kernel_)(K_.data(), K_.rows(), dims, u_prev, y, work_.data());
  } else {
    general_product(u_prev, y);
  }
}

void ObserverRuntime::general_product(const double* u_prev, const double* y) {
  v_ << Eigen::Map<const Vector>(u_prev, nu_), Eigen::Map<const Vector>(y, ny_), work_.head(n_);
  work_.noalias() = K_ * v_;
}

Matrix ObserverRuntime::run(const Matrix& u, const Matrix& y) {
  require_shape("u", u, -1, nu_);
  require_shape("y", y, u.rows(), ny_);
  const Index N = u.rows(), nz = nz_, nd = nd_;
  Matrix out(N, nz + nd);
  Vector u_prev = Vector::Zero(u.cols()), yk(y.cols());
  for (Index k = 0; k < N; ++k) {
    yk = y.row(k).transpose();
    step(u_prev, yk);
    out.block(k, 0, 1, nz) = z_hat().transpose();
    out.block(k, nz, 1, nd) = d_hat().transpose();
    u_prev = u.row(k).transpose();
  }
  return out;
}

}  // namespace poise
