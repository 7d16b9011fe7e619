/// @file
/// Files of the identification chain (docs/formats.md): experiment records (MAT v5 / v7.3 and
/// CSV, one file per experiment), FRF estimates with their covariance and 95 % bounds (MAT and
/// JSON), and fitted models (JSON and MAT).
///
/// Every reader refuses, with an InvalidArgument whose message names the file and the variable:
/// a missing variable, a non-numeric or complex one where a real one is expected, NaN or Inf,
/// wrong sizes (rows differing from u, names not matching the columns), a
/// record that is not a whole number of periods, an `excited` that names no input.
/// Writers are whole-or-nothing (poise::write_file_atomic / write_file_atomic_with).
#pragma once

#include <filesystem>
#include <string>

#include "poise/core/standard_plant.h"
#include "poise/core/time_record.h"
#include "poise/ident/fit.h"
#include "poise/ident/frf_estimate.h"
#include "poise/ident/model_order.h"
#include "poise/ident/position_model.h"

namespace poise {

/// MAT-file versions: v5 (MATLAB's default `save`, readable everywhere) and v7.3 (HDF5).
enum class MatVersion { kV5, kV73 };

/// Reads one experiment from a MAT-file with the variables `fs` (Hz, scalar), `period`
/// (samples per period, scalar; 0 or absent: not periodic), `excited` (name of the excited
/// input, or its 1-based index into [u; d]; optional), `r` (N×1, or N×nr: one column per
/// reference), `u` (N×nu), `y` (N×ny), and optionally `z` (N×nz), `d` (N×nd) and `u_names`,
/// `d_names`, `y_names`, `z_names`, `r_names` (cell arrays of strings). Numeric classes other
/// than double are converted.
TimeRecord read_time_record_mat(const std::filesystem::path& path);

/// Reads one experiment from a CSV file: `#`-comment header lines `# fs_hz = …`,
/// `# period = …`, `# excited = …`, then one header row of column names `r` and
/// `<group>:<name>` (group u, d, y, z, or r: one column `r:<name>` per reference instead of the
/// plain `r`), then one row per sample (docs/formats.md).
TimeRecord read_time_record_csv(const std::filesystem::path& path);

/// By extension: .mat → read_time_record_mat, .csv → read_time_record_csv.
TimeRecord read_time_record(const std::filesystem::path& path);

/// Writes the layout read_time_record_mat reads (excited as the input's name; `r_names` when
/// the record names its references).
void write_time_record_mat(const std::filesystem::path& path, const TimeRecord& record,
                           MatVersion version = MatVersion::kV5);
/// Writes the layout read_time_record_csv reads (full double precision; r as the plain column
/// `r` when it is one unnamed column, else one `r:<name>` per column, named r1 … when unnamed).
void write_time_record_csv(const std::filesystem::path& path, const TimeRecord& record);
/// By extension (.mat or .csv).
void write_time_record(const std::filesystem::path& path, const TimeRecord& record);

/// FRF estimate to JSON: freq_hz, inputs/outputs (name, group), response and bound as
/// [line][output][input] (response as [re, im] pairs), covariance per line as re/im matrices of
/// size (p·m)², periods, level, radius_factor, fs_hz, noise_level, warnings, and the units:
/// `unit` "m/N" (displacement per force), `output_kinds` (what each output measured),
/// `input_kind` ("zoh" or "measured"), `variance_source`.
void save_frf_json(const std::filesystem::path& path, const FrfEstimate& frf);
/// Reads what save_frf_json writes (`"format": "poise.frf"`; the covariance optional).
FrfEstimate load_frf_json(const std::filesystem::path& path);
/// FRF estimate to MAT: `freq_hz` (K×1), `G` (p×m×K complex), `bound` (p×m×K), `covariance`
/// ((p·m)×(p·m)×K complex), `periods`, `level`, `radius_factor`, `fs`, `input_names`,
/// `input_groups`, `output_names`, `output_groups` (cells), `noise_level` (p×m), `unit`,
/// `output_kinds`, `input_kind`, `variance_source` (as in JSON).
void save_frf_mat(const std::filesystem::path& path, const FrfEstimate& frf,
                  MatVersion version = MatVersion::kV5);
/// Reads what save_frf_mat writes (`covariance` optional; `bound` is read only without it, the
/// bounds follow from the covariance), and an FRF measured elsewhere: `freq_hz` and `G` alone,
/// with optional `bound` (95 % radii, p×m×K: a diagonal covariance, variance_source kGiven),
/// `covariance`, `fs`, `input_kind` and channel names or groups; without `input_groups` the
/// inputs are u1 … um (group u), the outputs y1 … yp (group y), the input kind measured and a
/// line at 0 Hz is dropped. Sizes that do not match G (bound, covariance, names, freq_hz) are
/// refused naming the file and the variable.
FrfEstimate load_frf_mat(const std::filesystem::path& path);
/// By extension (.json, .mat, or .uff / .unv: ASCII UFF dataset 58, poise/io/uff.h).
void save_frf(const std::filesystem::path& path, const FrfEstimate& frf);
/// Reads by extension (.json, .mat, or .uff / .unv / .uf: UFF datasets 58 and 58b,
/// load_frf_uff).
FrfEstimate load_frf(const std::filesystem::path& path);

/// A fitted model to JSON: the state-space matrices A, B, C, D (row-major nested arrays), ts,
/// input/output channels (name, group), and, when @p report is given, the fit report (status,
/// message, cost, rigid rank and singular values, modes with freq_hz, damping, b, c, and the
/// per-element figures).
/// With @p order (the order search that chose the model), also its stabilization table as
/// `order_search` (order_search_json).
void save_model_json(const std::filesystem::path& path, const StandardPlant& model,
                     const FitReport* report = nullptr, const OrderSearchResult* order = nullptr);
/// Reads the model of what save_model_json writes (`"format": "poise.model"`; the report and the
/// order search are not read).
StandardPlant load_model_json(const std::filesystem::path& path);
/// The same to MAT: A, B, C, D, Ts (s; 0 for a continuous model), input_names/groups,
/// output_names/groups, and with a report `mode_freq_hz`, `mode_damping`, `fraction_within_bound`,
/// `rms_relative_error`.
void save_model_mat(const std::filesystem::path& path, const StandardPlant& model,
                    const FitReport* report = nullptr, MatVersion version = MatVersion::kV5);
/// Reads what save_model_mat writes (also `ts` for Ts). `input_groups` and `output_groups`
/// are required (u/d and y/z per column of B and row of C); names default to group + index.
StandardPlant load_model_mat(const std::filesystem::path& path);
/// By extension (.json or .mat).
StandardPlant load_model(const std::filesystem::path& path);
/// The sensor noise σ per y that a fitted model file carries (`fit.sensor_noise_m` in JSON,
/// `sensor_noise_m` in MAT; FitReport::sensor_noise_m); empty when the file has none.
/// Throws InvalidArgument naming the file when an entry is not a σ > 0.
Vector load_model_sensor_noise(const std::filesystem::path& path);
/// By extension (.json or .mat); @p order only in JSON.
void save_model(const std::filesystem::path& path, const StandardPlant& model,
                const FitReport* report = nullptr, const OrderSearchResult* order = nullptr);

}  // namespace poise
