/// @file
/// The files of the measured-data pipeline (`poise auto`, docs/formats.md "poise auto"):
/// summary.json, validation.json and the report data, from an AutoResult; and the whole set
/// written into one folder.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "poise/ident/model_order.h"
#include "poise/pipeline/auto.h"

namespace poise {

/// The JSON documents of one run.
struct AutoDocuments {
  nlohmann::json summary;     ///< the documented keys (docs/formats.md)
  nlohmann::json validation;  ///< what `poise validate` writes for the same records
  nlohmann::json data;        ///< the report data (docs/report.md)
};

/// The stabilization table as JSON (the `order_search` key of the fit file and the report's
/// `stabilization` section): band_hz, chosen, rigid_rank, rule, decision, orders[].
nlohmann::json order_search_json(const OrderSearchResult& order);

/// Builds the documents of @p result; @p records are the ones run_auto was given. For an
/// identification-only result (AutoResult::identification_only: run_auto_frf, or records whose
/// outputs are not displacements) the summary holds the fits, the FRF, `identification_only`
/// and `skipped`, the report data the FRF with P1 and P2 and the stabilization diagram; there is
/// no validation document.
AutoDocuments auto_documents(const AutoResult& result, const std::vector<NamedRecord>& records,
                             const std::string& title = "poise auto: measured data");

/// Writes DIR/frf.json, p1.json, p2.json, observer_p1.json, observer_p2.json, validation.json,
/// report.html and summary.json (identification only: frf.json, p1.json, p2.json, report.html
/// and summary.json). Every file is written whole (a temporary file renamed into
/// place) and the set is written only after everything was computed; a failed write throws
/// (std::runtime_error naming the file, as write_file_atomic does).
void write_auto_outputs(const std::filesystem::path& dir, const AutoResult& result,
                        const AutoDocuments& documents);

}  // namespace poise
