// The observer step of the P2 observer of the default stage against the floating-point work
// it must do at the machine's measured FMA rate (target: within 2×), and `poise demo` end to end.
#include <benchmark/benchmark.h>
#include <immintrin.h>

#include <cstdlib>
#include <span>

#include "poise/ident/fit.h"
#include "poise/ident/frf_estimate.h"
#include "poise/ident/multisine.h"
#include "poise/io/demo.h"
#include "poise/lab/experiment.h"
#include "poise/observer/observer.h"
#include "poise/observer/scheduled.h"
#include "poise/pipeline/scan.h"
#include "poise/stage/stage.h"

namespace {

// The P2 observer of the default stage, identified as in the demo (built once).
const poise::ObserverDesign& p2_observer() {
  static const poise::ObserverDesign design = [] {
    const poise::Stage stage(poise::default_stage_config());
    poise::MultisineSpec ms;
    const auto excitation = poise::design_multisine(ms);
    poise::ExperimentOptions eo;
    eo.transient_periods = 1;
    eo.periods = 4;
    const auto frf =
        poise::estimate_frf(poise::run_identification_experiments(stage, excitation, eo));
    poise::FitOptions fo;
    fo.num_modes = 1;
    const auto p2 = poise::fit_modal(frf, fo);
    poise::ObserverTuning t;
    t.r = 1e-21;
    return poise::observer(p2.model, poise::DisturbanceModel::integrator(1), t,
                           1.0 / stage.config().fs_hz);
  }();
  return design;
}

// One step per iteration, each on the previous step's state (the recursion of a real-time
// observer) and on new inputs: a ring of 1024 samples of u(k−1) (±0.1 N) and y(k) (±1 µm),
// passed as a real-time loop passes its buffers (spans of plain arrays) or, for the Eigen
// overload, as columns of matrices. DoNotOptimize/ClobberMemory keep every step's result.
enum class StepInputs { kSpans, kEigen };
void step_benchmark(benchmark::State& state, poise::ObserverRealization realization,
                    StepInputs inputs = StepInputs::kSpans) {
  poise::ObserverRuntime rt(p2_observer(), realization);
  constexpr poise::Index kRing = 1024;
  const poise::Matrix U = 0.1 * poise::Matrix::Random(4, kRing);
  const poise::Matrix Y = 1e-6 * poise::Matrix::Random(4, kRing);
  const double* const u = U.data();
  const double* const y = Y.data();
  // The loop, with the call of sample k inlined from @p step_k.
  auto loop = [&](auto step_k) {
    poise::Index k = 0;
    for (auto _ : state) {
      step_k(k);
      benchmark::DoNotOptimize(rt.z_hat().data());
      benchmark::DoNotOptimize(rt.d_hat().data());
      benchmark::ClobberMemory();
      k = (k + 1) & (kRing - 1);
    }
  };
  if (inputs == StepInputs::kSpans)
    loop([&](poise::Index k) {
      rt.step(std::span<const double>(u + 4 * k, 4), std::span<const double>(y + 4 * k, 4));
    });
  else
    loop([&](poise::Index k) { rt.step(U.col(k), Y.col(k)); });
  state.counters["fma_per_step"] = static_cast<double>(rt.flops_per_step());
  state.counters["fma_realization"] = static_cast<double>(rt.realization_flops_per_step());
  state.counters["modal_cond"] = rt.modal_condition_number();
  state.counters["steps/s"] =
      benchmark::Counter(1.0, benchmark::Counter::kIsIterationInvariantRate);
}
// The default (modal) realization.
void BM_ObserverStepP2(benchmark::State& state) {
  step_benchmark(state, poise::ObserverRealization::kAuto);
}
BENCHMARK(BM_ObserverStepP2);
// The dense folded product, for comparison.
void BM_ObserverStepP2Dense(benchmark::State& state) {
  step_benchmark(state, poise::ObserverRealization::kDense);
}
BENCHMARK(BM_ObserverStepP2Dense);
// The Eigen overload (Eigen::Ref of matrix columns), default realization.
void BM_ObserverStepP2Eigen(benchmark::State& state) {
  step_benchmark(state, poise::ObserverRealization::kAuto, StepInputs::kEigen);
}
BENCHMARK(BM_ObserverStepP2Eigen);

// Peak double-precision FMA throughput of one core: kChains independent accumulators in the
// widest vector registers the build targets (AVX-512, AVX2 or scalar). The rate is the peak
// once the chains cover the FMA latency times the number of FMA pipes (8 on a 4-cycle,
// 2-pipe core); 8, 12 and 16 chains show the plateau (more would spill registers).
template <int kChains>
void BM_FmaRate(benchmark::State& state) {
  const long kIter = 1 << 14;
#if defined(__AVX512F__)
  using V = __m512d;
  constexpr int kLanes = 8;
  auto fma = [](V a, V b, V c) { return _mm512_fmadd_pd(a, b, c); };
  auto set = [](double x) { return _mm512_set1_pd(x); };
#elif defined(__FMA__)
  using V = __m256d;
  constexpr int kLanes = 4;
  auto fma = [](V a, V b, V c) { return _mm256_fmadd_pd(a, b, c); };
  auto set = [](double x) { return _mm256_set1_pd(x); };
#else
  using V = double;
  constexpr int kLanes = 1;
  auto fma = [](V a, V b, V c) { return a * b + c; };
  auto set = [](double x) { return x; };
#endif
  V acc[kChains];
  for (int i = 0; i < kChains; ++i) acc[i] = set(1.0 + i * 1e-3);
  const V a = set(0.999999), b = set(1e-7);
  for (auto _ : state) {
    for (long it = 0; it < kIter; ++it)
      for (int i = 0; i < kChains; ++i) acc[i] = fma(acc[i], a, b);
    for (int i = 0; i < kChains; ++i) benchmark::DoNotOptimize(acc[i]);
  }
  state.counters["fma/s"] = benchmark::Counter(double(kIter) * kChains * kLanes,
                                               benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK_TEMPLATE(BM_FmaRate, 8);
BENCHMARK_TEMPLATE(BM_FmaRate, 12);
BENCHMARK_TEMPLATE(BM_FmaRate, 16);

// The floor of a step whose state lies in memory between calls, as the runtime's does: one
// packet of state on the heap, reached through a pointer read from memory each step (as a step
// reads this->r_), one fused multiply–add per step, stored and reloaded by the next step: the
// store-to-load round trip plus the FMA latency.
void BM_StoreReloadFmaChain(benchmark::State& state) {
  double* buf = static_cast<double*>(std::aligned_alloc(64, 64));
  for (int i = 0; i < 8; ++i) buf[i] = 1.0;
  double* volatile where = buf;
#if defined(__AVX512F__)
  const __m512d a = _mm512_set1_pd(0.999999), b = _mm512_set1_pd(1e-7);
  for (auto _ : state) {
    double* x = where;
    _mm512_store_pd(x, _mm512_fmadd_pd(_mm512_load_pd(x), a, b));
    benchmark::ClobberMemory();
  }
#else
  for (auto _ : state) {
    double* x = where;
    x[0] = x[0] * 0.999999 + 1e-7;
    benchmark::ClobberMemory();
  }
#endif
  benchmark::DoNotOptimize(buf[0]);
  std::free(buf);
}
BENCHMARK(BM_StoreReloadFmaChain);

void BM_DemoEndToEnd(benchmark::State& state) {
  for (auto _ : state) {
    auto out = poise::run_demo(poise::DemoOptions{});
    benchmark::DoNotOptimize(out);
  }
}
BENCHMARK(BM_DemoEndToEnd)->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace

// The scheduled observer of `poise scan` (quick preset) against the fixed one at the path's
// centre, both stepping along the scan's positions at 0.25 m/s (target: at most 2×).
namespace {
const poise::ScanResult& quick_scan() {
  static const poise::ScanResult r = [] {
    poise::ScanOptions o;
    o.base.make_quick();
    return poise::run_scan(o);
  }();
  return r;
}

void BM_ObserverStepScanFixed(benchmark::State& state) {
  poise::ObserverRuntime rt(*quick_scan().fixed);
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(4, 0.01),
                        y = Eigen::VectorXd::Constant(4, 1e-9);
  const std::span<const double> us(u.data(), 4), ys(y.data(), 4);
  for (auto _ : state) {
    rt.step(us, ys);
    benchmark::DoNotOptimize(rt.z_hat().data());
  }
}
BENCHMARK(BM_ObserverStepScanFixed);

void BM_ObserverStepScanScheduled(benchmark::State& state) {
  const poise::ScanResult& scan = quick_scan();
  poise::ScheduledObserverRuntime rt(*scan.schedule);
  const Eigen::MatrixXd& pos = scan.positions;
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(4, 0.01),
                        y = Eigen::VectorXd::Constant(4, 1e-9);
  const std::span<const double> us(u.data(), 4), ys(y.data(), 4);
  rt.reset(pos(0, 0), pos(0, 1));
  Eigen::Index k = 0;
  for (auto _ : state) {
    rt.step(us, ys, pos(k, 0), pos(k, 1));
    benchmark::DoNotOptimize(rt.z_hat().data());
    if (++k == pos.rows()) k = 0;
  }
  state.counters["switches"] = static_cast<double>(rt.switches());
}
BENCHMARK(BM_ObserverStepScanScheduled);
}  // namespace
