// Closed-loop SIMO multisine experiments on the virtual stage (one per input of [u; d]).
#include "poise/lab/experiment.h"

#include <cmath>
#include <sstream>
#include <string>

#include "poise/core/error.h"
#include "poise/stage/simulate.h"
#include "poise/stage/stage.h"

namespace poise {

void ExperimentOptions::validate() const {
  POISE_THROW_UNLESS(transient_periods >= 0,
                     "ExperimentOptions.transient_periods: expected ≥ 0, got " +
                         std::to_string(transient_periods));
  POISE_THROW_UNLESS(periods >= 2,
                     "ExperimentOptions.periods: expected ≥ 2 (a variance needs two), got " +
                         std::to_string(periods));
  POISE_THROW_UNLESS(sensor_noise_m >= 0.0 && z_sensor_noise_m >= 0.0,
                     "ExperimentOptions: sensor noise levels must be ≥ 0");
}

std::vector<TimeRecord> run_identification_experiments(const Stage& stage,
                                                       const Multisine& excitation,
                                                       const ExperimentOptions& options) {
  options.validate();
  const Index m =
      stage.nu() + 1;  // [u; d]: the actuators and the identification actuator at the hood
  POISE_THROW_UNLESS(excitation.period > 0 && excitation.signal.size() == excitation.period,
                     "excitation: expected a designed multisine (signal of one period)");
  POISE_THROW_UNLESS(excitation.fs_hz == stage.config().fs_hz,
                     "excitation.fs_hz: " + std::to_string(excitation.fs_hz) +
                         " Hz differs from the stage's control.fs_hz " +
                         std::to_string(stage.config().fs_hz));
  POISE_THROW_UNLESS(options.input_scale.size() == 0 || options.input_scale.size() == m,
                     "ExperimentOptions.input_scale: expected " + std::to_string(m) +
                         " entries (one per input of [u; d]), got " +
                         std::to_string(options.input_scale.size()));
  std::vector<Index> inputs = options.inputs;
  if (inputs.empty())
    for (Index j = 0; j < m; ++j) inputs.push_back(j);
  for (Index j : inputs)
    POISE_THROW_UNLESS(j >= 0 && j < m, "ExperimentOptions.inputs: index " + std::to_string(j) +
                                            " outside [0, " + std::to_string(m) + ")");
  const Index N = excitation.period;
  const Index total = options.transient_periods + options.periods;
  std::vector<TimeRecord> out;
  for (Index j : inputs) {
    SimulationScenario sc;
    sc.num_samples = total * N;
    sc.seed = options.seed + static_cast<std::uint64_t>(j);
    sc.sensor_noise_m = options.sensor_noise_m;
    sc.z_sensor_noise_m = options.z_sensor_noise_m;
    const double scale = options.input_scale.size() ? options.input_scale(j) : 1.0;
    sc.excitation = scale * excitation.repeat(total);
    sc.excited_input = j;
    sc.period = N;
    sc.disturbance_at = options.position;
    sc.poi_at = options.position;
    TimeRecord rec = simulate_closed_loop(stage, sc);
    const Index keep = options.periods * N;
    rec.r = rec.r.bottomRows(keep).eval();
    rec.u = rec.u.bottomRows(keep).eval();
    rec.y = rec.y.bottomRows(keep).eval();
    if (rec.z.size()) rec.z = rec.z.bottomRows(keep).eval();
    if (rec.d.size()) rec.d = rec.d.bottomRows(keep).eval();
    rec.period = N;
    rec.excited = j;
    if (options.position)
      rec.position = std::array<double, 2>{options.position->x_m, options.position->y_m};
    out.push_back(std::move(rec));
  }
  return out;
}

void OperatingExperimentOptions::validate() const {
  POISE_THROW_UNLESS(
      std::isfinite(duration_s) && duration_s > 0,
      "operating experiment: duration_s must be > 0, got " + std::to_string(duration_s));
  const auto nonneg = [](const char* name, double v) {
    POISE_THROW_UNLESS(std::isfinite(v) && v >= 0, std::string("operating experiment: ") + name +
                                                       " must be ≥ 0, got " + std::to_string(v));
  };
  nonneg("random_walk_intensity", random_walk_intensity);
  nonneg("sensor_noise_m", sensor_noise_m);
  nonneg("z_sensor_noise_m", z_sensor_noise_m);
  nonneg("actuator_noise_n", actuator_noise_n);
  POISE_THROW_UNLESS(std::isfinite(constant_n), "operating experiment: constant_n must be finite");
}

TimeRecord run_operating_experiment(const Stage& stage, const OperatingExperimentOptions& o) {
  o.validate();
  SimulationScenario sc;
  const double n = std::round(o.duration_s * stage.config().fs_hz);
  POISE_THROW_UNLESS(n >= 2 && n <= 1e8, "operating experiment: duration_s gives " +
                                             std::to_string(n) + " samples (2 … 1e8)");
  sc.num_samples = static_cast<Index>(n);
  sc.seed = o.seed;
  sc.sensor_noise_m = o.sensor_noise_m;
  sc.z_sensor_noise_m = o.z_sensor_noise_m;
  sc.actuator_noise_n = o.actuator_noise_n;
  sc.disturbance.constant_n = o.constant_n;
  sc.disturbance.random_walk_intensity = o.random_walk_intensity;
  return simulate_closed_loop(stage, sc);
}

}  // namespace poise

namespace poise {

void ScanExperimentOptions::validate() const {
  POISE_THROW_UNLESS(std::isfinite(hood_force_n), "hood force: expected a finite force (N), got " +
                                                      std::to_string(hood_force_n));
  POISE_THROW_UNLESS(std::isfinite(sensor_noise_m) && sensor_noise_m >= 0.0,
                     "sensor noise: expected σ ≥ 0 (m), got " + std::to_string(sensor_noise_m));
}

TimeRecord run_scan_experiment(const Stage& stage, const ScanSpec& spec,
                               const ScanExperimentOptions& o) {
  o.validate();
  const ScanPath path(spec);
  path.check_on_plate(stage.config());
  SimulationScenario sc;
  sc.moving_point = path.sample(stage.config().fs_hz);
  sc.num_samples = sc.moving_point.rows();
  sc.seed = o.seed;
  sc.sensor_noise_m = o.sensor_noise_m;
  sc.disturbance.constant_n = o.hood_force_n;
  TimeRecord rec = simulate_closed_loop(stage, sc);
  rec.positions = sc.moving_point;
  rec.position.reset();
  return rec;
}

}  // namespace poise
