/// @file
/// The files of the validation on recorded data (`poise validate`; the computation is
/// validate_records, poise/validate/recorded.h): the summary and the report data (docs/report.md
/// schema, `source: "recorded"`) from what the files hold: the FRF and the model fits (Fig. 6), |d
/// → e_ẑ| with 95 % bounds from every periodic record that excites the disturbance input (Fig. 7),
/// e_ẑ and d̂ against d per record (Fig. 8), and the MA/MSD metrics.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "poise/core/standard_plant.h"
#include "poise/core/time_record.h"
#include "poise/ident/frf_estimate.h"
#include "poise/io/observer_file.h"
#include "poise/validate/recorded.h"

namespace poise {

/// The inputs of validate_recorded: what the files hold, by name.
struct RecordedValidationInputs {
  /// Records by name (e.g. the file stem); their u and y columns are matched to the
  /// observers' channel names when the record has names, else taken in order.
  std::vector<std::pair<std::string, TimeRecord>> records;
  std::vector<std::pair<std::string, LoadedObserver>> observers;  ///< by name
  std::vector<std::pair<std::string, StandardPlant>> models;      ///< fits to overlay, by name
  std::optional<FrfEstimate> frf;                                 ///< the measured FRF
  /// Rigid-body map for ẑ_RB = T y (nz×ny); empty: no rigid-body estimate.
  Matrix T;
  std::string title = "poise validation: recorded data";  ///< the report's title
};

/// The documents of a validation on recorded data.
struct RecordedValidation {
  nlohmann::json summary;  ///< per record and estimator: metrics; per d-experiment: |d → e_ẑ|
  nlohmann::json data;     ///< report data
};

/// Runs validate_records on the inputs and serializes the result. Throws InvalidArgument naming the
/// record or observer when they do not fit together (different channel names or counts, a record
/// shorter than transient + window).
RecordedValidation validate_recorded(const RecordedValidationInputs& inputs,
                                     const RecordedValidationOptions& options = {});

/// match_record_channels with the observer file's u and y channels.
TimeRecord match_record_to_observer(const TimeRecord& record, const ObserverChannels& channels,
                                    const std::string& name);

}  // namespace poise
