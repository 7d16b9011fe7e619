// The stabilization diagram by the polyreference least-squares complex-frequency-domain
// estimator (pLSCF), and the clustering of its poles across orders. See
// include/poise/ident/stabilization.h for the equations and references.
#include "poise/ident/stabilization.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "poise/core/error.h"
#include "poise/core/format.h"

namespace poise {
namespace {

// The highest polynomial degree n (the power basis z^r loses accuracy beyond it).
constexpr Index kMaxDegree = 100;

// The lines of the band, the FRF with the references as columns (H_k: n_o × m_r), the weights
// w_o(k) and the column balance.
struct DiagramData {
  Vector freq_hz;
  std::vector<CMatrix> H;
  Matrix w;  // K × n_o
  Index no = 0, mr = 0;
  bool transposed = false;
};

DiagramData prepare_lines(const FrfEstimate& est, const StabilizationOptions& o) {
  const FrfData& frf = est.frf;
  std::vector<Index> lines;
  for (Index k = 0; k < frf.num_frequencies(); ++k) {
    const double f = frf.freq_hz()(k);
    if (f <= 0.0 || (o.f_min_hz > 0.0 && f < o.f_min_hz) || (o.f_max_hz > 0.0 && f > o.f_max_hz))
      continue;
    lines.push_back(k);
  }
  const Index K = static_cast<Index>(lines.size());
  POISE_THROW_UNLESS(
      K >= 4,
      "stabilization_diagram: expected at least 4 FRF lines in the band, got " + std::to_string(K));
  DiagramData dd;
  dd.transposed = frf.num_inputs() > frf.num_outputs();
  dd.no = dd.transposed ? frf.num_inputs() : frf.num_outputs();
  dd.mr = dd.transposed ? frf.num_outputs() : frf.num_inputs();
  POISE_THROW_UNLESS(dd.mr >= 1, "stabilization_diagram: the FRF has no channels");
  dd.freq_hz.resize(K);
  dd.w.resize(K, dd.no);
  bool all_variances = frf.has_covariance();
  for (Index i = 0; i < K; ++i) {
    const Index k = lines[static_cast<size_t>(i)];
    dd.freq_hz(i) = frf.freq_hz()(k);
    const CMatrix& g = frf.at(k);
    require_finite("frf", g);
    dd.H.push_back(dd.transposed ? CMatrix(g.transpose()) : g);
    if (all_variances) {
      const Matrix v = dd.transposed ? Matrix(frf.variance(k).transpose()) : frf.variance(k);
      for (Index r = 0; r < dd.no; ++r) {
        const double s2 = v.row(r).mean();
        all_variances = all_variances && s2 > 0.0 && std::isfinite(s2);
        dd.w(i, r) = s2 > 0.0 ? 1.0 / std::sqrt(s2) : 0.0;
      }
    }
  }
  if (!all_variances)  // the relative weight 1/‖H_o(f_k)‖
    for (Index i = 0; i < K; ++i)
      for (Index r = 0; r < dd.no; ++r) {
        const double n = dd.H[static_cast<size_t>(i)].row(r).norm();
        dd.w(i, r) = n > 0.0 ? 1.0 / n : 0.0;
      }
  // Column balance for conditioning (the poles do not depend on it): the geometric mean of
  // |H_oi| over lines and outputs.
  for (Index c = 0; c < dd.mr; ++c) {
    double acc = 0.0, cnt = 0.0;
    for (const CMatrix& h : dd.H)
      for (Index r = 0; r < dd.no; ++r)
        if (std::abs(h(r, c)) > 0.0) acc += std::log(std::abs(h(r, c))), cnt += 1.0;
    const double g = cnt > 0.0 ? std::exp(acc / cnt) : 1.0;
    for (CMatrix& h : dd.H) h.col(c) /= g;
  }
  return dd;
}

// The Toeplitz blocks of the reduced normal equations of one output at the highest order n:
// R (n+1)², S (n+1) × (n+1)m_r, T ((n+1)m_r)², from the sums over the lines
// c0(d) = Σ a z^d, c1_i(d) = Σ a z^d H_i, c2_ij(d) = Σ a z^d conj(H_i) H_j, a = w², d = −n … n.
struct OutputBlocks {
  Matrix R, S, T;
};

OutputBlocks output_blocks(const DiagramData& dd, Index o, Index n, double dt) {
  const Index K = dd.freq_hz.size(), mr = dd.mr, nd = 2 * n + 1;
  CVector c0 = CVector::Zero(nd);
  CMatrix c1 = CMatrix::Zero(nd, mr), c2 = CMatrix::Zero(nd, mr * mr);
  CVector hh(mr * mr);
  for (Index k = 0; k < K; ++k) {
    const double a = dd.w(k, o) * dd.w(k, o);
    if (a == 0.0) continue;
    const auto h = dd.H[static_cast<size_t>(k)].row(o);
    for (Index j = 0; j < mr; ++j)
      for (Index i = 0; i < mr; ++i) hh(i + j * mr) = std::conj(h(i)) * h(j);
    const double th = 2.0 * M_PI * dd.freq_hz(k) * dt;
    for (Index d = -n; d <= n; ++d) {
      const Complex zd = a * std::polar(1.0, th * static_cast<double>(d));
      c0(d + n) += zd;
      c1.row(d + n) += zd * h;
      c2.row(d + n) += zd * hh.transpose();
    }
  }
  const Index N1 = n + 1;
  OutputBlocks b;
  b.R.resize(N1, N1);
  b.S.resize(N1, N1 * mr);
  b.T.resize(N1 * mr, N1 * mr);
  for (Index r = 0; r < N1; ++r)
    for (Index s = 0; s < N1; ++s) {
      const Index d = s - r + n;
      b.R(r, s) = c0(d).real();
      for (Index i = 0; i < mr; ++i) {
        b.S(r, s * mr + i) = -c1(d, i).real();
        for (Index j = 0; j < mr; ++j) b.T(r * mr + i, s * mr + j) = c2(d, i + j * mr).real();
      }
    }
  return b;
}

double mac(const CVector& a, const CVector& b) {
  const double na = a.squaredNorm(), nb = b.squaredNorm();
  if (!(na > 0.0 && nb > 0.0)) return 0.0;
  return std::norm(a.dot(b)) / (na * nb);
}

// The poles of order n (polynomial degree n, n·m_r poles) from the leading blocks; false when
// the normal equations are singular.
bool order_poles(const std::vector<OutputBlocks>& blocks, Index n, Index mr, double dt,
                 std::vector<DiagramPole>& out) {
  const Index N1 = n + 1, nm = n * mr;
  Matrix M = Matrix::Zero(N1 * mr, N1 * mr);
  for (const OutputBlocks& b : blocks) {
    Eigen::LLT<Matrix> llt(b.R.topLeftCorner(N1, N1));
    if (llt.info() != Eigen::Success) return false;
    const Matrix S = b.S.topLeftCorner(N1, N1 * mr);
    M += b.T.topLeftCorner(N1 * mr, N1 * mr) - S.transpose() * llt.solve(S);
  }
  // α_n = I: α_a = −M_aa⁻¹ M_an (M is symmetric positive semidefinite; scaled for the solve).
  const Vector d = M.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
  const Matrix Ms = d.asDiagonal() * M * d.asDiagonal();
  const Matrix Maa = Ms.topLeftCorner(nm, nm);
  const Matrix Man = Ms.topRightCorner(nm, mr);
  Eigen::LDLT<Matrix> ldlt(Maa);
  Matrix alpha;
  if (ldlt.info() == Eigen::Success && ldlt.isPositive())
    alpha = -ldlt.solve(Man);
  else
    alpha = -Maa.completeOrthogonalDecomposition().solve(Man);
  // Undo the scaling: α_a = D_a α̃_a D_n⁻¹ with D_n making the last block I again.
  alpha = d.head(nm).asDiagonal() * alpha * d.tail(mr).cwiseInverse().asDiagonal();
  if (!alpha.allFinite()) return false;
  // Block companion of A(z) = Σ z^r α_r, α_n = I: state [l; z l; …; z^{n−1} l].
  Matrix C = Matrix::Zero(nm, nm);
  if (n > 1) C.topRightCorner(nm - mr, nm - mr).setIdentity();
  C.bottomRows(mr) = -alpha.transpose();
  Eigen::EigenSolver<Matrix> es(C, true);
  if (es.info() != Eigen::Success) return false;
  const CVector mu = es.eigenvalues();
  const CMatrix V = es.eigenvectors();
  for (Index i = 0; i < nm; ++i) {
    if (!(mu(i).imag() > 1e-12 * std::abs(mu(i))) || !(std::abs(mu(i)) > 0.0)) continue;
    const Complex lam = std::log(mu(i)) / dt;
    DiagramPole p;
    p.order = nm;
    p.freq_hz = std::abs(lam) / (2.0 * M_PI);
    p.damping = -lam.real() / std::abs(lam);
    p.participation = V.col(i).head(mr);
    const double nn = p.participation.norm();
    if (nn > 0.0) p.participation /= nn;
    out.push_back(std::move(p));
  }
  return true;
}

// Links every physical pole to at most one physical pole of the previous order (or the one
// before), the closest pairs first; returns the predecessor of every pole (−1: none).
std::vector<Index> link_poles(const std::vector<DiagramPole>& poles,
                              const std::vector<std::vector<Index>>& by_order,
                              const StabilizationOptions& o) {
  std::vector<Index> pred(poles.size(), -1);
  std::vector<char> has_succ(poles.size(), 0);
  struct Pair {
    double dist;
    Index cur, prev;
  };
  for (size_t t = 1; t < by_order.size(); ++t) {
    std::vector<Pair> pairs;
    for (Index c : by_order[t]) {
      const DiagramPole& pc = poles[static_cast<size_t>(c)];
      if (!pc.physical) continue;
      for (size_t back = 1; back <= 2 && back <= t; ++back)
        for (Index q : by_order[t - back]) {
          const DiagramPole& pq = poles[static_cast<size_t>(q)];
          if (!pq.physical) continue;
          const double df = std::abs(pc.freq_hz - pq.freq_hz) / pq.freq_hz;
          const double dz = std::abs(pc.damping - pq.damping) / pq.damping;
          const double mc = mac(pc.participation, pq.participation);
          if (df > o.freq_tolerance || dz > o.damping_tolerance || mc < o.min_mac) continue;
          const double dist = df / o.freq_tolerance + (1.0 - mc) / (1.0 - o.min_mac + 1e-12) +
                              dz / o.damping_tolerance + (back == 2 ? 1.0 : 0.0);
          pairs.push_back({dist, c, q});
        }
    }
    std::sort(pairs.begin(), pairs.end(),
              [](const Pair& a, const Pair& b) { return a.dist < b.dist; });
    for (const Pair& pr : pairs) {
      if (pred[static_cast<size_t>(pr.cur)] >= 0 || has_succ[static_cast<size_t>(pr.prev)])
        continue;
      pred[static_cast<size_t>(pr.cur)] = pr.prev;
      has_succ[static_cast<size_t>(pr.prev)] = 1;
    }
  }
  return pred;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// The chains of linked poles as clusters, their statistics, the modes and the merge of split
// poles.
void cluster_poles(const std::vector<Index>& pred, const StabilizationOptions& o,
                   StabilizationDiagram& sd) {
  std::vector<DiagramPole>& poles = sd.poles;
  for (size_t i = 0; i < poles.size(); ++i) {  // poles are stored by increasing order
    DiagramPole& p = poles[i];
    if (!p.physical) continue;
    if (pred[i] >= 0) {
      p.stable = true;
      p.cluster = poles[static_cast<size_t>(pred[i])].cluster;
    } else {
      p.cluster = static_cast<Index>(sd.clusters.size());
      sd.clusters.emplace_back();
    }
    sd.clusters[static_cast<size_t>(p.cluster)].poles.push_back(static_cast<Index>(i));
  }
  for (PoleCluster& c : sd.clusters) {
    c.size = static_cast<Index>(c.poles.size());
    c.first_order = poles[static_cast<size_t>(c.poles.front())].order;
    c.last_order = poles[static_cast<size_t>(c.poles.back())].order;
    std::vector<double> f, z;
    for (size_t j = c.poles.size() / 2; j < c.poles.size(); ++j) {
      f.push_back(poles[static_cast<size_t>(c.poles[j])].freq_hz);
      z.push_back(poles[static_cast<size_t>(c.poles[j])].damping);
    }
    c.freq_hz = median(f);
    c.damping = median(z);
    c.mode = c.size >= sd.min_cluster_size;
  }
  // Split poles: two mode clusters within the frequency tolerance whose poles at a common order
  // have the same participation (MAC ≥ min_mac) are one mode; the longer chain is kept.
  std::vector<Index> order(sd.clusters.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<Index>(i);
  std::sort(order.begin(), order.end(), [&](Index a, Index b) {
    return sd.clusters[static_cast<size_t>(a)].size > sd.clusters[static_cast<size_t>(b)].size;
  });
  for (size_t ia = 0; ia < order.size(); ++ia) {
    PoleCluster& a = sd.clusters[static_cast<size_t>(order[ia])];
    if (!a.mode) continue;
    for (size_t ib = ia + 1; ib < order.size(); ++ib) {
      PoleCluster& b = sd.clusters[static_cast<size_t>(order[ib])];
      if (!b.mode || std::abs(a.freq_hz - b.freq_hz) > o.freq_tolerance * a.freq_hz) continue;
      bool same = false;
      for (Index pa : a.poles)
        for (Index pb : b.poles) {
          const DiagramPole& x = poles[static_cast<size_t>(pa)];
          const DiagramPole& y = poles[static_cast<size_t>(pb)];
          if (x.order == y.order && mac(x.participation, y.participation) >= o.min_mac) same = true;
        }
      if (same) b.mode = false;
    }
  }
  for (size_t i = 0; i < sd.clusters.size(); ++i)
    if (sd.clusters[i].mode) sd.modes.push_back(static_cast<Index>(i));
  std::sort(sd.modes.begin(), sd.modes.end(), [&](Index a, Index b) {
    return sd.clusters[static_cast<size_t>(a)].freq_hz <
           sd.clusters[static_cast<size_t>(b)].freq_hz;
  });
}

}  // namespace

void StabilizationOptions::validate() const {
  POISE_THROW_UNLESS(max_order >= 0, "StabilizationOptions.max_order: expected ≥ 0, got " +
                                         std::to_string(max_order));
  POISE_THROW_UNLESS(
      band_margin >= 0.0 && band_margin < 0.5,
      "StabilizationOptions.band_margin: expected in [0, 0.5), got " + format_number(band_margin));
  POISE_THROW_UNLESS(max_extrapolation >= 1.0,
                     "StabilizationOptions.max_extrapolation: expected ≥ 1, got " +
                         format_number(max_extrapolation));
  POISE_THROW_UNLESS(min_damping > 0.0 && min_damping < max_damping,
                     "StabilizationOptions.min_damping: expected in (0, max_damping), got " +
                         format_number(min_damping));
  POISE_THROW_UNLESS(max_damping < 1.0, "StabilizationOptions.max_damping: expected < 1, got " +
                                            format_number(max_damping));
  POISE_THROW_UNLESS(freq_tolerance > 0.0 && freq_tolerance < 0.5,
                     "StabilizationOptions.freq_tolerance: expected in (0, 0.5), got " +
                         format_number(freq_tolerance));
  POISE_THROW_UNLESS(damping_tolerance > 0.0,
                     "StabilizationOptions.damping_tolerance: expected > 0, got " +
                         format_number(damping_tolerance));
  POISE_THROW_UNLESS(
      min_mac >= 0.0 && min_mac < 1.0,
      "StabilizationOptions.min_mac: expected in [0, 1), got " + format_number(min_mac));
  POISE_THROW_UNLESS(min_cluster_size >= 0,
                     "StabilizationOptions.min_cluster_size: expected ≥ 0, got " +
                         std::to_string(min_cluster_size));
}

StabilizationDiagram stabilization_diagram(const FrfEstimate& est, const StabilizationOptions& o) {
  o.validate();
  const DiagramData dd = prepare_lines(est, o);
  const Index K = dd.freq_hz.size(), mr = dd.mr;
  StabilizationDiagram sd;
  sd.references = mr;
  sd.transposed = dd.transposed;
  sd.band_hz[0] = dd.freq_hz(0);
  sd.band_hz[1] = dd.freq_hz(K - 1);
  // 1. The physical band and Δt: no mode at or above Nyquist.
  sd.allowed_hz[0] = sd.band_hz[0] * (1.0 + o.band_margin);
  sd.allowed_hz[1] = sd.band_hz[1] * o.max_extrapolation;
  if (est.fs_hz > 0.0) sd.allowed_hz[1] = std::min(sd.allowed_hz[1], 0.5 * est.fs_hz);
  // Δt from the band ([1] §2): the lines span the upper half of the unit circle, which keeps
  // the power basis well conditioned at high orders; poles above 1.05 f_L would alias and are
  // not physical in the diagram (a mode above the band shows only as a quasi-static tail, which
  // the order search tests separately, model_order.h).
  sd.dt = 1.0 / (2.0 * 1.05 * sd.band_hz[1]);
  const double diagram_hi = std::min(sd.allowed_hz[1], 1.02 * sd.band_hz[1]);
  // 2. The orders: n·m_r poles, n + 1 ≤ K (R_o of full rank), by default n·m_r ≤ K/2 (two
  // lines per pole) and at most kDefaultMaxPoles.
  const Index cap = o.max_order > 0 ? o.max_order : std::min(K / 2, kDefaultMaxPoles);
  const Index n_max = std::max<Index>(1, std::min({cap / mr, K - 1, kMaxDegree}));
  // 3. The Toeplitz blocks at the highest order, once per output.
  std::vector<OutputBlocks> blocks;
  for (Index r = 0; r < dd.no; ++r) blocks.push_back(output_blocks(dd, r, n_max, sd.dt));
  // 4. The poles of every order.
  std::vector<std::vector<Index>> by_order;
  for (Index n = 1; n <= n_max; ++n) {
    std::vector<DiagramPole> ps;
    StabilizationOrder so;
    so.order = n * mr;
    so.ok = order_poles(blocks, n, mr, sd.dt, ps);
    sd.orders.push_back(so);
    std::vector<Index> idx;
    for (DiagramPole& p : ps) {
      p.physical = p.freq_hz >= sd.allowed_hz[0] && p.freq_hz <= diagram_hi &&
                   (est.fs_hz <= 0.0 || p.freq_hz < 0.5 * est.fs_hz) &&
                   p.damping >= o.min_damping && p.damping <= o.max_damping;
      idx.push_back(static_cast<Index>(sd.poles.size()));
      sd.poles.push_back(std::move(p));
    }
    by_order.push_back(std::move(idx));
  }
  // 5. Links, clusters, modes.
  sd.min_cluster_size = o.min_cluster_size > 0
                            ? o.min_cluster_size
                            : std::max<Index>(4, (static_cast<Index>(sd.orders.size()) + 3) / 4);
  cluster_poles(link_poles(sd.poles, by_order, o), o, sd);
  std::ostringstream rule;
  rule << "pLSCF on " << K << " lines, " << mr << (dd.transposed ? " output" : " input")
       << " reference" << (mr == 1 ? "" : "s") << ", orders " << mr << "…" << n_max * mr
       << "; a mode is a chain of ≥ " << sd.min_cluster_size << " poles in "
       << format_number(sd.allowed_hz[0], 4) << "–" << format_number(sd.allowed_hz[1], 4)
       << " Hz with " << o.min_damping << " ≤ ζ ≤ " << o.max_damping
       << ", linked across orders within " << o.freq_tolerance * 100 << " % (frequency), "
       << o.damping_tolerance * 100 << " % (damping) and MAC ≥ " << o.min_mac;
  sd.rule = rule.str();
  return sd;
}

}  // namespace poise
