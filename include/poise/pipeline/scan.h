/// @file
/// A moving point of interest (`poise scan`, docs/method.md §9): the POI and the hood force
/// follow a scan path ρ(t) over the wafer. The chain, with every choice from the experiments:
///
///   1. Experiments with the identification actuator and sensor at a grid of positions
///      (grid_x × grid_y over the path's extent, its turnarounds included) and at held-out
///      positions (the centres of the grid's cells), one closed-loop multisine experiment per
///      input of [u; d] at each, and their FRFs with 95 % bounds.
///   2. The measured-data chain (run_auto) on the records of the grid's centre (the position
///      nearest to the path's centre): its order search and r, from the data.
///   3. The position-dependent model: the number of modes from every position's hood column
///      and the centre's search (choose_position_modes), then fit_position_model, one modal
///      fit with shared poles over the grid, the d- and z-entries interpolated over the
///      position; checked against the held-out FRFs (median relative error over 1–50 Hz).
///   4. Observers with the chosen r: fixed, designed at the path's centre (its estimate x̂ is
///      read out at ρ, ẑ = C_z(ρ) x̂ + D_zu(ρ) u, so that it differs from the scheduled one only
///      in B_d and the gain), and scheduled over a grid of schedule_spacing_m
///      (poise/observer/scheduled.h).
///   5. The scan: the closed loop with the hood force moving along ρ(t) and z taken at ρ(t);
///      ẑ_RB(ρ) = T(ρ) y with T(ρ) = c_z,rigid(ρ)ᵀ (C_y,rigid)⁺ from the model's rigid part;
///      RMS e_ẑ and max |MA| of each estimator after transient_s.
///   6. The LPV check: frozen-position designs do not prove the moving observer stable, so the
///      scheduled observer runs on a scan at max_speed_m_s twice, from x̂ = 0 and from a
///      perturbed x̂(0); the decay of the difference Δẑ (the switched error system's own
///      response) is reported: its largest value over the first 10 ms and over the last tenth,
///      when it settles below 1e-6 of the first and when the two runs coincide exactly.
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "poise/ident/position_model.h"
#include "poise/observer/scheduled.h"
#include "poise/pipeline/auto.h"
#include "poise/pipeline/demo.h"
#include "poise/pipeline/moving.h"
#include "poise/stage/scan.h"
#include "poise/stage/stage.h"

namespace poise {

/// Settings of the scan; the stage, the identification and the observer's q, q_s come from
/// the demo's settings (the same TOML sections), the rest from [scan].
struct ScanOptions {
  DemoOptions base;  ///< stage, identification, q, q_s, noise σ, seed, window_s
  ScanSpec path;     ///< scan.{x_min_m, x_max_m, y_min_m, y_max_m, lines, speed_m_s}
  /// scan.grid_x: identified positions along x over the path's extent (1 … 9).
  Index grid_x = 3, grid_y = 3;      ///< scan.grid_y: identified positions along y (1 … 9)
  double schedule_spacing_m = 0.01;  ///< scan.schedule_spacing_m: the scheduled observer's grid
  double hood_force_n = 1.0;         ///< scan.hood_force_n: the constant hood force (N)
  double max_speed_m_s = 1.0;        ///< scan.max_speed_m_s: speed of the stability check
  double transient_s = 0.2;          ///< scan.transient_s: left out of the metrics
  /// Throws InvalidArgument naming the setting (its TOML key); checks base and path too.
  void validate() const;
};

/// Everything the scan computed, by the steps of the file comment.
struct ScanResult {
  ScanOptions options;                 ///< the settings it ran with
  std::shared_ptr<const Stage> stage;  ///< the stage built from options.base.stage
  /// Step 1's FRFs at the grid positions, grid_x·grid_y of them, x varying fastest.
  std::vector<PositionFrf> identified, holdout;  ///< step 1's FRFs at the held-out positions
  AutoResult centre;                             ///< step 2
  PositionOrder order;          ///< step 3's number of modes (choose_position_modes)
  PositionModel model;          ///< step 3
  Vector holdout_error;         ///< per held-out position, the median
  double holdout_median = 0.0;  ///< over all held-out positions and lines
  /// The band above 1–50 Hz up to the highest excited line (Hz): {50, f_max}.
  std::array<double, 2> holdout_high_band_hz{50.0, 50.0};
  /// Per held-out position, the median over holdout_high_band_hz (where the mode shapes move).
  Vector holdout_error_high;
  double holdout_median_high = 0.0;  ///< the same over all held-out positions and lines
  double r = 0.0;                    ///< the chosen r (m²·s)
  /// x of the scheduled observer's grid (m), at most schedule_spacing_m apart.
  Vector schedule_x, schedule_y;                ///< y of the scheduled observer's grid (m)
  Index observer_states = 0;                    ///< states of the fixed and each scheduled design
  std::shared_ptr<const ObserverDesign> fixed;  ///< the fixed observer (path centre)
  std::shared_ptr<const ScheduledObserverDesign> schedule;  ///< the scheduled observer
  // The scan.
  double duration_s = 0.0;  ///< duration of the scan path (s)
  Matrix positions;         ///< N×2
  /// True z at the POI along the scan, N samples (m).
  Vector z, d;                       ///< hood force along the scan, N samples (N)
  std::vector<Vector> z_hat;         ///< rb, fixed, scheduled
  std::vector<ScanMetrics> metrics;  ///< rb, fixed, scheduled
  Index switches = 0;                ///< hand-overs of the scheduled observer
  /// Samples left out of the metrics (transient_s).
  Index transient = 0, window = 0;  ///< MA window (samples)
  // The LPV check at max speed.
  double check_speed_m_s = 0.0;           ///< speed of the check scan (m/s)
  double check_initial_difference = 0.0;  ///< max |Δẑ| over the first 10 ms (m)
  double check_final_difference = 0.0;    ///< max |Δẑ| over the last 10 % (m)
  bool check_stable = false;              ///< final ≤ 1e-6 · initial
  /// Time (s from the check's start) from which |Δẑ| stays at or below 1e-6 · initial (the
  /// check's threshold); -1 when it never does.
  double check_settle_time_s = -1.0;
  /// Time (s) from which |Δẑ| is exactly 0: the two runs' ẑ are equal in double precision (the
  /// perturbation has fallen below the rounding of x̂ and the runs coincide from then on); -1
  /// when they never do.
  double check_equal_time_s = -1.0;
  Index check_switches = 0;  ///< hand-overs on the check scan
  double elapsed_s = 0.0;    ///< wall-clock time of run_scan (s)
};

/// Runs the chain of the file comment. @p progress receives one line per step.
ScanResult run_scan(const ScanOptions& options,
                    const std::function<void(const std::string&)>& progress = {});

}  // namespace poise
