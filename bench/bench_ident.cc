// Benchmarks of the identification layer:
//  - closed-loop FRF estimation from 10 periods × 10 000 samples of 5 inputs and 8 outputs
//    (5 SIMO experiments; compare with bench/compare_ident.py, numpy's rfft-based equivalent);
//  - the P2 fit (rank-3 rigid part + 1 mode) of the default stage's FRF (1–150 Hz, 5×5).
#include <benchmark/benchmark.h>

#include <random>

#include "poise/ident/experiment.h"
#include "poise/ident/fit.h"
#include "poise/ident/frf_estimate.h"
#include "poise/ident/multisine.h"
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

const poise::FrfEstimate& stage_frf() {
  static const poise::FrfEstimate est = [] {
    const poise::Stage stage(poise::default_stage_config());
    poise::MultisineSpec spec;
    const auto records = poise::run_identification_experiments(stage, poise::design_multisine(spec), {});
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
