/// @file
/// The main job on the built-in stage (`poise demo`): the identification experiments, the
/// measured-data chain on their records (run_auto), the oracle's r sweep for comparison, the
/// frequency- and time-domain validation and the inferential-control study, as typed results.
/// The files (summary.json, data.json, the report) are written from a DemoResult by io
/// (poise/io/demo.h).
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "poise/core/frf.h"
#include "poise/ident/multisine.h"
#include "poise/pipeline/auto.h"
#include "poise/pipeline/inferential_study.h"
#include "poise/stage/stage.h"
#include "poise/stage/stage_config.h"
#include "poise/validate/validate.h"

namespace poise {

/// Settings of the demo; defaults reproduce docs/method.md.
struct DemoOptions {
  StageConfig stage = default_stage_config();  ///< the simulated stage and its controller
  // Identification.
  double f0_hz = 1.0;  ///< multisine resolution: period N = fs/f0
  /// Lowest excited line of the multisine (Hz).
  double f_min_hz = 1.0, f_max_hz = 150.0;  ///< highest excited line of the multisine (Hz)
  double excitation_rms_n = 1.0;            ///< RMS of the multisine at every input (N)
  Index transient_periods = 1;   ///< periods simulated and dropped before the recorded ones
  Index periods = 8;             ///< P: periods recorded per experiment (≥ 2)
  double sensor_noise_m = 1e-9;  ///< σ of every sensor (and the identification POI sensor)
  std::uint64_t seed = 1;        ///< random phases and noise (time domain: + 100, study: + 200)
  // Observers.
  double q = 1.0;     ///< disturbance random-walk intensity (N²/s)
  double q_s = 1e-8;  ///< actuator force noise intensity (N²·s)
  /// Smallest r of the oracle's sweep (m²·s).
  double r_min = 1e-26, r_max = 1e-18;  ///< largest r of the oracle's sweep (m²·s)
  Index r_points = 9;                   ///< log-spaced r of the oracle's sweep (≥ 2)
  // Time domain.
  double disturbance_n = 1.0;  ///< amplitude of the constant and sinusoidal disturbances (N)
  double run_s = 1.0;          ///< length of each time-domain run (s)
  double transient_s = 0.2;    ///< left out of the metrics (s)
  double window_s = 0.01;      ///< MA/MSD window (s), an exposure time
  /// Throws InvalidArgument naming the setting (its TOML key).
  void validate() const;
  /// The quick preset (`poise demo --quick`, Python's run_demo(quick=True), the test suite's
  /// end-to-end run): 4 periods, 0.6 s runs, 5 points of the oracle's r sweep.
  void make_quick() {
    periods = 4;
    run_s = 0.6;
    r_points = 5;
  }
};

/// Everything the demo computed.
struct DemoResult {
  DemoOptions options;                 ///< the settings it ran with
  std::shared_ptr<const Stage> stage;  ///< the stage built from options.stage
  Multisine excitation;                ///< the multisine of the identification experiments
  std::vector<NamedRecord> records;    ///< the identification experiments, named u1.., d1
  AutoResult automatic;                ///< the measured-data chain on the records
  DisturbanceModel disturbance_model;  ///< the oracle's: a random walk (one channel)
  LoopModel loop;                      ///< the simulator's true loop (the oracle's)
  /// sweep_r with P1's model: r_min … r_max on the true loop (comparison only).
  Tradeoff oracle_p1, oracle_p2;  ///< the same with P2's model
  /// @var dense_response
  /// d → e_ẑ on the true loop on a dense grid: 300 log-spaced frequencies, 0.5 Hz to 0.45 fs.

  /// d → e_ẑ on the true loop at the summary's twelve frequencies and on a dense grid, and
  /// from the measured FRF with bounds (Fig. 7).
  ErrorResponse key_response, dense_response, measured_response;  ///< from P̂ with bounds (Fig. 7)
  /// P1's fit sampled (ZOH) on 400 log-spaced frequencies, 0.5 Hz to 1 kHz (for the report).
  FrfData model_p1, model_p2;  ///< the same for P2's fit
  /// The paper's Fig. 5: d → e_ẑ on the true loop (dense grid) of P2's observer at r/1000
  /// ("high", a high gain), the chosen r ("chosen") and 1000 r ("low"), with ẑ_RB ("rb"); a
  /// design that fails is left out. gain_r holds the r of each observer name.
  ErrorResponse gain_response;
  std::vector<std::pair<std::string, double>> gain_r;  ///< (name, r in m²·s) of each observer
  std::vector<TimeDomainRun> time_domain;              ///< constant, sine_10hz, sine_140hz
  InferentialStudy inferential;  ///< the inferential-control study with P1 and P2
  double elapsed_s = 0.0;        ///< wall-clock time of run_demo (s)
};

/// Runs the demo. @p progress (optional) receives one line per step (nine steps).
DemoResult run_demo(const DemoOptions& options,
                    const std::function<void(const std::string&)>& progress = {});

}  // namespace poise
