/// @file
/// The demo's files: summary.json (the documented keys, docs/formats.md) and data.json (the
/// report's arrays, docs/report.md) from the typed result of run_demo
/// (poise/pipeline/demo.h).
#pragma once

#include <nlohmann/json.hpp>

#include "poise/pipeline/demo.h"

namespace poise {

/// The documents of one demo run.
struct DemoOutput {
  nlohmann::json summary;  ///< summary.json: the documented keys (docs/formats.md)
  nlohmann::json data;     ///< data.json: the report's arrays (docs/report.md)
};

/// Serializes @p result; computes nothing but the formatting (and the 1 Hz improvement ratio).
DemoOutput demo_documents(const DemoResult& result);

}  // namespace poise
