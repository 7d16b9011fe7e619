/// @file
/// The inferential-control study as JSON: the `inferential_control` keys of the demo's
/// summary.json (docs/formats.md) and the report's section of the same name (docs/report.md).
#pragma once

#include <nlohmann/json.hpp>

#include "poise/pipeline/inferential_study.h"

namespace poise {

/// The study's JSON documents.
struct InferentialDocuments {
  /// `transient_s`, `window_s`,
  /// `loops.<loop>.{stable, modulus_margin, modulus_margin_hz, max_abs_pole, states}`,
  /// `message` (an unstable loop), both sides' margins `modulus_margin_input`,
  /// `modulus_margin_input_hz`, `modulus_margin_output`, `modulus_margin_output_hz`,
  /// `output_direction` (output margin below 0.5) and `frf_check` (frf_check_json, when the
  /// study had an FRF), and `runs.<scenario>.<loop>.{rms_z, max_abs_ma}` (null for a loop that
  /// was not run)
  nlohmann::json summary;
  /// the summary's loops and (as metrics) runs, plus sensitivity (input side),
  /// sensitivity_output and the time series
  nlohmann::json data;
};

/// Serializes @p study; computes nothing but the formatting (time series decimated to at most
/// 3000 points, the sensitivity to 4000).
InferentialDocuments inferential_documents(const InferentialStudy& study);

}  // namespace poise
