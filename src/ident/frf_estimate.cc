// Closed-loop FRF estimation from SIMO experiments: periodic (averaging over periods) and the
// Local Polynomial Method. See include/poise/ident/frf_estimate.h for the equations.
#include "poise/ident/frf_estimate.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>
#include <unsupported/Eigen/FFT>

#include "poise/core/error.h"
#include "poise/core/format.h"

namespace poise {
namespace {

// A record in messages: its source (the file it was read from) when known, else its index.
std::string rec_name(const std::vector<TimeRecord>& ex, size_t e) {
  return ex[e].source.empty() ? "experiments[" + std::to_string(e) + "]" : ex[e].source;
}

// The kinds of the outputs [y; z] of a record, displacements where it does not say.
std::vector<OutputKind> output_kinds_of(const TimeRecord& r) {
  std::vector<OutputKind> k = r.y_kinds;
  if (k.empty()) k.assign(static_cast<size_t>(r.y.cols()), OutputKind::kDisplacement);
  if (r.z_kinds.empty())
    k.insert(k.end(), static_cast<size_t>(r.z.cols()), OutputKind::kDisplacement);
  else
    k.insert(k.end(), r.z_kinds.begin(), r.z_kinds.end());
  return k;
}

std::string kinds_string(const std::vector<OutputKind>& k) {
  std::string s;
  for (size_t i = 0; i < k.size(); ++i) s += (i ? "," : "") + std::string(output_kind_name(k[i]));
  return s;
}

// Channel labels of a record with the standard-plant groups filled in.
std::vector<Channel> labels(const std::vector<Channel>& given, const std::string& prefix, Index n,
                            const std::string& group) {
  if (given.empty()) return make_channels(prefix, n, group);
  std::vector<Channel> out = given;
  for (auto& c : out) c.group = group;
  return out;
}

// The common layout of a set of experiments: W = [y; z; u; d] columns.
struct Layout {
  Index ny = 0, nz = 0, nu = 0, nd = 0;
  Index p() const { return ny + nz; }
  Index m() const { return nu + nd; }
  double fs = 0.0;
  std::vector<Channel> inputs, outputs;
  std::vector<OutputKind> kinds;  // of [y; z]
  InputKind input_kind = InputKind::kZeroOrderHold;
};

Layout check_records(const std::vector<TimeRecord>& ex, bool need_period) {
  POISE_THROW_UNLESS(!ex.empty(), "experiments: expected one record per input of [u; d], got none");
  Layout L;
  const TimeRecord& r0 = ex.front();
  L.ny = r0.y.cols();
  L.nz = r0.z.cols();
  L.nu = r0.u.cols();
  L.nd = r0.d.cols();
  L.fs = r0.fs_hz;
  for (size_t e = 0; e < ex.size(); ++e) {
    const TimeRecord& r = ex[e];
    try {
      r.validate();
    } catch (const InvalidArgument& err) {
      throw InvalidArgument(rec_name(ex, e) + ": " + err.what());
    }
    if (e == 0) {
      L.kinds = output_kinds_of(r);
      L.input_kind = r.input_kind;
    }
    POISE_THROW_UNLESS(
        r.u.cols() == L.nu && r.y.cols() == L.ny && r.z.cols() == L.nz && r.d.cols() == L.nd,
        rec_name(ex, e) + ": channel counts (u " + std::to_string(r.u.cols()) + ", d " +
            std::to_string(r.d.cols()) + ", y " + std::to_string(r.y.cols()) + ", z " +
            std::to_string(r.z.cols()) + ") differ from " + rec_name(ex, 0));
    POISE_THROW_UNLESS(r.fs_hz == L.fs, rec_name(ex, e) + ": fs " + format_number(r.fs_hz) +
                                            " Hz differs from " + rec_name(ex, 0) + " (" +
                                            format_number(L.fs) + " Hz)");
    POISE_THROW_UNLESS(output_kinds_of(r) == L.kinds,
                       rec_name(ex, e) + ": output kinds (" + kinds_string(output_kinds_of(r)) +
                           ") differ from " + rec_name(ex, 0) + " (" + kinds_string(L.kinds) + ")");
    POISE_THROW_UNLESS(r.input_kind == L.input_kind, rec_name(ex, e) + ": input kind " +
                                                         input_kind_name(r.input_kind) +
                                                         " differs from " + rec_name(ex, 0) + " (" +
                                                         input_kind_name(L.input_kind) + ")");
    POISE_THROW_UNLESS(r.r.rows() == r.num_samples() && r.r.cols() >= 1,
                       rec_name(ex, e) + ": r: expected the excitation, " +
                           shape_string(r.num_samples(), 1) + ", got " +
                           shape_string(r.r.rows(), r.r.cols()));
    if (need_period) {
      POISE_THROW_UNLESS(r.period > 0,
                         rec_name(ex, e) + ": period: expected > 0 (a periodic record)");
      POISE_THROW_UNLESS(r.period == r0.period, rec_name(ex, e) + ": period " +
                                                    std::to_string(r.period) + " differs from " +
                                                    rec_name(ex, 0) + " (" +
                                                    std::to_string(r0.period) + ")");
    }
    if (r.excited)
      POISE_THROW_UNLESS(*r.excited >= 0 && *r.excited < L.m(),
                         rec_name(ex, e) + ": excited: expected an index into [u; d] below " +
                             std::to_string(L.m()) + ", got " + std::to_string(*r.excited));
  }
  POISE_THROW_UNLESS(L.nu > 0 && L.ny > 0, "experiments: records need u and y channels");
  L.inputs = labels(r0.u_channels, "u", L.nu, "u");
  auto d = labels(r0.d_channels, "d", L.nd, "d");
  L.inputs.insert(L.inputs.end(), d.begin(), d.end());
  L.outputs = labels(r0.y_channels, "y", L.ny, "y");
  auto z = labels(r0.z_channels, "z", L.nz, "z");
  L.outputs.insert(L.outputs.end(), z.begin(), z.end());
  return L;
}

// Column c of W = [y; z; u; d] of a record.
const double* signal_column(const TimeRecord& r, const Layout& L, Index c) {
  if (c < L.ny) return r.y.col(c).data();
  c -= L.ny;
  if (c < L.nz) return r.z.col(c).data();
  c -= L.nz;
  if (c < L.nu) return r.u.col(c).data();
  c -= L.nu;
  return r.d.col(c).data();
}

// Bins of the output-noise band [fs/4, fs/2): N/4 ≤ k < N/2, excited lines and DC excluded.
// (Nyquist, k = N/2 for even N, is excluded as well: its DFT is real, with half the degrees of
// freedom of the others.) @p excited is sorted.
std::vector<Index> noise_band_bins(Index N, const std::vector<Index>& excited) {
  std::vector<Index> out;
  for (Index k = std::max<Index>(1, (N + 3) / 4); 2 * k < N; ++k)
    if (!std::binary_search(excited.begin(), excited.end(), k)) out.push_back(k);
  return out;
}

// The periodic estimator: one record per input of [u; d], whatever its r holds (header of
// estimate_frf); several inputs excited in fewer records is the multi-reference LPM's case.
void require_one_record_per_input(const std::vector<TimeRecord>& ex, const Layout& L) {
  if (static_cast<Index>(ex.size()) == L.m()) return;
  Index refs = 0;
  for (const TimeRecord& r : ex) refs += static_cast<Index>(reference_columns(r).size());
  throw InvalidArgument(
      "experiments: expected one record per input of [u; d] (" + std::to_string(L.m()) + "), got " +
      std::to_string(ex.size()) +
      (refs == L.m() ? " (their r hold " + std::to_string(refs) +
                           " references: several inputs excited in one record need the "
                           "multi-reference Local Polynomial Method, estimate_frf_lpm, poise frf "
                           "--lpm)"
                     : std::string()));
}

// The columns of the stack of one line that share a noise: those of one record. W (p+m × n_g)
// holds the record's columns of [Ŷ; Û] in stack order, C ((p+m)²) the noise covariance and F
// (n_g × n_g, Hermitian) the weights of E[δw_j δw_lᴴ] = F_jl·C (periodic: one column, F = 1).
struct StackGroup {
  CMatrix W, C, F;
};

// Stacks the groups of one line, in order, into P̂ = Ŷ Û⁻¹ (m columns in all) and
//     cov(vec P̂) = Σ_g Σ_{j,l ∈ g} F_jl (a_j a_lᴴ) ⊗ (T C_g Tᴴ),
// a_j = (row j of Û⁻¹)ᵀ, T = [I, −P̂] (header of estimate_frf_lpm, "Stacking"). To first order
// δP = T δW Û⁻¹, so the p × p block (j1, j2) of cov is
//     Σ_{j,l} a_j(j1) conj(a_l(j2)) T E[δw_j δw_lᴴ] Tᴴ.
void stack_line(const std::vector<StackGroup>& groups, Index p, Index m, double freq_hz, CMatrix& P,
                CMatrix& cov) {
  CMatrix Y(p, m), U(m, m);
  Index col = 0;
  for (const StackGroup& g : groups) {
    Y.middleCols(col, g.W.cols()) = g.W.topRows(p);
    U.middleCols(col, g.W.cols()) = g.W.bottomRows(m);
    col += g.W.cols();
  }
  Eigen::PartialPivLU<CMatrix> lu(U);
  // Reciprocal condition number of Û in the 1-norm, 1/(‖Û‖₁ ‖Û⁻¹‖₁), from the inverse itself (m
  // is the number of inputs, a few): refuse a numerically singular stack. (The LU's estimate,
  // lu.rcond(), is unreliable when a pivot is exactly zero, as it is for two identical
  // experiments on some instruction sets: it can return a value near 1.)
  const CMatrix Uinv = lu.inverse();
  const double norm_u = U.cwiseAbs().colwise().sum().maxCoeff();
  const double norm_inv = Uinv.cwiseAbs().colwise().sum().maxCoeff();
  const double rcond = Uinv.allFinite() && norm_u > 0.0 ? 1.0 / (norm_u * norm_inv) : 0.0;
  if (!(rcond > 1e-13)) {
    throw ComputationError("estimate_frf: the stacked input spectra U are singular at " +
                           format_number(freq_hz) + " Hz (rcond " + format_number(rcond) +
                           "): every input of [u; d] must be excited in one experiment (or by one "
                           "reference of the LPM), independently of the others");
  }
  P = Y * Uinv;
  CMatrix T(p, p + m);
  T.leftCols(p).setIdentity();
  T.rightCols(m) = -P;
  cov.setZero(p * m, p * m);
  col = 0;
  for (const StackGroup& g : groups) {
    const CMatrix S = T * g.C * T.adjoint();
    const Index ng = g.W.cols();
    if (ng == 1 && g.F(0, 0) == Complex(1.0, 0.0)) {
      // One column of weight 1 (the periodic estimator, the LPM with one reference): the same
      // operations, and so the same rounding, as the formula has always had here.
      const CVector a = Uinv.row(col).transpose();
      for (Index j2 = 0; j2 < m; ++j2)
        for (Index j1 = 0; j1 < m; ++j1)
          cov.block(p * j1, p * j2, p, p) += (a(j1) * std::conj(a(j2))) * S;
    } else {
      // Σ_{j,l} F_jl a_j a_lᴴ = Aᵀ F conj(A), A the group's rows of Û⁻¹ (n_g × m).
      const CMatrix A = Uinv.middleRows(col, ng);
      const CMatrix coef = A.transpose() * g.F * A.conjugate();
      for (Index j2 = 0; j2 < m; ++j2)
        for (Index j1 = 0; j1 < m; ++j1) cov.block(p * j1, p * j2, p, p) += coef(j1, j2) * S;
    }
    col += ng;
  }
  // Hermitian to rounding.
  cov = (0.5 * (cov + cov.adjoint())).eval();
}

}  // namespace

void FrfOptions::validate() const {
  POISE_THROW_UNLESS(transient_periods >= 0, "FrfOptions.transient_periods: expected ≥ 0, got " +
                                                 std::to_string(transient_periods));
  POISE_THROW_UNLESS(level > 0.0 && level < 1.0,
                     "FrfOptions.level: expected in (0, 1), got " + format_number(level));
  POISE_THROW_UNLESS(
      line_threshold > 0.0 && line_threshold < 1.0,
      "FrfOptions.line_threshold: expected in (0, 1), got " + format_number(line_threshold));
  POISE_THROW_UNLESS(free_lines >= 2,
                     "FrfOptions.free_lines: expected ≥ 2, got " + std::to_string(free_lines));
}

void LpmOptions::validate() const {
  POISE_THROW_UNLESS(
      half_width >= 0,
      "LpmOptions.half_width: expected ≥ 1 (or 0: automatic), got " + std::to_string(half_width));
  POISE_THROW_UNLESS(degree >= 0, "LpmOptions.degree: expected ≥ 0, got " + std::to_string(degree));
  // One reference per record at least (estimate_frf_lpm checks the records' counts).
  POISE_THROW_UNLESS(half_width == 0 || 2 * half_width + 1 - 2 * (degree + 1) >= 1,
                     "LpmOptions: 2·half_width + 1 − 2·(degree + 1) must be ≥ 1 (residual degrees "
                     "of freedom), got half_width " +
                         std::to_string(half_width) + ", degree " + std::to_string(degree));
  POISE_THROW_UNLESS(step >= 1, "LpmOptions.step: expected ≥ 1, got " + std::to_string(step));
  POISE_THROW_UNLESS(max_lines >= 0,
                     "LpmOptions.max_lines: expected ≥ 0, got " + std::to_string(max_lines));
  POISE_THROW_UNLESS(level > 0.0 && level < 1.0,
                     "LpmOptions.level: expected in (0, 1), got " + format_number(level));
  POISE_THROW_UNLESS(
      power_threshold > 0.0 && power_threshold < 1.0,
      "LpmOptions.power_threshold: expected in (0, 1), got " + format_number(power_threshold));
}

Matrix FrfEstimate::bound(Index k) const {
  POISE_THROW_UNLESS(k >= 0 && k < frf.num_frequencies(),
                     "FrfEstimate::bound: line index " + std::to_string(k) + " out of range");
  return radius_factor * frf.variance(k).cwiseMax(0.0).cwiseSqrt();
}

namespace {

// The bins of a periodic estimate (period N samples): the excited lines, the diagnostic (quiet)
// bins and the output-noise band, each sorted.
struct PeriodicBins {
  Index N = 0;
  std::vector<Index> excited, quiet, band;
  // One period only: per excited line, the free bins F(k) its noise covariance comes from.
  std::vector<std::vector<Index>> free_of_line;
};

// The per-experiment statistics of a periodic estimate, filled experiment by experiment.
struct PeriodicStats {
  std::vector<std::vector<CVector>> means;  // [line][experiment]: W̄_e (p+m)
  std::vector<std::vector<CMatrix>> covs;   // [line][experiment]: C_e ((p+m)²)
  Matrix sig_level, noise_level;            // p × m: RMS output level on the excited, quiet bins
  Vector scatter;                           // p: Σ_e Σ_k Σ_q |X_{e,q}(k) − X̄_e(k)|²
  Index periods = -1;                       // P, the same for every experiment
  PeriodicStats(Index nl, Index p, Index m)
      : means(static_cast<size_t>(nl), std::vector<CVector>(static_cast<size_t>(m))),
        covs(static_cast<size_t>(nl), std::vector<CMatrix>(static_cast<size_t>(m))),
        sig_level(p, m),
        noise_level(p, m),
        scatter(Vector::Zero(p)) {}
};

// Excited lines from the excitation of each record (one period after the transient): the bins
// 0 < k < N/2 whose amplitude exceeds line_threshold times the largest; the same in every
// record.
std::vector<Index> excited_bins(const std::vector<TimeRecord>& experiments,
                                const FrfOptions& options, Index N, Eigen::FFT<double>& fft,
                                std::vector<Complex>& buf) {
  std::vector<Index> bins;
  for (size_t e = 0; e < experiments.size(); ++e) {
    const TimeRecord& r = experiments[e];
    const Index total = r.num_samples() / N;
    POISE_THROW_UNLESS(total >= options.transient_periods + 1,
                       rec_name(experiments, e) + ": " + std::to_string(total) + " period(s) of " +
                           std::to_string(N) + " samples, need at least the transient (" +
                           std::to_string(options.transient_periods) + ") + 1");
    Vector rr = r.r.col(0);
    // Several excitation columns: their sum.
    for (Index c = 1; c < r.r.cols(); ++c) rr += r.r.col(c);
    fft.fwd(buf.data(), rr.data() + options.transient_periods * N, N);
    double peak = 0.0;
    for (Index k = 1; k < (N + 1) / 2; ++k)
      peak = std::max(peak, std::abs(buf[static_cast<size_t>(k)]));
    POISE_THROW_UNLESS(peak > 0.0, rec_name(experiments, e) + ": r: the excitation is zero");
    std::vector<Index> b;
    for (Index k = 1; k < (N + 1) / 2; ++k)
      if (std::abs(buf[static_cast<size_t>(k)]) > options.line_threshold * peak) b.push_back(k);
    if (e == 0) {
      bins = b;
    } else {
      POISE_THROW_UNLESS(b == bins, rec_name(experiments, e) + ": r excites other lines than " +
                                        rec_name(experiments, 0) + " (" + std::to_string(b.size()) +
                                        " vs " + std::to_string(bins.size()) + " lines)");
    }
  }
  return bins;
}

// Diagnostic bins: not excited, in [1, 2·k_max].
std::vector<Index> quiet_bins(const std::vector<Index>& bins, Index N) {
  std::vector<Index> quiet;
  size_t i = 0;
  for (Index k = 1; k <= std::min<Index>(2 * bins.back(), (N - 1) / 2); ++k) {
    while (i < bins.size() && bins[i] < k) ++i;
    if (i < bins.size() && bins[i] == k) continue;
    quiet.push_back(k);
  }
  return quiet;
}

// The amplitude spectra of one record's P periods after the transient.
struct RecordSpectra {
  std::vector<CMatrix> spec;  // per signal column of W: nl × P, the excited lines per period
  CMatrix quiet_mean;         // quiet bins × p: the outputs' spectra averaged over the periods
};

// The spectra of record r and, added to @p scatter, its outputs' scatter on the noise band.
RecordSpectra record_spectra(const TimeRecord& r, const Layout& L, const PeriodicBins& pb, Index P,
                             Index transient_periods, Eigen::FFT<double>& fft,
                             std::vector<Complex>& buf, Vector& scatter) {
  const Index N = pb.N, p = L.p(), nw = L.p() + L.m();
  const Index nl = static_cast<Index>(pb.excited.size()), nb = static_cast<Index>(pb.band.size());
  const std::vector<Index>&bins = pb.excited, &quiet = pb.quiet, &band = pb.band;
  // spectra(l, q) per signal column: nl × P complex, plus the quiet bins of the outputs.
  RecordSpectra rs;
  std::vector<CMatrix>& spec = rs.spec;
  spec.assign(static_cast<size_t>(nw), CMatrix(nl, P));
  CMatrix& quiet_mean = rs.quiet_mean;
  quiet_mean = CMatrix::Zero(static_cast<Index>(quiet.size()), p);
  const double scale = 2.0 / static_cast<double>(N);  // amplitude spectrum
  CMatrix band_spec(nb, P);  // un-normalized DFT X_q(k) of one output on the noise band
  for (Index c = 0; c < nw; ++c) {
    const double* x = signal_column(r, L, c);
    for (Index q = 0; q < P; ++q) {
      fft.fwd(buf.data(), x + (transient_periods + q) * N, N);
      for (Index l = 0; l < nl; ++l)
        spec[static_cast<size_t>(c)](l, q) =
            scale * buf[static_cast<size_t>(bins[static_cast<size_t>(l)])];
      if (c < p) {
        for (size_t i = 0; i < quiet.size(); ++i)
          quiet_mean(static_cast<Index>(i), c) +=
              (scale / static_cast<double>(P)) * buf[static_cast<size_t>(quiet[i])];
        for (Index i = 0; i < nb; ++i)
          band_spec(i, q) = buf[static_cast<size_t>(band[static_cast<size_t>(i)])];
      }
    }
    // Σ_k Σ_q |X_q(k) − X̄(k)|², two-pass (no cancellation against a periodic part).
    if (c < p && nb > 0)
      scatter(c) += (band_spec.colwise() - band_spec.rowwise().mean()).squaredNorm();
  }
  return rs;
}

// Experiment e's statistics from its spectra: per line the mean W̄_e = (1/P) Σ_q W_q and the
// covariance of the mean C_e = Σ_q (W_q − W̄_e)(W_q − W̄_e)ᴴ / (P(P−1)); per output the RMS
// level on the excited lines and on the quiet bins.
void experiment_statistics(size_t e, const RecordSpectra& rs, const PeriodicBins& pb, Index P,
                           Index p, PeriodicStats& st) {
  const std::vector<CMatrix>& spec = rs.spec;
  const std::vector<Index>& quiet = pb.quiet;
  const Index nl = static_cast<Index>(pb.excited.size()), nw = static_cast<Index>(spec.size());
  for (Index l = 0; l < nl; ++l) {
    CMatrix Wq(nw, P);
    for (Index c = 0; c < nw; ++c) Wq.row(c) = spec[static_cast<size_t>(c)].row(l);
    const CVector mean = Wq.rowwise().mean();
    const CMatrix D = Wq.colwise() - mean;
    st.means[static_cast<size_t>(l)][e] = mean;
    st.covs[static_cast<size_t>(l)][e] = (D * D.adjoint()) / static_cast<double>(P * (P - 1));
  }
  for (Index i = 0; i < p; ++i) {
    double s2 = 0.0;
    for (Index l = 0; l < nl; ++l) s2 += std::norm(spec[static_cast<size_t>(i)].row(l).mean());
    st.sig_level(i, static_cast<Index>(e)) = std::sqrt(s2 / static_cast<double>(nl));
    st.noise_level(i, static_cast<Index>(e)) =
        quiet.empty()
            ? 0.0
            : std::sqrt(rs.quiet_mean.col(i).squaredNorm() / static_cast<double>(quiet.size()));
  }
}

// One period: the free bins (0 < j < N/2, not excited) and per excited line the n_f nearest of
// them, half below and half above where there are so many (header, "One period"). Refuses, by
// the first record's name, an excitation that leaves too few lines free between its lines.
void free_line_neighbours(const std::vector<TimeRecord>& experiments, const FrfOptions& options,
                          PeriodicBins& pb) {
  const std::vector<Index>& ex = pb.excited;
  std::vector<Index> free;
  for (Index j = 1; j < (pb.N + 1) / 2; ++j)
    if (!std::binary_search(ex.begin(), ex.end(), j)) free.push_back(j);
  const Index nl = static_cast<Index>(ex.size());
  const Index between = static_cast<Index>(std::count_if(
      free.begin(), free.end(), [&](Index j) { return j > ex.front() && j < ex.back(); }));
  const Index nf = options.free_lines;
  if (between < nl / 2 || static_cast<Index>(free.size()) < nf) {
    std::ostringstream os;
    os << rec_name(experiments, 0) << ": one period after the transient, and the excitation "
       << "leaves " << between << " line(s) free between its " << nl << " excited lines ("
       << "need at least " << nl / 2 << ", and " << nf
       << " free lines in all): the noise cannot be estimated; record at least 2 periods, or "
          "excite an odd or random-odd multisine";
    throw InvalidArgument(os.str());
  }
  pb.free_of_line.assign(ex.size(), {});
  for (size_t l = 0; l < ex.size(); ++l) {
    const auto at = std::lower_bound(free.begin(), free.end(), ex[l]);
    Index below = static_cast<Index>(at - free.begin());  // free bins below the line
    Index above = static_cast<Index>(free.end() - at);
    Index take_lo = std::min(below, nf / 2);
    Index take_hi = std::min(above, nf - take_lo);
    take_lo = std::min(below, nf - take_hi);
    std::vector<Index>& F = pb.free_of_line[l];
    for (Index i = 0; i < take_lo; ++i) F.push_back(*(at - 1 - i));
    for (Index i = 0; i < take_hi; ++i) F.push_back(*(at + i));
  }
}

// One period of record r: the line spectra W̄_e = V(k), their covariance from the free bins,
// Ĉ(k) = 1/n_f Σ_{j ∈ F(k)} V(j)V(j)ᴴ, the levels of experiment_statistics, and added to
// st.scatter the outputs' Σ_k |X(k)|² on the noise band (E|X(k)|² = N·σ² for white noise).
void one_period_statistics(size_t e, const TimeRecord& r, const Layout& L, const PeriodicBins& pb,
                           Index transient_periods, Eigen::FFT<double>& fft,
                           std::vector<Complex>& buf, PeriodicStats& st) {
  const Index N = pb.N, p = L.p(), nw = L.p() + L.m(), half = N / 2 + 1;
  const double scale = 2.0 / static_cast<double>(N);
  CMatrix V(half, nw);
  for (Index c = 0; c < nw; ++c) {
    fft.fwd(buf.data(), signal_column(r, L, c) + transient_periods * N, N);
    for (Index k = 0; k < half; ++k) V(k, c) = scale * buf[static_cast<size_t>(k)];
    if (c < p)
      for (Index k : pb.band) st.scatter(c) += std::norm(buf[static_cast<size_t>(k)]);
  }
  for (size_t l = 0; l < pb.excited.size(); ++l) {
    st.means[l][e] = V.row(pb.excited[l]).transpose();
    CMatrix C = CMatrix::Zero(nw, nw);
    for (Index j : pb.free_of_line[l]) {
      const CVector v = V.row(j).transpose();
      C += v * v.adjoint();
    }
    st.covs[l][e] = C / static_cast<double>(pb.free_of_line[l].size());
  }
  const double nl = static_cast<double>(pb.excited.size());
  for (Index i = 0; i < p; ++i) {
    double s2 = 0.0, q2 = 0.0;
    for (Index k : pb.excited) s2 += std::norm(V(k, i));
    for (Index k : pb.quiet) q2 += std::norm(V(k, i));
    st.sig_level(i, static_cast<Index>(e)) = std::sqrt(s2 / nl);
    st.noise_level(i, static_cast<Index>(e)) =
        pb.quiet.empty() ? 0.0 : std::sqrt(q2 / static_cast<double>(pb.quiet.size()));
  }
}

// Steady-state check on the outputs (header, "Steady state"): the change between the first two of
// the P periods after @p t dropped ones against the change between the last two, the largest
// ratio over the channels. P ≥ 3.
double settling_ratio(const TimeRecord& r, const Layout& L, Index N, Index t, Index P) {
  double worst = 0.0;
  for (Index c = 0; c < L.p(); ++c) {
    const double* x = signal_column(r, L, c) + t * N;
    double first = 0.0, last = 0.0;
    for (Index n = 0; n < N; ++n) {
      first += std::pow(x[N + n] - x[n], 2);
      last += std::pow(x[(P - 1) * N + n] - x[(P - 2) * N + n], 2);
    }
    if (first > 0.0) worst = std::max(worst, first / std::max(last, 1e-300 * first));
  }
  return worst;
}

// ρ_max of the header: above the 99.9 % point of an F(N, N) ratio for every N.
double settling_limit(Index N) {
  return std::max(2.0, std::exp(6.2 / std::sqrt(static_cast<double>(N))));
}

// The periods to drop (header, "Steady state"), with the warnings it gives.
Index settled_transient(const std::vector<TimeRecord>& experiments, const FrfOptions& options,
                        const Layout& L, Index N, std::vector<std::string>& warnings) {
  const Index given = options.transient_periods;
  const double limit = settling_limit(N);
  Index t = given;
  for (;;) {
    Index P = experiments.front().num_samples() / N - t;
    for (const TimeRecord& r : experiments) P = std::min(P, r.num_samples() / N - t);
    if (P < 3) break;
    double worst = 0.0;
    size_t worst_e = 0;
    for (size_t e = 0; e < experiments.size(); ++e) {
      const double rho = settling_ratio(experiments[e], L, N, t, P);
      if (rho > worst) worst = rho, worst_e = e;
    }
    if (worst <= limit) break;
    if (!options.settle || P == 3) {
      std::ostringstream os;
      os << rec_name(experiments, worst_e) << ": after " << t << " transient period(s) the first "
         << "two periods differ " << format_number(std::sqrt(worst), 3)
         << "× more (RMS) than the last two: the transient has not died out ("
         << (options.settle ? "record more periods" : "drop more transient periods") << ")";
      warnings.push_back(os.str());
      if (!options.settle) break;
    }
    if (!options.settle) break;
    ++t;
  }
  if (t > given) {
    std::ostringstream os;
    os << "the records were still settling after " << given << " transient period(s): " << t
       << " dropped (steady-state check, |Δ first two periods| ≤ "
       << format_number(std::sqrt(limit), 3) << "× |Δ last two|)";
    warnings.push_back(os.str());
  }
  return t;
}

// The FRF, its covariance and the noise figures from the statistics of all experiments
// (stack_line per line); est.fs_hz, est.level and est.warnings are set already.
void finish_periodic(const std::vector<TimeRecord>& experiments, const FrfOptions& options,
                     const Layout& L, const PeriodicBins& pb, const PeriodicStats& st,
                     FrfEstimate& est) {
  const Index N = pb.N, p = L.p(), m = L.m();
  const double f0 = L.fs / static_cast<double>(N);
  const std::vector<Index>&bins = pb.excited, &band = pb.band;
  const Index nl = static_cast<Index>(bins.size()), nb = static_cast<Index>(band.size());
  const Index periods = st.periods;
  Vector freq(nl);
  std::vector<CMatrix> G(static_cast<size_t>(nl)), cov(static_cast<size_t>(nl));
  std::vector<StackGroup> groups(static_cast<size_t>(m));
  for (StackGroup& g : groups) g.F = CMatrix::Ones(1, 1);
  for (Index l = 0; l < nl; ++l) {
    freq(l) = static_cast<double>(bins[static_cast<size_t>(l)]) * f0;
    // One column per experiment, experiments independent (F = 1).
    for (Index e = 0; e < m; ++e) {
      groups[static_cast<size_t>(e)].W = st.means[static_cast<size_t>(l)][static_cast<size_t>(e)];
      groups[static_cast<size_t>(e)].C = st.covs[static_cast<size_t>(l)][static_cast<size_t>(e)];
    }
    stack_line(groups, p, m, freq(l), G[static_cast<size_t>(l)], cov[static_cast<size_t>(l)]);
  }
  est.frf = FrfData(freq, std::move(G), L.inputs, L.outputs);
  est.frf.set_covariance(std::move(cov));
  est.periods = periods;
  // One period: Ĉ from n_f free bins has the degrees of freedom of n_f + 1 periods.
  est.radius_factor =
      confidence_radius_factor(periods == 1 ? options.free_lines + 1 : periods, options.level);
  est.noise_level = st.noise_level.cwiseQuotient(st.sig_level.cwiseMax(1e-300));
  // σ̂² = scatter / ((P−1)·N·n_b·n_e): E Σ_q |X_q − X̄|² = (P−1)·N·σ² per bin for white noise
  // (one period: Σ_k |X(k)|², E|X(k)|² = N·σ², so the factor P − 1 becomes 1).
  if (nb > 0) {
    const double denom = static_cast<double>(std::max<Index>(1, periods - 1)) *
                         static_cast<double>(N) * static_cast<double>(nb) *
                         static_cast<double>(experiments.size());
    est.output_noise_std = (st.scatter / denom).cwiseSqrt();
    est.noise_band_hz.resize(2);
    est.noise_band_hz << static_cast<double>(band.front()) * f0,
        static_cast<double>(band.back()) * f0;
  }
}

// The input kind of the records, and the FRF in displacement per force (to_displacement).
void finish_kinds(const Layout& L, FrfEstimate& est) {
  est.input_kind = L.input_kind;
  const bool all_disp = std::all_of(L.kinds.begin(), L.kinds.end(),
                                    [](OutputKind k) { return k == OutputKind::kDisplacement; });
  if (!all_disp) to_displacement(est, L.kinds);
}

}  // namespace

FrfEstimate estimate_frf(const std::vector<TimeRecord>& experiments, const FrfOptions& given) {
  given.validate();
  const Layout L = check_records(experiments, true);
  require_one_record_per_input(experiments, L);
  const Index N = experiments.front().period;
  const Index p = L.p(), m = L.m();
  // The periods to drop (header, "Steady state").
  std::vector<std::string> settle_warnings;
  FrfOptions options = given;
  options.transient_periods = settled_transient(experiments, given, L, N, settle_warnings);

  Eigen::FFT<double> fft;
  fft.SetFlag(Eigen::FFT<double>::HalfSpectrum);
  std::vector<Complex> buf(static_cast<size_t>(N / 2 + 1));

  PeriodicBins pb;
  pb.N = N;
  // Excited lines from the excitation of each record (excited_bins).
  pb.excited = excited_bins(experiments, options, N, fft, buf);
  const Index nl = static_cast<Index>(pb.excited.size());
  // Diagnostic bins: not excited, in [1, 2·k_max].
  pb.quiet = quiet_bins(pb.excited, N);

  // Output-noise band (header, "Output noise") and the pooled scatter per output,
  // Σ_e Σ_k Σ_q |X_{e,q}(k) − X̄_e(k)|² (in st.scatter, from record_spectra).
  pb.band = noise_band_bins(N, pb.excited);

  FrfEstimate est;
  est.fs_hz = L.fs;
  est.level = options.level;
  est.transient_periods = options.transient_periods;
  est.warnings = std::move(settle_warnings);
  PeriodicStats st(nl, p, m);

  for (size_t e = 0; e < experiments.size(); ++e) {
    const Index P = experiments[e].num_samples() / N - options.transient_periods;
    POISE_THROW_UNLESS(e == 0 || P == st.periods,
                       rec_name(experiments, e) + ": " + std::to_string(P) +
                           " period(s) after the transient, " + rec_name(experiments, 0) + " has " +
                           std::to_string(st.periods));
    st.periods = P;
  }
  // One period: the noise from the free lines next to each excited line (header, "One period").
  if (st.periods == 1) {
    free_line_neighbours(experiments, options, pb);
    est.variance_source = FrfVarianceSource::kFreeLines;
  }

  for (size_t e = 0; e < experiments.size(); ++e) {
    const TimeRecord& r = experiments[e];
    const Index P = st.periods;
    if (P == 1) {
      one_period_statistics(e, r, L, pb, options.transient_periods, fft, buf, st);
      continue;
    }
    const RecordSpectra rs =
        record_spectra(r, L, pb, P, options.transient_periods, fft, buf, st.scatter);
    experiment_statistics(e, rs, pb, P, p, st);
  }

  finish_periodic(experiments, options, L, pb, st, est);
  finish_kinds(L, est);
  return est;
}

namespace {

// The LPM's local model on the window of 2n+1 bins around k (shifted inside [1, kmax] at the band
// edges): regressors K (width × npar; the polynomial of each reference in @p refs first, R+1
// columns each, then the transient's), and for the signals @p W the estimate Θ and the
// residual E (header of estimate_frf_lpm, "Local model").
struct LocalFit {
  CMatrix K, Theta, E;
  bool full_rank = true;
};

LocalFit local_fit(const std::vector<const CVector*>& refs, const CMatrix& W, Index k, Index n,
                   Index R, Index kmax) {
  const Index width = 2 * n + 1, nref = static_cast<Index>(refs.size()) * (R + 1),
              npar = nref + R + 1;
  const Index start = std::clamp<Index>(k - n, 1, kmax - width + 1);
  LocalFit f;
  f.K.resize(width, npar);
  for (Index s = 0; s < width; ++s) {
    const double x = static_cast<double>(start + s - k) / static_cast<double>(n);
    double pw = 1.0;
    for (Index t = 0; t <= R; ++t) {
      for (size_t j = 0; j < refs.size(); ++j)
        f.K(s, static_cast<Index>(j) * (R + 1) + t) = pw * (*refs[j])(start + s);
      f.K(s, nref + t) = pw;
      pw *= x;
    }
  }
  Eigen::ColPivHouseholderQR<CMatrix> qr(f.K);
  f.full_rank = qr.rank() == npar;
  const CMatrix Wwin = W.middleRows(start, width);
  f.Theta = qr.solve(Wwin);
  f.E = Wwin - f.K * f.Theta;
  return f;
}

// The window mean of |R(k)|² over 2n+1 bins, per bin 1 … kmax (index k; 0 unused).
Vector window_power(const CVector& Rk, Index n, Index kmax) {
  const Index width = 2 * n + 1;
  Vector pw = Vector::Zero(kmax + 1);
  for (Index k = 1; k <= kmax; ++k) {
    const Index start = std::clamp<Index>(k - n, 1, kmax - width + 1);
    pw(k) = Rk.segment(start, width).cwiseAbs2().mean();
  }
  return pw;
}

// The references of every record (header of estimate_frf_lpm, "References"): the non-zero
// columns of r, at least one per record, m in all; refused naming the records and their counts.
std::vector<std::vector<Index>> lpm_references(const std::vector<TimeRecord>& ex, const Layout& L) {
  std::vector<std::vector<Index>> cols;
  Index total = 0;
  for (size_t e = 0; e < ex.size(); ++e) {
    cols.push_back(reference_columns(ex[e]));
    POISE_THROW_UNLESS(!cols.back().empty(),
                       rec_name(ex, e) +
                           ": r: the reference is zero (every column of r is zero; "
                           "the LPM needs at least one reference per record)");
    total += static_cast<Index>(cols.back().size());
  }
  if (total != L.m()) {
    std::ostringstream os;
    os << "experiments: the references (the non-zero columns of r) of the records must number "
       << "m = nu + nd = " << L.m() << " (one per input of [u; d]), got " << total << ":";
    for (size_t e = 0; e < ex.size(); ++e)
      os << (e ? ", " : " ") << rec_name(ex, e) << " " << cols[e].size();
    throw InvalidArgument(os.str());
  }
  return cols;
}

// The FRF and noise of one record's references, per line: its columns of the stack (StackGroup;
// C is Ĉ_V scaled by the first reference's variance factor [(KᴴK)⁻¹]_00 and F the factors
// relative to it, so that one reference is exactly the periodic estimator's F = 1).
bool record_line(const LocalFit& f, Index nref, Index R, Index q, StackGroup& g) {
  if (!f.full_rank) return false;
  const Index npar = f.K.cols(), nw = f.Theta.cols();
  // [(KᴴK)⁻¹]_{j0,l0}, the covariance factors of the g_{j0}.
  const CMatrix KhK = f.K.adjoint() * f.K;
  const CMatrix KhKinv = KhK.ldlt().solve(CMatrix::Identity(npar, npar));
  const double g00 = std::real(KhKinv(0, 0));
  const CMatrix Cv = (f.E.adjoint() * f.E).transpose() / static_cast<double>(q);
  g.W.resize(nw, nref);
  g.F.resize(nref, nref);
  for (Index j = 0; j < nref; ++j) {
    g.W.col(j) = f.Theta.row(j * (R + 1)).transpose();
    g.F(j, j) = std::real(KhKinv(j * (R + 1), j * (R + 1))) / g00;
    for (Index l = 0; l < j; ++l) {
      const Complex v =
          0.5 * (KhKinv(j * (R + 1), l * (R + 1)) + std::conj(KhKinv(l * (R + 1), j * (R + 1))));
      g.F(j, l) = v / g00;
      g.F(l, j) = std::conj(v) / g00;
    }
  }
  g.C = Cv * g00;
  return true;
}

// The window of the header ("Window"): n (given, or automatic from the largest reference
// count) and q for that count; q < 1 is refused naming n, R, the count and its record.
struct LpmWindow {
  Index n = 0, q = 0;
};

LpmWindow lpm_window(const std::vector<TimeRecord>& ex,
                     const std::vector<std::vector<Index>>& ref_cols, const LpmOptions& options) {
  size_t widest = 0;  // the record with the most references
  for (size_t e = 0; e < ref_cols.size(); ++e)
    if (ref_cols[e].size() > ref_cols[widest].size()) widest = e;
  const Index nr_max = static_cast<Index>(ref_cols[widest].size());
  const Index R = options.degree;
  LpmWindow w;
  w.n = options.half_width > 0 ? options.half_width : lpm_half_width(nr_max, R);
  w.q = 2 * w.n + 1 - (nr_max + 1) * (R + 1);
  POISE_THROW_UNLESS(
      w.q >= 1, "LpmOptions.half_width: n = " + std::to_string(w.n) +
                    " with degree R = " + std::to_string(R) + " and " + std::to_string(nr_max) +
                    " references in " + rec_name(ex, widest) +
                    " leaves q = 2n+1 − (references+1)(R+1) = " + std::to_string(w.q) +
                    " residual degrees of freedom, expected ≥ 1 (n ≥ " +
                    std::to_string(((nr_max + 1) * (R + 1) + 1) / 2) + ", or 0: automatic)");
  return w;
}

// Per record and reference column: the amplitude spectrum 2R(k)/N (bins 0 … N/2), its window
// power (window_power) and the largest of that.
struct ReferenceSpectra {
  std::vector<std::vector<CVector>> spectrum;
  std::vector<std::vector<Vector>> window_power;
  std::vector<std::vector<double>> peak;
};

ReferenceSpectra reference_spectra(const std::vector<TimeRecord>& ex,
                                   const std::vector<std::vector<Index>>& ref_cols, Index n,
                                   Index kmax, Eigen::FFT<double>& fft, std::vector<Complex>& buf) {
  const Index Ns = ex.front().num_samples();
  const double scale = 2.0 / static_cast<double>(Ns);
  ReferenceSpectra rs;
  rs.spectrum.resize(ex.size());
  rs.window_power.resize(ex.size());
  rs.peak.resize(ex.size());
  for (size_t e = 0; e < ex.size(); ++e) {
    for (Index c : ref_cols[e]) {
      const Vector rr = ex[e].r.col(c);
      fft.fwd(buf.data(), rr.data(), Ns);
      rs.spectrum[e].push_back(scale * Eigen::Map<CVector>(buf.data(), Ns / 2 + 1));
      rs.window_power[e].push_back(window_power(rs.spectrum[e].back(), n, kmax));
      rs.peak[e].push_back(rs.window_power[e].back().maxCoeff());
      POISE_THROW_UNLESS(rs.peak[e].back() > 0.0,
                         rec_name(ex, e) + ": r: reference column " + std::to_string(c + 1) +
                             " has no power between DC and Nyquist (a constant)");
    }
  }
  return rs;
}

// The lines of the band k_lo … k_hi where every reference of every record has power
// (LpmOptions::power_threshold), every step-th of them (raised to keep at most max_lines);
// refused naming the first record when there is none.
std::vector<Index> lpm_lines(const std::vector<TimeRecord>& ex, const ReferenceSpectra& rs,
                             const LpmOptions& options, Index k_lo, Index k_hi, double df) {
  const auto has_power = [&](Index k) {
    for (size_t e = 0; e < rs.spectrum.size(); ++e)
      for (size_t j = 0; j < rs.spectrum[e].size(); ++j)
        if (!(std::norm(rs.spectrum[e][j](k)) >= options.power_threshold * rs.peak[e][j]))
          return false;
    return true;
  };
  std::vector<Index> powered;
  for (Index k = k_lo; k <= k_hi; ++k)
    if (has_power(k)) powered.push_back(k);
  Index step = options.step;
  if (options.max_lines > 0)
    step = std::max<Index>(
        step, (static_cast<Index>(powered.size()) + options.max_lines - 1) / options.max_lines);
  std::vector<Index> bins;
  for (size_t i = 0; i < powered.size(); i += static_cast<size_t>(step)) bins.push_back(powered[i]);
  POISE_THROW_UNLESS(!bins.empty(), rec_name(ex, 0) + ": the references have no power in " +
                                        format_number(static_cast<double>(k_lo) * df) + " … " +
                                        format_number(static_cast<double>(k_hi) * df) +
                                        " Hz (LPM: no line to estimate)");
  return bins;
}

}  // namespace

std::vector<Index> reference_columns(const TimeRecord& record) {
  std::vector<Index> cols;
  for (Index c = 0; c < record.r.cols(); ++c)
    if ((record.r.col(c).array() != 0.0).any()) cols.push_back(c);
  return cols;
}

Index lpm_half_width(Index references, Index degree) {
  POISE_THROW_UNLESS(references >= 1,
                     "lpm_half_width: references: expected ≥ 1, got " + std::to_string(references));
  POISE_THROW_UNLESS(degree >= 0,
                     "lpm_half_width: degree: expected ≥ 0, got " + std::to_string(degree));
  // 2n + 1 − (n_r + 1)(R + 1) ≥ 6.
  const Index npar = (references + 1) * (degree + 1);
  return std::max<Index>(6, (npar + 6) / 2);
}

FrfEstimate estimate_frf_lpm(const std::vector<TimeRecord>& experiments,
                             const LpmOptions& options) {
  options.validate();
  const Layout L = check_records(experiments, false);
  const Index Ns = experiments.front().num_samples();
  for (size_t e = 0; e < experiments.size(); ++e)
    POISE_THROW_UNLESS(experiments[e].num_samples() == Ns,
                       rec_name(experiments, e) + ": " +
                           std::to_string(experiments[e].num_samples()) + " samples, " +
                           rec_name(experiments, 0) + " has " + std::to_string(Ns));
  const Index p = L.p(), m = L.m(), nw = p + m;
  // The references of every record (header, "References") and the window (header, "Window").
  const std::vector<std::vector<Index>> ref_cols = lpm_references(experiments, L);
  const LpmWindow win = lpm_window(experiments, ref_cols, options);
  const Index n = win.n, R = options.degree, width = 2 * n + 1, q = win.q;
  const double df = L.fs / static_cast<double>(Ns);
  const Index kmax_all = (Ns - 1) / 2;  // highest bin below Nyquist
  POISE_THROW_UNLESS(kmax_all >= width, rec_name(experiments, 0) +
                                            ": too short for the LPM window (" +
                                            std::to_string(Ns) + " samples)");
  Index k_lo = 1, k_hi = kmax_all;
  if (options.f_min_hz > 0.0)
    k_lo = std::max<Index>(1, static_cast<Index>(std::ceil(options.f_min_hz / df - 1e-9)));
  if (options.f_max_hz > 0.0)
    k_hi = std::min<Index>(kmax_all, static_cast<Index>(std::floor(options.f_max_hz / df + 1e-9)));
  POISE_THROW_UNLESS(k_hi >= k_lo, "LpmOptions: no DFT bin in the band");

  Eigen::FFT<double> fft;
  fft.SetFlag(Eigen::FFT<double>::HalfSpectrum);
  std::vector<Complex> buf(static_cast<size_t>(Ns / 2 + 1));
  const double scale = 2.0 / static_cast<double>(Ns);

  // The references' spectra and their window power; the lines where every reference has power,
  // every step-th of them.
  const ReferenceSpectra rs = reference_spectra(experiments, ref_cols, n, kmax_all, fft, buf);
  const std::vector<Index> bins = lpm_lines(experiments, rs, options, k_lo, k_hi, df);
  const Index nl = static_cast<Index>(bins.size());

  // The output-noise band [fs/4, fs/2): up to 512 bins evenly spread.
  std::vector<Index> band;
  {
    const Index b_lo = std::max<Index>(1, (Ns + 3) / 4), b_hi = kmax_all;
    const Index count = std::max<Index>(0, b_hi - b_lo + 1);
    const Index stride = std::max<Index>(1, (count + 511) / 512);
    for (Index k = b_lo; k <= b_hi; k += stride) band.push_back(k);
  }
  Vector noise_sum = Vector::Zero(p);
  double noise_count = 0.0;

  // Per line, the stack's columns of every record (record_line).
  std::vector<std::vector<StackGroup>> groups(static_cast<size_t>(nl),
                                              std::vector<StackGroup>(experiments.size()));
  std::vector<bool> usable(static_cast<size_t>(nl), true);

  for (size_t e = 0; e < experiments.size(); ++e) {
    const TimeRecord& r = experiments[e];
    const Index ne = static_cast<Index>(rs.spectrum[e].size());
    const Index qe = width - (ne + 1) * (R + 1);  // ≥ q
    std::vector<const CVector*> refs;
    for (const CVector& Rk : rs.spectrum[e]) refs.push_back(&Rk);
    CMatrix W(Ns / 2 + 1, nw);
    for (Index c = 0; c < nw; ++c) {
      fft.fwd(buf.data(), signal_column(r, L, c), Ns);
      W.col(c) = scale * Eigen::Map<CVector>(buf.data(), Ns / 2 + 1);
    }
    for (Index l = 0; l < nl; ++l) {
      const Index k = bins[static_cast<size_t>(l)];
      // Too few excited bins in the window to tell the references' polynomials from the
      // transient's (a sparse multisine at its band edge): the line is left out.
      if (!record_line(local_fit(refs, W, k, n, R, kmax_all), ne, R, qe,
                       groups[static_cast<size_t>(l)][e]))
        usable[static_cast<size_t>(l)] = false;
    }
    // Sensor noise: the residual variance of the outputs on the band (header), with the
    // references that have power there.
    for (Index k : band) {
      std::vector<const CVector*> live;
      for (size_t j = 0; j < refs.size(); ++j)
        if (rs.window_power[e][j](k) >= options.power_threshold * rs.peak[e][j])
          live.push_back(refs[j]);
      LocalFit f = local_fit(live, W, k, n, R, kmax_all);
      if (!f.full_rank) f = local_fit({}, W, k, n, R, kmax_all);
      const double dof = static_cast<double>(width - f.K.cols());
      for (Index i = 0; i < p; ++i) noise_sum(i) += f.E.col(i).squaredNorm() / dof;
      noise_count += 1.0;
    }
  }

  FrfEstimate est;
  est.fs_hz = L.fs;
  est.level = options.level;
  est.variance_source = FrfVarianceSource::kLocalPolynomial;
  std::vector<Index> keep;
  for (Index l = 0; l < nl; ++l)
    if (usable[static_cast<size_t>(l)]) keep.push_back(l);
  POISE_THROW_UNLESS(!keep.empty(), rec_name(experiments, 0) +
                                        ": the references' windows hold too few excited bins for "
                                        "the local models on every line (LPM regressors rank "
                                        "deficient; a wider half_width or a lower degree)");
  if (static_cast<Index>(keep.size()) < nl)
    est.warnings.push_back(
        "LPM: " + std::to_string(nl - static_cast<Index>(keep.size())) +
        " line(s) with power left out: their windows hold too few excited bins to separate the "
        "references' local models from the transient's");
  const Index nk = static_cast<Index>(keep.size());
  Vector freq(nk);
  std::vector<CMatrix> G(static_cast<size_t>(nk)), cov(static_cast<size_t>(nk));
  for (Index i = 0; i < nk; ++i) {
    const size_t l = static_cast<size_t>(keep[static_cast<size_t>(i)]);
    freq(i) = static_cast<double>(bins[l]) * df;
    stack_line(groups[l], p, m, freq(i), G[static_cast<size_t>(i)], cov[static_cast<size_t>(i)]);
    groups[l].clear();  // the stack's inputs are not needed any more
  }
  est.frf = FrfData(freq, std::move(G), L.inputs, L.outputs);
  est.frf.set_covariance(std::move(cov));
  est.periods = q + 1;
  est.radius_factor = confidence_radius_factor(q + 1, options.level);
  if (noise_count > 0.0) {
    // E|V|² = 4σ²/N for the 2/N amplitude spectrum of white noise.
    est.output_noise_std = (noise_sum / noise_count * (static_cast<double>(Ns) / 4.0)).cwiseSqrt();
    est.noise_band_hz.resize(2);
    est.noise_band_hz << static_cast<double>(band.front()) * df,
        static_cast<double>(band.back()) * df;
  }
  finish_kinds(L, est);
  return est;
}

const char* frf_variance_source_name(FrfVarianceSource source) {
  switch (source) {
    case FrfVarianceSource::kPeriods:
      return "periods";
    case FrfVarianceSource::kFreeLines:
      return "free_lines";
    case FrfVarianceSource::kLocalPolynomial:
      return "local_polynomial";
    case FrfVarianceSource::kGiven:
      return "given";
    case FrfVarianceSource::kNone:
      return "none";
  }
  return "none";
}

FrfVarianceSource parse_frf_variance_source(const std::string& word, const std::string& what) {
  for (FrfVarianceSource s :
       {FrfVarianceSource::kPeriods, FrfVarianceSource::kFreeLines,
        FrfVarianceSource::kLocalPolynomial, FrfVarianceSource::kGiven, FrfVarianceSource::kNone})
    if (word == frf_variance_source_name(s)) return s;
  throw InvalidArgument(
      what + ": expected periods, free_lines, local_polynomial, given or none, got '" + word + "'");
}

void to_displacement(FrfEstimate& est, const std::vector<OutputKind>& kinds) {
  FrfData& f = est.frf;
  const Index p = f.num_outputs(), m = f.num_inputs(), K = f.num_frequencies();
  POISE_THROW_UNLESS(static_cast<Index>(kinds.size()) == p,
                     "to_displacement: expected " + std::to_string(p) +
                         " output kinds (one per output), got " + std::to_string(kinds.size()));
  POISE_THROW_UNLESS(std::all_of(est.output_kinds.begin(), est.output_kinds.end(),
                                 [](OutputKind k) { return k == OutputKind::kDisplacement; }),
                     "to_displacement: the FRF is in displacement per force already (its outputs "
                     "were converted from their measured kinds)");
  std::vector<CMatrix> G = f.response();
  std::vector<CMatrix> C = f.covariance();
  for (Index k = 0; k < K; ++k) {
    const double w = 2.0 * M_PI * f.freq_hz()(k);
    CVector c(p);  // the factor of each output's row: 1, 1/(jω) or 1/(jω)²
    for (Index i = 0; i < p; ++i) {
      const OutputKind kind = kinds[static_cast<size_t>(i)];
      if (kind != OutputKind::kDisplacement)
        POISE_THROW_UNLESS(w > 0.0, "to_displacement: output " + std::to_string(i) + " is a " +
                                        output_kind_name(kind) +
                                        ": its line at 0 Hz cannot be divided by jω");
      c(i) = kind == OutputKind::kVelocity       ? 1.0 / Complex(0.0, w)
             : kind == OutputKind::kAcceleration ? Complex(-1.0 / (w * w), 0.0)
                                                 : Complex(1.0, 0.0);
    }
    G[static_cast<size_t>(k)] = c.asDiagonal() * G[static_cast<size_t>(k)];
    if (!C.empty()) {
      CVector s(p * m);  // over vec P̂: element (i, j) at i + p·j
      for (Index j = 0; j < m; ++j) s.segment(p * j, p) = c;
      CMatrix& Ck = C[static_cast<size_t>(k)];
      Ck = (s.asDiagonal() * Ck * s.conjugate().asDiagonal()).eval();
    }
  }
  FrfData out(f.freq_hz(), std::move(G), f.inputs(), f.outputs());
  if (!C.empty()) out.set_covariance(std::move(C));
  f = std::move(out);
  est.output_kinds = kinds;
}

}  // namespace poise
