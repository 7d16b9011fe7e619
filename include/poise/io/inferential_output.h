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
  /// was not run); the designed loops also have `design` (design_json) and the designed loop
  /// with d̂ compensation `compensation.{status, message, gain, corner_hz, model}`
  nlohmann::json summary;
  /// the summary's loops and (as metrics) runs, plus sensitivity (input side),
  /// sensitivity_output and the time series
  nlohmann::json data;
};

/// A controller design as JSON: status, message (when the model misses the specification),
/// spec.{target_hz, target_ratio, above_hz, low_hz, modulus_margin, force ("rigid_body" or
/// "model_disturbance")}, shapes (heave, roll, pitch:
/// dof, bandwidth_hz, integrator_ratio, lead_ratio, lowpass_ratio, notch_hz), model and
/// baseline_model (the designed and the baseline controllers in the loop on the observer's
/// model: target_ratio, above_ratio, low_ratio, stable, modulus_margin_input(_hz),
/// modulus_margin_output(_hz)) and evaluations.
nlohmann::json design_json(const InferentialDesign& design);

/// Serializes @p study; computes nothing but the formatting (time series decimated to at most
/// 3000 points, the sensitivity to 4000).
InferentialDocuments inferential_documents(const InferentialStudy& study);

}  // namespace poise
