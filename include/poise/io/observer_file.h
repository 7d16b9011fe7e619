/// @file
/// Observer designs in files (docs/formats.md): JSON and MAT hold the discrete current
/// estimator (what `poise design` writes and `poise validate` / `poise export` read), the
/// continuous augmented model and gain it came from, the tuning, and the channel names of the
/// model it was designed on, so that records can be matched to its inputs by name.
///
/// MAT variables are those a MATLAB user expects of a discrete system: `A`, `B`, `C`, `D`, `Ts`
/// of the estimator ξ(k+1) = A ξ(k) + B [u(k−1); y(k)], [ẑ(k); d̂(k)] = C ξ(k) + D [u(k−1); y(k)]
/// (ξ(k) = x̂(k−1); `ss(A, B, C, D, Ts)` in MATLAB), with `input_names`, `output_names`, and
/// the design's parts `Ad`, `Bd`, `M`, `L`, `Cy`, `Dyu`, `Cz`, `Dzu`, `Cd`, `Phi`, `Gamma`,
/// `Ac`, `Buc`, `Bwc`, `r`, `q`, `q_s`, `nx`, `na`, `disturbance_model`.
#pragma once

#include <filesystem>
#include <vector>

#include "poise/core/standard_plant.h"
#include "poise/io/records.h"
#include "poise/observer/observer.h"
#include "poise/observer/scheduled.h"

namespace poise {

/// The channel names of the observer's signals: its inputs u and y, its outputs ẑ and d̂.
struct ObserverChannels {
  std::vector<Channel> u, y, z, d;
  /// @var u
  /// The actuator inputs u: nu channels, or none (a file then names them u1, u2, …).
  /// @var y
  /// The sensor outputs y: ny channels, or none (y1, …).
  /// @var z
  /// The performance outputs z, estimated as ẑ: nz channels, or none (z1, …).
  /// @var d
  /// The disturbance inputs d, estimated as d̂: nd channels, or none (d1, …).
};
/// The channels of the u, y, z and d groups of @p model.
ObserverChannels observer_channels(const StandardPlant& model);

/// An observer read back from a file: a discrete design the runtime and the validation accept.
struct LoadedObserver {
  ObserverDesign design;      ///< the discrete design, with its discrete poles
  ObserverChannels channels;  ///< the file's channel names (u1 … where it has none)
};

/// Writes a successful discrete design (ts > 0); throws InvalidArgument otherwise.
void save_observer_json(const std::filesystem::path& path, const ObserverDesign& design,
                        const ObserverChannels& channels);
/// The same as a MAT-file of @p version, with the variables of the file comment.
void save_observer_mat(const std::filesystem::path& path, const ObserverDesign& design,
                       const ObserverChannels& channels, MatVersion version = MatVersion::kV5);
/// By extension: .json, .mat, or .h (the C header of poise/io/export_c.h).
void save_observer(const std::filesystem::path& path, const ObserverDesign& design,
                   const ObserverChannels& channels);

/// Reads what save_observer_json / save_observer_mat write (by extension). Refuses, naming the
/// file and the variable, a missing or wrongly sized matrix, a non-finite entry, Ts ≤ 0.
LoadedObserver load_observer(const std::filesystem::path& path);

/// A position-scheduled observer read back from a file (poise/observer/scheduled.h).
struct LoadedScheduledObserver {
  ScheduledObserverDesign design;  ///< the grid and one discrete design per grid point
  ObserverChannels channels;       ///< the file's channel names (u1 … where it has none)
};

/// Writes a scheduled observer (`poise design --position-model`, docs/formats.md "Scheduled
/// observer") as JSON, format "poise.scheduled_observer": Ts, the tuning and the disturbance
/// model shared by every design, the channels, `grid` (x_m, y_m, spacing_m, the design order
/// x fastest), `coordinates` and `handover` (the rule of the runtime, in words and as the
/// tolerance per axis) and `designs`, one array per part (Ac, Ad, Bd, M, Cy, Cz, Cd, Dyu, Dzu)
/// with one matrix per grid point. Throws InvalidArgument for an empty grid, a failed or
/// continuous design, or designs of different sizes.
void save_scheduled_observer_json(const std::filesystem::path& path,
                                  const ScheduledObserverDesign& design,
                                  const ObserverChannels& channels);
/// The same as a MAT-file: `grid_x`, `grid_y` (column vectors, m), `spacing_m` (1 × 2), `Ts`,
/// `nx`, `na`, `r`, `q`, `q_s`, `R` (when shaped), `disturbance_model` (and `disturbance_Aa`,
/// `_Ba`, `_Ca`, `_Da`), `handover`, `format`, the channel names as in an observer MAT-file, and
/// each part as a 3-D array (rows × columns × designs, in MATLAB `Ad(:, :, i + nx*(j-1))` for grid
/// point (i, j), 1-based).
void save_scheduled_observer_mat(const std::filesystem::path& path,
                                 const ScheduledObserverDesign& design,
                                 const ObserverChannels& channels,
                                 MatVersion version = MatVersion::kV5);
/// By extension: .json, .mat, or .h (scheduled_observer_c_header of poise/io/export_c.h).
void save_scheduled_observer(const std::filesystem::path& path,
                             const ScheduledObserverDesign& design,
                             const ObserverChannels& channels);
/// Reads what save_scheduled_observer_json / _mat write (by extension). Refuses, naming the
/// file and the entry: another format, a grid that is not finite, strictly increasing and
/// evenly spaced, a number of designs other than the grid's points (at most 100000), a design
/// whose matrices do not fit one another or the first design's sizes, Ts ≤ 0.
LoadedScheduledObserver load_scheduled_observer(const std::filesystem::path& path);

/// Whether @p path holds a scheduled observer ("poise.scheduled_observer" in JSON, a `grid_x`
/// variable in MAT) rather than a fixed one; false for other or unreadable files.
bool is_scheduled_observer_file(const std::filesystem::path& path);

}  // namespace poise

namespace poise {

/// The disturbance model named by @p spec for @p nd channels: "integrator" (the paper's random
/// walk), "double-integrator", "resonator:F[:ZETA]" (F in Hz, ζ default 0.01) or
/// "low-pass:F". Throws InvalidArgument naming the spec otherwise.
DisturbanceModel disturbance_model_from_spec(const std::string& spec, Index nd);

}  // namespace poise
