// The options of the commands that read a user's data: what the outputs measure
// (--output-kind), which inputs of an FRF measured elsewhere are u or d and which outputs y or z
// (--inputs, --outputs), and the line that states the fits' basis.
#pragma once

#include <string>
#include <vector>

#include "poise/core/time_record.h"
#include "poise/ident/frf_estimate.h"

namespace poise::cli {

/// The help text of --output-kind.
extern const char* const kOutputKindHelp;

/// Parses --output-kind: one kind for every output of [y; z], or one per output, comma-separated
/// (displacement, velocity, acceleration; disp, vel, acc). Empty text: none. Throws UsageError.
std::vector<OutputKind> parse_output_kind_option(const std::string& text);

/// Reads the record files; @p kinds (from --output-kind) applies to the records that do not say
/// what their outputs measure, and a record that says otherwise is refused by its file.
std::vector<TimeRecord> read_records(const std::vector<std::string>& files,
                                     const std::vector<OutputKind>& kinds);

/// Loads an FRF file (.json, .mat, .uff) to fit: @p inputs / @p outputs (--inputs u,u,d,
/// --outputs y,y,z; empty: as the file says) regroup the channels (u before d, y before z, in
/// order), and @p kinds converts an FRF whose file does not say what its outputs measured to
/// displacement per force. Throws InvalidArgument naming the file or UsageError naming the
/// option.
FrfEstimate load_frf_to_fit(const std::string& path, const std::string& inputs,
                            const std::string& outputs, const std::vector<OutputKind>& kinds);

/// "fit basis: ZOH equivalent at 10000 Hz (inputs held by the controller)" or "… continuous …
/// (inputs measured)", with " — --continuous" when @p forced.
std::string basis_line(const FrfEstimate& est, bool sampled_zoh, bool forced);

}  // namespace poise::cli
