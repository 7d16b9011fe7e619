// Benchmarks of the identification layer:
//  - closed-loop FRF estimation from 10 periods × 10 000 samples of 5 inputs and 8 outputs
//    (5 SIMO experiments; compare with bench/compare_ident.py, numpy's rfft-based equivalent);
//  - the multi-reference LPM on one record of two shakers and 28 outputs (N = 8523, 8520, 8192);
//  - the P2 fit (rank-3 rigid part + 1 mode) of the default stage's FRF (1–150 Hz, 5×5);
//  - fits with k = 0 … 6 modes of the same FRF, and the whole model-order search
//    (select_model_order with the defaults: nested fits k = 0 … 7 and the stabilization rules);
//  - a 3-mode fit of a synthetic 5×4 FRF on 200 lines with covariance (synthetic_modal_frf).
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "poise/core/discretize.h"
#include "poise/ident/fit.h"
#include "poise/ident/frf_estimate.h"
#include "poise/ident/model_order.h"
#include "poise/ident/multisine.h"
#include "poise/ident/stabilization.h"
#include "poise/lab/experiment.h"
#include "poise/stage/stage.h"

namespace {

using poise::Index;
using poise::Matrix;

// Synthetic SIMO records: r a 150-line multisine, u = e_j r + noise (4 actuators + 1 hood),
// y/z = a fixed random mix of the inputs + noise (7 sensors + 1 POI).
std::vector<poise::TimeRecord> synthetic_records(Index N = 10000, Index P = 10) {
  poise::MultisineSpec spec;
  spec.fs_hz = 10000;
  const poise::Multisine ms = poise::design_multisine(spec);
  std::mt19937_64 gen(3);
  std::normal_distribution<double> nd;
  Matrix mix(8, 5);
  for (Index i = 0; i < mix.size(); ++i) mix.data()[i] = nd(gen);
  std::vector<poise::TimeRecord> out;
  for (Index e = 0; e < 5; ++e) {
    poise::TimeRecord r;
    r.fs_hz = 10000;
    r.period = N;
    r.excited = e;
    r.r = ms.repeat(P);
    Matrix w(N * P, 5);
    for (Index i = 0; i < w.size(); ++i) w.data()[i] = 1e-3 * nd(gen);
    w.col(e) += r.r.col(0);
    Matrix v = w * mix.transpose();
    for (Index i = 0; i < v.size(); ++i) v.data()[i] += 1e-3 * nd(gen);
    r.u = w.leftCols(4);
    r.d = w.rightCols(1);
    r.y = v.leftCols(7);
    r.z = v.rightCols(1);
    out.push_back(std::move(r));
  }
  return out;
}

void BM_IdentEstimateFrf_10x10000_5in_8out(benchmark::State& state) {
  const auto records = synthetic_records();
  for (auto _ : state) {
    auto est = poise::estimate_frf(records);
    benchmark::DoNotOptimize(est);
  }
}
BENCHMARK(BM_IdentEstimateFrf_10x10000_5in_8out)->Unit(benchmark::kMillisecond);

// The multi-reference LPM on a modal test's record: two white-noise shakers driven at once in
// one record of N samples (the DaISy steel subframe's size: N = 8523 at 1024 Hz), the measured
// forces u = mix·r + noise, 28 outputs a fixed random mix of the forces + noise; every bin of
// the band (N/2 lines). N = 8523 = 9·947 against 8520 and 8192: the FFT of a length with a large
// prime factor.
void BM_IdentEstimateFrfLpm_TwoReferences_28out(benchmark::State& state) {
  const Index N = state.range(0);
  std::mt19937_64 gen(5);
  std::normal_distribution<double> nd;
  poise::TimeRecord r;
  r.fs_hz = 1024;
  r.input_kind = poise::InputKind::kMeasured;
  r.r.resize(N, 2);
  for (Index i = 0; i < r.r.size(); ++i) r.r.data()[i] = nd(gen);
  Matrix mix(2, 2), out(28, 2);
  mix << 1.0, 0.3, -0.2, 1.0;
  for (Index i = 0; i < out.size(); ++i) out.data()[i] = nd(gen);
  r.u = r.r * mix.transpose();
  r.y = r.u * out.transpose();
  for (Index i = 0; i < r.u.size(); ++i) r.u.data()[i] += 1e-2 * nd(gen);
  for (Index i = 0; i < r.y.size(); ++i) r.y.data()[i] += 1e-2 * nd(gen);
  for (auto _ : state) {
    auto est = poise::estimate_frf_lpm({r});
    benchmark::DoNotOptimize(est);
  }
}
BENCHMARK(BM_IdentEstimateFrfLpm_TwoReferences_28out)
    ->Arg(8523)
    ->Arg(8520)
    ->Arg(8192)
    ->Unit(benchmark::kMillisecond);

const poise::FrfEstimate& stage_frf() {
  static const poise::FrfEstimate est = [] {
    const poise::Stage stage(poise::default_stage_config());
    poise::MultisineSpec spec;
    const auto records =
        poise::run_identification_experiments(stage, poise::design_multisine(spec), {});
    return poise::estimate_frf(records);
  }();
  return est;
}

// Arg: FitOptions::reweight_passes (10: the default; 0: the relative weight, one pass).
void BM_IdentFitP2_DefaultStage(benchmark::State& state) {
  const auto& est = stage_frf();
  poise::FitOptions opt;
  opt.num_modes = 1;
  opt.reweight_passes = static_cast<int>(state.range(0));
  double f = 0.0;
  int passes = 0;
  for (auto _ : state) {
    auto res = poise::fit_modal(est, opt);
    f = res.report.modes[0].freq_hz;
    passes = res.report.reweight_passes;
    benchmark::DoNotOptimize(res);
  }
  state.counters["mode_hz"] = f;
  state.counters["passes"] = passes;
}
BENCHMARK(BM_IdentFitP2_DefaultStage)->Arg(10)->Arg(0)->Unit(benchmark::kMillisecond);

void BM_IdentFitP1_DefaultStage(benchmark::State& state) {
  const auto& est = stage_frf();
  poise::FitOptions opt;
  opt.reweight_passes = static_cast<int>(state.range(0));
  for (auto _ : state) {
    auto res = poise::fit_rigid_compliance(est, opt);
    benchmark::DoNotOptimize(res);
  }
}
BENCHMARK(BM_IdentFitP1_DefaultStage)->Arg(10)->Arg(0)->Unit(benchmark::kMillisecond);

// Arg: k. The default options (rank from the data, model-error reweighting); k = 0 is P1.
void BM_IdentFitModes_DefaultStage(benchmark::State& state) {
  const auto& est = stage_frf();
  poise::FitOptions opt;
  opt.num_modes = state.range(0);
  int passes = 0;
  Index rank = 0;
  for (auto _ : state) {
    auto res =
        opt.num_modes == 0 ? poise::fit_rigid_compliance(est, opt) : poise::fit_modal(est, opt);
    passes = res.report.reweight_passes;
    rank = res.report.rigid_rank;
    benchmark::DoNotOptimize(res);
  }
  state.counters["passes"] = passes;
  state.counters["rank"] = static_cast<double>(rank);
}
BENCHMARK(BM_IdentFitModes_DefaultStage)->DenseRange(0, 6)->Unit(benchmark::kMillisecond);

// `poise fit --modes auto` (max_modes = 6) on the default stage's FRF.
void BM_IdentOrderSearch_DefaultStage(benchmark::State& state) {
  const auto& est = stage_frf();
  poise::OrderSearchOptions opt;
  Index chosen = -1;
  for (auto _ : state) {
    auto res = poise::select_model_order(est, opt);
    chosen = res.chosen_modes;
    benchmark::DoNotOptimize(res);
  }
  state.counters["chosen_modes"] = static_cast<double>(chosen);
}
BENCHMARK(BM_IdentOrderSearch_DefaultStage)->Unit(benchmark::kMillisecond)->Iterations(3);

// Portable random numbers: 53-bit uniforms from mt19937_64, normals by Box–Muller.
struct PortableRandom {
  std::mt19937_64 gen;
  double uniform() { return static_cast<double>(gen() >> 11) * 0x1.0p-53; }
  double normal() {
    const double u = uniform(), v = uniform();
    return std::sqrt(-2.0 * std::log(1.0 - u)) * std::cos(2.0 * M_PI * v);
  }
};

std::vector<poise::Channel> channels(const char* a, Index na, const char* b, Index nb) {
  auto x = poise::make_channels(a, na, a);
  const auto y = poise::make_channels(b, nb, b);
  x.insert(x.end(), y.begin(), y.end());
  return x;
}

// A synthetic 5×4 FRF (outputs y1..y4, z; inputs u1..u3, d) on the 200 lines 1.5, 3, …, 300 Hz
// of the ZOH discretization at 3 kHz of a modal model: two rigid-body modes (rank-2 M_inv), a
// compliance D and three flexible modes at 87, 163 and 241 Hz (ζ = 0.01, 0.015, 0.02), plus
// circular complex noise of σ_k = 3e-4 · ‖P(f_k)‖_F / √(p·m) per element (seeded), with σ_k² as its
// covariance. The same case is a unit test (src/ident/fit_test.cc,
// FitModal.FindsThreeModesOfASynthetic5x4Frf).
poise::FrfEstimate synthetic_modal_frf() {
  const Index p = 5, m = 4, K = 200;
  const double fs_hz = 3000.0;
  PortableRandom rng{std::mt19937_64(7)};
  Matrix Cr(p, 2), Br(m, 2);
  Cr << 1, -0.8, 1, 0.9, 1, 0.1, 1, -0.3, 1, 0.5;
  Br << 1, -1, 1, 1, 1, 0.3, 0.6, -0.8;
  const Matrix M =
      Cr * (poise::Vector(2) << 1.0 / 25.0, 1.0 / 4.0).finished().asDiagonal() * Br.transpose();
  Matrix D(p, m);
  for (Index i = 0; i < D.size(); ++i) D.data()[i] = -2e-9 * (1.0 + rng.uniform());
  const double f_mode[3] = {87.0, 163.0, 241.0}, zeta[3] = {0.01, 0.015, 0.02};
  std::vector<poise::FittedMode> modes(3);
  for (size_t i = 0; i < 3; ++i) {
    modes[i].freq_hz = f_mode[i];
    modes[i].damping = zeta[i];
    modes[i].c = poise::Vector(p);
    modes[i].b = poise::Vector(m);
    for (Index j = 0; j < p; ++j) modes[i].c(j) = 2.0 * rng.uniform() - 1.0;
    for (Index j = 0; j < m; ++j) modes[i].b(j) = 2.0 * rng.uniform() - 1.0;
  }
  const poise::Vector f = poise::Vector::LinSpaced(K, 1.5, 300.0);
  const poise::StandardPlant plant = poise::realize_modal_model(
      M, 2, D, modes, channels("u", 3, "d", 1), channels("y", 4, "z", 1));
  // The FRF between the sampled applied input and the sampled output: the ZOH discretization.
  const poise::FrfData exact =
      poise::frequency_response(poise::c2d(plant.system(), 1.0 / fs_hz), f);
  std::vector<poise::CMatrix> G, cov;
  for (Index k = 0; k < K; ++k) {
    poise::CMatrix g = exact.at(k);
    const double sigma = 3e-4 * g.norm() / std::sqrt(static_cast<double>(p * m));
    for (Index i = 0; i < g.size(); ++i)
      g.data()[i] += sigma / std::sqrt(2.0) * poise::Complex(rng.normal(), rng.normal());
    G.push_back(g);
    cov.push_back(poise::CMatrix::Identity(p * m, p * m) * (sigma * sigma));
  }
  poise::FrfEstimate est;
  est.frf = poise::FrfData(f, G, exact.inputs(), exact.outputs());
  est.frf.set_covariance(cov);
  est.periods = 10;
  est.radius_factor = poise::confidence_radius_factor(est.periods, est.level);
  est.fs_hz = fs_hz;  // the fit matches the ZOH discretization (FitOptions::sampled_zoh)
  return est;
}

// The default options with k = 3; counters: the fitted frequencies.
void BM_IdentFitModal3_Synthetic5x4(benchmark::State& state) {
  const poise::FrfEstimate est = synthetic_modal_frf();
  poise::FitOptions opt;
  opt.num_modes = 3;
  poise::FitReport rep;
  for (auto _ : state) {
    auto res = poise::fit_modal(est, opt);
    benchmark::DoNotOptimize(res);
    rep = std::move(res.report);
  }
  for (size_t i = 0; i < rep.modes.size(); ++i)
    state.counters["f" + std::to_string(i + 1)] = rep.modes[i].freq_hz;
  state.counters["passes"] = rep.reweight_passes;
  state.counters["rank"] = static_cast<double>(rep.rigid_rank);
}
BENCHMARK(BM_IdentFitModal3_Synthetic5x4)->Unit(benchmark::kMillisecond);

void BM_IdentDesignMultisine_10000(benchmark::State& state) {
  poise::MultisineSpec spec;
  spec.crest_iterations = static_cast<int>(state.range(0));
  for (auto _ : state) {
    auto ms = poise::design_multisine(spec);
    benchmark::DoNotOptimize(ms);
  }
}
BENCHMARK(BM_IdentDesignMultisine_10000)->Arg(0)->Arg(50)->Unit(benchmark::kMillisecond);

}  // namespace

