/// @file
/// Identification experiments on the virtual stage: one closed-loop SIMO multisine experiment
/// per input of [u; d] (every actuator, and the identification actuator at the disturbance
/// location), as in section 5.1 of the paper (docs/method.md §3).
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "poise/core/time_record.h"
#include "poise/ident/multisine.h"
#include "poise/stage/scan.h"
#include "poise/stage/stage_config.h"

namespace poise {

class Stage;

/// Options of the simulated experiments.
struct ExperimentOptions {
  Index transient_periods = 2;     ///< periods simulated first and discarded
  Index periods = 10;              ///< P: periods kept in every record
  double sensor_noise_m = 1e-9;    ///< standard deviation of the white noise on y (m)
  double z_sensor_noise_m = 1e-9;  ///< standard deviation of the white noise on z (m)
  std::uint64_t seed = 1;          ///< experiment e uses seed + e
  /// Multiplier of the multisine per input of [u; d] (m entries; empty: 1 for all).
  Vector input_scale;
  /// The inputs of [u; d] to excite (0-based); empty: all, in order.
  std::vector<Index> inputs;
  /// Where the identification actuator (input d) and the identification POI sensor (z) sit;
  /// unset: the stage's geometry.disturbance and geometry.poi. Experiments at several positions
  /// identify a moving POI (poise/pipeline/scan.h); the records carry it (TimeRecord::position).
  std::optional<PlatePoint> position;
  /// Throws InvalidArgument for transient_periods < 0, periods < 2 or a negative noise level.
  void validate() const;
};

/// Runs one closed-loop experiment per selected input: transient_periods + periods periods of
/// @p excitation added at that input, the transient periods cut off. Each record has
/// period = N, excited = the input index, r = the excitation (scaled) over the kept periods,
/// and the stage's u, y, z, d with their channel labels.
std::vector<TimeRecord> run_identification_experiments(const Stage& stage,
                                                       const Multisine& excitation,
                                                       const ExperimentOptions& options = {});

/// Options of run_scan_experiment.
struct ScanExperimentOptions {
  double hood_force_n = 1.0;     ///< the constant hood force (N)
  double sensor_noise_m = 1e-9;  ///< standard deviation of the white noise on y (m)
  std::uint64_t seed = 1;        ///< the noise seed
  /// Throws InvalidArgument naming the option (a force that is not finite, σ < 0).
  void validate() const;
};

/// A moving record on the virtual stage: the closed loop with the POI and the hood force
/// moving together along @p path (sampled at the stage's fs, ScanPath::sample), z taken at the
/// POI and the constant hood force acting there at every sample (SimulationScenario::
/// moving_point); no excitation (period 0). The record carries the path in
/// TimeRecord::positions, so that it reads back as a moving record (docs/formats.md). Throws
/// InvalidArgument when the path leaves the plate.
TimeRecord run_scan_experiment(const Stage& stage, const ScanSpec& path,
                               const ScanExperimentOptions& options = {});

/// Options of run_operating_experiment.
struct OperatingExperimentOptions {
  double duration_s = 2.0;             ///< record length (s), > 0
  double random_walk_intensity = 1.0;  ///< q of the hood force's random walk (N²/s), ≥ 0
  double constant_n = 0.0;             ///< a constant hood force on top (N)
  double sensor_noise_m = 1e-9;        ///< standard deviation of the white noise on y (m)
  double z_sensor_noise_m = 1e-9;      ///< standard deviation of the white noise on z (m)
  double actuator_noise_n = 0.0;       ///< σ of white noise on each applied force (N)
  std::uint64_t seed = 1;              ///< the noise seed
  /// Throws InvalidArgument naming the option (a duration ≤ 0, a negative intensity or σ).
  void validate() const;
};

/// A record in operation on the virtual stage: the closed loop at rest, no excitation (period
/// 0, excited unset), the hood force a random walk of the given intensity (DisturbanceSignal),
/// white noise on y and z. The record of noise from the innovations (docs/method.md §7): its
/// disturbance and noise are known, so what ALS estimates from it can be checked.
TimeRecord run_operating_experiment(const Stage& stage, const OperatingExperimentOptions& options);

}  // namespace poise
