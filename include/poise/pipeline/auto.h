/// @file
/// The measured-data pipeline (`poise auto`): from a user's closed-loop records alone to two
/// tuned observers and their validation, with every choice made from the records (no
/// simulator, no truth). docs/method.md §7, docs/cli.md "poise auto".
///
/// Steps (each a function of the previous step's values):
///   1. FRF. The periodic records that excite one input of [u; d] each go to estimate_frf
///      (P̂ with its covariance, and the sensor noise σ_i of every output from the
///      period-to-period scatter, FrfEstimate::output_noise_std); records without a period
///      (AutoOptions::frf_method) go to estimate_frf_lpm (σ_i from the local models'
///      residuals), and step 4 then uses the RMS criterion (no periodic budget record). When
///      the records' outputs are velocities or accelerations the FRF is converted to
///      displacement per force and the pipeline stops after step 2 (the observers need
///      displacements): AutoResult::identification_only, with the reason in skipped.
///   2. Models. The basis follows the FRF's input kind (ZOH for inputs held by the controller,
///      continuous for measured ones; AutoResult::sampled_zoh). select_model_order fits k = 0 … K +
///      1 modes with the rigid-body rank chosen from the data (FitOptions::rigid_rank unset) and
///      keeps the order that its stabilization rules accept. P1 is the k = 0 fit (M_inv/s² + D); P2
///      the chosen order (at least one mode: with no accepted mode P2 is the one-mode fit, and a
///      warning says so).
///   3. Noise. R has the shape of the measured noise: R(r) = r · diag(σ_i²)/σ̄², σ̄² = mean σ_i²
///      over the sensors y, so r is the paper's knob (R = r·I when all σ_i are equal) and the
///      noise-matched value is r₀ = σ̄²·Ts (white noise σ̄ sampled at Ts has intensity σ̄²Ts; the
///      discrete design uses R/Ts = diag(σ_i²) there).
///   4. r from the records. For each r of the log grid r₀·10^{−D … +D} (points_per_decade), the
///      observer is designed and run on every record that has z (the identification sensor at
///      the POI) with u(k−1) and y(k). The chosen r minimizes the measured error budget of the
///      periodic disturbance-excited record (validate's measured_error_budget), the measured
///      counterpart of the quantity that the design's own assumptions make small:
///
///          J(r)² = disturbance(r)² + noise(r)²,
///          disturbance(r)² = 2q ∫ (|Ĥ_{d→e_ẑ}(f)|² − σ̂²)₊ / (2πf)² df over the excited lines,
///          noise(r)² = (period-to-period scatter of e_ẑ)² − σ_z²,
///
///      i.e. the RMS error that the design's random-walk disturbance (intensity q) would cause
///      through the measured |d → e_ẑ|, plus the sensor noise as the observer passes it on
///      (σ_z, the z sensor's own noise, from the FRF's noise estimate, is taken out; it does not
///      move the minimum). Without such a record the criterion is the RMS of e_ẑ over all
///      scored records, J(r)² = Σ_records Σ_{k > transient} e_ẑ(k)² / Σ_records (N − transient).
///      That RMS is reported for every r either way (RScorePoint::rms_ez): on records beyond
///      the FRF set it is a cross-validation. A chosen r on the edge of the grid is reported by
///      name (the optimum may lie beyond it).
///      The records measure |d → e_ẑ| on the excited lines only. Beyond them the fitted model
///      predicts the parts, with P2's model in place of the plant (the best model at hand) and
///      each observer as designed:
///
///          below(r)² = 2q ∫_{f_min}^{f_lo} |H_model(f)|²/(2πf)² df,  above(r)² likewise over
///          f_hi … fs/2,
///
///      f_lo and f_hi the lowest and highest excited lines and f_min = budget_f_min_hz (0.1 Hz,
///      the lower end of validate's disturbance_error_rms; a random walk has unbounded power at
///      0). With P2's model as the plant the observer's error does not depend on the controller
///      (u is known to the observer, so it cancels in e_ẑ), so the model parts need no
///      controller. Both parts are reported beside J as the share the records do not measure;
///      they enter J only when asked (AutoOptions::budget_below_band, budget_above_band). Above
///      the band the model holds only the modes the records showed: on the built-in stage it
///      predicts 0.4–1.2 nm, rising with r, where the true plant's part is 4.3–5 nm and nearly
///      flat, and put into J it moves P2's r away from the oracle's. Below the band the part is
///      tiny for P2 and, for P1, dominated by P1's static mismatch with P2, which moves with the
///      fits (docs/method.md §7 has the measurements). The model's part over the measured band
///      itself (RScorePoint::disturbance_model_rms) is reported next to the measured one as a
///      check of the model.
///   5. Validation. ẑ_RB = T y (T from P1's rigid-body part), P1 and P2 on every record: the
///      RMS of e_ẑ, max |MA|, max MSD, the relative error of d̂; |d → e_ẑ| with 95 % bounds from
///      the periodic disturbance-excited record.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "poise/core/time_record.h"
#include "poise/ident/frf_estimate.h"
#include "poise/ident/model_order.h"
#include "poise/observer/als.h"
#include "poise/observer/observer.h"
#include "poise/validate/validate.h"

