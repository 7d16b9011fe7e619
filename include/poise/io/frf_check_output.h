/// @file
/// A loop check on a measured FRF (poise/control/frf_check.h) as JSON: what `poise check
/// --json` prints, what `poise export --inferential --frf` stores in the controller file's info
/// and the `frf_check` keys of the inferential study's loops (docs/formats.md).
#pragma once

#include <nlohmann/json.hpp>

#include "poise/control/frf_check.h"

namespace poise {

/// `{stable, resolved, winding, open_loop_unstable: {controller, plant}, circle_poles,
/// closed_loop_unstable, outside_band, band_hz: [lo, hi], modulus_margin_input,
/// modulus_margin_input_hz, modulus_margin_output, modulus_margin_output_hz,
/// output_direction?: {re, im} (when reported), worst_case?: {input, input_hz, output,
/// output_hz} (with bounds), largest_step_deg, largest_step_hz, notes, message}`.
nlohmann::json frf_check_json(const FrfLoopCheck& check);

/// The output direction of @p stability as `{re: [...], im: [...]}`.
nlohmann::json direction_json(const LoopStability& stability);

}  // namespace poise
