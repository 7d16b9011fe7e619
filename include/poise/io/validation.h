/// @file
/// Validation on recorded data (`poise validate`): the observers (and the rigid-body estimate)
/// run on a user's own experiment records, without the simulator. Produces the summary and
/// the report data (docs/report.md schema, `source: "recorded"`) from what the files hold:
/// the FRF and the model fits (Fig. 6), |d → e_ẑ| with 95 % bounds from every periodic record
/// that excites the disturbance input (Fig. 7), e_ẑ and d̂ against d per record (Fig. 8),
/// and the MA/MSD metrics.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "poise/core/standard_plant.h"
#include "poise/core/time_record.h"
#include "poise/ident/frf_estimate.h"
#include "poise/io/observer_file.h"

namespace poise {

struct RecordedValidationInputs {
  /// Records by name (e.g. the file stem); their u and y columns are matched to the
  /// observers' channel names when the record has names, else taken in order.
  std::vector<std::pair<std::string, TimeRecord>> records;
  std::vector<std::pair<std::string, LoadedObserver>> observers;  ///< by name
  std::vector<std::pair<std::string, StandardPlant>> models;      ///< fits to overlay, by name
  std::optional<FrfEstimate> frf;                                 ///< the measured FRF
  /// Rigid-body map for ẑ_RB = T y (nz×ny); empty: no rigid-body estimate.
  Matrix T;
  std::string title = "poise validation: recorded data";
};

struct RecordedValidationOptions {
  double transient_s = 0.1;  ///< left out of the time-domain metrics (s)
  double window_s = 0.01;    ///< MA/MSD window (s)
  Index transient_periods = 1;  ///< periods dropped for the d → e_ẑ estimate
  double level = 0.95;
};

struct RecordedValidation {
  nlohmann::json summary;  ///< per record and estimator: metrics; per d-experiment: |d → e_ẑ|
  nlohmann::json data;     ///< report data
};

/// Runs the validation. Throws InvalidArgument naming the record or observer when they do not
/// fit together (different channel names or counts, a record shorter than transient + window).
RecordedValidation validate_recorded(const RecordedValidationInputs& inputs,
                                     const RecordedValidationOptions& options = {});

/// Reorders the u and y columns of @p record to the observer's channels by name, when the
/// record's names include them all; otherwise requires equal counts and keeps the order.
/// Throws InvalidArgument naming @p name and the missing channel.
TimeRecord match_record_to_observer(const TimeRecord& record, const ObserverChannels& channels,
                                    const std::string& name);

}  // namespace poise
