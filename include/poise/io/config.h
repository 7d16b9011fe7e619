/// @file
/// The full poise configuration (TOML): the stage sections of poise/io/stage_config.h plus
/// [identification], [observer] and [time_domain], i.e. everything `poise demo` uses
/// (poise::DemoOptions). `poise config` prints the defaults with a comment on every key; a
/// stage-only file is a valid configuration too (missing keys take the defaults).
#pragma once

#include <string>

#include "poise/pipeline/demo.h"
#include "poise/pipeline/scan.h"

namespace poise {

/// Parses a configuration. Unknown sections and keys are refused by name
/// ("poise.toml: unknown key observer.rr"), wrongly typed values likewise; the result is
/// validated (DemoOptions::validate()). Throws InvalidArgument.
DemoOptions config_from_toml(const std::string& text,
                             const std::string& source_name = "poise.toml");
/// Reads and parses the file at @p path (InvalidArgument naming it when it cannot be read).
DemoOptions config_from_file(const std::string& path);
/// The settings of `poise scan`: the same file, its [scan] section included (every
/// section is read and validated by either function).
ScanOptions scan_config_from_toml(const std::string& text,
                                  const std::string& source_name = "poise.toml");
/// The same from the file at @p path.
ScanOptions scan_config_from_file(const std::string& path);
/// @p options as commented TOML (with the default [scan] section); parsing the result gives
/// back equal options.
std::string config_to_toml(const DemoOptions& options);

}  // namespace poise
