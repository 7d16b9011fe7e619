// Benchmarks of the core layer: frequency response by Hessenberg reduction against a dense
// complex LU per frequency (issue target: ≥ 10× for 60 states, 5 inputs, 8 outputs, 1000 lines).
// Two dense baselines, both on the complex n×n matrix sI − A per frequency: Eigen's
// PartialPivLU and LAPACK zgesv (OpenBLAS); the target is read against the faster one. The
// baselines return the same FrfData as poise::frequency_response (one CMatrix per frequency),
// so that all three pay for the same result storage.
#include <benchmark/benchmark.h>

#include <complex>
#include <random>
#include <vector>

#include "poise/core/frf.h"

extern "C" void zgesv_(const int* n, const int* nrhs, std::complex<double>* a, const int* lda,
                       int* ipiv, std::complex<double>* b, const int* ldb, int* info);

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
  state.counters["freqs/s"] =
      benchmark::Counter(1000.0, benchmark::Counter::kIsIterationInvariantRate);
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
    std::vector<poise::CMatrix> resp;
    resp.reserve(static_cast<size_t>(f.size()));
    for (Eigen::Index k = 0; k < f.size(); ++k) {
      const poise::Complex s(0.0, 2.0 * M_PI * f(k));
      resp.push_back(C * (s * I - A).partialPivLu().solve(B) + D);
    }
    poise::FrfData frf(f, std::move(resp), sys.inputs(), sys.outputs());
    benchmark::DoNotOptimize(frf);
  }
  state.counters["freqs/s"] =
      benchmark::Counter(1000.0, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_FrequencyResponseDenseLU)->Unit(benchmark::kMillisecond);

void BM_FrequencyResponseDenseZgesv(benchmark::State& state) {
  const auto sys = random_system(60, 5, 8, 1);
  const poise::Vector f = poise::logspace_hz(0.1, 1000.0, 1000);
  const int n = 60, m = 5;
  const poise::CMatrix A = sys.A().cast<poise::Complex>();
  const poise::CMatrix B = sys.B().cast<poise::Complex>();
  const poise::CMatrix C = sys.C().cast<poise::Complex>();
  const poise::CMatrix D = sys.D().cast<poise::Complex>();
  poise::CMatrix M(n, n), X(n, m);
  std::vector<int> ipiv(n);
  for (auto _ : state) {
    std::vector<poise::CMatrix> resp;
    resp.reserve(static_cast<size_t>(f.size()));
    for (Eigen::Index k = 0; k < f.size(); ++k) {
      const poise::Complex s(0.0, 2.0 * M_PI * f(k));
      M = -A;
      M.diagonal().array() += s;
      X = B;
      int info = 0;
      zgesv_(&n, &m, M.data(), &n, ipiv.data(), X.data(), &n, &info);
      if (info != 0) state.SkipWithError("zgesv failed");
      resp.push_back(C * X + D);
    }
    poise::FrfData frf(f, std::move(resp), sys.inputs(), sys.outputs());
    benchmark::DoNotOptimize(frf);
  }
  state.counters["freqs/s"] =
      benchmark::Counter(1000.0, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_FrequencyResponseDenseZgesv)->Unit(benchmark::kMillisecond);

}  // namespace
