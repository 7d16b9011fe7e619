/// @file
/// A moving point of interest on measured data (docs/method.md §9): the scheduled observer of
/// a position-dependent model (poise/ident/position_model.h) and its validation on a record in
/// which the POI and the hood move together (TimeRecord::positions). `poise scan` runs the
/// same steps on the virtual stage; `poise design --position-model` and `poise validate` run
/// them on files.
///
///   - The schedule: the observer of poise/observer/observer.h designed at every point of a
///     grid of at most `spacing_m` over the identified positions' extent, on P(ρ) =
///     PositionModel::plant_at(ρ) (design_position_schedule).
///   - The estimators along a moving record (estimate_moving): ẑ_RB(ρ) = T(ρ) y with
///     T(ρ) = c_z,rigid(ρ)ᵀ (C_y,rigid)⁺ from the model's rigid part; the fixed observer,
///     designed at the grid's centre, its estimate x̂ read out at ρ, ẑ = C_z(ρ) x̂ + D_zu(ρ) u +
///     D_zd(ρ) d̂ (an observer reporting the centre's height would not estimate the POI at all);
///     and the scheduled observer (ScheduledObserverRuntime).
///   - The metrics (validate_moving): RMS e_ẑ and max |MA| of each after a transient.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "poise/core/time_record.h"
#include "poise/ident/position_model.h"
#include "poise/observer/observer.h"
#include "poise/observer/scheduled.h"

namespace poise {

/// One estimator on a moving record (or the scan).
struct ScanMetrics {
  std::string name;         ///< "rb", "fixed", "scheduled"
  double rms_ez = 0.0;      ///< RMS of e_ẑ = z − ẑ after the transient (m)
  double max_abs_ma = 0.0;  ///< max |MA| of e_ẑ after the transient (m)
};

/// The points of a schedule axis over [lo_m, hi_m]: the fewest evenly spaced points at most
/// @p spacing_m apart, both ends included (one point, the middle, when hi_m = lo_m). Throws
/// InvalidArgument for a spacing that is not > 0, bounds that are not finite or hi_m < lo_m.
Vector schedule_axis(double lo_m, double hi_m, double spacing_m);

/// The scheduled observer of @p model on the grid schedule_axis(x range) × schedule_axis(y
/// range) of its identified positions (PositionModel::positions()), one design per point with
/// @p disturbance and @p tuning at sample time @p ts. Throws as design_scheduled_observer, and
/// InvalidArgument for more than 100000 grid points.
ScheduledObserverDesign design_position_schedule(const PositionModel& model, double spacing_m,
                                                 const DisturbanceModel& disturbance,
                                                 const ObserverTuning& tuning, double ts);

/// The centre (x, y) of a schedule's grid (m): the fixed observer's design point.
std::array<double, 2> schedule_centre(const ScheduledObserverDesign& schedule);

/// The three estimates along a moving record, N samples each (m).
struct MovingEstimates {
  Vector rb;           ///< ẑ_RB(ρ)
  Vector fixed;        ///< the fixed observer, read out at ρ
  Vector scheduled;    ///< the scheduled observer
  Index switches = 0;  ///< the scheduled observer's hand-overs
};

/// Runs ẑ_RB(ρ), @p fixed (read out at ρ with @p model) and @p schedule along @p positions
/// (N × 2) on the inputs u (N × nu) and sensors y (N × ny) of @p record. Throws InvalidArgument
/// naming the signal when the sizes do not match the model or the observers.
MovingEstimates estimate_moving(const PositionModel& model, const ObserverDesign& fixed,
                                const ScheduledObserverDesign& schedule, const TimeRecord& record,
                                const Matrix& positions);

/// Options of validate_moving.
struct MovingValidationOptions {
  double transient_s = 0.2;  ///< left out of the metrics (s), ≥ 0
  double window_s = 0.01;    ///< the MA window (s), > 0
};

/// The estimators on one moving record with their metrics.
struct MovingValidation {
  MovingEstimates estimates;         ///< the estimates, whole record
  std::vector<ScanMetrics> metrics;  ///< rb, fixed, scheduled
  Index transient = 0;               ///< samples left out of the metrics
  Index window = 1;                  ///< the MA window (samples)
  double duration_s = 0.0;           ///< the record's length (s)
};

/// estimate_moving on @p record (its TimeRecord::positions and z required: InvalidArgument
/// naming the record's source otherwise) and the metrics of e_ẑ = z − ẑ of each estimator
/// after the transient.
MovingValidation validate_moving(const PositionModel& model, const ObserverDesign& fixed,
                                 const ScheduledObserverDesign& schedule, const TimeRecord& record,
                                 const MovingValidationOptions& options = {});

}  // namespace poise
