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

}  // namespace poise

namespace poise {

/// The disturbance model named by @p spec for @p nd channels: "integrator" (the paper's random
/// walk), "double-integrator", "resonator:F[:ZETA]" (F in Hz, ζ default 0.01) or
/// "low-pass:F". Throws InvalidArgument naming the spec otherwise.
DisturbanceModel disturbance_model_from_spec(const std::string& spec, Index nd);

}  // namespace poise
