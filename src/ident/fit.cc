// Structured frequency-domain fits P1 = M_inv/s² + D and P2 = P1 + Σ modes, by weighted linear
// least squares with rank constraints and, for the poles, variable projection with
// Levenberg–Marquardt. See include/poise/ident/fit.h for the equations and references.
#include "poise/ident/fit.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <numeric>
#include <sstream>

#include <unsupported/Eigen/NonLinearOptimization>
#include <unsupported/Eigen/NumericalDiff>

#include "poise/core/discretize.h"
#include "poise/core/error.h"

namespace poise {
namespace {

std::string num(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

// The data of a fit: the lines used, the (compensated) FRF, the weights.
struct FitData {
  Index p = 0, m = 0;
  std::vector<Index> lines;      // indices into the FRF
  Vector freq_hz;                // K
  std::vector<CMatrix> G;        // K matrices p×m (compensated)
  Vector weight;                 // K
  double ts = 0.0;               // > 0: fit the ZOH discretization
  std::vector<Matrix> bound;     // K (empty without covariance)
  Vector emphasis;               // K: (f_1/f_k)², the low-frequency emphasis of the default weight
  Vector mean_variance;          // K: mean_ij var(P̂_ij(f_k)) (empty without covariance)
  bool reweight = false;         // the default weight with model-error reweighting applies
};

FitData prepare(const FrfEstimate& est, const FitOptions& opt) {
  opt.validate();
  const FrfData& frf = est.frf;
  POISE_THROW_UNLESS(frf.num_frequencies() > 0, "frf: the FRF estimate has no lines");
  FitData fd;
  fd.p = frf.num_outputs();
  fd.m = frf.num_inputs();
  POISE_THROW_UNLESS(opt.weight.size() == 0 || opt.weight.size() == frf.num_frequencies(),
                     "FitOptions.weight: expected " + std::to_string(frf.num_frequencies()) +
                         " entries (one per line), got " + std::to_string(opt.weight.size()));
  POISE_THROW_UNLESS(!opt.inverse_variance_weight || frf.has_covariance(),
                     "FitOptions.inverse_variance_weight: the FRF has no covariance");
  for (Index k = 0; k < frf.num_frequencies(); ++k) {
    const double f = frf.freq_hz()(k);
    if (f <= 0.0) continue;
    if (opt.f_min_hz > 0.0 && f < opt.f_min_hz) continue;
    if (opt.f_max_hz > 0.0 && f > opt.f_max_hz) continue;
    fd.lines.push_back(k);
  }
  const Index K = static_cast<Index>(fd.lines.size());
  POISE_THROW_UNLESS(K >= 2, "FitOptions: fewer than 2 lines with f > 0 in [f_min_hz, f_max_hz]");
  fd.freq_hz.resize(K);
  fd.weight.resize(K);
  fd.emphasis.resize(K);
  fd.reweight = opt.weight.size() == 0 && !opt.inverse_variance_weight && frf.has_covariance() &&
                opt.reweight_passes > 0;
  if (frf.has_covariance()) fd.mean_variance.resize(K);
  fd.ts = opt.sampled_zoh && est.fs_hz > 0.0 ? 1.0 / est.fs_hz : 0.0;
  for (Index i = 0; i < K; ++i) {
    const Index k = fd.lines[static_cast<size_t>(i)];
    const double f = frf.freq_hz()(k);
    fd.freq_hz(i) = f;
    CMatrix g = frf.at(k);
    require_finite("frf", g);
    fd.G.push_back(g);
    const double f1 = frf.freq_hz()(fd.lines[0]);
    fd.emphasis(i) = (f1 / f) * (f1 / f);
    if (frf.has_covariance()) fd.mean_variance(i) = frf.variance(k).mean();
    double w;
    if (opt.weight.size() > 0) {
      w = opt.weight(k);
    } else {
      // First pass of the default weight: the relative error (the model error is not known yet).
      const double n2 = g.squaredNorm();
      w = n2 > 0.0 ? fd.emphasis(i) / n2 : 0.0;
    }
    if (opt.inverse_variance_weight) {
      const double v = fd.mean_variance(i);
      w = v > 0.0 ? w / v : 0.0;
    }
    fd.weight(i) = w;
    if (frf.has_covariance()) fd.bound.push_back(est.bound(k));
  }
  POISE_THROW_UNLESS(fd.weight.maxCoeff() > 0.0, "FitOptions.weight: all weights are zero");
  return fd;
}

struct Pole {
  double w, zeta;  // rad/s, damping ratio
};

// Regressor basis at s = j2πf: φ_0 = 1/s², φ_1 = 1, φ_{2+i} = 1/(s² + 2ζωs + ω²); with ts > 0
// their zero-order-hold equivalents at z = e^{j2πf·ts}.
CVector basis(double f, const std::vector<Pole>& poles, double ts) {
  CVector phi(2 + static_cast<Index>(poles.size()));
  phi(1) = 1.0;
  if (ts <= 0.0) {
    const Complex s(0.0, 2.0 * M_PI * f);
    phi(0) = 1.0 / (s * s);
    for (size_t i = 0; i < poles.size(); ++i)
      phi(2 + static_cast<Index>(i)) =
          1.0 / (s * s + 2.0 * poles[i].zeta * poles[i].w * s + poles[i].w * poles[i].w);
    return phi;
  }
  const Complex z = std::polar(1.0, 2.0 * M_PI * f * ts);
  phi(0) = ts * ts * (z + 1.0) / (2.0 * (z - 1.0) * (z - 1.0));
  for (size_t i = 0; i < poles.size(); ++i) {
    // ZOH of ẍ = −ω²x − 2ζωẋ + u, y = x: the exponential of [[A, B], [0, 0]]·ts.
    Matrix M = Matrix::Zero(3, 3);
    M(0, 1) = 1.0;
    M(1, 0) = -poles[i].w * poles[i].w;
    M(1, 1) = -2.0 * poles[i].zeta * poles[i].w;
    M(1, 2) = 1.0;
    const Matrix E = expm(M * ts);
    const Eigen::Matrix2cd zA = z * Eigen::Matrix2cd::Identity() - E.topLeftCorner(2, 2).cast<Complex>();
    const Eigen::Vector2cd x = zA.inverse() * E.topRightCorner(2, 1).cast<Complex>();
    phi(2 + static_cast<Index>(i)) = x(0);
  }
  return phi;
}

// The linear step for fixed poles. Rows of Θ (L × p·m): M_inv, D, residues (vec, column-major).
struct LinearSolution {
  Matrix theta;        // L × pm
  Matrix theta_free;   // unconstrained solution
  double cost = 0.0;   // with the rank constraints (or unconstrained when !constrained)
  double cost_free = 0.0;
  bool full_rank = true;
  Vector rigid_sv;
};

Matrix truncate_rank(const Matrix& X, Index r) {
  if (r >= std::min(X.rows(), X.cols())) return X;
  if (r <= 0) return Matrix::Zero(X.rows(), X.cols());
  Eigen::JacobiSVD<Matrix> svd(X, Eigen::ComputeThinU | Eigen::ComputeThinV);
  return svd.matrixU().leftCols(r) * svd.singularValues().head(r).asDiagonal() *
         svd.matrixV().leftCols(r).transpose();
}

class LinearProblem {
 public:
  LinearProblem(const FitData& fd, Index rigid_rank) : fd_(fd), r_(rigid_rank) {
    const Index K = fd.freq_hz.size();
    Y_.resize(2 * K, fd.p * fd.m);
    for (Index k = 0; k < K; ++k) {
      const double sw = std::sqrt(fd.weight(k));
      const CMatrix& g = fd.G[static_cast<size_t>(k)];
      for (Index j = 0; j < fd.m; ++j)
        for (Index i = 0; i < fd.p; ++i) {
          Y_(2 * k, i + fd.p * j) = sw * g(i, j).real();
          Y_(2 * k + 1, i + fd.p * j) = sw * g(i, j).imag();
        }
    }
  }

  Matrix regressor(const std::vector<Pole>& poles) const {
    const Index K = fd_.freq_hz.size(), L = 2 + static_cast<Index>(poles.size());
    Matrix A(2 * K, L);
    for (Index k = 0; k < K; ++k) {
      const double sw = std::sqrt(fd_.weight(k));
      const CVector phi = basis(fd_.freq_hz(k), poles, fd_.ts);
      A.row(2 * k) = sw * phi.real().transpose();
      A.row(2 * k + 1) = sw * phi.imag().transpose();
    }
    return A;
  }

  // Solves for Θ; with @p constrained the rank constraints (M_inv rank r, residues rank 1) by
  // eliminating D and block-coordinate descent on the Schur-complement quadratic form.
  LinearSolution solve(const std::vector<Pole>& poles, bool constrained) const {
    const Matrix A = regressor(poles);
    const Index L = A.cols(), p = fd_.p, m = fd_.m;
    // Column scaling for conditioning (1/s² and 1 differ by orders of magnitude).
    Vector scale = A.colwise().norm().transpose();
    for (Index l = 0; l < L; ++l) scale(l) = scale(l) > 0.0 ? 1.0 / scale(l) : 1.0;
    const Matrix As = A * scale.asDiagonal();
    Eigen::ColPivHouseholderQR<Matrix> qr(As);
    qr.setThreshold(1e-12);
    LinearSolution sol;
    sol.full_rank = qr.rank() == L;
    sol.theta_free = scale.asDiagonal() * qr.solve(Y_);
    sol.cost_free = (Y_ - A * sol.theta_free).squaredNorm();
    {
      Eigen::JacobiSVD<Matrix> svd(sol.theta_free.row(0).reshaped(p, m));
      sol.rigid_sv = svd.singularValues();
    }
    if (!constrained) {
      sol.theta = sol.theta_free;
      sol.cost = sol.cost_free;
      return sol;
    }
    // Quadratic form: V(Θ) = V* + tr((Θ − Θ*)ᵀ G (Θ − Θ*)), G = AᵀA. Eliminate row 1 (D).
    const Matrix G = A.transpose() * A;
    std::vector<Index> c;  // constrained rows
    c.push_back(0);
    for (Index l = 2; l < L; ++l) c.push_back(l);
    const Index nc = static_cast<Index>(c.size());
    Matrix Gs(nc, nc);
    for (Index a = 0; a < nc; ++a)
      for (Index b = 0; b < nc; ++b)
        Gs(a, b) = G(c[a], c[b]) - G(c[a], 1) * G(1, c[b]) / G(1, 1);
    const Matrix& T0 = sol.theta_free;
    Matrix Th = T0;
    auto rank_of = [&](Index a) { return a == 0 ? r_ : Index(1); };
    for (Index a = 0; a < nc; ++a)
      Th.row(c[a]) = truncate_rank(T0.row(c[a]).reshaped(p, m), rank_of(a)).reshaped(1, p * m);
    for (int it = 0; it < 30 && nc > 1; ++it) {
      for (Index a = 0; a < nc; ++a) {
        Matrix target = T0.row(c[a]);
        for (Index b = 0; b < nc; ++b)
          if (b != a) target -= (Gs(a, b) / Gs(a, a)) * (Th.row(c[b]) - T0.row(c[b]));
        Th.row(c[a]) = truncate_rank(target.reshaped(p, m), rank_of(a)).reshaped(1, p * m);
      }
    }
    // Optimal D for the constrained rows: G_11 D = (AᵀY)_1 − Σ_c G_1c Θ_c.
    Matrix rhs = A.col(1).transpose() * Y_;
    for (Index a = 0; a < nc; ++a) rhs -= G(1, c[a]) * Th.row(c[a]);
    Th.row(1) = rhs / G(1, 1);
    sol.theta = Th;
    sol.cost = (Y_ - A * Th).squaredNorm();
    return sol;
  }

  const Matrix& Y() const { return Y_; }

 private:
  const FitData& fd_;
  Index r_;
  Matrix Y_;
};

CMatrix model_at(double f, const Matrix& theta, const std::vector<Pole>& poles, Index p, Index m,
                 double ts) {
  const CVector phi = basis(f, poles, ts);
  CMatrix G = CMatrix::Zero(p, m);
  for (Index l = 0; l < phi.size(); ++l) G += phi(l) * theta.row(l).reshaped(p, m).cast<Complex>();
  return G;
}

// The default weight with the model error of the fit (θ, poles): w_k = (f_1/f_k)² / (σ̄_k² + ē_k²)
// (see FitOptions::weight). Returns the largest relative change against fd.weight in @p change.
Vector model_error_weight(const FitData& fd, const Matrix& theta, const std::vector<Pole>& poles,
                          double& change) {
  const Index K = fd.freq_hz.size();
  const double pm = static_cast<double>(fd.p * fd.m);
  Vector w(K);
  change = 0.0;
  for (Index k = 0; k < K; ++k) {
    const CMatrix& g = fd.G[static_cast<size_t>(k)];
    const double e2 = (g - model_at(fd.freq_hz(k), theta, poles, fd.p, fd.m, fd.ts)).squaredNorm() / pm;
    // Floor: a relative error of 1e-10, so that an exact, noise-free line cannot take all weight.
    const double den = std::max(fd.mean_variance(k) + e2, 1e-20 * g.squaredNorm() / pm);
    w(k) = den > 0.0 ? fd.emphasis(k) / den : 0.0;
    const double old = fd.weight(k);
    change = std::max(change, old > 0.0 ? std::abs(w(k) - old) / old : (w(k) > 0.0 ? INFINITY : 0.0));
  }
  return w;
}

// Per-element figures of the report and the residual peaks.
void fill_report(const FitData& fd, const Matrix& theta, const std::vector<Pole>& poles,
                 FitReport& rep) {
  const Index p = fd.p, m = fd.m, K = fd.freq_hz.size();
  const bool with_bound = !fd.bound.empty();
  rep.rms_relative_error = Matrix::Zero(p, m);
  if (with_bound) {
    rep.fraction_within_bound = Matrix::Zero(p, m);
    rep.max_error_to_bound = Matrix::Zero(p, m);
  }
  Vector res(K);  // ‖P̂ − P‖_F per line
  for (Index k = 0; k < K; ++k) {
    const CMatrix& g = fd.G[static_cast<size_t>(k)];
    const CMatrix e = g - model_at(fd.freq_hz(k), theta, poles, p, m, fd.ts);
    res(k) = e.norm();
    for (Index j = 0; j < m; ++j)
      for (Index i = 0; i < p; ++i) {
        const double ae = std::abs(e(i, j));
        rep.rms_relative_error(i, j) += std::pow(ae / std::max(std::abs(g(i, j)), 1e-300), 2);
        if (with_bound) {
          const double b = fd.bound[static_cast<size_t>(k)](i, j);
          rep.fraction_within_bound(i, j) += ae <= b ? 1.0 : 0.0;
          rep.max_error_to_bound(i, j) =
              std::max(rep.max_error_to_bound(i, j), b > 0.0 ? ae / b : INFINITY);
        }
      }
  }
  rep.rms_relative_error = (rep.rms_relative_error / static_cast<double>(K)).cwiseSqrt();
  if (with_bound) rep.fraction_within_bound /= static_cast<double>(K);
  // Local maxima of the residual ‖P̂ − P‖_F, largest first. (Not relative to ‖P̂‖: a missing
  // resonance raises P̂ and the residual alike, and a low-order model that fits the low
  // frequencies to their noise level has a relative residual that only grows with frequency.)
  std::vector<std::pair<double, double>> peaks;
  for (Index k = 0; k < K; ++k) {
    const bool left = k == 0 || res(k) > res(k - 1);
    const bool right = k == K - 1 || res(k) >= res(k + 1);
    if (left && right && k > 0 && k < K - 1) peaks.emplace_back(res(k), fd.freq_hz(k));
  }
  std::sort(peaks.begin(), peaks.end(), [](auto& a, auto& b) { return a.first > b.first; });
  const Index np = std::min<Index>(5, static_cast<Index>(peaks.size()));
  rep.residual_peaks_hz.resize(np);
  for (Index i = 0; i < np; ++i) rep.residual_peaks_hz(i) = peaks[static_cast<size_t>(i)].second;
}

std::vector<FittedMode> modes_from(const Matrix& theta, const std::vector<Pole>& poles, Index p,
                                   Index m) {
  std::vector<FittedMode> modes;
  for (size_t i = 0; i < poles.size(); ++i) {
    const Matrix Rm = theta.row(2 + static_cast<Index>(i)).reshaped(p, m);
    Eigen::JacobiSVD<Matrix> svd(Rm, Eigen::ComputeThinU | Eigen::ComputeThinV);
    FittedMode md;
    md.freq_hz = poles[i].w / (2.0 * M_PI);
    md.damping = poles[i].zeta;
    const double s = std::sqrt(svd.singularValues()(0));
    md.c = s * svd.matrixU().col(0);
    md.b = s * svd.matrixV().col(0);
    Index imax;
    md.b.cwiseAbs().maxCoeff(&imax);
    if (md.b(imax) < 0.0) {
      md.b = -md.b;
      md.c = -md.c;
    }
    modes.push_back(md);
  }
  return modes;
}

Index rigid_rank_of(const FitOptions& opt, Index p, Index m) {
  const Index r = opt.rigid_rank.value_or(std::min<Index>({3, p, m}));
  POISE_THROW_UNLESS(r >= 0 && r <= std::min(p, m),
                     "FitOptions.rigid_rank: expected 0 … min(outputs, inputs) = " +
                         std::to_string(std::min(p, m)) + ", got " + std::to_string(r));
  return r;
}

FitResult finish(const FrfEstimate& est, const FitData& fd, const LinearSolution& sol,
                 const std::vector<Pole>& poles, Index r, FitReport rep) {
  const Index p = fd.p, m = fd.m;
  rep.rigid_rank = r;
  rep.cost = sol.cost;
  rep.rigid_singular_values = sol.rigid_sv;
  rep.modes = modes_from(sol.theta, poles, p, m);
  fill_report(fd, sol.theta, poles, rep);
  FitResult res;
  res.model = realize_modal_model(sol.theta.row(0).reshaped(p, m), r,
                                  sol.theta.row(1).reshaped(p, m), rep.modes, est.frf.inputs(),
                                  est.frf.outputs());
  res.report = std::move(rep);
  return res;
}

// Variable-projection residual for Levenberg–Marquardt: x = (ln ω_i, ln ζ_i).
struct VarProFunctor {
  using Scalar = double;
  enum { InputsAtCompileTime = Eigen::Dynamic, ValuesAtCompileTime = Eigen::Dynamic };
  using InputType = Eigen::VectorXd;
  using ValueType = Eigen::VectorXd;
  using JacobianType = Eigen::MatrixXd;
  const LinearProblem* lp;
  Index k, nvalues;
  bool constrained;
  int inputs() const { return static_cast<int>(2 * k); }
  int values() const { return static_cast<int>(nvalues); }
  static std::vector<Pole> poles_of(const Eigen::VectorXd& x, Index k) {
    std::vector<Pole> poles(static_cast<size_t>(k));
    for (Index i = 0; i < k; ++i) poles[static_cast<size_t>(i)] = {std::exp(x(2 * i)), std::exp(x(2 * i + 1))};
    return poles;
  }
  int operator()(const Eigen::VectorXd& x, Eigen::VectorXd& fvec) const {
    const auto poles = poles_of(x, k);
    const LinearSolution sol = lp->solve(poles, constrained);
    const Matrix A = lp->regressor(poles);
    const Matrix E = lp->Y() - A * sol.theta;
    fvec = E.reshaped();
    return 0;
  }
};

}  // namespace

void FitOptions::validate() const {
  POISE_THROW_UNLESS(num_modes >= 0, "FitOptions.num_modes: expected ≥ 0, got " + std::to_string(num_modes));
  for (Index k = 0; k < weight.size(); ++k)
    POISE_THROW_UNLESS(std::isfinite(weight(k)) && weight(k) >= 0.0,
                       "FitOptions.weight: entry " + std::to_string(k) + " must be finite and ≥ 0");
  POISE_THROW_UNLESS(max_iterations > 0, "FitOptions.max_iterations: expected > 0");
  POISE_THROW_UNLESS(reweight_passes >= 0, "FitOptions.reweight_passes: expected ≥ 0, got " +
                                               std::to_string(reweight_passes));
  POISE_THROW_UNLESS(reweight_tolerance > 0.0, "FitOptions.reweight_tolerance: expected > 0, got " +
                                                   num(reweight_tolerance));
  POISE_THROW_UNLESS(tolerance > 0.0, "FitOptions.tolerance: expected > 0");
  POISE_THROW_UNLESS(initial_freq_hz.size() == 0 || initial_freq_hz.size() == num_modes,
                     "FitOptions.initial_freq_hz: expected " + std::to_string(num_modes) +
                         " entries (num_modes), got " + std::to_string(initial_freq_hz.size()));
  for (Index k = 0; k < initial_freq_hz.size(); ++k)
    POISE_THROW_UNLESS(initial_freq_hz(k) > 0.0, "FitOptions.initial_freq_hz: entries must be > 0");
}

StandardPlant realize_modal_model(const Matrix& M_inv, Index rigid_rank, const Matrix& D,
                                  const std::vector<FittedMode>& modes,
                                  const std::vector<Channel>& inputs,
                                  const std::vector<Channel>& outputs) {
  const Index p = M_inv.rows(), m = M_inv.cols();
  require_shape("D", D, p, m);
  POISE_THROW_UNLESS(static_cast<Index>(inputs.size()) == m && static_cast<Index>(outputs.size()) == p,
                     "realize_modal_model: expected " + std::to_string(m) + " input and " +
                         std::to_string(p) + " output channels");
  POISE_THROW_UNLESS(rigid_rank >= 0 && rigid_rank <= std::min(p, m),
                     "rigid_rank: expected 0 … " + std::to_string(std::min(p, m)));
  const Index r = rigid_rank, k = static_cast<Index>(modes.size()), n = 2 * r + 2 * k;
  Matrix A = Matrix::Zero(n, n), B = Matrix::Zero(n, m), C = Matrix::Zero(p, n);
  if (r > 0) {
    Eigen::JacobiSVD<Matrix> svd(M_inv, Eigen::ComputeThinU | Eigen::ComputeThinV);
    for (Index i = 0; i < r; ++i) {
      const double s = std::sqrt(svd.singularValues()(i));
      A(2 * i, 2 * i + 1) = 1.0;
      B.row(2 * i + 1) = s * svd.matrixV().col(i).transpose();
      C.col(2 * i) = s * svd.matrixU().col(i);
    }
  }
  for (Index i = 0; i < k; ++i) {
    const FittedMode& md = modes[static_cast<size_t>(i)];
    require_shape("mode.b", md.b, m, 1);
    require_shape("mode.c", md.c, p, 1);
    const double w = 2.0 * M_PI * md.freq_hz;
    const Index o = 2 * r + 2 * i;
    A(o, o + 1) = 1.0;
    A(o + 1, o) = -w * w;
    A(o + 1, o + 1) = -2.0 * md.damping * w;
    B.row(o + 1) = md.b.transpose();
    C.col(o) = md.c;
  }
  return StandardPlant(StateSpace(A, B, C, D, 0.0, inputs, outputs));
}

FitResult fit_rigid_compliance(const FrfEstimate& est, const FitOptions& options) {
  FitData fd = prepare(est, options);
  const Index r = rigid_rank_of(options, fd.p, fd.m);
  LinearSolution sol = LinearProblem(fd, r).solve({}, true);
  FitReport rep;
  rep.initial_cost = sol.cost;
  // Model-error reweighting (FitOptions::weight): each pass one linear solve.
  for (int pass = 0; fd.reweight && pass < options.reweight_passes; ++pass) {
    double change = 0.0;
    Vector w = model_error_weight(fd, sol.theta, {}, change);
    if (change < options.reweight_tolerance) break;
    fd.weight = std::move(w);
    sol = LinearProblem(fd, r).solve({}, true);
    ++rep.reweight_passes;
  }
  rep.status = sol.full_rank ? FitStatus::kConverged : FitStatus::kIllConditioned;
  rep.message = sol.full_rank ? "linear least squares, rank-" + std::to_string(r) + " M_inv by truncated SVD"
                              : "the regressor [1/s², 1] is rank deficient on these lines";
  if (rep.reweight_passes > 0)
    rep.message += ", " + std::to_string(rep.reweight_passes) + " model-error reweighting passes";
  return finish(est, fd, sol, {}, r, std::move(rep));
}

FitResult fit_modal(const FrfEstimate& est, const FitOptions& options) {
  POISE_THROW_UNLESS(options.num_modes >= 1, "FitOptions.num_modes: fit_modal needs ≥ 1 mode, got " +
                                                 std::to_string(options.num_modes));
  FitData fd = prepare(est, options);
  const Index r = rigid_rank_of(options, fd.p, fd.m);
  const Index k = options.num_modes, K = fd.freq_hz.size();
  POISE_THROW_UNLESS(2 * K >= 2 + k + 2 * k, "FitOptions: too few lines (" + std::to_string(K) +
                                                  ") for " + std::to_string(k) + " modes");
  // The linear problem of the current weights (rebuilt by every reweighting pass).
  auto lp_ptr = std::make_unique<LinearProblem>(fd, r);

  // Start values: the given frequencies, or a greedy grid search: mode after mode, every line
  // of the band as the frequency and a few damping ratios, the variable-projection cost
  // evaluated for each (one small linear least-squares solve) and the best kept.
  std::vector<Pole> start;
  {
    const std::vector<double> zetas = {0.003, 0.01, 0.03, 0.1};
    for (Index i = 0; i < k; ++i) {
      double best_c = INFINITY;
      Pole best_p{2.0 * M_PI * fd.freq_hz(K - 1), 0.02};
      if (options.initial_freq_hz.size() > 0) {
        for (double z : zetas) {
          std::vector<Pole> trial = start;
          trial.push_back({2.0 * M_PI * options.initial_freq_hz(i), z});
          const double c = lp_ptr->solve(trial, false).cost_free;
          if (c < best_c) best_c = c, best_p = trial.back();
        }
      } else {
        for (Index l = 1; l + 1 < K; ++l) {
          for (double z : zetas) {
            std::vector<Pole> trial = start;
            trial.push_back({2.0 * M_PI * fd.freq_hz(l), z});
            bool clash = false;
            for (const auto& pl : start) clash |= std::abs(pl.w - trial.back().w) < 1e-9 * pl.w;
            if (clash) continue;
            const double c = lp_ptr->solve(trial, false).cost_free;
            if (c < best_c) best_c = c, best_p = trial.back();
          }
        }
      }
      start.push_back(best_p);
    }
  }

  auto run_lm = [&](const LinearProblem& lp, const std::vector<Pole>& init, bool constrained,
                    int max_iter, int& iters, int& status) {
    Eigen::VectorXd x(2 * k);
    for (Index i = 0; i < k; ++i) {
      x(2 * i) = std::log(init[static_cast<size_t>(i)].w);
      x(2 * i + 1) = std::log(init[static_cast<size_t>(i)].zeta);
    }
    VarProFunctor fn{&lp, k, static_cast<Index>(lp.Y().size()), constrained};
    Eigen::NumericalDiff<VarProFunctor> nd(fn);
    Eigen::LevenbergMarquardt<Eigen::NumericalDiff<VarProFunctor>, double> lm(nd);
    lm.parameters.maxfev = max_iter * static_cast<Index>(2 * k + 1);
    lm.parameters.ftol = options.tolerance;
    lm.parameters.xtol = options.tolerance;
    status = static_cast<int>(lm.minimize(x));
    iters = static_cast<int>(lm.iter);
    return VarProFunctor::poles_of(x, k);
  };
  // LM without, then with the rank constraints in the projection, from @p init; the better of
  // the two (and of @p init itself) is kept.
  int iters = 0, status = 0;
  auto refine = [&](const LinearProblem& lp, const std::vector<Pole>& init, std::vector<Pole>& poles,
                    LinearSolution& sol) {
    int it1 = 0, st1 = 0, it2 = 0, st2 = 0;
    const std::vector<Pole> best = run_lm(lp, init, false, options.max_iterations, it1, st1);
    std::vector<Pole> polished = run_lm(lp, best, true, options.max_iterations, it2, st2);
    poles = polished;
    sol = lp.solve(polished, true);
    iters += it1;
    status = st1;
    const LinearSolution sol_best = lp.solve(best, true);
    if (!(sol.cost <= sol_best.cost)) {
      sol = sol_best;
      poles = best;
    } else {
      iters += it2;
      status = st2;
    }
    const LinearSolution sol_init = lp.solve(init, true);
    if (sol_init.cost < sol.cost) {
      sol = sol_init;
      poles = init;
    }
  };

  FitReport rep;
  rep.initial_cost = lp_ptr->solve(start, true).cost;
  std::vector<Pole> polished;
  LinearSolution sol;
  refine(*lp_ptr, start, polished, sol);
  // Model-error reweighting (FitOptions::weight): LM again from the previous poles.
  for (int pass = 0; fd.reweight && pass < options.reweight_passes; ++pass) {
    double change = 0.0;
    Vector w = model_error_weight(fd, sol.theta, polished, change);
    if (change < options.reweight_tolerance) break;
    fd.weight = std::move(w);
    lp_ptr = std::make_unique<LinearProblem>(fd, r);
    const std::vector<Pole> init = polished;
    refine(*lp_ptr, init, polished, sol);
    ++rep.reweight_passes;
  }
  const LinearProblem& lp = *lp_ptr;
  // Order the modes by frequency.
  std::vector<size_t> order(polished.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return polished[a].w < polished[b].w; });
  std::vector<Pole> sorted;
  for (size_t i : order) sorted.push_back(polished[i]);
  sol = lp.solve(sorted, true);

