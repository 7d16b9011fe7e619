/// @file
/// The files of `poise scan`: summary.json (the `moving.*` keys, docs/formats.md) and
/// data.json (the report's `stage` and `moving` sections, docs/report.md) from the typed
/// result of run_scan (poise/pipeline/scan.h).
#pragma once

#include <nlohmann/json.hpp>

#include "poise/pipeline/scan.h"

namespace poise {

/// The documents of one `poise scan` run.
struct ScanOutput {
  nlohmann::json summary;  ///< summary.json: `moving`, `settings`, `elapsed_s` (docs/formats.md)
  nlohmann::json data;     ///< data.json: the report data, `stage` and `moving` (docs/report.md)
};

/// Serializes @p result; the heat maps evaluate the interpolated model on a 25 × 25 grid over
/// the identified area (formatting, no new estimate).
ScanOutput scan_documents(const ScanResult& result);

}  // namespace poise