namespace {

// A synthetic p×m FRF with @p nm flexible modes spread over [f_lo, f_hi] (one pair 3 % apart),
// ζ 0.5–1.2 %, rank-@p rank rigid part, a compliance D, on K lines of [f_1, f_K], continuous
// (fs = 0) or the ZOH discretization at fs; circular complex noise of 1e-3 of each element
// with that variance as the covariance. Inputs u1 … u_{m−1}, d1; outputs y1 … y_{p−1}, z1.
poise::FrfEstimate many_mode_frf(Index p, Index m, Index K, Index nm, double f1, double fK,
                                 double f_lo, double f_hi, Index rank, double fs_hz) {
  PortableRandom rng{std::mt19937_64(41)};
  Matrix Cr(p, rank), Br(m, rank);
  for (Index i = 0; i < Cr.size(); ++i) Cr.data()[i] = 2.0 * rng.uniform() - 1.0;
  for (Index i = 0; i < Br.size(); ++i) Br.data()[i] = 2.0 * rng.uniform() - 1.0;
  const Matrix M = Cr * Br.transpose() / 10.0;
  Matrix D(p, m);
  for (Index i = 0; i < D.size(); ++i) D.data()[i] = -1e-8 * (1.0 + rng.uniform());
  std::vector<poise::FittedMode> modes(static_cast<size_t>(nm));
  for (Index i = 0; i < nm; ++i) {
    auto& md = modes[static_cast<size_t>(i)];
    md.freq_hz = f_lo * std::pow(f_hi / f_lo, static_cast<double>(i) / static_cast<double>(nm - 1));
    if (i == nm / 2) md.freq_hz = modes[static_cast<size_t>(i - 1)].freq_hz * 1.03;
    md.damping = 0.005 + 0.007 * rng.uniform();
    md.c = poise::Vector(p);
    md.b = poise::Vector(m);
    for (Index j = 0; j < p; ++j) md.c(j) = 2.0 * rng.uniform() - 1.0;
    for (Index j = 0; j < m; ++j) md.b(j) = 2.0 * rng.uniform() - 1.0;
  }
  const poise::StandardPlant plant = poise::realize_modal_model(
      M, rank, D, modes, channels("u", m - 1, "d", 1), channels("y", p - 1, "z", 1));
  const poise::Vector f = poise::Vector::LinSpaced(K, f1, fK);
  const poise::FrfData exact = poise::frequency_response(
      fs_hz > 0.0 ? poise::c2d(plant.system(), 1.0 / fs_hz) : plant.system(), f);
  std::vector<poise::CMatrix> G, cov;
  for (Index k = 0; k < K; ++k) {
    poise::CMatrix g = exact.at(k);
    poise::CMatrix c = poise::CMatrix::Zero(p * m, p * m);
    for (Index i = 0; i < g.size(); ++i) {
      const double s = 1e-3 * std::abs(g.data()[i]);
      g.data()[i] += s / std::sqrt(2.0) * poise::Complex(rng.normal(), rng.normal());
      c(i, i) = s * s;
    }
    G.push_back(g);
    cov.push_back(c);
  }
  poise::FrfEstimate est;
  est.frf = poise::FrfData(f, G, exact.inputs(), exact.outputs());
  est.frf.set_covariance(cov);
  est.periods = 8;
  est.radius_factor = poise::confidence_radius_factor(est.periods, est.level);
  est.fs_hz = fs_hz;
  return est;
}

// The whole order search (`poise fit --modes auto`: diagram, rank, structured fit of every mode)
// on a 5×4 FRF of 1000 lines holding 20 modes (issue target ≤ 2 s).
void BM_IdentOrderSearch_Synthetic5x4_20Modes(benchmark::State& state) {
  static const poise::FrfEstimate est =
      many_mode_frf(5, 4, 1000, 20, 2.0, 1000.0, 40.0, 800.0, 2, 5000.0);
  Index chosen = -1;
  for (auto _ : state) {
    const auto res = poise::select_model_order(est);
    chosen = res.chosen_modes;
    benchmark::DoNotOptimize(res);
  }
  state.counters["chosen_modes"] = static_cast<double>(chosen);
}
BENCHMARK(BM_IdentOrderSearch_Synthetic5x4_20Modes)->Unit(benchmark::kMillisecond)->Iterations(2);

// A 7-mode fit of a 4×2 FRF of 1800 lines, continuous basis (`poise fit --modes 7 --continuous`:
// start values from the diagram; issue target ≤ 0.5 s).
void BM_IdentFitSevenModes_4x2_1800Lines(benchmark::State& state) {
  static const poise::FrfEstimate est =
      many_mode_frf(4, 2, 1800, 7, 5.0, 300.0, 40.0, 260.0, 1, 0.0);
  poise::OrderSearchOptions o;
  o.num_modes = 7;
  o.fit.sampled_zoh = false;
  for (auto _ : state) {
    const auto res = poise::select_model_order(est, o);
    benchmark::DoNotOptimize(res);
  }
}
BENCHMARK(BM_IdentFitSevenModes_4x2_1800Lines)->Unit(benchmark::kMillisecond)->Iterations(3);

// The stabilization diagram up to model order 80 of a 13×4 FRF of 4000 lines holding 20 modes
// (issue target ≤ 2 s).
void BM_IdentDiagram_13x4_4000Lines_Order80(benchmark::State& state) {
  static const poise::FrfEstimate est =
      many_mode_frf(13, 4, 4000, 20, 1.0, 1000.0, 40.0, 800.0, 3, 5000.0);
  poise::StabilizationOptions o;
  o.max_order = 80;
  std::size_t modes = 0;
  for (auto _ : state) {
    const auto sd = poise::stabilization_diagram(est, o);
    modes = sd.modes.size();
    benchmark::DoNotOptimize(sd);
  }
  state.counters["modes"] = static_cast<double>(modes);
}
BENCHMARK(BM_IdentDiagram_13x4_4000Lines_Order80)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
