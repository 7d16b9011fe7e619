/// @file
/// The documents of `poise validate` on moving records (docs/formats.md, "Validation on
/// moving records"): the summary and the report data of the scheduled observer, the fixed
/// observer and ẑ_RB(ρ) along each record, in the layout of `poise scan` (the report's moving
/// section, `"kind": "scan"`). Serialization only.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "poise/core/time_record.h"
#include "poise/ident/position_model.h"
#include "poise/observer/scheduled.h"
#include "poise/pipeline/moving.h"

namespace poise {

/// One validated moving record: its name (the file stem), the record and the result.
struct NamedMovingValidation {
  std::string name;         ///< the record's name
  TimeRecord record;        ///< the record (z and positions used for the figures)
  MovingValidation result;  ///< the estimates and metrics
};

/// The summary and the report data of the moving validation.
struct MovingDocuments {
  /// `moving.records.<name>.{rb, fixed, scheduled}.{rms_ez, max_abs_ma}`, `.samples`,
  /// `.duration_s`, `.switches`, `.transient_s`, and `moving.observer.{r, states,
  /// schedule_grid, schedule_spacing_m, designs}`, `moving.model.{rigid_rank, flexible_modes,
  /// freq_hz, damping, degree}`.
  nlohmann::json summary;
  /// Report data of `"kind": "scan"` (docs/report.md) for the first record: the path, the
  /// identified positions, e_ẑ of the three estimators over time, their metrics.
  nlohmann::json data;
};

/// Builds the documents from @p runs (at least one), the model and the schedule used.
MovingDocuments moving_documents(const std::vector<NamedMovingValidation>& runs,
                                 const PositionModel& model,
                                 const ScheduledObserverDesign& schedule);

}  // namespace poise