  rep.iterations = iters;
  using S = Eigen::LevenbergMarquardtSpace::Status;
  switch (static_cast<S>(status)) {
    case S::RelativeReductionTooSmall:
    case S::RelativeErrorTooSmall:
    case S::RelativeErrorAndReductionTooSmall:
    case S::CosinusTooSmall:
    case S::FtolTooSmall:
    case S::XtolTooSmall:
    case S::GtolTooSmall:
      rep.status = FitStatus::kConverged;
      rep.message = "Levenberg–Marquardt converged (status " + std::to_string(status) + ")";
      if (rep.reweight_passes > 0)
        rep.message += ", " + std::to_string(rep.reweight_passes) + " model-error reweighting passes";
      break;
    case S::TooManyFunctionEvaluation:
      rep.status = FitStatus::kMaxIterations;
      rep.message = "Levenberg–Marquardt reached max_iterations; best result returned";
      break;
    default:
      rep.status = FitStatus::kFailed;
      rep.message = "Levenberg–Marquardt stopped with status " + std::to_string(status);
  }
  if (!sol.full_rank) {
    rep.status = FitStatus::kIllConditioned;
    rep.message = "the regressor is rank deficient at the fitted poles (coinciding modes?)";
  }
  for (const auto& pl : sorted)
    if (!(pl.w > 0.0) || !std::isfinite(pl.w)) rep.status = FitStatus::kFailed;
  return finish(est, fd, sol, sorted, r, std::move(rep));
}

}  // namespace poise
