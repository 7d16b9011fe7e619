/// @file
/// Validation of point-of-interest estimators on the closed loop (docs/method.md §1, §5): the
/// transfer from the disturbance d to the estimation error e_ẑ = z − ẑ (7) in the frequency
/// domain, the sensor-noise price of a high gain, the r trade-off, and time-domain runs with
/// the moving average (MA, (2)) and moving standard deviation (MSD, (3)) of e_ẑ.
///
/// The estimators compared are the rigid-body map ẑ_RB = T y (4) and discrete observers
/// (ObserverDesign). The loop is sampled at Ts: the plant P̃ (continuous, inputs [u; d],
/// outputs [y; z]) behind a zero-order hold, the discrete controller u = −K y (with a one-sample
/// delay when configured), and each observer driven by u(k−1) and y(k).
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "poise/core/frf.h"
#include "poise/core/standard_plant.h"
#include "poise/core/time_record.h"
#include "poise/ident/frf_estimate.h"
#include "poise/observer/observer.h"
#include "poise/stage/simulate.h"
#include "poise/stage/stage.h"

namespace poise {

/// The sampled feedback loop an estimator runs in.
struct LoopModel {
  StandardPlant plant;               ///< continuous true plant (inputs [u; d], outputs [y; z])
  StateSpace controller;             ///< discrete, input e = r − y (ny), output u (nu)
  bool computational_delay = false;  ///< the controller output is applied one sample late
  double ts = 0.0;                   ///< sample time (s)
  Matrix T;                          ///< nz×ny rigid-body map, ẑ_RB = T y
};

/// The loop of the virtual stage: its full modal plant, its controller and T.
LoopModel stage_loop(const Stage& stage);

/// |d → e_ẑ| and the other transfers, per estimator, at a set of frequencies.
struct ErrorResponse {
  Vector freq_hz;                  ///< the frequencies (Hz)
  std::vector<std::string> names;  ///< "rb", then the observer names
  std::vector<CVector> d_to_ez;    ///< complex d → e_ẑ (first disturbance, first z), m/N
  std::vector<CVector> d_to_dhat;  ///< d → d̂ (observers only; empty vector for rb)
  /// Lower confidence bound (95 % by default) of |d → e_ẑ| per estimator, m/N (from measured
  /// data only; empty otherwise).
  std::vector<Vector> lower, upper;  ///< upper confidence bound of |d → e_ẑ|, likewise
};

/// d → e_ẑ with the true (model) loop, for ẑ_RB and each observer (exact, from the sampled
/// plant's frequency response). Observers need a discrete design at the loop's ts.
ErrorResponse disturbance_error_response(const LoopModel& loop,
                                         const std::vector<const ObserverDesign*>& observers,
                                         const std::vector<std::string>& names,
                                         const Vector& freq_hz);

/// d → e_ẑ from a measured FRF P̂ (inputs [u; d], outputs [y; z], with covariance) in place of
/// the plant: the paper's Fig. 7. The 95 % bounds of |d → e_ẑ| come from @p draws Monte-Carlo
/// samples of P̂ from its circular complex Gaussian covariance (seeded).
ErrorResponse disturbance_error_response_measured(
    const FrfEstimate& measured, const LoopModel& loop,
    const std::vector<const ObserverDesign*>& observers, const std::vector<std::string>& names,
    Index draws = 400, std::uint64_t seed = 1);

/// RMS of e_ẑ caused by white sensor noise of standard deviation @p sigma_m on every sensor
/// (per sample), for one estimator (nullptr: ẑ_RB), by integrating |noise → e_ẑ|² over
/// 0..fs/2 on @p lines lines.
double noise_error_rms(const LoopModel& loop, const ObserverDesign* observer, double sigma_m,
                       Index lines = 8000);

/// RMS of e_ẑ caused by a random-walk disturbance of intensity @p q (N²/s, PSD q/ω²) over
/// f_min_hz..fs/2 (the band below f_min_hz is left out: a random walk has unbounded power there).
double disturbance_error_rms(const LoopModel& loop, const ObserverDesign* observer, double q,
                             double f_min_hz = 0.1, Index lines = 8000);

/// The part of disturbance_error_rms over the band f_lo_hz … f_hi_hz alone (0 < f_lo_hz <
/// f_hi_hz, f_hi_hz at most fs/2), on @p lines log-spaced lines: √(2q ∫ |H(f)|²/(2πf)² df).
/// Returns 0 when f_hi_hz ≤ f_lo_hz.
double disturbance_error_rms_band(const LoopModel& loop, const ObserverDesign* observer, double q,
                                  double f_lo_hz, double f_hi_hz, Index lines = 400);

/// One point of the r trade-off.
struct TradeoffPoint {
  double r = 0;                ///< sensor-noise intensity of the design (m²·s)
  bool ok = false;             ///< the design succeeded
  double noise_rms = 0;        ///< noise_error_rms at the given σ
  double disturbance_rms = 0;  ///< disturbance_error_rms at the given q
  double total_rms = 0;        ///< √(noise² + disturbance²)
  double gain_1hz = 0;         ///< |d → e_ẑ| at 1 Hz (m/N)
};
/// The r trade-off of one model (sweep_r).
struct Tradeoff {
  std::vector<TradeoffPoint> points;  ///< one per r, in the order given
  double recommended_r = 0;           ///< the r of the smallest total_rms
  /// noise_error_rms of ẑ_RB at the given σ (m).
  double rb_noise_rms = 0, rb_disturbance_rms = 0;  ///< disturbance_error_rms of ẑ_RB at q (m)
};
/// Designs an observer for each r in @p r_values on @p model and evaluates it in @p loop.
Tradeoff sweep_r(const LoopModel& loop, const StandardPlant& model,
                 const DisturbanceModel& disturbance, ObserverTuning tuning, const Vector& r_values,
                 double sigma_m, double q);

/// Moving average (2) and moving standard deviation (3) of e over a centred window of
/// @p window samples, for every sample where the window fits (N − window + 1 values).
struct MovingStats {
  /// MA: the mean of each window, N − window + 1 values (unit of e).
  Vector ma, msd;  ///< MSD: the standard deviation of each window, N − window + 1 values
};
/// The MovingStats of @p e. Throws InvalidArgument unless 1 ≤ @p window ≤ N.
MovingStats moving_stats(const Vector& e, Index window);

/// Metrics of one estimator in one run.
struct EstimateMetrics {
  double rms_ez = 0;      ///< RMS of e_ẑ after the transient (m)
  double max_abs_ma = 0;  ///< max |MA| (m)
  double max_msd = 0;     ///< max MSD (m)
  /// RMS(d̂ − d)/RMS(d) (observers); NaN (null in JSON) for ẑ_RB, a record without d, or a
  /// record whose d is zero, where the ratio is undefined.
  double d_rel_error = std::numeric_limits<double>::quiet_NaN();
};

/// The metrics of an estimation error @p ez (samples after the transient): its RMS, and the
/// largest |MA| and MSD over windows of @p window samples (the whole of @p ez when shorter);
/// d_rel_error is left NaN. @p ez must not be empty.
EstimateMetrics error_metrics(const Vector& ez, Index window);

/// A time-domain validation run: the record, the estimates and the metrics.
struct TimeDomainRun {
  std::string name;   ///< the record's or the scenario's name
  TimeRecord record;  ///< a copy of the record (empty when not kept)
  /// The caller's record when estimate_record did not copy it (keep_record false): it must
  /// outlive the run. data() is the record either way.
  const TimeRecord* source = nullptr;
  /// The run's record: *source when set, otherwise record.
  const TimeRecord& data() const { return source ? *source : record; }
  std::vector<std::string> names;  ///< "rb", observers
  /// ẑ (first z) per estimator, N samples (m).
  std::vector<Vector> z_hat, d_hat;      ///< d̂ (first d) per estimator (N); empty for rb
  std::vector<EstimateMetrics> metrics;  ///< per estimator
  Index transient = 0;                   ///< samples left out of the metrics
  Index window = 0;                      ///< MA/MSD window (samples)
  bool has_z = true;                     ///< z was recorded: rms_ez, MA, MSD are meaningful
  bool has_d = true;                     ///< d was recorded: d_rel_error is meaningful
};

/// The estimators on a recorded experiment (the simulator's or a user's): ẑ_RB = T y when @p T
/// (nz×ny) is not empty (named "rb", first), then each observer driven by u(k−1) and y(k).
/// The metrics of e_ẑ (first z) need z in the record, d_rel_error (first d) needs d; otherwise
/// they stay 0 and has_z / has_d say so. Throws InvalidArgument naming the record when an
/// observer's sizes do not match it or the transient and window do not fit.
/// With @p keep_record false the run refers to @p record (TimeDomainRun::source) instead of
/// copying it: for repeated runs on one record (choosing r), where the copies cost more than
/// the estimates.
TimeDomainRun estimate_record(const TimeRecord& record, const std::string& name, const Matrix& T,
                              const std::vector<const ObserverDesign*>& observers,
                              const std::vector<std::string>& names, Index transient, Index window,
                              bool keep_record = true);

/// Runs @p scenario on the stage and the estimators on its record.
TimeDomainRun run_time_domain(const Stage& stage, const SimulationScenario& scenario,
                              const std::string& name,
                              const std::vector<const ObserverDesign*>& observers,
                              const std::vector<std::string>& names, Index transient, Index window);

/// The rigid-body map T (nz×ny) implied by a continuous model with a rigid-body part,
/// T = M_z M_y⁺ with M = lim s² P(s) evaluated at 1 mHz (M_y: u → y, M_z: u → z), i.e. what
/// the rigid-body estimate ẑ_RB = T y assumes. Throws InvalidArgument when the model has no
/// rigid-body response (M_y numerically zero).
Matrix rigid_body_map(const StandardPlant& model);

/// |d → e_ẑ| measured from a recorded periodic experiment in which the disturbance input was
/// excited (e.g. the identification actuator at the hood): per estimator, e_ẑ = z − ẑ is
/// computed from the record (TimeDomainRun of estimate_record) and the FRF from d to e_ẑ is
/// estimated on the excited lines with the periodic estimator (estimate_frf), so the 95 %
/// bounds come from the period-to-period scatter. Needs z, d, r and period > 0 in the record.
/// Returns the ErrorResponse with names, d_to_ez and lower/upper = |d → e_ẑ| ∓ bound
/// (lower clipped at 0). Throws InvalidArgument naming what the record lacks.
ErrorResponse disturbance_error_response_recorded(const TimeDomainRun& run,
                                                  Index transient_periods = 1, double level = 0.95);

/// The measured counterparts of disturbance_error_rms and noise_error_rms, per estimator of
/// @p run, from a recorded periodic experiment that excites a disturbance input d and has z
/// (what disturbance_error_response_recorded needs). With Ĥ(f_k) the measured d → e_ẑ on the
/// excited lines f_1 … f_L and σ̂_k its standard error (from the period-to-period scatter),
///
///     disturbance_rms² = 2q ∫_{f_1}^{f_L} (|Ĥ(f)|² − σ̂²)₊ / (2πf)² df   (trapezoid on the lines),
///
/// the RMS that a random walk of intensity @p q (PSD q/ω²) would cause through the measured
/// response, over the measured band only (the noise bias σ̂² of |Ĥ|² removed); and
///
///     scatter_rms² = Σ_{p,k} (e_p(k) − ē(k))² / ((P − 1)·T),
///
/// the per-sample variance of the part of e_ẑ that does not repeat from period to period (the
/// sensor noise as the estimator passes it on, plus the z sensor's own noise), over the P
/// periods of T samples left after max(@p transient_periods, the run's transient). Throws
/// InvalidArgument naming what the record lacks, or when fewer than 2 periods are left.
struct MeasuredErrorBudget {
  std::vector<std::string> names;  ///< the run's estimators ("rb", observers)
  Vector disturbance_rms;          ///< per estimator, m
  Vector scatter_rms;              ///< per estimator, m
  /// Lowest excited line f_1 of the disturbance part's band (Hz).
  double f_min_hz = 0.0, f_max_hz = 0.0;  ///< highest excited line f_L of that band (Hz)
};
/// The MeasuredErrorBudget of @p run for a random walk of intensity @p q (N²/s).
MeasuredErrorBudget measured_error_budget(const TimeDomainRun& run, double q,
                                          Index transient_periods = 1);

/// scatter_rms of MeasuredErrorBudget for any periodic record with z (e.g. an actuator-excited
/// one): per estimator of @p run. Throws InvalidArgument as measured_error_budget.
Vector period_scatter_rms(const TimeDomainRun& run, Index transient_periods = 1);

}  // namespace poise
