// Benchmarks of the core layer: frequency response by Hessenberg reduction against a dense
// complex LU per frequency (issue target: ≥ 10× for 60 states, 5 inputs, 8 outputs, 1000 lines).
#include <benchmark/benchmark.h>

#include <random>

#include "poise/core/frf.h"

namespace {

poise::StateSpace random_system(int n, int m, int p, unsigned seed) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> nd;
  poise::Matrix A(n, n), B(n, m), C(p, n), D(p, m);
  for (auto* M : {&A, &B, &C, &D})
    for (int j = 0; j < M->cols(); ++j)
      for (int i = 0; i < M->rows(); ++i) (*M)(i, j) = nd(gen);
  A -= poise::Matrix::Identity(n, n) * (A.operatorNorm() + 1.0);  // stable
  return poise::StateSpace(A, B, C, D);
}

void BM_FrequencyResponseHessenberg(benchmark::State& state) {
  const auto sys = random_system(60, 5, 8, 1);
  const poise::Vector f = poise::logspace_hz(0.1, 1000.0, 1000);
  for (auto _ : state) {
    auto frf = poise::frequency_response(sys, f);
    benchmark::DoNotOptimize(frf);
  }
  state.counters["freqs/s"] = benchmark::Counter(1000.0, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_FrequencyResponseHessenberg)->Unit(benchmark::kMillisecond);

void BM_FrequencyResponseDenseLU(benchmark::State& state) {
  const auto sys = random_system(60, 5, 8, 1);
  const poise::Vector f = poise::logspace_hz(0.1, 1000.0, 1000);
  const poise::CMatrix A = sys.A().cast<poise::Complex>();
  const poise::CMatrix B = sys.B().cast<poise::Complex>();
  const poise::CMatrix C = sys.C().cast<poise::Complex>();
  const poise::CMatrix D = sys.D().cast<poise::Complex>();
  const poise::CMatrix I = poise::CMatrix::Identity(60, 60);
  for (auto _ : state) {
    for (Eigen::Index k = 0; k < f.size(); ++k) {
      const poise::Complex s(0.0, 2.0 * M_PI * f(k));
      poise::CMatrix G = C * (s * I - A).partialPivLu().solve(B) + D;
      benchmark::DoNotOptimize(G);
    }
  }
  state.counters["freqs/s"] = benchmark::Counter(1000.0, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_FrequencyResponseDenseLU)->Unit(benchmark::kMillisecond);

}  // namespace
