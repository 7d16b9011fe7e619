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
  double r_min = 1e-26, r_max = 1e-18;  ///< the oracle's sweep range of r (m²·s)
  Index r_points = 9;
  // Time domain.
  double disturbance_n = 1.0;      ///< amplitude of the constant and sinusoidal disturbances (N)
  double run_s = 1.0;              ///< length of each time-domain run (s)
  double transient_s = 0.2;        ///< left out of the metrics (s)
  double window_s = 0.01;          ///< MA/MSD window (s), an exposure time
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
  DemoOptions options;
  std::shared_ptr<const Stage> stage;
  Multisine excitation;
  std::vector<NamedRecord> records;  ///< the identification experiments, named u1.., d1
  AutoResult automatic;              ///< the measured-data chain on the records
  DisturbanceModel disturbance_model;
  LoopModel loop;                    ///< the simulator's true loop (the oracle's)
  Tradeoff oracle_p1, oracle_p2;     ///< r swept on the true loop (comparison only)
  /// d → e_ẑ on the true loop at the summary's twelve frequencies and on a dense grid, and
  /// from the measured FRF with bounds (Fig. 7).
  ErrorResponse key_response, dense_response, measured_response;
  FrfData model_p1, model_p2;        ///< the sampled fits on a dense grid (for the report)
  /// The paper's Fig. 5: d → e_ẑ on the true loop (dense grid) of P2's observer at r/1000
  /// ("high", a high gain), the chosen r ("chosen") and 1000 r ("low"), with ẑ_RB ("rb"); a
  /// design that fails is left out. gain_r holds the r of each observer name.
  ErrorResponse gain_response;
  std::vector<std::pair<std::string, double>> gain_r;
  std::vector<TimeDomainRun> time_domain;  ///< constant, sine_10hz, sine_140hz
  InferentialStudy inferential;
  double elapsed_s = 0.0;
};

/// Runs the demo. @p progress (optional) receives one line per step (nine steps).
DemoResult run_demo(const DemoOptions& options,
                    const std::function<void(const std::string&)>& progress = {});

}  // namespace poise
