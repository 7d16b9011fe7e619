/// @file
/// FRFs in the Universal File Format, dataset 58 (ASCII "58") and 58b (binary): the files modal
/// test systems export, one record per response/reference pair (docs/formats.md, "UFF 58").
///
/// Each record of function type 4 (frequency response function) holds one element G_ij(f): the
/// response (node, direction) i to the reference (node, direction) j over the abscissa, with
/// record 6 naming the pair, record 7 the data form (real or complex, single or double
/// precision, even or uneven abscissa) and records 8–10 what the abscissa, the ordinate's
/// numerator and its denominator are. load_frf_uff assembles the p×m×K FRF: the outputs are the
/// distinct responses in the order they first appear, the inputs the distinct references; every
/// pair must be present once and every record must share the abscissa.
///
/// Limits: records of other function types (coherence, auto- and cross-spectra) and other
/// datasets (units 164, nodes 15/2411, …) are skipped (a warning counts the skipped function
/// records); only IEEE 754 binary data (58b floating-point format 2) is read; the values are
/// taken as SI (m, m/s or m/s² per N; the abscissa in Hz) whatever a dataset 164 or the axis
/// labels say; a negative direction stays part of the channel's name and is not applied to
/// the data.
#pragma once

#include <filesystem>

#include "poise/ident/frf_estimate.h"

namespace poise {

/// Reads the dataset-58/58b records of a UFF file (file comment) into an FRF in displacement per
/// force: the ordinate's data type (record 9: 8 displacement, 11 velocity, 12 acceleration; 0 or
/// 1, unknown: displacement) gives FrfEstimate::output_kinds, and velocity and acceleration
/// outputs are converted by to_displacement. Channels: inputs `<node>:<±dir>` of group u,
/// outputs `<node>:<±dir>` of group y (regroup with the CLI's --inputs/--outputs). No covariance
/// (variance_source kNone), fs_hz 0, input_kind kMeasured (a measured force: continuous basis).
/// A line at 0 Hz is dropped with a warning.
///
/// Throws InvalidArgument naming the file and what is wrong: no dataset-58 record of function
/// type 4, a truncated record (fewer values or bytes than it declares, a missing end marker), a
/// number that cannot be read (with its line), an unsupported data or number format, a
/// non-frequency abscissa, records that disagree on the abscissa, a missing or repeated
/// response/reference pair, non-finite values.
FrfEstimate load_frf_uff(const std::filesystem::path& path);

/// How save_frf_uff writes.
struct UffWriteOptions {
  bool binary = false;            ///< 58b (little-endian IEEE 754) instead of ASCII 58
  bool single_precision = false;  ///< complex single (type 5) instead of complex double (6)
  /// What the ordinate is, per output (p entries; empty: displacements): the response is
  /// written as velocity or acceleration per force (multiplied by jω or (jω)²), with record 9
  /// saying so.
  std::vector<OutputKind> kinds;
};

/// Writes @p est as one dataset-58 record per (output, input) pair, function type 4, response
/// node i + 1 and reference node j + 1 (direction +1, the channel names as entity names, cut to
/// 10 characters), complex ordinate, the abscissa even when the lines are evenly spaced (to 1e-9
/// relative), else uneven. Whole or not at all (write_file_atomic). The covariance is not
/// written (UFF 58 has no place for it).
void save_frf_uff(const std::filesystem::path& path, const FrfEstimate& est,
                  const UffWriteOptions& options = {});

}  // namespace poise
