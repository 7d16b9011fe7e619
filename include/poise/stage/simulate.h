/// @file
/// Closed-loop simulation of the stage at the controller's sample rate.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "poise/core/time_record.h"
#include "poise/stage/stage.h"

namespace poise {

/// d(t) = amplitude_n · sin(2π freq_hz t + phase_rad).
struct Sinusoid {
  double amplitude_n = 0.0;  ///< amplitude (N)
  double freq_hz = 0.0;      ///< frequency (Hz)
  double phase_rad = 0.0;    ///< phase at t = 0 (rad)
};

/// A disturbance force at the hood, the sum of its components:
///   d(t_k) = constant_n + Σ sines + w(k),
/// with the random walk w(k+1) = w(k) + √(random_walk_intensity · Ts) · n(k), n ~ N(0, 1),
/// w(0) = 0: the sampled integral of white noise of intensity random_walk_intensity (N²/s).
struct DisturbanceSignal {
  double constant_n = 0.0;             ///< constant force (N)
  std::vector<Sinusoid> sines;         ///< sinusoidal components, summed
  double random_walk_intensity = 0.0;  ///< white-noise intensity of the random walk (N²/s), ≥ 0
};

/// One closed-loop experiment.
struct SimulationScenario {
  Index num_samples = 0;  ///< N > 0
  std::uint64_t seed =
      1;  ///< seeds the std::mt19937_64 of all noise (normal draws: Boost.Random, ziggurat)
  double sensor_noise_m = 1e-9;  ///< σ of white noise on each y (m)
  double actuator_noise_n =
      0.0;  ///< σ of white noise added to each applied force (not logged in u)
  double z_sensor_noise_m = 0.0;  ///< σ of the identification-only POI sensor (0: log the true z)
  DisturbanceSignal disturbance;  ///< at the hood
  /// Optional excitation, num_samples × 1, added at input excited_input (0-based index into
  /// [u; d]; index nu is the identification actuator at the hood). Empty: none.
  Matrix excitation;
  Index excited_input = -1;  ///< the input of [u; d] that excitation is added at
  Index period = 0;          ///< copied into the TimeRecord
  /// @var disturbance_at
  /// Where the hood force (and the identification actuator at input nu) acts, when not at
  /// config().disturbance: an identification experiment at another position.
  /// @var poi_at
  /// Where z is taken, when not at config().poi: an identification experiment at another
  /// position.
  std::optional<PlatePoint> disturbance_at, poi_at;
  /// A moving POI under a moving hood (scan.h): num_samples × 2, the point (x, y in m) of
  /// sample k. Both the force d(k) and z(k) are then taken at that point, from the mode shapes
  /// evaluated there with the element's shape functions. Empty: fixed points. Overrides
  /// disturbance_at and poi_at.
  Matrix moving_point;
};

/// Simulates the sampled closed loop of @p stage: plant modes discretized exactly (ZOH per
/// modal 2×2 block, O(n) per step), the discrete decoupled controller with reference r = 0
/// (e = −y_noisy), the optional one-sample computational delay, noise and the disturbance.
///
/// At sample k: y(k) = C x(k) + noise; u_c(k) = controller(−y(k)); the applied input over
/// [t_k, t_k+1) is u(k) = u_c(k) (or u_c(k−1) with the delay) + excitation on u; the plant sees
/// u(k) + actuator noise and d(k) = disturbance(t_k) + excitation on d. Initial state zero.
///
/// Returns a TimeRecord with fs_hz, period, excited (excited_input, or nullopt when there is
/// no excitation), r (the excitation, N×1, zeros when none), u (N×nu, the applied input, N),
/// y (N×ny, noisy sensors, m), z (N×1, POI, m, with z_sensor_noise_m), d (N×1, total hood force,
/// N) and channel labels. Bit-identical for equal stage and scenario.
/// Throws InvalidArgument for N ≤ 0, negative σ, an excitation of the wrong shape, an
/// excited_input out of range, or a point (fixed or moving) off the plate.
TimeRecord simulate_closed_loop(const Stage& stage, const SimulationScenario& scenario);

}  // namespace poise
