/// @file
/// Discrete controllers as files (`poise export --inferential`): the inferential controller of
/// poise/control/inferential.h as one system, inputs [y; r_z], output u, for a real-time
/// target.
///
/// JSON ("format": "poise.controller", version 1): ts, A, B, C, D (row arrays), inputs and
/// outputs ({name, group}), and "info" (kind, observer, blend_hz, compensate_disturbance,
/// compensation_hz, compensation_gain, "design" (design_json) for designed controllers, the loop's
/// stability on the virtual stage when it was checked: stable, max_abs_pole, modulus_margin,
/// modulus_margin_hz, modulus_margin_output, modulus_margin_output_hz; and with an FRF check "frf"
/// and "frf_check", the keys of frf_check_json). MAT: A, B, C, D, Ts (MATLAB's ss(A, B, C, D, Ts)),
/// input_names, input_groups, output_names, output_groups, and the info fields as variables of the
/// same names (the FRF check as frf_stable, frf_modulus_margin_input, frf_modulus_margin_output; a
/// design as design_bandwidth_hz, design_integrator_ratio, design_lead_ratio, design_lowpass_ratio
/// (shared by the three loops), design_notch_hz (3) and design_met). .h: the C header of
/// controller_c_header (poise/io/export_c.h).
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "poise/control/frf_check.h"
#include "poise/control/inferential.h"
#include "poise/control/inferential_design.h"
#include "poise/core/state_space.h"
#include "poise/io/records.h"

namespace poise {

/// What a controller file records about the controller besides its matrices.
struct ControllerInfo {
  std::string kind = "inferential";  ///< "inferential" or "conventional"
  std::string observer;              ///< the observer file it was built from (may be empty)
  InferentialOptions options;        ///< the options it was built with
  /// With acceleration feedforward: the time (s) by which the a_ref input leads the sample it is
  /// read at (feedforward_time_shift_s).
  double feedforward_shift_s = 0.0;
  std::optional<LoopStability> stability;  ///< on the virtual stage, when checked
  std::string frf;                         ///< the FRF file it was checked on (may be empty)
  std::optional<FrfLoopCheck> frf_check;   ///< the check on that FRF, when done
  /// The design of its rigid-body controllers (`--design`), when designed.
  std::optional<InferentialDesign> design;
};

/// Writes @p controller (discrete) by extension: .json, .mat or .h; whole or not at all.
/// Throws InvalidArgument for another extension or a continuous system.
void save_controller(const std::filesystem::path& path, const StateSpace& controller,
                     const ControllerInfo& info);

/// Reads a controller written by save_controller (.json or .mat). Throws InvalidArgument
/// naming the file and the field.
StateSpace load_controller(const std::filesystem::path& path);

}  // namespace poise
