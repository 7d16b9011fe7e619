/// @file
/// The main job on the built-in stage: experiments, FRF, P1 and P2, two observers, the
/// frequency- and time-domain validation, as plain data for files and the report.
#pragma once

#include <functional>
#include <string>

#include <nlohmann/json.hpp>

#include "poise/stage/stage_config.h"

namespace poise {

/// Settings of the demo; defaults reproduce docs/method.md.
struct DemoOptions {
  StageConfig stage = default_stage_config();
  // Identification.
  double f0_hz = 1.0;              ///< multisine resolution: period N = fs/f0
  double f_min_hz = 1.0, f_max_hz = 150.0;
  double excitation_rms_n = 1.0;   ///< RMS of the multisine at every input (N)
  Index transient_periods = 1;
  Index periods = 8;
  double sensor_noise_m = 1e-9;    ///< σ of every sensor (and the identification POI sensor)
  std::uint64_t seed = 1;
  // Observers.
  double q = 1.0;                  ///< disturbance random-walk intensity (N²/s)
  double q_s = 1e-8;               ///< actuator force noise intensity (N²·s)
  double r_min = 1e-26, r_max = 1e-18;  ///< sweep range of r (m²·s)
  Index r_points = 9;
  // Time domain.
  double disturbance_n = 1.0;      ///< amplitude of the constant and sinusoidal disturbances (N)
  double run_s = 1.0;              ///< length of each time-domain run (s)
  double transient_s = 0.2;        ///< left out of the metrics (s)
  double window_s = 0.01;          ///< MA/MSD window (s), an exposure time
  void validate() const;
  /// The quick preset (`poise demo --quick`, Python's run_demo(quick=True), the test suite's
  /// end-to-end run): 4 periods, 0.6 s runs, 5 points of the oracle's r sweep.
  void make_quick() {
    periods = 4;
    run_s = 0.6;
    r_points = 5;
  }
};

/// The outputs of the demo: summary (the documented keys, docs/formats.md) and data (arrays for
/// the report).
struct DemoOutput {
  nlohmann::json summary;
  nlohmann::json data;
};

/// Runs the demo. @p progress (optional) receives one line per step.
DemoOutput run_demo(const DemoOptions& options,
                    const std::function<void(const std::string&)>& progress = {});

}  // namespace poise
