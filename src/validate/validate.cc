#include "poise/validate/validate.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "poise/core/discretize.h"
#include "poise/core/error.h"

namespace poise {

LoopModel stage_loop(const Stage& stage) {
  LoopModel loop;
  loop.plant = stage.standard_plant();
  loop.controller = stage.controller();
  loop.computational_delay = stage.config().computational_delay;
  loop.ts = 1.0 / stage.config().fs_hz;
  loop.T = stage.rigid_body_T();
  return loop;
}

namespace {

// Everything the loop algebra needs at one frequency.
struct LoopAt {
  CMatrix P;  // sampled plant, (ny+nz)×(nu+nd)
  CMatrix K;  // controller incl. delay, nu×ny
  Complex zinv;
};

// The frequency responses of the loop pieces at the given frequencies.
struct LoopFrf {
  FrfData plant, controller;
  std::vector<FrfData> observers;
};

LoopFrf loop_frf(const LoopModel& loop, const std::vector<const ObserverDesign*>& observers,
                 const Vector& f, bool with_plant = true) {
  LoopFrf out;
  if (with_plant) out.plant = frequency_response(c2d(loop.plant.system(), loop.ts), f);
  out.controller = frequency_response(loop.controller, f);
  for (const ObserverDesign* o : observers) {
    POISE_THROW_UNLESS(o != nullptr && o->ok(), "observers: expected successful designs");
    POISE_THROW_UNLESS(std::abs(o->ts - loop.ts) <= 1e-12 * loop.ts,
                       "observers: expected designs at the loop's sample time " +
                           std::to_string(loop.ts) + " s, got " + std::to_string(o->ts) + " s");
    out.observers.push_back(frequency_response(discrete_observer_system(*o), f));
  }
  return out;
}

// d → [e_rb, e_obs..., dhat_obs...] at one frequency for the first disturbance and first z.
struct DisturbancePaths {
  Complex e_rb;
  std::vector<Complex> e_obs, dhat;
};

DisturbancePaths disturbance_paths(const CMatrix& P, const CMatrix& K, Complex zinv,
                                   const std::vector<CMatrix>& O, const Matrix& T, Index nu,
                                   Index ny, Index nz, bool delay) {
  const Index nd = P.cols() - nu;
  const CMatrix Kd = delay ? CMatrix(K * zinv) : K;
  const CMatrix Pyu = P.topLeftCorner(ny, nu), Pyd = P.topRightCorner(ny, nd);
  const CMatrix Pzu = P.bottomLeftCorner(nz, nu), Pzd = P.bottomRightCorner(nz, nd);
  const CMatrix Sy = (CMatrix::Identity(ny, ny) + Pyu * Kd).partialPivLu().solve(Pyd);  // y per d
  const CMatrix U = -Kd * Sy;
  const CMatrix Z = Pzu * U + Pzd;
  DisturbancePaths r;
  r.e_rb = (Z - T.cast<Complex>() * Sy)(0, 0);
  for (const CMatrix& o : O) {
    const CMatrix est = o.leftCols(nu) * (zinv * U) + o.rightCols(ny) * Sy;
    r.e_obs.push_back((Z - est.topRows(nz))(0, 0));
    r.dhat.push_back(est(nz, 0));
  }
  return r;
}

}  // namespace

ErrorResponse disturbance_error_response(const LoopModel& loop,
                                         const std::vector<const ObserverDesign*>& observers,
                                         const std::vector<std::string>& names,
                                         const Vector& freq_hz) {
  POISE_THROW_UNLESS(names.size() == observers.size(), "names: expected one name per observer");
  POISE_THROW_UNLESS(loop.plant.nd() > 0 && loop.plant.nz() > 0,
                     "loop: the plant needs a disturbance input and a performance output");
  const LoopFrf fr = loop_frf(loop, observers, freq_hz);
  const Index nu = loop.plant.nu(), ny = loop.plant.ny(), nz = loop.plant.nz();
  ErrorResponse out;
  out.freq_hz = freq_hz;
  out.names.push_back("rb");
  for (const auto& n : names) out.names.push_back(n);
  const Index nf = freq_hz.size(), no = static_cast<Index>(observers.size());
  out.d_to_ez.assign(static_cast<size_t>(no + 1), CVector(nf));
  out.d_to_dhat.assign(static_cast<size_t>(no + 1), CVector(nf));
  out.d_to_dhat[0].resize(0);
  for (Index k = 0; k < nf; ++k) {
    const Complex zinv = std::exp(Complex(0, -2 * M_PI * freq_hz(k) * loop.ts));
    std::vector<CMatrix> O;
    for (const auto& o : fr.observers) O.push_back(o.at(k));
    const auto paths = disturbance_paths(fr.plant.at(k), fr.controller.at(k), zinv, O, loop.T, nu,
                                         ny, nz, loop.computational_delay);
    out.d_to_ez[0](k) = paths.e_rb;
    for (Index i = 0; i < no; ++i) {
      out.d_to_ez[static_cast<size_t>(i + 1)](k) = paths.e_obs[static_cast<size_t>(i)];
      out.d_to_dhat[static_cast<size_t>(i + 1)](k) = paths.dhat[static_cast<size_t>(i)];
    }
  }
  return out;
}

ErrorResponse disturbance_error_response_measured(
    const FrfEstimate& measured, const LoopModel& loop,
    const std::vector<const ObserverDesign*>& observers, const std::vector<std::string>& names,
    Index draws, std::uint64_t seed) {
  POISE_THROW_UNLESS(names.size() == observers.size(), "names: expected one name per observer");
  const FrfData& frf = measured.frf;
  const Index nu = loop.plant.nu(), ny = loop.plant.ny(), nz = loop.plant.nz();
  const Index p = frf.num_outputs(), m = frf.num_inputs();
  POISE_THROW_UNLESS(p == ny + nz && m == nu + loop.plant.nd(),
                     "measured: expected an FRF of " + shape_string(ny + nz, m) +
                         " (outputs [y; z], inputs [u; d]), got " + shape_string(p, m));
  POISE_THROW_UNLESS(frf.has_covariance(), "measured: the FRF carries no covariance");
  POISE_THROW_UNLESS(draws >= 20, "draws: expected at least 20 Monte-Carlo draws");
  const Vector& f = frf.freq_hz();
  const LoopFrf fr = loop_frf(loop, observers, f, /*with_plant=*/false);
  const Index nf = f.size(), no = static_cast<Index>(observers.size());
  ErrorResponse out;
  out.freq_hz = f;
  out.names.push_back("rb");
  for (const auto& n : names) out.names.push_back(n);
  out.d_to_ez.assign(static_cast<size_t>(no + 1), CVector(nf));
  out.d_to_dhat.assign(static_cast<size_t>(no + 1), CVector(nf));
  out.d_to_dhat[0].resize(0);
  out.lower.assign(static_cast<size_t>(no + 1), Vector(nf));
  out.upper.assign(static_cast<size_t>(no + 1), Vector(nf));
  std::mt19937_64 gen(seed);
  std::normal_distribution<double> nd;
  std::vector<std::vector<double>> mags(static_cast<size_t>(no + 1),
                                        std::vector<double>(static_cast<size_t>(draws)));
  for (Index k = 0; k < nf; ++k) {
    const Complex zinv = std::exp(Complex(0, -2 * M_PI * f(k) * loop.ts));
    std::vector<CMatrix> O;
    for (const auto& o : fr.observers) O.push_back(o.at(k));
    const auto nominal = disturbance_paths(frf.at(k), fr.controller.at(k), zinv, O, loop.T, nu, ny,
                                           nz, loop.computational_delay);
    out.d_to_ez[0](k) = nominal.e_rb;
    for (Index i = 0; i < no; ++i) {
      out.d_to_ez[static_cast<size_t>(i + 1)](k) = nominal.e_obs[static_cast<size_t>(i)];
      out.d_to_dhat[static_cast<size_t>(i + 1)](k) = nominal.dhat[static_cast<size_t>(i)];
    }
    // Circular complex Gaussian draws of vec P̂ with covariance C = V Λ Vᴴ.
    Eigen::SelfAdjointEigenSolver<CMatrix> es(frf.covariance(k));
    const Vector lambda = es.eigenvalues().cwiseMax(0.0);
    const CMatrix S = es.eigenvectors() * lambda.cwiseSqrt().asDiagonal();
    for (Index t = 0; t < draws; ++t) {
      CVector w(p * m);
      for (Index i = 0; i < p * m; ++i) w(i) = Complex(nd(gen), nd(gen)) / std::sqrt(2.0);
      const CVector e = S * w;
      CMatrix Pk = frf.at(k);
      for (Index j = 0; j < m; ++j)
        for (Index i = 0; i < p; ++i) Pk(i, j) += e(i + p * j);
      const auto paths = disturbance_paths(Pk, fr.controller.at(k), zinv, O, loop.T, nu, ny, nz,
                                           loop.computational_delay);
      mags[0][static_cast<size_t>(t)] = std::abs(paths.e_rb);
      for (Index i = 0; i < no; ++i)
        mags[static_cast<size_t>(i + 1)][static_cast<size_t>(t)] =
            std::abs(paths.e_obs[static_cast<size_t>(i)]);
    }
    for (Index i = 0; i <= no; ++i) {
      auto& v = mags[static_cast<size_t>(i)];
      std::sort(v.begin(), v.end());
      const auto at = [&](double q) {
        return v[static_cast<size_t>(
            std::clamp<double>(std::round(q * (draws - 1)), 0, draws - 1))];
      };
      out.lower[static_cast<size_t>(i)](k) = at(0.025);
      out.upper[static_cast<size_t>(i)](k) = at(0.975);
    }
  }
  return out;
}

namespace {

// Σ_j |noise_j → e_ẑ|² at each frequency of f.
Vector noise_power(const LoopModel& loop, const ObserverDesign* obs, const Vector& f) {
  std::vector<const ObserverDesign*> list;
  if (obs) list.push_back(obs);
  const LoopFrf fr = loop_frf(loop, list, f);
  const Index nu = loop.plant.nu(), ny = loop.plant.ny(), nz = loop.plant.nz();
  Vector power(f.size());
  for (Index k = 0; k < f.size(); ++k) {
    const Complex zinv = std::exp(Complex(0, -2 * M_PI * f(k) * loop.ts));
    const CMatrix P = fr.plant.at(k);
    const CMatrix Kd =
        loop.computational_delay ? CMatrix(fr.controller.at(k) * zinv) : fr.controller.at(k);
    const CMatrix Pyu = P.topLeftCorner(ny, nu), Pzu = P.bottomLeftCorner(nz, nu);
    // u = −(I + Kd Pyu)⁻¹ Kd n;  y_meas = Pyu u + n;  z = Pzu u.
    const CMatrix Un = -(CMatrix::Identity(nu, nu) + Kd * Pyu).partialPivLu().solve(Kd);
    const CMatrix Ymeas = Pyu * Un + CMatrix::Identity(ny, ny);
    const CMatrix Z = Pzu * Un;
    CMatrix E;
    if (obs) {
      const CMatrix& o = fr.observers[0].at(k);
      E = Z - (o.leftCols(nu) * (zinv * Un) + o.rightCols(ny) * Ymeas).topRows(nz);
    } else {
      E = Z - loop.T.cast<Complex>() * Ymeas;
    }
    power(k) = E.row(0).squaredNorm();
  }
  return power;
}

double disturbance_power_at(const LoopModel& loop, const ObserverDesign* obs, const Vector& f,
                            Vector& out) {
  std::vector<const ObserverDesign*> list;
  std::vector<std::string> names;
  if (obs) {
    list.push_back(obs);
    names.push_back("observer");
  }
  const ErrorResponse r = disturbance_error_response(loop, list, names, f);
  out = r.d_to_ez.back().cwiseAbs2();
  return 0.0;
}

}  // namespace

double noise_error_rms(const LoopModel& loop, const ObserverDesign* observer, double sigma_m,
                       Index lines) {
  POISE_THROW_UNLESS(sigma_m >= 0, "sigma_m: expected ≥ 0");
  POISE_THROW_UNLESS(lines >= 100, "lines: expected at least 100");
  const double nyquist = 0.5 / loop.ts;
  Vector f(lines);
  for (Index i = 0; i < lines; ++i) f(i) = (i + 0.5) * nyquist / static_cast<double>(lines);
  const Vector pw = noise_power(loop, observer, f);
  // var = σ² · (2/fs) ∫₀^{fs/2} Σ|H|² df (midpoint rule).
  const double var = sigma_m * sigma_m * 2.0 * loop.ts * pw.sum() * (nyquist / lines);
  return std::sqrt(var);
}

double disturbance_error_rms(const LoopModel& loop, const ObserverDesign* observer, double q,
                             double f_min_hz, Index lines) {
  POISE_THROW_UNLESS(f_min_hz > 0, "f_min_hz: expected > 0");
  return disturbance_error_rms_band(loop, observer, q, f_min_hz, 0.5 / loop.ts * 0.999, lines);
}

double disturbance_error_rms_band(const LoopModel& loop, const ObserverDesign* observer, double q,
                                  double f_lo_hz, double f_hi_hz, Index lines) {
  POISE_THROW_UNLESS(q >= 0, "q: expected ≥ 0");
  POISE_THROW_UNLESS(f_lo_hz > 0, "f_lo_hz: expected > 0");
  POISE_THROW_UNLESS(lines >= 2, "lines: expected ≥ 2");
  POISE_THROW_UNLESS(f_hi_hz <= 0.5 / loop.ts, "f_hi_hz: expected at most fs/2");
  if (f_hi_hz <= f_lo_hz) return 0.0;
  const Vector f = logspace_hz(f_lo_hz, f_hi_hz, lines);
  Vector h2;
  disturbance_power_at(loop, observer, f, h2);
  // var = 2 q ∫ |H(f)|²/(2πf)² df (trapezoid on the log grid).
  double integral = 0;
  for (Index i = 0; i + 1 < f.size(); ++i) {
    const double g0 = h2(i) / std::pow(2 * M_PI * f(i), 2);
    const double g1 = h2(i + 1) / std::pow(2 * M_PI * f(i + 1), 2);
    integral += 0.5 * (g0 + g1) * (f(i + 1) - f(i));
  }
  return std::sqrt(2.0 * q * integral);
}

Tradeoff sweep_r(const LoopModel& loop, const StandardPlant& model,
                 const DisturbanceModel& disturbance, ObserverTuning tuning, const Vector& r_values,
                 double sigma_m, double q) {
  Tradeoff out;
  out.rb_noise_rms = noise_error_rms(loop, nullptr, sigma_m);
  out.rb_disturbance_rms = disturbance_error_rms(loop, nullptr, q);
  double best = std::numeric_limits<double>::infinity();
  Vector f1(1);
  f1 << 1.0;
  for (Index i = 0; i < r_values.size(); ++i) {
    TradeoffPoint pt;
    pt.r = r_values(i);
    tuning.r = pt.r;
    const ObserverDesign d = design_observer(model, disturbance, tuning, loop.ts);
    pt.ok = d.ok();
    if (pt.ok) {
      pt.noise_rms = noise_error_rms(loop, &d, sigma_m);
      pt.disturbance_rms = disturbance_error_rms(loop, &d, q);
      pt.total_rms = std::hypot(pt.noise_rms, pt.disturbance_rms);
      pt.gain_1hz = std::abs(disturbance_error_response(loop, {&d}, {"o"}, f1).d_to_ez[1](0));
      if (pt.total_rms < best) {
        best = pt.total_rms;
        out.recommended_r = pt.r;
      }
    }
    out.points.push_back(pt);
  }
  return out;
}

MovingStats moving_stats(const Vector& e, Index window) {
  POISE_THROW_UNLESS(window >= 1, "window: expected at least 1 sample");
  POISE_THROW_UNLESS(e.size() >= window, "window: longer than the signal");
  const Index n = e.size() - window + 1, w = window;
  MovingStats s{Vector(n), Vector(n)};
  // Running sums per block of w window starts, of the signal centred on the block's first
  // sample c: the sums then hold the local spread only (a drift across the record does not
  // enter), so MSD² = E[(e − c)²] − (E[e − c])² keeps its digits; O(N) with 2w sums a block.
  Vector c1(2 * w + 1), c2(2 * w + 1);
  for (Index k0 = 0; k0 < n; k0 += w) {
    const Index k1 = std::min(n, k0 + w), len = k1 - 1 + w - k0;  // samples the block needs
    const double c = e(k0);
    c1(0) = c2(0) = 0.0;
    for (Index i = 0; i < len; ++i) {
      const double v = e(k0 + i) - c;
      c1(i + 1) = c1(i) + v;
      c2(i + 1) = c2(i) + v * v;
    }
    for (Index k = k0; k < k1; ++k) {
      const Index j = k - k0;
      const double m1 = (c1(j + w) - c1(j)) / static_cast<double>(w);
      const double m2 = (c2(j + w) - c2(j)) / static_cast<double>(w);
      s.ma(k) = m1 + c;
      s.msd(k) = std::sqrt(std::max(0.0, m2 - m1 * m1));
    }
  }
  return s;
}

EstimateMetrics error_metrics(const Vector& ez, Index window) {
  POISE_THROW_UNLESS(ez.size() > 0 && window >= 1,
                     "error_metrics: expected a non-empty error and a window of at least 1");
  EstimateMetrics m;
  m.rms_ez = std::sqrt(ez.squaredNorm() / static_cast<double>(ez.size()));
  const MovingStats s = moving_stats(ez, std::min<Index>(window, ez.size()));
  m.max_abs_ma = s.ma.cwiseAbs().maxCoeff();
  m.max_msd = s.msd.maxCoeff();
  return m;
}

TimeDomainRun estimate_record(const TimeRecord& rec, const std::string& name, const Matrix& T,
                              const std::vector<const ObserverDesign*>& observers,
                              const std::vector<std::string>& names, Index transient, Index window,
                              bool keep_record) {
  POISE_THROW_UNLESS(names.size() == observers.size(), "names: expected one name per observer");
  const Index N = rec.num_samples();
  POISE_THROW_UNLESS(window >= 1 && transient >= 0 && transient + window <= N,
                     name + ": expected 0 ≤ transient, 1 ≤ window and transient + window ≤ " +
                         std::to_string(N) + " samples, got transient " +
                         std::to_string(transient) + " and window " + std::to_string(window));
  if (T.size())
    POISE_THROW_UNLESS(T.cols() == rec.y.cols() && T.rows() >= 1,
                       "T: expected nz × " + std::to_string(rec.y.cols()) + ", got " +
                           shape_string(T.rows(), T.cols()));
  TimeDomainRun run;
  run.name = name;
  run.transient = transient;
  run.window = window;
  if (keep_record)
    run.record = rec;
  else
    run.source = &rec;
  run.has_z = rec.z.cols() > 0;
  run.has_d = rec.d.cols() > 0;
  const Index keep = N - transient;
  const Vector z = run.has_z ? Vector(rec.z.col(0)) : Vector::Zero(N);
  const Vector d = run.has_d ? Vector(rec.d.col(0)) : Vector::Zero(N);
  const Vector d_keep = d.tail(keep);
  const double d_rms = std::sqrt(d_keep.squaredNorm() / keep);
  const auto metrics = [&](const Vector& z_hat) {
    return run.has_z ? error_metrics((z - z_hat).tail(keep), window) : EstimateMetrics{};
  };
  if (T.size()) {
    run.names.push_back("rb");
    run.z_hat.push_back((rec.y * T.transpose()).col(0));
    run.d_hat.push_back(Vector());
    run.metrics.push_back(metrics(run.z_hat.back()));
  }
  for (size_t i = 0; i < observers.size(); ++i) {
    const ObserverDesign& o = *observers[i];
    POISE_THROW_UNLESS(o.nu() == rec.u.cols() && o.ny() == rec.y.cols(),
                       name + ": observer " + names[i] + " expects " + std::to_string(o.nu()) +
                           " inputs u and " + std::to_string(o.ny()) +
                           " sensors y, the record has " + std::to_string(rec.u.cols()) + " and " +
                           std::to_string(rec.y.cols()));
    ObserverRuntime rt(o);
    const Matrix est = rt.run(rec.u, rec.y);
    run.names.push_back(names[i]);
    // An observer of a model without z estimates d only: no ẑ, no e_ẑ metrics (NaN).
    const bool has_z_hat = o.nz() > 0;
    run.z_hat.push_back(has_z_hat ? Vector(est.col(0)) : Vector());
    run.d_hat.push_back(o.nd() > 0 ? Vector(est.col(o.nz())) : Vector());
    EstimateMetrics m = has_z_hat ? metrics(est.col(0)) : EstimateMetrics{};
    if (!has_z_hat) m.rms_ez = m.max_abs_ma = m.max_msd = std::numeric_limits<double>::quiet_NaN();
    if (run.has_d && o.nd() > 0) {
      const Vector dd = (est.col(o.nz()) - d).tail(keep);
      m.d_rel_error = d_rms > 0 ? std::sqrt(dd.squaredNorm() / keep) / d_rms
                                : std::numeric_limits<double>::quiet_NaN();
    }
    run.metrics.push_back(m);
  }
  return run;
}

TimeDomainRun run_time_domain(const Stage& stage, const SimulationScenario& scenario,
                              const std::string& name,
                              const std::vector<const ObserverDesign*>& observers,
                              const std::vector<std::string>& names, Index transient,
                              Index window) {
  POISE_THROW_UNLESS(transient >= 0 && transient + window <= scenario.num_samples,
                     "transient: expected 0 ≤ transient and transient + window ≤ num_samples");
  return estimate_record(simulate_closed_loop(stage, scenario), name, stage.rigid_body_T(),
                         observers, names, transient, window);
}

Matrix rigid_body_map(const StandardPlant& model) {
  POISE_THROW_UNLESS(!model.system().is_discrete(), "model: expected a continuous model");
  const double f = 1e-3;
  const FrfData g = frequency_response(model.system(), Vector::Constant(1, f));
  const double w2 = std::pow(2 * M_PI * f, 2);
  // s² P(s) at s = jω is −ω² P(jω); the rigid part is real there.
  const Matrix M = (-w2 * g.at(0)).real();
  const Index nu = model.nu(), ny = model.ny(), nz = model.nz();
  const Matrix My = M.topLeftCorner(ny, nu), Mz = M.block(ny, 0, nz, nu);
  POISE_THROW_UNLESS(nu > 0 && ny > 0 && nz > 0 && My.norm() > 0,
                     "model: no rigid-body response from u to y (lim s² P_yu(s) = 0), so there "
                     "is no rigid-body map");
  // The threshold before compute(): the decomposition's rank-revealing part is built for it.
  Eigen::CompleteOrthogonalDecomposition<Matrix> cod;
  cod.setThreshold(1e-9);
  cod.compute(My);
  return Mz * cod.pseudoInverse();
}

namespace {

// The periodic FRF from the excited d to e_ẑ of every estimator of @p run.
FrfEstimate error_frf(const TimeDomainRun& run, Index transient_periods, double level) {
  const TimeRecord& rec = run.data();
  const std::string& n = run.name;
  POISE_THROW_UNLESS(rec.period > 0, n + ": expected a periodic record (period > 0)");
  POISE_THROW_UNLESS(run.has_z, n + ": the record has no z, so e_ẑ = z − ẑ is unknown");
  POISE_THROW_UNLESS(run.has_d, n + ": the record has no d (the disturbance force)");
  POISE_THROW_UNLESS(rec.excited && *rec.excited >= rec.u.cols(),
                     n + ": expected an experiment that excites a disturbance input d");
  // One SISO-in, multi-output record: input d (the excited one), outputs e_ẑ per estimator.
  TimeRecord e;
  e.fs_hz = rec.fs_hz;
  e.period = rec.period;
  e.excited = 0;
  e.r = rec.r;
  const Index di = *rec.excited - rec.u.cols();
  // The estimator wants at least one u: the disturbance force takes that place here.
  e.u = rec.d.col(di);
  e.u_channels = {{"d", "u"}};
  e.y.resize(rec.num_samples(), static_cast<Index>(run.names.size()));
  for (size_t i = 0; i < run.names.size(); ++i) {
    POISE_THROW_UNLESS(run.z_hat[i].size() == rec.num_samples(),
                       run.name + ": estimator " + run.names[i] + " has no ẑ (a model without z)");
    e.y.col(static_cast<Index>(i)) = rec.z.col(0) - run.z_hat[i];
    e.y_channels.push_back({"e_" + run.names[i], "y"});
  }
  FrfOptions fo;
  fo.transient_periods = transient_periods;
  fo.level = level;
  return estimate_frf({e}, fo);
}

}  // namespace

ErrorResponse disturbance_error_response_recorded(const TimeDomainRun& run, Index transient_periods,
                                                  double level) {
  const FrfEstimate est = error_frf(run, transient_periods, level);
  ErrorResponse out;
  out.freq_hz = est.frf.freq_hz();
  out.names = run.names;
  for (size_t i = 0; i < run.names.size(); ++i) {
    const CVector g = est.frf.element(static_cast<Index>(i), 0);
    Vector lo(g.size()), hi(g.size());
    for (Index k = 0; k < g.size(); ++k) {
      const double b = est.bound(k)(static_cast<Index>(i), 0);
      lo(k) = std::max(0.0, std::abs(g(k)) - b);
      hi(k) = std::abs(g(k)) + b;
    }
    out.d_to_ez.push_back(g);
    out.d_to_dhat.push_back(CVector());
    out.lower.push_back(lo);
    out.upper.push_back(hi);
  }
  return out;
}

Vector period_scatter_rms(const TimeDomainRun& run, Index transient_periods) {
  const TimeRecord& rec = run.data();
  const std::string& n = run.name;
  POISE_THROW_UNLESS(rec.period > 0, n + ": expected a periodic record (period > 0)");
  POISE_THROW_UNLESS(run.has_z, n + ": the record has no z, so e_ẑ = z − ẑ is unknown");
  const Index T = rec.period, N = rec.num_samples();
  const Index skip = std::max(transient_periods, (run.transient + T - 1) / T);
  const Index P = N / T - skip;
  POISE_THROW_UNLESS(P >= 2, n + ": " + std::to_string(N / T) + " periods, of which " +
                                 std::to_string(skip) + " are transient: the scatter needs 2 more");
  Vector out(static_cast<Index>(run.names.size()));
  for (size_t i = 0; i < run.names.size(); ++i) {
    POISE_THROW_UNLESS(run.z_hat[i].size() == rec.num_samples(),
                       n + ": estimator " + run.names[i] + " has no ẑ (a model without z)");
    const Vector e = rec.z.col(0) - run.z_hat[i];
    // e_p(k) for p = skip … skip + P − 1 as the columns of a T × P map.
    const Eigen::Map<const Matrix> E(e.data() + skip * T, T, P);
    const Vector mean = E.rowwise().mean();
    const double ss = (E.colwise() - mean).squaredNorm();
    out(static_cast<Index>(i)) = std::sqrt(ss / (static_cast<double>(P - 1) * double(T)));
  }
  return out;
}

MeasuredErrorBudget measured_error_budget(const TimeDomainRun& run, double q,
                                          Index transient_periods) {
  POISE_THROW_UNLESS(std::isfinite(q) && q >= 0, "q: expected ≥ 0");
  const FrfEstimate est = error_frf(run, transient_periods, 0.95);
  MeasuredErrorBudget out;
  out.names = run.names;
  out.scatter_rms = period_scatter_rms(run, transient_periods);
  const Vector f = est.frf.freq_hz();
  const Index L = f.size();
  POISE_THROW_UNLESS(L >= 2, run.name + ": expected at least 2 excited lines");
  out.f_min_hz = f(0);
  out.f_max_hz = f(L - 1);
  out.disturbance_rms.resize(static_cast<Index>(run.names.size()));
  for (size_t i = 0; i < run.names.size(); ++i) {
    const Index ii = static_cast<Index>(i);
    const CVector g = est.frf.element(ii, 0);
    Vector h(L);  // (|Ĥ|² − σ̂²)₊ / ω²
    for (Index k = 0; k < L; ++k) {
      const double s = est.radius_factor > 0 ? est.bound(k)(ii, 0) / est.radius_factor : 0.0;
      const double w = 2.0 * M_PI * f(k);
      h(k) = std::max(0.0, std::norm(g(k)) - s * s) / (w * w);
    }
    double integral = 0.0;
    for (Index k = 0; k + 1 < L; ++k) integral += 0.5 * (h(k) + h(k + 1)) * (f(k + 1) - f(k));
    out.disturbance_rms(ii) = std::sqrt(2.0 * q * integral);
  }
  return out;
}

}  // namespace poise
