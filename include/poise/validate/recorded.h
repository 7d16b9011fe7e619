/// @file
/// Validation on recorded data (`poise validate`, and the last step of `poise auto`): the
/// rigid-body estimate and the observers run on a user's own experiment records, without the
/// simulator; |d → e_ẑ| with 95 % bounds from every periodic record that excites the
/// disturbance input (Fig. 7); the fitted models' sampled responses to overlay on the FRF.
/// The files are written by io (poise/io/validation.h).
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "poise/core/frf.h"
#include "poise/core/standard_plant.h"
#include "poise/core/time_record.h"
#include "poise/validate/validate.h"

namespace poise {

/// What runs on the records.
struct RecordedEstimators {
  std::vector<std::string> names;                ///< one per observer
  std::vector<const ObserverDesign*> observers;  ///< discrete designs
  /// The observers' u and y channels: a record whose channel names include them all is
  /// reordered to them; otherwise its columns are taken in order (counts must agree).
  std::vector<Channel> u, y;  ///< the observers' y channels, matched as u
  Matrix T;  ///< rigid-body map ẑ_RB = T y (nz×ny); empty: no rigid-body estimate
};

/// Settings of validate_records.
struct RecordedValidationOptions {
  double transient_s = 0.1;     ///< left out of the time-domain metrics (s)
  double window_s = 0.01;       ///< MA/MSD window (s)
  Index transient_periods = 1;  ///< periods dropped for the d → e_ẑ estimate
  double level = 0.95;          ///< confidence level of the d → e_ẑ bounds, in (0, 1)
  /// Throws InvalidArgument naming the setting.
  void validate() const;
};

/// One record's validation.
struct RecordedRun {
  std::string name;   ///< the record's name
  TimeDomainRun run;  ///< its record holds the columns as matched to the observers
  /// |d → e_ẑ| per estimator with bounds, when the record is periodic, excites d and holds z
  /// and d with at least two periods after the transient ones.
  std::optional<ErrorResponse> d_to_ez;
};

/// The models' sampled (ZOH) responses on a common grid, for the FRF plot.
struct ModelResponses {
  Vector freq_hz;                                       ///< the common grid (Hz)
  std::vector<std::pair<std::string, FrfData>> models;  ///< (name, response on freq_hz) per model
};

/// Runs the estimators on each record. Throws InvalidArgument naming the record when it does
/// not fit the estimators (channel names or counts, the map's sensors), or when there is no
/// record or no estimator.
std::vector<RecordedRun> validate_records(
    const std::vector<std::pair<std::string, TimeRecord>>& records,
    const RecordedEstimators& estimators, const RecordedValidationOptions& options = {});

/// The responses of @p models (continuous ones sampled with a ZOH at @p fs_hz) on 400
/// log-spaced frequencies from 0.5 Hz to 0.45 fs.
ModelResponses model_responses(const std::vector<std::pair<std::string, StandardPlant>>& models,
                               double fs_hz);

/// Reorders the u and y columns of @p record to @p u and @p y by name, when the record's names
/// include them all; otherwise requires equal counts and keeps the order. Throws
/// InvalidArgument naming @p name and the missing channel.
TimeRecord match_record_channels(const TimeRecord& record, const std::vector<Channel>& u,
                                 const std::vector<Channel>& y, const std::string& name);

}  // namespace poise
