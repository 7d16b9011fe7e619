// Benchmarks of the stage layer (issue targets: building the default stage well under a
// second; closed-loop simulation of the default stage ≥ 1 M samples/s on one core, and ≥ 50×
// scipy.signal.dlsim on a state-space model of the same size, see bench/compare_stage.py).
#include <benchmark/benchmark.h>

#include <algorithm>

#include "poise/stage/scan.h"
#include "poise/stage/simulate.h"
#include "poise/stage/stage.h"

namespace {

void BM_StageBuildDefault(benchmark::State& state) {
  const poise::StageConfig config = poise::default_stage_config();
  for (auto _ : state) {
    poise::Stage stage(config);
    benchmark::DoNotOptimize(stage.modes_hz());
  }
}
BENCHMARK(BM_StageBuildDefault)->Unit(benchmark::kMillisecond);

void BM_StageSimulateClosedLoop(benchmark::State& state) {
  static const poise::Stage stage(poise::default_stage_config());
  poise::SimulationScenario sc;
  sc.num_samples = state.range(0);
  sc.sensor_noise_m = 1e-9;  // default: 4 normal draws per sample
  sc.disturbance.random_walk_intensity = 1e-2;
  for (auto _ : state) {
    auto rec = poise::simulate_closed_loop(stage, sc);
    benchmark::DoNotOptimize(rec.z.data());
  }
  state.counters["samples/s"] = benchmark::Counter(static_cast<double>(sc.num_samples),
                                                   benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_StageSimulateClosedLoop)->Arg(10000)->Arg(100000)->Unit(benchmark::kMillisecond);

void BM_StageSimulateNoiseFree(benchmark::State& state) {
  static const poise::Stage stage(poise::default_stage_config());
  poise::SimulationScenario sc;
  sc.num_samples = state.range(0);
  sc.sensor_noise_m = 0.0;
  sc.disturbance.constant_n = 1.0;
  for (auto _ : state) {
    auto rec = poise::simulate_closed_loop(stage, sc);
    benchmark::DoNotOptimize(rec.z.data());
  }
  state.counters["samples/s"] = benchmark::Counter(static_cast<double>(sc.num_samples),
                                                   benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_StageSimulateNoiseFree)->Arg(10000)->Arg(100000)->Unit(benchmark::kMillisecond);

// The scan of `poise scan`: the hood force and the POI moving along the default meander, the
// mode shapes evaluated at the moving point every sample (target: ≥ 1 M samples/s).
void BM_StageSimulateMovingScan(benchmark::State& state) {
  static const poise::Stage stage(poise::default_stage_config());
  static const Eigen::MatrixXd path =
      poise::ScanPath(poise::ScanSpec{}).sample(stage.config().fs_hz);
  poise::SimulationScenario sc;
  sc.num_samples = std::min<Eigen::Index>(state.range(0), path.rows());
  sc.sensor_noise_m = 1e-9;
  sc.disturbance.constant_n = 1.0;
  sc.moving_point = path.topRows(sc.num_samples);
  for (auto _ : state) {
    auto rec = poise::simulate_closed_loop(stage, sc);
    benchmark::DoNotOptimize(rec.z.data());
  }
  state.counters["samples/s"] = benchmark::Counter(static_cast<double>(sc.num_samples),
                                                   benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_StageSimulateMovingScan)->Arg(10000)->Arg(100000)->Unit(benchmark::kMillisecond);

}  // namespace
namespace {
// The floor under long records: allocating and first touching a record of the simulator's size
// (u, y: N×4; z, d, r: N×1) without simulating. Where the kernel's page faults are slow, this is
// most of BM_StageSimulate*/100000.
void BM_RecordFirstTouch(benchmark::State& state) {
  const poise::Index N = state.range(0);
  for (auto _ : state) {
    poise::Matrix u(N, 4), y(N, 4), z(N, 1), d(N, 1), r(N, 1);
    for (poise::Matrix* m : {&u, &y, &z, &d, &r}) {
      m->setZero();
      benchmark::DoNotOptimize(m->data());
    }
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_RecordFirstTouch)->Arg(10000)->Arg(100000)->Unit(benchmark::kMillisecond);
}  // namespace
