/// @file
/// A sampled experiment record: the hand-over from the stage (or a user's files) to the
/// identification and validation layers.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "poise/core/state_space.h"

namespace poise {

/// What an output channel measures: the displacement (poise's own sensors), or its first or
/// second time derivative (a velocity or an acceleration sensor). FRFs and models are always in
/// displacement per force; estimators divide the lines of a velocity or acceleration output by
/// jω or (jω)² (to_displacement in poise/ident/frf_estimate.h).
enum class OutputKind { kDisplacement, kVelocity, kAcceleration };

/// What the inputs [u; d] of a record are: the held (zero-order-hold) output of the sampled
/// controller, constant between samples (poise's own experiments; the fit's basis is then the
/// ZOH equivalent at fs), or a measured signal such as a force from a load cell (continuous
/// basis).
enum class InputKind { kZeroOrderHold, kMeasured };

/// "displacement", "velocity" or "acceleration".
const char* output_kind_name(OutputKind kind);
/// "zoh" or "measured".
const char* input_kind_name(InputKind kind);
/// Parses output_kind_name's words (also "disp", "vel", "acc"); throws InvalidArgument naming
/// @p what and the words it accepts otherwise.
OutputKind parse_output_kind(const std::string& word, const std::string& what);
/// Parses "zoh" (also "held") or "measured"; throws InvalidArgument naming @p what otherwise.
InputKind parse_input_kind(const std::string& word, const std::string& what);

/// One experiment, sampled at fs_hz, each signal laid out samples × channels:
/// r (excitation, N × 1, or N × nr: one column per independent excitation, the references of
/// the multi-reference LPM, estimate_frf_lpm), u (actuator inputs, N × nu), y (sensors, N × ny) and
/// optionally z (performance outputs, N × nz) and d (disturbances, N × nd; empty when unknown).
/// For periodic (multisine) experiments `period` is the number of samples per period
/// (0: not periodic) and `excited` the 0-based index of the excited input among [u; d]
/// (std::nullopt: unknown / several).
struct TimeRecord {
  double fs_hz = 0.0;            ///< sample rate (Hz), > 0
  Index period = 0;              ///< samples per period; 0: not periodic
  std::optional<Index> excited;  ///< excited input among [u; d] (0-based); nullopt: unknown
  /// @var r
  /// Excitation, N × 1 or N × nr (a column of zeros: that excitation was off); empty: not
  /// recorded.
  /// @var u
  /// Actuator inputs, N × nu (N ≥ 1, nu ≥ 1); N is num_samples().
  /// @var y
  /// Sensor outputs, N × ny (ny ≥ 1).
  /// @var z
  /// Performance outputs, N × nz; empty: not recorded.
  /// @var d
  /// Disturbances, N × nd; empty: unknown.
  Matrix r, u, y, z, d;
  /// @var u_channels
  /// Labels of the columns of u (nu of them); empty: not given.
  /// @var y_channels
  /// Labels of the columns of y (ny of them); empty: not given.
  /// @var z_channels
  /// Labels of the columns of z (nz of them); empty: not given.
  /// @var d_channels
  /// Labels of the columns of d (nd of them); empty: not given.
  /// @var r_channels
  /// Labels of the columns of r (nr of them, group "r"); empty: not given.
  std::vector<Channel> u_channels, y_channels, z_channels, d_channels, r_channels;
  /// Where the identification actuator d and sensor z sat on the stage (x, y in m), for
  /// experiments at several positions (a moving point of interest); unset: not given.
  std::optional<std::array<double, 2>> position;
  /// The position of the point of interest and the hood, moving together, at every sample of
  /// a moving record (N × 2: x, y in m, plate coordinates; z is measured and the hood force
  /// acts there at sample k); empty: they do not move (then `position`, when set, is where
  /// they sit). A record has `position` or `positions`, not both.
  Matrix positions;
  /// @var y_kinds
  /// What each column of y measures (ny entries); empty: displacements.
  /// @var z_kinds
  /// What each column of z measures (nz entries); empty: displacements.
  std::vector<OutputKind> y_kinds, z_kinds;
  /// The inputs u and d: held by the controller (ZOH, the default) or measured.
  InputKind input_kind = InputKind::kZeroOrderHold;
  /// Where the record came from, e.g. its file (set by the readers of poise/io/records.h);
  /// estimators name the record by it in their messages (empty: by its index).
  std::string source;

  /// Number of samples N (the rows of u).
  Index num_samples() const { return u.rows(); }
  /// Checks that every signal has num_samples() rows, finite entries, fs_hz > 0, channel
  /// labels (when given) of the right count, and when period > 0 that the record is a whole
  /// number of periods, y_kinds / z_kinds (when given) of the right count, and positions (when
  /// given) N × 2 and finite, not together with position; throws
  /// InvalidArgument naming the signal otherwise.
  void validate() const;
};

}  // namespace poise
