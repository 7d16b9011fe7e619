// Benchmarks of the linalg layer: CARE and DARE for n = 10, 20, 50, 100 with m = n/5 on random
// stabilizable problems. The generator is a 64-bit LCG so that bench/compare_linalg.py builds
// bit-identical matrices for scipy and Octave (issue target: ≥ 5× faster than scipy from Python
// for n ≤ 20, not slower than Octave/SLICOT at any n). BM_CareStandardNormal is the CARE of the
// Python wall-clock target at n = 20, m = 4 (bench/compare_care_python.py).
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>

#include "poise/linalg/riccati.h"

namespace {

// x ← 6364136223846793005 x + 1442695040888963407 (mod 2⁶⁴); value = 2·(x >> 11)/2⁵³ − 1.
class Lcg {
 public:
  explicit Lcg(std::uint64_t seed) : x_(seed) {}
  double next() {
    x_ = 6364136223846793005ULL * x_ + 1442695040888963407ULL;
    return 2.0 * static_cast<double>(x_ >> 11) / 9007199254740992.0 - 1.0;
  }
  poise::Matrix matrix(Eigen::Index rows, Eigen::Index cols) {
    poise::Matrix M(rows, cols);
    for (Eigen::Index i = 0; i < rows; ++i)  // row-major fill, as numpy's reshape
      for (Eigen::Index j = 0; j < cols; ++j) M(i, j) = next();
    return M;
  }

 private:
  std::uint64_t x_;
};

struct Problem {
  poise::Matrix A, B, Q, R;
};

// A uniform in [−1, 1) (spectral radius ≈ √(n/3)); discrete: A·1.2·√(3/n). B n×m, Q = CᵀC + I
// with C n×n, R = I.
Problem make_problem(int n, bool discrete) {
  const int m = n / 5;
  Lcg g(1000 + static_cast<std::uint64_t>(n));
  Problem p;
  p.A = g.matrix(n, n);
  if (discrete) p.A *= 1.2 * std::sqrt(3.0 / n);
  p.B = g.matrix(n, m);
  const poise::Matrix C = g.matrix(n, n);
  p.Q = C.transpose() * C + poise::Matrix::Identity(n, n);
  p.R = poise::Matrix::Identity(m, m);
  return p;
}

void BM_Care(benchmark::State& state) {
  const Problem p = make_problem(static_cast<int>(state.range(0)), false);
  for (auto _ : state) {
    auto r = poise::solve_care(p.A, p.B, p.Q, p.R);
    if (!r.ok()) state.SkipWithError(r.message.c_str());
    benchmark::DoNotOptimize(r.X.data());
  }
}
BENCHMARK(BM_Care)->Arg(10)->Arg(20)->Arg(50)->Arg(100)->Unit(benchmark::kMicrosecond);

// The kind of problem of the Python target (bench/compare_care_python.py, docs/benchmarks.md):
// A n×n and B n×(n/5) standard normal, Q = I, R = I. The normal deviates come from the LCG
// above by Box–Muller (the Python script draws its own from numpy's seeded generator).
Problem make_standard_normal_problem(int n) {
  const int m = n / 5;
  Lcg g(2000 + static_cast<std::uint64_t>(n));
  const auto normal = [&g](Eigen::Index rows, Eigen::Index cols) {
    poise::Matrix M(rows, cols);
    for (Eigen::Index k = 0; k < M.size(); ++k) {
      const double u1 = 0.5 * (g.next() + 1.0), u2 = 0.5 * (g.next() + 1.0);  // [0, 1)
      M.data()[k] = std::sqrt(-2.0 * std::log1p(-u1)) * std::cos(6.283185307179586 * u2);
    }
    return M;
  };
  Problem p;
  p.A = normal(n, n);
  p.B = normal(n, m);
  p.Q = poise::Matrix::Identity(n, n);
  p.R = poise::Matrix::Identity(m, m);
  return p;
}

// Second argument: 1 = the full RiccatiResult (solve_care's defaults), 0 = without the
// diagnostics, as solve_continuous_are (C++ and Python) solves it.
void BM_CareStandardNormal(benchmark::State& state) {
  const Problem p = make_standard_normal_problem(static_cast<int>(state.range(0)));
  poise::RiccatiOptions options;
  options.diagnostics = state.range(1) != 0;
  bool fast = true;
  for (auto _ : state) {
    auto r = poise::solve_care(p.A, p.B, p.Q, p.R, std::nullopt, std::nullopt, options);
    if (!r.ok()) state.SkipWithError(r.message.c_str());
    fast = fast && r.method == poise::RiccatiMethod::kSignFunction;
    benchmark::DoNotOptimize(r.X.data());
  }
  state.counters["sign_function"] = fast ? 1.0 : 0.0;  // 0: the QZ path ran
}
BENCHMARK(BM_CareStandardNormal)->Args({20, 1})->Args({20, 0})->Unit(benchmark::kMicrosecond);

void BM_Dare(benchmark::State& state) {
  const Problem p = make_problem(static_cast<int>(state.range(0)), true);
  for (auto _ : state) {
    auto r = poise::solve_dare(p.A, p.B, p.Q, p.R);
    if (!r.ok()) state.SkipWithError(r.message.c_str());
    benchmark::DoNotOptimize(r.X.data());
  }
}
BENCHMARK(BM_Dare)->Arg(10)->Arg(20)->Arg(50)->Arg(100)->Unit(benchmark::kMicrosecond);

}  // namespace