namespace poise {

/// A record and the name it goes by in results (e.g. the file stem).
struct NamedRecord {
  std::string name;   ///< e.g. the file stem
  TimeRecord record;  ///< the record
};

/// How run_auto estimates the FRF.
enum class AutoFrfMethod {
  kAuto,      ///< periodic when a record has a period, else the Local Polynomial Method
  kPeriodic,  ///< estimate_frf on one periodic record per input of [u; d]
  kLpm,       ///< estimate_frf_lpm on one record per input (`period` ignored)
};

/// Options of run_auto; the defaults are the documented rule.
struct AutoOptions {
  FrfOptions frf{.transient_periods = 1};           ///< periods dropped, confidence level
  AutoFrfMethod frf_method = AutoFrfMethod::kAuto;  ///< periodic or LPM (step 1)
  /// The LPM's options (frf.level is used for its bounds). With step 1 the step is raised so
  /// that the band holds at most lpm_max_lines lines (the fits' cost grows with the lines).
  LpmOptions lpm;
  Index lpm_max_lines = 500;        ///< see lpm; 0: no limit
  OrderSearchOptions order;         ///< max_modes, the fit band, the rules
  std::optional<Index> modes;       ///< fixed number of modes of P2 (no search)
  std::optional<Index> rigid_rank;  ///< fixed rigid-body rank (no rule)
  /// σ per sensor (ny values, or one for every sensor; m) instead of the FRF's estimate;
  /// empty: estimated from the records.
  Vector noise_m;
  std::optional<double> r;        ///< fixed r (m²·s) for both observers (no search)
  double r_decades = 5.0;         ///< D: the grid spans r₀·10^{±D}
  Index r_points_per_decade = 2;  ///< grid points per decade of r (1 … 20)
  DisturbanceModel disturbance;   ///< empty: a random walk per channel (9)
  double q = 1.0;                 ///< disturbance random-walk intensity (N²/s)
  /// The model's part of the error budget below the excited band enters J (off by default: for
  /// a model without the modes, P1, it is dominated by its static mismatch with P2 and moves
  /// with the fits; file comment, step 4); it is computed and reported either way.
  bool budget_below_band = false;
  /// The model's part above the excited band enters J (off by default: the model holds only the
  /// modes the records showed); it is computed and reported either way.
  bool budget_above_band = false;
  double budget_f_min_hz = 0.1;  ///< f_min of the part below the band (Hz), > 0
  double q_s = 1e-8;             ///< actuator force noise intensity (N²·s)
  double transient_s = 0.1;      ///< left out of J and the metrics (s), at least
                                 ///< the FRF's transient periods
  double window_s = 0.01;        ///< MA/MSD window (s)
  /// Step 6, noise from the innovations (ALS, the whiteness test, the calibrated error bar) for
  /// P1 and P2; off: AutoResult::als_p1 and als_p2 say it was not asked.
  bool als = true;
  AlsOptions als_options;  ///< the lags of ALS and of the whiteness test, its level
  /// Throws InvalidArgument naming the option when one is out of range.
  void validate() const;
};

/// One point of the measured r trade-off.
struct RScorePoint {
  double r = 0.0;                ///< sensor-noise intensity of the design (m²·s)
  bool ok = false;               ///< the design succeeded
  std::string message;           ///< the design's message when it failed
  double criterion = 0.0;        ///< J(r), m (the budget, or rms_ez without a budget record)
  double disturbance_rms = 0.0;  ///< the budget's disturbance part, m (0 without)
  double noise_rms = 0.0;        ///< the budget's noise part, m (0 without)
  /// The model's disturbance parts below the lowest and above the highest excited line, m (0
  /// without a budget record); in criterion as AutoOptions::budget_below_band and
  /// budget_above_band say.
  double disturbance_below_rms = 0.0, disturbance_above_rms = 0.0;  ///< see below
  /// The model's disturbance part over the measured band (a check of the model against the
  /// measured disturbance_rms; not in J), m.
  double disturbance_model_rms = 0.0;
  double rms_ez = 0.0;                ///< RMS of e_ẑ over all scored records, m
  std::vector<double> record_rms_ez;  ///< per scored record, m
};

/// The measured r trade-off of one model.
struct RSelection {
  std::vector<RScorePoint> points;   ///< one per r of the grid, in order
  std::vector<std::string> records;  ///< names of the scored records
  /// "budget" (the error budget of @ref budget_record) or "rms" (RMS e_ẑ over the records).
  std::string criterion;
  std::string budget_record;  ///< the d-excited periodic record of the budget
  /// Lowest excited line of the budget's disturbance band (Hz); 0 without a budget record.
  double band_lo_hz = 0.0, band_hi_hz = 0.0;  ///< highest excited line of that band (Hz)
  /// The model's parts beyond the band were computed (a budget record and a model loop).
  bool beyond_band = false;
  bool below_in_j = false;       ///< the part below the band entered J
  bool above_in_j = false;       ///< the part above the band entered J
  double f_min_hz = 0.0;         ///< the lower end of the part below the band (Hz)
  double r = 0.0;                ///< the chosen r
  double r_noise_matched = 0.0;  ///< r₀ = σ̄²·Ts
  bool at_edge = false;          ///< the chosen r is the first or last grid point
  std::string warning;           ///< set when at_edge
};

/// What step 4 scores on (run_auto fills it from the records and options).
struct RScoring {
  std::vector<const NamedRecord*> scored;      ///< records with z
  const NamedRecord* budget_record = nullptr;  ///< periodic, d-excited, with z; or none
  double ts = 0.0;                             ///< sample time (s)
  Index transient = 0;                         ///< samples left out of every run
  Index window = 1;                            ///< MA/MSD window (samples)
  Index transient_periods = 1;                 ///< periods left out of the budget
  double q = 1.0;                              ///< the design's random-walk intensity (N²/s)
  double z_noise_m = 0.0;                      ///< σ_z of the z sensor (m), 0: unknown
  /// The fitted model's loop (P2's model as the plant, no controller) for the budget's parts
  /// beyond the excited band; nullptr: the measured band only.
  const LoopModel* model_loop = nullptr;
  double f_min_hz = 0.1;    ///< the lower end of the part below the band (Hz)
  bool with_below = true;   ///< the part below the band enters J
  bool with_above = false;  ///< the part above the band enters J
};

/// Step 6 for one observer: its noise from the innovations (docs/method.md §7 "Noise from the
/// innovations").
///
/// The records: every record whose excitation is not at a disturbance input (the actuator
/// experiments and records in operation; a multisine at d is a deterministic disturbance, not
/// the random walk of the model, and its innovations would not be white whatever the model),
/// each without the transient of step 4. Records in operation (no excitation) and actuator
/// experiments have a disturbance intensity each (estimate_noise_als's groups), q being the
/// former's when there are any. ALS (poise/observer/als.h) on the innovations of the
/// observer at the chosen r gives θ_q and the sensor variances; the observer is designed again
/// with them (als_tuning: Q only when the records resolve the disturbance); the whiteness test
/// on the redesign's innovations is the verdict on the model; and the redesign's predicted std
/// of e_ẑ, with the z sensor's own noise σ_z added (√(C̃z P⁺ C̃zᵀ + σ_z²)), stands next to the
/// measured std of e_ẑ over the records of q that have z.
struct AutoAls {
  bool ran = false;                  ///< step 6 ran for this observer
  std::string reason;                ///< why not, when it did not run
  std::vector<std::string> records;  ///< the records used
  /// The records of the estimate's q (group 0): those in operation (no excitation) when there
  /// are any, the actuator experiments with their own q otherwise (AlsEstimate::group_q).
  std::vector<std::string> q_records;
  AlsEstimate estimate;              ///< what ALS found on the chosen observer's innovations
  WhitenessTest designed_whiteness;  ///< the test on the chosen observer's innovations
  ObserverDesign redesigned;         ///< the observer designed with the estimate
  WhitenessTest whiteness;           ///< the test on the redesign's innovations: the verdict
  /// The redesign's predicted and measured std of each e_ẑ (m), √(predicted² + σ_z²), over the
  /// records of q (q_records) that have z; empty without one.
  Vector predicted_std_ez, measured_std_ez;  ///< see above
  std::vector<std::string> z_records;        ///< the records of measured_std_ez
};

/// Everything the pipeline found.
struct AutoResult {
  FrfEstimate frf;                       ///< step 1: P̂ with its covariance and the noise σ_i
  std::vector<std::string> frf_records;  ///< names of the records the FRF used
  OrderSearchResult order;               ///< the stabilization table and the fits
  /// P1: the k = 0 fit (M_inv/s² + D).
  FitResult p1, p2;          ///< P2: the fit of the chosen order (at least one mode)
  Vector noise_m;            ///< σ per sensor y (m)
  std::string noise_source;  ///< "records" (estimated) or "given"
  Vector noise_shape;        ///< diag of R(1): σ_i²/σ̄²
  /// Step 4's trade-off and chosen r for P1.
  RSelection r_p1, r_p2;  ///< step 4's trade-off and chosen r for P2
  /// P1's observer at r_p1.r (discrete, at the records' sample time).
  ObserverDesign observer_p1, observer_p2;  ///< P2's observer at r_p2.r
  Matrix T;                                 ///< ẑ_RB = T y, from P1's rigid-body part
  std::vector<TimeDomainRun> runs;          ///< per record: rb, P1, P2
  /// |d → e_ẑ| (rb, P1, P2) with bounds from the first periodic d-excited record with z;
  /// empty freq_hz when there is none.
  ErrorResponse d_to_ez;
  std::string d_to_ez_record;  ///< the name of that record; empty when there is none
  /// The error budget of step 4 for rb, P1 and P2 at the chosen r, on the budget record
  /// (RSelection::budget_record); empty names when there is none. Its noise part is
  /// budget_noise_rms(scatter_rms, z_noise_m).
  MeasuredErrorBudget budget;
  double z_noise_m = 0.0;  ///< σ_z of the z sensor (m), 0: not estimated
  double q = 0.0;          ///< the design's random-walk intensity (N²/s)
  /// Step 6 for P1 and P2.
  AutoAls als_p1, als_p2;             ///< step 6 for P2
  AlsOptions als_options;             ///< the options step 6 ran with
  std::vector<std::string> warnings;  ///< the FRF's, the order's, the r edges
  /// "periodic", "lpm" (estimated from the records) or "file" (run_auto_frf).
  std::string frf_method;
  /// The fits' basis: the ZOH equivalent at the FRF's fs (inputs held by the controller) or the
  /// continuous model (measured inputs, or an FRF without fs), from FrfEstimate::input_kind.
  bool sampled_zoh = true;
  /// Only steps 1–2 ran (an FRF file, or records whose outputs are not displacements): the
  /// observers, runs, r selections and budget are empty.
  bool identification_only = false;
  /// The steps that did not run, each with the reason (one line each).
  std::vector<std::string> skipped;
};

/// The noise part of the error budget: √((scatter)² − σ_z²), 0 where the scatter is below σ_z.
double budget_noise_rms(double scatter_rms, double z_noise_m);

/// Runs the pipeline of the file comment. @p progress (optional) receives one line per step
/// (seven steps). Throws InvalidArgument naming the record or option for unusable input (no
/// record per input of [u; d], no z anywhere when r is to be chosen, sizes), and the errors of
/// the steps (ComputationError, ObserverDesignError) when a computation fails.
AutoResult run_auto(const std::vector<NamedRecord>& records, const AutoOptions& options = {},
                    const std::function<void(const std::string&)>& progress = {});

/// Steps 2 alone on an FRF measured elsewhere (or saved earlier): P1 and P2 with the rank and
/// order from the data, the basis from @p frf's input kind (unless options.order.fit.sampled_zoh
/// is false: continuous). Sets identification_only and lists the record-based steps in skipped
/// (noise and r from records, observers, time-domain validation). An FRF without covariance
/// (UFF 58, a MAT-file without bounds) has no order search: options.modes is then required, P1
/// and P2 are fitted with the relative weight and the order's table stays empty. Throws
/// InvalidArgument for that, and what the fits throw.
AutoResult run_auto_frf(const FrfEstimate& frf, const AutoOptions& options = {},
                        const std::function<void(const std::string&)>& progress = {});

/// Step 4 alone: the measured trade-off of @p model for the grid @p r_values, with
/// R(r) = r·diag(@p noise_shape).
RSelection select_r_from_records(const StandardPlant& model, const DisturbanceModel& dm,
                                 const ObserverTuning& base, const Vector& noise_shape,
                                 const Vector& r_values, const RScoring& scoring);

}  // namespace poise
