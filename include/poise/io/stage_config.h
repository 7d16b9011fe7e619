/// @file
/// The stage configuration file (TOML, read and written with toml++). Sections [plate],
/// [mesh], [modes], [geometry], [control]; keys as documented in poise/stage/stage_config.h and
/// docs/stage.md. Points are written as [x_m, y_m] arrays, point lists as arrays of them.
#pragma once

#include <string>

#include "poise/stage/stage_config.h"

namespace poise {

/// Parses a stage configuration. Missing keys take the default stage's values; unknown keys
/// and sections are refused by name ("stage.toml: unknown key plate.thicknes"); wrongly typed
/// values likewise ("stage.toml: plate.thickness_m: expected a number, got string"); the
/// result is validated (StageConfig::validate()). @p source_name prefixes messages.
/// Throws InvalidArgument.
StageConfig stage_config_from_toml(const std::string& text,
                                   const std::string& source_name = "stage.toml");
/// Reads and parses the file at @p path (InvalidArgument when it cannot be read).
StageConfig stage_config_from_file(const std::string& path);
/// Writes @p config as TOML with a comment documenting each key; parsing the result gives
/// back an equal configuration.
std::string stage_config_to_toml(const StageConfig& config);

}  // namespace poise
