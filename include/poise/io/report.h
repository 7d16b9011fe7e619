/// @file
/// The self-contained HTML report (docs/report.md): one file, viewable offline, with
/// interactive plotly.js figures of the stage, the excitation, the FRF matrix with its 95 %
/// bands and the P1/P2 fits, the estimation error |d → e_ẑ|, the r trade-off, the time-domain
/// runs, the metrics and the settings.
///
/// The page (template, renderer and plotly.js) is compiled into the library at build time
/// (report/), so writing a report needs no files at run time. The data are embedded as JSON in
/// the page; their schema is documented in docs/report.md (`data.json` of `poise demo`).
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

namespace poise {

/// Checks that @p data follows the report schema where the page relies on it: a JSON object;
/// `title` a string; each known section (`stage`, `excitation`, `frf`, `models`,
/// `error_response`, `error_response_measured`, `tradeoff`, `time_domain`, `metrics`,
/// `settings`) an object when present; `frf.re`, `frf.im` (and `frf.bound`) arrays of size
/// outputs × inputs × lines of numbers; `models.P1/P2.re/im` outputs × inputs × |models.freq_hz|.
/// Sections may be absent (the page says so). Throws InvalidArgument naming the offending key
/// path (e.g. "frf.re[1][0]: expected 120 numbers, got 119").
void validate_report_data(const nlohmann::json& data);

/// Returns the complete report page for @p data (validated first, see validate_report_data).
/// The JSON is embedded with every '<' escaped, so no string in it can end the script element.
std::string render_report(const nlohmann::json& data);

/// Writes render_report(@p data) to @p out_html atomically (poise::write_file_atomic): either
/// the whole page is there or the old file (if any) is untouched.
void write_report(const nlohmann::json& data, const std::filesystem::path& out_html);

/// Reads a report data file (data.json). Throws InvalidArgument naming @p path when it cannot
/// be read, is not valid JSON (with the parser's position) or fails validate_report_data.
nlohmann::json read_report_data(const std::filesystem::path& path);

}  // namespace poise
