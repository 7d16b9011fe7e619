/// @file
/// The position-dependent model of poise/ident/position_model.h in files (docs/formats.md,
/// "Position-dependent model"): what `poise fit --records` writes and `poise design
/// --position-model` / `poise validate --position-model` read, in JSON (format
/// "poise.position_model") or MAT (the same names as variables).
///
/// Readers refuse, with an InvalidArgument whose message names the file and the key or
/// variable: another format, a missing entry, a matrix whose size does not fit the others
/// (PositionModel::from_parts), a non-finite entry, a frequency ≤ 0, a scale ≤ 0. Writers are
/// whole-or-nothing.
#pragma once

#include <filesystem>

#include "poise/ident/model_order.h"
#include "poise/ident/position_model.h"
#include "poise/io/records.h"

namespace poise {

/// Writes @p model as JSON (docs/formats.md): `format`, `version`, `rigid_rank`, `freq_hz`,
/// `damping`, `Cy`, `Bu`, `Dyu`, `positions`, `identified_parameters`, `parameter_order`,
/// `degree`, `scaling`, `coefficients`, `shared_fit` (status, cost, rank decision and, when
/// the FRF had a noise estimate, `sensor_noise_m`) and, with @p order, the order search.
void save_position_model_json(const std::filesystem::path& path, const PositionModel& model,
                              const PositionOrder* order = nullptr);
/// The same as a MAT-file of @p version: the matrices under the same names, `degree` (1 × 2),
/// `scaling` (1 × 4: c_x, s_x, c_y, s_y), `format` ("poise.position_model"), `sensor_noise_m`
/// when known, `fit_status`; the order search is not written.
void save_position_model_mat(const std::filesystem::path& path, const PositionModel& model,
                             MatVersion version = MatVersion::kV5);
/// By extension (.json or .mat); @p order only in JSON.
void save_position_model(const std::filesystem::path& path, const PositionModel& model,
                         const PositionOrder* order = nullptr);
/// Reads what save_position_model writes (by extension, .json or .mat); the shared fit's
/// report keeps its status, cost, rank decision and sensor noise (FitReport::sensor_noise_m).
PositionModel load_position_model(const std::filesystem::path& path);

}  // namespace poise
