// The position-dependent modal model (see position_model.h).
#include "poise/ident/position_model.h"

#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <optional>
#include <string>

#include "poise/core/discretize.h"
#include "poise/core/error.h"
#include "poise/core/format.h"
#include "poise/core/frf.h"
#include "poise/ident/stabilization.h"

namespace poise {
namespace {

struct Groups {
  Index ny = 0, nz = 0, nu = 0, nd = 0;
};

Groups groups_of(const FrfData& f, const std::string& where) {
  Groups g;
  for (const Channel& c : f.outputs()) {
    if (c.group == "y")
      ++g.ny;
    else if (c.group == "z")
      ++g.nz;
    else
      throw InvalidArgument(where + ": output " + c.name + " is in group '" + c.group +
                            "', expected y or z");
  }
  for (const Channel& c : f.inputs()) {
    if (c.group == "u")
      ++g.nu;
    else if (c.group == "d")
      ++g.nd;
    else
      throw InvalidArgument(where + ": input " + c.name + " is in group '" + c.group +
                            "', expected u or d");
  }
  POISE_THROW_UNLESS(g.nz == 1 && g.nd == 1 && g.ny >= 1 && g.nu >= 1,
                     where +
                         ": expected outputs [y; z] with one z and inputs [u; d] with one d, got " +
                         std::to_string(g.ny) + " y, " + std::to_string(g.nz) + " z, " +
                         std::to_string(g.nu) + " u, " + std::to_string(g.nd) + " d");
  return g;
}

std::string where_of(const PositionFrf& p, size_t i) {
  return "position " + std::to_string(i) + " (" + format_number(p.x_m) + ", " +
         format_number(p.y_m) + ") m";
}

// Step 1's data: the sensor rows of every position as one FRF y × [u; d_1 … d_K] (P̂_yu
// averaged over the positions), every element of it measured.
FrfEstimate stack_sensor_rows(const std::vector<PositionFrf>& frfs, Index ny, Index nu) {
  const FrfEstimate& f0 = frfs.front().frf;
  const Index K = static_cast<Index>(frfs.size()), L = f0.frf.num_frequencies(), m = nu + K;
  bool cov = true;
  for (const PositionFrf& f : frfs) cov = cov && f.frf.frf.has_covariance();
  std::vector<CMatrix> resp(static_cast<size_t>(L));
  std::vector<CMatrix> covs;
  for (Index l = 0; l < L; ++l) {
    CMatrix G = CMatrix::Zero(ny, m);
    Matrix var = Matrix::Zero(ny, m);
    for (Index k = 0; k < K; ++k) {
      const FrfData& fk = frfs[static_cast<size_t>(k)].frf.frf;
      G.leftCols(nu) += fk.at(l).topLeftCorner(ny, nu) / static_cast<double>(K);
      G.col(nu + k) = fk.at(l).block(0, nu, ny, 1);
      if (cov) {
        const Matrix v = fk.variance(l);
        var.leftCols(nu) += v.topLeftCorner(ny, nu) / static_cast<double>(K * K);
        var.col(nu + k) = v.block(0, nu, ny, 1);
      }
    }
    resp[static_cast<size_t>(l)] = G;
    if (cov) {
      const Vector v = var.reshaped();
      covs.push_back(v.cast<Complex>().asDiagonal());
    }
  }
  std::vector<Channel> outputs(f0.frf.outputs().begin(), f0.frf.outputs().begin() + ny);
  std::vector<Channel> inputs(f0.frf.inputs().begin(), f0.frf.inputs().begin() + nu);
  for (Index k = 0; k < K; ++k) inputs.push_back({"d" + std::to_string(k + 1), "d"});
  FrfEstimate st;
  st.frf = FrfData(f0.frf.freq_hz(), std::move(resp), inputs, outputs);
  if (cov) st.frf.set_covariance(std::move(covs));
  st.periods = f0.periods;
  st.fs_hz = f0.fs_hz;
  st.level = f0.level;
  st.radius_factor = f0.radius_factor;
  if (f0.output_noise_std.size() == ny + 1) st.output_noise_std = f0.output_noise_std.head(ny);
  return st;
}

// β_j(f) of every mode (rigid: 1/s², flexible: 1/(s² + 2ζωs + ω²)), ZOH-sampled when ts > 0.
CVector mode_basis(Index rigid, const Vector& freq_hz, const Vector& damping, double f, double ts) {
  const Index nm = rigid + freq_hz.size();
  CVector b(nm);
  const double w = 2.0 * M_PI * f;
  const Complex s(0.0, w);
  for (Index j = 0; j < nm; ++j) {
    const bool flex = j >= rigid;
    const double wj = flex ? 2.0 * M_PI * freq_hz(j - rigid) : 0.0;
    const double zj = flex ? damping(j - rigid) : 0.0;
    if (ts <= 0.0) {
      b(j) = 1.0 / (s * s + 2.0 * zj * wj * s + wj * wj);
      continue;
    }
    Matrix A(2, 2);
    A << 0.0, 1.0, -wj * wj, -2.0 * zj * wj;
    const StateSpace d = c2d(StateSpace(A, Matrix(Eigen::Vector2d(0.0, 1.0)),
                                        Matrix(Eigen::RowVector2d(1.0, 0.0)), Matrix::Zero(1, 1)),
                             ts);
    const Complex z = std::exp(Complex(0.0, w * ts));
    const CMatrix M = z * CMatrix::Identity(2, 2) - d.A().cast<Complex>();
    b(j) = (d.C().cast<Complex>() * M.inverse() * d.B().cast<Complex>())(0, 0);
  }
  return b;
}

double chebyshev(Index a, double t) {
  if (a == 0) return 1.0;
  double t0 = 1.0, t1 = t;
  for (Index i = 1; i < a; ++i) {
    const double t2 = 2.0 * t * t1 - t0;
    t0 = t1;
    t1 = t2;
  }
  return t1;
}

Index distinct(const Vector& v) {
  std::vector<double> s(v.data(), v.data() + v.size());
  std::sort(s.begin(), s.end());
  const double span = s.back() - s.front(), tol = 1e-9 * std::max(1.0, span);
  Index n = 1;
  for (size_t i = 1; i < s.size(); ++i)
    if (s[i] - s[i - 1] > tol) ++n;
  return n;
}

}  // namespace

PositionModel PositionModel::from_parts(const PositionModelParts& p) {
  const Index k = p.freq_hz.size(), r = p.rigid_rank, nm = r + k;
  POISE_THROW_UNLESS(r >= 0 && r <= 6, "rigid_rank: expected 0 … 6, got " + std::to_string(r));
  POISE_THROW_UNLESS(nm >= 1, "freq_hz: expected at least one mode (rigid or flexible)");
  require_shape("damping", Matrix(p.damping), k, 1);
  for (Index j = 0; j < k; ++j) {
    POISE_THROW_UNLESS(std::isfinite(p.freq_hz(j)) && p.freq_hz(j) > 0.0,
                       "freq_hz: entry " + std::to_string(j) + " is not a frequency > 0");
    POISE_THROW_UNLESS(std::isfinite(p.damping(j)) && p.damping(j) >= 0.0,
                       "damping: entry " + std::to_string(j) + " is not a damping ratio ≥ 0");
  }
  POISE_THROW_UNLESS(p.Cy.rows() >= 1, "Cy: expected at least one sensor row");
  require_shape("Cy", p.Cy, -1, nm);
  const Index ny = p.Cy.rows();
  POISE_THROW_UNLESS(p.Bu.cols() >= 1, "Bu: expected at least one actuator column");
  require_shape("Bu", p.Bu, nm, -1);
  const Index nu = p.Bu.cols();
  require_shape("Dyu", p.Dyu, ny, nu);
  const Index np = 2 * nm + nu + ny + 1;
  POISE_THROW_UNLESS(p.degree_x >= 0 && p.degree_x <= 8 && p.degree_y >= 0 && p.degree_y <= 8,
                     "degree: expected 0 … 8 per axis, got (" + std::to_string(p.degree_x) + ", " +
                         std::to_string(p.degree_y) + ")");
  const Index terms = (p.degree_x + 1) * (p.degree_y + 1);
  require_shape("coefficients", p.coefficients, terms, np);
  require_shape("positions", p.positions, -1, 2);
  require_shape("identified_parameters", p.identified_parameters, p.positions.rows(), np);
  for (const auto& [name, m] : {std::pair<const char*, const Matrix*>{"Cy", &p.Cy},
                                {"Bu", &p.Bu},
                                {"Dyu", &p.Dyu},
                                {"coefficients", &p.coefficients},
                                {"positions", &p.positions},
                                {"identified_parameters", &p.identified_parameters}})
    require_finite(name, *m);
  for (int i : {0, 2})
    POISE_THROW_UNLESS(std::isfinite(p.scaling[static_cast<size_t>(i)]) &&
                           std::isfinite(p.scaling[static_cast<size_t>(i) + 1]) &&
                           p.scaling[static_cast<size_t>(i) + 1] > 0.0,
                       std::string("scaling: expected a finite centre and a scale > 0 in ") +
                           (i == 0 ? "x" : "y"));
  PositionModel m;
  m.rigid_rank_ = r;
  m.dx_ = p.degree_x;
  m.dy_ = p.degree_y;
  m.freq_hz_ = p.freq_hz;
  m.damping_ = p.damping;
  m.Cy_ = p.Cy;
  m.Bu_ = p.Bu;
  m.Dyu_ = p.Dyu;
  m.positions_ = p.positions;
  m.identified_ = p.identified_parameters;
  m.coefficients_ = p.coefficients;
  m.cx_ = p.scaling[0];
  m.sx_ = p.scaling[1];
  m.cy_ = p.scaling[2];
  m.sy_ = p.scaling[3];
  m.shared_fit_ = p.shared_fit;
  return m;
}

PositionModelParts PositionModel::parts() const {
  PositionModelParts p;
  p.rigid_rank = rigid_rank_;
  p.freq_hz = freq_hz_;
  p.damping = damping_;
  p.Cy = Cy_;
  p.Bu = Bu_;
  p.Dyu = Dyu_;
  p.positions = positions_;
  p.identified_parameters = identified_;
  p.degree_x = dx_;
  p.degree_y = dy_;
  p.coefficients = coefficients_;
  p.scaling = scaling();
  p.shared_fit = shared_fit_;
  return p;
}

Vector PositionModel::parameters_at(double x_m, double y_m) const {
  POISE_THROW_UNLESS(coefficients_.size() > 0, "PositionModel: not fitted");
  POISE_THROW_UNLESS(std::isfinite(x_m) && std::isfinite(y_m),
                     "PositionModel: expected a finite position");
  const double tx = (x_m - cx_) / sx_, ty = (y_m - cy_) / sy_;
  Vector row(coefficients_.rows());
  Index t = 0;
  for (Index b = 0; b <= dy_; ++b) {
    const double Ty = chebyshev(b, ty);
    for (Index a = 0; a <= dx_; ++a) row(t++) = chebyshev(a, tx) * Ty;
  }
  return coefficients_.transpose() * row;
}

StandardPlant PositionModel::plant_from(const Vector& th) const {
  const Index nm = num_modes(), nu_ = nu(), ny_ = ny(), n = 2 * nm;
  require_shape("parameters", Matrix(th), num_parameters(), 1);
  Matrix A = Matrix::Zero(n, n), Bu = Matrix::Zero(n, nu_), Bd = Matrix::Zero(n, 1),
         Cy = Matrix::Zero(ny_, n), Cz = Matrix::Zero(1, n);
  for (Index j = 0; j < nm; ++j) {
    A(2 * j, 2 * j + 1) = 1.0;
    if (j >= rigid_rank_) {
      const double w = 2.0 * M_PI * freq_hz_(j - rigid_rank_);
      A(2 * j + 1, 2 * j) = -w * w;
      A(2 * j + 1, 2 * j + 1) = -2.0 * damping_(j - rigid_rank_) * w;
    }
    Bu.row(2 * j + 1) = Bu_.row(j);
    Bd(2 * j + 1, 0) = th(nm + nu_ + j);
    Cy.col(2 * j) = Cy_.col(j);
    Cz(0, 2 * j) = th(j);
  }
  const Matrix Dzu = th.segment(nm, nu_).transpose();
  const Matrix Dyd = th.segment(2 * nm + nu_, ny_);
  const Matrix Dzd = th.tail(1);
  return StandardPlant::from_blocks(A, Bu, Bd, Cy, Cz, Dyu_, Dyd, Dzu, Dzd);
}

StandardPlant PositionModel::plant_at(double x_m, double y_m) const {
  return plant_from(parameters_at(x_m, y_m));
}

PositionModel fit_position_model(const std::vector<PositionFrf>& frfs,
                                 const PositionFitOptions& o) {
  POISE_THROW_UNLESS(!frfs.empty(), "fit_position_model: expected FRFs at one or more positions");
  const Groups g = groups_of(frfs.front().frf.frf, where_of(frfs.front(), 0));
  const Vector& f0 = frfs.front().frf.frf.freq_hz();
  for (size_t i = 0; i < frfs.size(); ++i) {
    const PositionFrf& p = frfs[i];
    POISE_THROW_UNLESS(std::isfinite(p.x_m) && std::isfinite(p.y_m),
                       where_of(p, i) + ": not finite");
    const Groups gi = groups_of(p.frf.frf, where_of(p, i));
    POISE_THROW_UNLESS(gi.ny == g.ny && gi.nu == g.nu,
                       where_of(p, i) + ": expected the channels of position 0");
    POISE_THROW_UNLESS(p.frf.frf.freq_hz().size() == f0.size() &&
                           (p.frf.frf.freq_hz() - f0).cwiseAbs().maxCoeff() <= 1e-9 * f0.maxCoeff(),
                       where_of(p, i) + ": expected the lines of position 0 (the same multisine)");
  }
  const Index K = static_cast<Index>(frfs.size()), ny = g.ny, nu = g.nu;
  PositionModel m;
  m.positions_.resize(K, 2);
  for (Index k = 0; k < K; ++k) {
    m.positions_(k, 0) = frfs[static_cast<size_t>(k)].x_m;
    m.positions_(k, 1) = frfs[static_cast<size_t>(k)].y_m;
  }
  // The interpolation's terms first: a caller's mistake shows before the fit runs.
  const Index nx_distinct = distinct(m.positions_.col(0)),
              ny_distinct = distinct(m.positions_.col(1));
  m.dx_ = o.degree_x >= 0 ? o.degree_x : std::min<Index>(3, nx_distinct - 1);
  m.dy_ = o.degree_y >= 0 ? o.degree_y : std::min<Index>(3, ny_distinct - 1);
  const Index terms = (m.dx_ + 1) * (m.dy_ + 1);
  POISE_THROW_UNLESS(K >= terms, "fit_position_model: a polynomial of degree (" +
                                     std::to_string(m.dx_) + ", " + std::to_string(m.dy_) +
                                     ") has " + std::to_string(terms) + " terms, more than the " +
                                     std::to_string(K) + " positions");
  const auto range = [](const Vector& v, double& c, double& s) {
    c = 0.5 * (v.maxCoeff() + v.minCoeff());
    s = 0.5 * (v.maxCoeff() - v.minCoeff());
    if (!(s > 0.0)) s = 1.0;
  };
  range(m.positions_.col(0), m.cx_, m.sx_);
  range(m.positions_.col(1), m.cy_, m.sy_);

  // 1. The shared fit of the sensor rows: poles, c_y, b_u and every position's b_d.
  const FrfEstimate st = stack_sensor_rows(frfs, ny, nu);
  FitResult fit = o.fit.num_modes > 0 ? fit_modal(st, o.fit) : fit_rigid_compliance(st, o.fit);
  // A mode that the shared fit moves out of the band the lines can place (above
  // f_L · max_extrapolation or fs/2, or below the lowest line: the physical band of the
  // stabilization diagram) is dropped and the others are fitted again from their start values.
  {
    const Vector& fl = st.frf.freq_hz();
    double hi = fl(fl.size() - 1) * StabilizationOptions{}.max_extrapolation;
    if (st.fs_hz > 0.0) hi = std::min(hi, 0.5 * st.fs_hz);
    const double lo = fl(0);
    for (int round = 0; round < 3 && o.fit.num_modes > 0; ++round) {
      FitOptions fo = o.fit;
      std::vector<double> start_f, start_z;
      for (const FittedMode& fm : fit.report.modes) {
        if (fm.freq_hz < lo || fm.freq_hz >= hi) continue;
        start_f.push_back(fm.freq_hz);
        // A fitted damping outside (0, 1) (an overdamped pair) starts the refit inside the
        // range FitOptions accepts, as the order search does.
        start_z.push_back(std::clamp(fm.damping, 1e-5, 0.9));
      }
      if (start_f.size() == fit.report.modes.size()) break;
      fo.num_modes = static_cast<Index>(start_f.size());
      fo.initial_freq_hz = Eigen::Map<const Vector>(start_f.data(), fo.num_modes);
      fo.initial_damping = Eigen::Map<const Vector>(start_z.data(), fo.num_modes);
      fit = fo.num_modes > 0 ? fit_modal(st, fo) : fit_rigid_compliance(st, fo);
    }
  }
  m.shared_fit_ = fit.report;
  const Index r = fit.report.rigid_rank, k = static_cast<Index>(fit.report.modes.size()),
              nm = r + k;
  const StateSpace& sys = fit.model.system();
  POISE_THROW_UNLESS(sys.num_states() == 2 * nm,
                     "fit_position_model: unexpected realization of the shared fit");
  m.rigid_rank_ = r;
  m.freq_hz_.resize(k);
  m.damping_.resize(k);
  for (Index j = 0; j < k; ++j) {
    m.freq_hz_(j) = fit.report.modes[static_cast<size_t>(j)].freq_hz;
    m.damping_(j) = fit.report.modes[static_cast<size_t>(j)].damping;
  }
  m.Cy_.resize(ny, nm);
  m.Bu_.resize(nm, nu);
  for (Index j = 0; j < nm; ++j) {
    m.Cy_.col(j) = sys.C().col(2 * j);
    m.Bu_.row(j) = sys.B().block(2 * j + 1, 0, 1, nu);
  }
  m.Dyu_ = sys.D().leftCols(nu);
  const Index np = m.num_parameters();
  m.identified_.resize(K, np);

  // The z-row of every position, [P̂_zu P̂_zd](ρ_k), with the shared modes, b_u and b_d(ρ_k)
  // fixed: linear in c_z(ρ_k), D_zu(ρ_k) and D_zd(ρ_k).
  const double ts =
      o.fit.sampled_zoh && frfs.front().frf.fs_hz > 0.0 ? 1.0 / frfs.front().frf.fs_hz : 0.0;
  std::vector<Index> lines;
  for (Index l = 0; l < f0.size(); ++l) {
    const double f = f0(l);
    if (f > 0.0 && (o.fit.f_min_hz <= 0.0 || f >= o.fit.f_min_hz) &&
        (o.fit.f_max_hz <= 0.0 || f <= o.fit.f_max_hz))
      lines.push_back(l);
  }
  POISE_THROW_UNLESS(lines.size() >= 2, "fit_position_model: fewer than 2 lines in the fit band");
  std::vector<CVector> basis;
  for (Index l : lines) basis.push_back(mode_basis(r, m.freq_hz_, m.damping_, f0(l), ts));
  const double f1 = f0(lines.front());
  const Index unknowns = nm + nu + 1, rows = 2 * static_cast<Index>(lines.size()) * (nu + 1);
  for (Index q = 0; q < K; ++q) {
    const FrfData& fq = frfs[static_cast<size_t>(q)].frf.frf;
    Vector bd(nm);
    for (Index j = 0; j < nm; ++j) bd(j) = sys.B()(2 * j + 1, nu + q);
    Matrix Phi = Matrix::Zero(rows, unknowns);
    Vector rhs(rows);
    Index row = 0;
    for (size_t li = 0; li < lines.size(); ++li) {
      const CVector zrow = fq.at(lines[li]).row(ny).transpose();  // [P̂_zu P̂_zd], nu + 1
      const double w = (f1 / f0(lines[li])) / std::max(zrow.norm(), 1e-300);
      const CVector& b = basis[li];
      for (Index in = 0; in <= nu; ++in) {
        CVector a = CVector::Zero(unknowns);
        for (Index j = 0; j < nm; ++j) a(j) = b(j) * (in < nu ? m.Bu_(j, in) : bd(j));
        a(nm + in) = 1.0;  // D_zu,in or D_zd
        Phi.row(row) = w * a.real().transpose();
        rhs(row++) = w * zrow(in).real();
        Phi.row(row) = w * a.imag().transpose();
        rhs(row++) = w * zrow(in).imag();
      }
    }
    const Vector th = Phi.colPivHouseholderQr().solve(rhs);
    m.identified_.block(q, 0, 1, nm + nu) = th.head(nm + nu).transpose();          // c_z, D_zu
    m.identified_.block(q, nm + nu, 1, nm) = bd.transpose();                       // b_d
    m.identified_.block(q, 2 * nm + nu, 1, ny) = sys.D().col(nu + q).transpose();  // D_yd
    m.identified_(q, np - 1) = th(nm + nu);                                        // D_zd
  }

  // 2. The interpolation.
  Matrix V(K, terms);
  for (Index q = 0; q < K; ++q) {
    const double tx = (m.positions_(q, 0) - m.cx_) / m.sx_,
                 ty = (m.positions_(q, 1) - m.cy_) / m.sy_;
    Index t = 0;
    for (Index b = 0; b <= m.dy_; ++b)
      for (Index a = 0; a <= m.dx_; ++a) V(q, t++) = chebyshev(a, tx) * chebyshev(b, ty);
  }
  const Eigen::ColPivHouseholderQR<Matrix> qr(V);
  POISE_THROW_UNLESS(qr.rank() == terms,
                     "fit_position_model: the " + std::to_string(K) +
                         " positions do not determine a polynomial of degree (" +
                         std::to_string(m.dx_) + ", " + std::to_string(m.dy_) +
                         ") (too few distinct x or y positions)");
  m.coefficients_ = qr.solve(m.identified_);
  return m;
}

Index nearest_to_centre(const Matrix& P) {
  const double cx = 0.5 * (P.col(0).maxCoeff() + P.col(0).minCoeff());
  const double cy = 0.5 * (P.col(1).maxCoeff() + P.col(1).minCoeff());
  Index best = 0;
  for (Index k = 1; k < P.rows(); ++k)
    if (std::hypot(P(k, 0) - cx, P(k, 1) - cy) < std::hypot(P(best, 0) - cx, P(best, 1) - cy))
      best = k;
  return best;
}

PositionOrder choose_position_modes(const std::vector<PositionFrf>& frfs,
                                    const OrderSearchOptions& options,
                                    const OrderSearchResult* centre) {
  POISE_THROW_UNLESS(!frfs.empty(),
                     "choose_position_modes: expected FRFs at one or more positions");
  Matrix P(static_cast<Index>(frfs.size()), 2);
  for (size_t i = 0; i < frfs.size(); ++i) {
    groups_of(frfs[i].frf.frf, where_of(frfs[i], i));
    P(static_cast<Index>(i), 0) = frfs[i].x_m;
    P(static_cast<Index>(i), 1) = frfs[i].y_m;
  }
  PositionOrder out;
  out.centre = nearest_to_centre(P);
  std::optional<OrderSearchResult> own;
  if (!centre) own = select_model_order(frfs[static_cast<size_t>(out.centre)].frf, options);
  const OrderSearchResult& c = centre ? *centre : *own;
  out.rigid_rank = c.rigid_rank;
  out.centre_decision = c.decision;
  // (frequency, source): −1 for the centre's full FRF, i for position i's hood column.
  std::vector<std::pair<double, Index>> all;
  for (const FittedMode& m : c.chosen().report.modes) all.push_back({m.freq_hz, -1});
  for (size_t i = 0; i < frfs.size(); ++i) {
    const FrfData& f = frfs[i].frf.frf;
    const Index nu = f.num_inputs() - 1;
    std::vector<Index> outs(static_cast<size_t>(f.num_outputs()));
    for (Index j = 0; j < f.num_outputs(); ++j) outs[static_cast<size_t>(j)] = j;
    const FrfData sub = f.subset({nu}, outs);
    // The fit wants a u-input: the hood's actuator takes that place here.
    std::vector<Channel> inputs = sub.inputs();
    inputs[0].group = "u";
    FrfEstimate col = frfs[i].frf;
    col.frf = FrfData(sub.freq_hz(), sub.response(), inputs, sub.outputs());
    if (sub.has_covariance()) col.frf.set_covariance(sub.covariance());
    if (col.noise_level.size()) col.noise_level = col.noise_level.col(nu).eval();
    OrderSearchOptions so = options;
    so.fit.rigid_rank = std::min<Index>(c.rigid_rank, 1);
    const OrderSearchResult s = select_model_order(col, so);
    out.per_position.push_back(s.chosen_modes);
    for (const FittedMode& m : s.chosen().report.modes)
      all.push_back({m.freq_hz, static_cast<Index>(i)});
  }
  std::sort(all.begin(), all.end());
  // Groups of modes within kPositionModeMerge; a group is kept when the centre's full FRF has it
  // or the hood columns of at least two positions do (a chain that only one column's noise
  // forms is not a mode of the plate).
  std::vector<std::vector<std::pair<double, Index>>> groups;
  for (const auto& fm : all) {
    if (!groups.empty() && fm.first <= groups.back().front().first * (1.0 + kPositionModeMerge))
      groups.back().push_back(fm);
    else
      groups.push_back({fm});
  }
  std::vector<double> kept;
  for (const auto& g : groups) {
    std::vector<Index> src;
    bool centre_has = false;
    for (const auto& fm : g) {
      centre_has |= fm.second < 0;
      if (fm.second >= 0 && std::find(src.begin(), src.end(), fm.second) == src.end())
        src.push_back(fm.second);
    }
    if (centre_has || src.size() >= 2) kept.push_back(g[g.size() / 2].first);
  }
  out.freq_hz.resize(static_cast<Index>(kept.size()));
  for (size_t i = 0; i < kept.size(); ++i) out.freq_hz(static_cast<Index>(i)) = kept[i];
  return out;
}

double position_model_error(const PositionModel& model, const PositionFrf& measured,
                            double f_min_hz, double f_max_hz, std::vector<double>* errors) {
  const FrfData& f = measured.frf.frf;
  const Groups g = groups_of(f, where_of(measured, 0));
  POISE_THROW_UNLESS(g.ny == model.ny() && g.nu == model.nu(),
                     "position_model_error: the FRF's channels differ from the model's");
  std::vector<Index> lines;
  for (Index l = 0; l < f.num_frequencies(); ++l)
    if (f.freq_hz()(l) >= f_min_hz && f.freq_hz()(l) <= f_max_hz) lines.push_back(l);
  POISE_THROW_UNLESS(!lines.empty(), "position_model_error: no line of the FRF in [" +
                                         format_number(f_min_hz) + ", " + format_number(f_max_hz) +
                                         "] Hz");
  Vector fl(static_cast<Index>(lines.size()));
  for (size_t i = 0; i < lines.size(); ++i) fl(static_cast<Index>(i)) = f.freq_hz()(lines[i]);
  const StandardPlant p = model.plant_at(measured.x_m, measured.y_m);
  const StateSpace sys =
      measured.frf.fs_hz > 0.0 ? c2d(p.system(), 1.0 / measured.frf.fs_hz) : p.system();
  const FrfData mf = frequency_response(sys, fl);
  const Index ny = g.ny, nu = g.nu;
  std::vector<double> e;
  for (size_t i = 0; i < lines.size(); ++i) {
    const CMatrix& P = f.at(lines[i]);
    const CMatrix& M = mf.at(static_cast<Index>(i));
    const auto add = [&](Index a, Index b) {
      const double den = std::abs(P(a, b));
      if (den > 0.0) e.push_back(std::abs(P(a, b) - M(a, b)) / den);
    };
    for (Index j = 0; j < nu; ++j) add(ny, j);
    for (Index j = 0; j <= ny; ++j) add(j, nu);
  }
  POISE_THROW_UNLESS(!e.empty(), "position_model_error: the measured FRF is zero");
  if (errors) *errors = e;
  std::nth_element(e.begin(), e.begin() + static_cast<long>(e.size() / 2), e.end());
  return e[e.size() / 2];
}

}  // namespace poise
