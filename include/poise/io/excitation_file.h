/// @file
/// Excitation files (docs/formats.md): the multisine of `poise excite`, read by
/// `poise experiment`. JSON: `{"format": "poise.excitation", "version": 1, "fs_hz", "period",
/// "crest_factor", "line_bins", "line_freq_hz", "amplitudes", "phases", "signal"}`.
#pragma once

#include <filesystem>

#include "poise/ident/multisine.h"

namespace poise {

/// Writes @p ms as JSON, whole or not at all.
void save_excitation_json(const std::filesystem::path& path, const Multisine& ms);

/// Reads what save_excitation_json writes. Throws InvalidArgument naming the file and the key
/// when the file is not such a document: not JSON, another format, fs_hz or period not
/// positive, a signal that is not one period of finite samples, line bins outside
/// 1 … period/2 − 1 or not as many as their frequencies.
Multisine load_excitation_json(const std::filesystem::path& path);

}  // namespace poise
